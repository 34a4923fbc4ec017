"""Coordinate descent over LMIs (the paper's Eq. 29): the bounded-real lemma alternately in (P, gamma) and in
(K, gamma), by cvxpy with Clarabel."""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...exceptions import SolverError
from .bounds import _max_norm
from .scaling import _Scaled

#: options per SDP solver. SCS, the fallback for the first LMI, is capped in iterations (a count, so the
#: result does not depend on the machine): uncapped, it took 19 s on COMPleib TG1 and 97 s on AC15 for
#: one SDP, whose answer the nonsmooth stage did not need (it starts from the stabilising gain as well)
SDP_SOLVER_OPTIONS = {"SCS": {"max_iters": 5000}}


class _LMISteps:
    """The LMI problems of the coordinate descent, compiled once (cvxpy parameters, DPP): one Lyapunov
    matrix per plant, one gain and one bound for all; the structure's fixed entries are equalities."""

    def __init__(self, sc: _Scaled, eps: float, solver: str | None, max_gain_norm: float | None = None):
        import cvxpy as cp

        self.cp = cp
        nu, ny = sc.structure.shape
        self.nu, self.ny = nu, ny

        def brl(sp, P, K, g):
            A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw = (sp.matrices()[k] for k in ("A", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw"))
            Acl = A + Bu @ K @ Cy
            Bcl = Bw + Bu @ K @ Dyw
            Ccl = Cz + Dzu @ K @ Cy
            Dcl = Dzw + Dzu @ K @ Dyw
            nw, nz = Bw.shape[1], Cz.shape[0]
            M = cp.bmat([[Acl.T @ P + P @ Acl, P @ Bcl, Ccl.T],
                         [Bcl.T @ P, -g * np.eye(nw), Dcl.T],
                         [Ccl, Dcl, -g * np.eye(nz)]])
            return 0.5 * (M + M.T)

        def size(sp):
            return sp.A.shape[0] + sp.Bw.shape[1] + sp.Cz.shape[0]

        self.Kpar = cp.Parameter((nu, ny))
        self.gbar = cp.Parameter(nonneg=True)
        self.prob_P, self.prob_C, self.P, self.gP, self.Pc = [], [], [], [], []
        for sp in sc.plants:
            n = sp.A.shape[0]
            # P-step (per plant): K fixed
            P, gP = cp.Variable((n, n), symmetric=True), cp.Variable()
            self.P.append(P)
            self.gP.append(gP)
            self.prob_P.append(cp.Problem(cp.Minimize(gP), [brl(sp, P, self.Kpar, gP) << -eps * np.eye(size(sp)),
                                                            P >> eps * np.eye(n)]))
            # centring step (per plant): K and a relaxed level gbar fixed, the most interior P (so that the
            # K-step can move; with the tightest P of the P-step, the K-step is stuck at the current K)
            Pc, t = cp.Variable((n, n), symmetric=True), cp.Variable()
            self.Pc.append(Pc)
            self.prob_C.append(cp.Problem(cp.Maximize(t), [brl(sp, Pc, self.Kpar, self.gbar) << -t * np.eye(size(sp)),
                                                           Pc >> eps * np.eye(n), t <= 1.0]))
        # K-step (all plants): every P fixed
        self.Ppar = [cp.Parameter(P.shape, symmetric=True) for P in self.P]
        self.K = cp.Variable((nu, ny))
        self.gK = cp.Variable()
        k_cons = [brl(sp, Pp, self.K, self.gK) << -eps * np.eye(size(sp)) for sp, Pp in zip(sc.plants, self.Ppar)]
        k_cons.append(cp.norm(self.K, "fro") <= 1e10 * max(1.0, sc.a_norm))  # the bound of _Scaled.gain_within
        if not sc.structure.is_full:
            fixed = ~sc.structure.mask
            k_cons.append(cp.multiply(fixed.astype(float), self.K) == np.where(fixed, sc.fixed_s, 0.0))
        if max_gain_norm is not None:
            k_cons.append(cp.norm(np.diag(sc.Su) @ self.K @ np.diag(1 / sc.Sy), "fro") <= max_gain_norm)
        self.prob_K = cp.Problem(cp.Minimize(self.gK), k_cons)
        installed = cp.installed_solvers()
        order = [solver] if solver else ["CLARABEL", "SCS"]
        self.solvers = [s for s in order if s in installed]
        if not self.solvers:
            raise SolverError(f"no SDP solver available (wanted {', '.join(order)}; installed: {', '.join(installed)})")
        self.used = self.solvers[0]

    def keep_working_solver(self) -> None:
        """After the first LMI: use only the solver that solved it (a fallback such as SCS is slow and
        inaccurate on the later, harder steps, and the descent is then better stopped than prolonged)."""
        self.solvers = [self.used]

    def _solve(self, prob, positive=True):
        last = None
        for s in self.solvers:
            try:
                with warnings.catch_warnings():  # "solution may be inaccurate": the status says so, below
                    warnings.simplefilter("ignore")
                    prob.solve(solver=s, **SDP_SOLVER_OPTIONS.get(s, {}))
            except Exception as exc:  # noqa: BLE001 - cvxpy raises SolverError and others; try the next solver
                last = f"{s}: {exc}"
                continue
            value = prob.value
            ok = prob.status in ("optimal", "optimal_inaccurate") and value is not None and math.isfinite(value)
            if ok and positive and not value > 0:  # a bound gamma <= 0 is infeasible in exact arithmetic
                last = f"{s}: inaccurate solution (bound {value:.4g} <= 0)"
                continue
            if ok:
                self.used = s
                return True
            last = last if prob.status is None else f"{s}: status {prob.status}"
        self.last_error = last
        return False

    def p_step(self, K):
        """Largest per-plant bound for the gain ``K`` and the Lyapunov matrices, or None."""
        self.Kpar.value = K
        gammas, Ps = [], []
        for prob, P, g in zip(self.prob_P, self.P, self.gP):
            if not self._solve(prob):
                return None
            gammas.append(float(g.value))
            Ps.append(0.5 * (P.value + P.value.T))
        return max(gammas), Ps

    def centre(self, K, gbar):
        self.Kpar.value = K
        self.gbar.value = gbar
        Ps = []
        for prob, Pc in zip(self.prob_C, self.Pc):
            if not self._solve(prob, positive=False):
                return None
            Ps.append(0.5 * (Pc.value + Pc.value.T))
        return Ps

    def k_step(self, Ps):
        for par, P in zip(self.Ppar, Ps):
            par.value = P
        if not self._solve(self.prob_K):
            return None
        return float(self.gK.value), np.array(self.K.value)


#: smallest relative relaxation of the centring step before an iteration gives up: 0.2 shrinks fourfold
#: to 3e-3 in four tries (12 SDPs); down to 1e-6 it took nine (27 SDPs, 67 s on COMPleib TF1, for nothing)
RHO_MIN = 1e-3


def _lmi_descent(sc: _Scaled, steps: _LMISteps, Ks0, max_iter, tol, patience, relax, progress, notes):
    """The coordinate descent from ``Ks0`` (scaled); returns (scaled gain, log of bounds, iterations,
    the gains at iterations 10, 20 and 50 where reached: extra starts for the nonsmooth stage, since
    where the descent stops decides the basin it leads to)."""
    first = steps.p_step(Ks0)
    if first is None:
        # the LMI gain is one start of the nonsmooth stage, which goes on from the stabilising gain
        notes.append(f"LMI stage skipped: the SDP solver failed on the first LMI "
                     f"({getattr(steps, 'last_error', 'unknown')})")
        return Ks0, [], 0, []
    steps.keep_working_solver()
    g_best, _ = first
    exact0 = _max_norm(sc.plants, Ks0)
    if g_best < exact0 * (1 - 1e-3):
        # the bounded real lemma gives gamma >= the exact norm; less means the SDP was solved inaccurately
        notes.append(f"LMI stage skipped: the SDP bound {g_best:.6g} of the initial gain is below its exact norm "
                     f"{exact0:.6g} (inaccurate SDP solution; {steps.used})")
        return Ks0, [], 0, []
    K_best_s, log, stall, it, rho = Ks0, [g_best], 0, 0, relax
    checkpoints = []
    for it in range(1, max_iter + 1):
        # K-step with an interior P at the relaxed level (1 + rho) gamma, then the P-step's bound for the
        # new K; accept when that bound improves, otherwise tighten the relaxation. With rho = 0 this is
        # the plain alternation, which stalls at once on the quarter car (the tight P pins K).
        accepted = None
        while rho >= RHO_MIN:
            Pc = steps.centre(K_best_s, max(g_best, 1e-12) * (1 + rho))
            ks = None if Pc is None else steps.k_step(Pc)
            ps = None if ks is None else steps.p_step(ks[1])
            if ps is not None and ps[0] < g_best * (1 - 1e-9):
                accepted = (ps[0], ks[1])
                break
            rho *= 0.25
        if accepted is None:
            notes.append(f"coordinate descent stopped at iteration {it}: no K-step improves the bound")
            it -= 1
            break
        g_new, K_new = accepted
        exact = _max_norm(sc.plants, K_new)
        if g_new < exact * (1 - 1e-3):
            notes.append(f"coordinate descent stopped at iteration {it}: the SDP bound {g_new:.6g} is below the exact "
                         f"norm {exact:.6g} of its gain (inaccurate SDP solution)")
            it -= 1
            break
        improvement = (g_best - g_new) / g_best
        g_best, K_best_s = g_new, K_new
        if it in (10, 20, 50):
            checkpoints.append(K_best_s.copy())
        rho = min(relax, 2.0 * rho)
        log.append(g_best)
        if progress is not None:
            progress(it, g_best)
        stall = stall + 1 if improvement < tol else 0
        if stall >= patience:
            break
    return K_best_s, log, it, checkpoints
