"""The ``msrubber fit`` and ``msrubber synth-data`` commands."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "msrubber", *args], capture_output=True, text=True, cwd=cwd)


def test_synth_then_fit(tmp_path):
    data = tmp_path / "d.csv"
    r = run("synth-data", "--params", "wang2021-round3", "--noise", "0.02", "--seed", "0", "--out", str(data))
    assert r.returncode == 0, r.stderr
    assert data.read_text().startswith("# SYNTHETIC DATA")
    out, plots, report = tmp_path / "p.json", tmp_path / "plots", tmp_path / "report.md"
    r = run("fit", str(data), "--out", str(out), "--plot", str(plots), "--report", str(report), "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert set(res["relative_error_percent"]) == {"round1", "round2", "round3", "joint"}
    assert set(res["parameters"]) == set(res["standard_errors"])
    assert json.loads(out.read_text())["G3"] == res["parameters"]["G3"]
    assert (plots / "fit_all_fields.png").exists() and (plots / "fit_zero_field.png").exists()
    assert (plots / "residuals.csv").read_text().startswith("strain_amplitude,field_T,frequency_Hz,residual_real_Pa")
    assert "| joint |" in report.read_text()
    r = run("modulus", "--params", str(out), "--strain", "0.05", "--field", "0.34", "--frequency", "10", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["magnitude_Pa"] > 0


def test_fit_shipped_name_json_keys(tmp_path):
    r = run("fit", "wang2021-synthetic", "--out", str(tmp_path / "p.json"), "--json", "--no-joint", "--starts", "2")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    for key in ("parameters", "standard_errors", "relative_error_percent"):
        assert key in res


@pytest.mark.parametrize("body", ["", "strain_amplitude,field_T\n0.01,0\n",
                                  "strain_amplitude,field_T,frequency_Hz,modulus_Pa,loss_factor\n0.01,0,1,1e5,nan\n"])
def test_fit_bad_data_writes_nothing(tmp_path, body):
    data = tmp_path / "d.csv"
    data.write_text(body)
    out = tmp_path / "p.json"
    r = run("fit", str(data), "--out", str(out))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and str(data) in r.stderr
    assert not out.exists()


def test_synth_bad_noise(tmp_path):
    r = run("synth-data", "--noise", "-1", "--out", str(tmp_path / "x.csv"))
    assert r.returncode == 2 and not (tmp_path / "x.csv").exists()
