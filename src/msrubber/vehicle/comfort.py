"""Ride comfort and road holding: ISO 2631-1 frequency weighting Wk, weighted RMS, VDV, tire load.

The Wk weighting is built from its definition in ISO 2631-1:1997, Annex A: band limiting (2nd-order
Butterworth high pass at f1 = 0.4 Hz and low pass at f2 = 100 Hz), the acceleration-velocity
transition ``(1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)`` (f3 = f4 = 12.5 Hz, Q4 = 0.63), and the upward
step ``(1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2`` (f5 = 2.37 Hz, Q5 = 0.91,
f6 = 3.35 Hz, Q6 = 0.91). It reproduces the standard's table of weighting factors (at the nominal
one-third-octave frequencies) to 0.3 % (tested).

The digital filter is the bilinear transform of that analogue filter, run at an internal rate of at
least 4 kHz (the signal is up-sampled by an integer factor and the result taken back at the input
rate); its magnitude stays within 1 % of the analogue one up to 0.08 of the input sampling rate
(80 Hz at 1 kHz).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from ..exceptions import InputError

__all__ = ["WK_PARAMETERS", "wk_analog", "wk_magnitude", "weighted_acceleration", "weighted_rms", "vdv",
           "dynamic_tire_load", "GRAVITY"]

#: ISO 2631-1:1997 Annex A, weighting Wk (vertical whole-body vibration, seated): frequencies [Hz], Q [-]
WK_PARAMETERS = {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35,
                 "Q6": 0.91}
#: standard gravity [m/s^2] (static wheel load)
GRAVITY = 9.80665


def wk_analog():
    """Numerator and denominator (in s) of the analogue Wk filter."""
    p = WK_PARAMETERS
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    sections = [
        ([1.0, 0.0, 0.0], [1.0, math.sqrt(2) * w1, w1**2]),  # high pass (band limiting)
        ([w2**2], [1.0, math.sqrt(2) * w2, w2**2]),  # low pass (band limiting)
        ([1 / w3, 1.0], [1 / w4**2, 1 / (p["Q4"] * w4), 1.0]),  # a-v transition
        ([(w5 / w6) ** 2 / w5**2, (w5 / w6) ** 2 / (p["Q5"] * w5), (w5 / w6) ** 2],
         [1 / w6**2, 1 / (p["Q6"] * w6), 1.0]),  # upward step
    ]
    num, den = np.array([1.0]), np.array([1.0])
    for n, d in sections:
        num, den = np.polymul(num, n), np.polymul(den, d)
    return num, den


def wk_magnitude(frequency_Hz):
    """|Wk(j 2 pi f)| [-] of the analogue filter."""
    num, den = wk_analog()
    _, h = signal.freqs(num, den, 2 * np.pi * np.asarray(frequency_Hz, dtype=float))
    return np.abs(h)


def _oversampling(fs: float) -> int:
    return max(1, int(math.ceil(4000.0 / fs)))


def _wk_sos(fs_internal: float):
    z, p, k = signal.tf2zpk(*wk_analog())
    return signal.zpk2sos(*signal.bilinear_zpk(z, p, k, fs_internal))


def weighted_acceleration(acc, dt: float) -> np.ndarray:
    """Wk-weighted acceleration a_w(t) [m/s^2] of samples ``acc`` [m/s^2] at step ``dt`` [s]."""
    a = np.asarray(acc, dtype=float)
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"dt = {dt!r} s must be > 0")
    if a.size < 2 or not np.all(np.isfinite(a)):
        raise InputError("the acceleration needs at least two finite samples")
    m = _oversampling(1.0 / dt)
    x = signal.resample_poly(a, m, 1) if m > 1 else a
    y = signal.sosfilt(_wk_sos(m / dt), x)
    return y[::m][: a.size]


def weighted_rms(acc, dt: float) -> float:
    """ISO 2631-1 frequency-weighted RMS acceleration a_w [m/s^2]."""
    aw = weighted_acceleration(acc, dt)
    return float(np.sqrt(np.mean(aw**2)))


def vdv(acc, dt: float) -> float:
    """Vibration dose value ``(int a_w^4 dt)^(1/4)`` [m/s^1.75] (ISO 2631-1, 6.3.2)."""
    aw = weighted_acceleration(acc, dt)
    return float(np.sum(aw**4 * dt) ** 0.25)


def dynamic_tire_load(tire_deflection, k_t: float, m_s: float, m_t: float) -> float:
    """Road-holding index: RMS of ``k_t (z_t - z_g)`` over the static wheel load ``(m_s + m_t) g`` [-]."""
    return float(np.sqrt(np.mean((k_t * np.asarray(tire_deflection)) ** 2)) / ((m_s + m_t) * GRAVITY))
