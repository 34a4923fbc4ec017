"""Tuning every strategy's constants, and Pareto fronts of comfort, road holding, travel and power.

Every strategy declares its free constants with bounds and units (:data:`TUNABLE`); the device design
may be searched too (:data:`DESIGN_VARIABLES`). A candidate is evaluated on a fixed set of road
realisations (common random numbers: realisation ``i`` is the road of ``msrubber montecarlo``'s
realisation ``i`` with the same seed), so that candidates are compared on the same roads and the
search is deterministic. Evaluations run through :func:`~msrubber.experiments.execution.run_tasks`:
local processes or a Dask cluster, and, with an output folder, resumable.

* :func:`tune` minimises the mean of one metric subject to constraints ("suspension travel no worse than
  passive-off") with scipy's differential evolution (bounded, derivative-free, seeded; the default
  constants are one member of the first population, so the result is never worse than them on the
  tuning roads).
* :func:`explore` draws each strategy's Pareto front with pymoo's NSGA-II.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import json
import math
import re
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

from .._io import atomic_write_text, ensure_dir
from ..control.laws import Tunable, uses_hinf_gain
from ..control.strategies import ALL_STRATEGIES
from ..exceptions import InputError
from ..limits import MAX_FIELD_T, MAX_REALIZATIONS, check_job, check_record
from ..materials import MSRubber, MSRubberParameters
from ..parameter_sets import DEFAULT_MAXWELL, get_parameter_set, wang2021
from ..roads import random_road, random_road_pair
from ..scenario import ControlSetup, build_simulation, check_constants, is_paper_car, strategy_setup, tunables
from ..schema import check, check_field_range, check_seat
from ..simulation.vehicle import track_width
from ..vehicle import MSRubberDevice
from ..vehicle.actuator import FieldActuator
from ..vehicle.device import WANG2021_DEVICE
from ..vehicle.model import load_vehicle, vehicle_job_value
from .execution import run_tasks, task_seed
from .statistics import mean_std_ci95

__all__ = ["Tunable", "TUNABLE", "DESIGN_VARIABLES", "tunables", "OBJECTIVES", "EvaluationSetup", "evaluate",
           "parse_constraint", "tune", "TuneResult", "minimise",
           "strategy_setup", "check_constants"]


#: the free constants of every strategy for the paper's field range [0, 0.83] T
TUNABLE = {s: tunables(s) for s in ALL_STRATEGIES}

#: device design variables of the paper's quarter car (the device of Eq. 30); field_max is the upper
#: bound of the field range, which a stronger electromagnet raises
DESIGN_VARIABLES = {
    "layers": Tunable("layers", "-", 2, 30, 10, "MS-rubber layers in 2 stacks (an even number)", integer=True),
    "layer_area": Tunable("layer_area", "m^2", 0.002, 0.05, 0.01, "sheared area of one layer"),
    "field_max": Tunable("field_max", "T", 0.2, 1.5, wang2021.FIELD_RANGE_T[1], "the largest field of the device"),
    "parallel_stiffness": Tunable("parallel_stiffness", "N/m", 0.0, 20000.0, 2100.0, "linear spring in parallel"),
}

#: metrics a tuning or a front can use (the ``rms`` names of ``simulate --json``, RMS values, and the
#: coil energy [J]); ``coil_energy`` is accepted for ``coil_energy_J``
OBJECTIVES = ("body_acceleration", "weighted_body_acceleration", "suspension_deflection", "tire_deflection",
              "dynamic_tire_load", "coil_energy_J", "vdv", "weighted_seat_acceleration", "pitch_acceleration",
              "roll_acceleration")


def _metric(name: str) -> str:
    name = name.strip()
    if name == "coil_energy":
        return "coil_energy_J"
    if name not in OBJECTIVES:
        close = difflib.get_close_matches(name, OBJECTIVES, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"unknown metric {name!r}{hint}; choose from {', '.join(OBJECTIVES)}")
    return name


# ------------------------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class EvaluationSetup:
    """The fixed part of every evaluation: vehicle, material, roads and control options.

    ``vehicle`` is ``"quarter"`` (the paper's car), ``"half"``, ``"full"`` or a vehicle file's mapping;
    ``params`` the material parameters (a mapping; default the paper's round 3). Roads: ``realizations``
    random roads of Gq(n0) = ``gq`` [m^3] at ``speed_kmh`` for ``duration`` [s] with step ``dt`` [s], the
    roads of ``msrubber montecarlo --seed seed``. ``gain``: the hinf/active gain when a candidate does not
    set the weights alpha, beta (default: a design for the default weights).
    """

    vehicle: object = "quarter"
    params: dict | None = None
    realizations: int = 20
    seed: int = 0
    speed_kmh: float = wang2021.RANDOM_ROAD["speed_kmh"]
    gq: float = wang2021.RANDOM_ROAD["gq"]
    duration: float = wang2021.RANDOM_ROAD["duration"]
    dt: float = wang2021.TIME_STEP
    tracks: str = "correlated"
    field_range_T: tuple = wang2021.FIELD_RANGE_T
    force_mode: str = "linear+u"
    inverse_method: str = "robust"
    actuator: dict = field(default_factory=dict)
    seat: tuple = (0.0, 0.0)
    design_seed: int = 0
    gain: object = None

    def __post_init__(self):
        # the shared values by the one schema (msrubber.schema), checked but kept as given (the job's hash)
        for name in ("realizations", "seed", "design_seed", "speed_kmh", "gq", "duration", "dt", "tracks",
                     "force_mode", "inverse_method"):
            check("seed" if name == "design_seed" else name, getattr(self, name), key=name)
        object.__setattr__(self, "seed", int(self.seed))
        check_record(self.duration, self.dt)
        check_field_range("field_range_T", self.field_range_T)
        check_seat("seat", self.seat)
        if not isinstance(self.actuator, dict):
            raise InputError(f"actuator = {self.actuator!r} must map tau_B, slew_rate, resistance, tesla_per_ampere "
                             "to numbers")
        for name, v in self.actuator.items():
            if name not in ("tau_B", "slew_rate", "resistance", "tesla_per_ampere"):
                raise InputError(f"actuator: unknown key {name!r}; expected tau_B, slew_rate, resistance, "
                                 "tesla_per_ampere")
            check(name, v, key=f"actuator.{name}")
        if self.params is None:
            object.__setattr__(self, "params", {k: v for k, v in get_parameter_set(DEFAULT_MAXWELL).to_dict().items()
                                                if k not in ("source", "calibration")})
        object.__setattr__(self, "vehicle", vehicle_job_value(self.vehicle))

    @property
    def quarter(self) -> bool:
        return is_paper_car(self.vehicle)

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["field_range_T"], d["seat"] = list(self.field_range_T), list(self.seat)
        if self.gain is None:
            del d["gain"]  # the job hash of a setup without a gain stays as it was
        else:
            d["gain"] = np.asarray(self.gain, dtype=float).tolist()
        return d


def _check_variables(strategy: str, design, setup: EvaluationSetup) -> tuple[Tunable, ...]:
    names = [d.strip() for d in design if d.strip()]
    unknown = [d for d in names if d not in DESIGN_VARIABLES]
    if unknown:
        raise InputError(f"unknown design variable {unknown[0]!r}; choose from {', '.join(DESIGN_VARIABLES)}")
    if names and not setup.quarter:
        raise InputError("device design variables need the paper's quarter car (a vehicle file gives its devices)")
    lo, hi = setup.field_range_T
    out = list(tunables(strategy, setup.field_range_T))
    for n in names:
        t = DESIGN_VARIABLES[n]
        if n == "field_max":
            t = replace(t, low=max(t.low, lo + 0.05), high=min(t.high, MAX_FIELD_T), default=hi)
        out.append(t)
    return tuple(out)


@functools.lru_cache(maxsize=4)
def _roads(setup_json: str) -> tuple:
    """The tuning roads (left, right) of a setup, generated once per process."""
    s = json.loads(setup_json)
    speed = s["speed_kmh"] / 3.6
    out = []
    model = None
    if not is_paper_car(s["vehicle"]):
        model = load_vehicle(s["vehicle"])
    for i in range(int(s["realizations"]) + int(s.get("extra", 0))):
        seed = task_seed(s["seed"], i)
        if model is not None and model.type == "full":
            out.append(random_road_pair(s["gq"], speed, s["duration"], s["dt"], seed, s["tracks"],
                                        track_width=track_width(model)))
        else:
            out.append((random_road(s["gq"], speed, duration=s["duration"], dt=s["dt"], seed=seed), None))
    return tuple(out)


def effective_values(values: dict, field_range_T) -> dict:
    """The constants a candidate actually runs with: with a ``field_max`` design variable, a field constant
    (``field_T``, ``field_on_T``) above it is clamped to it (the device cannot make more)."""
    if "field_max" not in values:
        return dict(values)
    hi = float(values["field_max"])
    return {k: (min(float(v), hi) if k in ("field_T", "field_on_T") else v) for k, v in values.items()}


def _simulation(setup: dict, strategy: str, values: dict):
    """The simulation of one candidate (``values``: tunables and design variables by name)."""
    lo, hi = setup["field_range_T"]
    hi = values.get("field_max", hi)
    values = effective_values(values, (lo, hi))
    device = WANG2021_DEVICE
    dkw = {k: values[k] for k in ("layers", "layer_area", "parallel_stiffness") if k in values}
    if dkw:
        if "layers" in dkw:
            dkw["layers"] = 2 * max(1, int(round(dkw["layers"] / 2)))  # two stacks
        device = MSRubberDevice(**{**{k: getattr(WANG2021_DEVICE, k) for k in ("layers", "stacks", "layer_thickness",
                                                                              "layer_area", "parallel_stiffness",
                                                                              "damping")}, **dkw})
    vehicle = setup["vehicle"]
    model = vehicle
    if not is_paper_car(vehicle):
        model = load_vehicle(vehicle)
    K = setup.get("gain")
    if uses_hinf_gain(strategy) and K is None and "alpha" not in values and "beta" not in values:
        values = {**values, "alpha": wang2021.HINF_ALPHA, "beta": wang2021.HINF_BETA}  # a design for the defaults
    base = ControlSetup(K=wang2021.HINF_K if K is None else K, field_range_T=(lo, hi), force_mode=setup["force_mode"],
                        inverse_method=setup["inverse_method"], actuator=FieldActuator(**setup.get("actuator", {})),
                        seat=tuple(setup["seat"]))
    cs = strategy_setup(strategy, values, base, vehicle, int(setup["design_seed"]), device if dkw else None)
    return build_simulation(strategy, None, material=MSRubber(MSRubberParameters.from_dict(setup["params"])),
                            vehicle=model, setup=cs, speed=setup["speed_kmh"] / 3.6, device=device)


def _evaluate_task(payload) -> dict:
    """Worker: one candidate on the setup's roads ``[first, last)``; ``{metric: [value per road]}``, or
    ``{"failed": reason}`` for a candidate that cannot be built or run (an LQR weight without a Riccati
    solution, a gain that does not stabilise, Newton that does not converge): a search treats it as
    infeasible instead of stopping. The reason is plain text, so that it crosses process boundaries."""
    try:
        return _evaluate_candidate(*payload)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - any failure of one candidate (slycot's errors do not pickle)
        return {"failed": f"{type(exc).__name__}: {exc}"}


def _evaluate_candidate(setup, strategy, values, first, last) -> dict:
    roads = _roads(json.dumps({**setup, "extra": max(0, last - setup["realizations"])}, sort_keys=True))
    sim = _simulation(setup, strategy, values)
    out: dict[str, list] = {}
    for left, right in roads[first:last]:
        m = sim.measure(left, right)
        for k, v in m.items():
            if k != "corners" and isinstance(v, (int, float)):
                out.setdefault(k, []).append(float(v))
    return out


def _key(strategy: str, values: dict, first: int, last: int) -> str:
    text = json.dumps([strategy, {k: repr(float(v)) for k, v in sorted(values.items())}, first, last])
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def evaluate(setup: EvaluationSetup, strategy: str, candidates: list[dict], *, workers: int | None = 1,
             scheduler: str | None = None, out_dir=None, progress: bool = False, roads: tuple[int, int] | None = None,
             desc: str = "evaluations") -> list[dict]:
    """Each candidate (a mapping of constants) on the setup's roads: ``[{metric: numpy array}]``.

    ``roads`` = ``(first, last)`` selects realisations (default all ``realizations``; realisations beyond
    them are fresh roads of the same seed, for validation). With ``out_dir`` finished candidates are kept
    and skipped on a new start.
    """
    first, last = roads or (0, int(setup.realizations))
    cfg = setup.to_dict()
    tasks, seen = [], {}
    for c in candidates:
        k = _key(strategy, c, first, last)
        if k not in seen:
            seen[k] = len(tasks)
            tasks.append((k, (cfg, strategy, dict(c), first, last)))
    res = run_tasks(_evaluate_task, tasks, out_dir=out_dir, config=cfg, workers=workers, scheduler=scheduler,
                    progress=progress, desc=desc, runs_per_task=last - first, warmup=None)
    out = []
    for c in candidates:
        r = res[_key(strategy, c, first, last)]
        out.append({"failed": r["failed"]} if "failed" in r else {m: np.asarray(v) for m, v in r.items()})
    return out


def _failed(r: dict, what: str) -> None:
    if "failed" in r:
        raise InputError(f"{what} fail: {r['failed']}")


def _stat(values: np.ndarray) -> dict:
    if values.size < 2:
        return {"mean": float(np.mean(values)), "ci95": None}
    mean, _, ci = mean_std_ci95(values)
    return {"mean": mean, "ci95": ci}


# ------------------------------------------------------------------------------------- tuning
_CONSTRAINT = re.compile(r"^\s*([A-Za-z_]+)\s*<=\s*(?:([0-9.eE+\-]+)\s*\*\s*)?([A-Za-z0-9_.+\-]+)\s*$")


def parse_constraint(text: str) -> tuple[str, float | None, str | None, float]:
    """``"METRIC<=VALUE"``, ``"METRIC<=STRATEGY"`` or ``"METRIC<=FACTOR*STRATEGY"``: ``(metric, value,
    strategy, factor)`` (the bound is ``value``, or ``factor`` times the strategy's mean at its defaults)."""
    m = _CONSTRAINT.match(text)
    if not m:
        raise InputError(f"constraint {text!r}: write METRIC<=VALUE, METRIC<=STRATEGY or METRIC<=FACTOR*STRATEGY, "
                         "e.g. suspension_deflection<=passive-off")
    metric, factor, rhs = _metric(m.group(1)), m.group(2), m.group(3)
    try:
        value = float(rhs)
    except ValueError:
        value = None
    if value is not None:
        if factor is not None or not math.isfinite(value):
            raise InputError(f"constraint {text!r}: the bound must be a finite number or [FACTOR*]STRATEGY")
        return metric, value, None, 1.0
    if rhs not in ALL_STRATEGIES:
        raise InputError(f"constraint {text!r}: {rhs!r} is neither a number nor a strategy ({', '.join(ALL_STRATEGIES)})")
    f = 1.0 if factor is None else float(factor)
    if not (math.isfinite(f) and f > 0):
        raise InputError(f"constraint {text!r}: the factor must be > 0")
    return metric, None, rhs, f


@dataclass
class TuneResult:
    """The tuned constants of one strategy; see :meth:`to_dict` (the ``tune --json`` object)."""

    strategy: str
    objective_metric: str
    parameters: dict
    objective: dict
    constraints: dict
    baseline: dict
    evaluations: int
    history: list
    variables: tuple
    setup: EvaluationSetup
    validation: dict | None = None
    compute_time_s: float = 0.0

    def to_dict(self) -> dict:
        out = {"strategy": self.strategy, "metric": self.objective_metric, "parameters": self.parameters,
               "objective": self.objective, "constraints": self.constraints, "baseline": self.baseline,
               "evaluations": self.evaluations, "realizations": int(self.setup.realizations), "seed": self.setup.seed,
               "variables": [v.to_dict() for v in self.variables], "compute_time_s": self.compute_time_s}
        if self.validation is not None:
            out["validation"] = self.validation
        return out

    def summary(self) -> str:
        o, b = self.objective, self.baseline["objective"]
        lines = [f"{self.strategy}: {self.objective_metric} {o['mean']:.5g} (default constants {b['mean']:.5g}; "
                 f"{100 * (o['mean'] / b['mean'] - 1):+.1f} %) after {self.evaluations} evaluations on "
                 f"{self.setup.realizations} roads",
                 "  " + ", ".join(f"{k} = {v:.5g}" for k, v in self.parameters.items())]
        for text, c in self.constraints.items():
            lines.append(f"  {text}: {c['mean']:.5g} <= {c['bound']:.5g}: {'yes' if c['satisfied'] else 'NO'}")
        if self.validation is not None:
            v = self.validation
            lines.append(f"  fresh roads ({v['realizations']}): tuned {v['objective']['mean']:.5g}, default "
                         f"{v['baseline']['mean']:.5g}")
        return "\n".join(lines)

    def write(self, out_dir) -> None:
        """tune.json and history.csv (every evaluated candidate with its objective and feasibility)."""
        d = ensure_dir(out_dir)
        atomic_write_text(d / "tune.json", json.dumps(self.to_dict(), indent=2) + "\n")
        names = [v.name for v in self.variables]
        lines = [",".join(["evaluation", *names, "objective_mean", "feasible"])]
        for i, h in enumerate(self.history):
            lines.append(",".join([str(i), *(repr(h["parameters"][n]) for n in names), repr(h["objective"]),
                                   str(h["feasible"]).lower()]))
        atomic_write_text(d / "history.csv", "\n".join(lines) + "\n")


class _BatchMap:
    """A map-like callable for differential evolution: it evaluates a whole population in one
    :func:`evaluate` call (processes, Dask, resumable), then returns the objective of each member."""

    def __init__(self, score):
        self.score = score

    def __call__(self, func, xs):
        xs = [np.asarray(x, dtype=float) for x in xs]
        self.score.prefetch(xs)
        return [func(x) for x in xs]


class _Score:
    """Penalised objective over the candidates' metrics (feasible candidates always score below
    infeasible ones)."""

    def __init__(self, setup, strategy, variables, metric, bounds, run, big):
        self.setup, self.strategy, self.variables, self.metric = setup, strategy, variables, metric
        self.bounds, self.run, self.big = bounds, run, big
        self.cache: dict[bytes, tuple] = {}
        self.history: list = []

    def values(self, x) -> dict:
        return {v.name: v.to_value(u) for v, u in zip(self.variables, x)}

    def prefetch(self, xs) -> None:
        todo = [x for x in xs if x.tobytes() not in self.cache]
        if not todo:
            return
        res = self.run([self.values(x) for x in todo])
        for x, r in zip(todo, res):
            if "failed" in r:  # worse than any infeasible candidate that runs
                self.cache[x.tobytes()] = (self.big * 1e3, r)
                self.history.append({"parameters": self.values(x), "objective": float("nan"), "feasible": False,
                                     "metrics": r})
                continue
            obj = float(np.mean(r[self.metric]))
            viol = sum(max(0.0, float(np.mean(r[m])) - b) / max(abs(b), 1e-300) for m, b in self.bounds)
            score = obj if viol == 0.0 else self.big * (1.0 + viol)
            self.cache[x.tobytes()] = (score, r)
            self.history.append({"parameters": self.values(x), "objective": obj, "feasible": viol == 0.0,
                                 "metrics": r})

    def __call__(self, x) -> float:
        x = np.asarray(x, dtype=float)
        self.prefetch([x])
        return self.cache[x.tobytes()][0]


def minimise(run, variables, metric: str, bounds=(), *, evaluations: int = 200, seed: int = 0,
             scale: float = 1.0):
    """The optimiser of :func:`tune`, on any batch evaluation ``run(list of {name: value}) -> list of
    {metric: values}``: minimise the mean of ``metric`` subject to ``mean(m) <= bound`` for each
    ``(m, bound)`` of ``bounds``, over ``variables`` (:class:`Tunable`).

    scipy's differential evolution with a budget of about ``evaluations`` candidates, seeded, with the
    variables' defaults in the first population; an infeasible candidate scores ``1e3 (scale + 1)`` times
    one plus its relative violation, above every feasible one. Returns ``(best, score)``: the best
    feasible evaluation ``{"parameters", "objective", "feasible"}`` (the least infeasible if none is) and
    the score object, whose ``history`` lists every evaluation in order and ``cache`` their metrics.
    """
    n = len(variables)
    score = _Score(None, None, variables, metric, list(bounds), run, 1e3 * (scale + 1.0))
    # a population of 5-15 per variable, at most half the budget, so that the budget covers the first
    # population and at least one generation: about `evaluations` candidates in all
    pop = min(max(5 * n, min(15 * n, int(evaluations) // 6)), int(evaluations) // 2)
    per_member = max(1, pop // n)  # scipy's popsize is per variable
    maxiter = max(1, int(evaluations) // (per_member * n) - 1)
    x0 = np.array([v.to_search(v.default) for v in variables])
    differential_evolution(score, [(v.lower(), v.upper()) for v in variables], popsize=per_member, maxiter=maxiter,
                           seed=seed, polish=False, init="latinhypercube", x0=x0, updating="deferred",
                           workers=_BatchMap(score), tol=1e-8, atol=0.0)
    feasible = [h for h in score.history if h["feasible"]]
    ran = [h for h in score.history if "failed" not in h["metrics"]]
    if not ran:
        raise InputError(f"every candidate failed; the first: {score.history[0]['metrics']['failed']}")
    best = min(feasible or ran, key=lambda h: h["objective"])
    return best, score


def tune(strategy: str, objective: str, constraints=(), *, setup: EvaluationSetup | None = None,
         evaluations: int = 200, validate: int = 0, workers: int | None = 1, scheduler: str | None = None,
         out_dir=None, progress: bool = False) -> TuneResult:
    """Minimise the mean of ``objective`` over the setup's roads by the strategy's constants.

    ``constraints``: strings for :func:`parse_constraint`. ``evaluations``: the budget of candidates
    (differential evolution, scipy; the default constants are in the first population).
    ``validate``: fresh roads (realisations after the tuning ones) on which the tuned and the default
    constants are compared too.

    Raises
    ------
    InputError
        For a strategy without free constants, an unknown metric, a malformed constraint, or a budget
        too small for the number of constants.
    """
    t0 = time.perf_counter()
    setup = setup or EvaluationSetup()
    metric = _metric(objective)
    variables = _check_variables(strategy, (), setup)
    if not variables:
        raise InputError(f"strategy {strategy!r} has no free constant to tune "
                         f"(tunable: {', '.join(s for s in ALL_STRATEGIES if TUNABLE.get(s))})")
    n = len(variables)
    if isinstance(evaluations, bool) or int(evaluations) != evaluations or evaluations < max(10, 5 * n):
        raise InputError(f"evaluations = {evaluations!r} must be an integer >= {max(10, 5 * n)} (5 per constant, "
                         "10 at least)")
    if isinstance(validate, bool) or int(validate) != validate or not 0 <= validate <= MAX_REALIZATIONS:
        raise InputError(f"validate = {validate!r} must be an integer >= 0")
    cons = [(text, *parse_constraint(text)) for text in constraints]
    R = int(setup.realizations)
    steps = check_record(setup.duration, setup.dt)
    check_job(int(evaluations) * R, steps, realizations=R)
    parts = None if out_dir is None else Path(out_dir) / "evaluations"

    def run(cands, roads=None, desc="tune"):
        return evaluate(setup, strategy, cands, workers=workers, scheduler=scheduler, out_dir=parts,
                        progress=progress, roads=roads, desc=desc)

    defaults = {v.name: v.default for v in variables}
    base = run([defaults], desc="baseline")[0]
    _failed(base, f"the default constants of {strategy}")
    bounds, cons_out = [], {}
    ref = {}
    for text, m, value, other, factor in cons:
        if other is not None and other not in ref:
            o_default = {t.name: t.default for t in tunables(other, setup.field_range_T)}
            ref[other] = evaluate(setup, other, [o_default], workers=workers, scheduler=scheduler, out_dir=parts)[0]
            _failed(ref[other], f"the default constants of {other} (the constraint's reference)")
        bound = value if other is None else factor * float(np.mean(ref[other][m]))
        bounds.append((m, bound))
        cons_out[text] = {"metric": m, "bound": bound, "reference": other, "factor": factor}
    best, score = minimise(run, variables, metric, bounds, evaluations=evaluations, seed=setup.seed,
                           scale=abs(float(np.mean(base[metric]))))
    r_best = best["metrics"]
    for (text, c), (m, bound) in zip(cons_out.items(), bounds):
        st = _stat(r_best[m])
        c.update({"mean": st["mean"], "ci95": st["ci95"], "satisfied": bool(st["mean"] <= bound)})
    validation = None
    if validate:
        fresh = run([best["parameters"], defaults], roads=(R, R + int(validate)), desc="validate")
        for r in fresh:
            _failed(r, f"{strategy} on the fresh roads")
        validation = {"realizations": int(validate), "objective": _stat(fresh[0][metric]),
                      "baseline": _stat(fresh[1][metric])}
    return TuneResult(strategy, metric, dict(best["parameters"]), _stat(r_best[metric]), cons_out,
                      {"parameters": defaults, "objective": _stat(base[metric])}, len(score.history), score.history,
                      variables, setup, validation, time.perf_counter() - t0)
