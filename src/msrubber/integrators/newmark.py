"""Newmark-beta time integration with Newton iterations on the residual (Eqs. 39-47 of the paper).

For ``M a + f_int(q, v) = f_ext(t)`` the average-acceleration rule (beta = 1/4, gamma = 1/2) gives::

    q_n = q_{n-1} + dt v_{n-1} + dt^2/4 (a_{n-1} + a_n)
    v_n = v_{n-1} + dt/2 (a_{n-1} + a_n)

and Newton corrections ``dq = -S^-1 R`` with ``q += dq``, ``v += 2/dt dq``, ``a += 4/dt^2 dq``
(Eqs. 44-46), ``S = 4 M/dt^2 + 2 C/dt + K + dF/dq`` (Eq. 47). The rule is second-order accurate and
conserves energy exactly for undamped linear systems.

:func:`newmark_kinematics`, :func:`newmark_acceleration`, :func:`newmark_update` and
:func:`newmark_correct` are compiled. The one engine (:mod:`msrubber.simulation.engine`) recovers each
step's velocity and acceleration with :func:`newmark_update`; its step matrix ``c4 M + c2 C + K`` and
right-hand side are the same two relations substituted into the equations of motion (written out in
its ``_linear_rhs``, the one place where they are). :func:`solve_newmark` is a general, plain driver for
any residual (used for tests and small systems).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from .._numba import njit

from ..exceptions import ConvergenceError, InputError

__all__ = ["newmark_kinematics", "newmark_acceleration", "newmark_update", "newmark_correct", "solve_newmark", "NewmarkResult"]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def newmark_kinematics(q_prev, v_prev, a_prev, a_new, dt):
    """Average-acceleration position and velocity at the end of a step, for a trial ``a_new``."""
    q = q_prev + dt * v_prev + 0.25 * dt * dt * (a_prev + a_new)
    v = v_prev + 0.5 * dt * (a_prev + a_new)
    return q, v


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def newmark_acceleration(q, q_prev, v_prev, a_prev, dt):
    """The acceleration at the end of a step that reaches position ``q`` (inverse of the rule above)."""
    return 4.0 / (dt * dt) * (q - q_prev - dt * v_prev) - a_prev


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def newmark_update(q, q_prev, v_prev, a_prev, dt):
    """Velocity and acceleration at the end of a step that reaches position ``q``: both Newmark
    relations, ``a = 4/dt^2 (q - q_prev - dt v_prev) - a_prev`` and ``v = v_prev + dt/2 (a_prev + a)``
    (what the engine does once its Newton iteration has found ``q``)."""
    a = newmark_acceleration(q, q_prev, v_prev, a_prev, dt)
    return v_prev + 0.5 * dt * (a_prev + a), a


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def newmark_correct(q, v, a, dq, dt):
    """Eqs. (44)-(46): a Newton correction that keeps the Newmark relations."""
    return q + dq, v + (2.0 / dt) * dq, a + (4.0 / (dt * dt)) * dq


@dataclass(frozen=True)
class NewmarkResult:
    """Trajectory: ``t[k]``, ``q[k]``, ``v[k]``, ``a[k]``; total Newton iterations."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    newton_iterations: int


def solve_newmark(mass: np.ndarray, residual: Callable, jacobian: Callable, q0, v0, dt: float, n_steps: int,
                  tol: float = 1e-3, max_iter: int = 25, on_step: Callable | None = None) -> NewmarkResult:
    """Integrate ``residual(t, q, v, a) = 0`` (``R = M a + f_int(q, v) - f_ext(t)``) over ``n_steps``.

    Parameters
    ----------
    mass : (n, n) array
        Mass matrix M (used for the initial acceleration).
    residual : callable
        ``residual(t, q, v, a) -> R`` [N].
    jacobian : callable
        ``jacobian(t, q, v, a, dt) -> S``, the derivative of R with respect to q along the Newmark
        relations (``4 M/dt^2 + 2 C/dt + K`` for a linear system).
    q0, v0 : arrays
        Initial state; the initial acceleration solves ``residual(0, q0, v0, a0) = 0``.
    tol : float
        Convergence tolerance on ``max |R|`` [N].
    on_step : callable, optional
        ``on_step(k, q, v, a)`` after step k has converged: the place to commit history variables
        (the last ``residual`` call of the step was at the converged point).

    Raises
    ------
    ConvergenceError
        If Newton does not converge within ``max_iter`` at some step; names the time and the residual.
    """
    if not (dt > 0 and np.isfinite(dt)):
        raise InputError(f"dt = {dt!r} s must be > 0")
    q = np.array(q0, dtype=float)
    v = np.array(v0, dtype=float)
    n = q.size
    a = np.linalg.solve(mass, -residual(0.0, q, v, np.zeros(n)))
    T = dt * np.arange(n_steps + 1)
    Q, V, A = (np.empty((n_steps + 1, n)) for _ in range(3))
    Q[0], V[0], A[0] = q, v, a
    total = 0
    for k in range(1, n_steps + 1):
        t = T[k]
        a_new = A[k - 1].copy()
        q, v = newmark_kinematics(Q[k - 1], V[k - 1], A[k - 1], a_new, dt)
        a = a_new
        for it in range(max_iter + 1):
            R = residual(t, q, v, a)
            if np.max(np.abs(R)) < tol:
                break
            if it == max_iter:
                raise ConvergenceError(f"Newton did not converge at t = {t:.6g} s: residual {np.max(np.abs(R)):.3g} N "
                                       f"after {max_iter} iterations")
            dq = np.linalg.solve(jacobian(t, q, v, a, dt), -R)
            q, v, a = newmark_correct(q, v, a, dq, dt)
            total += 1
        Q[k], V[k], A[k] = q, v, a
        if on_step is not None:
            on_step(k, q, v, a)
    return NewmarkResult(T, Q, V, A, total)
