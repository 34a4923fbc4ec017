"""Monte Carlo box plots and sweep line plots."""

from __future__ import annotations

import itertools

import numpy as np

from .modulus import _pyplot
from .simulation import _LABELS, _save, wrap_title

#: units of the parameters that a sweep can vary (CLI names)
SWEEP_UNITS = {"speed-kmh": "vehicle speed [km/h]", "gq": "road roughness Gq(n0) [m³]", "alpha": "weight alpha [-]",
               "beta": "weight beta [-]", "b-upper": "field limit B_upper [T]", "layers": "MS-rubber layers [-]",
               "parallel-spring": "parallel spring [N/m]", "tau-b": "field actuator lag tau_B [s]"}


def plot_boxplots(per_realisation, strategies, metrics, path, title=""):
    """One panel per metric: the distribution over realisations, one box per strategy."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 4.2), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        data = [[r["metrics"][s][m] for r in per_realisation] for s in strategies]
        ax.boxplot(data, tick_labels=list(strategies), showmeans=True)
        ax.set_title(f"RMS {_LABELS.get(m, m)}", fontsize=10)
        # rotated and anchored at their ends, so that long strategy names never overlap
        plt.setp(ax.get_xticklabels(), rotation=45, ha="right", rotation_mode="anchor", fontsize=8)
        ax.grid(True, axis="y", alpha=0.3)
    if title:
        fig.suptitle(wrap_title(title, 120))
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
        ax.set_xlabel(SWEEP_UNITS.get(name, name))
        ax.set_ylabel(f"RMS {_LABELS.get(m, m)}")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    _save(fig, path)
    plt.close(fig)


_PASSIVE = ("passive-on", "passive-off")


def plot_fronts(fronts: dict, objectives, path, title: str = ""):
    """The 2-D projections of each strategy's Pareto front, one colour per strategy; the passive envelope
    (passive-on and passive-off points, joined) dashed, the ideal active front in black."""

    plt = _pyplot()
    pairs = list(itertools.combinations(range(len(objectives)), 2))
    fig, axes = plt.subplots(1, len(pairs), figsize=(5.2 * len(pairs), 4.4), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (i, j) in zip(axes[0], pairs):
        oi, oj = objectives[i], objectives[j]
        passive = []
        for k, (s, pts) in enumerate(fronts.items()):
            x = [p[oi]["mean"] for p in pts]
            y = [p[oj]["mean"] for p in pts]
            if s in _PASSIVE:
                passive += list(zip(x, y))
            style = dict(color="black", marker="s", ms=4) if s == "active" else dict(color=colours[k % len(colours)],
                                                                                     marker="o", ms=3.5)
            order = np.argsort(x)
            ax.plot(np.asarray(x)[order], np.asarray(y)[order], lw=1, label=s, **style)
        if passive:
            px, py = zip(*sorted(passive))
            ax.plot(px, py, ls="--", color="grey", lw=1.2, label="passive envelope")
        ax.set_xlabel(_LABELS.get(oi, oi))
        ax.set_ylabel(_LABELS.get(oj, oj))
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)
