"""The displacement PSD of a road profile against ISO 8608's classes."""

from __future__ import annotations

import numpy as np

from ..roads import ISO8608_CLASSES
from ..roads import ISO8608_N0 as N0
from .modulus import _pyplot
from .simulation import _save, wrap_title


def plot_road_classification(cl, path) -> None:
    """Welch's PSD, its third-octave means, the fits (w = 2 and free) and the class boundaries, log-log."""

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    lo, hi = cl.band_cycles_per_m
    f = cl.frequency_cycles_per_m
    keep = (f > 0) & (f >= 0.5 * lo) & (f <= 2.0 * hi)
    ax.loglog(f[keep], cl.psd_m3[keep], color="0.7", lw=0.8, label="Welch estimate")
    ax.loglog(cl.band_centres_cycles_per_m, cl.band_psd_m3, "o", color="k", ms=4, label="third-octave means")
    n = np.geomspace(lo, hi, 50)
    ax.loglog(n, cl.gd_n0_m3 * (n / N0) ** -2, color="C3", lw=2,
              label=f"w = 2: Gd(n0) = {cl.gd_n0_m3:.3g} m³ (class {cl.road_class})")
    ax.loglog(n, cl.gd_n0_free_m3 * (n / N0) ** -cl.waviness, "--", color="C0",
              label=f"free: Gd(n0) = {cl.gd_n0_free_m3:.3g} m³, w = {cl.waviness:.2f}")
    nb = np.geomspace(0.011, 2.83, 20)
    for c, g in ISO8608_CLASSES.items():  # the boundary above each class: twice its geometric mean
        if c != "H":
            ax.loglog(nb, 2.0 * g * (nb / N0) ** -2, color="0.85", lw=0.8, zorder=0)
    for c, g in ISO8608_CLASSES.items():
        ax.text(2.83, g * (2.83 / N0) ** -2, f" {c}", va="center", fontsize=8, color="0.5")
    ax.axvspan(lo, hi, color="C2", alpha=0.06, label="band used")
    ax.set_xlim(0.5 * min(lo, 0.011), 2.0 * max(hi, 2.83))
    ax.set_ylim(float(np.min(cl.band_psd_m3)) / 30.0, float(np.max(cl.band_psd_m3)) * 30.0)
    ax.set_xlabel("spatial frequency n [cycles/m]")
    ax.set_ylabel("displacement PSD Gd(n) [m³]")
    ax.set_title(wrap_title(f"{cl.source or 'profile'}: ISO 8608 class {cl.road_class}"))
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(True, which="both", alpha=0.2)
    _save(fig, path)
    plt.close(fig)
