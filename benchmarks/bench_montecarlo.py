"""Monte Carlo at scale: 1000 realisations x 5 strategies of the 5 s road (25 million time steps).
Target: under 30 s on this 2-core machine. Reports runs per second with 1 and 2 workers (the scaling),
results written as they complete (as the CLI does), and the plain-Python cost of one run for the ratio.

Run: ``python benchmarks/bench_montecarlo.py [REALIZATIONS]``.
"""

from __future__ import annotations

import sys
import tempfile
import time

from _common import run_plain


def one_run_seconds() -> float:
    """Wall time of one realisation (5 strategies), for the plain baseline (numba disabled)."""
    from msrubber.experiments.montecarlo import MonteCarloConfig, _simulate_realisation

    cfg = MonteCarloConfig(realizations=2, duration=0.5).to_dict()
    t = time.perf_counter()
    _simulate_realisation(cfg, (0,))
    return (time.perf_counter() - t) * 10.0  # scaled to the 5 s road


def main(n: int = 1000):
    from msrubber.experiments import MonteCarloConfig, run_montecarlo

    cfg = MonteCarloConfig(realizations=n)
    run_montecarlo(MonteCarloConfig(realizations=2, duration=0.1), workers=1, progress=False)  # compile
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            run_montecarlo(cfg, workers=workers, out_dir=d, progress=False)
            times[workers] = time.perf_counter() - t
    runs = n * len(cfg.strategies)
    for w, t in times.items():
        print(f"{w} worker(s): {n} realisations x {len(cfg.strategies)} strategies = {runs} runs "
              f"({runs * 5000 / 1e6:.0f} M steps) in {t:.1f} s, {runs / t:.0f} runs/s")
    print(f"scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x; target < 30 s with 2 workers: "
          f"{'met' if times[2] < 30 else 'NOT met'}")
    plain = run_plain("bench_montecarlo", "one_run_seconds")
    print(f"plain Python (numba disabled), one realisation of 5 strategies: {plain:.1f} s, so the job would take "
          f"{plain * n / 3600:.1f} h; compiled with 2 workers: {plain * n / times[2]:.0f}x faster")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000)
