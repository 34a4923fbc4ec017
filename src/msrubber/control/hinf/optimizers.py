"""Nonsmooth minimisers: BFGS with a weak-Wolfe line search (Lewis & Overton 2013) and gradient sampling
(Burke, Lewis & Overton 2005). SciPy's optimisers assume a smooth objective, so these are written here."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize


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


def _min_norm_in_hull(G: np.ndarray) -> np.ndarray:
    """The shortest vector in the convex hull of the rows of ``G`` (a small QP on the simplex; SLSQP)."""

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
