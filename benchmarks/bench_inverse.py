"""Inverse solves per second (compiled batch kernel) vs the same code as plain Python, in one run.

Run: ``python benchmarks/bench_inverse.py``. Target: >= 200,000 solves/s on one core. Also reports
the mean number of material evaluations per solve for bisection and the robust method.
"""

from __future__ import annotations

import numpy as np

from _common import median_time, run_plain


def _problem(n, seed=0):
    from msrubber import MSRubber, get_parameter_set
    from msrubber.materials import kernels as mk

    m = MSRubber(get_parameter_set("wang2021-round3"))
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    g = 0.03 * np.sin(2 * np.pi * 3.0 * t) + 0.01 * rng.standard_normal(n) * 0.1
    B = 0.83 * rng.uniform(size=n)
    p, G, eta, exact = m.kernel_arguments
    _, states = mk.simulate_states(g, B, 1e-3, p, G, eta, exact, np.array(m.initial_state().vector))
    # targets from a field in [0, 1.2] T: some are out of range, as in control
    g_next = np.roll(g, -1)
    tgt, _, _ = m.step_batch(states[:-1], g_next, 1.2 * rng.uniform(size=n), 1e-3)
    return m, states[:-1], g_next, tgt


def solves_per_second(n: int, method: str, repeat: int = 5):
    from msrubber.inverse import required_field_batch

    m, S, g, tgt = _problem(n)
    return n / median_time(lambda: required_field_batch(m, S, g, tgt, 1e-3, method=method), repeat=repeat)


def mean_evaluations(n: int, method: str) -> float:
    from msrubber.inverse import required_field_batch

    m, S, g, tgt = _problem(n)
    return float(np.mean(required_field_batch(m, S, g, tgt, 1e-3, method=method)[3]))


if __name__ == "__main__":
    for method in ("bisection", "robust"):
        fast = solves_per_second(200_000, method)
        plain = run_plain("bench_inverse", "solves_per_second", 500, method, 3)
        ev = mean_evaluations(20_000, method)
        print(f"{method:9s}: compiled {fast:10.3e} solves/s, plain Python {plain:10.3e} solves/s, ratio "
              f"{fast / plain:6.1f}x, {ev:5.1f} material evaluations per solve; target >= 2e5: "
              f"{'met' if fast >= 2e5 else 'NOT met'}")
