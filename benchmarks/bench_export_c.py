"""The exported C library's step (inverse model + actuator + material step) against the numba kernels'
closed-loop path, and the mount with its controller (the FMU's step: law, inverse, actuator, device) against
:func:`msrubber.simulation.mount.mount_history`, in one run; the median over repeated runs of 10^6 steps.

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


_MOUNT_MAIN = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "msrubber_mount.h"

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 1000000, k;
    msr_material m = MSR_MATERIAL_INIT;
    msr_device d = MSR_DEVICE_INIT;
    msr_law law = MSR_LAW_INIT;
    msr_mount a, b;
    double y[MSR_N_SENSORS] = {0.0, 0.0, 0.0, 0.0}, acc = 0.0, w = 2.0 * 3.141592653589793 * 3.0;
    struct timespec t0, t1;
    msr_mount_init(&a, &m, &d, &law, MSR_DT, MSR_EXACT, MSR_METHOD, MSR_B_LOWER, MSR_B_UPPER, MSR_TOL, MSR_TAU_B,
                   MSR_SLEW, MSR_PREDICTOR, 0.0, 0.0, y);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 1; k <= n; k++) {
        double t = k * MSR_DT, x = 0.006 * sin(w * t), v = 0.006 * w * cos(w * t);
        msr_mount_output o;
        y[0] = x;
        y[1] = 0.002 * sin(w * t + 0.7);
        y[2] = 0.05 * cos(w * t + 0.3);
        y[3] = 0.08 * cos(w * t + 1.1);
        o = msr_mount_step(&a, MSR_DT, x, v, y, &b);
        acc += o.force;
        a = b;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.9f %.17g\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec), acc);
    return 0;
}
"""


def _mount_history(n: int):
    k = np.arange(n + 1)
    t = k * 1e-3
    w = 2 * np.pi * 3.0
    x, v = 0.006 * np.sin(w * t), 0.006 * w * np.cos(w * t)
    y = np.column_stack([x, 0.002 * np.sin(w * t + 0.7), 0.05 * np.cos(w * t + 0.3), 0.08 * np.cos(w * t + 1.1)])
    y[0] = 0.0
    return x, v, y


def c_mount_seconds_per_step(n: int, strategy: str, repeat: int) -> float:
    """The mount with its controller (law, inverse model, actuator, device: the FMU's step) in C."""
    from msrubber import get_parameter_set
    from msrubber.export.c_library import C_FLAGS, MountLaw, find_c_compiler, write_c_library

    with tempfile.TemporaryDirectory() as d:
        write_c_library(get_parameter_set("wang2021-round3"), d, law=MountLaw(strategy))
        (Path(d) / "bench_mount.c").write_text(_MOUNT_MAIN)
        exe = Path(d) / "bench_mount"
        subprocess.run([find_c_compiler(), *C_FLAGS, str(Path(d) / "bench_mount.c"), str(Path(d) / "msrubber_mount.c"),
                        str(Path(d) / "msrubber_material.c"), "-o", str(exe), "-lm"], check=True)
        ts = [float(subprocess.run([str(exe), str(n)], capture_output=True, text=True, check=True).stdout.split()[0])
              for _ in range(repeat)]
    return statistics.median(ts) / n


def numba_mount_seconds_per_step(n: int, strategy: str, repeat: int) -> float:
    """The same history through :func:`msrubber.simulation.mount.mount_history` (the engine's pieces)."""
    from msrubber import MSRubber, get_parameter_set
    from msrubber.control.laws import LawConstants
    from msrubber.parameter_sets import wang2021
    from msrubber.simulation.mount import mount_history
    from msrubber.vehicle.device import WANG2021_DEVICE

    model = MSRubber(get_parameter_set("wang2021-round3"))
    x, v, y = _mount_history(n)
    c = LawConstants(0.0, 0.83, wang2021.HINF_K)
    mount_history(model, WANG2021_DEVICE, strategy, c, x[:10], v[:10], y[:10], 1e-3)  # compile
    return median_time(lambda: mount_history(model, WANG2021_DEVICE, strategy, c, x, v, y, 1e-3), repeat=repeat) / n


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
    # the mount with its controller (the FMU's step): the law, the robust inverse, the actuator and the device
    for strategy in ("hinf", "skyhook", "passive-off"):
        c = c_mount_seconds_per_step(a.steps, strategy, a.repeat)
        nb = numba_mount_seconds_per_step(a.steps, strategy, a.repeat)
        print(f"mount {strategy:11s}: C {1e9 * c:7.1f} ns/step, numba {1e9 * nb:7.1f} ns/step (C/numba {c / nb:.2f})"
              + (f"; goal <= 1000 ns: {'met' if c <= 1e-6 else 'NOT met'}" if strategy == "hinf" else ""))
