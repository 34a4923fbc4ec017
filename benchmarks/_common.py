"""Helpers for the benchmarks: medians of repeated timings, and a plain-Python baseline.

The baseline runs the *same* kernel source with numba disabled (``NUMBA_DISABLE_JIT=1``) in a child
process, so the ratio measures compilation alone, not a second implementation.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time


def median_time(fn, repeat=5):
    """Median wall time of ``fn()`` over ``repeat`` calls [s] (after one warm-up call)."""
    fn()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def run_plain(module: str, func: str, *args) -> float:
    """Run ``module.func(*args)`` with numba disabled in a child process; returns its result (a float)."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    code = f"import json,sys; sys.path.insert(0, {os.path.dirname(__file__)!r}); import {module} as m; print(json.dumps(m.{func}(*{args!r})))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])
