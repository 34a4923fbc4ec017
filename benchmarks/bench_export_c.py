"""The exported C library's step (inverse model + actuator + material step) against the numba kernels'
closed-loop path, in one run; the median over repeated runs of 10^6 steps.

Run: ``python benchmarks/bench_export_c.py [--steps N]``. Goal (issue #29): at most 1 microsecond per step with
the robust inverse on this machine. The C timing loop is compiled with the library's own flags
(-std=c99 -O2 -ffp-contract=off) and times itself (clock_gettime), so that no call overhead of Python
enters; the numba figure is the kernel's own time for the same path.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from _common import median_time

_MAIN = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "msrubber_material.h"

int main(int argc, char **argv)
{
    long n = argc > 2 ? atol(argv[1]) : 1000000, k;
    int method = argc > 2 ? atoi(argv[2]) : 1;
    msr_material m = MSR_MATERIAL_INIT;
    msr_coeffs c;
    msr_state s, next;
    msr_grid_table table;
    double B_prev = -1.0, acc = 0.0;
    struct timespec t0, t1;
    msr_maxwell_coefficients(&m, MSR_DT, MSR_EXACT, &c);
    msr_grid_table_init(&table, &m, MSR_B_LOWER, MSR_B_UPPER);
    msr_state_init(&s, 0.0);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 1; k <= n; k++) {
        double gamma = 0.03 * sin(2.0 * 3.141592653589793 * 3.0 * k * MSR_DT);
        double target = 1500.0 * sin(2.0 * 3.141592653589793 * 3.0 * k * MSR_DT + 0.3);
        msr_inverse_result r = msr_inverse(method, &m, &c, &table, &s, gamma, target, MSR_B_LOWER, MSR_B_UPPER,
                                           MSR_TOL, B_prev);
        acc += msr_step(&m, &c, &s, gamma, r.field, &next, NULL);
        s = next;
        B_prev = r.field;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.9f %.17g\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec), acc);
    return 0;
}
"""


def c_seconds_per_step(n: int, method: int, repeat: int) -> float:
    from msrubber import get_parameter_set
    from msrubber.export.c_library import C_FLAGS, find_c_compiler, write_c_library

    with tempfile.TemporaryDirectory() as d:
        write_c_library(get_parameter_set("wang2021-round3"), d)
        (Path(d) / "bench.c").write_text(_MAIN)
        exe = Path(d) / "bench"
        subprocess.run([find_c_compiler(), *C_FLAGS, str(Path(d) / "bench.c"), str(Path(d) / "msrubber_material.c"),
                        "-o", str(exe), "-lm"], check=True)
        ts = [float(subprocess.run([str(exe), str(n), str(method)], capture_output=True, text=True,
                                   check=True).stdout.split()[0]) for _ in range(repeat)]
    return statistics.median(ts) / n


def numba_seconds_per_step(n: int, method: int, repeat: int) -> float:
    from msrubber import MSRubber, get_parameter_set
    from msrubber.inverse import kernels as ik

    model = MSRubber(get_parameter_set("wang2021-round3"))
    p, G, eta, exact = model.kernel_arguments
    k = np.arange(1, n + 1)
    gam = 0.03 * np.sin(2 * np.pi * 3.0 * k * 1e-3)
    tgt = 1500.0 * np.sin(2 * np.pi * 3.0 * k * 1e-3 + 0.3)
    dts = np.full(n, 1e-3)
    s0 = np.array(model.initial_state().vector)
    return median_time(lambda: ik.closed_loop_path(method, gam, tgt, dts, 0.0, 0.83, 1e-6, 9, p, G, eta, exact, s0),
                       repeat=repeat) / n


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    for method, name in ((1, "robust"), (0, "bisection")):
        c = c_seconds_per_step(a.steps, method, a.repeat)
        nb = numba_seconds_per_step(a.steps, method, a.repeat)
        print(f"{name:9s}: C {1e9 * c:7.1f} ns/step, numba {1e9 * nb:7.1f} ns/step (C/numba {c / nb:.2f}); "
              f"goal <= 1000 ns with the robust inverse: {'met' if c <= 1e-6 else 'NOT met'}")
