"""Figures 2-5 of the paper: ``|G*|`` and loss factor against frequency, one line per field."""

from __future__ import annotations

import logging

import numpy as np

from .._io import atomic_path


def _pyplot():
    # with a read-only home, matplotlib falls back to a temporary config folder and logs two lines about
    # it; the figure is unaffected, and the CLI promises one-line messages only
    logging.getLogger("matplotlib").setLevel(logging.ERROR)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_modulus(model, strains, fields, frequencies, path, method="frequency", data=None, title=None):
    """Draw the model's ``|G*|`` [Pa] and loss factor [-] against frequency [Hz] into a PNG file.

    One column per strain amplitude, lines per field. ``data`` (a ``ModulusData``) adds measured dots.
    The file is written atomically.
    """
    plt = _pyplot()
    strains = list(strains)
    fields = list(fields)
    f_lo, f_hi = float(min(frequencies)), float(max(frequencies))
    if f_hi > f_lo and method == "frequency":
        f_line = np.geomspace(f_lo, f_hi, 200)
    else:
        f_line = np.array(sorted(set(float(f) for f in frequencies)))
    fig, axes = plt.subplots(2, len(strains), figsize=(4.2 * len(strains), 6.4), squeeze=False, sharex=True)
    cmap = plt.get_cmap("viridis")
    for j, g0 in enumerate(strains):
        for i, B in enumerate(fields):
            color = cmap(i / max(1, len(fields) - 1))
            res = model.dynamic_modulus(g0, B, f_line, method=method)
            axes[0, j].plot(f_line, res.magnitude / 1e3, color=color, label=f"{B:g} T")
            axes[1, j].plot(f_line, res.loss_factor, color=color)
            if data is not None:
                sel = np.isclose(data.strain_amplitude, g0) & np.isclose(data.field, B)
                if np.any(sel):
                    axes[0, j].plot(data.frequency[sel], data.magnitude[sel] / 1e3, "o", ms=3.5, color=color)
                    axes[1, j].plot(data.frequency[sel], data.loss_factor[sel], "o", ms=3.5, color=color)
        axes[0, j].set_title(f"strain amplitude {100 * g0:g} %")
        axes[1, j].set_xlabel("frequency [Hz]")
        axes[1, j].set_ylim(0, None)
    axes[0, 0].set_ylabel("|G*| [kPa]")
    axes[1, 0].set_ylabel("loss factor [-]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    # one legend for all panels, to the right of them: never over the data
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, title="field", fontsize=8, loc="center right", frameon=False)
    fig.suptitle(title or ("lines: model" + ("; dots: data" if data is not None else "")))
    fig.tight_layout(rect=(0, 0, 0.88, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
