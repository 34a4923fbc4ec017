"""The ``msrubber inverse-check`` and ``msrubber inverse`` commands."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from msrubber import MSRubber, get_parameter_set


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "msrubber", *args], capture_output=True, text=True, cwd=cwd)


def test_inverse_check_json_and_plot(tmp_path):
    png = tmp_path / "fig6.png"
    r = run("inverse-check", "--seed", "1", "--json", "--plot", str(png))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("field_rms_error_T", "stress_relative_rms_error", "fraction_saturated"):
        assert key in out
    assert out["stress_relative_rms_error"] <= 1e-3
    assert set(out["runs"]) == {"teacher_forced", "closed_loop"}
    assert png.read_bytes()[:4] == b"\x89PNG"
    again = json.loads(run("inverse-check", "--seed", "1", "--json").stdout)
    assert again == out  # reproducible


def test_inverse_round_trip(tmp_path):
    m = MSRubber(get_parameter_set("wang2021-round3"))
    t = np.arange(1, 501) * 1e-3
    g = 0.02 * np.sin(2 * np.pi * 5 * t)
    B = 0.4 + 0.3 * np.sin(2 * np.pi * 3 * t)
    tau, _ = m.simulate(g, B, 1e-3)
    inp = tmp_path / "in.csv"
    inp.write_text("# a history\ntime_s,strain,target_stress_Pa,extra\n" +
                   "".join(f"{a:.17g},{b:.17g},{c:.17g},x\n" for a, b, c in zip(t, g, tau)))
    out = tmp_path / "out.csv"
    r = run("inverse", "--input", str(inp), "--out", str(out))
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert list(data.dtype.names) == ["time_s", "strain", "target_stress_Pa", "field_T", "stress_Pa", "saturated"]
    ok = data["saturated"] == 0
    assert ok.mean() > 0.95
    assert np.max(np.abs(data["stress_Pa"][ok] - tau[ok])) < 2.0


@pytest.mark.parametrize("content, needle", [
    ("time_s,strain\n0.001,0.1\n", "missing column(s) target_stress_Pa"),
    ("time_s,strain,target_stress_Pa\n0.001,abc,1\n0.002,0,1\n", "line 2, column strain"),
    ("time_s,strain,target_stress_Pa\n0.001,0.1,nan\n0.002,0,1\n", "not finite"),
    ("", "empty"),
    ("time_s,strain,target_stress_Pa\n0.002,0.1,1\n0.001,0,1\n", "must increase"),
])
def test_inverse_bad_csv(tmp_path, content, needle):
    inp = tmp_path / "in.csv"
    inp.write_text(content)
    out = tmp_path / "out.csv"
    r = run("inverse", "--input", str(inp), "--out", str(out))
    assert r.returncode == 2 and needle in r.stderr
    assert r.stderr.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("args", [("--b-lower", "0.5", "--b-upper", "0.2"), ("--b-lower", "-0.1"), ("--dt", "0")])
def test_inverse_check_bad_bounds(args):
    r = run("inverse-check", *args)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
