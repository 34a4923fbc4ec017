"""Identification speed: a whole fit of the shipped 198-point set (target < 30 s), and one objective
evaluation with the frequency-domain modulus (Eq. 3) against the time-domain simulation, in one run.

Run: ``python benchmarks/bench_fit.py``.
"""

from __future__ import annotations

import statistics
import time
import warnings

from _common import median_time


def main():
    from msrubber import MSRubber, get_parameter_set
    from msrubber.identification import fit_msrubber_least_squares, read_modulus_csv, shipped_data_path

    data = read_modulus_csv(shipped_data_path())
    times = []
    for _ in range(3):
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = fit_msrubber_least_squares(data)
        times.append(time.perf_counter() - t)
    fit_t = statistics.median(times)
    m = MSRubber(get_parameter_set("wang2021-round3"))
    args = (data.strain_amplitude, data.field, data.frequency)
    t_freq = median_time(lambda: m.dynamic_modulus(*args), repeat=20)
    sub = slice(0, 198, 11)  # 18 points of the grid in the time domain (full history simulation each)
    t_time = median_time(lambda: m.dynamic_modulus(*(a[sub] for a in args), method="time"), repeat=3) * 198 / 18
    print(f"whole fit (3 rounds + joint, 8 starts/round, 198 points): median {fit_t:.2f} s of 3 "
          f"(target < 30 s: {'met' if fit_t < 30 else 'NOT met'}); joint relative error "
          f"{res.relative_error_percent['joint']:.3f} %")
    print(f"one objective evaluation: frequency domain {1e3 * t_freq:.3f} ms, time domain {t_time:.2f} s "
          f"(extrapolated from 18 points), ratio {t_time / t_freq:.0f}x")


if __name__ == "__main__":
    main()
