"""The integrator's options, shared by every vehicle (:mod:`msrubber.simulation.engine`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..exceptions import InputError

__all__ = ["IntegratorOptions"]


@dataclass(frozen=True)
class IntegratorOptions:
    """Newmark average acceleration with Newton (Eqs. 39-47).

    Attributes
    ----------
    newton_tol : float
        Residual tolerance [N] (the paper: 1e-3 N).
    newton_max : int
        Newton iterations per step before :class:`~msrubber.exceptions.ConvergenceError`.
    tangent : {"analytic", "fd"}
        Rubber tangent from the material kernel, or by finite differences (the paper's choice).
    paper_start : bool
        Use Eq. (39) (equilibrium with the new load and the old state) as the start acceleration of each
        step instead of the converged acceleration of the previous step (docs S2).
    """

    newton_tol: float = 1e-3
    newton_max: int = 30
    tangent: str = "analytic"
    paper_start: bool = False

    def __post_init__(self):
        if not (self.newton_tol > 0 and math.isfinite(self.newton_tol)):
            raise InputError(f"newton_tol = {self.newton_tol!r} N must be > 0")
        if int(self.newton_max) < 1:
            raise InputError(f"newton_max = {self.newton_max!r} must be >= 1")
        if self.tangent not in ("analytic", "fd"):
            raise InputError(f"tangent = {self.tangent!r}; choose 'analytic' or 'fd'")
