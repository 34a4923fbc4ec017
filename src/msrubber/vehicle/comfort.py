"""Ride comfort and road holding: ISO 2631-1 frequency weighting Wk, weighted RMS, VDV, tire load.

The Wk weighting is built from its definition in ISO 2631-1:1997, Annex A: band limiting (2nd-order
Butterworth high pass at f1 = 0.4 Hz and low pass at f2 = 100 Hz), the acceleration-velocity
transition ``(1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)`` (f3 = f4 = 12.5 Hz, Q4 = 0.63), and the upward
step ``(1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2`` (f5 = 2.37 Hz, Q5 = 0.91,
f6 = 3.35 Hz, Q6 = 0.91). It reproduces the standard's table of weighting factors (at the nominal
one-third-octave frequencies) to 0.3 % (tested).

The digital filter (``design="prewarped"``, the default) is the bilinear transform of that analogue
filter section by section, each section pre-warped at its own frequency (f1, f2, f4 and the geometric
mean of f5 and f6), run at the signal's rate when that is at least 1 kHz (else the signal is up-sampled
by the smallest integer factor that reaches it, with SciPy's ``resample_poly`` filter, and the result
taken back at the input rate). At 1 kHz its magnitude is within 0.25 % of the analogue one up to
31.5 Hz, 0.75 % up to 63 Hz and 1.4 % at 80 Hz (3.3 % at 100 Hz), and it costs an eighth of the earlier
filter: ``design="oversampled"``, the bilinear transform of the whole analogue filter at an internal
rate of at least 4 kHz (within 0.1 % up to 63 Hz and 0.4 % at 100 Hz). On the paper's random road the
two give a_w and VDV within 1.3e-4 of each other (body accelerations carry little above 30 Hz);
docs/interpretations.md A2.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import signal

from .._numba import njit
from ..exceptions import InputError

__all__ = ["WK_PARAMETERS", "WE_PARAMETERS", "AXIS_FACTORS", "weighting_analog", "wk_analog", "wk_magnitude", "weighted_acceleration", "weighted_rms", "vdv",
           "vdv_of_weighted", "dynamic_tire_load", "GRAVITY"]

#: ISO 2631-1:1997 Annex A, weighting Wk (vertical whole-body vibration, seated): frequencies [Hz], Q [-]
WK_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35,
                 "Q6": 0.91}
#: ISO 2631-1:1997 Table 3, weighting We (rotational vibration of the seat, comfort): no upward step
WE_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 1.0, "f4": 1.0, "Q4": 0.63}
#: ISO 2631-1:1997 Table 1 and 8.2.3: axis multiplying factors for the point vibration total value of a
#: seated person (comfort): vertical 1.0, roll 0.63 m/rad, pitch 0.40 m/rad
AXIS_FACTORS = {"vertical": 1.0, "roll": 0.63, "pitch": 0.40}
WEIGHTINGS = {"Wk": WK_PARAMETERS, "We": WE_PARAMETERS}
#: standard gravity [m/s^2] (static wheel load)
GRAVITY = 9.80665


def weighting_analog(params=None):
    """Numerator and denominator (in s) of an ISO 2631-1 weighting (Annex A): band limiting, the
    acceleration-velocity transition and, where the weighting has one (Wk), the upward step."""
    num, den = np.array([1.0]), np.array([1.0])
    for n, d, _ in _sections(WK_PARAMETERS if params is None else params):
        num, den = np.polymul(num, n), np.polymul(den, d)
    return num, den


def wk_analog():
    """Numerator and denominator (in s) of the analogue Wk filter."""
    return weighting_analog(WK_PARAMETERS)


def wk_magnitude(frequency_Hz):
    """``|Wk(j 2 pi f)|`` [-] of the analogue filter."""
    num, den = wk_analog()
    _, h = signal.freqs(num, den, 2 * np.pi * np.asarray(frequency_Hz, dtype=float))
    return np.abs(h)


#: internal rate of each design [Hz]: the signal is up-sampled by an integer factor to at least this
DESIGN_RATES = {"prewarped": 1000.0, "oversampled": 4000.0}


def _oversampling(fs: float, design: str = "prewarped") -> int:
    return max(1, int(math.ceil(DESIGN_RATES[design] / fs)))


def _sections(p):
    """The analogue sections of a weighting, each ``(num, den, w0)`` with its own frequency [rad/s]."""
    w1, w2, w3, w4 = (2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4"))
    out = [([1.0, 0.0, 0.0], [1.0, math.sqrt(2) * w1, w1**2], w1),  # high pass (band limiting)
           ([w2**2], [1.0, math.sqrt(2) * w2, w2**2], w2),  # low pass (band limiting)
           ([1 / w3, 1.0], [1 / w4**2, 1 / (p["Q4"] * w4), 1.0], w4)]  # a-v transition
    if "f5" in p:
        w5, w6 = 2 * math.pi * p["f5"], 2 * math.pi * p["f6"]
        out.append(([(w5 / w6) ** 2 / w5**2, (w5 / w6) ** 2 / (p["Q5"] * w5), (w5 / w6) ** 2],
                    [1 / w6**2, 1 / (p["Q6"] * w6), 1.0], math.sqrt(w5 * w6)))  # upward step
    return out


def _bilinear_section(num, den, w_warp: float, fs: float) -> np.ndarray:
    """One analogue section as second-order sections at ``fs`` [Hz], exact at ``w_warp`` [rad/s]."""
    z, p, k = signal.tf2zpk(num, den)
    return signal.zpk2sos(*signal.bilinear_zpk(z, p, k, w_warp / (2.0 * math.tan(w_warp / (2.0 * fs)))))


def _prewarped_sos(params, fs: float) -> np.ndarray:
    """The section-wise pre-warped bilinear filter at ``fs`` [Hz]: each section exact at its own
    frequency (see the module docstring)."""
    return np.vstack([_bilinear_section(n, d, w0, fs) for n, d, w0 in _sections(params)])


def _weighting_sos(weighting: str, fs: float, design: str) -> np.ndarray:
    if design == "prewarped":
        return _prewarped_sos(WEIGHTINGS[weighting], fs)
    z, p, k = signal.tf2zpk(*weighting_analog(WEIGHTINGS[weighting]))
    return signal.zpk2sos(*signal.bilinear_zpk(z, p, k, fs))


@functools.lru_cache(maxsize=32)
def _wk_design(dt: float, weighting: str = "Wk", design: str = "prewarped"):
    """``(fir, m, sos)`` for a signal at step ``dt`` [s]: SciPy's ``resample_poly`` interpolation filter,
    the up-sampling factor, and the weighting filter at ``m / dt`` (the arguments of
    :func:`_upsample_sosfilt`). Designed once per sampling rate (the design costs several times the
    filtering of a 5 s record)."""
    m = _oversampling(1.0 / dt, design)
    # the filter that scipy.signal.resample_poly(x, m, 1) designs (window ('kaiser', 5.0), 10 m taps
    # each side), scaled by m
    fir = signal.firwin(20 * m + 1, 1.0 / m, window=("kaiser", 5.0)) * m if m > 1 else np.ones(1)
    sos = np.ascontiguousarray(_weighting_sos(weighting, m / dt, design))
    for a in (fir, sos):
        a.flags.writeable = False
    return fir, m, sos


@njit(nogil=True, error_model="numpy")
def _upsample_sosfilt(x, fir, m, sos):
    """``sosfilt(sos, resample_poly(x, m, 1))[::m]`` in one pass, without the up-sampled signal in memory.

    The up-sampling is SciPy's polyphase FIR: with ``xup`` = ``x`` with ``m - 1`` zeros after each
    sample, output ``k = i m + r`` is ``sum_t fir[t] xup[k + 10 m - t]``, that is
    ``sum_j fir[r + j m] x[i + 10 - j]``. The filter is SciPy's ``sosfilt`` (transposed direct form II).
    Compiled because it runs for every simulation of a Monte Carlo job (tested against SciPy to 1e-12).
    """
    n = x.size
    ns = sos.shape[0]
    z0 = np.zeros(ns)
    z1 = np.zeros(ns)
    out = np.empty(n)
    if m == 1:
        for i in range(n):
            v = x[i]
            for s in range(ns):
                y = sos[s, 0] * v + z0[s]
                z0[s] = sos[s, 1] * v - sos[s, 4] * y + z1[s]
                z1[s] = sos[s, 2] * v - sos[s, 5] * y
                v = y
            out[i] = v
        return out
    taps = (fir.size + m - 1) // m  # 21 for the 20 m + 1 taps of resample_poly
    pad = taps - 1
    xp = np.zeros(n + 2 * pad)
    xp[pad:pad + n] = x
    # u[r, i] = sum_j fir[r + j m] x[i + 10 - j], summed from the oldest sample (j = taps - 1) on: the
    # order of SciPy's upfirdn, so the result is the same to the last bit; the loop over i is innermost,
    # so that it runs as vector operations without reordering any sum
    u = np.zeros((m, n))
    for r in range(m):
        ur = u[r]
        for j in range(taps - 1, -1, -1):
            t = r + j * m
            if t >= fir.size:
                continue
            c = fir[t]
            xs = xp[pad + 10 - j:pad + 10 - j + n]
            for i in range(n):
                ur[i] += c * xs[i]
    for i in range(n):
        for r in range(m):
            v = u[r, i]
            for s in range(ns):
                y = sos[s, 0] * v + z0[s]
                z0[s] = sos[s, 1] * v - sos[s, 4] * y + z1[s]
                z1[s] = sos[s, 2] * v - sos[s, 5] * y
                v = y
            if r == 0:
                out[i] = v
    return out


def weighted_acceleration(acc, dt: float, method: str = "compiled", weighting: str = "Wk",
                          design: str = "prewarped") -> np.ndarray:
    """Weighted acceleration a_w(t) of samples ``acc`` at step ``dt`` [s]: ``weighting="Wk"`` for vertical
    acceleration [m/s^2], ``"We"`` for rotational acceleration [rad/s^2].

    ``method="compiled"`` (default) runs the cached filters in one compiled pass; ``"scipy"`` designs
    them afresh and calls ``scipy.signal.resample_poly`` and ``sosfilt`` (the reference; the two agree
    to 1e-12). ``design``: ``"prewarped"`` (default) or ``"oversampled"`` (the module docstring).
    """
    a = np.asarray(acc, dtype=float)
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"dt = {dt!r} s must be > 0")
    if a.size < 2 or not np.all(np.isfinite(a)):
        raise InputError("the acceleration needs at least two finite samples")
    if weighting not in WEIGHTINGS:
        raise InputError(f"weighting = {weighting!r}; choose {', '.join(WEIGHTINGS)}")
    if design not in DESIGN_RATES:
        raise InputError(f"design = {design!r}; choose {', '.join(DESIGN_RATES)}")
    if method == "scipy":
        m = _oversampling(1.0 / dt, design)
        x = signal.resample_poly(a, m, 1) if m > 1 else a
        y = signal.sosfilt(_weighting_sos(weighting, m / dt, design), x)
        return y[::m][: a.size]
    if method != "compiled":
        raise InputError(f"method = {method!r}; choose 'compiled' or 'scipy'")
    return _upsample_sosfilt(np.ascontiguousarray(a), *_wk_design(float(dt), weighting, design))


def vdv_of_weighted(aw, dt: float) -> float:
    """VDV ``(int a_w^4 dt)^(1/4)`` [m/s^1.75] of an already weighted acceleration."""
    return float(np.sum(np.asarray(aw) ** 4 * dt) ** 0.25)


def weighted_rms(acc, dt: float) -> float:
    """ISO 2631-1 frequency-weighted RMS acceleration a_w [m/s^2]."""
    aw = weighted_acceleration(acc, dt)
    return float(np.sqrt(np.mean(aw**2)))


def vdv(acc, dt: float) -> float:
    """Vibration dose value ``(int a_w^4 dt)^(1/4)`` [m/s^1.75] (ISO 2631-1, 6.3.2)."""
    return vdv_of_weighted(weighted_acceleration(acc, dt), dt)


def dynamic_tire_load(tire_deflection, k_t: float, m_s: float, m_t: float) -> float:
    """Road-holding index: RMS of ``k_t (z_t - z_g)`` over the static wheel load ``(m_s + m_t) g`` [-]."""
    return float(np.sqrt(np.mean((k_t * np.asarray(tire_deflection)) ** 2)) / ((m_s + m_t) * GRAVITY))
