"""Road profiles: the bump of Eq. (48), ISO 8608 random roads by the FFT method (Eq. 49), two correlated
tracks, and profiles read from CSV. Every profile is a :class:`RoadProfile`: elevation [m] on a uniform
time grid.

Each random profile takes an explicit seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import k1

from .._io import atomic_write_text, read_csv_columns, read_csv_header
from ..exceptions import DataError, InputError
from ..limits import MAX_SPEED_KMH, check_quantity, check_record, check_seed
from ..schema import check

__all__ = ["RoadProfile", "bump_road", "random_road", "random_road_pair", "track_coherence", "road_from_csv",
           "read_profile_csv", "detrend_grade", "ISO8608_CLASSES", "ISO8608_N0", "iso8608_gq", "iso8608_class",
           "road_psd"]

#: ISO 8608 geometric-mean displacement PSD Gd(n0) [m^3] at n0 = 0.1 cycles/m, waviness w = 2
#: (class A lies in [0, 32e-6), B in [32e-6, 128e-6), ... each class a factor 4 above the last).
ISO8608_CLASSES = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}
#: ISO 8608's reference spatial frequency n0 [cycles/m]
ISO8608_N0 = 0.1


def iso8608_class(gd_n0: float) -> str:
    """The ISO 8608 class A-H of a displacement PSD Gd(n0) [m^3] (w = 2): class A below 32e-6 m^3, then a
    factor 4 per class, each class from twice the previous one's geometric mean (H from 131072e-6)."""
    check_quantity("Gd(n0)", gd_n0, "m^3", low=0.0, low_open=True)
    i = 0 if gd_n0 < 32e-6 else min(7, int(math.floor(math.log(gd_n0 / 32e-6, 4) + 1e-12)) + 1)
    return "ABCDEFGH"[i]


def iso8608_gq(road_class: str) -> float:
    """Geometric-mean Gq(n0) [m^3] of an ISO 8608 class A-H (n0 = 0.1 cycles/m)."""
    try:
        return ISO8608_CLASSES[road_class.upper()]
    except (KeyError, AttributeError):
        raise InputError(f"unknown ISO 8608 road class {road_class!r}; choose one of {', '.join(ISO8608_CLASSES)}") from None


@dataclass(frozen=True)
class RoadProfile:
    """Road elevation under the wheel, sampled at ``time_s[k] = k dt``.

    Attributes
    ----------
    time_s : numpy.ndarray
        Sample times [s], uniform, starting at 0.
    elevation_m : numpy.ndarray
        Elevation z_g [m].
    kind : str
        ``bump``, ``random`` or ``file``.
    description : str
        Parameters of the profile.
    """

    time_s: np.ndarray
    elevation_m: np.ndarray
    kind: str
    description: str = ""

    @property
    def dt(self) -> float:
        return float(self.time_s[1] - self.time_s[0])

    def to_csv(self, path) -> None:
        """Write ``time_s, elevation_m`` (atomically)."""

        lines = ["time_s,elevation_m"]
        lines += [f"{t!r},{z!r}" for t, z in zip(self.time_s.tolist(), self.elevation_m.tolist())]
        atomic_write_text(path, "\n".join(lines) + "\n")


def _check_speed(speed) -> float:
    return check_quantity("speed", speed, "m/s", low=0.0, low_open=True, high=MAX_SPEED_KMH / 3.6)


def _grid(duration: float, dt: float, n: int | None = None) -> np.ndarray:
    steps = check_record(duration, dt)
    n = steps if n is None else n
    if n < 2:
        raise InputError(f"duration = {duration!r} s is shorter than two time steps of {dt!r} s")
    return dt * np.arange(n + 1)


def bump_road(height: float = 0.04, length: float = 5.0, speed: float = 25.0, duration: float = 2.0,
              dt: float = 1e-3) -> RoadProfile:
    """Eq. (48): ``z_g = H/2 (1 - cos(2 pi v t / L))`` for ``0 <= t <= L/v``, else 0.

    Parameters
    ----------
    height : float
        Bump height H [m].
    length : float
        Bump length L [m].
    speed : float
        Vehicle speed v [m/s].
    duration, dt : float
        Length of the profile and time step [s].
    """
    for name, v in (("height", height), ("length", length)):
        check_quantity(f"bump {name}", v, "m", low=0.0, low_open=True)
    _check_speed(speed)
    t = _grid(duration, dt)
    z = np.where(t <= length / speed, 0.5 * height * (1 - np.cos(2 * np.pi * speed * t / length)), 0.0)
    return RoadProfile(t, z, "bump", f"H = {height} m, L = {length} m, v = {speed} m/s")


def road_psd(f, gq_n0: float, speed: float, n0: float = 0.1):
    """Eq. (49): one-sided temporal displacement PSD ``Gq(f) = Gq(n0) v n0^2 / f^2`` [m^2/Hz]."""
    f = np.asarray(f, dtype=float)
    return gq_n0 * speed * n0**2 / f**2


def random_road(gq_n0: float = 64e-6, speed: float = 60 / 3.6, duration: float = 5.0, dt: float = 1e-3,
                seed: int = 0, n0: float = 0.1, n_min: float = 0.011, n_max: float = 2.83) -> RoadProfile:
    """Random road by the FFT method with random phases (Beaulieu & Tan 1997 in the paper).

    ``z_g(t) = sum_k sqrt(2 Gq(f_k) df) cos(2 pi f_k t + phi_k)`` over the lines ``f_k = k/T`` that fall in
    the spatial band ``[n_min, n_max]`` cycles/m times v (ISO 8608's 0.011-2.83 by default), with
    independent uniform phases from ``numpy.random.default_rng(seed)``. Evaluated by an inverse FFT.

    Parameters
    ----------
    gq_n0 : float
        Gq(n0) [m^3]; the paper's value is 64e-6 ("class C"; ISO 8608's class B mean, see
        docs/interpretations.md R1). :func:`iso8608_gq` gives a class's value.
    speed : float
        Vehicle speed v [m/s].
    duration, dt : float
        Length [s] and time step [s] (the sampling rate is 1/dt).
    seed : int
        Seed of the phases.
    """
    check_quantity("Gq(n0)", gq_n0, "m^3", low=0.0, low_open=True, high=1.0)
    _check_speed(speed)
    seed = check_seed(seed)
    if not 0 < n_min < n_max:
        raise InputError(f"need 0 < n_min < n_max, got {n_min!r}, {n_max!r} cycles/m")
    t = _grid(duration, dt)
    N = t.size - 1  # one period of the FFT grid
    T = N * dt
    f = np.fft.rfftfreq(N, dt)
    band = (f >= n_min * speed) & (f <= n_max * speed) & (f > 0)
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * np.pi, f.size)
    amp = np.zeros(f.size)
    amp[band] = np.sqrt(2 * road_psd(f[band], gq_n0, speed, n0) / T)
    # sum_k amp_k cos(2 pi f_k t + phi_k) = irfft with coefficients (N/2) amp e^{j phi}
    spec = 0.5 * N * amp * np.exp(1j * phases)
    z = np.fft.irfft(spec, N)
    z = np.concatenate([z, z[:1]])  # the profile at t = T closes the period
    return RoadProfile(t, z, "random", f"Gq(n0) = {gq_n0:g} m^3, n0 = {n0} 1/m, v = {speed:.6g} m/s, "
                       f"band {n_min}-{n_max} 1/m, seed = {seed}")


def track_coherence(n, track_width: float):
    """Coherence between two parallel wheel tracks of an isotropic road with waviness 2 [-].

    For an isotropic surface whose single-track PSD falls as ``n^-2``, the cross-spectrum of two tracks
    ``B`` apart, divided by the single-track PSD, is ``(2 pi n B) K1(2 pi n B)`` (K1: modified Bessel
    function of the second kind), which tends to 1 at long wavelengths and to 0 at short ones. Dodds CJ,
    Robson JD (1973) The description of road surface roughness. J. Sound Vib. 31(2):175-183,
    doi:10.1016/S0022-460X(73)80373-6.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    track_width : float
        Distance between the tracks [m].
    """

    x = 2 * np.pi * np.asarray(n, dtype=float) * float(track_width)
    with np.errstate(over="ignore", invalid="ignore"):
        c = np.where(x > 0, x * k1(np.maximum(x, 1e-300)), 1.0)
    return np.clip(np.nan_to_num(c, nan=0.0), 0.0, 1.0)


def random_road_pair(gq_n0: float = 64e-6, speed: float = 60 / 3.6, duration: float = 5.0, dt: float = 1e-3,
                     seed: int = 0, tracks: str = "correlated", track_width: float = 1.5, n0: float = 0.1,
                     n_min: float = 0.011, n_max: float = 2.83) -> tuple[RoadProfile, RoadProfile]:
    """Left and right tracks of a random road (Eq. 49 on each).

    ``tracks``: ``"identical"`` (both the left one), ``"independent"`` (the right from its own phases), or
    ``"correlated"``: the right track's spectrum is ``c(n) L + sqrt(1 - c^2) R`` of the left one's ``L``
    and independent phases ``R``, with the isotropic coherence :func:`track_coherence` for the track
    width [m]. Each track keeps the PSD of Eq. (49); the left track is ``random_road(..., seed)``.
    """
    check("tracks", tracks)
    check_quantity("track width", track_width, "m", low=0.0, low_open=True, high=10.0)
    left = random_road(gq_n0, speed, duration, dt, seed, n0, n_min, n_max)
    if tracks == "identical":
        return left, left
    seed_r = int(np.random.SeedSequence([check_seed(seed), 1]).generate_state(1)[0])
    indep = random_road(gq_n0, speed, duration, dt, seed_r, n0, n_min, n_max)
    if tracks == "independent":
        return left, RoadProfile(indep.time_s, indep.elevation_m, "random", indep.description + " (right track)")
    N = left.time_s.size - 1
    f = np.fft.rfftfreq(N, dt)
    c = track_coherence(np.maximum(f / speed, 1e-300), track_width)
    Lz = np.fft.rfft(left.elevation_m[:-1])
    Rz = np.fft.rfft(indep.elevation_m[:-1])
    z = np.fft.irfft(c * Lz + np.sqrt(1.0 - c**2) * Rz, N)
    z = np.concatenate([z, z[:1]])
    return left, RoadProfile(left.time_s, z, "random", left.description + f" (right track, coherent over {track_width:g} m)")


#: largest road elevation magnitude in a profile file [m] (above Everest: a wrong unit)
MAX_ELEVATION_M = 1.0e4


def read_profile_csv(path) -> tuple[str, np.ndarray, np.ndarray]:
    """``(axis, x, elevation)`` of a profile CSV: ``elevation_m`` [m] against ``time_s`` [s] or
    ``distance_m`` [m] (``axis`` names which), validated.

    Raises
    ------
    DataError
        For a malformed file (the message names the file, line and column), non-increasing times or
        distances, or an elevation beyond 1e4 m.
    """

    p = Path(path)
    names = read_csv_header(p, "road file", DataError)
    axis = "time_s" if "time_s" in names else ("distance_m" if "distance_m" in names else "time_s")
    cols = read_csv_columns(p, (axis, "elevation_m"))
    x = cols[axis]
    if x.size < 2 or np.any(np.diff(x) <= 0):
        raise DataError(f"{p}: column {axis} must increase strictly (at least two rows)")
    z_abs = np.abs(cols["elevation_m"])
    if np.max(z_abs) > MAX_ELEVATION_M:
        k = int(np.argmax(z_abs))
        raise DataError(f"{p}: elevation_m = {cols['elevation_m'][k]!r} in data row {k + 1} is beyond "
                        f"{MAX_ELEVATION_M:g} m (wrong unit?)")
    return axis, x, cols["elevation_m"]


def detrend_grade(x, z) -> np.ndarray:
    """``z`` [m] less its least-squares straight line over ``x`` (the road's mean grade)."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    slope, intercept = np.polyfit(x - x[0], z, 1)
    return z - (intercept + slope * (x - x[0]))


def road_from_csv(path, dt: float = 1e-3, speed: float | None = None, duration: float | None = None,
                  detrend: bool = False) -> RoadProfile:
    """A profile from a CSV file with ``elevation_m`` against ``time_s`` or ``distance_m``.

    Distance needs ``speed`` [m/s]. The profile is linearly interpolated onto a grid of step ``dt``
    [s], from 0 to the last sample (or to ``duration`` [s], which must not exceed the profile by more
    than half a step). ``detrend``: remove the profile's least-squares straight line first (a measured
    profile carries the road's grade, which the car would otherwise climb as a slow ramp).

    Raises
    ------
    DataError
        For a malformed file (the message names the file, line and column), non-increasing times or
        distances, an elevation beyond 1e4 m, a missing speed for a distance profile, or a profile
        shorter than ``duration``.
    """

    p = Path(path)
    axis, x, elevation = read_profile_csv(p)
    if axis == "distance_m":
        if speed is None:
            raise DataError(f"{p}: a profile against distance_m needs a speed (--speed-kmh)")
        _check_speed(speed)
        x = x / speed
    x = x - x[0]
    if detrend:
        elevation = detrend_grade(x, elevation)
    check_quantity("dt", dt, "s", low=0.0, low_open=True)
    covered = float(x[-1])
    if duration is None:
        # the whole profile, on the grid points that it covers
        t = _grid(covered, dt, n=int(math.floor(covered / dt + 1e-9)))
    else:
        t = _grid(duration, dt)
        if t[-1] > covered + 0.5 * dt:  # a fraction of a step beyond the end is the grid's rounding
            raise DataError(f"{p}: the profile covers {covered:.6g} s, shorter than the {t[-1]:.6g} s asked for")
    z = np.interp(t, x, elevation)
    return RoadProfile(t, z, "file", f"{p.name} ({axis}{', detrended' if detrend else ''})")
