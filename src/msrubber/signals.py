"""Seeded random test signals (band-limited Gaussian noise by the FFT method)."""

from __future__ import annotations

import numpy as np

from .exceptions import InputError

__all__ = ["band_limited_noise"]


def band_limited_noise(n: int, dt: float, f_low: float, f_high: float, rng: np.random.Generator) -> np.ndarray:
    """Zero-mean, unit-RMS Gaussian noise with a flat spectrum on [f_low, f_high] [Hz] and none outside.

    Built in the frequency domain: independent complex Gaussian amplitudes on the band, zero elsewhere,
    inverse real FFT. ``n`` samples at spacing ``dt`` [s].
    """
    if n < 2 or dt <= 0:
        raise InputError(f"need n >= 2 samples and dt > 0, got n = {n!r}, dt = {dt!r} s")
    if not 0 <= f_low < f_high:
        raise InputError(f"need 0 <= f_low < f_high, got {f_low!r} Hz, {f_high!r} Hz")
    f = np.fft.rfftfreq(n, dt)
    band = (f >= f_low) & (f <= f_high) & (f > 0)
    if not np.any(band):
        raise InputError(f"no frequency line of the {n}-sample grid falls in [{f_low}, {f_high}] Hz")
    spec = np.zeros(f.size, dtype=complex)
    spec[band] = rng.standard_normal(band.sum()) + 1j * rng.standard_normal(band.sum())
    x = np.fft.irfft(spec, n)
    x -= x.mean()
    return x / np.sqrt(np.mean(x**2))
