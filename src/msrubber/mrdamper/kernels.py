"""Compiled (numba) kernels of the phenomenological Bouc-Wen model of an MR damper: the one definition
of its equations (Spencer, Dyke, Sain & Carlson 1997, J. Eng. Mech. 123(3):230-238, Eqs. (2)-(7)).

Equations, with the deflection x [m], its rate xd [m/s] and the effective (filtered) current or voltage
u [A or V]::

    F   = c1 yd + k1 x + f0                                  (force on the body [N]; f0 = -k1 x0)
    yd  = (alpha z + c0 xd + k0 (x - y)) / (c0 + c1)          (internal displacement y [m])
    zd  = -gamma |xd - yd| z |z|^(n-1) - beta (xd - yd) |z|^n + A (xd - yd)
    alpha = alpha_a + alpha_b u,  c1 = c1a + c1b u,  c0 = c0a + c0b u

Spencer's first-order filter of the command (eta) is the field actuator's lag ``tau_b = 1/eta``; it
is applied by the caller before the step, with the same recursion as the MS-rubber field actuator
(docs/interpretations.md D1).

Flat layouts
------------
``p`` (float64[13])::

    [alpha_a, alpha_b, c0a, c0b, c1a, c1b, k0, k1, f0, gamma, beta, A, n]

``state`` (float64[4])::

    [0] x   deflection at the last committed step [m]
    [1] xd  deflection rate at the last committed step [m/s]
    [2] z   evolutionary (hysteretic) variable [m]
    [3] y   internal displacement [m]

Integration (docs/interpretations.md D2): a step from the committed state to ``(x, xd)`` is split into
``nsub`` equal substeps with x and xd linear in time over the step; each substep is backward Euler on
(z, y), solved by Newton's method on the 2x2 system with its analytic Jacobian. Backward Euler is
L-stable: the Bouc-Wen equation is very stiff near yield (its rate reaches ``n (beta + gamma) |z|^(n-1)
|xd - yd|``, thousands per second), where the trapezoidal rule would ring. It is first-order accurate;
the substep sets the accuracy (a test holds it to a stiff ODE solver).
"""

from __future__ import annotations

import math

import numpy as np
from .._numba import njit
from .._rootfind import bracket_distance

__all__ = ["N_PARAMS", "N_STATE", "PARAM_NAMES", "step_into", "simulate_path", "substeps_for", "required_current"]

PARAM_NAMES = ("alpha_a", "alpha_b", "c0a", "c0b", "c1a", "c1b", "k0", "k1", "f0", "gamma", "beta", "A", "n")
N_PARAMS = len(PARAM_NAMES)
N_STATE = 4
#: Newton's tolerance on the substep's z and y increments (relative to the saturation level of z)
_TOL = 1e-12
_MAX_ITER = 40


def substeps_for(dt: float, max_substep: float) -> int:
    """Substeps of a step ``dt`` [s] so that none is longer than ``max_substep`` [s]."""
    return max(1, int(math.ceil(dt / max_substep - 1e-9)))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _powabs(z, n):
    a = abs(z)
    if n == 2.0:
        return a * a
    if a == 0.0:
        return 0.0
    return a ** n


@njit(cache=True, nogil=True, error_model="numpy")
def _substep(z0, y0, x, xd, h, alpha, c0, c1, k0, gamma, beta, A, n):
    """One backward-Euler substep of (z, y) to the substep's end, where the deflection is x and its rate
    xd. Returns (z, y, yd, converged).

    The exact z never leaves [-M, M], M = max(|z0|, z_sat), z_sat = (A/(beta + gamma))^(1/n) (at z_sat
    loading stops, and unloading moves z inwards); Newton's iterates are projected onto it. A result
    counts as converged only with a positive Jacobian determinant there: for a long substep in unloading
    the backward-Euler equation can have a second, spurious root, where it is negative (the caller then
    splits the substep).
    """
    cs = c0 + c1
    z = z0
    y = y0
    zsat = (A / (beta + gamma)) ** (1.0 / n)
    M = max(abs(z0), zsat)
    ok = False
    for _ in range(_MAX_ITER):
        yd = (alpha * z + c0 * xd + k0 * (x - y)) / cs
        w = xd - yd
        az = abs(z)
        zn = _powabs(z, n)
        zn1 = zn / az if az > 0.0 else (1.0 if n == 1.0 else 0.0)  # |z|^(n-1)
        sw = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
        sz = 1.0 if z > 0.0 else (-1.0 if z < 0.0 else 0.0)
        zd = -gamma * abs(w) * z * zn1 - beta * w * zn + A * w
        # residuals of backward Euler
        r1 = z - z0 - h * zd
        r2 = y - y0 - h * yd
        # partial derivatives
        dzd_dw = -gamma * sw * z * zn1 - beta * zn + A
        dzd_dz_w = -(gamma * abs(w) + beta * w * sz) * n * zn1
        dyd_dz = alpha / cs
        dyd_dy = -k0 / cs
        j11 = 1.0 - h * (dzd_dz_w - dzd_dw * dyd_dz)
        j12 = -h * (-dzd_dw * dyd_dy)
        j21 = -h * dyd_dz
        j22 = 1.0 - h * dyd_dy
        det = j11 * j22 - j12 * j21
        if det == 0.0 or not math.isfinite(det):
            break
        dz = (r1 * j22 - r2 * j12) / det
        dy = (j11 * r2 - j21 * r1) / det
        z_new = min(max(z - dz, -M), M)
        dz = z - z_new
        z = z_new
        y -= dy
        if abs(dz) <= _TOL * M and abs(dy) <= _TOL * (abs(y) + M):
            ok = det > 0.0
            break
    yd = (alpha * z + c0 * xd + k0 * (x - y)) / cs
    return z, y, yd, ok


#: the finest split of a substep whose Newton iterations did not converge (2**_MAX_SPLIT pieces)
_MAX_SPLIT = 6


@njit(cache=True, nogil=True, error_model="numpy")
def step_into(state, x, xd, u, dt, nsub, p, out):
    """One step of ``dt`` [s] to deflection ``x`` [m] and rate ``xd`` [m/s] at effective current ``u``,
    in ``nsub`` substeps.

    A substep whose Newton iterations do not converge (the rate changes too much within it, or the
    n = 1 kink at z = 0) is done again in 2, 4, ... pieces, up to 2**6, from the same start.
    ``state`` (float64[4], not modified) is the committed state; ``out`` receives the new one.
    Returns ``(force [N], converged)``; ``converged`` is False if even the finest split failed somewhere
    (the state is then the last iterate).
    """
    alpha = p[0] + p[1] * u
    c0 = p[2] + p[3] * u
    c1 = p[4] + p[5] * u
    k0, k1, f0, gamma, beta, A, n = p[6], p[7], p[8], p[9], p[10], p[11], p[12]
    x0, xd0 = state[0], state[1]
    z, y = state[2], state[3]
    yd = 0.0
    ok_all = True
    for j in range(nsub):
        s0 = j / nsub
        pieces = 1
        while True:
            zt, yt = z, y
            ok = True
            for i in range(1, pieces + 1):
                s = s0 + i / (pieces * nsub)
                zt, yt, yd, oki = _substep(zt, yt, x0 + s * (x - x0), xd0 + s * (xd - xd0), dt / (nsub * pieces),
                                           alpha, c0, c1, k0, gamma, beta, A, n)
                if not oki:
                    ok = False
                    break
            if ok or pieces >= 2**_MAX_SPLIT:
                break
            pieces *= 2
        z, y = zt, yt
        ok_all = ok_all and ok
    out[0] = x
    out[1] = xd
    out[2] = z
    out[3] = y
    return c1 * yd + k1 * x + f0, ok_all


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_path(x, xd, u, dt, nsub, p, state0):
    """Force along a deflection path: ``x[k]``, ``xd[k]`` and the effective current ``u[k]`` at
    ``t = (k+1) dt``, from ``state0`` (not modified). Returns ``(force[n], final_state, failures)``, with
    ``failures`` the number of steps whose Newton iterations did not converge."""
    n = x.shape[0]
    a = state0.copy()
    b = np.empty_like(state0)
    force = np.empty(n)
    bad = 0
    for k in range(n):
        f, ok = step_into(a, x[k], xd[k], u[k], dt, nsub, p, b)
        force[k] = f
        if not ok:
            bad += 1
        a, b = b, a
    return force, a, bad


@njit(cache=True, nogil=True, error_model="numpy")
def required_current(state, x, xd, target, u_lo, u_hi, tol, n_grid, u_prev, dt, nsub, p, work):
    """The inverse model of the damper: the command ``u`` in ``[u_lo, u_hi]`` whose step to ``(x, xd)``
    gives the force ``target`` [N], by trial steps from ``state`` (never modified; ``work`` is a scratch
    state of 4 entries).

    The force need not be monotone in u (alpha z changes sign with z), so, as the MS-rubber inverse's
    robust method: every sign change of ``g(u) = target - F(u)`` on a grid of ``n_grid`` commands, then
    bisection to ``tol`` on the bracket nearest ``u_prev`` (``u_prev < 0``: the lowest); without a sign
    change, the grid command of the least ``|g|``, flagged saturated. Returns ``(u, force, saturated,
    evaluations)``.
    """
    m = n_grid if n_grid >= 2 else 2
    h = (u_hi - u_lo) / (m - 1)
    best_dist = math.inf
    best_i = -1
    g_prev = 0.0
    g_a = 0.0
    min_abs = math.inf
    min_i = 0
    f_min = 0.0
    n = 0
    for i in range(m):
        u = u_lo + i * h if i < m - 1 else u_hi
        f, _ = step_into(state, x, xd, u, dt, nsub, p, work)
        n += 1
        g = target - f
        if g == 0.0:
            return u, f, False, n
        if abs(g) < min_abs:
            min_abs = abs(g)
            min_i = i
            f_min = f
        if i > 0 and g_prev * g < 0.0:
            dist = bracket_distance(u - h, u, u_prev)
            if dist < best_dist:
                best_dist = dist
                best_i = i
                g_a = g_prev
        g_prev = g
    if best_i < 0:
        return (u_lo + min_i * h if min_i < m - 1 else u_hi), f_min, True, n
    lo = u_lo + (best_i - 1) * h
    hi = u_lo + best_i * h if best_i < m - 1 else u_hi
    g_lo = g_a
    f_lo, _ = step_into(state, x, xd, lo, dt, nsub, p, work)
    f_hi, _ = step_into(state, x, xd, hi, dt, nsub, p, work)
    n += 2
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        f_mid, _ = step_into(state, x, xd, mid, dt, nsub, p, work)
        n += 1
        g_mid = target - f_mid
        if g_mid == 0.0:
            return mid, f_mid, False, n
        if g_lo * g_mid < 0.0:
            hi, f_hi = mid, f_mid
        else:
            lo, f_lo, g_lo = mid, f_mid, g_mid
    if abs(target - f_lo) <= abs(target - f_hi):
        return lo, f_lo, False, n
    return hi, f_hi, False, n
