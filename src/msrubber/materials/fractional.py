"""The fractional derivative element ``tau_ve = b D^a gamma``.

* Frequency domain, Eq. (1): ``b (j w)^a``.
* Time domain, Eq. (5): the Grünwald-Letnikov sum, with the ``dt^-a`` factor that the printed
  equation lacks (docs/interpretations.md)::

      D^a g(t_n) ~ dt^-a sum_{j=0}^{n} w_j g(t_{n-j}),   w_0 = 1,  w_j = w_{j-1} (j - 1 - a) / j

  It is first-order accurate and its cost grows as O(n^2) over n steps, since every step sums over
  the whole history.
* Two bounded-cost options:

  - ``memory=L`` (short-memory principle, Podlubny 1999): only the last L terms are summed; cost
    O(n L), error that grows with the neglected tail (measured in ``benchmarks/bench_fractional.py``
    and in the tests).
  - :func:`prony_approximation`: a sum of Maxwell elements fitted to ``b (j w)^a`` over a frequency
    band, which turns the element into the O(1)-per-step Maxwell kernel. Its accuracy inside the band
    is reported by the function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from ..exceptions import InputError
from .kernels import gl_history_sum, gl_weights

__all__ = [
    "fractional_modulus",
    "gl_derivative",
    "FractionalHistory",
    "PronySeries",
    "prony_approximation",
]


def fractional_modulus(omega, a, b):
    """``b (j omega)^a`` [Pa] for angular frequency ``omega`` [rad/s], Eq. (1)."""
    return b * (1j * np.asarray(omega, dtype=float)) ** a


def gl_derivative(values, dt, a, memory=None):
    """Grünwald-Letnikov fractional derivative of order ``a`` of samples ``values[k] = g(k dt)``.

    Parameters
    ----------
    values : array_like
        Samples on a uniform grid starting at t = 0 (the lower terminal) [any unit].
    dt : float
        Grid spacing [s].
    a : float
        Order, 0 < a < 1.
    memory : int, optional
        Short-memory length L (number of past samples kept); ``None`` keeps all.

    Returns
    -------
    numpy.ndarray
        ``D^a g`` at every grid point [unit s^-a]; first-order accurate in ``dt``.
    """
    g = np.ascontiguousarray(values, dtype=float)
    if dt <= 0 or not np.isfinite(dt):
        raise InputError(f"dt = {dt!r} must be a positive finite time step [s]")
    n = g.shape[0]
    w = gl_weights(a, n)
    mem = 0 if memory is None else int(memory)
    out = np.empty(n)
    for k in range(n):
        out[k] = g[k] + gl_history_sum(g, k, w, mem)
    return out * dt ** (-a)


class FractionalHistory:
    """Persistent (append-only, shareable) strain history on a uniform time grid.

    ``append`` returns a new history and leaves the old one valid, so a trial step never corrupts
    the committed history. Appending to the newest history reuses the buffer (amortised O(1));
    appending to an older one copies it.
    """

    __slots__ = ("_buf", "_n", "_tip", "dt")

    def __init__(self, initial_strain: float, dt: float | None = None, *, _buf=None, _n=1, _tip=None):
        if _buf is None:
            _buf = np.empty(64)
            _buf[0] = initial_strain
            _tip = [1]
        self._buf = _buf
        self._n = _n
        self._tip = _tip
        self.dt = dt

    def __len__(self) -> int:
        return self._n

    @property
    def values(self) -> np.ndarray:
        """Read-only view of the strains at t_0 .. t_{n-1} [-]."""
        v = self._buf[: self._n]
        v = v.view()
        v.flags.writeable = False
        return v

    def history_sum(self, w: np.ndarray, memory: int) -> float:
        return gl_history_sum(self._buf, self._n, w, memory)

    def append(self, strain: float, dt: float) -> "FractionalHistory":
        if self.dt is not None and abs(dt - self.dt) > 1e-12 * self.dt:
            raise InputError(
                f"the fractional element needs a constant time step: history uses dt = {self.dt!r} s, got {dt!r} s"
            )
        n = self._n
        if self._tip[0] == n and n < self._buf.shape[0]:
            buf, tip = self._buf, self._tip
        else:
            buf = np.empty(max(64, 2 * (n + 1)))
            buf[:n] = self._buf[:n]
            tip = [n]
        buf[n] = strain
        tip[0] = n + 1
        return FractionalHistory(0.0, dt, _buf=buf, _n=n + 1, _tip=tip)


@dataclass(frozen=True)
class PronySeries:
    """Maxwell elements that approximate ``b (j w)^a`` over ``[f_min, f_max]``.

    Attributes
    ----------
    G : numpy.ndarray
        Moduli [Pa].
    eta : numpy.ndarray
        Relaxation times [s].
    max_relative_error : float
        Largest ``|G_prony - b (jw)^a| / |b (jw)^a|`` on a dense check grid inside the band [-].
    band_Hz : tuple of float
        The fitted band [Hz].
    """

    G: np.ndarray
    eta: np.ndarray
    max_relative_error: float
    band_Hz: tuple[float, float]

    def modulus(self, omega):
        """Complex modulus of the series [Pa] at angular frequency ``omega`` [rad/s]."""
        jwt = 1j * np.asarray(omega, dtype=float)[..., None] * self.eta
        return np.sum(self.G * jwt / (1.0 + jwt), axis=-1)


def prony_approximation(a, b, f_min=0.5, f_max=200.0, per_decade=4):
    """Fit Maxwell elements (non-negative moduli, log-spaced times) to ``b (jw)^a``.

    Relative complex error is minimised by non-negative least squares (scipy ``nnls``) over a
    log-spaced frequency grid; relaxation times extend one decade beyond the band on each side.

    Parameters
    ----------
    a, b : float
        Fractional order [-] and coefficient [Pa s^a].
    f_min, f_max : float
        Band [Hz] over which the fit must hold.
    per_decade : int
        Relaxation times per decade; 4 gives about 1% error for a ~ 0.2, 6 about 0.1%.

    Returns
    -------
    PronySeries
    """
    if not (0 < f_min < f_max):
        raise InputError(f"need 0 < f_min < f_max, got f_min = {f_min!r} Hz, f_max = {f_max!r} Hz")
    w_lo, w_hi = 2 * np.pi * f_min, 2 * np.pi * f_max
    decades = np.log10(w_hi / w_lo) + 2.0
    n = max(2, int(np.ceil(decades * per_decade)) + 1)
    eta = np.logspace(np.log10(0.1 / w_hi), np.log10(10.0 / w_lo), n)
    w_fit = np.logspace(np.log10(w_lo), np.log10(w_hi), 20 * n)
    target = fractional_modulus(w_fit, a, b)
    jwt = 1j * w_fit[:, None] * eta
    basis = (jwt / (1.0 + jwt)) / np.abs(target)[:, None]
    A = np.vstack([basis.real, basis.imag])
    rhs = np.concatenate([(target / np.abs(target)).real, (target / np.abs(target)).imag])
    G, _ = nnls(A, rhs)
    keep = G > 0
    series = PronySeries(G[keep], eta[keep], 0.0, (float(f_min), float(f_max)))
    w_chk = np.logspace(np.log10(w_lo), np.log10(w_hi), 500)
    ref = fractional_modulus(w_chk, a, b)
    err = float(np.max(np.abs(series.modulus(w_chk) - ref) / np.abs(ref)))
    return PronySeries(series.G, series.eta, err, series.band_Hz)
