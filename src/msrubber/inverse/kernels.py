"""Compiled kernels of the inverse model: the field B in [B_lo, B_hi] whose stress matches a target.

Every evaluation is a trial step of the material kernels (the field-independent Maxwell stress once per
solve, :func:`~msrubber.materials.kernels.maxwell_stress`, plus
:func:`~msrubber.materials.kernels.friction_elastic_stress` per field), which writes no state, so the
committed state is never touched.

A *field table* (:func:`field_table`) holds the field-dependent parameters (Eqs. 8-10) at the fields that
the solvers evaluate at fixed positions: the robust method's grid, and the golden-section points that
lead from the grid's end cells towards each bound (the path that a target out of range takes). A
simulation builds it once; an evaluation at a field found in the table skips the tanh, which is most of
an evaluation's cost. The values are those of :func:`~msrubber.materials.kernels.field_dependent` at the
same field, so the results are the same numbers bit for bit; a field not found in the table (a Brent
or bisection point) is evaluated in full. An empty table (zero rows) is valid.

Return convention of the solvers: ``(B, stress, saturated, evaluations)``.
"""

from __future__ import annotations

import math

import numpy as np
from .._numba import njit
from .._rootfind import bracket_distance

from ..materials.kernels import (field_dependent, friction_elastic_stress, maxwell_coefficients, maxwell_stress,
                                 step_coeffs_into)

__all__ = ["bisection_field", "robust_field", "solve_into", "solve_batch", "closed_loop_path", "count_sign_changes",
           "field_table", "work_size", "TABLE_COLUMNS", "PATH_ROWS", "NO_TABLE"]

#: columns of a field table: the field [T] and Eqs. (8)-(10) there, mu_e [Pa], tau_fmax [Pa], gamma_half [-];
#: on a golden-section path, the width [T] of the search interval that the point is evaluated in (the
#: search evaluates it only while that width is above its tolerance; inf for the first two points)
TABLE_COLUMNS = ("B", "mu_e", "tau_fmax", "gamma_half", "width")
#: rows of each golden-section path of a field table (enough to shrink a grid cell to 1e-12 of itself)
PATH_ROWS = 64
#: golden ratio minus one
INVPHI = 0.6180339887498949
#: a residual within this share of the target (at least of 1 Pa) is an exact match
ROOT_RTOL = 1e-9
#: Brent's machine epsilon and iteration cap
BRENT_EPS = 2.2e-16
BRENT_ITER = 100
#: the golden-section search's tolerance, a share of the field range (at a bound of it; elsewhere)
GOLDEN_BOUND_RTOL = 1e-3
GOLDEN_RTOL = 1e-4
#: a minimum of |g| within this share of the target is refined to the field tolerance (a kink of tau(B))
KINK_RTOL = 1e-3
#: a field table without rows: every evaluation computes its field-dependent parameters
NO_TABLE = np.empty((0, 5))


def work_size(n_grid: int) -> int:
    """Entries of the work buffer that :func:`solve_into` needs for a grid of ``n_grid`` fields."""
    return max(int(n_grid), 2) + PATH_ROWS


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def _g(state, gamma, target, B, p, ve):
    """Eq. (12): g(B) = tau_needed - f(gamma, B); ``ve`` is the (field-independent) Maxwell stress."""
    mu_e, tau_fmax, gamma_half = field_dependent(p, B)
    return target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _params(B, p, table, row):
    """Eqs. (8)-(10) at B: from ``table[row]`` when that row holds the field B, else computed.

    The solvers write ``target - ve - friction_elastic_stress(state, gamma, *_params(...))`` at each call
    site instead of calling a helper that does both: numba's inlining of a helper that itself inlines
    made each evaluation three times slower (measured: 58 against 18 ns)."""
    if 0 <= row < table.shape[0] and table[row, 0] == B:
        return table[row, 1], table[row, 2], table[row, 3]
    return field_dependent(p, B)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _table_row(table, row, B, p):
    mu_e, tau_fmax, gamma_half = field_dependent(p, B)
    table[row, 0] = B
    table[row, 1] = mu_e
    table[row, 2] = tau_fmax
    table[row, 3] = gamma_half


@njit(cache=True, nogil=True, error_model="numpy")
def field_table(B_lo, B_hi, tol, n_grid, p):
    """The field table of the solvers for a field range, tolerance [T], grid and material ``p``.

    Rows ``0 .. m-1``: the grid of :func:`robust_field` (``m = max(n_grid, 2)``; row 0 is ``B_lo`` and row
    ``m - 1`` is ``B_hi``, the ends that :func:`bisection_field` evaluates). Rows ``m .. m + PATH_ROWS - 1``:
    the golden-section points of :func:`robust_field` when the smallest ``|g|`` is at ``B_lo`` and the
    search keeps shrinking towards it; the next ``PATH_ROWS`` rows the same towards ``B_hi``. The points
    are computed by the same arithmetic as in the solver, so they are the same floats; unused rows are NaN.
    Column 4 of a path row is the width of the interval that the search evaluates that point in.
    """
    m = n_grid if n_grid >= 2 else 2
    h = (B_hi - B_lo) / (m - 1)
    table = np.full((m + 2 * PATH_ROWS, 5), np.nan)
    for i in range(m):
        _table_row(table, i, B_lo + i * h if i < m - 1 else B_hi, p)
    for side in range(2):
        base = m + side * PATH_ROWS
        min_i = 0 if side == 0 else m - 1
        lo = B_lo + max(min_i - 1, 0) * h
        hi = min(B_lo + (min_i + 1) * h, B_hi)
        x1 = hi - INVPHI * (hi - lo)
        x2 = lo + INVPHI * (hi - lo)
        _table_row(table, base, x1, p)
        _table_row(table, base + 1, x2, p)
        table[base, 4] = math.inf
        table[base + 1, 4] = math.inf
        j = 2
        while j < PATH_ROWS and hi - lo > tol:
            table[base + j, 4] = hi - lo
            if side == 0:
                hi, x2 = x2, x1
                x1 = hi - INVPHI * (hi - lo)
                _table_row(table, base + j, x1, p)
            else:
                lo, x1 = x1, x2
                x2 = lo + INVPHI * (hi - lo)
                _table_row(table, base + j, x2, p)
            j += 1
    return table


#: relative stress tolerance under which a minimum of |g| without a sign change counts as reached
REACH_RTOL = 1e-5


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _is_root(gv, target):
    """A residual at rounding level counts as an exact match (1e-9 of the target, at least 1e-9 Pa)."""
    return abs(gv) <= ROOT_RTOL * max(1.0, abs(target))


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def bisection_field(state, gamma, target, B_lo, B_hi, tol, p, ve, table, hi_row):
    """The paper's bisection, Eqs. (12)-(18).

    If ``g(B_lo) g(B_hi) > 0`` (Eq. 13) the bound whose stress is closest to the target is returned and
    the result is flagged saturated. Otherwise the bracket is halved until it is narrower than ``tol``
    [T]; of its two ends, the one with the smaller residual is returned (the paper returns B_upper; both
    lie within ``tol`` of the root). ``table`` is a field table whose rows 0 and ``hi_row`` may hold the
    two bounds.
    """
    if table.shape[0] > hi_row and table[0, 0] == B_lo and table[hi_row, 0] == B_hi:
        g_lo = target - ve - friction_elastic_stress(state, gamma, table[0, 1], table[0, 2], table[0, 3])
        g_hi = target - ve - friction_elastic_stress(state, gamma, table[hi_row, 1], table[hi_row, 2], table[hi_row, 3])
    else:
        mu_e, tau_fmax, gamma_half = field_dependent(p, B_lo)
        g_lo = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
        mu_e, tau_fmax, gamma_half = field_dependent(p, B_hi)
        g_hi = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
    n = 2
    if _is_root(g_lo, target):
        return B_lo, target - g_lo, False, n
    if _is_root(g_hi, target):
        return B_hi, target - g_hi, False, n
    if g_lo * g_hi > 0.0:
        if abs(g_lo) <= abs(g_hi):
            return B_lo, target - g_lo, True, n
        return B_hi, target - g_hi, True, n
    lo, hi = B_lo, B_hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        mu_e, tau_fmax, gamma_half = field_dependent(p, mid)
        g_mid = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
        n += 1
        if g_mid == 0.0:
            return mid, target, False, n
        if g_lo * g_mid < 0.0:
            hi, g_hi = mid, g_mid
        else:
            lo, g_lo = mid, g_mid
    if abs(g_lo) <= abs(g_hi):
        return lo, target - g_lo, False, n
    return hi, target - g_hi, False, n


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def _brent(state, gamma, target, a, b, fa, fb, tol, p, ve):
    """Brent's bracketed root finder (Brent 1973, 'zeroin') on g over [a, b] with fa*fb < 0.

    Written here because the root finders of SciPy cannot be called from compiled code.
    Returns ``(root, g(root), evaluations)``.
    """
    n = 0
    c, fc = a, fa
    d = e = b - a
    for _ in range(BRENT_ITER):
        if fb * fc > 0.0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol1 = 2.0 * BRENT_EPS * abs(b) + 0.5 * tol
        xm = 0.5 * (c - b)
        if abs(xm) <= tol1 or fb == 0.0:
            return b, fb, n
        if abs(e) >= tol1 and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                pp = 2.0 * xm * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                pp = s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if pp > 0.0:
                q = -q
            pp = abs(pp)
            if 2.0 * pp < min(3.0 * xm * q - abs(tol1 * q), abs(e * q)):
                e = d
                d = pp / q
            else:
                d = xm
                e = d
        else:
            d = xm
            e = d
        a, fa = b, fb
        if abs(d) > tol1:
            b += d
        else:
            b += tol1 if xm > 0 else -tol1
        mu_e, tau_fmax, gamma_half = field_dependent(p, b)
        fb = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
        n += 1
    return b, fb, n


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def robust_field(state, gamma, target, B_lo, B_hi, tol, n_grid, B_prev, p, ve, table, work):
    """Every sign change of g on a uniform grid of ``n_grid`` fields, then Brent on one bracket.

    Rule among several roots: the bracket nearest to ``B_prev`` (the previous field), for a smooth
    field command; ``B_prev < 0`` means no preference (the lowest field wins). If the grid shows no sign
    change, the grid point with the smallest ``|g|`` is refined by golden-section search over its
    neighbouring cells (to ``max(tol, 1e-4 (B_hi - B_lo))``, or 1e-3 when that point is a bound): a
    sign change met on the way (two roots inside one grid cell) is refined by Brent; otherwise the
    field of the closest stress is returned, flagged saturated unless that stress is within
    ``REACH_RTOL`` (1e-5) of the target (a minimum of ``|g|`` that touches zero at a kink of tau(B)).
    ``table`` is :func:`field_table` of the same range, tolerance and grid, or any table (its rows are used
    only where they hold the field being evaluated); ``work`` is a buffer of :func:`work_size` entries.

    Independent evaluations are done in one pass each (the grid; the golden-section points towards a
    bound, which are known beforehand from the table), so that the processor overlaps them; the search
    then reads the stored values. Only the order of the arithmetic changes, not its numbers. The count of
    evaluations includes those points of the path that the search did not reach.
    """
    m = n_grid if n_grid >= 2 else 2
    h = (B_hi - B_lo) / (m - 1)
    n_local = 0
    c = -2  # the local cell [c, c + 1] whose two grid values the scan reuses (none yet)
    ga = 0.0
    gb = 0.0
    if B_lo <= B_prev <= B_hi:
        # first the grid cell that holds the previous field: a sign change there is the bracket that the
        # whole scan would choose (distance 0, and no earlier cell at distance 0 unless B_prev sits on its
        # lower grid point). Same grid values, same bracket, same Brent: the same root, for 2 evaluations
        # instead of n_grid. Anything else (no sign change, an exact root at a grid point) takes the scan.
        c = min(int((B_prev - B_lo) / h), m - 2)
        a = B_lo + c * h
        if B_prev > a or c == 0:
            b = B_lo + (c + 1) * h if c + 1 < m - 1 else B_hi
            mu_e, tau_fmax, gamma_half = _params(a, p, table, c)
            ga = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
            mu_e, tau_fmax, gamma_half = _params(b, p, table, c + 1)
            gb = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
            n_local = 2
            if ga * gb < 0.0 and not _is_root(ga, target) and not _is_root(gb, target):
                root, groot, k = _brent(state, gamma, target, a, b, ga, gb, tol, p, ve)
                return root, target - groot, False, 2 + k
        else:
            c = -2
    # the grid's values first, in one pass (the local cell's two are the same fields, so the same numbers)
    for i in range(m):
        if i == c:
            work[i] = ga
        elif i == c + 1:
            work[i] = gb
        else:
            mu_e, tau_fmax, gamma_half = _params(B_lo + i * h if i < m - 1 else B_hi, p, table, i)
            work[i] = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
    n = m + n_local - (2 if c >= 0 else 0)
    best_dist = math.inf
    best_i = -1
    g_a = 0.0  # g at the two ends of the chosen bracket
    g_b = 0.0
    g_prev = 0.0
    min_abs = math.inf
    min_i = 0
    g_min = 0.0
    for i in range(m):
        B = B_lo + i * h if i < m - 1 else B_hi
        gi = work[i]
        if _is_root(gi, target):
            return B, target - gi, False, n
        if abs(gi) < min_abs:
            min_abs = abs(gi)
            min_i = i
            g_min = gi
        if i > 0 and g_prev * gi < 0.0:
            dist = bracket_distance(B - h, B, B_prev)
            if dist < best_dist:
                best_dist = dist
                best_i = i
                g_a = g_prev
                g_b = gi
        g_prev = gi
    if best_i >= 0:
        b = B_lo + best_i * h if best_i < m - 1 else B_hi
        a = B_lo + (best_i - 1) * h
        root, groot, k = _brent(state, gamma, target, a, b, g_a, g_b, tol, p, ve)
        return root, target - groot, False, n + k
    # no sign change on the grid: golden-section on |g| around the best grid point (a pair of roots
    # inside one cell shows up on the way); at a bound, a coarser search of the adjacent cell
    lo = B_lo + max(min_i - 1, 0) * h
    hi = min(B_lo + (min_i + 1) * h, B_hi)
    best_B = B_lo + min_i * h if min_i < m - 1 else B_hi
    best_abs = min_abs
    best_g = g_min  # g at best_B, kept so that it is not evaluated again at the end
    # a pair of roots inside one grid cell shows up as a sign change during this search: then Brent
    g_ref = g_min
    B_ref = best_B
    at_bound = min_i == 0 or min_i == m - 1
    gtol = max(tol, (GOLDEN_BOUND_RTOL if at_bound else GOLDEN_RTOL) * (B_hi - B_lo))
    # the rows of the field table that hold this search's points while it shrinks towards the bound; those
    # that it evaluates at its tolerance (unless it turns away from the bound) are evaluated first, in one pass
    row = -1
    if table.shape[0] >= m + 2 * PATH_ROWS:
        row = m if min_i == 0 else (m + PATH_ROWS if min_i == m - 1 else -1)
    n_spec = 0
    if row >= 0:
        n_spec = 2
        while n_spec < PATH_ROWS and table[row + n_spec, 4] > gtol:
            n_spec += 1
        for j in range(n_spec):
            work[m + j] = target - ve - friction_elastic_stress(state, gamma, table[row + j, 1], table[row + j, 2],
                                                                table[row + j, 3])
        n += n_spec
    x1 = hi - INVPHI * (hi - lo)
    x2 = lo + INVPHI * (hi - lo)
    if n_spec >= 2 and table[row, 0] == x1 and table[row + 1, 0] == x2:
        s1 = work[m]
        s2 = work[m + 1]
    else:
        mu_e, tau_fmax, gamma_half = _params(x1, p, table, row)
        s1 = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
        mu_e, tau_fmax, gamma_half = _params(x2, p, table, row + 1 if row >= 0 else -1)
        s2 = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
        n += 2
    j = 2
    while True:
        if s1 * g_ref < 0.0 or s2 * g_ref < 0.0:
            x, sx = (x1, s1) if s1 * g_ref < 0.0 else (x2, s2)
            a, b, fa, fb = (B_ref, x, g_ref, sx) if B_ref < x else (x, B_ref, sx, g_ref)
            root, groot, k = _brent(state, gamma, target, a, b, fa, fb, tol, p, ve)
            return root, target - groot, False, n + k
        if hi - lo <= gtol:
            # a minimum that nearly touches zero (a kink of tau(B)) is refined to the field tolerance
            if gtol > tol and min(abs(s1), abs(s2)) <= KINK_RTOL * max(1.0, abs(target)):
                gtol = tol
            else:
                break
        r = row + j if row >= 0 else -1
        towards_lo = abs(s1) <= abs(s2)
        if towards_lo:
            hi, x2, s2 = x2, x1, s1
            x1 = hi - INVPHI * (hi - lo)
            x_new = x1
        else:
            lo, x1, s1 = x1, x2, s2
            x2 = lo + INVPHI * (hi - lo)
            x_new = x2
        if j < n_spec and table[r, 0] == x_new:
            s_new = work[m + j]  # evaluated in the first pass
        else:
            mu_e, tau_fmax, gamma_half = _params(x_new, p, table, r)
            s_new = target - ve - friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half)
            n += 1
        if towards_lo:
            s1 = s_new
        else:
            s2 = s_new
        j += 1
    if abs(s1) < best_abs:
        best_abs = abs(s1)
        best_B = x1
        best_g = s1
    if abs(s2) < best_abs:
        best_abs = abs(s2)
        best_B = x2
        best_g = s2
    # a minimum of |g| that touches zero (a kink of tau(B), e.g. where the slip rule starts) counts as
    # reached when the stress is within REACH_RTOL of the target
    reached = abs(best_g) <= REACH_RTOL * max(1.0, abs(target))
    return best_B, target - best_g, not reached, n


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def solve_into(method, state, gamma, target, B_lo, B_hi, tol, n_grid, B_prev, p, decay, gain, table, work):
    """Dispatch: ``method`` 0 = bisection, 1 = robust. ``table``: :func:`field_table` of the same range,
    tolerance, grid and material (built once by a caller that solves many times), or :data:`NO_TABLE`;
    ``work``: a buffer of :func:`work_size` entries (overwritten)."""
    ve = maxwell_stress(state, gamma, decay, gain)
    if method == 0:
        return bisection_field(state, gamma, target, B_lo, B_hi, tol, p, ve, table, max(n_grid, 2) - 1)
    return robust_field(state, gamma, target, B_lo, B_hi, tol, n_grid, B_prev, p, ve, table, work)


@njit(cache=True, nogil=True, error_model="numpy")
def solve_batch(method, states, gammas, targets, B_lo, B_hi, tol, n_grid, B_prevs, dt, p, G, eta, exact,
                out_B, out_stress, out_sat, out_evals):
    """Independent inverse solves over the rows of ``states`` (states are not modified)."""
    decay, gain = maxwell_coefficients(G, eta, dt, exact)
    table = field_table(B_lo, B_hi, tol, n_grid, p)
    work = np.empty(max(n_grid, 2) + PATH_ROWS)
    for k in range(states.shape[0]):
        B, s, sat, n = solve_into(method, states[k], gammas[k], targets[k], B_lo, B_hi, tol, n_grid, B_prevs[k],
                                  p, decay, gain, table, work)
        out_B[k] = B
        out_stress[k] = s
        out_sat[k] = sat
        out_evals[k] = n


@njit(cache=True, nogil=True, error_model="numpy")
def closed_loop_path(method, gammas, targets, dts, B_lo, B_hi, tol, n_grid, p, G, eta, exact, state0):
    """Inverse model along a strain history whose state is driven by the fields it finds.

    ``dts[k]`` is the step that ends at ``gammas[k]``. Returns arrays (B, stress, saturated, evaluations).
    """
    n = gammas.shape[0]
    out_B = np.empty(n)
    out_s = np.empty(n)
    out_sat = np.zeros(n, dtype=np.bool_)
    out_n = np.empty(n, dtype=np.int64)
    cur = state0.copy()
    nxt = np.empty_like(state0)
    table = field_table(B_lo, B_hi, tol, n_grid, p)
    work = np.empty(max(n_grid, 2) + PATH_ROWS)
    B_prev = -1.0
    dt_c = -1.0
    decay = np.empty(G.shape[0])
    gain = np.empty(G.shape[0])
    for k in range(n):
        if dts[k] != dt_c:
            decay, gain = maxwell_coefficients(G, eta, dts[k], exact)
            dt_c = dts[k]
        B, s, sat, ev = solve_into(method, cur, gammas[k], targets[k], B_lo, B_hi, tol, n_grid, B_prev, p, decay,
                                   gain, table, work)
        s2, _ = step_coeffs_into(cur, gammas[k], B, p, decay, gain, nxt)
        out_B[k] = B
        out_s[k] = s2
        out_sat[k] = sat
        out_n[k] = ev
        B_prev = B
        cur, nxt = nxt, cur
    return out_B, out_s, out_sat, out_n


@njit(cache=True, nogil=True, error_model="numpy")
def count_sign_changes(state, gamma, target, B_lo, B_hi, n, p, decay, gain):
    """Sign changes of g on a dense grid of ``n`` fields, and the smallest ``|g|`` seen (for reachability)."""
    ve = maxwell_stress(state, gamma, decay, gain)
    count = 0
    g_prev = 0.0
    min_abs = math.inf
    for i in range(n):
        B = B_lo + (B_hi - B_lo) * i / (n - 1)
        gi = _g(state, gamma, target, B, p, ve)
        if abs(gi) < min_abs:
            min_abs = abs(gi)
        if i > 0 and g_prev * gi < 0.0:
            count += 1
        g_prev = gi
    return count, min_abs
