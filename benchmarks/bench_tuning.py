"""Tuning and Pareto fronts against the issue's budgets, on this machine (2 cores).

1. One tuning of one strategy: skyhook-continuous, 200 evaluations x 20 roads x 5 s, with 2 local
   workers and with 1 (the plain serial baseline of the same evaluations): wall times and the ratio.
2. A front of 4 strategies (passive-on, skyhook-continuous, hinf, active) x 50 points x 20 roads x 5 s
   (NSGA-II population 10 x 5 generations per strategy), with 2 workers; the time per strategy shows
   the cost of hinf's and active's redesign of the gain for every point.
3. The cost of one candidate: its 20 simulations against the same simulations called directly (the
   overhead of the evaluation machinery).

Medians of repeated timings where a step is repeated; the machine is noisy, so the ratios matter.
Run: ``python benchmarks/bench_tuning.py [--quick]`` (``--quick``: 60 evaluations, 4 strategies x 12
points).
"""

from __future__ import annotations

import statistics
import sys
import time


def main(quick: bool) -> None:
    from msrubber.experiments.explore import explore
    from msrubber.experiments.tuning import EvaluationSetup, evaluate, tune

    setup = EvaluationSetup(realizations=20, duration=5.0, seed=0)
    n_eval = 60 if quick else 200
    times = {}
    for workers in (2, 1):
        t = time.perf_counter()
        res = tune("skyhook-continuous", "weighted_body_acceleration", ["suspension_deflection<=passive-off"],
                   setup=setup, evaluations=n_eval, workers=workers)
        times[workers] = time.perf_counter() - t
    print(f"1. tune skyhook-continuous, {res.evaluations} evaluations x 20 roads x 5 s: "
          f"{times[2]:.1f} s with 2 workers, {times[1]:.1f} s with 1 (ratio {times[1] / times[2]:.2f}); "
          f"goal: <= 120 s on 2 cores; c_sky = {res.parameters['c_sky']:.1f}")

    pop, gens = (4, 3) if quick else (10, 5)
    t = time.perf_counter()
    per = {}
    for s in ("passive-on", "skyhook-continuous", "hinf", "active"):
        t1 = time.perf_counter()
        explore((s, "passive-off"), setup=setup, population=pop, generations=gens, workers=2)
        per[s] = time.perf_counter() - t1
    total = time.perf_counter() - t
    print(f"2. front, 4 strategies x {pop * gens} points x 20 roads x 5 s, 2 workers: {total:.1f} s "
          f"(goal <= 600 s); per strategy: " + ", ".join(f"{k} {v:.1f} s" for k, v in per.items()))

    # 3. one candidate through evaluate() against its simulations called directly
    from msrubber.experiments.tuning import _roads, _simulation

    cfg = setup.to_dict()
    import json

    roads = _roads(json.dumps({**cfg, "extra": 0}, sort_keys=True))
    direct, machinery = [], []
    for k in range(5):
        sim = _simulation(cfg, "skyhook-continuous", {"c_sky": 1000.0 + k})
        t = time.perf_counter()
        for left, _ in roads:
            sim.measure(left)
        direct.append(time.perf_counter() - t)
        t = time.perf_counter()
        evaluate(setup, "skyhook-continuous", [{"c_sky": 2000.0 + k}], workers=1)
        machinery.append(time.perf_counter() - t)
    d, m = statistics.median(direct), statistics.median(machinery)
    print(f"3. one candidate (20 roads): {1e3 * m:.1f} ms through evaluate(), {1e3 * d:.1f} ms of simulations "
          f"(overhead ratio {m / d:.2f})")


if __name__ == "__main__":
    main("--quick" in sys.argv)
