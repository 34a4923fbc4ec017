"""Time integrators that know only a residual: Newmark-beta (average acceleration) with Newton."""

from .newmark import NewmarkResult, newmark_kinematics, solve_newmark

__all__ = ["NewmarkResult", "newmark_kinematics", "solve_newmark"]
