"""Measured and model loops of rig records (force against displacement and against velocity)."""

from __future__ import annotations

import re

import numpy as np

from .._io import ensure_dir
from .modulus import _pyplot
from .simulation import _save, wrap_title


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name.rsplit(".", 1)[0]) or "record"


def plot_record_loops(result, directory, *, cycles: float = 2.0) -> list:
    """One PNG per record of ``result`` (a :class:`~msrubber.identification.rig_fit.RecordFitResult`):
    measured and model load against motion and against its rate, over ``cycles`` periods of motion in the
    middle of the record (the whole record if it is shorter). Returns the paths."""
    plt = _pyplot()
    folder = ensure_dir(directory)
    fitted = set(result.relative_rms_error["records"])
    load = "force [N]" if result.frame.units == "force" else "stress [Pa]"
    motion, rate = (("deflection [mm]", "velocity [mm/s]") if result.frame.units == "force" else
                    ("strain [-]", "strain rate [1/s]"))
    k = 1e3 if result.frame.units == "force" else 1.0
    paths = []
    for name, (inp, model) in result.predictions.items():
        x, xd, f = inp.x, inp.xd, inp.measured
        sel = _middle_cycles(x, inp.dt, cycles)
        err = (result.relative_rms_error if name in fitted else result.validation_relative_rms_error)["records"][name]
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
        for ax, h, lab in ((axes[0], x, motion), (axes[1], xd, rate)):
            ax.plot(k * h[sel], f[sel], color="k", lw=1.0, label="measured")
            ax.plot(k * h[sel], model[sel], color="C3", lw=1.0, ls="--", label=result.model)
            ax.set_xlabel(lab)
            ax.set_ylabel(load)
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(wrap_title(f"{name} ({'fitted' if name in fitted else 'predicted'}): relative RMS error "
                                f"{100 * err:.1f} %, {result.model}"), fontsize=10)
        path = folder / f"loops_{_safe(name)}.png"
        _save(fig, path)
        plt.close(fig)
        paths.append(path)
    return paths


def _middle_cycles(x, dt, cycles):
    """``cycles`` periods of ``x`` around the middle of the record (away from a rig's ramp-up and ramp-down),
    the period from the upward zero crossings; the whole record if it is shorter."""
    xc = x - np.mean(x)
    up = np.flatnonzero((xc[:-1] < 0) & (xc[1:] >= 0))
    if up.size >= 2:
        n = int(round(cycles * float(np.median(np.diff(up)))))
        if n < x.size:
            start = (x.size - n) // 2
            return slice(start, start + n)
    return slice(0, x.size)
