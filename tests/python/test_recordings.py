"""Issue 46: recordings as rigs write them, round two. Each case is a bundled record rewritten by a
writer outside uicfit (Python's csv module, openpyxl, Python's own Windows-1250 codec, json),
given a sidecar by `uicfit sidecar` with the options a user would need, read back to the plain
file's samples and fitted to the plain file's values within 1e-3 of their standard errors."""
import csv
import datetime
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import uicfit

SRC = pathlib.Path(os.environ["UICFIT_SOURCE_DIR"])
BIN = os.environ["UICFIT_BINARY"]
DECAY = SRC / "measurements" / "lat-empty-decay-01.csv"    # t [s], x [mm]
FORCED = SRC / "measurements" / "lat-empty-forced-01.csv"  # time [s]; disp [mm]; force [kN]
BRFD = pathlib.Path(os.environ.get("UICFIT_SHARED_DIR", SRC.parent / "shared")) / "realdata" / "brfd"

INCH, LBF = 0.0254, 0.45359237 * 9.80665  # m, N (exact by definition)


def plain_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f, delimiter=";" if "forced" in path.name else ","))
    return rows[0], [[float(c) for c in r] for r in rows[1:]]


def sidecar(path, kind, *options):
    r = subprocess.run([BIN, "sidecar", str(path), "--kind", kind, "--direction", "lateral", "--mass", "3391", *options],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stderr


def params(path):
    r = uicfit.fit([str(path)])[0]
    assert r["converged"], r["termination"]
    return r["parameters"]


_plain_fits = {}


def plain_fit(path):
    if path not in _plain_fits:
        _plain_fits[path] = params(path)
    return _plain_fits[path]


def assert_same_record(path, plain, drop=()):
    got, ref = uicfit.read_measurement(str(path)), uicfit.read_measurement(str(plain))
    keep = np.ones(len(ref["t"]), bool)
    keep[list(drop)] = False
    for c in ("t", "x", "force"):
        if len(ref[c]):
            want = ref[c][keep] - (ref["t"][0] if c == "t" else 0.0)
            assert np.allclose(got[c] - (got["t"][0] if c == "t" else 0.0), want, rtol=1e-12, atol=1e-9 * max(1.0, np.abs(want).max())), c
    return got


def write_csv(path, header, rows, delimiter=",", encoding="utf-8"):
    """The independent text writer: Python's csv module."""
    with open(path, "w", newline="", encoding=encoding) as f:
        w = csv.writer(f, delimiter=delimiter)
        w.writerow(header)
        w.writerows(rows)


def assert_same_as(path, plain):
    """Read back to the plain record's samples, and fitted to its values within 1e-3 SE."""
    assert_same_record(path, plain)
    assert_same_fit(path, plain)


def assert_same_fit(path, plain, plain_params=None):
    want = plain_params or plain_fit(plain)
    got = params(path)
    for name, p in want.items():
        if p.get("std_error"):
            assert abs(got[name]["value"] - p["value"]) <= 1e-3 * p["std_error"], (name, got[name]["value"], p["value"])


def decay_table():
    head, rows = plain_rows(DECAY)
    return rows


def forced_table():
    head, rows = plain_rows(FORCED)
    return rows


def german(v, frac, thousands="."):
    """A number as a German spreadsheet writes it: 11.062,2 (thousands '.', decimal ',')."""
    s = f"{abs(v):,.{frac}f}".replace(",", "\x00").replace(".", ",").replace("\x00", thousands)
    return ("-" if v < 0 else "") + s


def test_thousands_separators_decimal_comma_and_a_trailing_delimiter(tmp_path):
    p = tmp_path / "kraft.csv"
    with open(p, "w", newline="") as f:
        w = csv.writer(f, delimiter=";")
        w.writerow(["Zeit [s]", "Weg [mm]", "Kraft [N]", ""])
        for t, x, F in forced_table():
            w.writerow([german(t, 4), german(x, 5), german(F * 1e3, 2), ""])
    notes = sidecar(p, "forced")
    assert "thousands separator '.'" in notes
    assert_same_as(p, FORCED)


def test_ambiguous_thousands_are_refused_with_the_options_that_settle_it(tmp_path):
    p = tmp_path / "ambiguous.csv"
    with open(p, "w", newline="") as f:
        w = csv.writer(f, delimiter=";")
        w.writerow(["t", "x", "F"])
        for i, (t, x, F) in enumerate(forced_table()[:400]):
            w.writerow([f"{i + 1}.{(i * 7) % 1000:03d}", f"{2 + i % 7}.{(i * 3) % 1000:03d}", f"{1 + i % 5}.{i % 1000:03d}"])
    r = subprocess.run([BIN, "sidecar", str(p), "--kind", "forced", "--direction", "lateral", "--mass", "3391"], capture_output=True, text=True)
    assert r.returncode == 1
    assert "the numbers read two ways" in r.stderr and "--decimal" in r.stderr and "--thousands" in r.stderr, r.stderr
    sidecar(p, "forced", "--decimal", ".", "--thousands", "none")
    toml = (tmp_path / "ambiguous.toml").read_text()
    assert 'decimal = "."' in toml and "thousands =" not in toml, toml


def test_a_header_with_units_and_a_footer_after_the_data(tmp_path):
    p = tmp_path / "footer.csv"
    rows = forced_table()
    footer = [["End of data"], ["Max", max(r[1] for r in rows), max(r[2] for r in rows)], ["Min", min(r[1] for r in rows), min(r[2] for r in rows)]]
    write_csv(p, ["time (s)", "displacement (mm)", "force (kN)"], [[repr(t), repr(x), repr(F)] for t, x, F in rows] + footer)
    assert "3 footer lines" in sidecar(p, "forced")
    assert_same_as(p, FORCED)


@pytest.mark.parametrize("style", ["blank", "iso-t-z", "clock-across-midnight", "german-date"])
def test_absolute_time_stamps(tmp_path, style):
    p = tmp_path / f"stamps-{style}.csv"
    start = datetime.datetime(2026, 11, 3, 23, 59, 58, 250000) if style == "clock-across-midnight" else datetime.datetime(2026, 11, 3, 9, 41, 17, 250000)

    def stamp(t):
        d = start + datetime.timedelta(milliseconds=round(t * 1e3))
        ms = f"{d.microsecond // 1000:03d}"
        return {"blank": d.strftime("%Y-%m-%d %H:%M:%S.") + ms, "iso-t-z": d.strftime("%Y-%m-%dT%H:%M:%S.") + ms + "Z",
                "clock-across-midnight": d.strftime("%H:%M:%S.") + ms, "german-date": d.strftime("%d.%m.%Y %H:%M:%S,") + ms}[style]

    write_csv(p, ["Zeitstempel", "Weg [mm]"], [[stamp(t), repr(x)] for t, x in decay_table()], delimiter=";")
    notes = sidecar(p, "decay")
    assert "clock stamps" in notes, notes
    got = assert_same_record(p, DECAY)
    if style == "clock-across-midnight":
        assert any("midnight" in n for n in got["format"]), got["format"]
    assert_same_fit(p, DECAY)


def test_no_time_column_but_a_rate_in_the_preamble(tmp_path):
    p = tmp_path / "rate.csv"
    with open(p, "w", newline="") as f:
        f.write("# rig 2, channel list from the lab sheet\n# sample rate: 200 Hz\n")
        w = csv.writer(f)
        w.writerow(["x [mm]"] + ["T [degC]"])
        w.writerows([[repr(x), "21.5"] for t, x in decay_table()])
    assert "200 Hz (guessed from the preamble" in sidecar(p, "decay")
    assert_same_as(p, DECAY)
    q = tmp_path / "rate2.csv"
    q.write_text("\n".join(p.read_text().splitlines()[2:]) + "\n")
    assert "200 Hz (--rate)" in sidecar(q, "decay", "--rate", "200")


def test_gaps_are_left_out_and_named(tmp_path):
    p = tmp_path / "gaps.csv"
    rows = decay_table()
    gap_rows = list(range(400, 1400, 100))  # after the release (0.62 s, row 124)
    with open(p, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "x"])
        for i, (t, x) in enumerate(rows):
            w.writerow([repr(t), ("" if i % 200 == 0 else "NaN") if i in gap_rows else repr(x)])
    sidecar(p, "decay")
    got = assert_same_record(p, DECAY, drop=gap_rows)
    assert any("10 rows with a gap left out" in w and "'NaN'" in w for w in got["warnings"]), got["warnings"]
    plain = tmp_path / "plain.csv"
    write_csv(plain, ["t", "x"], [[repr(t), repr(x)] for i, (t, x) in enumerate(rows) if i not in gap_rows])
    sidecar(plain, "decay")
    assert_same_fit(p, plain, params(plain))
    fit = uicfit.fit([str(p)])[0]
    assert any("gap" in w for w in fit["warnings"])


def test_refused_gaps_and_clocks(tmp_path):
    rows = decay_table()

    def write(name, cells):
        p = tmp_path / f"{name}.csv"
        with open(p, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t", "x"])
            w.writerows(cells)
        (tmp_path / f"{name}.toml").write_text((SRC / "measurements" / "lat-empty-decay-01.toml").read_text().replace("lat-empty-decay-01", name))
        return p

    def refused(cmd, needle):
        r = subprocess.run([BIN, *cmd], capture_output=True, text=True)
        assert r.returncode == 1 and needle in r.stderr, r.stderr

    at_release = write("release-gap", [[repr(t), "" if i in (100, 125) else repr(x)] for i, (t, x) in enumerate(rows)])
    refused(["fit", str(at_release), "--out", str(tmp_path / "f")], "in the hold")
    many = write("many-gaps", [[repr(t), "OVL" if i % 10 == 3 else repr(x)] for i, (t, x) in enumerate(rows)])
    refused(["inspect", str(many)], "more than the 5 %")
    back = write("backwards", [[repr(t - (0.02 if i == 700 else 0.0)), repr(x)] for i, (t, x) in enumerate(rows)])
    refused(["inspect", str(back)], "the time goes backwards")
    jump = write("jump", [[repr(t + (60.0 if i >= 900 else 0.0)), repr(x)] for i, (t, x) in enumerate(rows)])
    refused(["inspect", str(jump)], "the time jumps by 60")


def test_a_file_without_header_by_column_numbers(tmp_path):
    p = tmp_path / "bare.txt"
    with open(p, "w", newline="") as f:
        csv.writer(f, delimiter="\t").writerows([[repr(t), repr(x * 1e-3)] for t, x in decay_table()])
    r = subprocess.run([BIN, "sidecar", str(p), "--kind", "decay", "--direction", "lateral", "--mass", "3391"], capture_output=True, text=True)
    assert r.returncode == 1 and "--time-channel N" in r.stderr, r.stderr
    sidecar(p, "decay", "--time-channel", "1", "--displacement-channel", "2", "--displacement-unit", "m")
    toml = (tmp_path / "bare.toml").read_text()
    assert "time = 1" in toml and "header_line = 0" in toml
    assert_same_as(p, DECAY)


def test_channels_by_unit_when_names_say_nothing(tmp_path):
    p = tmp_path / "kanal.csv"
    write_csv(p, ["Kanal 0 [s]", "Kanal 1 [mm]", "Kanal 2 [kN]"], [[repr(t), repr(x), repr(F)] for t, x, F in forced_table()], delimiter=";")
    notes = sidecar(p, "forced")
    assert "by its unit" in notes, notes
    assert_same_fit(p, FORCED)


@pytest.mark.parametrize("unit,factor", [("daN", 100.0), ("kp", 1e3 / 9.80665), ("lbf", 1e3 / LBF), ("kip", 1 / LBF)])
def test_force_units(tmp_path, unit, factor):
    p = tmp_path / f"force-{unit}.csv"
    write_csv(p, ["time [s]", "disp [mm]", f"Kraft [{unit}]"], [[repr(t), repr(x), repr(F * factor)] for t, x, F in forced_table()], delimiter=";")
    assert f"force unit {unit}" in sidecar(p, "forced")
    assert_same_as(p, FORCED)


@pytest.mark.parametrize("tunit,tfac,xunit,xfac", [("µs", 1e6, "in", 1e-3 / INCH), ("min", 1 / 60, "mil", 1e-3 / INCH * 1e3)])
def test_time_and_length_units(tmp_path, tunit, tfac, xunit, xfac):
    p = tmp_path / f"units-{xunit}.csv"
    write_csv(p, [f"t [{tunit}]", f"x [{xunit}]"], [[repr(t * tfac), repr(x * xfac)] for t, x in decay_table()])
    sidecar(p, "decay")
    assert_same_as(p, DECAY)


@pytest.mark.parametrize("lang,names", [
    ("polish", ["czas [s]", "przemieszczenie [mm]", "siła [kN]"]),
    ("czech", ["čas [s]", "posun [mm]", "síla [kN]"]),
    ("french", ["temps (s)", "déplacement (mm)", "effort (kN)"]),
    ("italian", ["tempo [s]", "spostamento [mm]", "forza [kN]"]),
    ("swedish", ["tid [s]", "förskjutning [mm]", "kraft [kN]"]),
    ("qualified", ["rig time [s]", "LVDT 1 [mm]", "friction force [kN]"]),
])
def test_channel_names_in_other_languages(tmp_path, lang, names):
    p = tmp_path / f"{lang}.csv"
    write_csv(p, names, [[repr(t), repr(x), repr(F)] for t, x, F in forced_table()], delimiter=";")
    sidecar(p, "forced")
    assert_same_as(p, FORCED)


def test_windows_1250_is_told_from_latin_1(tmp_path):
    p = tmp_path / "polski.csv"
    with open(p, "w", newline="", encoding="cp1250") as f:  # Python's codec: a writer outside uicfit
        f.write("Próba nr 3; stanowisko łączników\n")
        w = csv.writer(f, delimiter=";")
        w.writerow(["czas [s]", "przemieszczenie [mm]", "siła [kN]"])
        w.writerows([[str(t).replace(".", ","), str(x).replace(".", ","), str(F).replace(".", ",")] for t, x, F in forced_table()])
    notes = sidecar(p, "forced")
    assert "encoding cp1250" in notes and "siła" in (tmp_path / "polski.toml").read_text(encoding="utf-8"), notes
    assert_same_as(p, FORCED)


def test_leading_plus_exponents_and_comment_lines(tmp_path):
    p = tmp_path / "exp.csv"
    with open(p, "w", newline="") as f:
        f.write("t;x\n")
        for i, (t, x) in enumerate(decay_table()):
            if i % 300 == 150:
                f.write("# marker: operator note\n")
            f.write(f"{t:+.6E};{x:+.10E}\n".replace(".", ","))
    assert "comment line" in sidecar(p, "decay")
    assert_same_as(p, DECAY)


def test_xlsx_through_openpyxl(tmp_path):
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    wb.active.title = "Notes"
    wb.active.append(["written by openpyxl"])
    ws = wb.create_sheet("Messung")
    ws.append(["Prüfstand 2"])
    ws.append(["Zeit", "Weg", "Kraft"])
    ws.append(["s", "mm", "kN"])
    for t, x, F in forced_table():
        ws.append([t, x, F])
    p = tmp_path / "messung.xlsx"
    wb.save(p)
    notes = sidecar(p, "forced", "--sheet", "Messung")
    assert "unit row" in notes, notes
    assert_same_as(p, FORCED)
    # Dates as a spreadsheet stores them: serial days in a date format.
    wb2 = openpyxl.Workbook()
    ws2 = wb2.active
    ws2.append(["Datum/Zeit", "Weg [mm]"])
    t0 = datetime.datetime(2026, 11, 3, 9, 41, 17)
    for t, x in decay_table():
        ws2.append([t0 + datetime.timedelta(milliseconds=round(t * 1e3)), x])
        ws2.cell(row=ws2.max_row, column=1).number_format = "yyyy-mm-dd hh:mm:ss.000"
    q = tmp_path / "dates.xlsx"
    wb2.save(q)
    assert "serial days" in sidecar(q, "decay")
    got = uicfit.read_measurement(str(q))
    ref = uicfit.read_measurement(str(DECAY))
    assert np.allclose(got["t"], ref["t"] - ref["t"][0], atol=2e-6)  # serial days carry about a microsecond
    assert np.array_equal(got["x"], ref["x"])


def test_json_rows_at_the_top_and_under_a_key(tmp_path):
    top = tmp_path / "rows.json"
    top.write_text(json.dumps([["time", "disp", "force"]] + [[t, x, F] for t, x, F in forced_table()]))
    (tmp_path / "obj.json").write_text(json.dumps({"meta": {"rig": 2}, "results": {"samples": [{"t": t, "x": x, "F": F} for t, x, F in forced_table()]}}))
    sidecar(top, "forced", "--displacement-unit", "mm", "--force-unit", "kN")
    assert_same_record(top, FORCED)
    sidecar(tmp_path / "obj.json", "forced", "--key", "results.samples", "--displacement-unit", "mm", "--force-unit", "kN")
    assert_same_record(tmp_path / "obj.json", FORCED)
    assert_same_fit(tmp_path / "obj.json", FORCED)


def test_the_brfd_damper_json_as_published(tmp_path):
    src = BRFD / "1Hz30lbtension0.5amplitude.json"
    if not src.exists():
        pytest.skip("the shared BRFD data are not on this machine")
    p = tmp_path / "brfd.json"
    p.write_bytes(src.read_bytes())
    # The file names no channel and no unit; the dataset's README gives both (time s, in, kip).
    notes = sidecar(p, "forced", "--time-channel", "1", "--displacement-channel", "2", "--force-channel", "3",
                    "--displacement-unit", "in", "--force-unit", "kip")
    assert "time unit s (guessed" in notes, notes
    m = uicfit.read_measurement(str(p))
    rows = json.loads(src.read_text())["data"]
    assert len(m["t"]) == len(rows)
    assert np.array_equal(m["x"], np.array([r[1] for r in rows]) * INCH)
    assert np.allclose(m["force"], np.array([r[2] for r in rows]) * 1e3 * LBF, rtol=1e-15)
    assert m["sample_rate"] == pytest.approx(1024.0)


def test_three_pull_outs_in_one_recording_split_by_the_cli(tmp_path):
    """The bundled decays -01 and -02 are releases of one link at 200 Hz (-03 is at 500 Hz): -01,
    -02 and -01 again, written one after another on one clock with a pull-out between them, are
    one recording of three tests."""
    names = ("lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-01")
    parts = [uicfit.read_measurement(str(SRC / "measurements" / f"{n}.csv")) for n in names]
    h = 1 / 200.0
    t_all, x_all, starts = [], [], []
    t = 0.0
    for k, m in enumerate(parts):
        if k:  # a pull-out of 1.5 s from the rest to the next hold
            a, b = x_all[-1], m["x"][0]
            for s in np.arange(h, 1.5, h):
                t += h
                t_all.append(t), x_all.append(a + (b - a) * 0.5 * (1 - np.cos(np.pi * s / 1.5)))
            t += h
        starts.append(t)
        for xi in m["x"]:
            t_all.append(t), x_all.append(xi)
            t += h
        t -= h
    p = tmp_path / "rig3.csv"
    write_csv(p, ["t [s]", "x [mm]"], [[f"{ti:.6f}", f"{xi * 1e3:.5f}"] for ti, xi in zip(t_all, x_all)])
    sidecar(p, "decay")
    r = subprocess.run([BIN, "fit", str(p), "--out", str(tmp_path / "fits")], capture_output=True, text=True)
    assert r.returncode == 1 and "found 3 releases" in r.stderr, r.stderr
    found = uicfit.find_tests(str(p))
    assert len(found) == 3
    r = subprocess.run([BIN, "split", str(p), "--out", str(tmp_path / "tests")], capture_output=True, text=True)
    assert r.returncode == 0 and "3 releases" in r.stderr, r.stderr
    written = r.stdout.split()
    assert [pathlib.Path(w).stem for w in written] == [f["name"] for f in found]
    again = subprocess.run([BIN, "split", str(p), "--out", str(tmp_path / "tests")], capture_output=True, text=True)
    assert again.returncode == 1 and "never overwrites" in again.stderr
    for w, name in zip(written, names):
        got, want = params(w), plain_fit(SRC / "measurements" / f"{name}.csv")
        for k in ("k", "k1", "T0", "c"):  # the same link: each test fits as its own record does
            assert abs(got[k]["value"] - want[k]["value"]) < 0.5 * want[k]["std_error"], (name, k, got[k]["value"], want[k]["value"])
