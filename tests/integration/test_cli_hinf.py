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


def _write_plant(path, **car):
    from dataclasses import replace

    from msrubber.vehicle import WANG2021_QUARTER_CAR

    m = {k: v.tolist() for k, v in hinf_plant_matrices(car=replace(WANG2021_QUARTER_CAR, **car)).items()}
    path.write_text(json.dumps(m))
    return str(path)


def test_several_plants_and_a_structure(tmp_path):
    """--plant twice: gamma is the largest of gammas, K one gain; --structure keeps the fixed entry."""
    from msrubber.control import closed_loop_hinf_norm, load_plant

    a = _write_plant(tmp_path / "light.json", m_s=200.0)
    b = _write_plant(tmp_path / "heavy.json", m_s=450.0)
    st = tmp_path / "structure.json"
    st.write_text(json.dumps({"mask": [[1, 1]], "fixed": [[0, 0]]}))
    r = run("hinf", "--plant", a, "--plant", b, "--structure", str(st), "--max-iter", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("gamma", "gammas", "K", "full_order_gamma", "structure"):
        assert key in out
    assert len(out["gammas"]) == 2 and out["gamma"] == max(out["gammas"])
    for path, g in zip((a, b), out["gammas"]):
        assert closed_loop_hinf_norm(load_plant(path), [out["K"]]).norm == pytest.approx(g, rel=1e-6)
    assert out["full_order_gamma"] is None  # the quarter car measures no noise: a singular problem
    st.write_text(json.dumps([[0, 1]]))
    r = run("hinf", "--plant", a, "--structure", str(st), "--max-iter", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["K"][0] == 0.0 and out["structure"]["mask"] == [[0, 1]]


@pytest.mark.parametrize("content, needle", [
    ([[1, 1, 1]], "does not match the gain K"),
    ([[1, 0.5]], "use 1 for a free entry"),
    ({"mask": [[1, 1]], "fixed": [[2.0, 0.0]]}, "the entry is free"),
    ("free", "expected a nested list"),
])
def test_bad_structure_exit_2_one_line(tmp_path, content, needle):
    st = tmp_path / "structure.json"
    st.write_text(json.dumps(content))
    r = run("hinf", "--structure", str(st), "--json")
    assert r.returncode == 2 and needle in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and r.stdout == ""


def test_plants_of_different_gain_shapes_exit_2(tmp_path):
    a = _write_plant(tmp_path / "a.json")
    m = {k: v.tolist() for k, v in hinf_plant_matrices(measure=("body-velocity",)).items()}
    b = tmp_path / "b.json"
    b.write_text(json.dumps(m))
    r = run("hinf", "--plant", a, "--plant", str(b), "--json")
    assert r.returncode == 2 and "same as plant 0" in r.stderr and r.stdout == ""
