"""The ``msrubber hinf`` command."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from msrubber.vehicle import hinf_plant_matrices


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "msrubber", *args], capture_output=True, text=True, cwd=cwd)


def test_quarter_car_json_keys_and_files(tmp_path):
    png, csv = tmp_path / "fig8.png", tmp_path / "fig8.csv"
    r = run("hinf", "--alpha", "4", "--beta", "10", "--json", "--plot", str(png), "--csv", str(csv))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("gamma", "K", "stable", "lmi_gamma", "iterations", "measured", "paper_K_norm"):
        assert key in out
    assert out["gamma"] <= 8.441 and out["stable"] is True
    assert len(out["K"]) == 2 and out["measured"] == ["tire-deflection", "body-velocity"]
    assert out["paper_K_norm"] == pytest.approx(8.4728, rel=1e-3)
    assert png.read_bytes()[:4] == b"\x89PNG"
    header = [l for l in csv.read_text().splitlines() if not l.startswith("#")][0]
    assert header.startswith("frequency_Hz,open_body_acceleration,closed_body_acceleration")


def test_plant_file(tmp_path):
    m = {k: v.tolist() for k, v in hinf_plant_matrices().items() if k not in ("Dzw", "Dyw")}  # missing D = 0
    f = tmp_path / "plant.json"
    f.write_text(json.dumps(m))
    r = run("hinf", "--plant", str(f), "--json", "--no-refine")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert "measured" not in out and np.isfinite(out["gamma"]) and out["stable"]


@pytest.mark.parametrize("plant, needle", [
    ({"A": [[1.0, 0.0], [0.0, -1.0]], "Bw": [[1.0], [1.0]], "Bu": [[0.0], [1.0]], "Cz": [[1.0, 1.0]], "Cy": [[1.0, 1.0]]},
     "not controllable"),
    ({"A": [[1.0, 0.0], [0.0, -1.0]], "Bw": [[1.0], [1.0], [1.0]], "Bu": [[0.0], [1.0]], "Cz": [[1.0, 1.0]], "Cy": [[1.0, 1.0]]},
     "Bw must have 2 rows"),
    ({"A": [[1.0]], "Bu": [[1.0]], "Cz": [[1.0]], "Cy": [[1.0]]}, "missing matrix 'Bw'"),
])
def test_bad_plants_exit_2_one_line(tmp_path, plant, needle):
    f = tmp_path / "plant.json"
    f.write_text(json.dumps(plant))
    r = run("hinf", "--plant", str(f), "--json")
    assert r.returncode == 2 and needle in r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and r.stdout == ""
