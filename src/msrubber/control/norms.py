"""The H-infinity norm of a stable state-space system, computed reliably.

Two independent algorithms, both of the Boyd-Balakrishnan / Bruinsma-Steinbuch family (level sets of
the largest singular value from the imaginary eigenvalues of a Hamiltonian matrix):

* ``"slycot"``: SLICOT AB13DD through slycot (structure-preserving, the reference implementation,
  also what python-control's ``norm(sys, 'inf')`` uses);
* ``"bbbs"``: the two-step algorithm of Bruinsma & Steinbuch (1990) written here with numpy's
  general eigensolver.

Why a second implementation: AB13DD occasionally reports that its (periodic) QR algorithm did not
converge for perfectly ordinary systems (seen on the quarter car at trial gains of the refinement, with
``tol = 1e-10``; the same system succeeds with ``tol = 1e-8``). python-control's own fallback
(``method='scipy'``) bisects on the Hamiltonian with an *absolute* test ``isclose(Re lambda, 0)``, which
depends on the scaling of the system and costs tens of eigenvalue problems; it is not a dependable
second opinion. ``method="auto"`` tries AB13DD at two tolerances and then ``"bbbs"``, so that one
routine's failure never ends a design.

References
----------
Boyd S, Balakrishnan V (1990) A regularity result for the singular values of a transfer matrix and a
quadratically convergent algorithm for computing its L-infinity norm. Systems & Control Letters
15(1):1-7. doi:10.1016/0167-6911(90)90037-U
Bruinsma NA, Steinbuch M (1990) A fast algorithm to compute the H-infinity norm of a transfer function
matrix. Systems & Control Letters 14(4):287-293. doi:10.1016/0167-6911(90)90049-Z
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError, SolverError

__all__ = ["HinfNorm", "hinf_norm", "sigma_max"]


@dataclass(frozen=True)
class HinfNorm:
    """``||G||_inf`` and where it is reached.

    Attributes
    ----------
    norm : float
        Largest singular value over frequency (``inf`` for an unstable or marginally stable system).
    peak_frequency : float
        A frequency where it is reached [rad/s] (``inf`` when the peak is the feedthrough D).
    method : str
        The algorithm that produced the value (``slycot``, ``slycot-tol1e-8`` or ``bbbs``).
    """

    norm: float
    peak_frequency: float
    method: str


def sigma_max(A, B, C, D, w: float) -> float:
    """Largest singular value of ``G(j w) = C (j w I - A)^-1 B + D`` [-], ``w`` in [rad/s]."""
    if not math.isfinite(w):
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0]) if G.size else 0.0


def _hamiltonian(A, B, C, D, g):
    """Hamiltonian whose imaginary eigenvalues j w are the frequencies where g is a singular value."""
    if not D.any():  # R = S = -g^2 I: the inverses are scalars (most loops have no feedthrough)
        n = A.shape[0]
        H = np.empty((2 * n, 2 * n))
        H[:n, :n], H[:n, n:], H[n:, :n], H[n:, n:] = A, (B @ B.T) / g, -(C.T @ C) / g, -A.T
        return H
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - g * g * np.eye(m)
    S = D @ D.T - g * g * np.eye(p)
    Ri = np.linalg.inv(R)
    Si = np.linalg.inv(S)
    top = np.hstack([A - B @ Ri @ D.T @ C, -g * B @ Ri @ B.T])
    bottom = np.hstack([g * C.T @ Si @ C, -A.T + C.T @ D @ Ri @ B.T])
    return np.vstack([top, bottom])


#: a Hamiltonian eigenvalue whose real part is within this fraction of its modulus, and whose mirror
#: image is missing from the computed spectrum, counts as a possible crossing of the level (it is then
#: checked by a singular-value evaluation) [-]
CROSSING_RTOL = 0.05


def _crossings(A, B, C, D, g: float, scale: float) -> np.ndarray:
    """Frequencies [rad/s] where ``g`` may be a singular value: the imaginary eigenvalues of the
    Hamiltonian, with a tolerance relative to its size (near sigma(D) it is ill-conditioned).

    The eigenvalue solver does not keep the Hamiltonian structure, so two crossings close together (a
    level just below a sharp peak) can come out off the axis: on COMPleib TF1, a level 0.2 % below a
    peak at 1.2e-3 rad/s gave eigenvalues with real parts of 1.1e-5, against a tolerance of 2e-8 from
    the matrix's size alone. Such a perturbed pair has lost its symmetry: the exact spectrum holds ``-conj
    (lam)`` with every ``lam``, and the computed one no longer does. So an eigenvalue within
    :data:`CROSSING_RTOL` of the axis (relative to its modulus) whose mirror image is missing is a
    candidate too; a genuine eigenvalue off the axis, near a lightly damped mode, has its mirror and is
    not (40-state COMPleib DLR2: 2 candidates instead of 39). A spurious candidate only costs one
    singular-value evaluation."""
    H = _hamiltonian(A, B, C, D, g)
    lam = np.linalg.eigvals(H)
    mod = np.abs(lam)
    on_axis = np.abs(lam.real) <= 1e-8 * max(scale, float(np.linalg.norm(H, 1))) + 1e-6 * mod
    near = np.nonzero(~on_axis & (np.abs(lam.real) <= CROSSING_RTOL * mod))[0]
    if near.size:
        mirror = -np.conj(lam[near])
        dist = np.abs(mirror[:, None] - lam[None, :]).min(axis=1)
        on_axis[near[dist > 0.25 * np.abs(lam[near].real)]] = True
    return np.sort(np.unique(np.abs(lam[on_axis].imag)))


def _sigma_batch(A, B, C, D, w: np.ndarray) -> np.ndarray:
    """Largest singular value of ``G(j w)`` at every frequency of ``w`` [rad/s] (one batched solve);
    ``-inf`` where the response cannot be evaluated."""
    n = A.shape[0]
    M = (1j * w)[:, None, None] * np.eye(n) - A
    T = C @ np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape)) + D
    s = np.linalg.svd(T, compute_uv=False)[:, 0]
    return np.where(np.isfinite(s), s, -np.inf)


#: local maxima of the candidate frequencies that the thorough check refines [-]
REFINED_MAXIMA = 3


def _exceeds(A, B, C, D, g: float, refine: bool = True) -> tuple[float, float] | None:
    """A frequency response value above ``g (1 + 1e-6)``, if one is found: ``(value, w)``, else None.
    The check that a claimed norm ``g`` is not below the true one.

    In exact arithmetic the Hamiltonian at the level has imaginary eigenvalues exactly when the response
    exceeds it, at the frequencies where it crosses the level. Computed, they can leave the axis by far
    more than any tolerance on an ill-conditioned loop (COMPleib TF1 in its own coordinates: real parts
    7 % of the modulus at a level 5 % below the peak), so every eigenvalue's imaginary part is a
    candidate frequency, with the poles' frequencies (``|Im p|`` and ``|p|``), 0, a point beyond the
    largest candidate (the level set can be unbounded on one side of its crossings) and the midpoints of
    neighbouring candidates; they are evaluated in one batched solve. ``refine`` then zooms into the
    :data:`REFINED_MAXIMA` highest local maxima of those values (a shrinking 7-point grid between each
    maximum's neighbours, until the grid is flat to 1e-9), so that a claim below a sharp peak by more than
    the level's 1e-6 is refuted even where no candidate lands on the peak. Without ``refine`` (the
    optimiser's inner loop, thousands of calls) the candidates are only the crossings that
    :func:`_crossings` accepts (with 0, the point beyond and the midpoints), and a level without one
    costs one eigenvalue problem and no solve: as fast as the check was before, and as blind where the
    solver moves crossings off the axis; the thorough check of the certification then names the
    difference (the design's note)."""
    d_norm = float(np.linalg.norm(D, 2)) if D.any() else 0.0
    level = g * (1.0 + 1e-6)
    if not math.isfinite(level):
        return None
    if d_norm > level:  # the response tends to sigma(D) at infinite frequency
        return d_norm, math.inf
    if not level > d_norm * (1.0 + 1e-9):
        return None
    try:
        if refine:
            lam = np.linalg.eigvals(_hamiltonian(A, B, C, D, level))
            poles = np.linalg.eigvals(A)
            extra = [np.abs(lam.imag), np.abs(poles.imag), np.abs(poles)]
        else:  # the inner loop's check: the crossings of _crossings only, and no solve without one
            extra = [_crossings(A, B, C, D, level, 1.0)]
            if extra[0].size == 0:
                return None
    except (np.linalg.LinAlgError, ValueError):
        return None
    cand = np.unique(np.concatenate([[0.0], *extra]))
    cand = cand[np.isfinite(cand)]
    pts = np.unique(np.concatenate([cand, 0.5 * (cand[:-1] + cand[1:]), [2.0 * cand[-1] + 1.0]]))
    try:  # one batched evaluation: a plant with many lightly damped modes gives many candidates
        s = _sigma_batch(A, B, C, D, pts)
    except (np.linalg.LinAlgError, ValueError):  # not a value the response reaches: no refutation
        return None
    i = int(np.argmax(s))
    if s[i] > level:
        return float(s[i]), float(pts[i])
    if not refine:
        return None
    inner = (s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])
    peaks = np.concatenate([[0] if s[0] >= s[1] else [], 1 + np.nonzero(inner)[0]]).astype(int)
    for j in peaks[np.argsort(-s[peaks])][:REFINED_MAXIMA]:
        lo, hi = pts[max(j - 1, 0)], pts[min(j + 1, pts.size - 1)]
        for _ in range(60):
            grid = np.linspace(lo, hi, 7)
            try:
                v = _sigma_batch(A, B, C, D, grid)
            except (np.linalg.LinAlgError, ValueError):
                break
            k = int(np.argmax(v))
            if v[k] > level:
                return float(v[k]), float(grid[k])
            lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, 6)]
            if hi - lo <= 1e-12 * hi or v[k] - v.min() <= 1e-9 * v[k]:  # flat to well below the level's 1e-6
                break
    return None


def _bbbs(A, B, C, D, tol: float = 1e-10, max_iter: int = 60, start=None, refine: bool = True) -> tuple[float, float]:
    """Two-step (Bruinsma-Steinbuch) level-set iteration; returns ``(norm, peak frequency)``. ``start``,
    a ``(value, frequency)`` that the response reaches, raises the starting lower bound. Where the
    iteration finds no crossing above its lower bound, the check of :func:`_exceeds` (``refine`` as
    there) may still find a higher value (crossings that the eigenvalue solver moved off the axis), and
    the iteration goes on from it."""
    ev = np.linalg.eigvals(A)
    d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0
    # starting lower bound: the feedthrough, DC, and the frequencies of the poles (the paper's choice:
    # |lambda| for a well-damped pole, Im lambda for a lightly damped one)
    cands = [0.0] + [abs(lam) for lam in ev] + [abs(lam.imag) for lam in ev if lam.imag != 0]
    g_lo, w_peak = d_norm, math.inf
    if start is not None and start[0] > g_lo:
        g_lo, w_peak = float(start[0]), float(start[1])
    for w in cands:
        s = sigma_max(A, B, C, D, w)
        if s > g_lo:
            g_lo, w_peak = s, w
    if g_lo == 0.0:
        return 0.0, 0.0
    scale = max(1.0, float(np.max(np.abs(ev))))
    for _ in range(max_iter):
        g = (1.0 + 2.0 * tol) * g_lo
        # the lower bound is always a value that G attains
        on_axis = _crossings(A, B, C, D, g, scale)
        best = g_lo
        if on_axis.size:
            pts = 0.5 * (on_axis[:-1] + on_axis[1:]) if on_axis.size > 1 else on_axis
            for w in np.concatenate([pts, on_axis]):
                s = sigma_max(A, B, C, D, float(w))
                if s > best:
                    best, w_best = s, float(w)
        if best <= g_lo * (1.0 + tol):  # no interval above the level: converged, unless the check finds one
            above = _exceeds(A, B, C, D, g_lo, refine=refine)
            if above is None:
                return g_lo, w_peak
            best, w_best = above
        g_lo, w_peak = best, w_best
    return g_lo, w_peak


def hinf_norm(A, B, C, D, method: str = "auto", tol: float = 1e-10, check: str = "thorough") -> HinfNorm:
    """H-infinity norm of ``(A, B, C, D)``, for a system whose poles are all in the open left half-plane.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices (n x n, n x m, p x n, p x m).
    method : {"auto", "slycot", "bbbs"}
        ``auto``: SLICOT AB13DD (tolerance ``tol``, then 1e-8), then the Bruinsma-Steinbuch iteration if
        both fail. ``slycot`` and ``bbbs`` use one algorithm only. An AB13DD answer counts only if no
        imaginary eigenvalue of the Hamiltonian at a level 1e-6 above it marks a frequency where the
        response exceeds that level (AB13DD can return a lower local peak at tol 1e-10); a refuted answer
        is a failure, and the Bruinsma-Steinbuch iteration then starts from the higher value found.
    tol : float
        Relative accuracy of the norm [-].
    check : {"thorough", "fast"}
        How an AB13DD answer is checked: ``thorough`` evaluates the response at every Hamiltonian
        eigenvalue's frequency and the poles' and refines the highest local maxima, so that an answer
        more than 1e-6 below the peak is refuted; ``fast`` (the optimiser's inner loop) evaluates only
        the crossings that are on the axis (or perturbed off it without their mirror image), as the check
        did before 2026-12-17, with the feedthrough and the level set's ends.

    Returns
    -------
    HinfNorm

    Raises
    ------
    SolverError
        If every algorithm asked for fails (the message names each failure).
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    if method not in ("auto", "slycot", "bbbs"):
        raise InputError(f"method = {method!r}; choose 'auto', 'slycot' or 'bbbs'")
    if check not in ("thorough", "fast"):
        raise InputError(f"check = {check!r}; choose 'thorough' or 'fast'")
    errors = []
    start = None  # a value that the response reaches, where AB13DD's answer was refuted
    if method in ("auto", "slycot"):
        import slycot

        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        jobd = "D" if np.any(D) else "Z"
        for t, label in ((tol, "slycot"), (max(tol, 1e-8), "slycot-tol1e-8")):
            try:
                g, w = slycot.ab13dd("C", "I", "N", jobd, n, m, p, A, np.eye(n), B, C, D, tol=t)
            except (slycot.exceptions.SlycotError, ValueError, np.linalg.LinAlgError) as exc:
                errors.append(f"AB13DD (tol {t:g}): {str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__}")
                continue
            if not math.isfinite(float(g)):
                errors.append(f"AB13DD (tol {t:g}): non-finite result {float(g)!r}")
                continue
            # AB13DD can miss the peak and return a lower local one (COMPleib DIS5 at tol 1e-10: 864.6
            # where the response reaches 1278.1); the Hamiltonian at a level just above its answer has
            # no imaginary eigenvalue exactly when no frequency exceeds it
            above = _exceeds(A, B, C, D, float(g), refine=check == "thorough")
            if above is None:
                return HinfNorm(float(g), float(w), label)
            errors.append(f"AB13DD (tol {t:g}): {float(g):.6g} is below the response at {above[1]:.6g} rad/s "
                          f"({above[0]:.6g})")
            if start is None or above[0] > start[0]:
                start = above
        if method == "slycot":
            raise SolverError("H-infinity norm failed: " + "; ".join(errors))
    try:
        g, w = _bbbs(A, B, C, D, tol=tol, start=start, refine=check == "thorough")
        if math.isfinite(g):
            return HinfNorm(float(g), float(w), "bbbs")
        errors.append(f"Bruinsma-Steinbuch: non-finite result {g!r}")
    except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
        errors.append(f"Bruinsma-Steinbuch: {exc}")
    raise SolverError("H-infinity norm failed: " + "; ".join(errors))
