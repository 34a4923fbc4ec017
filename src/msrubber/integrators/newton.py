"""The safeguarded Newton step of the simulation kernels (Eq. 47 with a bracket).

A step of the engine reduces to a scalar equation ``r(x) = 0`` when one device carries the
nonlinearity (the quarter car's suspension deflection, a one-device vehicle's device deflection). ``r``
is strictly increasing there: every branch of the rubber has a positive tangent. Newton alone can cycle
at the kinks of the friction law, so the kernels keep a bracket ``lo < root < hi`` from the signs of the
residuals seen, and take a bisection step whenever Newton would leave it (Dekker's safeguard). The
one engine (:mod:`msrubber.simulation.engine`) calls :func:`safeguarded_step` for every one-device vehicle,
and the rule is written once.
"""

from __future__ import annotations

import math

from .._numba import njit

__all__ = ["safeguarded_step"]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def safeguarded_step(x, residual, candidate, fallback, lo, hi):
    """The next iterate of an increasing scalar residual, and the updated bracket.

    Parameters
    ----------
    x : float
        The present iterate, whose residual is ``residual``.
    residual : float
        ``r(x)``: positive means the root lies below ``x``.
    candidate : float
        The Newton iterate (NaN when the tangent gave none).
    fallback : float
        The iterate to take when the bracket is still open on one side and ``candidate`` is not finite
        (a step along a safe constant slope).

    Returns
    -------
    (x_new, lo, hi)
        ``candidate`` if it lies strictly inside the bracket, else the bracket's midpoint once both ends
        are known, else ``fallback`` if ``candidate`` is not finite, else ``candidate``.
    """
    if residual > 0.0:
        hi = min(hi, x)
    else:
        lo = max(lo, x)
    x_new = candidate
    if not (lo < x_new < hi):
        if math.isfinite(lo) and math.isfinite(hi):
            x_new = 0.5 * (lo + hi)
        elif not math.isfinite(x_new):
            x_new = fallback
    return x_new, lo, hi
