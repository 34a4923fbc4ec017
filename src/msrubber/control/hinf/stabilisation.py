"""Stabilisation: a static gain that stabilises every plant (the minimiser of the largest spectral
abscissa), and the PBH test that refuses a plant whose unstable modes no static output feedback can move."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ...exceptions import DimensionError, InfeasibleError, InputError
from ..plant import LTIPlant, closed_loop_matrices
from ..structure import GainStructure
from .optimizers import _bfgs_weak_wolfe
from .scaling import _scale, _Scaled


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
