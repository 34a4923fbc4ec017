"""H-infinity static-output-feedback synthesis for any LTI plant, or several at once, with structured gains.

The problem: find a static gain ``u = K y`` (K of shape nu x ny, some entries possibly fixed by a
:class:`~msrubber.control.structure.GainStructure`) that stabilises every plant and minimises the
largest closed-loop H-infinity norm ``max_i ||T_zw,i(K)||_inf``. It is nonconvex and nonsmooth; the
methods are those of HIFOO (Burke, Henrion, Lewis & Overton 2006, IFAC ROCOND, doi:10.3182/20060705-3-FR-2907.00059)
and hinfstruct (Apkarian & Noll 2006, IEEE TAC 51(1):71-86, doi:10.1109/TAC.2005.860290):

1. **Stabilisation.** ``K = 0`` (or the fixed part of the structure) where it stabilises every plant;
   otherwise the minimiser of the largest closed-loop spectral abscissa, by the BFGS below.
2. **Coordinate descent over LMIs** (the paper's method, Eq. 29; Ebihara, Peaucelle & Arzelier 2015,
   *S-Variable Approach to LMI-Based Robust Control*, Springer, doi:10.1007/978-1-4471-6606-1). The
   bounded-real-lemma matrix inequality is bilinear in (P, K). With K fixed it is an LMI in (P, gamma);
   with P fixed it is an LMI in (K, gamma) (one P per plant, one K and one gamma for all). Alternating
   the two never increases the bound gamma, since the previous point stays feasible. The LMIs are solved
   by cvxpy with Clarabel (SCS as a fallback for the first one). Every bound is checked against the
   exact norm of its own gain: an SDP answer below it (an inaccurate solve) ends the descent.
3. **Nonsmooth optimisation of the exact norm** from several starts (the stabilising gain, the LMI gain,
   seeded random gains, stabilised where needed): BFGS with a weak-Wolfe line search (Lewis & Overton
   2013, Math. Program. 141:135-163, doi:10.1007/s10107-012-0514-2) on ``x -> max_i ||T_zw,i||_inf``,
   whose gradient with respect to the free entries of K at the peak frequency is ``Re(Y v u^H Z)^T``
   (exact, from the singular vectors; no finite differences); from the best two, the minimax step of
   hinfstruct (:mod:`msrubber.control.minimax`: every frequency peak near the norm at once, in a
   tangent QP with a quasi-Newton metric), which converges where BFGS crawls across the kink of several
   active peaks; then cycles of gradient sampling (Burke, Lewis & Overton 2005, SIAM J. Optim.
   15(3):751-779, doi:10.1137/030601296) and the minimax step from the best point. SciPy's optimisers
   assume a smooth objective (strong Wolfe), so these are written here.

Every reported gamma is the exact closed-loop norm of the returned gain (SLICOT AB13DD through
python-control), never an LMI bound. A plant whose unstable modes are uncontrollable from u or
unobservable from y is rejected at once (no static output feedback can move those modes). The
full-order optimum (python-control's ``hinfsyn``, where the plant is regular) is reported as the lower
bound that no static gain can beat.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..exceptions import DimensionError, InfeasibleError, InputError, SolverError
from .plant import ClosedLoopNorm, LTIPlant, _check_gain, closed_loop_hinf_norm, closed_loop_matrices
from .minimax import frequency_peaks, minimax_sqp
from .structure import GainStructure

#: peaks of the frequency response above this fraction of the norm enter the minimax step [-]
PEAK_LEVEL = 0.8

__all__ = ["HinfDesign", "synthesize_sof_hinf", "stabilizing_gain", "full_order_hinf_gamma"]


@dataclass(frozen=True)
class HinfDesign:
    """Result of :func:`synthesize_sof_hinf`.

    Attributes
    ----------
    K : numpy.ndarray
        Gain of ``u = K y``, shape (nu, ny), in the plants' units.
    gamma : float
        Certified (exact) closed-loop H-infinity norm of ``K``: the largest over the plants.
    stable : bool
        Closed-loop stability of ``K`` for every plant (always True for a returned design).
    lmi_gamma : float
        Best LMI bound of the coordinate descent (for the LMI gain, not necessarily for ``K``); nan if
        the LMIs could not be solved reliably (see ``notes``).
    lmi_K : numpy.ndarray
        Gain at the end of the coordinate descent.
    lmi_exact_gamma : float
        Exact norm of ``lmi_K``.
    iterations : int
        Coordinate-descent iterations.
    gamma_log : list of float
        LMI bound after each iteration (non-increasing).
    initial_K, initial_gamma :
        The starting gain and its exact norm.
    refined : bool
        Whether the nonsmooth optimisation improved on the LMI and initial gains.
    peak_frequency : float
        Frequency of the closed-loop peak gain of the worst plant [rad/s].
    spectral_abscissa : float
        Largest real part of the closed-loop poles over the plants [1/s].
    compute_time_s : float
        Wall time of the synthesis [s].
    solver : str
        SDP solver of the LMI stage.
    notes : list of str
        What the design noticed (a stopped descent, an inaccurate SDP, a gain bound).
    gammas : tuple of float
        Exact norm of ``K`` for each plant, in the order given.
    full_order_gamma : float or None
        Largest over the plants of the full-order H-infinity optimum (:func:`full_order_hinf_gamma`): a
        lower bound on any static gain's gamma; None where a plant is not regular (``notes`` says why).
    structure : GainStructure
        The structure that ``K`` respects (every entry free for an unstructured design).
    evaluations : int
        Exact-norm evaluations of the nonsmooth stage (a measure of work independent of the machine).
    starts : int
        Starts of the nonsmooth stage.
    balance : str
        The balanced coordinates of the design: ``"gebal"`` (A alone), ``"system"`` (the system matrix,
        SLICOT TB01ID), or both joined by ``+`` (see the ``balance`` argument).
    """

    K: np.ndarray
    gamma: float
    stable: bool
    lmi_gamma: float
    lmi_K: np.ndarray
    lmi_exact_gamma: float
    iterations: int
    gamma_log: list[float]
    initial_K: np.ndarray
    initial_gamma: float
    refined: bool
    peak_frequency: float
    spectral_abscissa: float
    compute_time_s: float
    solver: str = ""
    notes: list[str] = field(default_factory=list)
    gammas: tuple[float, ...] = ()
    full_order_gamma: float | None = None
    structure: GainStructure | None = None
    evaluations: int = 0
    starts: int = 0
    balance: str = ""

    def summary(self) -> str:
        return (f"gamma = {self.gamma:.6g} (certified), LMI bound {self.lmi_gamma:.6g} after {self.iterations} "
                f"iterations, K = {np.array2string(self.K, precision=6)}")

    def to_dict(self) -> dict:
        """The ``hinf --json`` object of the design (a one-row gain as a flat list; a number that does not
        exist, such as the bound of an LMI stage that could not be solved reliably, as None)."""
        def gain(K):
            return K.ravel().tolist() if K.shape[0] == 1 else K.tolist()

        def finite(v):
            return float(v) if np.isfinite(v) else None

        return {"gamma": self.gamma, "K": gain(self.K), "stable": self.stable, "lmi_gamma": finite(self.lmi_gamma),
                "iterations": self.iterations, "lmi_exact_gamma": finite(self.lmi_exact_gamma),
                "lmi_K": gain(self.lmi_K), "initial_gamma": self.initial_gamma, "refined": self.refined,
                "gamma_log": list(self.gamma_log),
                # None when the peak is the feedthrough, at infinite frequency
                "peak_frequency_rad_s": finite(self.peak_frequency), "compute_time_s": self.compute_time_s,
                "solver": self.solver, "notes": list(self.notes), "gammas": list(self.gammas),
                "full_order_gamma": self.full_order_gamma,
                "structure": None if self.structure is None else self.structure.to_dict(),
                "evaluations": self.evaluations, "balance": self.balance}


# ----------------------------------------------------------------------------------- scaling
@dataclass(frozen=True)
class _Scaled:
    """Plants in balanced coordinates, ``x = T_i xs``, ``u = Su us``, ``y = Sy ys``; ``K = Su Ks Sy^-1``.

    Su and Sy are shared by all plants (one gain); the state balancing is per plant. ``structure`` is
    in plant units; the diagonal scalings keep the pattern of free entries and scale the fixed values.
    """

    plants: tuple[LTIPlant, ...]
    Su: np.ndarray
    Sy: np.ndarray
    structure: GainStructure
    balance: str = "gebal"  # how the states were balanced: "gebal" (A alone) or "system" (TB01ID)

    def same_as(self, other: "_Scaled") -> bool:
        """Whether both are the same coordinates (identical scaled plants and scalings)."""
        return (np.array_equal(self.Su, other.Su) and np.array_equal(self.Sy, other.Sy)
                and all(np.array_equal(a.A, b.A) and np.array_equal(a.Bu, b.Bu) and np.array_equal(a.Cy, b.Cy)
                        for a, b in zip(self.plants, other.plants)))

    def to_scaled(self, K):
        return np.diag(1 / self.Su) @ K @ np.diag(self.Sy)

    def from_scaled(self, Ks):
        return np.diag(self.Su) @ Ks @ np.diag(1 / self.Sy)

    @functools.cached_property
    def fixed_s(self) -> np.ndarray:
        return self.to_scaled(self.structure.fixed)

    def expand(self, x) -> np.ndarray:
        """Scaled gain from its free entries."""
        Ks = self.fixed_s.copy()
        Ks[self.structure.mask] = x
        return Ks

    def free(self, Ks) -> np.ndarray:
        return np.asarray(Ks, dtype=float)[self.structure.mask].copy()

    def gain_within(self, Ks, max_gain_norm) -> bool:
        """Whether ``Ks`` respects the gain bound: ``||K||_F <= max_gain_norm`` in plant units (if given),
        and always ``||Ks||_F <= 1e10 max(1, ||A||)`` in balanced units, beyond which the closed loop has
        poles far outside any physical bandwidth and the design is a numerical artefact (a degenerate
        plant otherwise drifts to K = -5.7e20)."""
        if not np.linalg.norm(Ks) <= 1e10 * max(1.0, self.a_norm):
            return False
        return max_gain_norm is None or bool(np.linalg.norm(self.from_scaled(Ks)) <= max_gain_norm)

    @functools.cached_property  # evaluated at every trial gain of the optimisation: computed once
    def a_norm(self) -> float:
        return max(float(np.linalg.norm(p.A, 2)) for p in self.plants)


#: the choices of ``synthesize_sof_hinf(balance=...)`` and ``hinf --balance``
BALANCE_CHOICES = ("auto", "gebal", "system", "both")

#: gebal's balancing of A is kept unless it makes the largest entry of the system matrix
#: ``[[A, B], [C, 0]]`` this many times larger than the plant's own [-]
GEBAL_INFLATION_MAX = 1e3


def _system_matrix(A, B, C) -> np.ndarray:
    return np.block([[A, B], [C, np.zeros((C.shape[0], B.shape[1]))]])


def _state_scalings(plant: LTIPlant) -> tuple[np.ndarray, np.ndarray, bool]:
    """Diagonal state scalings ``t`` (powers of 2, so that the scaled matrices are exact; ``A -> T^-1 A
    T``): ``(gebal, system, inflated)``.

    ``gebal`` balances A alone (LAPACK, as the design always did); ``inflated`` says that it makes the
    largest entry of the system matrix more than :data:`GEBAL_INFLATION_MAX` times the plant's own. It
    ignores B and C: on a nearly triangular A it
    drives the couplings to zero with scalings of 3e10 (COMPleib TF1-3), which leave ``C T`` at 3e10 and
    ``T^-1 B`` at 1e-8, and then the Hamiltonian of the norm check cannot resolve a sharp peak (TF1: the
    optimiser's norm was 124.35 where the response reaches 130.68). ``system`` balances the whole system
    matrix ``[[A, Bw Bu], [Cz; Cy, 0]]`` (SLICOT TB01ID, as MATLAB's ``prescale``/``ssbal`` do), with
    gebal's scaling as its fallback should TB01ID fail."""
    A = np.array(plant.A, dtype=float)
    B = np.hstack([plant.Bw, plant.Bu])
    C = np.vstack([plant.Cz, plant.Cy])
    n = A.shape[0]
    t_ge = sla.matrix_balance(A, permute=False, separate=True)[1][0]
    try:
        import slycot

        scale = np.asarray(slycot.tb01id(n, B.shape[1], C.shape[0], 0.0, A.copy(), B.copy(), C.copy(), job="A")[4],
                           dtype=float)
        if scale.shape != (n,) or not np.all(np.isfinite(scale) & (scale > 0)):
            raise ValueError("TB01ID returned an invalid scaling")
    except Exception:  # noqa: BLE001 - slycot raises several classes; gebal's scaling is a valid one
        scale = t_ge
    t_sys = np.exp2(np.round(np.log2(scale)))
    inflation = (np.abs(_system_matrix(A / t_ge[:, None] * t_ge[None, :], B / t_ge[:, None], C * t_ge[None, :])).max()
                 / max(np.abs(_system_matrix(A, B, C)).max(), 1e-300))
    return t_ge, t_sys, not inflation <= GEBAL_INFLATION_MAX


def _scale(plants: Sequence[LTIPlant], structure: GainStructure, balance: str = "auto") -> _Scaled:
    """The plants in balanced coordinates. ``balance``: ``"gebal"`` (A alone), ``"system"`` (the system
    matrix, TB01ID) or ``"auto"`` (gebal, unless it inflates some plant's system matrix; see
    :func:`_state_scalings`)."""
    # balancing improves the conditioning of the SDPs (the quarter car mixes 1e-3 and 4e3 entries) and of
    # the norm computations; the H-infinity norm and the set of static gains are invariant under these
    # changes of variables
    scalings = [_state_scalings(p) for p in plants]
    use_gebal = balance == "gebal" or (balance == "auto" and not any(inflated for _, _, inflated in scalings))
    balanced = []
    log_su, log_sy = [], []
    for plant, (t_ge, t_sys, _) in zip(plants, scalings):
        t = t_ge if use_gebal else t_sys
        T, Ti = np.diag(t), np.diag(1.0 / t)
        Bu, Cy = Ti @ plant.Bu, plant.Cy @ T
        log_su.append(-np.log(np.maximum(np.linalg.norm(Bu, axis=0), 1e-300)))
        log_sy.append(np.log(np.maximum(np.linalg.norm(np.hstack([Cy, plant.Dyw]), axis=1), 1e-300)))
        balanced.append((plant, T, Ti, Bu, Cy))
    # one input and output scaling for all plants: the geometric mean of the plants' own
    Su, Sy = np.exp(np.mean(log_su, axis=0)), np.exp(np.mean(log_sy, axis=0))
    scaled = tuple(
        LTIPlant(A=Ti @ p.A @ T, Bw=Ti @ p.Bw, Bu=Bu * Su, Cz=p.Cz @ T, Dzw=p.Dzw, Dzu=p.Dzu * Su,
                 Cy=(Cy.T / Sy).T, Dyw=(p.Dyw.T / Sy).T, name=p.name)
        for p, T, Ti, Bu, Cy in balanced)
    return _Scaled(scaled, Su, Sy, structure, "gebal" if use_gebal else "system")


# ----------------------------------------------------------------------------------- nonsmooth BFGS
def _bfgs_weak_wolfe(f, x0, max_iter=300, tol=1e-9, max_evals=None, target=-math.inf, stats=None):
    """Minimise ``f(x) -> (value, gradient)`` by BFGS with a weak-Wolfe bracketing line search.

    Follows Lewis & Overton (2013): the bracketing search does not need a smooth objective. ``value``
    may be ``inf`` (outside the domain, e.g. an unstable closed loop, or a trial point where the norm
    could not be computed); the search then backtracks. Stops early once ``value < target``, or after
    ``max_evals`` evaluations of ``f`` (a budget in work, not in wall-clock time, so that the result is
    the same on any machine). Returns the best point seen and its value; ``stats`` (a
    dict), if given, receives the reason for stopping and the iteration count.
    """
    stats = {} if stats is None else stats
    evals = [0]

    def fcount(x):
        evals[0] += 1
        return f(x)

    budget = math.inf if max_evals is None else int(max_evals)
    x = np.array(x0, dtype=float)
    fx, g = fcount(x)
    if not math.isfinite(fx):
        return x, fx
    n = x.size
    H = np.eye(n) / max(np.linalg.norm(g), 1e-12)
    best_x, best_f = x.copy(), fx
    c1, c2 = 1e-4, 0.9
    failures = 0
    stats["reason"] = "max_iter"
    for it in range(max_iter):
        stats["iterations"] = it
        if best_f < target or evals[0] >= budget:
            stats["reason"] = "target" if best_f < target else "budget"
            break
        d = -H @ g
        gd = float(g @ d)
        if gd >= 0:  # not a descent direction: reset the metric
            H = np.eye(n) / max(np.linalg.norm(g), 1e-12)
            d = -H @ g
            gd = float(g @ d)
            if gd >= 0:
                stats["reason"] = "no descent"
                break
        lo, hi, t = 0.0, math.inf, 1.0
        accepted = False
        for _ls in range(60):
            xt = x + t * d
            ft, gt = fcount(xt)
            if ft < target:  # good enough: stop before the step grows (a linear objective has no minimum)
                accepted = True
                break
            if not (ft <= fx + c1 * t * gd):  # also catches ft = inf / nan
                hi = t
            elif not (gt @ d >= c2 * gd):
                lo = t
            else:
                accepted = True
                break
            t = 0.5 * (lo + hi) if math.isfinite(hi) else 2.0 * lo
        if not accepted:
            # at a kink the search finds no point with the curvature condition: take any progress, reset
            # the metric to a scaled identity and go on; stop after two failures in a row
            failures += 1
            if math.isfinite(ft) and ft < fx:
                x, fx, g = xt, ft, gt
                if fx < best_f:
                    best_x, best_f = x.copy(), fx
            if failures >= 2:
                stats["reason"] = "line search"
                break
            H = np.eye(n) / max(np.linalg.norm(g), 1e-12)
            continue
        failures = 0
        s = xt - x
        y = gt - g
        x, fx, g = xt, ft, gt
        if fx < best_f:
            best_x, best_f = x.copy(), fx
        sy = float(s @ y)
        if sy > 1e-16 * np.linalg.norm(s) * np.linalg.norm(y):
            rho = 1.0 / sy
            V = np.eye(n) - rho * np.outer(s, y)
            H = V @ H @ V.T + rho * np.outer(s, s)
        if np.linalg.norm(s) <= tol * max(1.0, np.linalg.norm(x)):
            stats["reason"] = "small step"
            break
    return best_x, best_f


def _peak_gradient(sp: LTIPlant, Ks: np.ndarray, w: float) -> np.ndarray | None:
    """Gradient of ``||T_zw(Ks)||_inf`` with respect to Ks at the peak frequency ``w`` [rad/s]:
    ``Re(Y v u^H Z)^T`` from the top singular vectors (u, v) of ``T(j w)``; None if it cannot be formed."""
    out = _singular_value_gradients(sp, Ks, w, rtol=0.0, max_k=1)
    return None if out is None else out[0][1]


def _singular_value_gradients(sp: LTIPlant, Ks: np.ndarray, w: float, rtol: float = 1e-2, max_k: int = 3):
    """``[(sigma_k, d sigma_k / d Ks), ...]`` at ``w`` [rad/s] for the singular values of ``T(j w)`` within
    ``rtol`` of the largest (at most ``max_k``): ``Re(Y v_k u_k^H Z)^T`` from the k-th singular vectors.
    A multiple largest singular value has no gradient; its pieces span part of its subdifferential,
    which is what the minimax step needs. None if the frequency response cannot be formed."""
    Acl = sp.A + sp.Bu @ Ks @ sp.Cy
    Bcl = sp.Bw + sp.Bu @ Ks @ sp.Dyw
    Ccl = sp.Cz + sp.Dzu @ Ks @ sp.Cy
    Dcl = sp.Dzw + sp.Dzu @ Ks @ sp.Dyw
    n, nw = Acl.shape[0], Bcl.shape[1]
    try:
        if math.isfinite(w):
            RB = np.linalg.solve((1j * w) * np.eye(n) - Acl, np.hstack([Bcl, sp.Bu]))
        else:  # the peak is the feedthrough (w = inf): the resolvent vanishes
            RB = np.zeros((n, nw + sp.Bu.shape[1]))
        T = Ccl @ RB[:, :nw] + Dcl
        Y = sp.Cy @ RB[:, :nw] + sp.Dyw  # w -> y
        Z = Ccl @ RB[:, nw:] + sp.Dzu  # u -> z
        U, sv, Vh = np.linalg.svd(T)
    except np.linalg.LinAlgError:
        return None
    out = []
    for k in range(min(max_k, sv.size)):
        if k and sv[k] < (1.0 - rtol) * sv[0]:
            break
        uk, vk = U[:, k], Vh[k].conj()
        out.append((float(sv[k]), np.real(np.outer(Y @ vk, uk.conj() @ Z)).T))
    return out


class _Objective:
    """``x -> (max_i ||T_zw,i||_inf, gradient over the free entries)`` on the scaled plants, ``inf`` outside
    the domain (an unstable loop, beyond the gain bound, or where no norm algorithm succeeds). Counts
    its evaluations."""

    def __init__(self, sc: _Scaled, max_gain_norm=None):
        self.sc, self.max_gain_norm, self.evaluations = sc, max_gain_norm, 0
        self._last = (None, None)

    def _loops(self, x):
        """``(Ks, [(scaled plant, ClosedLoopNorm), ...])`` at the free entries ``x``, or None outside the
        domain: beyond the gain bound, an unstable loop, or a loop whose norm no algorithm computes (a
        rejected trial point, never an error).

        The last answer is kept: the minimax step asks for the peaks at the point whose value its line
        search has just computed, and starts where BFGS has just been. Every call still counts as an
        evaluation, so the budgets, and hence the results, do not depend on the cache."""
        self.evaluations += 1
        key = np.asarray(x, dtype=float).tobytes()
        if self._last[0] == key:
            return self._last[1]
        out = self._loops_uncached(x)
        self._last = (key, out)
        return out

    def _loops_uncached(self, x):
        Ks = self.sc.expand(x)
        if not self.sc.gain_within(Ks, self.max_gain_norm):
            return None
        loops = []
        for sp in self.sc.plants:
            try:
                res = closed_loop_hinf_norm(sp, Ks, method="auto", check="fast")
            except SolverError:  # every norm algorithm failed at this trial gain: reject the point
                return None
            if not res.stable or not math.isfinite(res.norm):
                return None
            loops.append((sp, res))
        return Ks, loops

    def __call__(self, x):
        sc = self.sc
        zero = np.zeros_like(x)
        at = self._loops(x)
        if at is None:
            return math.inf, zero
        Ks, loops = at
        worst = None
        for sp, res in loops:
            if worst is None or res.norm > worst[0]:
                worst = (res.norm, sp, res.peak_frequency)
        grad = _peak_gradient(worst[1], Ks, worst[2])
        if grad is None:
            return math.inf, zero
        return float(worst[0]), grad[sc.structure.mask]

    def value(self, x):
        """``(f, key)``: the objective alone (no gradient), for line searches, and the peak where it is
        reached (``((plant, 0), frequency)``; None outside the domain)."""
        at = self._loops(x)
        if at is None:
            return math.inf, None
        worst, key = -math.inf, None
        for i, (_sp, res) in enumerate(at[1]):
            if res.norm > worst:
                worst, key = res.norm, ((i, 0), float(res.peak_frequency))
        return float(worst), key

    def piece_at(self, x, key):
        """``(F, G, keys)``: the near-top singular values of plant ``key[0][0]`` at frequency ``key[1]``,
        evaluated at ``x``, with their gradients over the free entries."""
        self.evaluations += 1
        (i, _k), w = key
        sp = self.sc.plants[i]
        grads = _singular_value_gradients(sp, self.sc.expand(x), w)
        if grads is None:
            return None
        mask = self.sc.structure.mask
        return (np.array([sk for sk, _ in grads]), np.array([gk[mask] for _, gk in grads]),
                [((i, k), w) for k in range(len(grads))])

    def pieces(self, x, level: float = PEAK_LEVEL):
        """``(f, F, G, keys)`` for :func:`msrubber.control.minimax.minimax_sqp`: the exact value and every
        frequency peak of every plant above ``level * f`` (with the near-top singular values there), their
        values and gradients over the free entries; None outside the domain."""
        at = self._loops(x)
        if at is None:
            return None
        Ks, loops = at
        sc = self.sc
        f = max(res.norm for _, res in loops)
        F, G, keys = [], [], []
        mask = sc.structure.mask
        for i, (sp, res) in enumerate(loops):
            if res.norm < level * f:
                continue
            Acl, Bcl, Ccl, Dcl = closed_loop_matrices(sp, Ks)
            for _v, w in frequency_peaks(Acl, Bcl, Ccl, Dcl, res.norm, res.peak_frequency, level * f / res.norm):
                grads = _singular_value_gradients(sp, Ks, w)
                if grads is None:
                    return None
                for k, (sk, gk) in enumerate(grads):
                    F.append(sk)
                    G.append(gk[mask])
                    keys.append(((i, k), w))
        return float(f), np.array(F), np.array(G), keys


def _spectral_abscissa_and_gradient(sc: _Scaled, max_gain_norm=None):
    """``x -> (max_i alpha(A_i + Bu_i K Cy_i), gradient)`` over the free entries (scaled plants)."""

    def f(x):
        zero = np.zeros_like(x)
        Ks = sc.expand(x)
        if not sc.gain_within(Ks, max_gain_norm):
            return math.inf, zero
        worst = None
        for sp in sc.plants:
            Acl = sp.A + sp.Bu @ Ks @ sp.Cy
            try:
                ev, vl, vr = sla.eig(Acl, left=True, right=True)
            except (np.linalg.LinAlgError, ValueError):
                return math.inf, zero
            i = int(np.argmax(ev.real))
            if worst is None or ev[i].real > worst[0]:
                worst = (float(ev[i].real), sp, vl[:, i], vr[:, i])
        a, sp, l, r = worst
        # d lambda = l^H Bu dK Cy r / (l^H r)
        grad = np.real(np.outer(sp.Cy @ r, l.conj() @ sp.Bu) / (l.conj() @ r)).T
        return a, grad[sc.structure.mask]

    return f


def _min_norm_in_hull(G: np.ndarray) -> np.ndarray:
    """The shortest vector in the convex hull of the rows of ``G`` (a small QP on the simplex; SLSQP)."""
    from scipy.optimize import minimize

    m = G.shape[0]
    Q = G @ G.T
    res = minimize(lambda lam: float(lam @ Q @ lam), np.full(m, 1.0 / m), jac=lambda lam: 2.0 * Q @ lam,
                   bounds=[(0.0, 1.0)] * m, constraints=[{"type": "eq", "fun": lambda lam: lam.sum() - 1.0,
                                                          "jac": lambda lam: np.ones(m)}],
                   method="SLSQP", options={"maxiter": 200, "ftol": 1e-14})
    lam = np.clip(res.x, 0.0, None)
    lam /= max(lam.sum(), 1e-300)
    d = lam @ G
    shortest_row = G[int(np.argmin(np.einsum("ij,ij->i", G, G)))]
    return d if d @ d <= shortest_row @ shortest_row else shortest_row


def _gradient_sampling(f, x, fx, rng, radii=(1e-3, 1e-4, 1e-5, 1e-6), max_iter=20, max_evals=2000, tol=1e-8):
    """Gradient sampling (Burke, Lewis & Overton 2005) from ``x``: at each radius, the gradients at
    ``x`` and at ``n + 1`` seeded points of the ball around it; the shortest vector ``d`` of their convex
    hull is a descent direction for the nonsmooth function at that scale (where the peak switches between
    frequencies or plants and BFGS stalls); Armijo backtracking along ``-d``. The radius shrinks when
    ``d`` is short or no step is found. Returns the best point and its value."""
    n = x.size
    spent = 0
    for eps_rel in radii:
        for _ in range(max_iter):
            if spent >= max_evals:
                return x, fx
            eps = eps_rel * max(1.0, float(np.linalg.norm(x)))
            grads = [f(x)[1]]
            for _k in range(n + 1):
                u = rng.normal(size=n)
                pt = x + eps * rng.uniform() ** (1.0 / n) * u / max(np.linalg.norm(u), 1e-300)
                v, g = f(pt)
                if math.isfinite(v):
                    grads.append(g)
            spent += n + 2
            d = _min_norm_in_hull(np.array(grads))
            dd = float(d @ d)
            if math.sqrt(dd) <= tol * max(1.0, abs(fx)):
                break
            t, moved = 1.0, False
            for _ls in range(40):
                xt = x - t * d
                ft = f(xt)[0]
                spent += 1
                if ft < fx - 1e-6 * t * dd:
                    x, fx, moved = xt, ft, True
                    break
                t *= 0.5
                if t * math.sqrt(dd) < 1e-3 * eps:
                    break
            if not moved:
                break
    return x, fx


def _check_sof_stabilizable(plant: LTIPlant) -> None:
    """Reject plants with unstable modes that u cannot move or y cannot see (PBH tests)."""
    n = plant.A.shape[0]
    where = f"plant {plant.name!r}: " if plant.name else ""
    for lam in np.linalg.eigvals(plant.A):
        if lam.real < -_marginal(plant):  # a mode at -1e-16 is an integrator in floating point
            continue
        ctrb = np.hstack([lam * np.eye(n) - plant.A, plant.Bu])
        obsv = np.vstack([lam * np.eye(n) - plant.A, plant.Cy])
        tol = 1e-9 * max(1.0, np.linalg.norm(plant.A))
        if np.linalg.svd(ctrb, compute_uv=False)[-1] < tol:
            raise InfeasibleError(f"{where}no static output feedback can stabilise this plant: the mode at {lam:.6g} "
                                  "is not controllable from u")
        if np.linalg.svd(obsv, compute_uv=False)[-1] < tol:
            raise InfeasibleError(f"{where}no static output feedback can stabilise this plant: the mode at {lam:.6g} "
                                  "is not observable from y")


def _as_plants(plant) -> tuple[LTIPlant, ...]:
    """One plant or a sequence of plants sharing nu and ny."""
    plants = (plant,) if isinstance(plant, LTIPlant) else tuple(plant)
    if not plants:
        raise InputError("no plant given")
    for i, p in enumerate(plants):
        if not isinstance(p, LTIPlant):
            raise InputError(f"plant {i} is a {type(p).__name__}, not an LTIPlant")
    nu, ny = plants[0].dims["nu"], plants[0].dims["ny"]
    for i, p in enumerate(plants[1:], start=1):
        if (p.dims["nu"], p.dims["ny"]) != (nu, ny):
            raise DimensionError(f"plant {i} ({p.name or 'unnamed'}) has (nu, ny) = ({p.dims['nu']}, {p.dims['ny']}); "
                                 f"one gain needs the same as plant 0: ({nu}, {ny})")
    return plants


def _as_structure(structure, nu: int, ny: int) -> GainStructure:
    if structure is None:
        return GainStructure.full(nu, ny)
    if not isinstance(structure, GainStructure):
        structure = GainStructure.from_spec(structure, (nu, ny))
    if structure.shape != (nu, ny):
        raise DimensionError(f"structure has shape {structure.shape}; the gain K is (nu, ny) = ({nu}, {ny})")
    if structure.n_free == 0:
        raise InputError("structure: no entry of K is free (every mask entry is 0)")
    return structure


def _max_abscissa(plants, K) -> float:
    return max(float(np.max(np.linalg.eigvals(closed_loop_matrices(p, K)[0]).real)) for p in plants)


def _marginal(plant: LTIPlant) -> float:
    """Real parts above ``-_marginal`` count as on the imaginary axis [1/s]: COMPleib CSE1 has an
    eigenvalue at -9.4e-17 (an integrator), whose H-infinity norm is infinite. The bound is the
    rounding error of the eigenvalues, 1000 eps ||A|| (it was 1e-9 ||A||, which took EB5's lightly damped
    modes, at -1e-7 +- 400j with ||A|| = 1.6e5 and resolved to 1e-11, for integrators and refused the
    plant as not stabilisable)."""
    return 1e3 * float(np.finfo(float).eps) * max(1.0, float(np.linalg.norm(plant.A, 2)))


def stabilizing_gain(plant, seed: int = 0, starts: int = 20, margin: float = 1e-2,
                     max_gain_norm: float | None = None, structure=None) -> np.ndarray:
    """A static gain K (nu x ny) that stabilises the closed loop of every plant, kept small.

    Returns the fixed part of the structure (``0`` without one) if it stabilises every plant.
    Otherwise minimises the largest closed-loop spectral abscissa over the free entries by BFGS from
    the origin, then from ``starts - 1`` seeded random gains, and stops as soon as the abscissa is below
    ``-margin * max(1, |Re lambda(A)|_max)`` in balanced coordinates (a gain that is merely stable, not
    driven to large values, gives well-conditioned LMIs). If that level is not reached within two starts
    of the first stabilising one, the most stable gain found is returned.

    Parameters
    ----------
    plant : LTIPlant or sequence of LTIPlant
        The plant(s); one gain for all.
    structure : GainStructure or its file format, optional
        Free and fixed entries of K.

    Raises
    ------
    InfeasibleError
        If no stabilising gain is found (or provably none exists, by the PBH tests).
    """
    plants = _as_plants(plant)
    d = plants[0].dims
    st = _as_structure(structure, d["nu"], d["ny"])
    margin_0 = max(_marginal(p) for p in plants)
    if _max_abscissa(plants, st.fixed) < -margin_0:
        return st.fixed.copy()
    for p in plants:
        _check_sof_stabilizable(p)
    sc = _scale(plants, st)
    f = _spectral_abscissa_and_gradient(sc, max_gain_norm)
    rng = np.random.default_rng(seed)
    worst_open = max(float(np.max(np.abs(np.linalg.eigvals(p.A).real))) for p in sc.plants)
    target = -margin * max(1.0, worst_open)
    best = (math.inf, None)
    stable_at = None
    for k in range(starts):
        x0 = np.zeros(st.n_free) if k == 0 else rng.normal(scale=float(k), size=st.n_free)
        x, fx = _bfgs_weak_wolfe(f, x0, max_iter=200, target=target)
        if fx < best[0]:
            best = (fx, x)
        if fx < target:
            break
        if best[0] < 0:
            stable_at = k if stable_at is None else stable_at
            if k - stable_at >= 2:  # stable, if short of the margin: two more tries, then take it
                break
    if best[0] < 0 and _max_abscissa(plants, sc.from_scaled(sc.expand(best[1]))) < -margin_0:
        return sc.from_scaled(sc.expand(best[1]))
    raise InfeasibleError(
        f"no stabilising static output feedback found from {starts} starts (best closed-loop spectral abscissa "
        f"{best[0]:.4g} 1/s in balanced coordinates); the plant may not be stabilisable by static output feedback"
        + ("" if st.is_full else " with this structure") + ("" if len(plants) == 1 else f" (for all {len(plants)} plants at once)")
    )


# ----------------------------------------------------------------------------------- LMI coordinate descent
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
        import warnings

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


def _max_norm(plants, K, method: str = "auto") -> float:
    """Largest exact closed-loop norm over the plants (inf if any loop is unstable or fails)."""
    worst = 0.0
    for p in plants:
        res = _norm_or_inf(p, K, method)
        if not (res.stable and math.isfinite(res.norm)):
            return math.inf
        worst = max(worst, res.norm)
    return worst


# ----------------------------------------------------------------------------------- nonsmooth stage
def _sample_value(task):
    """The largest norm of a sampled gain over the plants, inf if it breaks the bound or destabilises one."""
    sc, max_gain_norm, x = task
    Ks = sc.expand(x)
    if not sc.gain_within(Ks, max_gain_norm) or _max_abscissa(sc.plants, Ks) >= 0:
        return math.inf
    return _max_norm(sc.plants, Ks)


def _random_starts(sc: _Scaled, base_x, restarts: int, samples: int, rng, max_gain_norm, f_abs,
                   workers_pool=None) -> list[np.ndarray]:
    """``restarts`` extra starts: the best of ``samples`` seeded random gains that stabilise every plant
    (log-uniform magnitudes over six decades around ``base_x``, random signs); where too few of them
    stabilise (an unstable plant), random gains stabilised by the spectral-abscissa BFGS, as HIFOO does.
    The samples are drawn first, in order, and then evaluated (in ``workers_pool`` if given, in chunks),
    so the starts do not depend on the number of workers."""
    if restarts <= 0:
        return []
    n = base_x.size
    scale = max(1.0, float(np.max(np.abs(base_x), initial=0.0)))
    xs = []
    for k in range(samples):
        if k % 2:  # broad: log-uniform magnitudes, random signs
            xs.append(scale * 10.0 ** rng.uniform(-3.0, 3.0, size=n) * rng.choice([-1.0, 1.0], size=n))
        else:  # local: the base gain perturbed at a random scale
            xs.append(base_x + scale * 10.0 ** rng.uniform(-2.0, 0.0) * rng.normal(size=n))
    tasks = [(sc, max_gain_norm, x) for x in xs]
    if workers_pool is not None and len(tasks) > 1:
        values = list(workers_pool.map(_sample_value, tasks, chunksize=max(1, len(tasks) // 16)))
    else:
        values = [_sample_value(t) for t in tasks]
    pool = [(v, x) for v, x in zip(values, xs) if math.isfinite(v)]
    pool.sort(key=lambda c: c[0])
    starts = [x for _, x in pool[:restarts]]
    target = -1e-2 * max(1.0, max(float(np.max(np.abs(np.linalg.eigvals(p.A).real))) for p in sc.plants))
    for k in range(4 * restarts):
        if len(starts) >= restarts:
            break
        x0 = base_x + rng.normal(scale=scale, size=n) * 10.0 ** rng.uniform(-2.0, 1.0)
        x, fx = _bfgs_weak_wolfe(f_abs, x0, max_iter=200, target=target)
        if fx < 0:
            starts.append(x)
    return starts


def _sqp(f: _Objective, x0, max_evals: int) -> tuple[float, np.ndarray]:
    """The minimax step of :mod:`msrubber.control.minimax` from ``x0`` within ``max_evals``
    evaluations: ``(value, x)``, never worse than ``x0``. Where it does not converge (it crawls along a
    stability boundary, where the peaks' linear models hold only over tiny steps, or runs out of
    budget), BFGS, whose line search copes there, takes over, and the minimax step finishes from its
    point."""
    stats: dict = {}
    x, fx = minimax_sqp(f.pieces, f.value, x0, piece_at=f.piece_at, max_iter=100_000, max_evals=max_evals,
                        stats=stats)
    if stats.get("reason") == "stationary" or not math.isfinite(fx):
        return fx, x
    xb, fb = _bfgs_weak_wolfe(f, x, max_iter=100_000, max_evals=max_evals // 2)
    if not fb < fx:
        return fx, x
    xs, fs = minimax_sqp(f.pieces, f.value, xb, piece_at=f.piece_at, max_iter=100_000, max_evals=max_evals // 2)
    return (fs, xs) if fs < fb else (fb, xb)


def _short_run(task):
    """A start's short BFGS run, in its own objective: ``(value, x, evaluations)``. Every budget counts its
    own evaluations, so a run gives the same answer in any process (the stage's ``workers``)."""
    coords, max_gain_norm, x0, max_evals = task
    f = _Objective(coords, max_gain_norm)
    x, fx = _bfgs_weak_wolfe(f, x0, max_iter=100_000, max_evals=max_evals)
    return fx, x, f.evaluations


def _long_run(task):
    """A chosen start's continuation: BFGS on a third of the budget, then the minimax step."""
    coords, max_gain_norm, x0, max_evals = task
    f = _Objective(coords, max_gain_norm)
    x1, _ = _bfgs_weak_wolfe(f, x0, max_iter=100_000, max_evals=max_evals // 3)
    fx, x = _sqp(f, x1, max_evals)
    return fx, x, f.evaluations


def _map(fn, tasks, pool):
    return list(pool.map(fn, tasks)) if pool is not None and len(tasks) > 1 else [fn(t) for t in tasks]


def _nonsmooth(sc: _Scaled, starts_K, restarts, samples, seed, max_evals, max_gain_norm, alt: _Scaled | None = None,
               pool=None):
    """BFGS from every start; the best two further by BFGS and then the minimax step; then cycles of
    gradient sampling and the minimax step from the best; returns candidates (value, K, refined) in plant
    units, the number of exact-norm evaluations and of starts.

    ``alt``: other balanced coordinates (the system matrix's, where ``sc`` balances A alone). Every start
    then also gets its short BFGS run there, from the same gain; the best two runs in ``sc`` continue as
    without ``alt``, and the best run in ``alt`` continues as well. BFGS is not invariant under a change
    of variables, and neither balancing wins everywhere (COMPleib, the 85 plants of at most 12 states:
    the system matrix's gave ROC2 2.84 against 45.7 and NN6 3689 against 5603, A's gave AC11 2.92
    against 3.52 and the paper's quarter car 8.4379 against 8.4614). Letting the best two of all runs
    continue instead was measured and dropped: the other coordinates' short runs then took the places of
    a start that ends best (AC3 3.611 against 3.419)."""
    f = _Objective(sc, max_gain_norm)
    fa = None if alt is None else _Objective(alt, max_gain_norm)
    rng = np.random.default_rng(seed)
    given = [sc.free(sc.to_scaled(K)) for K in starts_K]
    starts = []
    for x in given:  # drop duplicates (K = 0 and the LMI gain may coincide)
        if not any(np.allclose(x, y, rtol=1e-12, atol=1e-300) for y in starts):
            starts.append(x)
    starts += _random_starts(sc, starts[0], restarts, samples, rng, max_gain_norm,
                             _spectral_abscissa_and_gradient(sc, max_gain_norm), pool)
    # successive halving (deterministic): every start gets a short BFGS run; the best two continue; the
    # best of those is polished. A fixed early cut by value would kill good starts that begin high (on
    # COMPleib AC9 the stabilising gain starts at 1e3 and ends at 1.01, while the LMI gain starts at 20
    # and ends at 7).
    short = max(200, max_evals // 10)
    objectives = [f] if fa is None else [f, fa]
    coords = [sc] if alt is None else [sc, alt]
    # the short runs (and below the continuations) are independent: in ``pool``'s processes when given,
    # each in its own objective, so the answer does not depend on the number of workers
    tasks = [(sc, max_gain_norm, x0, short) for x0 in starts]
    if fa is not None:  # the same gains in the other coordinates
        tasks += [(alt, max_gain_norm, alt.free(alt.to_scaled(sc.from_scaled(sc.expand(x0)))), short) for x0 in starts]
    remote = 0  # evaluations of the runs in their own objectives
    first = []
    for k, (fx, x, ev) in enumerate(_map(_short_run, tasks, pool)):
        remote += ev
        if math.isfinite(fx):
            first.append((fx, x, 0 if k < len(starts) else 1))
    first.sort(key=lambda c: c[0])
    results = list(first)
    chosen = [c for c in first if c[2] == 0][:2] + [c for c in first if c[2] == 1][:1]
    # BFGS first (robust far from a solution, and along stability boundaries), then the minimax step,
    # which converges where BFGS crawls across the kinks of several active peaks
    for (fx, x, ev), (_, _, j) in zip(_map(_long_run, [(coords[j], max_gain_norm, x0, max_evals)
                                                       for _, x0, j in chosen], pool), chosen):
        remote += ev
        results.append((fx, x, j))
    if results:
        # polish the best point: gradient sampling moves off a kink that the peak model does not capture
        # (a multiple singular value, a peak the grid missed), then the minimax step again; repeated
        # while a cycle gains more than 1e-5 (relative), within one budget
        fx, x, j = min(results, key=lambda c: c[0])
        g = objectives[j]
        spent = g.evaluations
        while g.evaluations - spent < max_evals:
            before = fx
            x, fx = _gradient_sampling(g, x, fx, rng, max_evals=min(max_evals, 30 * (x.size + 2)))
            fs, xs = _sqp(g, x, max_evals)
            if fs < fx:
                x, fx = xs, fs
            if not fx < before * (1 - 1e-5):
                break
        results.append((fx, x, j))  # each step returns the best point it saw: fx never exceeds the start's
    out = [(fx, coords[j].from_scaled(coords[j].expand(x)), True) for fx, x, j in results]
    return out, remote + sum(o.evaluations for o in objectives), len(starts) * len(objectives)


def _norm_or_inf(plant: LTIPlant, K, method: str = "auto", check: str = "fast") -> ClosedLoopNorm:
    """The closed-loop norm, or an unusable (infinite) one if every norm algorithm fails. ``check``: the
    AB13DD check (:func:`msrubber.control.norms.hinf_norm`); the design's own values use ``fast``, its
    certification ``thorough``."""
    try:
        return closed_loop_hinf_norm(plant, K, method=method, check=check)
    except SolverError:
        return ClosedLoopNorm(math.inf, False, math.nan, math.nan)


def _check_gain_unbounded(plants, sc: _Scaled, K, gamma, max_gain_norm, notes) -> None:
    """Warn when the infimum lies at ||K|| -> inf: the norm still falls along the ray of the free part
    (``fixed + t (K - fixed)``, t > 1), or K sits on the gain bound."""
    import warnings

    from ..exceptions import GainBoundWarning

    fixed = sc.structure.fixed
    knorm = float(np.linalg.norm(K))
    on_bound = not sc.gain_within(sc.to_scaled(fixed + 1.01 * (K - fixed)), max_gain_norm)
    further = _max_norm(plants, fixed + 10.0 * (K - fixed))
    falling = further < gamma * (1 - 1e-4)
    if not (on_bound or falling):
        return
    pole = min(float(np.min(np.linalg.eigvals(closed_loop_matrices(p, K)[0]).real)) for p in plants)
    parts = []
    if on_bound:
        parts.append(f"the design stopped on {'max_gain_norm' if max_gain_norm is not None else 'the built-in gain safeguard'} "
                     f"(||K|| = {knorm:.6g})")
    if falling:
        parts.append(f"the H-infinity norm still falls as the gain grows (gamma(10 K) = {further:.6g} < {gamma:.6g})")
    msg = "; ".join(parts) + (f": the infimum is approached only as ||K|| -> inf (fastest closed-loop pole {pole:.3g} 1/s)")
    if max_gain_norm is None:
        msg += "; bound the gain with max_gain_norm (--max-gain-norm)"
    notes.append(msg)
    warnings.warn(msg, GainBoundWarning, stacklevel=3)


def _imaginary_axis_zeros(A, B, C, D) -> bool:
    """Whether the system matrix ``[[A - s I, B], [C, D]]`` (tall or wide, of full rank at infinity) loses
    rank somewhere on the imaginary axis: finite invariant zeros from the generalised eigenvalues of the
    square pencil ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]`` after a compression to a square shape."""
    n = A.shape[0]
    M = np.block([[A, B], [C, D]])
    E = sla.block_diag(np.eye(n), np.zeros((C.shape[0], B.shape[1])))
    r, c = M.shape
    if r > c:  # tall: project the rows on a random orthonormal basis of matching size (keeps the zeros)
        Q = np.linalg.qr(np.random.default_rng(0).normal(size=(r, c)))[0]
        M, E = Q.T @ M, Q.T @ E
    elif c > r:
        Q = np.linalg.qr(np.random.default_rng(0).normal(size=(c, r)))[0]
        M, E = M @ Q, E @ Q
    try:
        z = sla.eigvals(M, E)
    except (np.linalg.LinAlgError, ValueError):
        return True
    z = z[np.isfinite(z)]
    scale = max(1.0, float(np.linalg.norm(A, 2)))
    return bool(np.any(np.abs(z.real) <= 1e-9 * np.maximum(scale, np.abs(z))))


def full_order_hinf_gamma(plant: LTIPlant) -> tuple[float | None, str]:
    """The full-order H-infinity optimum of ``plant``: the smallest norm that any controller, static or
    dynamic of any order, reaches; a lower bound on every static gain's gamma.

    python-control's ``hinfsyn`` (SLICOT SB10AD, Riccati equations with gamma iteration) computes it for
    *regular* plants: ``Dzu`` of full column rank, ``Dyw`` of full row rank, ``(A, Bu)`` stabilisable,
    ``(Cy, A)`` detectable, and no invariant zeros of ``(A, Bu, Cz, Dzu)`` or ``(A, Bw, Cy, Dyw)`` on the
    imaginary axis. These are checked first, because SB10AD does not always refuse a plant that breaks
    them: on COMPleib HE4 (``Dyw = 0``) it never returns.

    Returns
    -------
    (gamma, reason) : (float, "") or (None, why it is not available)
    """
    import warnings

    import control as ct

    A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw = (plant.matrices()[k] for k in ("A", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw"))
    nu, ny = Bu.shape[1], Cy.shape[0]
    if np.linalg.matrix_rank(Dzu) < nu:
        return None, "singular problem: Dzu is not of full column rank"
    if np.linalg.matrix_rank(Dyw) < ny:
        return None, "singular problem: Dyw is not of full row rank"
    n = A.shape[0]
    for lam in np.linalg.eigvals(A):
        if lam.real >= 0:
            if np.linalg.svd(np.hstack([lam * np.eye(n) - A, Bu]), compute_uv=False)[-1] < 1e-9 * max(1.0, np.linalg.norm(A)):
                return None, "(A, Bu) is not stabilisable"
            if np.linalg.svd(np.vstack([lam * np.eye(n) - A, Cy]), compute_uv=False)[-1] < 1e-9 * max(1.0, np.linalg.norm(A)):
                return None, "(Cy, A) is not detectable"
    if _imaginary_axis_zeros(A, Bu, Cz, Dzu) or _imaginary_axis_zeros(A, Bw, Cy, Dyw):
        return None, "an invariant zero lies on the imaginary axis"
    try:
        P = ct.ss(A, np.hstack([Bw, Bu]), np.vstack([Cz, Cy]), np.block([[Dzw, Dzu], [Dyw, np.zeros((ny, nu))]]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, _, gam, _ = ct.hinfsyn(P, ny, nu)
    except Exception as exc:  # noqa: BLE001 - slycot raises several classes; the bound is then "not available"
        return None, f"hinfsyn failed: {exc}".splitlines()[0]
    gam = float(gam)
    return (gam, "") if math.isfinite(gam) and gam > 0 else (None, f"hinfsyn returned gamma = {gam!r}")


#: largest plant [states] whose LMI stage runs by default (``max_iter=None``)
LMI_AUTO_MAX_STATES = 12
#: largest plant [states] whose default LMI stage is a descent (LMI_AUTO_ITERATIONS iterations); above,
#: up to LMI_AUTO_MAX_STATES, it solves the first LMI only (docs/interpretations.md, H5)
LMI_DESCENT_MAX_STATES = 6
LMI_AUTO_ITERATIONS = 20


def synthesize_sof_hinf(
    plant,
    K0=None,
    *,
    structure=None,
    max_iter: int | None = None,
    tol: float = 1e-4,
    patience: int = 3,
    refine: bool = True,
    restarts: int = 6,
    samples: int = 400,
    max_evals: int = 3000,
    seed: int = 0,
    solver: str | None = None,
    max_gain_norm: float | None = None,
    eps: float = 1e-7,
    relax: float = 0.2,
    lower_bound: bool = True,
    progress=None,
    balance: str = "auto",
    workers: int = 1,
) -> HinfDesign:
    """Static output feedback ``u = K y`` that minimises the closed-loop H-infinity norm ``w -> z``.

    Parameters
    ----------
    plant : LTIPlant or sequence of LTIPlant
        The generalised plant, or several plants with the same ``nu`` and ``ny`` (loads, tire
        stiffnesses, the field-dependent stiffness of the rubber): one gain that stabilises all of them
        and minimises the largest of their norms.
    K0 : array_like, optional
        Stabilising initial gain (nu x ny); it must respect ``structure``. Default: see the module
        docstring.
    structure : GainStructure or its file format, optional
        Free entries of K and values of the fixed ones (:mod:`msrubber.control.structure`); a
        decentralised controller is one. Default: every entry free.
    max_iter : int, optional
        Maximum coordinate-descent (LMI) iterations (each = centring, K-step and P-step); 0 solves only
        the first LMI. Default: ``LMI_AUTO_ITERATIONS`` (20) up to ``LMI_DESCENT_MAX_STATES`` (6)
        states, the first LMI only up to ``LMI_AUTO_MAX_STATES`` (12), and the LMI stage skipped above
        (an SDP costs about 0.05 s at 4 states, 0.3 s at 9 and 14 s at 28, and the LMI gain is one start
        of the nonsmooth stage; docs/interpretations.md H5). The iterations stop earlier when the bound
        stalls (``tol``, ``patience``). An explicit value always runs the stage.
    tol, patience : float, int
        Stop when the LMI bound improves by less than ``tol`` (relative) ``patience`` times in a row.
    refine : bool
        Run the nonsmooth optimisation of the exact norm after the LMIs.
    restarts : int
        Extra starts of the nonsmooth stage beyond the initial gain and the LMI gains (at the end of the
        descent and at its iterations 10, 20 and 50): the best of ``samples``
        seeded random gains that stabilise every plant (log-uniform magnitudes over six decades around
        the initial gain, random signs), or random gains stabilised first where too few of them do.
    samples : int
        Random gains evaluated to choose the extra starts.
    max_evals : int
        Budget of norm evaluations (deterministic: the same on every machine): every start gets a tenth
        of it (at least 200); the best two starts a third of it by BFGS and then at most one budget of
        the minimax step (:mod:`msrubber.control.minimax`; where it crawls, half a budget of BFGS and
        half of the minimax step again); the polishing of the best point (gradient sampling and minimax
        cycles) at most one budget more.
    seed : int
        Seed of every random start and sample.
    solver : str, optional
        cvxpy solver name; default Clarabel, then SCS for the first LMI (SCS with the iteration cap of
        ``SDP_SOLVER_OPTIONS``).
    max_gain_norm : float, optional
        Bound on the Frobenius norm of K, in the plant's units. On some plants the norm keeps falling
        as the gain grows (COMPleib HE1; a plant with A = Bu = Cy = 1), so the infimum is approached only
        as ``||K|| -> inf``; the design then stops at this bound, and a :class:`GainBoundWarning` says
        so. Without it, a safeguard of 1e10 max(1, ||A||) in balanced units applies.
    eps : float
        Strictness margin of the LMIs (in balanced coordinates).
    relax : float
        Initial relative relaxation of the centring step: the Lyapunov matrix for the K-step is the most
        interior one at level ``(1 + relax) gamma``; it is reduced fourfold whenever the K-step fails
        to improve the bound.
    lower_bound : bool
        Compute ``full_order_gamma`` (one ``hinfsyn`` per plant).
    progress : callable, optional
        Called as ``progress(iteration, lmi_gamma)`` after each LMI iteration.
    balance : {"auto", "gebal", "system", "both"}
        The balanced coordinates in which the LMIs and the nonsmooth stage work (the norm and the set of
        gains do not depend on them, but BFGS and the SDPs' conditioning do): ``gebal`` balances A alone,
        ``system`` the system matrix ``[[A, B], [C, 0]]`` (SLICOT TB01ID); ``auto`` is ``gebal`` unless
        that inflates the system matrix more than :data:`GEBAL_INFLATION_MAX` times (a nearly triangular
        A, COMPleib TF1-3), then ``system``; ``both`` is ``auto`` plus every start's short BFGS run in the
        other coordinates as well, the best of those continuing beside ``auto``'s best two (about 60 %
        more evaluations; docs/interpretations.md H11 for what each gives on COMPleib).
    workers : int
        Processes that run the nonsmooth stage's starts and continuations in parallel (1: in this
        process). The answer is the same for any number: every run has its own budget and objective.

    Returns
    -------
    HinfDesign

    Raises
    ------
    InfeasibleError
        If no stabilising gain exists or none is found, or the given K0 does not stabilise.
    SolverError
        If the norm cannot be computed for any candidate gain. (An SDP solver that fails on the first
        LMI only skips the LMI stage, with a note.)
    DimensionError
        If K0 or the structure has the wrong shape, or the plants differ in ``nu`` or ``ny``.
    InputError
        If ``max_gain_norm`` is not a positive number, K0 exceeds it or breaks the structure, the
        structure leaves no entry free, or ``balance`` is not one of its choices.

    Warns
    -----
    GainBoundWarning
        When the norm still falls as the gain grows beyond the returned K (the infimum lies at
        ``||K|| -> inf``), or the returned K sits on the gain bound.
    """
    t0 = time.perf_counter()
    notes: list[str] = []
    if max_gain_norm is not None and not (isinstance(max_gain_norm, (int, float)) and math.isfinite(max_gain_norm)
                                          and max_gain_norm > 0):
        raise InputError(f"max_gain_norm = {max_gain_norm!r} must be a positive number (plant units)")
    if balance not in BALANCE_CHOICES:
        raise InputError(f"balance = {balance!r}; choose one of {', '.join(BALANCE_CHOICES)}")
    if not (isinstance(workers, int) and not isinstance(workers, bool) and 1 <= workers <= 1024):
        raise InputError(f"workers = {workers!r} must be an integer in 1..1024")
    plants = _as_plants(plant)
    d = plants[0].dims
    st = _as_structure(structure, d["nu"], d["ny"])
    sc = _scale(plants, st, "auto" if balance == "both" else balance)
    used_balance = sc.balance
    if K0 is None:
        K_init = stabilizing_gain(plants, seed=seed, max_gain_norm=max_gain_norm, structure=st)
    else:
        K_init = _check_gain(plants[0], K0)
        gap = st.violation(K_init)
        if gap > 1e-12 * max(1.0, float(np.max(np.abs(st.fixed)))):
            i, j = (int(v) for v in np.argwhere((np.abs(K_init - st.fixed) == gap) & ~st.mask)[0])
            raise InputError(f"the initial gain breaks the structure: K0[{i}][{j}] = {K_init[i, j]!r}, fixed at "
                             f"{st.fixed[i, j]!r}")
        if max_gain_norm is not None and np.linalg.norm(K_init) > max_gain_norm:
            raise InputError(f"the initial gain has ||K|| = {np.linalg.norm(K_init):.6g} > max_gain_norm = {max_gain_norm:g}")
        alpha = _max_abscissa(plants, K_init)
        if not alpha < 0:
            raise InfeasibleError(f"the initial gain does not stabilise the plant (spectral abscissa {alpha:.4g} 1/s)")
    init_gamma = _max_norm(plants, K_init)
    if not math.isfinite(init_gamma):
        raise InfeasibleError("the initial gain does not stabilise the plant, or its norm cannot be computed")
    nx = max(p.dims["nx"] for p in plants)
    if max_iter is None and nx > LMI_AUTO_MAX_STATES:
        notes.append(f"LMI stage skipped: {nx} states > {LMI_AUTO_MAX_STATES} (give max_iter, --max-iter, to run it)")
        K_lmi, log, it, used, checkpoints = K_init, [], 0, "", []
    else:
        steps = _LMISteps(sc, eps, solver, max_gain_norm)
        if max_iter is None:  # the SDPs cost about 0.05 s up to 6 states, 0.3 s at 9 and 1 s at 12
            max_iter = LMI_AUTO_ITERATIONS if nx <= LMI_DESCENT_MAX_STATES else 0
        K_lmi_s, log, it, checkpoints = _lmi_descent(sc, steps, sc.to_scaled(K_init), int(max_iter), tol, patience,
                                                     relax, progress, notes)
        K_lmi, used = sc.from_scaled(K_lmi_s), steps.used
        checkpoints = [sc.from_scaled(Ks) for Ks in checkpoints]
    lmi_exact = _max_norm(plants, K_lmi)
    candidates = [(lmi_exact, K_lmi, False), (init_gamma, K_init, False)]
    evaluations = n_starts = 0
    if refine:
        given = ([K_lmi, K_init] if lmi_exact <= init_gamma else [K_init, K_lmi]) + checkpoints
        alt = None
        if balance == "both":
            alt = _scale(plants, st, "system" if sc.balance == "gebal" else "gebal")
            if alt.same_as(sc):
                alt = None
            else:
                used_balance = f"{sc.balance}+{alt.balance}"
        if workers > 1:
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(workers) as pool:
                found, evaluations, n_starts = _nonsmooth(sc, given, restarts, samples, seed, max_evals,
                                                          max_gain_norm, alt, pool)
        else:
            found, evaluations, n_starts = _nonsmooth(sc, given, restarts, samples, seed, max_evals, max_gain_norm,
                                                      alt)
        candidates += found
    # certify the candidates independently (python-control) in the order of their own values and keep
    # the best stable one; a candidate whose value exceeds a certified one by more than the two norm
    # computations can differ (1e-6 relative; they agree to about 1e-9) cannot win and is not certified
    best = None
    for value, K, refined in sorted(candidates, key=lambda c: c[0] if math.isfinite(c[0]) else math.inf):
        if best is not None and not value <= best[0].norm * (1 + 1e-6):
            break
        K = st.fixed + np.where(st.mask, K, 0.0)  # exactly the fixed values (scaling round-off)
        certs = [_norm_or_inf(p, K, method="control", check="thorough") for p in plants]
        if not all(c.stable and math.isfinite(c.norm) for c in certs):
            continue
        worst = max(certs, key=lambda c: c.norm)
        if best is None or worst.norm < best[0].norm:
            best = (worst, K, refined, certs, value)
    if best is None:
        raise SolverError("the H-infinity norm could not be computed for any candidate gain")
    cert, K, refined, certs, own = best
    if math.isfinite(own) and cert.norm > own * (1 + 1e-5):
        # the optimiser's checked norm was low at this gain (a peak that neither AB13DD nor the Hamiltonian
        # check resolved): the design may have been drawn towards it, so say so
        notes.append(f"the certified norm of the returned gain, {cert.norm:.6g}, is {cert.norm / own - 1:.2%} above the "
                     f"optimiser's value {own:.6g}: the optimiser's norm was inaccurate near this gain")
    _check_gain_unbounded(plants, sc, K, cert.norm, max_gain_norm, notes)
    lmi_gamma = float(log[-1]) if log else math.nan
    full = None
    if lower_bound:
        per_plant = [full_order_hinf_gamma(p) for p in plants]
        for p, (g, why) in zip(plants, per_plant):
            if g is None:
                notes.append(f"no full-order lower bound{' for ' + p.name if p.name else ''}: {why}")
        full = None if any(g is None for g, _ in per_plant) else max(g for g, _ in per_plant)
    return HinfDesign(
        K=K, gamma=cert.norm, stable=cert.stable, lmi_gamma=lmi_gamma, lmi_K=K_lmi, lmi_exact_gamma=lmi_exact,
        iterations=it, gamma_log=[float(v) for v in log], initial_K=K_init, initial_gamma=init_gamma, refined=refined,
        peak_frequency=cert.peak_frequency, spectral_abscissa=max(c.spectral_abscissa for c in certs),
        compute_time_s=time.perf_counter() - t0, solver=used, notes=notes,
        gammas=tuple(float(c.norm) for c in certs), full_order_gamma=full, structure=st,
        evaluations=evaluations, starts=n_starts, balance=used_balance,
    )
