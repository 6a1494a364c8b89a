"""Issue 47: the registry's queries from Python return the CLI's rows (`uicfit registry ... --json`)."""
import json
import os
import pathlib
import subprocess

import pytest

import uicfit

SRC = pathlib.Path(os.environ["UICFIT_SOURCE_DIR"])
BIN = os.environ["UICFIT_BINARY"]
WAGON = "31 80 2744 123-3"


def cli(*args):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_the_registry_from_python_equals_the_cli(tmp_path):
    meas = SRC / "measurements"
    cli("fit", "--quiet", "--out", str(tmp_path / "fits"), str(meas / "lat-empty-decay-01.csv"), str(meas / "lat-empty-decay-02.csv"))
    db = str(tmp_path / "fleet.db")
    cli("registry", "init", db)
    cli("registry", "add", db, str(tmp_path / "fits/lat-empty-decay-01.json"), "--wagon", WAGON, "--position", "2R", "--date", "2024-11-03")
    R = uicfit.Registry(db)
    new = R.add(str(tmp_path / "fits/lat-empty-decay-02.json"), WAGON, "2R", date="2026-11-03", rig="Rig A")
    assert new == 2
    assert R.list(wagon=WAGON) == json.loads(cli("registry", "list", db, "--wagon", WAGON, "--json"))
    assert R.list(date_from="2025-01-01") == json.loads(cli("registry", "list", db, "--from", "2025-01-01", "--json"))
    trend = R.trend(WAGON, "2R", "lateral")
    assert [r["date"] for r in trend] == ["2024-11-03", "2026-11-03"]
    assert [r["current"] for r in trend] == [False, True]
    assert R.current(WAGON)[0]["id"] == new
    assert R.check() == []
    assert R.stored_json(1) == json.loads((tmp_path / "fits/lat-empty-decay-01.json").read_text())
    with pytest.raises(uicfit.Error, match="self-check digit"):
        R.list(wagon="31 80 2744 123-4")
    with pytest.raises(uicfit.Error, match="no registry here"):
        uicfit.Registry(str(tmp_path / "missing.db"))
