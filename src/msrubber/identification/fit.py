"""Parameter identification from rheometer data (Wang et al. 2021, Sec. 2.2), with uncertainty.

The paper's three rounds, then a joint refinement:

1. fractional element + friction + elastic spring on the zero-field data;
2. N Maxwell elements + elastic spring on the zero-field data, tau_fmax0 and gamma_half0 fixed from
   round 1;
3. B_s, delta1, delta2, delta3 on all data, round 2 fixed;
4. (beyond the paper) all Maxwell-model parameters jointly on all data, from the round-3 result.

Objective: Eq. (4), ``sum |G*_mea - G*_sim|^2`` over the complex modulus rebuilt from ``|G*|`` and the
loss factor (``weighting="absolute"``); ``weighting="relative"`` divides each residual by ``|G*_mea|``.
The model is the frequency-domain dynamic modulus (Eq. 3), so a fit takes seconds.

Relative error (the paper quotes 2.769 % and 8.707 % without a definition); ours is
``100 * sqrt(sum |G*_mea - G*_sim|^2 / sum |G*_mea|^2)`` over the points of the round.

Uncertainty: at the joint optimum, ``cov = s^2 (J^T J)^-1`` in the internal (log/logit) coordinates,
``s^2 = SSR / (n - p)``; standard errors by the delta method, 95 % intervals from Student's t in the
internal coordinates, mapped back (so they stay in the physical range). Warnings flag a condition
number of the scaled J^T J above 1e8 or a correlation above 0.95 in magnitude.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from .._io import ensure_dir
from ..exceptions import ConvergenceError, DataError, InputError, MSRubberWarning, SolverError
from ..materials.model import MSRubber
from ..materials.parameters import MSRubberParameters
from .data import ModulusData

__all__ = ["FitResult", "RoundResult", "fit_msrubber_least_squares", "relative_error_percent", "IdentifiabilityWarning"]


#: an interval wider than this share of the value, or a correlation beyond this, is an identifiability warning
WIDE_CI = 0.25
STRONG_CORRELATION = 0.95


class IdentifiabilityWarning(MSRubberWarning):
    """Some parameters are poorly determined by the data (ill-conditioned or strongly correlated)."""


# ----------------------------------------------------------------------------------- transforms
# name -> (kind, lower, upper) in physical units; kind: "log" (positive), "logit" (0..1), "log1p" (> -1)
_BOUNDS = {
    "mu_e0": ("log", 1e0, 1e9), "G": ("log", 1e-1, 1e9), "eta": ("log", 1e-6, 1e3),
    "tau_fmax0": ("log", 1e-3, 1e8), "gamma_half0": ("log", 1e-6, 1e1), "B_s": ("log", 1e-3, 1e2),
    "delta": ("log1p", -0.999, 1e4), "a": ("logit", 1e-3, 0.999), "b": ("log", 1e-1, 1e9),
}


def _kind(name: str) -> str:
    if name.startswith("eta"):
        return "eta"
    if name.startswith("G"):
        return "G"
    if name.startswith("delta"):
        return "delta"
    return name


def _logistic(x):
    return 1.0 / (1.0 + math.exp(-x))


#: internal coordinate x of each kind: (x from value, value from x, d value / d x)
_TRANSFORMS = {
    "log": (math.log, math.exp, math.exp),
    "log1p": (math.log1p, math.expm1, math.exp),
    "logit": (lambda v: math.log(v / (1 - v)), _logistic, lambda x: _logistic(x) * (1 - _logistic(x))),
}


def _transform(name):
    return _TRANSFORMS[_BOUNDS[_kind(name)][0]]


def _to_x(name, v):
    return _transform(name)[0](v)


def _from_x(name, x):
    try:
        return _transform(name)[1](x)
    except OverflowError:  # only far outside the search box (an interval end of an unidentified parameter)
        return math.inf


def _dv_dx(name, x):
    return _transform(name)[2](x)


def _x_bounds(names):
    lo = [_to_x(n, _BOUNDS[_kind(n)][1]) for n in names]
    hi = [_to_x(n, _BOUNDS[_kind(n)][2]) for n in names]
    return np.array(lo), np.array(hi)


# ----------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class RoundResult:
    """One identification round: the free parameters it fitted, its relative error, and the 95 % intervals
    and correlations of its own free parameters (from its Jacobian, the others held fixed)."""

    name: str
    free: dict[str, float]
    relative_error_percent: float
    n_points: int
    cost: float
    starts: int
    ci95: dict = field(default_factory=dict)
    correlation: np.ndarray | None = None


@dataclass(frozen=True)
class FitResult:
    """Result of :func:`fit_msrubber_least_squares`.

    Attributes
    ----------
    parameters : MSRubberParameters
        The final (joint, or round-3 if ``joint=False``) Maxwell-model parameters.
    fractional : MSRubberParameters
        The round-1 fractional-model parameters (zero field).
    rounds : dict
        ``round1``, ``round2``, ``round3`` (and ``joint``) :class:`RoundResult`.
    standard_errors, ci95 : dict
        Per parameter of ``parameters``: standard error and (low, high) 95 % interval.
    correlation : numpy.ndarray
        Correlation matrix, in the order of ``names``.
    names : list of str
        Parameter names in the order of ``correlation``.
    condition_number : float
        Of the scaled J^T J at the final optimum.
    warnings : list of str
        Identifiability warnings.
    n_maxwell : int
        Number of Maxwell elements used.
    n_maxwell_scores : dict
        BIC of round 2 for each N tried (only with ``n_maxwell="auto"``).
    residuals : numpy.ndarray
        ``G*_mea - G*_sim`` [Pa] of the final model on all data.
    """

    parameters: MSRubberParameters
    fractional: MSRubberParameters
    rounds: dict[str, RoundResult]
    standard_errors: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    correlation: np.ndarray
    names: list[str]
    condition_number: float
    warnings: list[str]
    n_maxwell: int
    n_maxwell_scores: dict[int, float]
    residuals: np.ndarray
    data: ModulusData = field(repr=False)
    weighting: str = "absolute"
    compute_time_s: float = 0.0

    @property
    def relative_error_percent(self) -> dict[str, float]:
        return {k: r.relative_error_percent for k, r in self.rounds.items()}

    def to_dict(self) -> dict:
        """The ``--json`` object."""
        p = {k: v for k, v in self.parameters.to_dict().items() if k not in ("source", "calibration")}
        return {
            "parameters": p,
            "calibration": {k: list(v) for k, v in (self.parameters.calibration or {}).items()},
            "standard_errors": dict(self.standard_errors),
            # null for an unbounded end (a parameter that the data do not determine)
            "ci95": {k: [float(x) if math.isfinite(x) else None for x in v] for k, v in self.ci95.items()},
            "relative_error_percent": self.relative_error_percent,
            "fractional_round1": {k: v for k, v in self.fractional.to_dict().items()
                                  if k in ("mu_e0", "a", "b", "tau_fmax0", "gamma_half0")},
            "n_maxwell": self.n_maxwell,
            "n_maxwell_bic": {str(k): v for k, v in self.n_maxwell_scores.items()},
            "condition_number": self.condition_number,
            "warnings": list(self.warnings),
            "n_points": len(self.data),
            "weighting": self.weighting,
            "compute_time_s": self.compute_time_s,
        }

    def summary(self) -> str:
        """A few lines for the terminal: the relative error of each round, the number of Maxwell elements,
        the warnings."""
        lines = ["relative error: " + ", ".join(f"{k} {v:.3f} %" for k, v in self.relative_error_percent.items()),
                 f"{self.n_maxwell} Maxwell elements, {len(self.data)} points, condition number "
                 f"{self.condition_number:.3g}"]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def report_markdown(self) -> str:
        """A fit report: relative errors, parameters with intervals, residual summary."""
        lines = ["# Fit report", "", f"Data: `{self.data.source}` ({len(self.data)} points); objective Eq. (4), "
                 f"weighting `{self.weighting}`; {self.n_maxwell} Maxwell elements.", "",
                 "Relative error = 100 sqrt(sum |G*_mea - G*_sim|^2 / sum |G*_mea|^2) over the round's points.", "",
                 "| round | free parameters | points | relative error [%] |", "|---|---|---|---|"]
        for k, r in self.rounds.items():
            lines.append(f"| {k} | {', '.join(r.free)} | {r.n_points} | {r.relative_error_percent:.3f} |")
        lines += ["", "| parameter | value | standard error | 95 % interval |", "|---|---|---|---|"]
        for n in self.names:
            v = self.parameters.to_dict()[n]
            lo, hi = self.ci95[n]
            lines.append(f"| {n} | {v:.5g} | {self.standard_errors[n]:.3g} | [{lo:.5g}, {hi:.5g}] |")
        res = self.residuals
        rel = np.abs(res) / np.abs(self.data.complex_modulus)
        lines += ["", f"Residuals: RMS |G*_mea - G*_sim| = {np.sqrt(np.mean(np.abs(res) ** 2)):.4g} Pa; "
                  f"median relative {100 * np.median(rel):.3f} %, max relative {100 * np.max(rel):.3f} %.",
                  f"Condition number of the scaled J^T J: {self.condition_number:.3g}."]
        if self.n_maxwell_scores:
            lines += ["", "Number of Maxwell elements (BIC of round 2, lower is better): " +
                      ", ".join(f"N={k}: {v:.1f}" for k, v in self.n_maxwell_scores.items())]
        if self.warnings:
            lines += ["", "Warnings:"] + [f"- {w}" for w in self.warnings]
        return "\n".join(lines) + "\n"

    def plot(self, directory) -> list:
        """Figures in the manner of the paper's Figs. 2-5 into ``directory``; returns the paths."""
        from ..plotting import plot_modulus

        d = ensure_dir(directory)
        data = self.data
        strains = sorted(set(np.round(data.strain_amplitude, 12)))
        fields = sorted(set(np.round(data.field, 12)))
        freqs = sorted(set(data.frequency))
        paths = []
        p = d / "fit_all_fields.png"
        plot_modulus(MSRubber(self.parameters), strains, fields, freqs, p, data=data,
                     title="fit (lines) and data (dots), all fields (cf. Figs. 2-4)")
        paths.append(p)
        zero = [f for f in fields if f == 0.0]
        if zero:
            rnd2 = self.parameters.with_values(delta1=0.0, delta2=0.0, delta3=0.0)
            p = d / "fit_zero_field.png"
            plot_modulus(MSRubber(rnd2), strains, zero, freqs, p, data=data,
                         title="zero field: Maxwell model (lines) and data (dots) (cf. Fig. 5)")
            paths.append(p)
        return paths


def relative_error_percent(measured: np.ndarray, simulated: np.ndarray) -> float:
    """``100 sqrt(sum |G_mea - G_sim|^2 / sum |G_mea|^2)`` [%]."""
    return float(100.0 * np.sqrt(np.sum(np.abs(measured - simulated) ** 2) / np.sum(np.abs(measured) ** 2)))


# ----------------------------------------------------------------------------------- machinery
def _params_from(values: dict[str, float], n_maxwell: int) -> MSRubberParameters:
    return MSRubberParameters(
        mu_e0=values["mu_e0"], tau_fmax0=values["tau_fmax0"], gamma_half0=values["gamma_half0"],
        B_s=values["B_s"], delta1=values["delta1"], delta2=values["delta2"], delta3=values["delta3"],
        G=tuple(values[f"G{i}"] for i in range(1, n_maxwell + 1)),
        eta=tuple(values[f"eta{i}"] for i in range(1, n_maxwell + 1)),
        a=values.get("a"), b=values.get("b"),
    )


class _Problem:
    """Least squares over a subset of parameters (``free``), others fixed."""

    def __init__(self, data: ModulusData, mask, fixed: dict[str, float], free: list[str], n_maxwell: int,
                 viscoelastic: str, weighting: str):
        self.g0 = data.strain_amplitude[mask]
        self.B = data.field[mask]
        self.f = data.frequency[mask]
        self.G_mea = data.complex_modulus[mask]
        self.fixed = dict(fixed)
        self.free = list(free)
        self.n_maxwell = n_maxwell
        self.viscoelastic = viscoelastic
        self.w = 1.0 / np.abs(self.G_mea) if weighting == "relative" else np.ones(self.G_mea.size)
        self.max_nfev = 300

    def values(self, x) -> dict[str, float]:
        v = dict(self.fixed)
        for name, xi in zip(self.free, x):
            v[name] = _from_x(name, xi)
        return v

    def model(self, x):
        v = self.values(x)
        if self.viscoelastic == "fractional":
            p = MSRubberParameters(mu_e0=v["mu_e0"], tau_fmax0=v["tau_fmax0"], gamma_half0=v["gamma_half0"],
                                   B_s=v.get("B_s", 1.0), delta1=v.get("delta1", 0.0), delta2=v.get("delta2", 0.0),
                                   delta3=v.get("delta3", 0.0), a=v["a"], b=v["b"])
            return MSRubber(p, viscoelastic="fractional").dynamic_modulus(self.g0, self.B, self.f).complex_modulus
        return MSRubber(_params_from(v, self.n_maxwell)).dynamic_modulus(self.g0, self.B, self.f).complex_modulus

    def residuals(self, x):
        r = (self.G_mea - self.model(x)) * self.w
        return np.concatenate([r.real, r.imag])

    def solve(self, starts: list[np.ndarray]):
        lo, hi = _x_bounds(self.free)
        best = None
        for x0 in starts:
            x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
            try:
                res = least_squares(self.residuals, x0, bounds=(lo, hi), method="trf", x_scale=1.0,
                                    xtol=1e-10, ftol=1e-12, gtol=1e-10, max_nfev=self.max_nfev)
            except (ValueError, FloatingPointError):
                continue
            if np.all(np.isfinite(res.fun)) and (best is None or res.cost < best.cost):
                best = res
        if best is None:
            raise SolverError(f"least squares failed from every start (free parameters: {', '.join(self.free)})")
        return best


def _log_uniform(rng, lo, hi, size=None):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), size))


def fit_msrubber_least_squares(
    data: ModulusData,
    n_maxwell: int | Literal["auto"] = 3,
    *,
    starts: int = 8,
    seed: int = 0,
    weighting: Literal["absolute", "relative"] = "absolute",
    joint: bool = True,
    staging: Literal["refit", "paper"] = "refit",
    max_maxwell: int = 5,
    progress: Callable[[str], None] | None = None,
) -> FitResult:
    """Identify the MS-rubber model from ``|G*|`` and loss-factor data (three rounds + joint refinement).

    Parameters
    ----------
    data : ModulusData
        Measurements; rounds 1 and 2 need zero-field points, round 3 needs points with a field.
    n_maxwell : int or "auto"
        Number of Maxwell elements (the paper: 3); ``"auto"`` fits N = 1..``max_maxwell`` in round 2 and
        keeps the N with the lowest BIC.
    starts : int
        Starts per round: one heuristic start plus ``starts - 1`` seeded random ones.
    seed : int
        Seed of the random starts.
    weighting : {"absolute", "relative"}
        ``"absolute"``: Eq. (4) as printed; ``"relative"``: residuals divided by ``|G*_mea|``.
    joint : bool
        Run the joint refinement of all parameters (beyond the paper).
    staging : {"refit", "paper"}
        ``"paper"``: round 2 keeps the friction parameters of round 1, as the paper prescribes;
        ``"refit"`` (default): round 2 fits them again with the Maxwell elements. On Maxwell-type data the
        fractional element of round 1 turns the friction into a linear spring (tau_fmax0 and gamma_half0
        grow together), so that the paper's staging cannot recover the field parameters in round 3
        (docs/interpretations.md F5).

    Returns
    -------
    FitResult

    Raises
    ------
    DataError
        Too few points, or no zero-field points.
    SolverError
        If the optimiser fails from every start.
    ConvergenceError
        If the result has a non-finite value or standard error, or a parameter ran to a bound of the
        search (the data do not determine it).
    """
    t0 = time.perf_counter()
    if weighting not in ("absolute", "relative"):
        raise InputError(f"weighting = {weighting!r}; choose 'absolute' or 'relative'")
    if starts < 1:
        raise InputError(f"starts = {starts!r} must be >= 1")
    if staging not in ("refit", "paper"):
        raise InputError(f"staging = {staging!r}; choose 'refit' or 'paper'")
    st = _Stages(data, starts, np.random.default_rng(seed), weighting, staging, progress or (lambda msg: None))
    v1, fractional = st.round1()
    if n_maxwell != "auto" and int(n_maxwell) < 1:
        raise InputError(f"n_maxwell = {n_maxwell!r} must be >= 1 or 'auto'")
    v2, nmx, scores = st.round2_choice(n_maxwell, max_maxwell, v1)
    final = st.round3(v2, nmx)
    final, names, prob_final, x_final = st.joint(final, nmx, joint)
    _check_converged(final, names, st.rounds)
    calibration = {"strain_amplitude": [float(np.min(data.strain_amplitude)), float(np.max(data.strain_amplitude))],
                   "field_T": [float(np.min(data.field)), float(np.max(data.field))],
                   "frequency_Hz": [st.f_min, st.f_max]}
    params = _params_from(final, nmx).with_values(source=f"msrubber fit of {data.source} ({'joint' if joint else 'round 3'})",
                                                  calibration=calibration)
    se, ci, corr, cond, warn = _final_uncertainty(prob_final, x_final, names)
    residuals = data.complex_modulus - MSRubber(params).dynamic_modulus(data.strain_amplitude, data.field,
                                                                         data.frequency).complex_modulus
    return FitResult(params, fractional, st.rounds, se, ci, corr, names, cond, warn, nmx, scores, residuals, data,
                     weighting, time.perf_counter() - t0)


class _Stages:
    """The rounds of :func:`fit_msrubber_least_squares` on one data set: their shared scales, random starts
    (one generator, drawn in round order, so a seed gives one fit) and record of :class:`RoundResult`."""

    def __init__(self, data: ModulusData, starts: int, rng, weighting: str, staging: str, say):
        self.data, self.starts, self.rng, self.weighting, self.staging, self.say = \
            data, starts, rng, weighting, staging, say
        self.zero = data.field == 0.0
        if self.zero.sum() < 6:
            raise DataError(f"{data.source}: rounds 1-2 need at least 6 zero-field points, found {int(self.zero.sum())}")
        self.has_field = bool(np.any(~self.zero))
        self.M = float(np.median(data.magnitude[self.zero]))
        self.g_max = float(np.max(data.strain_amplitude))
        self.f_min, self.f_max = float(np.min(data.frequency)), float(np.max(data.frequency))
        self.B_max = float(np.max(data.field)) if self.has_field else 1.0
        self.rounds: dict[str, RoundResult] = {}
        # the paper fixes the friction of round 2 at round 1's values; "refit" frees it again in round 2 (round
        # 1's fractional element misrepresents Maxwell-type data and pushes the friction into a linear spring,
        # docs F5)
        self.friction = ["tau_fmax0", "gamma_half0"]

    def run_round(self, name, mask, fixed, free, nmx, viscoelastic, heuristic, sampler):
        prob = _Problem(self.data, mask, fixed, free, nmx, viscoelastic, self.weighting)
        xs = [np.array([_to_x(n, heuristic[n]) for n in free])]
        for _ in range(self.starts - 1):
            s = sampler()
            xs.append(np.array([_to_x(n, s[n]) for n in free]))
        res = prob.solve(xs)
        vals = prob.values(res.x)
        model = prob.model(res.x)
        _, ci_r, corr_r, _, _ = _uncertainty(prob, res.x, free)
        self.rounds[name] = RoundResult(name, {n: vals[n] for n in free}, relative_error_percent(prob.G_mea, model),
                                        int(mask.sum()), float(res.cost), len(xs), ci_r, corr_r)
        self.say(f"{name}: relative error {self.rounds[name].relative_error_percent:.3f} %")
        return vals, res, prob

    def round1(self):
        """Fractional element, friction and spring at zero field."""
        M, g_max, rng = self.M, self.g_max, self.rng
        free1 = ["mu_e0", "a", "b", "tau_fmax0", "gamma_half0"]
        heur1 = {"mu_e0": 0.4 * M, "a": 0.2, "b": 0.3 * M, "tau_fmax0": 0.02 * M * g_max, "gamma_half0": 0.02}
        samp1 = lambda: {"mu_e0": _log_uniform(rng, 0.05 * M, M), "a": rng.uniform(0.05, 0.6),  # noqa: E731
                         "b": _log_uniform(rng, 0.01 * M, M),
                         "tau_fmax0": _log_uniform(rng, 1e-3 * M * g_max, 0.5 * M * g_max),
                         "gamma_half0": _log_uniform(rng, 1e-3, 0.2)}
        v1, _, _ = self.run_round("round1", self.zero, {}, free1, 0, "fractional", heur1, samp1)
        fractional = MSRubberParameters(mu_e0=v1["mu_e0"], tau_fmax0=v1["tau_fmax0"], gamma_half0=v1["gamma_half0"],
                                        B_s=1.0, delta1=0.0, delta2=0.0, delta3=0.0, a=v1["a"], b=v1["b"],
                                        source="msrubber fit, round 1 (fractional, zero field)")
        return v1, fractional

    def round2(self, nmx, v1, record_as="round2"):
        """``nmx`` Maxwell elements and the spring at zero field (the friction fixed at round 1's with the
        paper's staging)."""
        M, g_max, rng, f_min, f_max = self.M, self.g_max, self.rng, self.f_min, self.f_max
        base_fixed = {"B_s": 1.0, "delta1": 0.0, "delta2": 0.0, "delta3": 0.0}
        if self.staging == "paper":
            base_fixed.update({k: v1[k] for k in self.friction})
        free = ["mu_e0"] + [f"G{i}" for i in range(1, nmx + 1)] + [f"eta{i}" for i in range(1, nmx + 1)]
        if self.staging == "refit":
            free += self.friction
        taus = np.geomspace(1.0 / (2 * np.pi * f_min), 1.0 / (2 * np.pi * f_max), nmx) if nmx > 1 else \
            np.array([1.0 / (2 * np.pi * math.sqrt(f_min * f_max))])
        heur = {"mu_e0": 0.6 * M, **{f"G{i + 1}": 0.3 * M for i in range(nmx)}, **{f"eta{i + 1}": taus[i] for i in range(nmx)},
                "tau_fmax0": 0.02 * M * g_max, "gamma_half0": 0.02}

        def samp():
            t = np.sort(_log_uniform(rng, 0.1 / (2 * np.pi * f_max), 10.0 / (2 * np.pi * f_min), nmx))[::-1]
            return {"mu_e0": _log_uniform(rng, 0.1 * M, M), **{f"G{i + 1}": _log_uniform(rng, 0.01 * M, M) for i in range(nmx)},
                    **{f"eta{i + 1}": t[i] for i in range(nmx)},
                    "tau_fmax0": _log_uniform(rng, 1e-3 * M * g_max, 0.5 * M * g_max),
                    "gamma_half0": _log_uniform(rng, 1e-3, 0.2)}

        return self.run_round(record_as, self.zero, base_fixed, free, nmx, "maxwell", heur, samp)

    def round2_choice(self, n_maxwell, max_maxwell: int, v1):
        """Round 2 with ``n_maxwell`` elements, or with the N of 1..``max_maxwell`` of the lowest BIC
        (``"auto"``): ``(values sorted by relaxation time, N, {N: BIC})``."""
        scores: dict[int, float] = {}
        if n_maxwell == "auto":
            n_obs = 2 * int(self.zero.sum())
            best_n = None
            for nmx in range(1, max_maxwell + 1):
                _, res, _ = self.round2(nmx, v1, record_as=f"round2_N{nmx}")
                ssr = 2.0 * res.cost
                k = 1 + 2 * nmx
                scores[nmx] = float(n_obs * math.log(max(ssr, 1e-300) / n_obs) + k * math.log(n_obs))
                self.rounds.pop(f"round2_N{nmx}")
                if best_n is None or scores[nmx] < scores[best_n]:
                    best_n = nmx
            nmx = int(best_n)
        else:
            nmx = int(n_maxwell)
        v2, _, _ = self.round2(nmx, v1)
        return _sorted_maxwell(v2, nmx), nmx, scores

    def round3(self, v2, nmx):
        """The magnetic parameters on all the data, round 2 fixed (nothing without field data)."""
        if not self.has_field:
            return v2
        B_max, rng, friction = self.B_max, self.rng, self.friction
        free3 = ["B_s", "delta1", "delta2", "delta3"] + (friction if self.staging == "refit" else [])
        fixed3 = {k: v for k, v in v2.items() if k not in free3}
        heur3 = {"B_s": 0.5 * B_max, "delta1": 5.0, "delta2": 0.5, "delta3": 1.0, **{k: v2[k] for k in friction}}
        samp3 = lambda: {"B_s": _log_uniform(rng, 0.05 * B_max, 3 * B_max), "delta1": _log_uniform(rng, 0.01, 50),  # noqa: E731
                         "delta2": _log_uniform(rng, 0.01, 10), "delta3": _log_uniform(rng, 0.01, 10),
                         **{k: v2[k] * _log_uniform(rng, 0.3, 3.0) for k in friction}}
        v3, _, _ = self.run_round("round3", np.ones(len(self.data), bool), fixed3, free3, nmx, "maxwell", heur3, samp3)
        return v3

    def joint(self, final, nmx, joint: bool):
        """The joint refinement of every parameter from round 3's result (beyond the paper; kept only if it
        lowers the cost), and the final problem: ``(values, names, problem, x)``."""
        data = self.data
        names = ["mu_e0"] + [f"G{i}" for i in range(1, nmx + 1)] + [f"eta{i}" for i in range(1, nmx + 1)] + \
            ["tau_fmax0", "gamma_half0"] + (["B_s", "delta1", "delta2", "delta3"] if self.has_field else [])
        all_mask = np.ones(len(data), bool)
        prob_final = _Problem(data, all_mask, {k: v for k, v in final.items() if k not in names}, names, nmx, "maxwell",
                              self.weighting)
        x_final = np.array([_to_x(n, final[n]) for n in names])
        if joint:
            res = prob_final.solve([x_final])
            if res.cost <= 0.5 * np.sum(prob_final.residuals(x_final) ** 2):
                x_final = res.x
            final = _sorted_maxwell(prob_final.values(x_final), nmx)
            x_final = np.array([_to_x(n, final[n]) for n in names])
            model = prob_final.model(x_final)
            self.rounds["joint"] = RoundResult("joint", {n: final[n] for n in names},
                                               relative_error_percent(prob_final.G_mea, model), len(data),
                                               float(0.5 * np.sum(prob_final.residuals(x_final) ** 2)), 1)
            self.say(f"joint: relative error {self.rounds['joint'].relative_error_percent:.3f} %")
        return final, names, prob_final, x_final


def _final_uncertainty(prob_final, x_final, names):
    """The standard errors, intervals and correlations at the final optimum; a non-finite standard error is
    refused, and an unbounded interval warned of (:class:`IdentifiabilityWarning`)."""
    se, ci, corr, cond, warn = _uncertainty(prob_final, x_final, names)
    bad = [n for n in names if not math.isfinite(se[n])]
    if bad:
        raise ConvergenceError(f"the fit did not converge: the standard error of {', '.join(bad)} is not finite")
    for n in names:
        if not all(math.isfinite(v) for v in ci[n]):
            msg = f"the 95 % interval of {n} is unbounded: the data do not determine it"
            warn.append(msg)
    for w in warn:
        warnings.warn(w, IdentifiabilityWarning, stacklevel=3)
    return se, ci, corr, cond, warn


def _check_converged(values: dict[str, float], names: list[str], rounds: dict) -> None:
    """Refuse a result with a non-finite value, or a parameter that ran to a bound of the search box (the
    data do not determine it; often a sign of data in the wrong unit)."""
    for r in rounds.values():
        if not math.isfinite(r.relative_error_percent):
            raise ConvergenceError(f"the fit did not converge: {r.name} has a non-finite relative error")
    for n in names:
        v = values[n]
        if not math.isfinite(v):
            raise ConvergenceError(f"the fit did not converge: {n} = {v!r}")
        _, lo, hi = _BOUNDS[_kind(n)]
        x, xlo, xhi = _to_x(n, v), _to_x(n, lo), _to_x(n, hi)
        if min(x - xlo, xhi - x) <= 1e-6 * max(1.0, xhi - xlo):
            raise ConvergenceError(f"the fit did not converge: {n} = {v:.6g} ran to the bound {lo if x - xlo < xhi - x else hi:g} "
                                   "of the search; the data do not determine it (are the units SI: Pa, T, Hz?)")


def _sorted_maxwell(v: dict[str, float], nmx: int) -> dict[str, float]:
    """Order the Maxwell elements by decreasing relaxation time (the paper's order)."""
    pairs = sorted(((v[f"eta{i}"], v[f"G{i}"]) for i in range(1, nmx + 1)), reverse=True)
    out = dict(v)
    for i, (e, g) in enumerate(pairs, start=1):
        out[f"eta{i}"], out[f"G{i}"] = e, g
    return out


def _uncertainty(prob, x: np.ndarray, names: list[str], from_x=_from_x, dv_dx=_dv_dx, jacobian=None):
    """Standard errors, 95 % intervals, correlation and conditioning from the Jacobian at ``x``.

    ``prob`` has ``residuals(x)``; ``from_x(name, x)`` and ``dv_dx(name, x)`` map an internal coordinate
    to its value; ``jacobian`` (optional) is the Jacobian at ``x`` if the caller has it. Returns
    ``(se, ci, corr, cond, warnings)``.
    """
    r0 = prob.residuals(x)
    n, p = r0.size, x.size
    if jacobian is not None:
        J = np.asarray(jacobian)
    else:
        J = np.empty((n, p))
        for j in range(p):
            h = 1e-6 * max(1.0, abs(x[j]))
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            J[:, j] = (prob.residuals(xp) - prob.residuals(xm)) / (2 * h)
    dof = max(n - p, 1)
    s2 = float(np.sum(r0**2) / dof)
    JTJ = J.T @ J
    d = np.sqrt(np.maximum(np.diag(JTJ), 1e-300))
    scaled = JTJ / np.outer(d, d)
    sv = np.linalg.svd(scaled, compute_uv=False)
    cond = float(sv[0] / max(sv[-1], 1e-300))
    cov_scaled = np.linalg.pinv(scaled, rcond=1e-15)
    cov = s2 * cov_scaled / np.outer(d, d)
    sd_x = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = cov / np.outer(np.maximum(sd_x, 1e-300), np.maximum(sd_x, 1e-300))
    t = float(stats.t.ppf(0.975, dof))
    se, ci = {}, {}
    for j, name in enumerate(names):
        se[name] = float(abs(dv_dx(name, x[j])) * sd_x[j])
        lo, hi = from_x(name, x[j] - t * sd_x[j]), from_x(name, x[j] + t * sd_x[j])
        ci[name] = (float(min(lo, hi)), float(max(lo, hi)))
    warn = []
    if cond > 1e8:
        warn.append(f"poorly identifiable: condition number of the scaled J^T J is {cond:.3g} (> 1e8)")
    for j, name in enumerate(names):
        v = from_x(name, x[j])
        lo, hi = ci[name]
        if math.isfinite(lo) and math.isfinite(hi) and max(hi - v, v - lo) > WIDE_CI * abs(v):
            warn.append(f"poorly identifiable: the 95 % interval of {name} [{lo:.4g}, {hi:.4g}] is wider than "
                        f"+-{100 * WIDE_CI:.0f} % of its value {v:.4g}")
    iu = np.triu_indices(p, 1)
    for i, j in zip(*iu):
        if abs(corr[i, j]) > STRONG_CORRELATION:
            warn.append(f"strong correlation {corr[i, j]:+.3f} between {names[i]} and {names[j]}")
    return se, ci, corr, cond, warn
