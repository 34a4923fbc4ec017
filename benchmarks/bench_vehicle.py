"""Vehicle simulation speed: the one engine on the quarter, half and full car, against the quarter-car
kernel that it replaced and against the same engine run as plain Python (numba disabled, in a child
process), all in one run.

Targets (issue 27, goal 6): the quarter car through the one engine at most 1.10x the quarter-car kernel of
the last commit before the redesign (:data:`BASELINE`), for every one of the nine strategies; (issue 14)
the full car with the hinf strategy and the robust inverse at most 5 us per step.

The quarter-car comparison runs ``Simulation(...).run()`` (the same code, which in the baseline reached
the old kernel and here reaches the engine) in child processes, one on this checkout and one on a git
worktree of the baseline, alternated, and takes the median of the per-pair ratios (the machine's speed
drifts by tens of percent within a minute; a ratio of two medians taken minutes apart is not a
measurement). Times are the kernels' own (``compute_time_s``), without the Python set-up of a run.

Run: ``python benchmarks/bench_vehicle.py [--against REV]``. Reports microseconds per step.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _common import median_time, run_plain


def _vehicle_sim(vehicle: str, strategy: str, duration: float):
    from msrubber.roads import random_road_pair
    from msrubber.vehicle.model import load_vehicle
    from msrubber.simulation.vehicle import VehicleSimulation, track_width, vehicle_lqr_gain

    model = load_vehicle(vehicle)
    left, right = random_road_pair(64e-6, 60 / 3.6, duration, 1e-3, 0, "correlated",
                                   track_width=track_width(model) or 1.5)
    sim = VehicleSimulation(model, strategy, left, speed=60 / 3.6, right_road=right if model.type == "full" else None,
                            lqr_gain=vehicle_lqr_gain(model) if strategy == "lqr" else None)
    return sim, left.time_s.size - 1


def vehicle_us_per_step(vehicle: str, strategy: str = "hinf", duration: float = 20.0, repeat: int = 5) -> float:
    """The general kernel: median us per step of ``vehicle`` on a random road (the full car on two
    correlated tracks), wall time of ``run()``."""
    sim, n = _vehicle_sim(vehicle, strategy, duration)
    return 1e6 * median_time(lambda: sim.run(), repeat=repeat) / n


#: the last commit before the one engine (issue 27): its quarter-car kernel is the speed target
BASELINE = "b90d328"
STRATEGIES = ("passive-on", "passive-off", "skyhook", "hinf", "active", "skyhook-continuous", "groundhook", "hybrid",
              "lqr")


def _quarter_of(src: str, strategy: str, duration: float, runs: int) -> float:
    """Median kernel time [s] of ``runs`` quarter-car runs with the package in ``src`` (a child process)."""
    code = ("import json, statistics; from msrubber.control.strategies import make_strategy; "
            "from msrubber.control import LTIPlant, lqr_gain; from msrubber.vehicle.quarter_car import "
            "hinf_plant_matrices; from msrubber.roads import random_road; from msrubber.simulation import Simulation; "
            f"kw = dict(lqr_gain=lqr_gain(LTIPlant(**hinf_plant_matrices()))) if {strategy!r} == 'lqr' else {{}}; "
            f"sim = Simulation(make_strategy({strategy!r}, **kw), random_road(64e-6, 60 / 3.6, {duration}, 1e-3, 0)); "
            f"sim.run(); print(json.dumps(statistics.median(sim.run().compute_time_s for _ in range({runs}))))")
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def against(rev: str, strategies=STRATEGIES, duration: float = 60.0, pairs: int = 7) -> None:
    """The quarter car through this checkout's engine against the quarter-car kernel of commit ``rev``,
    alternated, one child process per measurement."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(wt), rev], check=True)
        try:
            for strategy in strategies:
                n = int(round(duration / 1e-3))
                rows = []
                for j in range(pairs):  # the order alternates too (ABBA), so that a drift within a pair cancels
                    if j % 2:
                        a = _quarter_of(str(root / "src"), strategy, duration, 3)
                        b = _quarter_of(str(wt / "src"), strategy, duration, 3)
                    else:
                        b = _quarter_of(str(wt / "src"), strategy, duration, 3)
                        a = _quarter_of(str(root / "src"), strategy, duration, 3)
                    rows.append((a / b, a, b))
                rows.sort()
                r, a, b = rows[len(rows) // 2]
                print(f"{strategy}: quarter car, one engine {1e6 * a / n:6.3f} us/step, kernel of {rev} "
                      f"{1e6 * b / n:6.3f} us/step, median ratio {r:4.2f}x (pairs {rows[0][0]:.2f}-{rows[-1][0]:.2f})  "
                      f"target <= 1.10x: {'met' if r <= 1.10 else 'NOT met'}", flush=True)
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(wt)], check=False)


def _measure_of(src: str, vehicle: str, strategy: str, runs: int) -> float:
    """Median wall time [s] of ``VehicleSimulation.measure`` (what a Monte Carlo worker calls per road) on a
    5 s random road, with the package in ``src`` (a child process)."""
    code = ("import json, statistics, time; from msrubber.roads import random_road; "
            "from msrubber.vehicle_simulation import VehicleSimulation; "
            f"sim = VehicleSimulation({vehicle!r}, {strategy!r}, random_road(64e-6, 60 / 3.6, 5.0, 1e-3, 1), "
            "speed=60 / 3.6); sim.measure(); ts = []\n"
            f"for _ in range({runs}):\n    t0 = time.perf_counter(); sim.measure(); ts.append(time.perf_counter() - t0)\n"
            "print(json.dumps(statistics.median(ts)))")
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure_against(rev: str, pairs: int = 5) -> None:
    """Half- and full-car Monte Carlo's cost per road: this checkout (the engine and the compiled metrics
    in one call) against commit ``rev`` (the run, then numpy metrics over the time series)."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(wt), rev], check=True)
        try:
            for vehicle in ("half", "full"):
                for strategy in ("passive-on", "skyhook", "hinf"):
                    rows = sorted((_measure_of(str(wt / "src"), vehicle, strategy, 7) /
                                   _measure_of(str(root / "src"), vehicle, strategy, 7)) for _ in range(pairs))
                    print(f"{vehicle} car, {strategy}: a Monte Carlo road (5 s) costs 1/{rows[len(rows) // 2]:.2f} of "
                          f"{rev}'s (speed-up {rows[len(rows) // 2]:.2f}x, pairs {rows[0]:.2f}-{rows[-1]:.2f})",
                          flush=True)
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(wt)], check=False)


if __name__ == "__main__":
    rev = sys.argv[2] if len(sys.argv) == 3 and sys.argv[1] == "--against" else BASELINE
    against(rev)
    measure_against(rev)
    for strategy in ("hinf", "skyhook", "passive-on"):
        for v in ("half", "full"):
            us = statistics.median(vehicle_us_per_step(v, strategy) for _ in range(3))
            note = f"  target <= 5 us/step: {'met' if us <= 5.0 else 'NOT met'}" if (v, strategy) == ("full", "hinf") else ""
            print(f"{strategy}: {v:4s} car, one engine {us:6.3f} us/step{note}")
    fast = vehicle_us_per_step("full", "hinf")
    plain = run_plain("bench_vehicle", "vehicle_us_per_step", "full", "hinf", 0.2, 1)
    print(f"full car hinf: compiled {fast:6.3f} us/step, plain Python {plain:9.1f} us/step, ratio {plain / fast:6.0f}x")
