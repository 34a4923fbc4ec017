"""Compiled helpers shared by the inverse models (the MS rubber's field, the MR damper's current): numbers
only, no physics."""

from __future__ import annotations

from ._numba import njit

__all__ = ["bracket_distance"]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def bracket_distance(a, b, prev):
    """How far the bracket ``[a, b]`` lies from the previous solution ``prev`` (0 when it holds it); with
    ``prev < 0`` (none), ``a`` itself, so that the lowest bracket wins. The rule by which the robust
    inverse models choose among several roots (docs/interpretations.md I4)."""
    if prev < 0.0:
        return a
    if prev < a:
        return a - prev
    if prev > b:
        return prev - b
    return 0.0
