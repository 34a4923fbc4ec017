"""The one simulation engine: any vehicle, n degrees of freedom, m devices (MS-rubber mounts, MR dampers, or
active actuators).

``M q'' + C q' + K q + L^T F = T^T diag(k_t) z_g`` (:mod:`msrubber.vehicle.model`; the quarter car of Sec.
3.2, Eqs. 32-37, is its n = 2, m = 1 instance), integrated by Newmark's average acceleration (Eqs. 39-46).
With the Newmark relations ``a = c4 (q - q_p - dt v_p) - a_p`` and ``v = c2 (q - q_p) - v_p`` (c2 = 2/dt,
c4 = 4/dt^2) a step reads ``A q + L^T F(L q) = r`` with ``A = c4 M + c2 C + K``. The linear part is
eliminated exactly: ``q = A^-1 (r - L^T F)``, so the unknowns are the m device deflections ``delta = L q``::

    g(delta) = delta - L A^-1 r + S F(delta) = 0,      S = L A^-1 L^T

solved by Newton (Eq. 47) with Jacobian ``I + S diag(dF/ddelta)`` (each device's tangent from its kernel,
or by finite differences) and, for several devices, a backtracking line search on the force
residual ``S^-1 g``; for one device ``g`` is increasing and a bracket keeps the iteration safe at friction
kinks (:func:`msrubber.integrators.newton.safeguarded_step`). The field of each device comes from its law
(:class:`msrubber.control.laws.Law`, ``codes[i]``) and the inverse model, held over the step, through
the actuator's lag and slew limit.

Devices (``kinds[i]``, :class:`~msrubber.vehicle.device.DeviceKind`): 0 the MS rubber (the material step of
:mod:`msrubber.materials.kernels` at the device's field; its inverse, Eqs. 12-18); 1 the MR damper (the
Bouc-Wen step of :mod:`msrubber.mrdamper.kernels` at the device's command, its rate from Newmark's
velocities, its preload left out; its inverse ``required_current``; docs/interpretations.md D4). An MR
damper's "field" is its command (current or voltage) wherever a field is read or returned.

Laws: 0 constant field; 1 on-off skyhook on the body velocity at the corner; 2 desired force
``u_i = (G y)_i`` through the inverse model (``y = Cq q + Cv v + Cz z_g`` on the previous step; plus
``k_lin delta`` in the ``linear+u`` force law); 3 ideal active force ``F = G y`` on the current step (a
linear system, solved exactly; every device or none).

Speed: the step is specialised for the built-in vehicles' sizes (the loops over degrees of freedom,
devices and tires get constant trip counts, :func:`_make_steps`), and one device takes a scalar Newton
path; any other size runs the same source with its sizes read at run time.
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np

from .._numba import njit
from ..integrators.linear import solve_small_into
from ..integrators.newmark import newmark_update
from ..integrators.newton import safeguarded_step
from ..inverse.kernels import PATH_ROWS, field_table, solve_into
from ..materials.kernels import field_dependent, maxwell_coefficients, step_params_into
from ..mrdamper.kernels import N_PARAMS as _N_BW, PARAM_NAMES as _BW_NAMES, required_current
from ..mrdamper.kernels import step_into as bouc_wen_step_into
from ..control.laws import Law
from ..vehicle.device import DeviceKind
from .metrics import N_CORNER, N_METRICS, run_metrics

__all__ = ["run_vehicle", "run_and_measure", "KernelStatus", "KernelRun", "SPECIALISED_SIZES", "DEVICE_ROW",
           "N_DEVICE_PARAMS", "MR_DAMPER_STATE"]

_CONSTANT = int(Law.CONSTANT_FIELD)
_ON_OFF = int(Law.SKYHOOK_ON_OFF)
_FORCE = int(Law.SEMI_ACTIVE_FORCE)
_ACTIVE = int(Law.ACTIVE)
_MR_DAMPER = int(DeviceKind.MR_DAMPER)

#: a device's row of ``dpar``: an MR damper's 13 Bouc-Wen parameters
#: (:data:`msrubber.mrdamper.kernels.PARAM_NAMES`), its substeps per step and its command range [A or V];
#: an MS-rubber device's row is unused (the material ``p`` and the field range are shared)
DEVICE_ROW = ("bouc_wen", "substeps", "command_lower", "command_upper")
_NSUB, _U_LO, _U_HI = _N_BW, _N_BW + 1, _N_BW + 2
_F0 = _BW_NAMES.index("f0")  # the preload, left out of the force on the body
N_DEVICE_PARAMS = _N_BW + 3
#: the entries of an MR damper's state row (the first four of the device's row of the state arrays)
MR_DAMPER_STATE = 4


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


# ---------------------------------------------------------------------------------------------- step pieces
# Each piece is inlined into the step loop (numba's IR inliner), so that the loop is one function without
# calls between its parts; ``n``, ``m``, ``nt`` are the loop's (constant in a specialisation).

@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _matvec_into(Mat, x, out, rows, cols):
    """``out = Mat[:rows, :cols] @ x`` summed in column order."""
    for d in range(rows):
        acc = 0.0
        for e in range(cols):
            acc += Mat[d, e] * x[e]
        out[d] = acc


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _start_acceleration(k, paper_start, zg, T, kt, C, K, L, Minv, Q, V, A, Fr, ap, srhs, n, m, nt):
    """The step's start acceleration into ``ap``: the previous step's, or Eq. (39)'s equilibrium
    ``M a = T^T k_t z_g(t_k) - C v - K q - L^T F`` of the previous state under the new road load."""
    if paper_start:
        for d in range(n):
            acc = 0.0
            for j in range(nt):
                acc += T[j, d] * kt[j] * zg[k, j]
            for e in range(n):
                acc -= C[d, e] * V[k - 1, e] + K[d, e] * Q[k - 1, e]
            for i in range(m):
                acc -= L[i, d] * Fr[k - 1, i]
            srhs[d] = acc
        _matvec_into(Minv, srhs, ap, n, n)
    else:
        for d in range(n):
            ap[d] = A[k - 1, d]


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _linear_rhs(k, dt, zg, M, C, T, kt, Q, V, ap, qp_pred, rhs, n, nt):
    """The right-hand side ``r`` of ``A q + L^T F = r`` (the Newmark terms of the previous state) and the
    predictor ``qp_pred`` (the start acceleration held over the step)."""
    c2 = 2.0 / dt
    c4 = 4.0 / (dt * dt)
    for e in range(n):
        qp_pred[e] = Q[k - 1, e] + dt * V[k - 1, e] + 0.5 * dt * dt * ap[e]
    for d in range(n):
        road = 0.0
        for j in range(nt):
            road += T[j, d] * kt[j] * zg[k, j]
        acc = 0.0
        for e in range(n):
            # the mass and damping terms of the previous state (recomputed per row: the same numbers, no
            # scratch vector between the loops)
            um = c4 * (Q[k - 1, e] + dt * V[k - 1, e]) + ap[e]
            uc = c2 * Q[k - 1, e] + V[k - 1, e]
            acc += M[d, e] * um + C[d, e] * uc
        rhs[d] = road + acc


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _active_step(k, dt, zg, L, Ainv, GCq, GCv, GCz, Q, V, A, Fr, Fd, ap, rhs, n, m, nt):
    """The ideal actuator: ``F = G (Cq q + Cv v + Cz z_g)`` with ``v = c2 (q - q_p) - v_p`` folded into
    ``Ainv`` by the caller; one linear solve."""
    c2 = 2.0 / dt
    for d in range(n):
        acc = 0.0
        for i in range(m):
            t1 = 0.0
            for e in range(n):
                t1 += GCv[i, e] * (c2 * Q[k - 1, e] + V[k - 1, e])
            for j in range(nt):
                t1 -= GCz[i, j] * zg[k, j]
            acc += L[i, d] * t1
        rhs[d] += acc
    _matvec_into(Ainv, rhs, Q[k], n, n)
    for d in range(n):
        V[k, d], A[k, d] = newmark_update(Q[k, d], Q[k - 1, d], V[k - 1, d], ap[d], dt)
    for i in range(m):
        acc = 0.0
        for e in range(n):
            acc += GCq[i, e] * Q[k, e] + GCv[i, e] * V[k, e]
        for j in range(nt):
            acc += GCz[i, j] * zg[k, j]
        Fr[k, i] = acc
        Fd[k, i] = acc


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _actuate(B, B_act, lag, slew, dt):
    """The applied field after the actuator: a first-order lag (exact for a command held over the step),
    then the slew limit; 0 disables either."""
    if lag > 0.0:
        B = B + (B_act - B) * lag
    if slew > 0.0:
        B = min(max(B, B_act - slew * dt), B_act + slew * dt)
    return B


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _damper_rate(cur, i, d, dt):
    """An MR damper's deflection rate [m/s] at deflection ``d`` [m] by Newmark's velocity relation, from its
    committed deflection and rate (``cur[i, 0]``, ``cur[i, 1]``): ``L v = (2/dt)(delta - delta_p) - L v_p``."""
    return 2.0 / dt * (d - cur[i, 0]) - cur[i, 1]


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _device_force(cur, trial, probe, i, d, fp, sd, Af, decay, gain, fd_tangent, kinds, dpar, dt, dampers):
    """Force [N] and tangent [N/m] of device i at deflection ``d`` [m]; its trial state into ``trial[i]``.

    An MS-rubber device: ``fp[i, :3]`` holds Eqs. (8)-(10) at the device's field of the step.
    ``fd_tangent``: the tangent by a forward difference of the material step (step ``1e-9 + 1e-7 |d|``
    [m], the paper's choice), the probe's state into ``probe[i]``. An MR damper (``kinds[i]``): the
    Bouc-Wen step at the command ``fp[i, 3]`` to ``d`` and its Newmark rate, without the preload ``f0``;
    its tangent is always that forward difference (the rate moves with the deflection, ``2/dt`` per m).
    ``dampers`` (a constant of the step loop): whether any device is a damper; False removes the branch.
    """
    if dampers and kinds[i] == _MR_DAMPER:
        rate = _damper_rate(cur, i, d, dt)
        nsub = int(dpar[i, _NSUB])
        F, _ = bouc_wen_step_into(cur[i], d, rate, fp[i, 3], dt, nsub, dpar[i, :_N_BW], trial[i])
        h = 1e-9 + 1e-7 * abs(d)
        F_h, _ = bouc_wen_step_into(cur[i], d + h, rate + 2.0 / dt * h, fp[i, 3], dt, nsub, dpar[i, :_N_BW], probe[i])
        return F - dpar[i, _F0], (F_h - F) / h
    stress, tan = step_params_into(cur[i], d * sd[i], fp[i, 0], fp[i, 1], fp[i, 2], decay, gain, trial[i])
    F = Af[i] * stress
    dF = Af[i] * tan * sd[i]
    if fd_tangent:
        h = 1e-9 + 1e-7 * abs(d)
        s_h, _ = step_params_into(cur[i], (d + h) * sd[i], fp[i, 0], fp[i, 1], fp[i, 2], decay, gain, probe[i])
        dF = Af[i] * (s_h - stress) / h
    return F, dF


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _device_forces(cur, trial, probe, delta, fp, sd, Af, decay, gain, F, dF, fd_tangent, kinds, dpar, dt, dampers, m):
    """:func:`_device_force` of every device, into ``F`` and ``dF``."""
    for i in range(m):
        F[i], dF[i] = _device_force(cur, trial, probe, i, delta[i], fp, sd, Af, decay, gain, fd_tangent, kinds, dpar,
                                    dt, dampers)


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _sensors(k, zg, Cq, Cv, Cz, Q, V, y, n, nt):
    """The measured outputs ``y = Cq q + Cv v + Cz z_g`` at t_{k-1} (what the laws see for step k)."""
    for s in range(Cq.shape[0]):
        acc = 0.0
        for d in range(n):
            acc += Cq[s, d] * Q[k - 1, d] + Cv[s, d] * V[k - 1, d]
        for j in range(nt):
            acc += Cz[s, j] * zg[k - 1, j]
        y[s] = acc


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _law_command(k, i, code, Bconst, Bon, B_lo, klin, mode, G, L, Bd, Q, V, y, Fd, delta, kinds, dpar, dampers, n):
    """Device i's law for step k (held over the step, Fig. 9): ``(command, True)`` for a constant field or
    the on-off skyhook on the corner's body velocity and deflection (off: the bottom of the device's
    range); ``(desired force [N], False)`` for a desired-force law (also into ``Fd``), which the inverse
    model turns into a command (:func:`_inverse_command`)."""
    if code == _CONSTANT:
        return Bconst[i], True
    if code == _ON_OFF:
        vb = 0.0
        dl = 0.0
        for d in range(n):
            vb += Bd[i, d] * V[k - 1, d]
            dl += L[i, d] * Q[k - 1, d]
        if vb * dl > 0.0:
            return Bon[i], True
        return (dpar[i, _U_LO] if dampers and kinds[i] == _MR_DAMPER else B_lo), True
    u = 0.0
    for s in range(G.shape[1]):
        u += G[i, s] * y[s]
    F_des = u + klin[i] * delta[i] if mode == 1.0 else u
    Fd[k, i] = F_des
    return F_des, False


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _inverse_command(i, F_des, delta, cur, probe, sd, Af, B_lo, B_hi, B_prev, p, decay, gain_m, inv_method, inv_tol,
                     inv_grid, table, inv_work, kinds, dpar, dt, dampers):
    """The command of device i that gives the desired force ``F_des`` [N] at its predicted deflection,
    started from its previous command ``B_prev[i]`` (-1 before the first step): an MS rubber's field [T]
    by Eqs. (12)-(18), or an MR damper's current or voltage
    (:func:`msrubber.mrdamper.kernels.required_current`, its trial states in ``probe[i]``)."""
    if dampers and kinds[i] == _MR_DAMPER:
        c, _, _, _ = required_current(cur[i], delta[i], _damper_rate(cur, i, delta[i], dt), F_des + dpar[i, _F0],
                                      dpar[i, _U_LO], dpar[i, _U_HI], inv_tol, inv_grid, B_prev[i], dt,
                                      int(dpar[i, _NSUB]), dpar[i, :_N_BW], probe[i])
        return c
    B, _, _, _ = solve_into(inv_method, cur[i], delta[i] * sd[i], F_des / Af[i], B_lo, B_hi, inv_tol, inv_grid,
                            B_prev[i], p, decay, gain_m, table, inv_work)
    return B


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _newton_one(cur, trial, probe, fp, sd, Af, decay, gain_m, fd_tangent, kinds, dpar, dt, dampers, S, Sinv, d0,
                delta0, newton_tol, newton_max):
    """One device: Newton on the scalar ``g(delta) = delta - d0 + S F(delta)``, increasing in delta
    (``1 + S dF > 0`` on every branch), with a bracket and bisection outside it. Returns ``(converged,
    iterations, residual [N], delta, F)``."""
    lo = -math.inf
    hi = math.inf
    delta = delta0
    F, dF = _device_force(cur, trial, probe, 0, delta, fp, sd, Af, decay, gain_m, fd_tangent, kinds, dpar, dt, dampers)
    res = math.inf
    for it in range(newton_max + 1):
        g = delta - d0 + S[0, 0] * F
        r = Sinv[0, 0] * g
        res = abs(r)
        if res < newton_tol:
            return True, it, res, delta, F
        if it == newton_max:
            break
        J00 = S[0, 0] * dF + 1.0
        cand = delta + (-g / J00) if J00 != 0.0 else math.nan
        delta, lo, hi = safeguarded_step(delta, r, cand, delta - r * S[0, 0], lo, hi)
        F, dF = _device_force(cur, trial, probe, 0, delta, fp, sd, Af, decay, gain_m, fd_tangent, kinds, dpar, dt,
                              dampers)
    return False, newton_max, res, delta, F


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def _newton_many(cur, trial, probe, fp, sd, Af, decay, gain_m, fd_tangent, kinds, dpar, dt, dampers, S, Sinv, d0, delta,
                 F, dF, dnew, Fn, dFn, g, step, J, work, newton_tol, newton_max, m):
    """Several devices: damped Newton on ``g(delta) = delta - d0 + S F(delta)``, the step halved until
    the force residual ``S^-1 g`` falls. ``delta`` and ``F`` hold the result. Returns ``(converged,
    iterations, residual [N])``."""
    res = math.inf
    _device_forces(cur, trial, probe, delta, fp, sd, Af, decay, gain_m, F, dF, fd_tangent, kinds, dpar, dt, dampers, m)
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
            res = max(res, abs(acc))
        if res < newton_tol:
            return True, it, res
        if it == newton_max:
            break
        for i in range(m):
            for j2 in range(m):
                J[i, j2] = S[i, j2] * dF[j2]
            J[i, i] += 1.0
            g[i] = -g[i]
        ok = solve_small_into(J, g, work, step)
        t = 1.0
        accepted = False
        for _ls in range(30):
            for i in range(m):
                dnew[i] = delta[i] + t * step[i]
            _device_forces(cur, trial, probe, dnew, fp, sd, Af, decay, gain_m, Fn, dFn, fd_tangent, kinds, dpar, dt,
                           dampers, m)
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
    return False, newton_max, res


#: rows of the loop's scratch array
_VECTORS = ("rhs", "w", "q_pred", "d0", "delta", "delta_new", "F", "dF", "F_new", "dF_new", "g", "step", "y",
            "a_start", "start_rhs")
(_RHS, _W, _QPRED, _D0, _DELTA, _DNEW, _F, _DF, _FN, _DFN, _G, _STEP, _Y, _ASTART, _SRHS) = range(len(_VECTORS))


def _make_steps(N: int, M: int, NT: int, DAMPERS: bool):
    """The step loop, for N degrees of freedom, M devices and NT tires (-1: read from the arrays), with MR
    dampers among the devices or not (``DAMPERS``). The sizes and the flag are closure constants, so numba
    compiles (and caches) one loop per size with constant trip counts, and the MS-rubber-only loops carry no
    damper branch; the source is one."""

    @njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
    def steps(zg, dt, M_, C, K, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, Minv, codes, Bconst, Bon, B_lo, B_hi, klin,
              mode, Cq, Cv, Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work,
              newton_tol, newton_max, tau_B, slew, fd_tangent, paper_start, any_force, kinds, dpar, Q, V, A, Bs, Fr,
              Fd, iters, cur, trial, probe, B_act, B_prev, vec, J, work, fp):
        """The time steps of :func:`run_vehicle` on arrays that it allocated (this function allocates
        nothing and keeps no reference counts: see :func:`msrubber._numba.njit`). Returns ``(status,
        fail_step, fail_residual)``."""
        n = M_.shape[0] if N < 0 else N
        m = L.shape[0] if M < 0 else M
        nt = T.shape[0] if NT < 0 else NT
        nsteps = zg.shape[0]
        lag = math.exp(-dt / tau_B) if tau_B > 0.0 else 0.0
        active = codes[0] == _ACTIVE
        rhs, w, qp_pred = vec[_RHS, :n], vec[_W, :n], vec[_QPRED, :n]
        d0, delta, dnew, F, dF = vec[_D0, :m], vec[_DELTA, :m], vec[_DNEW, :m], vec[_F, :m], vec[_DF, :m]
        Fn, dFn, g, step = vec[_FN, :m], vec[_DFN, :m], vec[_G, :m], vec[_STEP, :m]
        y = vec[_Y]
        ap, srhs = vec[_ASTART, :n], vec[_SRHS, :n]
        for k in range(1, nsteps):
            _start_acceleration(k, paper_start, zg, T, kt, C, K, L, Minv, Q, V, A, Fr, ap, srhs, n, m, nt)
            _linear_rhs(k, dt, zg, M_, C, T, kt, Q, V, ap, qp_pred, rhs, n, nt)
            if active:
                _active_step(k, dt, zg, L, Ainv, GCq, GCv, GCz, Q, V, A, Fr, Fd, ap, rhs, n, m, nt)
                continue
            _matvec_into(L, qp_pred, delta, m, n)  # each device's predicted deflection
            # each device's field for this step, from the measurements at t_{k-1}, through the actuator;
            # Eqs. (8)-(10) at a new field (a held field keeps them)
            if any_force:
                _sensors(k, zg, Cq, Cv, Cz, Q, V, y, n, nt)
            for i in range(m):
                B, held = _law_command(k, i, codes[i], Bconst, Bon, B_lo, klin, mode, G, L, Bd, Q, V, y, Fd, delta,
                                       kinds, dpar, DAMPERS, n)
                if not held:
                    B = _inverse_command(i, B, delta, cur, probe, sd, Af, B_lo, B_hi, B_prev, p, decay, gain_m,
                                         inv_method, inv_tol, inv_grid, table, inv_work, kinds, dpar, dt, DAMPERS)
                B = _actuate(B, B_act[i], lag, slew, dt)
                B_act[i] = B
                B_prev[i] = B
                if B != fp[i, 3]:
                    if not (DAMPERS and kinds[i] == _MR_DAMPER):
                        fp[i, 0], fp[i, 1], fp[i, 2] = field_dependent(p, B)
                    fp[i, 3] = B
                Bs[k, i] = B
            # the linear part, eliminated: q = w - Ainv L^T F, delta = d0 - S F
            _matvec_into(Ainv, rhs, w, n, n)
            _matvec_into(L, w, d0, m, n)
            if m == 1:
                converged, it, res, delta[0], F[0] = _newton_one(cur, trial, probe, fp, sd, Af, decay, gain_m,
                                                                 fd_tangent, kinds, dpar, dt, DAMPERS, S, Sinv, d0[0],
                                                                 delta[0], newton_tol, newton_max)
            else:
                converged, it, res = _newton_many(cur, trial, probe, fp, sd, Af, decay, gain_m, fd_tangent, kinds, dpar,
                                                  dt, DAMPERS, S, Sinv, d0, delta, F, dF, dnew, Fn, dFn, g, step, J,
                                                  work, newton_tol, newton_max, m)
            if not converged:
                return 1, k, res
            iters[k] = it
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

    return steps


#: (degrees of freedom, devices, tires) with a loop of their own: the quarter, half and full car with MS-rubber
#: devices (a car with an MR damper runs the general loop)
SPECIALISED_SIZES = ((2, 1, 1), (4, 2, 2), (7, 4, 4))
_STEPS_QUARTER = _make_steps(2, 1, 1, False)
_STEPS_HALF = _make_steps(4, 2, 2, False)
_STEPS_FULL = _make_steps(7, 4, 4, False)
#: any size, and every car with an MR damper
_STEPS_ANY = _make_steps(-1, -1, -1, True)


@njit(cache=True, nogil=True, error_model="numpy")
def run_vehicle(zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo, B_hi, klin, mode,
                Cq, Cv, Cz, G, p, Gm, eta, exact, state0, inv_method, inv_tol, inv_grid, newton_tol, newton_max,
                tau_B, slew, fd_tangent, paper_start, K, Minv, kinds, dpar, q0):
    """Simulate over the road samples ``zg[k, tire]`` at ``t = k dt`` [s], from rest at ``q0`` (the static
    position on the first road samples).

    ``M, C, K`` [kg, N s/m, N/m] and ``L, Bd, T`` (device, body-point and tire rows) are the vehicle's;
    ``kt`` the tire stiffnesses [N/m]; ``Af`` [m^2] and ``sd`` [1/m] each device's force per stress and
    strain per deflection. ``codes`` holds each device's law (int64, length m; :class:`Law`; ACTIVE for
    all devices or none). ``Ainv`` is ``(c4 M + c2 C + K)^-1`` (for ACTIVE: of the closed-loop matrix),
    ``AiLT = Ainv L^T``; ``S = L Ainv L^T`` and ``Sinv`` its inverse. ``Bconst``, ``Bon`` [T]: each
    device's constant and on field; ``[B_lo, B_hi]`` the field range [T]; ``G`` the gain on
    ``y = Cq q + Cv v + Cz z_g``; ``klin`` [N/m] and ``mode`` (1: ``linear+u``) the desired-force law.
    ``p, Gm, eta, exact, state0``: the material (:attr:`msrubber.materials.model.MSRubber.kernel_arguments`)
    and each device's initial state (a row per device, at least :data:`MR_DAMPER_STATE` wide). ``kinds``
    (int64, length m) holds each device's :class:`~msrubber.vehicle.device.DeviceKind`, ``dpar`` (m x
    :data:`N_DEVICE_PARAMS`, :data:`DEVICE_ROW`) an MR damper's parameters and command range; an MR
    damper starts at rest at its deflection ``L q0`` (``[x, x', z, y] = [delta0, 0, 0, delta0]``), its
    commands go where the fields go (``Bconst``, ``Bon``, the returned ``B``), and ``inv_tol``,
    ``inv_grid`` are its inverse's too. ``tau_B`` [s], ``slew`` [T/s]: the actuator (0 disables). ``fd_tangent``:
    the devices' tangents by finite differences. ``paper_start``: each step starts from Eq. (39)'s
    acceleration (``K`` the stiffness of ``A``, ``Minv`` the inverse of ``M``).

    Returns ``(q, v, a, B, F, F_des, iterations, status, fail_step, fail_residual)``: status 0 on success,
    1 if Newton did not converge at ``fail_step``.
    """
    nsteps = zg.shape[0]
    n = M.shape[0]
    m = L.shape[0]
    nt = T.shape[0]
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
    for i in range(m):
        if kinds[i] == _MR_DAMPER:
            d0 = 0.0
            for d in range(n):
                d0 += L[i, d] * q0[d]
            cur[i, 0] = d0
            cur[i, 1] = 0.0
            cur[i, 2] = 0.0
            cur[i, 3] = d0
    trial = cur.copy()
    probe = cur.copy()
    B_act = np.zeros(m)  # a passive magnet has long been on; a controlled one starts off
    B_prev = np.full(m, -1.0)
    any_force = False
    for i in range(m):
        if codes[i] == _CONSTANT:
            B_act[i] = Bconst[i]
            Bs[0, i] = Bconst[i]
        elif codes[i] == _FORCE:
            any_force = True
    # the field-dependent parameters at the inverse model's fixed fields, once per run (every device shares
    # the material and the field range)
    table = field_table(B_lo, B_hi, inv_tol, inv_grid, p) if any_force else np.empty((0, 5))
    inv_work = np.empty(max(inv_grid, 2) + PATH_ROWS)
    vec = np.zeros((len(_VECTORS), max(n, m, Cq.shape[0])))
    J = np.zeros((m, m))
    work = np.zeros((m, m + 1))
    fp = np.full((m, 4), np.nan)  # Eqs. (8)-(10) at each device's field of the step, and that field
    GCq = G @ Cq
    GCv = G @ Cv
    GCz = G @ Cz
    dampers = False
    for i in range(m):
        if kinds[i] == _MR_DAMPER:
            dampers = True
    if n == 2 and m == 1 and nt == 1 and not dampers:
        status, fail_k, fail_res = _STEPS_QUARTER(zg, dt, M, C, K, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, Minv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
            Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work, newton_tol, newton_max,
            tau_B, slew, fd_tangent, paper_start, any_force, kinds, dpar, Q, V, A, Bs, Fr, Fd, iters, cur, trial, probe,
            B_act, B_prev, vec, J, work, fp)
    elif n == 4 and m == 2 and nt == 2 and not dampers:
        status, fail_k, fail_res = _STEPS_HALF(zg, dt, M, C, K, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, Minv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
            Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work, newton_tol, newton_max,
            tau_B, slew, fd_tangent, paper_start, any_force, kinds, dpar, Q, V, A, Bs, Fr, Fd, iters, cur, trial, probe,
            B_act, B_prev, vec, J, work, fp)
    elif n == 7 and m == 4 and nt == 4 and not dampers:
        status, fail_k, fail_res = _STEPS_FULL(zg, dt, M, C, K, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, Minv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
            Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work, newton_tol, newton_max,
            tau_B, slew, fd_tangent, paper_start, any_force, kinds, dpar, Q, V, A, Bs, Fr, Fd, iters, cur, trial, probe,
            B_act, B_prev, vec, J, work, fp)
    else:
        status, fail_k, fail_res = _STEPS_ANY(zg, dt, M, C, K, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, Minv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
            Cz, G, GCq, GCv, GCz, p, decay, gain_m, inv_method, inv_tol, inv_grid, table, inv_work, newton_tol, newton_max,
            tau_B, slew, fd_tangent, paper_start, any_force, kinds, dpar, Q, V, A, Bs, Fr, Fd, iters, cur, trial, probe,
            B_act, B_prev, vec, J, work, fp)
    return Q, V, A, Bs, Fr, Fd, iters, status, fail_k, fail_res


@njit(cache=True, nogil=True, error_model="numpy")
def run_and_measure(zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo, B_hi, klin,
                    mode, Cq, Cv, Cz, G, p, Gm, eta, exact, state0, inv_method, inv_tol, inv_grid, newton_tol,
                    newton_max, tau_B, slew, fd_tangent, paper_start, K, Minv, kinds, dpar, q0, mp, static_load, wk,
                    we):
    """:func:`run_vehicle` and then :func:`msrubber.simulation.metrics.run_metrics`, in one compiled call
    (for Monte Carlo: no time series cross into Python). Returns ``(metrics, corner metrics, Newton
    iterations, status, fail_step, fail_residual)``."""
    Q, V, A, B, F, Fd, iters, status, fail_k, fail_res = run_vehicle(
        zg, dt, M, C, L, Bd, T, kt, Af, sd, Ainv, AiLT, S, Sinv, codes, Bconst, Bon, B_lo, B_hi, klin, mode, Cq, Cv,
        Cz, G, p, Gm, eta, exact, state0, inv_method, inv_tol, inv_grid, newton_tol, newton_max, tau_B, slew,
        fd_tangent, paper_start, K, Minv, kinds, dpar, q0)
    if status != 0:
        return np.full(N_METRICS, np.nan), np.full((L.shape[0], N_CORNER), np.nan), 0, status, fail_k, fail_res
    flat, corners = run_metrics(Q, A, B, zg, dt, L, T, kt, static_load, mp, wk, we)
    return flat, corners, int(iters.sum()), status, fail_k, fail_res
