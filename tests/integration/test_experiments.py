"""Monte Carlo and sweeps: statistics, determinism, Dask, and resuming an interrupted job."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy import stats

from msrubber import InputError
from msrubber.experiments import MonteCarloConfig, parse_sweep, run_montecarlo, run_sweep, summarize

SMALL = dict(realizations=6, duration=1.0)


def test_summary_statistics_against_scipy():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1.0, 0.1, 30), rng.normal(1.05, 0.1, 30)
    per = [{"metrics": {"x": {"m": float(u)}, "y": {"m": float(v)}}} for u, v in zip(a, b)]
    summary, paired = summarize(per, ["x", "y"])
    lo, hi = stats.t.interval(0.95, 29, loc=a.mean(), scale=stats.sem(a))
    assert summary["x"]["m"]["ci95"] == pytest.approx([lo, hi])
    assert summary["x"]["m"]["std"] == pytest.approx(np.std(a, ddof=1))
    d = a - b
    lo, hi = stats.t.interval(0.95, 29, loc=d.mean(), scale=stats.sem(d))
    assert paired["x - y"]["m"]["ci95"] == pytest.approx([lo, hi])
    assert paired["x - y"]["m"]["significant"] == (lo > 0 or hi < 0)


def test_results_do_not_depend_on_workers():
    cfg = MonteCarloConfig(strategies=("passive-off", "hinf"), **SMALL)
    one = run_montecarlo(cfg, workers=1, progress=False)
    two = run_montecarlo(cfg, workers=2, progress=False)
    assert one.per_realisation == two.per_realisation
    assert one.summary == two.summary


def test_dask_local_cluster_gives_the_same_numbers():
    distributed = pytest.importorskip("distributed")
    cfg = MonteCarloConfig(strategies=("passive-off", "skyhook"), **SMALL)
    local = run_montecarlo(cfg, workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        on_dask = run_montecarlo(cfg, scheduler=cl.scheduler_address, progress=False)
    assert on_dask.per_realisation == local.per_realisation


def test_kill_and_resume(tmp_path):
    out = tmp_path / "mc"
    args = [sys.executable, "-m", "msrubber", "montecarlo", "--realizations", "150", "--strategies", "passive-off,hinf",
            "--workers", "1", "--out", str(out), "--json"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    parts = out / "parts"

    def finished():  # realisations stored so far (a part file holds a batch of them)
        n = 0
        for f in parts.glob("r*.json") if parts.exists() else ():
            try:
                n += len(json.loads(f.read_text())["results"])
            except (OSError, ValueError, KeyError):
                pass
        return n

    deadline = time.time() + 120
    while time.time() < deadline and finished() < 10:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = finished()
    assert 10 <= done_before < 150, "the job finished before it could be interrupted"
    (parts / ".r999999.json.part.json").write_text("{\"trunc")  # a half-written file is never read
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    resumed = json.loads(r.stdout)
    assert resumed["realizations"] == 150
    lines = (out / "realizations.csv").read_text().splitlines()[1:]
    assert len(lines) == 300 and len(set(lines)) == 300
    fresh = run_montecarlo(MonteCarloConfig(strategies=("passive-off", "hinf"), realizations=150), workers=2,
                           progress=False)
    assert resumed["strategies"] == json.loads(json.dumps(fresh.to_dict()))["strategies"]


def test_resume_refuses_other_arguments(tmp_path):
    run_montecarlo(MonteCarloConfig(strategies=("passive-off",), **SMALL), workers=1, progress=False, out_dir=tmp_path)
    with pytest.raises(InputError, match="other arguments"):
        run_montecarlo(MonteCarloConfig(strategies=("passive-off",), realizations=6, duration=1.0, seed=1), workers=1,
                       progress=False, out_dir=tmp_path)


def test_sweep_grid_and_outputs(tmp_path):
    grid = [parse_sweep("b-upper=0.4,0.83"), parse_sweep("layers=8:12:2")]
    res = run_sweep(MonteCarloConfig(strategies=("passive-on", "hinf"), realizations=2, duration=1.0), grid,
                    workers=1, progress=False, out_dir=tmp_path)
    assert len(res.rows) == 2 * 2 * 2 * 2
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["b-upper", "layers", "realization", "seed"]
    assert (tmp_path / "sweep_b-upper.png").exists() and (tmp_path / "sweep_layers.png").exists()
    on = {(r["b-upper"], r["layers"]): r["body_acceleration"] for r in res.rows
          if r["strategy"] == "passive-on" and r["realization"] == 0}
    assert on[(0.4, 12.0)] < on[(0.83, 12.0)]  # a lower field limit softens passive-on


@pytest.mark.parametrize("spec", ["speed=1:2:3", "alpha=1:x:3", "beta", "gq=nan"])
def test_bad_sweep_specs(spec):
    with pytest.raises(InputError):
        parse_sweep(spec)


def test_montecarlo_cli_json_keys(tmp_path):
    r = subprocess.run([sys.executable, "-m", "msrubber", "montecarlo", "--realizations", "4", "--duration", "1",
                        "--workers", "1", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["realizations"] == 4 and out["compute_time_s"] > 0
    assert set(out["strategies"]) == {"passive-on", "passive-off", "skyhook", "hinf", "active", "skyhook-continuous",
                                      "groundhook", "hybrid", "lqr"}
    assert {"weighted_body_acceleration", "vdv", "dynamic_tire_load"} <= set(out["strategies"]["hinf"])
    assert set(out["strategies"]["hinf"]["body_acceleration"]) == {"mean", "std", "ci95"}
    # the numbers are the API's for the same job, and the mean is the mean of the realisations
    api = run_montecarlo(MonteCarloConfig(strategies=tuple(out["strategies"]), realizations=4, duration=1.0),
                         workers=1, progress=False)
    for s_name, d in out["strategies"].items():
        assert d["body_acceleration"]["mean"] == pytest.approx(api.summary[s_name]["body_acceleration"]["mean"], rel=1e-12)
    per = [r["metrics"]["hinf"]["body_acceleration"] for r in api.per_realisation]
    assert out["strategies"]["hinf"]["body_acceleration"]["mean"] == pytest.approx(float(np.mean(per)), rel=1e-12)


def test_results_do_not_depend_on_the_batching(monkeypatch):
    import msrubber.experiments.execution as ex

    cfg = MonteCarloConfig(strategies=("passive-off", "skyhook"), realizations=7, duration=0.5)
    ref = run_montecarlo(cfg, workers=1, progress=False)
    real = ex._batches
    monkeypatch.setattr(ex, "_batches", lambda todo, workers: real(todo, workers, per_worker=1, largest=3))
    assert run_montecarlo(cfg, workers=2, progress=False).per_realisation == ref.per_realisation
    batches = real(list(range(23)), 2, per_worker=2, largest=4)
    assert [x for b in batches for x in b] == list(range(23)) and max(map(len, batches)) <= 4


def test_resume_reads_single_result_part_files(tmp_path):
    """Job folders of msrubber 0.1 hold one result per file (named after its task): they resume too."""
    cfg = MonteCarloConfig(strategies=("passive-off",), realizations=4, duration=0.5)
    ref = run_montecarlo(cfg, workers=1, progress=False, out_dir=tmp_path)
    parts = tmp_path / "parts"
    stored = {}
    for f in list(parts.glob("*.json")):
        stored.update(json.loads(f.read_text())["results"])
        f.unlink()
    for key, value in stored.items():
        (parts / f"{key}.json").write_text(json.dumps(value))
    (parts / "r000003.json").unlink()  # one task still to do
    again = run_montecarlo(cfg, workers=1, progress=False, out_dir=tmp_path)
    assert again.per_realisation == ref.per_realisation


def test_every_realisation_has_its_own_road():
    """Road seeds come from the job seed and the realisation index: distinct roads, distinct results."""
    from msrubber.experiments import task_seed

    seeds = {task_seed(0, i) for i in range(1000)}
    assert len(seeds) == 1000 and task_seed(0, 5) != task_seed(1, 5)
    res = run_montecarlo(MonteCarloConfig(strategies=("passive-off",), realizations=5, duration=0.5), workers=1,
                         progress=False)
    assert len({r["seed"] for r in res.per_realisation}) == 5
    values = [r["metrics"]["passive-off"]["body_acceleration"] for r in res.per_realisation]
    assert len(set(values)) == 5 and np.std(values) > 0.01 * np.mean(values)


# ----------------------------------------------------------------------------------- vehicles
VEH = dict(realizations=3, duration=1.0, strategies=("passive-on", "skyhook", "hinf"))


def test_full_car_monte_carlo_on_identical_tracks_is_the_half_car():
    """A full car on identical tracks rolls not at all and is the half car with half its body (the
    built-in half car is one side of the built-in full car): the same road seeds reach both."""
    full = run_montecarlo(MonteCarloConfig(vehicle="full", tracks="identical", **VEH), workers=1, progress=False)
    half = run_montecarlo(MonteCarloConfig(vehicle="half", **VEH), workers=1, progress=False)
    for rf, rh in zip(full.per_realisation, half.per_realisation):
        assert rf["seed"] == rh["seed"]
        for s in VEH["strategies"]:
            for m in ("body_acceleration", "pitch_acceleration", "suspension_deflection", "tire_deflection"):
                assert rf["metrics"][s][m] == pytest.approx(rh["metrics"][s][m], rel=1e-6)
            assert rf["metrics"][s]["roll_acceleration"] < 1e-9 * rf["metrics"][s]["body_acceleration"]


def test_vehicle_monte_carlo_tracks_change_the_roll():
    ind = run_montecarlo(MonteCarloConfig(vehicle="full", tracks="independent", **VEH), workers=1, progress=False)
    cor = run_montecarlo(MonteCarloConfig(vehicle="full", tracks="correlated", **VEH), workers=1, progress=False)
    roll = lambda r: np.mean([x["metrics"]["passive-on"]["roll_acceleration"] for x in r.per_realisation])  # noqa: E731
    # the coherent right track is closer to the left one than an independent track: less roll
    assert 0 < roll(cor) < roll(ind)


def test_vehicle_file_monte_carlo_cli_and_resume_covers_the_file(tmp_path):
    from msrubber.vehicle.model import CHRONO_GENERIC_CHASSIS as ch

    spec = {"type": "half", "body_mass": ch["mass"] / 2, "pitch_inertia": ch["pitch_inertia"] / 2,
            "front_distance": ch["front_distance"], "rear_distance": ch["rear_distance"]}
    f = tmp_path / "car.json"
    f.write_text(json.dumps(spec))
    out = tmp_path / "mc"
    args = [sys.executable, "-m", "msrubber", "montecarlo", "--vehicle", str(f), "--realizations", "2",
            "--duration", "0.5", "--strategies", "passive-on,hinf", "--out", str(out), "--json"]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert set(d["strategies"]["hinf"]) >= {"body_acceleration", "pitch_acceleration", "vibration_total_value"}
    half = run_montecarlo(MonteCarloConfig(vehicle="half", realizations=2, duration=0.5,
                                           strategies=("passive-on", "hinf")), workers=1, progress=False)
    assert d["strategies"]["hinf"]["body_acceleration"]["mean"] == pytest.approx(
        half.summary["hinf"]["body_acceleration"]["mean"], rel=1e-9)
    spec["body_mass"] *= 1.1  # the same command on a changed file is another job
    f.write_text(json.dumps(spec))
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("kw, match", [
    (dict(vehicle="full", K=(1.0, 2.0, 3.0)), "K ="),
    (dict(vehicle="half", tracks="diagonal"), "tracks"),
    (dict(vehicle="half", seat=(1.0, float("nan"))), "seat"),
    (dict(vehicle="half", layers=5), "layers"),
    (dict(vehicle="bus"), "bus"),
    (dict(vehicle=3), "vehicle"),
])
def test_bad_vehicle_configs(kw, match):
    from msrubber import MSRubberError

    with pytest.raises(MSRubberError, match=match):
        MonteCarloConfig(realizations=2, duration=0.5, **kw)


def test_vehicle_sweep_rows(tmp_path):
    res = run_sweep(MonteCarloConfig(vehicle="half", realizations=2, duration=0.5, strategies=("passive-on",)),
                    [("speed-kmh", [40.0, 80.0])], workers=1, progress=False, out_dir=tmp_path / "sw")
    assert len(res.rows) == 4 and {"pitch_acceleration", "speed-kmh"} <= set(res.rows[0])
    assert (tmp_path / "sw" / "sweep.csv").exists()


def test_vehicle_gain_flat_or_full_is_the_same_job():
    """A designed gain arrives flattened (m * 2m numbers); the job stores it as the m x 2m matrix, and a
    block-diagonal matrix of the paper's K is the paper's K at every corner."""
    k1, k2 = 8945.9, 2952.2
    full = [[k1, k2, 0.0, 0.0], [0.0, 0.0, k1, k2]]
    flat = MonteCarloConfig(vehicle="half", realizations=2, duration=0.3, strategies=("hinf",),
                            K=[x for row in full for x in row])
    assert np.shape(flat.K) == (2, 4) and flat.to_dict()["K"] == full
    a = run_montecarlo(flat, workers=1, progress=False)
    b = run_montecarlo(MonteCarloConfig(vehicle="half", realizations=2, duration=0.3, strategies=("hinf",)),
                       workers=1, progress=False)
    assert a.per_realisation == b.per_realisation


def test_montecarlo_with_a_fixed_strategy_for_one_device(tmp_path):
    """montecarlo --device-strategy rear=passive-off: each realisation equals the vehicle simulation with
    that device fixed, on the same road; the quarter car and whole-car laws refuse it before any work."""
    import json as _json

    from msrubber.experiments import MonteCarloConfig
    from msrubber.experiments.execution import task_seed
    from msrubber.roads import random_road
    from msrubber.simulation.vehicle import VehicleSimulation
    from tests.fuzz._cli import invoke

    code, out, err = invoke(["montecarlo", "--vehicle", "half", "--strategies", "skyhook,passive-on", "--realizations",
                             "2", "--duration", "0.4", "--device-strategy", "rear=passive-off", "--workers", "1",
                             "--seed", "5", "--json"], tmp_path)
    assert code == 0, err
    mc = _json.loads(out)["strategies"]
    accs = []
    for i in range(2):
        road = random_road(64e-6, 60 / 3.6, duration=0.4, dt=1e-3, seed=task_seed(5, i))
        accs.append(VehicleSimulation("half", "skyhook", road, speed=60 / 3.6,
                                      device_strategies={"rear": "passive-off"}).run().metrics["body_acceleration"])
    assert mc["skyhook"]["body_acceleration"]["mean"] == pytest.approx(np.mean(accs), rel=1e-12)
    for args, words in ((["--device-strategy", "rear=passive-off"], "half or full car"),
                        (["--vehicle", "half", "--strategies", "lqr", "--device-strategy", "rear=passive-off"],
                         "whole vehicle"),
                        (["--vehicle", "half", "--device-strategy", "middle=passive-off"], "middle")):
        code, _, err = invoke(["montecarlo", "--realizations", "2", "--duration", "0.2", "--workers", "1", *args],
                              tmp_path)
        assert code == 2 and words in err, err
    with pytest.raises(Exception, match="half or full car"):
        MonteCarloConfig(realizations=2, device_strategies={"rear": "passive-off"})


def test_sweep_redesign_decentralised_equals_montecarlo(tmp_path):
    """sweep --param alpha=4 --gain decentralised redesigns the half car's decentralised gain: the same
    numbers as montecarlo --gain decentralised (alpha 4 is the default) on the same roads."""
    import csv as _csv

    from tests.fuzz._cli import invoke

    common = ["--vehicle", "half", "--strategies", "hinf", "--realizations", "2", "--duration", "0.3", "--workers",
              "1", "--gain", "decentralised", "--seed", "2"]
    code, out, err = invoke(["montecarlo", *common, "--json"], tmp_path)
    assert code == 0, err
    mc = json.loads(out)["strategies"]["hinf"]["body_acceleration"]["mean"]
    code, _, err = invoke(["sweep", "--param", "alpha=4", *common, "--out", "sw", "-q"], tmp_path)
    assert code == 0, err
    rows = list(_csv.DictReader((tmp_path / "sw" / "sweep.csv").read_text().splitlines()))
    vals = [float(r["body_acceleration"]) for r in rows if r["strategy"] == "hinf"]
    assert np.mean(vals) == pytest.approx(mc, rel=1e-12)
