"""Vehicle simulation speed: the general kernel on the quarter, half and full car, against the quarter
car's condensed fast path and against the same kernel run as plain Python (numba disabled, in a child
process), all in one run.

Targets (issue 14): the full car with the hinf strategy and the robust inverse at most 5 us per step;
the quarter car through the general kernel no slower than 1.1x the fast path (else the fast path stays
the default for the quarter car, tested against the general kernel).

The quarter-car comparison alternates the two kernels on the same road and takes the median of the
per-pair ratios (the machine's speed drifts by tens of percent within a minute; a ratio of two medians
taken minutes apart is not a measurement). Times are the kernels' own (``compute_time_s``), without the
Python set-up of a run.

``--against REV`` also times the fast path of an earlier commit (a git worktree in a temporary folder,
run in a child process), alternated with the general kernel of this checkout: the issue's "no slower
than 1.1x today" is against the quarter-car kernel of the day it was filed, e.g. ``--against
e3f952f~1`` (the commit before the general kernel).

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


def quarter_pair(strategy: str = "hinf", duration: float = 60.0, pairs: int = 15) -> tuple[float, float, float]:
    """The quarter car through the general kernel and through the condensed fast path, alternated on the
    same road: ``(median ratio general / fast, general us/step, fast us/step)`` of the median pair."""
    from msrubber.control.strategies import make_strategy
    from msrubber.simulation import Simulation

    general, n = _vehicle_sim("quarter", strategy, duration)
    fast = Simulation(make_strategy(strategy), general.road)
    general.run()
    fast.run()
    rows = []
    for _ in range(pairs):
        a = general.run().compute_time_s
        b = fast.run().compute_time_s
        rows.append((a / b, a, b))
    rows.sort()
    r, a, b = rows[len(rows) // 2]
    return r, 1e6 * a / n, 1e6 * b / n


def _fast_path_of(src: str, strategy: str, duration: float, runs: int) -> float:
    """Median kernel time [s] of ``runs`` fast-path runs with the package in ``src`` (a child process)."""
    code = ("import json, statistics; from msrubber.control.strategies import make_strategy; "
            "from msrubber.roads import random_road; from msrubber.simulation import Simulation; "
            f"sim = Simulation(make_strategy({strategy!r}), random_road(64e-6, 60 / 3.6, {duration}, 1e-3, 0)); "
            f"sim.run(); print(json.dumps(statistics.median(sim.run().compute_time_s for _ in range({runs}))))")
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def against(rev: str, strategies, duration: float = 60.0, pairs: int = 5) -> None:
    """The general kernel of this checkout against the fast path of commit ``rev``, alternated."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(wt), rev], check=True)
        try:
            for strategy in strategies:
                general, n = _vehicle_sim("quarter", strategy, duration)
                general.run()
                rows = []
                for _ in range(pairs):
                    b = _fast_path_of(str(wt / "src"), strategy, duration, 3)
                    a = statistics.median(general.run().compute_time_s for _ in range(3))
                    rows.append((a / b, a, b))
                rows.sort()
                r, a, b = rows[len(rows) // 2]
                print(f"{strategy}: quarter car, general kernel {1e6 * a / n:6.3f} us/step, fast path of {rev} "
                      f"{1e6 * b / n:6.3f} us/step, median ratio {r:4.2f}x  target <= 1.1x: "
                      f"{'met' if r <= 1.1 else 'NOT met'}")
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(wt)], check=False)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--against":
        against(sys.argv[2], ("hinf", "skyhook", "passive-on", "passive-off", "skyhook-continuous"))
        sys.exit(0)
    for strategy in ("hinf", "skyhook", "passive-on", "passive-off", "skyhook-continuous"):
        r, a, b = quarter_pair(strategy)
        print(f"{strategy}: quarter car, general kernel {a:6.3f} us/step, fast path {b:6.3f} us/step, median ratio "
              f"{r:4.2f}x  target <= 1.1x: {'met' if r <= 1.1 else 'NOT met'}")
    for strategy in ("hinf", "skyhook", "passive-on"):
        for v in ("half", "full"):
            us = statistics.median(vehicle_us_per_step(v, strategy) for _ in range(3))
            note = f"  target <= 5 us/step: {'met' if us <= 5.0 else 'NOT met'}" if (v, strategy) == ("full", "hinf") else ""
            print(f"{strategy}: {v:4s} car, general kernel {us:6.3f} us/step{note}")
    fast = vehicle_us_per_step("full", "hinf")
    plain = run_plain("bench_vehicle", "vehicle_us_per_step", "full", "hinf", 0.2, 1)
    print(f"full car hinf: compiled {fast:6.3f} us/step, plain Python {plain:9.1f} us/step, ratio {plain / fast:6.0f}x")
