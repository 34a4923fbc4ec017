"""Compiled simulation of any vehicle: n degrees of freedom, m MS-rubber devices (or active actuators).

``M q'' + C q' + K q + L^T F = T^T diag(k_t) z_g`` (:mod:`msrubber.vehicle.model`), integrated by
Newmark's average acceleration. With the Newmark relations ``a = c4 (q - q_p - dt v_p) - a_p`` and
``v = c2 (q - q_p) - v_p`` (c2 = 2/dt, c4 = 4/dt^2) a step reads ``A q + L^T F(L q) = r`` with
``A = c4 M + c2 C + K``. The linear part is eliminated exactly: ``q = A^-1 (r - L^T F)``, so the
unknowns are the m device deflections ``delta = L q``::

    g(delta) = delta - L A^-1 r + S F(delta) = 0,      S = L A^-1 L^T

solved by Newton with Jacobian ``I + S diag(dF/ddelta)`` (each device's tangent from the material
kernel) and a backtracking line search on the force residual ``S^-1 g``; for one device a bracket
keeps the iteration safe at friction kinks, as in the quarter-car kernel. The field of each device
comes from its strategy and inverse model, held over the step.

Strategy codes (:class:`VehicleLaw`, one per device, ``codes[i]``; each device at its own corner): 0 constant
field, 1 on-off skyhook on the body velocity at the corner, 2 desired force ``u_i = (G y)_i`` through the
inverse model (``y = Cq q + Cv v + Cz z_g`` on the previous step; plus ``k_lin delta`` in the ``linear+u``
force law), 3 ideal active force ``F = G y`` on the current step (a linear system, solved exactly; every
device or none). Devices may run different laws 0-2 (a semi-active front with a passive rear).
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np

from ._numba import njit
from .integrators.linear import solve_small_into
from .integrators.newmark import newmark_update
from .integrators.newton import safeguarded_step
from .inverse.kernels import PATH_ROWS, field_table, solve_into
from .materials.kernels import field_dependent, maxwell_coefficients, step_params_into

__all__ = ["run_vehicle", "VehicleLaw", "KernelStatus", "KernelRun", "VEHICLE_CODES"]


class VehicleLaw(enum.IntEnum):
    """The control law of a device, as the kernel's ``codes[i]``."""

    CONSTANT_FIELD = 0  #: passive-on / passive-off: a fixed field
    SKYHOOK_ON_OFF = 1  #: on-off skyhook on the body velocity at the corner
    SEMI_ACTIVE_FORCE = 2  #: a desired force u = G y through the inverse model
    ACTIVE = 3  #: the ideal actuator F = G y (a linear system, solved exactly)


class KernelStatus(enum.IntEnum):
    """How :func:`run_vehicle` ended."""

    OK = 0
    NEWTON_FAILED = 1

    @property
    def message(self) -> str:
        return {0: "converged", 1: "Newton did not converge"}[int(self)]


class KernelRun(NamedTuple):
    """The arrays of a run, one row per time step (the names of :func:`run_vehicle`'s return)."""

    q: np.ndarray  #: displacements [m, rad]
    v: np.ndarray  #: velocities [m/s, rad/s]
    a: np.ndarray  #: accelerations [m/s^2, rad/s^2]
    field: np.ndarray  #: applied field of each device [T]
    force: np.ndarray  #: force of each device [N]
    desired_force: np.ndarray  #: desired force of each device [N] (NaN without one)
    iterations: np.ndarray  #: Newton iterations per step
    status: KernelStatus
    fail_step: int
    fail_residual: float  #: force residual at the failing step [N]

    @classmethod
    def of(cls, out: tuple) -> "KernelRun":
        return cls(*out[:7], KernelStatus(int(out[7])), int(out[8]), float(out[9]))


#: the law names of earlier versions (kept for scripts that used them)
VEHICLE_CODES = {"constant-field": VehicleLaw.CONSTANT_FIELD, "skyhook-on-off": VehicleLaw.SKYHOOK_ON_OFF,
                 "semi-active-force": VehicleLaw.SEMI_ACTIVE_FORCE, "active": VehicleLaw.ACTIVE}


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _device_forces(cur, trial, delta, fp, sd, Af, decay, gain, F, dF, fd_tangent, probe):
    """Force [N] and tangent [N/m] of every device at deflections ``delta``; trial states into ``trial``.
    ``fp[i, :3]`` holds Eqs. (8)-(10) at device i's field of the step (computed when the field changes).
    ``fd_tangent``: the tangent by a forward difference of the material step (step ``1e-9 + 1e-7 |delta|``
    [m], as the quarter-car kernel; the paper's choice), the probe's state into ``probe``."""
    for i in range(delta.shape[0]):
        stress, tan = step_params_into(cur[i], delta[i] * sd[i], fp[i, 0], fp[i, 1], fp[i, 2], decay, gain, trial[i])
        F[i] = Af[i] * stress
        dF[i] = Af[i] * tan * sd[i]
        if fd_tangent:
            h = 1e-9 + 1e-7 * abs(delta[i])
            s_h, _ = step_params_into(cur[i], (delta[i] + h) * sd[i], fp[i, 0], fp[i, 1], fp[i, 2], decay, gain, probe[i])
            dF[i] = Af[i] * (s_h - stress) / h


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _matvec_into(Mat, x, out):
    """``out = Mat @ x`` (square, summed in column order, as the loops it replaces)."""
    for d in range(out.shape[0]):
        acc = 0.0
        for e in range(x.shape[0]):
            acc += Mat[d, e] * x[e]
        out[d] = acc


#: rows of the loop's scratch array (:func:`_steps`)
_VECTORS = ("rhs", "w", "q_pred", "d0", "delta", "delta_new", "F", "dF", "F_new", "dF_new", "g", "r", "step", "y",
            "u_mass", "u_damping", "a_start", "start_rhs")
(_RHS, _W, _QPRED, _D0, _DELTA, _DNEW, _F, _DF, _FN, _DFN, _G, _R, _STEP, _Y, _UM, _UC, _ASTART,
 _SRHS) = range(len(_VECTORS))


@njit(cache=True, nogil=True, error_model="numpy")
def run_vehicle(zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo, B_hi, klin, mode,
                Cq, Cv, Cz, G, p, Gm, eta, exact, state0, inv_method, inv_tol, inv_grid, newton_tol, newton_max,
                tau_B, slew, fd_tangent, paper_start, K, Minv, q0):
    """Simulate over the road samples ``zg[k, tire]`` at ``t = k dt``, from rest at ``q0`` (the static
    position on the first road samples).

    ``codes`` holds each device's law (int64, length m; 3 for all devices or none). ``Ainv`` is
    ``(c4 M + c2 C + K)^-1`` (for code 3: of the closed-loop matrix, see the module docstring),
    ``AiLT = Ainv L^T``; ``S = L Ainv L^T`` and ``Sinv`` its inverse (semi-active codes). Returns
    ``(q, v, a, B, F, F_des, iterations, status, fail_step, fail_residual)``: status 0 on success, 1 if
    Newton did not converge at ``fail_step``. ``fd_tangent``: the devices' tangents by finite differences
    (:func:`_device_forces`). ``paper_start``: each step starts from Eq. (39)'s acceleration, the
    equilibrium ``M a = T^T k_t z_g(t_k) - C v - K q - L^T F`` of the previous state under the new road
    load (``K`` the matrix of ``A``, ``Minv`` the inverse of ``M``), in place of the previous step's
    acceleration.
    """
    nsteps = zg.shape[0]
    n = M.shape[0]
    m = L.shape[0]
    Q = np.zeros((nsteps, n))
    V = np.zeros((nsteps, n))
    A = np.zeros((nsteps, n))
    Bs = np.zeros((nsteps, m))
    Fr = np.zeros((nsteps, m))
    Fd = np.full((nsteps, m), np.nan)
    iters = np.zeros(nsteps, dtype=np.int64)
    for d in range(n):
        Q[0, d] = q0[d]
    decay, gain_m = maxwell_coefficients(Gm, eta, dt, exact)
    cur = state0.copy()
    trial = state0.copy()
    probe = state0.copy()
    B_prev = np.full(m, -1.0)
    B_act = np.zeros(m)
    any_force = False
    for i in range(m):
        if codes[i] == 0:
            B_act[i] = Bconst[i]
            Bs[0, i] = Bconst[i]
        elif codes[i] == 2:
            any_force = True
    # the field-dependent parameters at the inverse model's fixed fields, once per run (every device shares
    # the material and the field range)
    table = field_table(B_lo, B_hi, inv_tol, inv_grid, p) if any_force else np.empty((0, 5))
    inv_work = np.empty(max(inv_grid, 2) + PATH_ROWS)
    # the loop's vectors, as rows of one scratch array (the loop itself allocates nothing)
    vec = np.zeros((len(_VECTORS), max(n, m, Cq.shape[0])))
    J = np.zeros((m, m))
    work = np.zeros((m, m + 1))
    fp = np.full((m, 4), np.nan)  # Eqs. (8)-(10) at each device's field of the step, and that field
    GCq = G @ Cq
    GCv = G @ Cv
    GCz = G @ Cz
    status, fail_k, fail_res = _steps(zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo,
                                      B_hi, klin, mode, Cq, Cv, Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method,
                                      inv_tol, inv_grid, table, inv_work, newton_tol, newton_max, tau_B, slew, any_force,
                                      Q, V, A, Bs, Fr, Fd, iters, cur, trial, B_prev, B_act, vec, J, work, fp,
                                      fd_tangent, probe, paper_start, K, Minv)
    return Q, V, A, Bs, Fr, Fd, iters, status, fail_k, fail_res


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def _steps(zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
           Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work, newton_tol,
           newton_max, tau_B, slew, any_force, Q, V, A, Bs, Fr, Fd, iters, cur, trial, B_prev, B_act, vec, J, work, fp,
           fd_tangent, probe, paper_start, K, Minv):
    """The time steps of :func:`run_vehicle`, on arrays that it allocated (this function allocates nothing
    and keeps no reference counts: see :func:`msrubber._numba.njit`). Returns ``(status, fail_step,
    fail_residual)``."""
    nsteps = zg.shape[0]
    n = M.shape[0]
    m = L.shape[0]
    ntire = T.shape[0]
    ny = Cq.shape[0]
    c2 = 2.0 / dt
    c4 = 4.0 / (dt * dt)
    lag = math.exp(-dt / tau_B) if tau_B > 0.0 else 0.0
    active = codes[0] == 3
    rhs, w, qp_pred = vec[_RHS, :n], vec[_W, :n], vec[_QPRED, :n]
    d0, delta, dnew, F, dF = vec[_D0, :m], vec[_DELTA, :m], vec[_DNEW, :m], vec[_F, :m], vec[_DF, :m]
    Fn, dFn, g, r, step = vec[_FN, :m], vec[_DFN, :m], vec[_G, :m], vec[_R, :m], vec[_STEP, :m]
    y = vec[_Y, :ny]
    um, uc = vec[_UM, :n], vec[_UC, :n]
    ap, srhs = vec[_ASTART, :n], vec[_SRHS, :n]
    for k in range(1, nsteps):
        # the step's start acceleration: the previous step's, or Eq. (39)'s equilibrium under the new load
        if paper_start:
            for d in range(n):
                acc = 0.0
                for j in range(ntire):
                    acc += T[j, d] * kt[j] * zg[k, j]
                for e in range(n):
                    acc -= C[d, e] * V[k - 1, e] + K[d, e] * Q[k - 1, e]
                for i in range(m):
                    acc -= L[i, d] * Fr[k - 1, i]
                srhs[d] = acc
            _matvec_into(Minv, srhs, ap)
        else:
            for d in range(n):
                ap[d] = A[k - 1, d]
        # right-hand side of A q + L^T F = r; the Newmark terms of the previous state once per degree of
        # freedom, and the predictor (the start acceleration held over the step)
        for e in range(n):
            um[e] = c4 * (Q[k - 1, e] + dt * V[k - 1, e]) + ap[e]
            uc[e] = c2 * Q[k - 1, e] + V[k - 1, e]
            qp_pred[e] = Q[k - 1, e] + dt * V[k - 1, e] + 0.5 * dt * dt * ap[e]
        for d in range(n):
            road = 0.0
            for j in range(ntire):
                road += T[j, d] * kt[j] * zg[k, j]
            acc = 0.0
            for e in range(n):
                acc += M[d, e] * um[e] + C[d, e] * uc[e]
            rhs[d] = road + acc
        if active:
            # active: F = G (Cq q + Cv v + Cz z_g) with v = c2 (q - q_p) - v_p, folded into Ainv by the caller
            for d in range(n):
                acc = 0.0
                for i in range(m):
                    t1 = 0.0
                    for e in range(n):
                        t1 += GCv[i, e] * (c2 * Q[k - 1, e] + V[k - 1, e])
                    for j in range(ntire):
                        t1 -= GCz[i, j] * zg[k, j]
                    acc += L[i, d] * t1
                rhs[d] += acc
            _matvec_into(Ainv, rhs, Q[k])
            for d in range(n):
                V[k, d], A[k, d] = newmark_update(Q[k, d], Q[k - 1, d], V[k - 1, d], ap[d], dt)
            for i in range(m):
                acc = 0.0
                for e in range(n):
                    acc += GCq[i, e] * Q[k, e] + GCv[i, e] * V[k, e]
                for j in range(ntire):
                    acc += GCz[i, j] * zg[k, j]
                Fr[k, i] = acc
                Fd[k, i] = acc
            continue
        # each device's predicted deflection
        for i in range(m):
            acc = 0.0
            for d in range(n):
                acc += L[i, d] * qp_pred[d]
            delta[i] = acc
        # --- fields for this step, from the measurements at t_{k-1}
        if any_force:
            for s in range(ny):
                acc = 0.0
                for d in range(n):
                    acc += Cq[s, d] * Q[k - 1, d] + Cv[s, d] * V[k - 1, d]
                for j in range(ntire):
                    acc += Cz[s, j] * zg[k - 1, j]
                y[s] = acc
        for i in range(m):
            B = 0.0
            if codes[i] == 0:
                B = Bconst[i]
            elif codes[i] == 1:
                vb = 0.0
                dl = 0.0
                for d in range(n):
                    vb += Bd[i, d] * V[k - 1, d]
                    dl += L[i, d] * Q[k - 1, d]
                B = Bon[i] if vb * dl > 0.0 else B_lo
            else:
                u = 0.0
                for s in range(ny):
                    u += G[i, s] * y[s]
                F_des = u + klin[i] * delta[i] if mode == 1.0 else u
                Fd[k, i] = F_des
                B, _, _, _ = solve_into(inv_method, cur[i], delta[i] * sd[i], F_des / Af[i], B_lo, B_hi, inv_tol,
                                        inv_grid, B_prev[i], p, decay, gain_m, table, inv_work)
            if tau_B > 0.0:
                B = B + (B_act[i] - B) * lag
            if slew > 0.0:
                B = min(max(B, B_act[i] - slew * dt), B_act[i] + slew * dt)
            B_act[i] = B
            B_prev[i] = B
            if B != fp[i, 3]:  # Eqs. (8)-(10) at the new field (a held field keeps them)
                fp[i, 0], fp[i, 1], fp[i, 2] = field_dependent(p, B)
                fp[i, 3] = B
            Bs[k, i] = B
        # --- the linear part, eliminated: q = w - Ainv L^T F, delta = d0 - S F
        _matvec_into(Ainv, rhs, w)
        for i in range(m):
            acc = 0.0
            for d in range(n):
                acc += L[i, d] * w[d]
            d0[i] = acc
        # --- Newton on the device deflections
        lo = -math.inf
        hi = math.inf
        converged = False
        res = math.inf
        _device_forces(cur, trial, delta, fp, sd, Af, decay, gain_m, F, dF, fd_tangent, probe)
        for it in range(newton_max + 1):
            for i in range(m):
                acc = delta[i] - d0[i]
                for j2 in range(m):
                    acc += S[i, j2] * F[j2]
                g[i] = acc
            res = 0.0
            for i in range(m):
                acc = 0.0
                for j2 in range(m):
                    acc += Sinv[i, j2] * g[j2]
                r[i] = acc
                res = max(res, abs(acc))
            if res < newton_tol:
                converged = True
                iters[k] = it
                break
            if it == newton_max:
                break
            if m == 1:
                # the 1 x 1 system of solve_small_into, written out (the same arithmetic)
                J00 = S[0, 0] * dF[0] + 1.0
                ok = J00 != 0.0
                step[0] = -g[0] / J00
            else:
                for i in range(m):
                    for j2 in range(m):
                        J[i, j2] = S[i, j2] * dF[j2]
                    J[i, i] += 1.0
                    g[i] = -g[i]
                ok = solve_small_into(J, g, work, step)
            if m == 1:
                # g is increasing in delta (1 + S dF > 0 on every branch): keep a bracket, bisect outside it
                delta[0], lo, hi = safeguarded_step(delta[0], r[0], delta[0] + step[0] if ok else math.nan,
                                                    delta[0] - r[0] * S[0, 0], lo, hi)
                _device_forces(cur, trial, delta, fp, sd, Af, decay, gain_m, F, dF, fd_tangent, probe)
                continue
            # several devices: damped Newton, the step halved until the force residual falls
            t = 1.0
            accepted = False
            for _ls in range(30):
                for i in range(m):
                    dnew[i] = delta[i] + t * step[i]
                _device_forces(cur, trial, dnew, fp, sd, Af, decay, gain_m, Fn, dFn, fd_tangent, probe)
                rn = 0.0
                for i in range(m):
                    acc = 0.0
                    for j2 in range(m):
                        gj = dnew[j2] - d0[j2]
                        for l2 in range(m):
                            gj += S[j2, l2] * Fn[l2]
                        acc += Sinv[i, j2] * gj
                    rn = max(rn, abs(acc))
                if rn < res or not ok:
                    accepted = True
                    break
                t *= 0.5
            for i in range(m):
                delta[i] = dnew[i]
                F[i] = Fn[i]
                dF[i] = dFn[i]
            if not accepted:
                break
        if not converged:
            return 1, k, res
        for d in range(n):
            acc = w[d]
            for i in range(m):
                acc -= AiLT[d, i] * F[i]
            Q[k, d] = acc
        for d in range(n):
            V[k, d], A[k, d] = newmark_update(Q[k, d], Q[k - 1, d], V[k - 1, d], ap[d], dt)
        for i in range(m):
            Fr[k, i] = F[i]
        cur, trial = trial, cur
    return 0, -1, 0.0
