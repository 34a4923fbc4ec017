"""ISO 8608 classification of a measured road profile: its displacement PSD, Gd(n0) and waviness.

A measured profile carries the road's grade and has its own sampling. The profile is resampled onto a
uniform distance grid (linear interpolation at its median spacing), and its one-sided displacement PSD
``Gd(n)`` [m^3] over spatial frequency ``n`` [cycles/m] is Welch's estimate (Hann window, segments of a
quarter of the profile rounded down to a power of two samples, 50 % overlap), with each segment's
least-squares straight line removed (``detrend="linear"``: the grade over the segment) or only its mean
(``detrend="none"``). The estimate is averaged in third-octave bands of ``n`` (so that the many bins at
high ``n`` do not outweigh the few at low ``n``), over the part of ISO 8608's band 0.011-2.83
cycles/m that the profile covers: from four frequency bins of a segment (the lowest bins carry the
window's and the detrending's bias) to a quarter of the spatial sampling rate. Two straight lines are
fitted to ``log Gd`` against ``log (n / n0)``, ``n0`` = 0.1 cycles/m, by least squares over the bands:
with the waviness ``w = 2`` fixed, as ISO 8608 classifies (``gd_n0_m3`` and the class), and with ``w``
free (``gd_n0_free_m3`` and ``waviness``).

References
----------
ISO 8608:2016 Mechanical vibration - Road surface profiles - Reporting of measured data.
Welch P (1967) The use of fast Fourier transform for the estimation of power spectra. IEEE Trans.
Audio Electroacoust. 15(2):70-73. doi:10.1109/TAU.1967.1161901
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from .._io import atomic_write_text
from ..exceptions import DataError, InputError
from .profiles import ISO8608_N0, iso8608_class

__all__ = ["ISO8608_BAND", "N0", "RoadClassification", "classify_profile"]

#: ISO 8608's band of spatial frequency [cycles/m]
ISO8608_BAND = (0.011, 2.83)
#: reference spatial frequency [cycles/m]
N0 = ISO8608_N0
#: fewest samples of a profile to classify
MIN_SAMPLES = 256


@dataclass(frozen=True)
class RoadClassification:
    """The ISO 8608 classification of a profile (see the module docstring).

    Attributes
    ----------
    gd_n0_m3 : float
        Gd(n0) [m^3] of the fit with the waviness fixed at 2.
    waviness : float
        Waviness w [-] of the free fit.
    gd_n0_free_m3 : float
        Gd(n0) [m^3] of the free fit.
    road_class : str
        The ISO 8608 class A-H of ``gd_n0_m3``.
    band_cycles_per_m : tuple
        The part of ISO 8608's band used [cycles/m].
    frequency_cycles_per_m, psd_m3 : numpy.ndarray
        Welch's estimate, every bin.
    band_centres_cycles_per_m, band_psd_m3 : numpy.ndarray
        The third-octave band means that the fits use.
    spacing_m, length_m : float
        The uniform spacing and the length of the profile [m].
    detrend : str
        ``linear`` or ``none``.
    """

    gd_n0_m3: float
    waviness: float
    gd_n0_free_m3: float
    road_class: str
    band_cycles_per_m: tuple
    frequency_cycles_per_m: np.ndarray
    psd_m3: np.ndarray
    band_centres_cycles_per_m: np.ndarray
    band_psd_m3: np.ndarray
    spacing_m: float
    length_m: float
    detrend: str
    source: str = ""

    def to_dict(self) -> dict:
        """The ``msrubber road --classify --json`` object."""
        return {"gd_n0_m3": self.gd_n0_m3, "waviness": self.waviness, "gd_n0_free_m3": self.gd_n0_free_m3,
                "class": self.road_class, "band_cycles_per_m": list(self.band_cycles_per_m),
                "spacing_m": self.spacing_m, "length_m": self.length_m, "detrend": self.detrend,
                "bands": int(self.band_centres_cycles_per_m.size), "source": self.source}

    def summary(self) -> str:
        lo, hi = self.band_cycles_per_m
        return (f"{self.source or 'profile'}: ISO 8608 class {self.road_class}, Gd(n0) = {self.gd_n0_m3:.4g} m^3 "
                f"(w = 2); free fit Gd(n0) = {self.gd_n0_free_m3:.4g} m^3, w = {self.waviness:.3f}; band "
                f"{lo:.3g}-{hi:.3g} cycles/m, {self.length_m:.6g} m at {self.spacing_m:.4g} m")

    def to_csv(self, path) -> None:
        """The PSD: ``frequency_cycles_per_m, psd_m3`` (every Welch bin above 0), atomically."""

        keep = self.frequency_cycles_per_m > 0
        rows = ["frequency_cycles_per_m,psd_m3"] + [f"{n!r},{g!r}" for n, g in
                                                   zip(self.frequency_cycles_per_m[keep].tolist(),
                                                       self.psd_m3[keep].tolist())]
        atomic_write_text(path, "\n".join(rows) + "\n")

    def plot(self, path) -> None:
        """The PSD, its band means, both fits and the ISO 8608 class boundaries (PNG)."""
        from ..plotting.roads import plot_road_classification

        plot_road_classification(self, path)


def classify_profile(distance_m, elevation_m, detrend: str = "linear", source: str = "") -> RoadClassification:
    """Classify a profile ``elevation_m`` [m] sampled at ``distance_m`` [m] (increasing, any spacing).

    Raises
    ------
    InputError
        For an unknown ``detrend``.
    DataError
        For fewer than :data:`MIN_SAMPLES` samples, non-finite or non-increasing values, or a profile
        too short or too coarse to cover any of ISO 8608's band.
    """
    if detrend not in ("linear", "none"):
        raise InputError(f"detrend = {detrend!r}; choose 'linear' or 'none'")
    x = np.asarray(distance_m, dtype=float).ravel()
    z = np.asarray(elevation_m, dtype=float).ravel()
    where = source or "profile"
    if x.size != z.size:
        raise DataError(f"{where}: {x.size} distances but {z.size} elevations")
    if x.size < MIN_SAMPLES:
        raise DataError(f"{where}: {x.size} samples; a PSD needs at least {MIN_SAMPLES}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise DataError(f"{where}: a distance or elevation is not finite")
    if np.any(np.diff(x) <= 0):
        raise DataError(f"{where}: the distances must increase strictly")
    dx = float(np.median(np.diff(x)))
    n = int(math.floor((x[-1] - x[0]) / dx + 1e-9)) + 1
    grid = x[0] + dx * np.arange(n)
    zu = np.interp(grid, x, z)
    nperseg = 2 ** int(math.floor(math.log2(max(n // 4, 16))))
    f, G = signal.welch(zu, fs=1.0 / dx, window="hann", nperseg=nperseg, noverlap=nperseg // 2,
                        detrend="linear" if detrend == "linear" else "constant", scaling="density")
    df = f[1] - f[0]
    lo = max(ISO8608_BAND[0], 4.0 * df)
    hi = min(ISO8608_BAND[1], 0.25 / dx)
    if not lo < hi:
        raise DataError(f"{where}: {x[-1] - x[0]:.4g} m at {dx:.3g} m spacing covers none of ISO 8608's band "
                        f"{ISO8608_BAND[0]}-{ISO8608_BAND[1]} cycles/m (it resolves {lo:.3g}-{hi:.3g}); a longer or "
                        "finer profile is needed")
    # third-octave bands: centres N0 2^(k/3), edges a sixth of an octave either side
    k = np.arange(math.floor(3 * math.log2(lo / N0)), math.ceil(3 * math.log2(hi / N0)) + 1)
    centres, means = [], []
    for c in N0 * 2.0 ** (k / 3.0):
        a, b = max(c * 2 ** (-1 / 6), lo), min(c * 2 ** (1 / 6), hi)
        sel = (f >= a) & (f < b)
        if b > a and np.any(sel) and np.all(G[sel] > 0):
            centres.append(math.sqrt(a * b))
            means.append(float(np.mean(G[sel])))
    if len(centres) < 2:
        raise DataError(f"{where}: fewer than two third-octave bands of ISO 8608's band are covered "
                        f"({lo:.3g}-{hi:.3g} cycles/m)")
    u = np.log(np.array(centres) / N0)
    y = np.log(np.array(means))
    gd_fixed = float(math.exp(np.mean(y + 2.0 * u)))
    slope, intercept = np.polyfit(u, y, 1)
    return RoadClassification(gd_fixed, float(-slope), float(math.exp(intercept)), iso8608_class(gd_fixed),
                              (float(lo), float(hi)), f, G, np.array(centres), np.array(means), dx,
                              float(x[-1] - x[0]), detrend, source)
