"""Figures 10-13 of the paper: responses against time, force against deflection, field against time."""

from __future__ import annotations

import textwrap

import numpy as np

from .._io import atomic_path
from .modulus import _pyplot

_LABELS = {"body_acceleration": "body acceleration [m/s²]", "suspension_deflection": "suspension deflection [m]",
           "tire_deflection": "tire deflection [m]", "weighted_body_acceleration": "Wk-weighted body acc. a_w [m/s²]",
           "dynamic_tire_load": "dynamic tire load / static [-]", "vdv": "VDV [m/s^1.75]",
           "coil_energy_J": "coil energy [J]"}


def wrap_title(text: str, width: int = 70) -> str:
    """A title broken into lines that fit the figure."""

    return "\n".join(textwrap.wrap(text, width)) if text else text


def _save(fig, path):
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")


def _first_corner(res, name):
    """A quarter-car signal of a result: the body's, or the first corner's column of a per-corner one."""
    x = getattr(res, name)
    return x[:, 0] if x.ndim == 2 else x


def plot_responses(results: dict, path, title: str = "", t_max: float | None = None):
    """Body acceleration, suspension and tire deflection (of the first corner) against time, one line per
    strategy."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for name, res in results.items():
        sel = slice(None) if t_max is None else res.time_s <= t_max
        for ax, m in zip(axes, _LABELS):
            ax.plot(res.time_s[sel], _first_corner(res, m)[sel], lw=1, label=name)
    for ax, m in zip(axes, _LABELS):
        ax.set_ylabel(_LABELS[m])
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    # the legend right above the first panel, never over the data
    axes[0].legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=min(len(results), 5), fontsize=8, frameon=False)
    if title:
        fig.suptitle(wrap_title(title, 90))
    _save(fig, path)
    plt.close(fig)


def plot_force_deflection(results: dict, path, title: str = ""):
    """Figure 11: device force (or desired force) against suspension deflection (of the first corner)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for name, res in results.items():
        label = f"{name}: applied force" if res.strategy != "active" else f"{name}: force u = K y"
        sd, force, desired = res.suspension_deflection[1:, 0], res.device_force[1:, 0], res.desired_force[1:, 0]
        ax.plot(sd, force, lw=1, label=label)
        if np.any(np.isfinite(desired)) and not np.allclose(desired, force):
            ax.plot(sd, desired, lw=0.8, ls="--", label=f"{name}: desired force")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("suspension deflection z_s - z_t [m]")
    ax.set_ylabel("force [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(wrap_title(title, 60), fontsize=10)
    _save(fig, path)
    plt.close(fig)


def plot_fields(results: dict, path, title: str = "", t_max: float | None = None):
    """Figure 13: the field (of the first corner) against time."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(results), 1, figsize=(9, 2.6 * len(results)), sharex=True, squeeze=False)
    for ax, (name, res) in zip(axes[:, 0], results.items()):
        sel = slice(None) if t_max is None else res.time_s <= t_max
        ax.plot(res.time_s[sel], res.field_T[sel, 0], lw=0.8)
        ax.set_ylabel(f"{name}: B [T]")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(wrap_title(title, 90))
    _save(fig, path)
    plt.close(fig)


def plot_lag_sweep(lag: dict, metrics, path, title: str = "random road: effect of the field actuator's lag"):
    """Each metric against tau_B [ms], one line per strategy (``lag[strategy][tau] -> metrics``)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 3.8), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        for s, d in lag.items():
            taus = sorted(d)
            ax.plot([1e3 * t for t in taus], [d[t][m] for t in taus], "o-", ms=3, label=s)
        ax.set_xlabel("field actuator lag tau_B [ms]")
        ax.set_ylabel("RMS " + _LABELS.get(m, m))
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)


def plot_vehicle_responses(results: dict, path, title: str = ""):
    """A vehicle against time: body heave, pitch and roll accelerations, and each corner's suspension
    deflection."""
    plt = _pyplot()
    first = next(iter(results.values()))
    panels = [("body_acceleration", "heave acceleration [m/s²]")]
    if first.pitch_acceleration is not None:
        panels.append(("pitch_acceleration", "pitch acceleration [rad/s²]"))
    if first.roll_acceleration is not None:
        panels.append(("roll_acceleration", "roll acceleration [rad/s²]"))
    fig, axes = plt.subplots(len(panels) + 1, 1, figsize=(9, 2.4 * (len(panels) + 1)), sharex=True)
    for name, res in results.items():
        for ax, (attr, _) in zip(axes, panels):
            ax.plot(res.time_s, getattr(res, attr), lw=1, label=name)
        for corner, i in res.corners.items():
            axes[-1].plot(res.time_s, res.suspension_deflection[:, i], lw=0.9,
                          label=f"{name}, {corner}" if len(results) > 1 else corner)
    for ax, (_, label) in zip(axes, panels):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_ylabel("suspension deflection [m]")
    axes[-1].grid(True, alpha=0.3)
    axes[-1].legend(fontsize=8, ncol=4, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(wrap_title(title, 90))
    _save(fig, path)
    plt.close(fig)


def plot_series(series: dict, path, title: str = ""):
    """Responses against time from time-series columns (the CSV of ``simulate --out``), one line per
    strategy: ``series`` maps a strategy to its columns (``time_s`` and any of the quarter car's
    ``body_acceleration_m_s2``, ``suspension_deflection_m``, ``tire_deflection_m`` or a vehicle's
    ``<signal>_<corner>`` columns; the first corner is drawn)."""
    plt = _pyplot()
    first = next(iter(series.values()))
    wanted = []
    for stem, label in (("body_acceleration_m_s2", "body acceleration [m/s²]"),
                        ("suspension_deflection_m", "suspension deflection [m]"),
                        ("tire_deflection_m", "tire deflection [m]")):
        col = stem if stem in first else next((c for c in first if c.startswith(stem + "_")), None)
        if col is not None:
            wanted.append((col, label if col == stem else f"{label}, {col[len(stem) + 1:]}"))
    fig, axes = plt.subplots(len(wanted), 1, figsize=(9, 2.7 * len(wanted)), sharex=True, squeeze=False)
    for ax, (col, label) in zip(axes[:, 0], wanted):
        for name, cols in series.items():
            ax.plot(cols["time_s"], cols[col], lw=1, label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(wrap_title(title, 100))
    _save(fig, path)
    plt.close(fig)
