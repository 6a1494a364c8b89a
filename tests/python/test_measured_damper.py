"""The measured friction damper (issue 45): the BRFD's two published sine-sweep tests (Coble,
Huggins, Cao, Ricles, Downey, ARTS-Lab, CC BY-SA 4.0; ../shared/realdata/brfd/README.md), read as
published, fitted with the element the data choose, held to their own cycles, the two records
compared with their robust errors, and refused as a wagon link.

Before issue 45 each of these failed: the sidecar needed a mass the model does not have; the fit
said "IMPLAUSIBLE (not converged)" through a damping ratio of that invented mass; nothing compared
the element's loop with the record's cycles; the two records' slider limits differed by 9.4 white
standard errors (T0: 2311 +- 21 against 1921 +- 35 N), reported as if the device had changed."""
import json
import os
import pathlib
import shutil
import subprocess

import pytest

SRC = pathlib.Path(os.environ.get("UICFIT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BIN = os.environ.get("UICFIT_BINARY", "uicfit")
BRFD = pathlib.Path(os.environ.get("UICFIT_SHARED_DIR", SRC.parent / "shared")) / "realdata" / "brfd"
RECORDS = ("0.5Hz30lbtension1amplitude", "1Hz30lbtension0.5amplitude")


def run(*args):
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def fits(tmp_path_factory):
    if not all((BRFD / f"{n}.json").exists() for n in RECORDS):
        pytest.skip("the shared BRFD data are not on this machine")
    d = tmp_path_factory.mktemp("brfd")
    out = {}
    for n in RECORDS:
        shutil.copy(BRFD / f"{n}.json", d / f"{n}.json")
        # No --mass: a forced test's model has none. Channels and units from the dataset's README.
        r = run("sidecar", d / f"{n}.json", "--kind", "forced", "--direction", "lateral", "--time-channel", "1",
                "--displacement-channel", "2", "--force-channel", "3", "--displacement-unit", "in", "--force-unit", "kip")
        assert r.returncode == 0, r.stderr
        assert "mass =" not in (d / f"{n}.toml").read_text().replace("# mass =", "")
        r = run("fit", d / f"{n}.json", "--element", "auto", "--out", d / "fits")
        assert r.returncode == 1, r.stdout + r.stderr  # implausible as a link: exit 1, the JSON written
        out[n] = (d / "fits" / f"{n}.json", json.loads((d / "fits" / f"{n}.json").read_text()), r.stdout)
    out["dir"] = d
    return out


def test_the_data_choose_a_richer_element_and_its_work_matches_every_cycle(fits):
    for n in RECORDS:
        _, j, line = fits[n]
        assert j["element"] != "coulomb", j["element"]
        assert j["masses"] == [0.0]
        judged = [c for c in j["cycles"] if c["judged"]]
        assert len(judged) >= 5, n
        for c in judged:
            rel = abs(c["energy_fitted_j"] / c["energy_measured_j"] - 1)
            limit = 0.05 if c["amplitude_m"] >= 0.010 else 0.10
            assert rel <= limit, (n, c)
        # The verdicts agree with themselves: the element's plausibility by its own parameters, the
        # outcome apart from it, no advice to run what was run, times not samples, no "0 to 0 s".
        assert "IMPLAUSIBLE as a freight-wagon link" in line
        assert "refit with --element auto" not in line + " ".join(j["warnings"])
        assert "over 0 to 0 s" not in " ".join(j["warnings"])
        assert not any("outlier burst" in w for w in j["warnings"])
        assert any("model mismatch, not outliers" in w for w in j["warnings"])
        assert any("not like a freight-wagon link" in p for p in j["plausibility"]["problems"])


def test_the_secant_stiffness_is_outside_its_band_so_the_outcome_is_mismatch(fits):
    for n in RECORDS:
        _, j, line = fits[n]
        assert j["outcome"] == "mismatch", j["outcome_reason"]
        assert "MISMATCH (loops outside their bands)" in line
        assert "secant stiffness" in j["outcome_reason"]
        bad = [c for c in j["cycles"] if c["judged"] and not c["agrees"]]
        assert bad and all(abs(c["secant_fitted_n_per_m"] / c["secant_measured_n_per_m"] - 1) > c["tolerance"] for c in bad)


def test_the_errors_are_newey_west_and_the_two_records_agree_within_them(fits):
    (pa, ja, _), (pb, jb, _) = fits[RECORDS[0]], fits[RECORDS[1]]
    for j in (ja, jb):
        assert j["interval"]["reported"] == "newey-west"
        for p in j["parameters"].values():
            if p["std_error"] is not None and p["wald_se"] is not None and not p["at_bound"]:
                assert p["hac_se"] == p["std_error"] and p["hac_se"] > p["wald_se"], p
    r = run("diff", pa, pb, "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    rows = {d["parameter"]: d for d in json.loads(r.stdout[r.stdout.index("["):])}
    assert ja["element"] == jb["element"]
    for name, d in rows.items():
        if d["z_reported"] is None:
            continue
        assert abs(d["z_reported"]) <= 2, d
    # What the white-noise errors alone would have called a change of the device.
    assert abs(rows["T0"]["z_wald"]) > 3, rows["T0"]
    assert "model error" in rows["T0"]["verdict"]


def test_a_wagon_set_from_the_damper_is_refused_as_no_link(fits, tmp_path):
    p, _, _ = fits[RECORDS[1]]
    base = SRC / "params" / "hbbills311-empty.toml"
    r = run("regen", "--base", base, "--fit", p, "--out", tmp_path / "set.toml")
    assert r.returncode == 1
    assert "implausible as a freight-wagon link" in r.stderr and "not like a freight-wagon link" in r.stderr, r.stderr
    assert not (tmp_path / "set.toml").exists()
    r = run("regen", "--base", base, "--fit", p, "--out", tmp_path / "set.toml", "--allow-implausible")
    assert r.returncode == 1 and "does not reproduce the record's own loops" in r.stderr, r.stderr
    r = run("regen", "--base", base, "--fit", p, "--out", tmp_path / "set.toml", "--allow-implausible", "--allow-mismatch")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "set.toml").read_text()
    assert "--allow-implausible" in text and "--allow-mismatch" in text
    assert "Newey-West" in text  # the errors the fit reports are the ones its sources carry


def test_the_play_is_measured_and_why_auto_leaves_it_out_by_default(fits):
    """The clearance element on the damper (issue 45): asked for (--candidates), the data choose it
    on both records, and both measure the same play within their robust errors; its pointwise
    residuals are a quarter below sliders:2's, yet its work per cycle misses the 0.5 Hz record's by
    more than 5 % on its first cycle above 10 mm, where sliders:2 keeps every cycle inside its band
    (the test above). The default candidates therefore leave it out; asked for, it is reported as a
    mismatch like the others."""
    d = fits["dir"]
    plays, outside = {}, []
    for n in RECORDS:
        r = run("fit", d / f"{n}.json", "--element", "auto", "--candidates", "sliders:2,iwan,clearance", "--out", d / "play")
        # Exit 1 where its main spring falls below a link's (0.5 Hz: k at the range's edge, so either).
        assert r.returncode in (0, 1), r.stdout + r.stderr
        j = json.loads((d / "play" / f"{n}.json").read_text())
        _, default, _ = fits[n]
        assert [c["element"] for c in j["model_selection"]["candidates"]] == ["coulomb", "sliders:2", "iwan", "clearance"]
        assert j["element"] == "clearance", j["model_selection"]
        assert j["residual_rms"] < 0.8 * default["residual_rms"], (j["residual_rms"], default["residual_rms"])
        gap = j["parameters"]["gap"]
        assert 0.003 < gap["value"] < 0.006 and gap["std_error"] < 0.05 * gap["value"], gap
        plays[n] = gap
        outside += [(n, c["amplitude_m"], c["energy_fitted_j"] / c["energy_measured_j"] - 1) for c in j["cycles"]
                    if c["judged"] and abs(c["energy_fitted_j"] / c["energy_measured_j"] - 1) > (0.05 if c["amplitude_m"] >= 0.010 else 0.10)]
        assert j["outcome"] == "mismatch"
    # 0.5 Hz, the cycle at 12.9 mm: -5.7 % (sliders:2: +1.5 %).
    assert outside, "every cycle's work within its band: the play would belong among the default candidates"
    a, b = plays[RECORDS[0]], plays[RECORDS[1]]
    assert abs(a["value"] - b["value"]) <= 2 * (a["std_error"] ** 2 + b["std_error"] ** 2) ** 0.5, (a, b)
    # Named without auto, --candidates is refused: it names what auto compares.
    r = run("fit", d / f"{RECORDS[0]}.json", "--element", "clearance", "--candidates", "iwan", "--out", d / "bad")
    assert r.returncode != 0 and "--candidates" in r.stderr, r.stderr
