"""Monte Carlo at the speed of its kernel.

Prints, on this machine (medians of repeated timings; the machine is noisy, so ratios matter):

1. per strategy, the compiled simulation kernel's time per 5 s run, the cost of the run's metrics
   (computed in the same compiled call) and the Python overhead around it, as fractions of the kernel;
2. the whole per-realisation overhead (road, dispatch, bookkeeping: everything outside the compiled
   calls) as a fraction of the compiled time, and the marginal core time of one road (all nine
   strategies, two workers) against the kernels' own time;
3. 1000 roads x 5 strategies and 10,000 roads x 9 strategies with 1 and 2 local workers (results
   written as they complete, as the CLI does), and the scaling;
4. a Dask LocalCluster of 1 and 2 workers on the same job (throughput ratio);
5. the profile's top lines of 60 roads x 9 strategies (one worker), so that a regression shows where
   it comes from;
6. the plain-Python baseline (numba disabled) of one realisation, for the compiled/plain ratio.

Run: ``python benchmarks/bench_montecarlo.py [--quick | --marginal]`` (``--quick``: 200 x 5 and 1000 x 9
instead; ``--marginal``: only the marginal cost, against the earlier 4 kHz Wk filter as well).
"""

from __future__ import annotations

import cProfile
import io
import json
import pstats
import statistics
import sys
import tempfile
import time

import numpy as np
from _common import run_plain


def one_run_seconds() -> float:
    """Wall time of one realisation (5 strategies), for the plain baseline (numba disabled)."""
    from msrubber.experiments.montecarlo import MonteCarloConfig, _simulate_realisation

    cfg = MonteCarloConfig(realizations=2, duration=0.5).to_dict()
    t = time.perf_counter()
    _simulate_realisation(cfg, (0,))
    return (time.perf_counter() - t) * 10.0  # scaled to the 5 s road


def _median_calls(fns, rounds=41):
    """Median wall time of each of ``fns`` [s], measured interleaved (one call of each per round), so
    that the machine's drift hits all of them alike."""
    for f in fns:
        f()
    ts = [[] for _ in fns]
    for _ in range(rounds):
        for i, f in enumerate(fns):
            t = time.perf_counter()
            f()
            ts[i].append(time.perf_counter() - t)
    return [statistics.median(t) for t in ts]


def _nine_strategies():
    """``(cfg, sims, road, zg)``: the Monte Carlo job's nine prepared simulations (compiled) and one 5 s road."""
    from msrubber.control.strategies import ALL_STRATEGIES
    from msrubber.experiments.montecarlo import MonteCarloConfig, _prepared, _simulate_realisation
    from msrubber.roads import random_road

    cfg = MonteCarloConfig(realizations=2, strategies=tuple(ALL_STRATEGIES)).to_dict()
    _simulate_realisation(cfg, (0,))
    sims = _prepared(json.dumps(cfg, sort_keys=True))
    road = random_road(seed=1)
    return cfg, sims, road, np.ascontiguousarray(road.elevation_m)


def _engine_calls(sim, road):
    """The quarter car's engine call alone and with every metric (what ``sim.measure`` makes), on ``road``."""
    from msrubber.control.strategies import ActiveForce
    from msrubber.simulation.engine import run_and_measure, run_vehicle
    from msrubber.simulation.metrics import metric_parameters
    from msrubber.simulation.vehicle import start_position
    from msrubber.vehicle.comfort import _wk_design

    model, args = sim._kernel_arguments(road.dt)
    zg = np.ascontiguousarray(road.elevation_m).reshape(-1, 1)
    q0 = start_position(model, zg)
    mp = metric_parameters(model.body_dofs, (0.0, 0.0), sim.actuator, not isinstance(sim.strategy, ActiveForce))
    wk, we = _wk_design(road.dt), _wk_design(road.dt, "We")
    return (lambda: run_vehicle(zg, *args, q0),
            lambda: run_and_measure(zg, *args, q0, mp, model.static_load, wk, we))


def overhead_table():
    """Kernel, metrics and Python overhead per strategy, on one 5 s road."""
    from msrubber.experiments.montecarlo import _simulate_realisation
    from msrubber.roads import random_road

    cfg, sims, road, zg = _nine_strategies()
    print("per strategy, one 5 s road (5000 steps), medians:")
    print(f"  {'strategy':20s} {'kernel':>9s} {'metrics':>9s} {'Python':>9s}")
    kernel_total = compiled_total = 0.0
    for name, sim in sims:
        kernel, compiled = _engine_calls(sim, road)
        k, c, w = _median_calls([kernel, compiled, lambda: sim.measure(road)])
        kernel_total += k
        compiled_total += c
        print(f"  {name:20s} {k * 1e3:7.3f} ms {100 * (c - k) / k:7.1f} % {100 * (w - c) / k:7.1f} %")
    # the Python around one compiled call, alone: on a 10-step road the kernel costs next to nothing
    tiny = random_road(seed=1, duration=0.01)
    name, sim = sims[4] if len(sims) > 4 else sims[0]
    _, compiled_tiny = _engine_calls(sim, tiny)
    w_t, c_t = _median_calls([lambda: sim.measure(tiny), compiled_tiny], rounds=2001)
    cheapest = min(_median_calls([lambda s=s: s.measure(road) for _, s in sims], rounds=5))
    print(f"  Python around one compiled call ({name}, on a 10-step road): {(w_t - c_t) * 1e6:.1f} us, plus "
          f"{c_t * 1e6:.1f} us for the call itself; together {100 * w_t / cheapest:.1f} % of the cheapest 5 s run")
    # the whole realisation: road generation, the compiled calls and the bookkeeping
    calls = [lambda s=s: s.measure(road) for _, s in sims]
    real, compiled = _median_calls([lambda: _simulate_realisation(cfg, (1,)), lambda: [f() for f in calls]], rounds=21)
    print(f"  a realisation of all {len(sims)} strategies: {real * 1e3:.1f} ms, of which the compiled calls "
          f"{compiled_total * 1e3:.1f} ms (their metrics {100 * (compiled_total - kernel_total) / kernel_total:.1f} % of the "
          f"kernels); the road and the bookkeeping add {100 * (real - compiled) / compiled:.1f} %, and all Python "
          f"around the compiled code {100 * (real - compiled_total) / compiled_total:.1f} %")


def kernel_seconds_per_road():
    """The compiled engine's own time for one 5 s road under all nine strategies (no metrics) [s]."""
    _, sims, road, _ = _nine_strategies()
    kernels = [_engine_calls(s, road)[0] for _, s in sims]
    return sum(_median_calls(kernels, rounds=21))


def marginal_cost(sizes=(200, 1200), workers=2):
    """Monte Carlo's marginal cost of one road under all nine strategies on ``workers`` processes (the
    difference of two job sizes, so that start-up and compilation cancel), as core time, against the
    kernels' own time for the same road: the ratio that says what everything around the kernels costs
    (the metrics and the Wk filter included)."""
    from msrubber.control.strategies import ALL_STRATEGIES

    kern = kernel_seconds_per_road()
    t = [job(n, ALL_STRATEGIES, workers) for n in sizes]
    per_road = workers * (t[1] - t[0]) / (sizes[1] - sizes[0])
    print(f"  {workers} workers, {sizes[0]} and {sizes[1]} roads x 9 strategies: {t[0]:.1f} s and {t[1]:.1f} s; "
          f"marginal {per_road * 1e3:.2f} ms of core time per road against the kernels' own {kern * 1e3:.2f} ms: "
          f"ratio {per_road / kern:.2f} (goal <= 1.25, aim 1.10)")
    return per_road / kern


def job(n, strategies, workers, scheduler=None):
    from msrubber.experiments import MonteCarloConfig, run_montecarlo

    cfg = MonteCarloConfig(realizations=n, strategies=strategies)
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        run_montecarlo(cfg, workers=workers, scheduler=scheduler, out_dir=d, progress=False)
        return time.perf_counter() - t


def local_jobs(sizes):
    from msrubber.control.strategies import ALL_STRATEGIES, PAPER_STRATEGIES

    for n, strategies in ((sizes[0], PAPER_STRATEGIES), (sizes[1], ALL_STRATEGIES)):
        times = {w: job(n, strategies, w) for w in (1, 2)}
        runs = n * len(strategies)
        for w, t in times.items():
            print(f"  {w} worker(s): {n} roads x {len(strategies)} strategies = {runs} runs "
                  f"({runs * 5000 / 1e6:.0f} M steps) in {t:.1f} s, {runs / t:.0f} runs/s")
        print(f"  scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x")
    return times


def dask_jobs(n):
    try:
        from distributed import LocalCluster
    except ImportError:
        print("  (Dask distributed not installed)")
        return
    from msrubber.control.strategies import PAPER_STRATEGIES

    thr = {}
    for k in (1, 2):
        with LocalCluster(n_workers=k, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            job(8, PAPER_STRATEGIES, None, scheduler=cl.scheduler_address)  # warm the workers (compile)
            t = job(n, PAPER_STRATEGIES, None, scheduler=cl.scheduler_address)
        thr[k] = n * len(PAPER_STRATEGIES) / t
        print(f"  Dask LocalCluster, {k} worker(s): {n} roads x 5 strategies in {t:.1f} s, {thr[k]:.0f} runs/s")
    print(f"  2 workers give {thr[2] / thr[1]:.2f}x one worker's throughput (goal >= 1.8x)")


def profile_lines(n=60, lines=12):
    from msrubber.control.strategies import ALL_STRATEGIES
    from msrubber.experiments import MonteCarloConfig, run_montecarlo

    run_montecarlo(MonteCarloConfig(realizations=2, duration=0.1), workers=1, progress=False)
    pr = cProfile.Profile()
    pr.enable()
    run_montecarlo(MonteCarloConfig(realizations=n, strategies=ALL_STRATEGIES), workers=1, progress=False)
    pr.disable()
    buf = io.StringIO()
    pstats.Stats(pr, stream=buf).sort_stats("tottime").print_stats(lines)
    text = buf.getvalue().splitlines()
    start = next(i for i, ln in enumerate(text) if "ncalls" in ln)
    print("\n".join("  " + ln for ln in text[start:start + lines + 1]))


def main(quick=False):
    from msrubber.experiments import MonteCarloConfig, run_montecarlo

    run_montecarlo(MonteCarloConfig(realizations=2, duration=0.1), workers=1, progress=False)  # compile
    print("== overhead")
    overhead_table()
    print("== marginal cost of a road")
    marginal_cost()
    print("== local process pool")
    times = local_jobs((200, 1000) if quick else (1000, 10_000))
    print("== Dask")
    dask_jobs(200 if quick else 1000)
    print("== profile, 60 roads x 9 strategies, one worker (sorted by own time)")
    profile_lines()
    plain = run_plain("bench_montecarlo", "one_run_seconds")
    n9 = 1000 if quick else 10_000
    print(f"== plain Python (numba disabled): one realisation of 5 strategies {plain:.1f} s; compiled, the 9-strategy "
          f"job of {n9} roads took {times[2]:.0f} s on 2 workers")


def marginal_against_the_oversampled_filter():
    """The marginal-cost ratio with the default Wk filter and with the earlier 4 kHz one (the
    ``design`` default of the simulation's filter swapped for the run), in one process."""
    import msrubber.vehicle.comfort as cf

    ratio = marginal_cost()
    real = cf._wk_design
    cf._wk_design.cache_clear()
    import msrubber.simulation.quarter as sim_mod

    def oversampled(dt, weighting="Wk", design="prewarped"):
        return real(dt, weighting, "oversampled")

    sim_mod._wk_design = oversampled
    try:
        print("  with the earlier 4 kHz filter:")
        old = marginal_cost()
    finally:
        sim_mod._wk_design = real
    print(f"  the pre-warped filter's ratio {ratio:.2f} against the 4 kHz filter's {old:.2f}")


if __name__ == "__main__":
    if "--marginal" in sys.argv:
        marginal_against_the_oversampled_filter()
    else:
        main(quick="--quick" in sys.argv)
