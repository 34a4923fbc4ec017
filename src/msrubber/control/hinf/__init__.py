"""H-infinity static-output-feedback synthesis for any LTI plant, or several at once, with structured gains.

The problem: find a static gain ``u = K y`` (K of shape nu x ny, some entries possibly fixed by a
:class:`~msrubber.control.structure.GainStructure`) that stabilises every plant and minimises the
largest closed-loop H-infinity norm ``max_i ||T_zw,i(K)||_inf``. It is nonconvex and nonsmooth; the
methods are those of HIFOO (Burke, Henrion, Lewis & Overton 2006, IFAC ROCOND, doi:10.3182/20060705-3-FR-2907.00059)
and hinfstruct (Apkarian & Noll 2006, IEEE TAC 51(1):71-86, doi:10.1109/TAC.2005.860290):

1. **Stabilisation.** ``K = 0`` (or the fixed part of the structure) where it stabilises every plant;
   otherwise the minimiser of the largest closed-loop spectral abscissa, by the BFGS below, from up to
   220 starts. With one free entry of K the root locus decides exactly, and a plant that no value
   stabilises is refused with the smallest spectral abscissa that any value reaches.
2. **Coordinate descent over LMIs** (the paper's method, Eq. 29; Ebihara, Peaucelle & Arzelier 2015,
   *S-Variable Approach to LMI-Based Robust Control*, Springer, doi:10.1007/978-1-4471-6606-1). The
   bounded-real-lemma matrix inequality is bilinear in (P, K). With K fixed it is an LMI in (P, gamma);
   with P fixed it is an LMI in (K, gamma) (one P per plant, one K and one gamma for all). Alternating
   the two never increases the bound gamma, since the previous point stays feasible. The LMIs are solved
   by cvxpy with Clarabel (SCS as a fallback for the first one). Every bound is checked against the
   exact norm of its own gain: an SDP answer below it (an inaccurate solve) ends the descent.
3. **Nonsmooth optimisation of the exact norm** (of its logarithm, which has the same minimisers and
   keeps the stopping tests relative where the norm falls towards 0) from several starts (the
   stabilising gain, the LMI gain, seeded random gains, stabilised where needed): BFGS with a weak-Wolfe
   line search (Lewis & Overton 2013, Math. Program. 141:135-163, doi:10.1007/s10107-012-0514-2) on ``x -> max_i ||T_zw,i||_inf``,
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

The stages live in one module each: :mod:`.scaling`, :mod:`.stabilisation`, :mod:`.lmi`,
:mod:`.objective` and :mod:`.optimizers` (the nonsmooth minimisers), :mod:`.nonsmooth` (the stage that
runs them from many starts), :mod:`.bounds` (exact norms, the gain bound, the full-order optimum) and
:mod:`.design` (:func:`synthesize_sof_hinf`, which runs them in order).
"""

from __future__ import annotations

from .bounds import full_order_hinf_gamma
from .design import (
    LMI_AUTO_ITERATIONS, LMI_AUTO_MAX_STATES, LMI_DESCENT_MAX_STATES, HinfDesign, synthesize_sof_hinf,
)
from .lmi import RHO_MIN, SDP_SOLVER_OPTIONS
from .objective import PEAK_LEVEL, _Objective
from .optimizers import _gradient_sampling
from .scaling import BALANCE_CHOICES, GEBAL_INFLATION_MAX, _scale
from .stabilisation import _as_structure, stabilizing_gain

__all__ = ["HinfDesign", "synthesize_sof_hinf", "stabilizing_gain", "full_order_hinf_gamma", "BALANCE_CHOICES",
           "PEAK_LEVEL", "SDP_SOLVER_OPTIONS", "RHO_MIN", "GEBAL_INFLATION_MAX", "LMI_AUTO_MAX_STATES",
           "LMI_DESCENT_MAX_STATES", "LMI_AUTO_ITERATIONS", "_Objective", "_scale", "_gradient_sampling",
           "_as_structure"]
