"""Material updates per second: compiled kernel vs the same code run as plain Python.

Run: ``python benchmarks/bench_material.py``. Prints medians and the ratio (target >= 2e6 Maxwell
updates/s on one core).
"""

from __future__ import annotations

import numpy as np

from _common import median_time, run_plain


def _inputs(n):
    t = np.arange(n) * 1e-3
    g = 0.03 * np.sin(2 * np.pi * 3.1 * t) + 0.01 * np.sin(2 * np.pi * 17.0 * t)
    B = 0.415 * (1 + np.sin(2 * np.pi * 7.3 * t))
    return g, B


def updates_per_second(n: int, repeat: int = 5) -> float:
    from msrubber import MSRubber, get_parameter_set

    m = MSRubber(get_parameter_set("wang2021-round3"))
    g, B = _inputs(n)
    return n / median_time(lambda: m.simulate(g, B, 1e-3), repeat=repeat)


def batch_updates_per_second(n: int, repeat: int = 5) -> float:
    from msrubber import MSRubber, get_parameter_set

    m = MSRubber(get_parameter_set("wang2021-round3"))
    S = np.zeros((n, m.state_size))
    g, B = _inputs(n)
    return n / median_time(lambda: m.step_batch(S, g, B, 1e-3), repeat=repeat)


if __name__ == "__main__":
    fast = updates_per_second(2_000_000)
    batch = batch_updates_per_second(1_000_000)
    plain = run_plain("bench_material", "updates_per_second", 20_000, 3)
    print(f"compiled path kernel : {fast:12.3e} updates/s (median of 5)")
    print(f"compiled batch kernel: {batch:12.3e} updates/s (median of 5)")
    print(f"plain Python (same code, NUMBA_DISABLE_JIT=1): {plain:12.3e} updates/s (median of 3)")
    print(f"ratio compiled/plain : {fast / plain:8.1f}x   target >= 2e6 updates/s: {'met' if fast >= 2e6 else 'NOT met'}")
