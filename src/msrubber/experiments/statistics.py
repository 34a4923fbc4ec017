"""Summary statistics of Monte Carlo samples, shared by Monte Carlo, sweeps and tuning."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

__all__ = ["mean_std_ci95"]


def mean_std_ci95(values) -> tuple[float, float, list[float]]:
    """Mean, sample standard deviation (ddof 1) and the two-sided 95 % Student-t interval of the mean of
    ``values`` [their unit]; the spread and the interval are NaN for a single value."""
    values = np.asarray(values, dtype=float)
    n = values.size
    mean = float(np.mean(values))
    std = float(np.std(values, ddof=1)) if n > 1 else float("nan")
    half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else float("nan")
    return mean, std, [mean - half, mean + half]
