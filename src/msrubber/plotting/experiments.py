"""Monte Carlo box plots and sweep line plots."""

from __future__ import annotations

import numpy as np

from .modulus import _pyplot
from .simulation import _LABELS, _save


def plot_boxplots(per_realisation, strategies, metrics, path, title=""):
    """One panel per metric: the distribution over realisations, one box per strategy."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 4.2), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        data = [[r["metrics"][s][m] for r in per_realisation] for s in strategies]
        ax.boxplot(data, tick_labels=list(strategies), showmeans=True)
        ax.set_title(f"RMS {_LABELS.get(m, m)}", fontsize=10)
        ax.tick_params(axis="x", rotation=30)
        ax.grid(True, axis="y", alpha=0.3)
    if title:
        fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)


def plot_sweep(rows, name, strategies, metrics, path):
    """Mean (over realisations and the other swept parameters) of each metric against ``name``."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 4.0), squeeze=False)
    xs = sorted({r[name] for r in rows})
    for ax, m in zip(axes[0], metrics):
        for s in strategies:
            ys = [np.mean([r[m] for r in rows if r["strategy"] == s and r[name] == x]) for x in xs]
            ax.plot(xs, ys, "o-", ms=3, label=s)
        ax.set_xlabel(name)
        ax.set_ylabel(f"RMS {_LABELS.get(m, m)}")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    _save(fig, path)
    plt.close(fig)
