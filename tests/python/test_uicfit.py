"""The Python module against the CLI: the same fits to the bit, the same rig traces, errors that
name file and line, the GIL released during long calls, and the guide's example (docs/libraries.md)."""
import json
import os
import pathlib
import re
import sys
import subprocess
import tempfile
import threading
import time

import numpy as np
import pytest

import uicfit

SRC = pathlib.Path(os.environ["UICFIT_SOURCE_DIR"])
BIN = os.environ["UICFIT_BINARY"]
BUNDLED = sorted((SRC / "measurements").glob("*.csv"))
VARYING = {"seconds"}  # wall time of the fit


def strip(d):
    return {k: v for k, v in d.items() if k not in VARYING}


def test_fit_of_every_bundled_recording_equals_the_cli_json_to_the_bit(tmp_path):
    subprocess.run([BIN, "fit", *map(str, BUNDLED), "--out", str(tmp_path), "--quiet"], check=False, capture_output=True)
    results = uicfit.fit([str(p) for p in BUNDLED])
    assert len(results) == len(BUNDLED)
    for p, r in zip(BUNDLED, results):
        cli = json.loads((tmp_path / (p.stem + ".json")).read_text())
        assert strip(r) == strip(cli), p.name


def test_the_element_choice_equals_the_cli(tmp_path):
    worn = SRC / "measurements" / "lat-empty-decay-worn.csv"
    subprocess.run([BIN, "fit", str(worn), "--element", "auto", "--out", str(tmp_path), "--quiet"], check=True, capture_output=True)
    cli = json.loads((tmp_path / "lat-empty-decay-worn.json").read_text())
    r = uicfit.fit([str(worn)], element="auto")[0]
    assert strip(r) == strip(cli)
    assert r["element"] == r["model_selection"]["chosen"] != "coulomb"
    with pytest.raises(uicfit.Error, match="sliders:N"):
        uicfit.fit([str(worn)], element="sliders:9")


def test_rig_simulation_equals_the_cli_csv(tmp_path):
    out = tmp_path / "rig.csv"
    subprocess.run([BIN, "rig", "simulate", "--mass", "3391", "--k", "2e5", "--k1", "1.5e6", "--T0", "2000", "--c", "800",
                    "--x0", "0.05", "--duration", "4", "--rate", "200", "--out", str(out)], check=True, capture_output=True)
    cli = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    py = uicfit.simulate_rig(3391, 2e5, 1.5e6, 2000, 800, 0.05, 4.0, 200.0)
    for c in ("t", "x", "v", "F", "f"):
        assert np.array_equal(py[c], cli[c].astype(float)), c  # shortest round-trip decimals: the same doubles
    code = {"stick": 0.0, "slip+": 1.0, "slip-": -1.0}
    assert np.array_equal(py["phase"], np.array([code[p] for p in cli["phase"]]))


def test_bad_input_raises_an_error_naming_file_and_line(tmp_path):
    (tmp_path / "bad.csv").write_text("t,x\n0,1\n0.01,oops\n")
    (tmp_path / "bad.toml").write_text('[test]\nname = "bad"\nkind = "decay"\ndirection = "lateral"\n\n[rig]\nmass = 100.0\n\n'
                                       '[channels]\ntime = "t"\ndisplacement = "x"\n\n[units]\ntime = "s"\ndisplacement = "m"\n')
    with pytest.raises(uicfit.Error) as e:
        uicfit.read_measurement(str(tmp_path / "bad.csv"))
    assert re.search(r"bad\.csv:3\b", str(e.value)), str(e.value)  # file and line
    with pytest.raises(uicfit.Error):
        uicfit.fit([str(SRC / "measurements" / "lat-empty-decay-01.csv")], fix=["q=1"])


def test_the_gil_is_released_during_a_fit():
    # Ticks counted only between the fit's call and its return: with the GIL held in C++ the
    # counting thread could not run then (it would get at most the switch interval's worth
    # before the call), so a few ticks would be all; released, it counts all through the fit.
    ticks = []
    started = threading.Event()
    done = threading.Event()

    def count():
        started.set()
        while not done.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    started.wait()
    # The counter's own rate, the main thread asleep (GIL free): ticks per second.
    n0 = len(ticks)
    time.sleep(0.1)
    rate = (len(ticks) - n0) / 0.1
    before = len(ticks)
    t0 = time.perf_counter()
    uicfit.fit([str(p) for p in BUNDLED[:3]], threads=1, intervals="profile")  # one call of about 0.4 s
    seconds = time.perf_counter() - t0
    during = len(ticks) - before
    done.set()
    t.join()
    assert seconds > 0.1, seconds  # long enough to tell
    # Released, the counter runs through the fit at about its rate; held, it gets at most one
    # switch interval (5 ms) of the fit's seconds.
    assert during > 0.25 * rate * seconds, (during, rate, seconds)


def test_the_readme_python_example_runs(tmp_path):
    text = (SRC / "docs" / "libraries.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    (tmp_path / "measurements").symlink_to(SRC / "measurements")
    env = dict(os.environ, MPLBACKEND="Agg")
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, timeout=120)
    assert (tmp_path / "decay.png").stat().st_size > 10000


def test_critical_speed_equals_the_cli(tmp_path):
    args = dict(from_kmh=80, to_kmh=40, step_kmh=20, step_duration_s=6, decel_kmh_s=10, settle_s=2, threads=2, threshold_mm=0.5)
    params = str(SRC / "params" / "hbbills311-h2o.toml")
    subprocess.run([BIN, "wagon", "critical-speed", "--params", params, "--from", "80", "--to", "40", "--step", "20",
                    "--step-duration", "6", "--decel", "10", "--settle", "2", "--threads", "2", "--threshold", "0.5",
                    "--out", str(tmp_path)], check=True, capture_output=True)
    cli = json.loads((tmp_path / "critical-speed.json").read_text())
    py = uicfit.critical_speed(params, **args)
    assert py["steps"] == cli["steps"]
    assert py["bracket_kmh"] == cli["bracket_kmh"] and py["verdict"] == cli["verdict"]
    assert py["ramp_critical_kmh"] == cli["ramp_critical_kmh"]


def test_contact_table_is_mirror_symmetric_and_shares_sum_to_one():
    t = uicfit.contact_table(str(SRC / "params" / "hbbills311-empty.toml"))
    n = len(t["y"])
    assert np.array_equal(t["roll"], -t["roll"][::-1])
    assert np.array_equal(t["right_p1_r"], t["left_p1_r"][::-1])
    for w in ("right", "left"):
        assert np.allclose(t[w + "_p1_share"] + t[w + "_p2_share"], 1.0, atol=1e-12)
    assert n == 281 and t["y"][0] == -0.014


def test_arrays_come_out_without_copies():
    m = uicfit.read_measurement(str(SRC / "measurements" / "lat-empty-decay-01.csv"))
    tr = uicfit.simulate_rig(3391, 2e5, 1.5e6, 2000, 800, 0.05, 2.0, 200.0)
    for a in (m["t"], m["x"], tr["x"], tr["F"]):
        # A view of the C++ result's own storage, kept alive by the capsule it points to.
        assert not a.flags.owndata
        assert a.base is not None and type(a.base).__name__ == "PyCapsule"
        assert a.dtype == np.float64 and a.flags.c_contiguous


def test_exception_types_carry_the_place(tmp_path):
    with pytest.raises(uicfit.InputError) as e:
        uicfit.read_measurement(str(SRC / "measurements" / "nowhere.csv"))
    assert isinstance(e.value, uicfit.Error) and isinstance(e.value, ValueError) and isinstance(e.value, RuntimeError)
    assert e.value.file.endswith("nowhere.toml") or e.value.file.endswith("nowhere.csv"), e.value.file
    assert e.value.line is None
    bad = tmp_path / "bad.toml"
    bad.write_text((SRC / "measurements" / "lat-empty-decay-01.toml").read_text().replace("mass = ", "mass = -", 1))
    (tmp_path / "bad.csv").write_bytes((SRC / "measurements" / "lat-empty-decay-01.csv").read_bytes())
    with pytest.raises(uicfit.InputError) as e:
        uicfit.read_measurement(str(bad))
    # The place as documented: numbers for line and column, the key by name.
    assert isinstance(e.value.line, int) and isinstance(e.value.column, int), (e.value.line, e.value.column)
    assert e.value.key == "rig.mass", e.value.key
    assert "key 'rig.mass'" in str(e.value)
    with pytest.raises(uicfit.Error) as e:
        uicfit.fit([str(SRC / "measurements" / "lat-empty-decay-01.csv")], fix=["q=1"])
    assert not isinstance(e.value, uicfit.InputError)  # a bad option has no file
    assert issubclass(uicfit.NumericalError, uicfit.Error)


def test_no_solver_log_lines_unless_asked(capfd):
    # c = 1e7 N s/m overdamps every phase: Ceres logs "Terminating: Residual and Jacobian
    # evaluation failed." through glog, which must not reach stderr at the default verbosity.
    m = uicfit.read_measurement(str(SRC / "measurements" / "lat-empty-decay-01.csv"))
    with pytest.raises(uicfit.NumericalError) as e:
        uicfit.fit_arrays(m["t"], m["x"], m["mass"], start=["c=1e7"], starts=1)
    assert "Residual and Jacobian evaluation failed" in str(e.value)
    err = capfd.readouterr().err
    assert "InitGoogleLogging" not in err and "trust_region_minimizer" not in err, err
    uicfit.set_verbosity(1)
    try:
        with pytest.raises(uicfit.NumericalError):
            uicfit.fit_arrays(m["t"], m["x"], m["mass"], start=["c=1e7"], starts=1)
        assert "trust_region_minimizer" in capfd.readouterr().err
    finally:
        uicfit.set_verbosity(0)
    with pytest.raises(uicfit.Error):
        uicfit.set_verbosity(3)


def test_fit_arrays_takes_the_cli_options():
    # The bounds, start, fix and iteration options of the CLI reach the fit of arrays.
    m = uicfit.read_measurement(str(SRC / "measurements" / "lat-empty-decay-02.csv"))
    free = uicfit.fit_arrays(m["t"], m["x"], m["mass"], starts=2)
    k = free["parameters"]["k"]["value"]
    hi = 0.98 * k
    b = uicfit.fit_arrays(m["t"], m["x"], m["mass"], starts=2, bound=[f"k=1e5:{hi}"])
    kb = b["parameters"]["k"]
    assert kb["value"] <= hi * (1 + 1e-9) and "k" in b["active_bounds"], b["active_bounds"]
    f = uicfit.fit_arrays(m["t"], m["x"], m["mass"], starts=1, fix=["c=0"], max_iterations=1)
    assert f["parameters"]["c"]["fixed"]
    assert not f["converged"]  # one iteration is not convergence
    with pytest.raises(uicfit.Error):
        uicfit.fit_arrays(m["t"], m["x"], m["mass"], start=["q=1"])


def test_fit_from_arrays_equals_the_fit_of_the_file():
    p = SRC / "measurements" / "lat-empty-decay-02.csv"
    m = uicfit.read_measurement(str(p))
    a = uicfit.fit_arrays(m["t"], m["x"], m["mass"], name=m["name"])
    f = uicfit.fit([str(p)])[0]
    for k in ("k", "k1", "T0", "c"):
        assert a["parameters"][k] == f["parameters"][k], k  # to the bit
    assert a["sources"][0]["csv"] == ""
    with pytest.raises(uicfit.Error):
        uicfit.fit_arrays(m["t"][:10], m["x"][:10], 3391.0)


def test_profiles_as_devices_write_them():
    fmt = SRC / "tests" / "data" / "contact" / "formats"
    w = uicfit.read_profile(str(fmt / "Car7216_0001r.whl"), "wheel")
    # The flange tip of the file, (X, Y) = (15.8950, 27.8119) mm, at y = 70 mm - X.
    i = int(w["z_mm"].argmax())
    assert abs(w["y_mm"][i] - (70.0 - 15.8950)) < 1e-9
    assert any("y = 70 mm - X" in n for n in w["notes"])
    r = uicfit.read_profile(str(fmt / "MBench_UIC60_v3.prr"), "rail")
    assert any("canted 1:40" in n for n in r["notes"])
    with pytest.raises(uicfit.Error, match="rail profile given as the wheel"):
        uicfit.read_profile(str(fmt / "MBench_UIC60_v3.prr"), "wheel")


def test_a_measurement_says_how_it_was_read():
    m = uicfit.read_measurement(str(SRC / "measurements" / "lat-empty-forced-01.csv"))
    assert m["format"][0].startswith("text: delimiter ';'")


def test_an_hdf5_trace_reads_back_with_h5py_and_its_units(tmp_path):
    """wagon run --hdf5: every trace column a dataset under /trace with its SI unit, the values the
    CSV's (h5py, an independent reader)."""
    h5py = pytest.importorskip("h5py")
    csv, h5 = tmp_path / "run.csv", tmp_path / "run.h5"
    subprocess.run([BIN, "wagon", "run", "--params", str(SRC / "params" / "hbbills311-empty.toml"), "--speed", "80", "--duration", "4",
                    "--settle", "1", "--y0", "3", "--out", str(csv), "--hdf5", str(h5)], check=True, capture_output=True)
    header = csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    with h5py.File(h5, "r") as f:
        assert f.attrs["params"].decode() if isinstance(f.attrs["params"], bytes) else f.attrs["params"]
        g = f["trace"]
        assert sorted(g.keys()) == sorted(header)
        def unit(name):
            u = g[name].attrs["unit"]
            return u.decode() if isinstance(u, bytes) else str(u)
        for i, name in enumerate(header):
            assert unit(name), name
            np.testing.assert_allclose(g[name][()], data[:, i], rtol=1e-15, atol=0, err_msg=name)
        expected = {"t": "s", "s": "m", "V": "m/s", "ws_u_1": "m", "roll": "rad", "Q_1L": "N", "YQ_2R": "-", "acc_y_1": "m/s^2",
                    "xi_x_1L": "-", "Fx_1R": "N", "Tgamma_2L": "N", "phase_lat_3": "-"}
        for name, u in expected.items():
            assert unit(name) == u, (name, unit(name))
    # The wear number is what its creepages and forces say: T gamma >= |Fx xi_x + F_eta xi_eta| of
    # the wheel's resultants is not an identity with two points, but on the tread (one point) it is.
    col = {n: data[:, i] for i, n in enumerate(header)}
    one_point = col["delta_1L"] < 0.1
    lhs = col["Tgamma_1L"][one_point]
    rhs = np.abs(col["Fx_1L"] * col["xi_x_1L"] + col["F_eta_1L"] * col["xi_eta_1L"])[one_point]
    assert one_point.sum() > 10
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-9)


def test_wagon_run_on_curves_and_irregular_track_equals_the_cli(tmp_path):
    """wagon_run with summary=True: a curve with transitions on random track gives the CLI's trace
    and its EN 14363 and quasi-static values to the bit; a constant curve and tangent track too."""
    params = str(SRC / "params" / "hbbills311-empty.toml")
    subprocess.run([BIN, "wagon", "curve", "--params", params, "--radius", "500", "--cant", "100", "--speed", "95",
                    "--transition", "40", "--curve-length", "80", "--irregularity", "random", "--vertical", "random",
                    "--cross-level", "random", "--seed", "7", "--out", str(tmp_path / "c")], check=True, capture_output=True)
    cli = json.loads((tmp_path / "c" / "curve.json").read_text())
    py = uicfit.wagon_run(params, 95, radius_m=500, cant_mm=100, transition_m=40, curve_length_m=80, irregularity="random", seed=7,
                          summary=True)
    assert py["curve"]["verdict"] == cli["verdict"]
    assert py["summary"]["passed"] == cli["en14363"]["passed"]
    assert py["summary"]["YQ_2m"] == cli["en14363"]["YQ_2m"]
    assert py["summary"]["Tgamma_mean_N"] == cli["en14363"]["Tgamma_mean_N"]
    assert py["curve"]["Y_qst_kN"] == cli["curve"]["Y_qst_kN"]
    assert py["curve"]["zone"] == cli["curve"]["zone"] == 3
    trace = np.loadtxt(tmp_path / "c" / "curve.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "c" / "curve.csv").read_text().splitlines()[0].split(",")
    np.testing.assert_array_equal(py["trace"]["ws_u_1"], trace[:, header.index("ws_u_1")])
    # A constant curve as 'wagon run --track curve', and the plain trace without summary.
    subprocess.run([BIN, "wagon", "run", "--params", params, "--speed", "70", "--duration", "6", "--track", "curve", "--radius", "-600",
                    "--cant", "80", "--irregularity", "random", "--vertical", "random", "--cross-level", "random", "--seed", "3", "--out", str(tmp_path / "r.csv")], check=True, capture_output=True)
    run = json.loads((tmp_path / "r.json").read_text())
    py = uicfit.wagon_run(params, 70, duration=6, radius_m=-600, cant_mm=80, irregularity="random", seed=3, summary=True)
    assert py["summary"]["verdict"] == run["verdict"]
    assert py["summary"]["Q_p0.15_kN"] == run["en14363"]["Q_p0.15_kN"]
    assert "curve" not in py
    plain = uicfit.wagon_run(params, 70, duration=2)
    assert set(plain) >= {"t", "ws_u_1", "Tgamma_1L"}
    with pytest.raises(uicfit.Error, match="irregularity 'bumpy'"):
        uicfit.wagon_run(params, 70, duration=2, irregularity="bumpy")


def test_check_parameters_equals_the_cli(tmp_path):
    """uicfit.check_parameters is `uicfit params check --json`; the old loaded set is caught."""
    path = str(SRC / "params" / "hbbills311-h2o.toml")
    cli = json.loads(subprocess.run([BIN, "params", "check", "--json", path], check=True, capture_output=True, text=True).stdout)
    assert uicfit.check_parameters(path) == cli[path]
    assert cli[path]["warnings"] == 0
    old = (SRC / "params" / "hbbills311-h2o.toml").read_text().replace("\nk = 968000.0 ", "\nk = 400000.0 ")
    (tmp_path / "old.toml").write_text(old)
    r = uicfit.check_parameters(str(tmp_path / "old.toml"))
    assert r["warnings"] == 1
    assert [f["check"] for f in r["findings"] if f["verdict"] == "warning"] == ["suspension.longitudinal.k against N / pendulum_length"]


def test_design_equals_the_cli():
    """uicfit.design is `uicfit design --json`: the worked example of docs/design.md, its plan and refusals."""
    link = "k=207951,k1=1550050,T0=2049.6,c=850.14"  # the bundled empty link (fits/lat-empty-decay-joint.json)
    decays = ["10@8", "6@8", "4@8", "3@8", "2@8", "1@8"]
    args = [BIN, "design", "--link", link, "--mass", "3391", "--noise", "0.068", "--target", "T0=1%,k1=5%,k=5%", "--json"]
    for d in decays:
        args += ["--decay", d]
    cli = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
    py = uicfit.design(link, decays=decays, target="T0=1%,k1=5%,k=5%", mass=3391, noise_mm=0.068)
    assert py == cli
    assert py["targets_met"] and py["plan"]["tests"] == ["10@8", "4@8"]
    assert py["candidates"][5]["identifiable"] == {"k": False, "k1": False, "T0": False, "c": True}
    with pytest.raises(uicfit.Error, match="PULL_OUT_MM@RECORD_S"):
        uicfit.design(link, decays=["48"], mass=3391, noise_mm=0.068)
