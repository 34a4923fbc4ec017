"""Monte Carlo over random-road realisations, and parameter sweeps, with paired statistics.

Every strategy runs on the same road realisations, so comparisons are paired. A task is one road
realisation (all strategies on it); its road seed comes from the job seed and the realisation index
(:func:`~msrubber.experiments.execution.task_seed`), and a sweep uses the same roads at every grid
point (common random numbers), so that differences along the grid are not masked by road noise.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .._io import atomic_write_text, ensure_dir
from ..control.laws import resolve_device_strategies
from ..control.strategies import ALL_STRATEGIES, PAPER_STRATEGIES
from ..exceptions import InputError, LimitError
from ..limits import MAX_SWEEP_POINTS, check_job, check_record
from ..materials.model import MSRubber
from ..materials.parameters import MSRubberParameters
from ..parameter_sets import DEFAULT_MAXWELL, get_parameter_set, wang2021
from ..roads import random_road, random_road_pair
from ..scenario import (ControlSetup, build_simulation, check_constants, design_gain, is_paper_car, lqr_gain_for,
                        strategy_setup)
from ..schema import check, check_field_range, check_seat
from ..simulation import METRICS
from ..simulation.vehicle import track_width
from ..vehicle import MSRubberDevice
from ..vehicle.actuator import FieldActuator
from ..vehicle.model import VehicleModel, load_vehicle, vehicle_job_value
from .execution import run_tasks, task_seed
from .statistics import mean_std_ci95

__all__ = ["MonteCarloConfig", "MonteCarloResult", "run_montecarlo", "summarize", "SWEEP_PARAMETERS", "parse_sweep",
           "run_sweep", "SweepResult"]


#: the fields of :class:`MonteCarloConfig` that :data:`msrubber.schema.FIELDS` rules
SHARED_FIELDS = ("realizations", "seed", "speed_kmh", "gq", "duration", "dt", "B_lower", "B_upper", "force_mode",
                 "inverse_method", "tracks", "tau_B", "slew_rate", "resistance", "tesla_per_ampere")


@dataclass(frozen=True)
class MonteCarloConfig:
    """Arguments of a Monte Carlo job (everything that changes the numbers).

    Attributes are SI except ``speed_kmh`` [km/h]. ``K`` is the hinf/active gain on (tire deflection,
    body velocity); ``params`` the material parameters as a JSON mapping.

    ``vehicle`` is ``"quarter"`` (the paper's car, whose device is ``layers`` and ``parallel_stiffness``),
    ``"half"``, ``"full"``, a vehicle file's path or its mapping (a path is read once, so that the job's
    hash covers the file's content). For a vehicle, ``K`` is two gains used at every corner or a full
    (devices x 2 devices) gain; ``tracks`` chooses the full car's right-hand track
    (:func:`~msrubber.roads.random_road_pair`) and ``seat`` the seat point (x, y) [m].

    ``constants`` maps a strategy to its tuned constants (:func:`msrubber.experiments.tuning.tunables`,
    e.g. ``{"skyhook-continuous": {"c_sky": 650.0}}``; the others keep their defaults).
    ``device_strategies`` (half and full car) fixes the strategy of named devices, e.g.
    ``{"rear": "passive-off"}``, while the others run each strategy of the job.
    ``B_lower`` is the device's lowest field [T] (passive-off's), ``measure`` the quarter car's
    measured outputs of ``K``, ``resistance`` [ohm] and ``tesla_per_ampere`` [T/A] the coil model. Fields
    at their defaults are left out of :meth:`to_dict` (and of the job's hash), so that a job folder of an
    earlier version resumes.
    """

    strategies: tuple = PAPER_STRATEGIES
    realizations: int = 200
    speed_kmh: float = 60.0
    gq: float = wang2021.RANDOM_ROAD["gq"]
    duration: float = 5.0
    dt: float = 1e-3
    seed: int = 0
    K: tuple = wang2021.HINF_K
    force_mode: str = "linear+u"
    inverse_method: str = "robust"
    B_upper: float = wang2021.FIELD_RANGE_T[1]
    layers: int = 10
    parallel_stiffness: float = 2100.0
    tau_B: float = 0.0
    slew_rate: float = 0.0
    lqr_K: tuple | None = None
    vehicle: object = "quarter"
    tracks: str = "correlated"
    seat: tuple = (0.0, 0.0)
    params: dict = field(default_factory=lambda: {k: v for k, v in get_parameter_set(DEFAULT_MAXWELL).to_dict().items()
                                                  if k not in ("source", "calibration")})
    B_lower: float = wang2021.FIELD_RANGE_T[0]
    measure: tuple = wang2021.HINF_MEASURE
    resistance: float = 4.0
    tesla_per_ampere: float = 0.25
    constants: dict = field(default_factory=dict)
    device_strategies: dict = field(default_factory=dict)

    def __post_init__(self):
        # the shared values by the one schema (msrubber.schema), checked but kept as given (the job's hash
        # is of the given values); a confidence interval needs two roads
        for name in SHARED_FIELDS:
            check(name, getattr(self, name), **({"low": 2} if name == "realizations" else {}))
        object.__setattr__(self, "seed", int(self.seed))
        check_field_range("field range [B_lower, B_upper]", (self.B_lower, self.B_upper))
        if not self.strategies:
            raise InputError(f"no strategy given; choose from {', '.join(ALL_STRATEGIES)}")
        for s in self.strategies:
            if s not in ALL_STRATEGIES:
                raise InputError(f"unknown strategy {s!r}; choose from {', '.join(ALL_STRATEGIES)}")
        dup = sorted({s for s in self.strategies if list(self.strategies).count(s) > 1})
        if dup:
            raise InputError(f"strategy {dup[0]!r} is named twice")
        model = self._vehicle_model()
        if "lqr" in self.strategies and self.lqr_K is None:
            K = lqr_gain_for("quarter" if model is None else model)
            object.__setattr__(self, "lqr_K", tuple(K) if K.ndim == 1 else tuple(map(tuple, K)))
        object.__setattr__(self, "measure", tuple(self.measure))
        FieldActuator(tau_B=self.tau_B, slew_rate=self.slew_rate, resistance=self.resistance,
                      tesla_per_ampere=self.tesla_per_ampere)  # validates
        if self.device_strategies:
            if model is None:
                raise InputError("device_strategies need a half or full car (the quarter car has one device)")
            for s in self.strategies:  # names and mixtures (active, lqr act on the whole car) are checked now
                resolve_device_strategies(model.device_names, s, self.device_strategies, model.type)

        object.__setattr__(self, "constants", check_constants(self.constants, self.strategies,
                                                              (self.B_lower, self.B_upper)))
        steps = check_record(self.duration, self.dt)
        check_job(int(self.realizations) * len(self.strategies), steps, realizations=int(self.realizations))
        MSRubberDevice(layers=int(self.layers), parallel_stiffness=self.parallel_stiffness)  # validates
        MSRubberParameters.from_dict(self.params)
        try:
            K = np.asarray(self.K, dtype=float)
        except (TypeError, ValueError):
            K = np.array([np.nan])
        m = 1 if model is None else model.n_devices
        if model is not None and self.measure != wang2021.HINF_MEASURE:
            raise InputError(f"measure = {self.measure!r}: a vehicle's gain is on (tire-deflection, body-velocity)")
        if model is None and K.size == len(self.measure) != 2 and np.all(np.isfinite(K)):
            return
        if model is not None and m > 1 and K.size == 2 * m * m:  # a designed gain, flattened
            K = K.reshape(m, 2 * m)
            object.__setattr__(self, "K", tuple(map(tuple, K.tolist())))
        if not (K.size == 2 or K.shape == (m, 2 * m)) or not np.all(np.isfinite(K)):
            raise InputError(f"K = {self.K!r}: give two finite gains (tire deflection, body velocity)"
                             + ("" if model is None else f" or a {m} x {2 * m} gain for the {model.type} car"))

    def _vehicle_model(self):
        """Validate the vehicle fields; the lowered vehicle, or None for the paper's quarter car."""
        object.__setattr__(self, "seat", check_seat("seat", self.seat))
        if is_paper_car(self.vehicle):
            return None
        if isinstance(self.vehicle, VehicleModel):
            raise InputError("vehicle: pass a name, a vehicle file's path or its mapping (a job is stored as JSON)")
        if not isinstance(self.vehicle, (str, dict)):
            raise InputError(f"vehicle = {self.vehicle!r}: expected quarter, half, full, a file or a mapping")
        object.__setattr__(self, "vehicle", vehicle_job_value(self.vehicle))
        model = load_vehicle(self.vehicle)
        if (int(self.layers), float(self.parallel_stiffness)) != (10, 2100.0):
            raise InputError("layers and parallel_stiffness set the paper's quarter-car device; a vehicle's "
                             "devices are given in its file (the 'device' of each corner)")
        return model

    @property
    def vehicle_name(self) -> str:
        """``quarter``, ``half``, ``full``, or the vehicle file's ``name`` (else its type)."""
        if isinstance(self.vehicle, str):
            return self.vehicle
        return str(self.vehicle.get("name") or self.vehicle.get("type"))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["strategies"] = list(self.strategies)
        K = np.asarray(self.K, dtype=float)
        d["K"] = K.ravel().tolist() if K.size == 2 else K.tolist()
        d["lqr_K"] = None if self.lqr_K is None else np.asarray(self.lqr_K, dtype=float).tolist()
        if is_paper_car(self.vehicle):
            for k in ("vehicle", "tracks", "seat"):  # the paper's car: the job (and its hash) as before vehicles
                del d[k]
        else:
            d["seat"] = list(self.seat)
        defaults = {"B_lower": wang2021.FIELD_RANGE_T[0], "measure": wang2021.HINF_MEASURE, "resistance": 4.0,
                    "tesla_per_ampere": 0.25, "constants": {}, "device_strategies": {}}
        for k, v in defaults.items():
            if getattr(self, k) == v:
                del d[k]
        if "measure" in d:
            d["measure"] = list(self.measure)
        return d


@functools.lru_cache(maxsize=16)
def _prepared(cfg_json: str) -> tuple:
    """The simulations of a job, one per strategy, built once per process (the road changes per task)."""
    cfg = json.loads(cfg_json)
    material = MSRubber(MSRubberParameters.from_dict(cfg["params"]))
    device = MSRubberDevice(layers=int(cfg["layers"]), parallel_stiffness=cfg["parallel_stiffness"])
    actuator = FieldActuator(tau_B=cfg.get("tau_B", 0.0), slew_rate=cfg.get("slew_rate", 0.0),
                             resistance=cfg.get("resistance", 4.0), tesla_per_ampere=cfg.get("tesla_per_ampere", 0.25))
    vehicle = "quarter"
    if "vehicle" in cfg:
        vehicle = load_vehicle(cfg["vehicle"])
    setup = ControlSetup(K=cfg["K"], lqr_K=cfg.get("lqr_K"), field_range_T=(cfg.get("B_lower", 0.0), cfg["B_upper"]),
                         force_mode=cfg["force_mode"], inverse_method=cfg["inverse_method"],
                         measure=tuple(cfg.get("measure", wang2021.HINF_MEASURE)), actuator=actuator,
                         seat=tuple(cfg.get("seat", (0.0, 0.0))),
                         device_strategies=dict(cfg["device_strategies"]) if cfg.get("device_strategies") else None)
    constants = cfg.get("constants", {})
    spec = cfg.get("vehicle", "quarter")

    def setup_of(s):
        return strategy_setup(s, constants[s], setup, spec) if constants.get(s) else setup

    return tuple((s, build_simulation(s, None, material=material, vehicle=vehicle, setup=setup_of(s),
                                      speed=cfg["speed_kmh"] / 3.6, device=device)) for s in cfg["strategies"])


def _simulate_realisation(cfg: dict, key: tuple, timings: dict | None = None) -> dict:
    """Worker: one road realisation, every strategy; returns metrics per strategy.

    ``timings`` (for the benchmark) accumulates the wall time of each strategy's compiled call [s].
    """
    seed = task_seed(cfg["seed"], *key)
    sims = _prepared(json.dumps(cfg, sort_keys=True))
    speed = cfg["speed_kmh"] / 3.6
    roads = (random_road(cfg["gq"], speed, duration=cfg["duration"], dt=cfg["dt"], seed=seed),)
    if "vehicle" in cfg and sims[0][1].model.type == "full":
        roads = random_road_pair(cfg["gq"], speed, cfg["duration"], cfg["dt"], seed, cfg["tracks"],
                                 track_width=track_width(sims[0][1].model))
    out = {}
    for s, sim in sims:
        t0 = time.perf_counter()
        out[s] = sim.measure(*roads)
        if timings is not None:
            timings[s] = timings.get(s, 0.0) + time.perf_counter() - t0
    return {"key": list(key), "seed": seed, "metrics": out}


def _mc_task(payload):
    cfg, key = payload
    return _simulate_realisation(cfg, key)


def _warmup():
    cfg = MonteCarloConfig(realizations=2, duration=0.05).to_dict()
    _simulate_realisation(cfg, (0,))


# ----------------------------------------------------------------------------------- statistics
def summarize(per_realisation: list[dict], strategies) -> tuple[dict, dict]:
    """Per strategy and metric: mean, std, ci95; per pair: the paired difference with its interval."""
    metrics = sorted(per_realisation[0]["metrics"][strategies[0]])
    arr = {s: {m: np.array([r["metrics"][s][m] for r in per_realisation]) for m in metrics} for s in strategies}
    summary = {s: {m: dict(zip(("mean", "std", "ci95"), mean_std_ci95(arr[s][m]))) for m in metrics} for s in strategies}
    paired = {}
    for a, b in itertools.combinations(strategies, 2):
        paired[f"{a} - {b}"] = {}
        for m in metrics:
            mean, std, ci = mean_std_ci95(arr[a][m] - arr[b][m])
            significant = bool(ci[0] > 0 or ci[1] < 0)
            lower = a if mean < 0 else b
            paired[f"{a} - {b}"][m] = {"mean": mean, "std": std, "ci95": ci, "significant": significant,
                                        "lower": lower if significant else None}
    return summary, paired


@dataclass
class MonteCarloResult:
    """Per-realisation metrics, summary statistics and paired comparisons."""

    config: MonteCarloConfig
    per_realisation: list
    summary: dict
    paired: dict
    compute_time_s: float

    def to_dict(self) -> dict:
        """The ``--json`` object."""
        return {"strategies": {s: {m: v for m, v in d.items()} for s, d in self.summary.items()},
                "paired_differences": self.paired, "realizations": len(self.per_realisation),
                "compute_time_s": self.compute_time_s, "seed": self.config.seed, "vehicle": self.config.vehicle_name}

    def summary_text(self) -> str:
        """A few lines for the terminal (``msrubber montecarlo``); ``summary`` is the statistics mapping."""
        lines = [f"{len(self.per_realisation)} realisations x {len(self.config.strategies)} strategies in "
                 f"{self.compute_time_s:.1f} s"]
        for s, d in self.summary.items():
            lines.append(f"  {s:12s} " + "  ".join(f"{m} {d[m]['mean']:.4g} [{d[m]['ci95'][0]:.4g}, {d[m]['ci95'][1]:.4g}]"
                                                 for m in METRICS))
        for pair, d in self.paired.items():
            m = d["body_acceleration"]
            verdict = f"{m['lower']} lower (significant)" if m["significant"] else "not significant"
            lines.append(f"  body acceleration, {pair}: {m['mean']:+.4g} [{m['ci95'][0]:+.4g}, {m['ci95'][1]:+.4g}], "
                         f"{verdict}")
        return "\n".join(lines)

    def write(self, out_dir) -> None:
        """realizations.csv (one row per realisation and strategy), summary.json, boxplots.png."""
        d = ensure_dir(out_dir)
        metrics = sorted(self.per_realisation[0]["metrics"][self.config.strategies[0]])
        lines = ["realization,seed,strategy," + ",".join(metrics)]
        for r in self.per_realisation:
            for s in self.config.strategies:
                lines.append(f"{r['key'][-1]},{r['seed']},{s}," + ",".join(repr(r["metrics"][s][m]) for m in metrics))
        atomic_write_text(d / "realizations.csv", "\n".join(lines) + "\n")
        atomic_write_text(d / "summary.json", json.dumps(self.to_dict(), indent=2) + "\n")
        from ..plotting.experiments import plot_boxplots

        plot_boxplots(self.per_realisation, self.config.strategies, METRICS, d / "boxplots.png",
                      title=f"{self.config.vehicle_name} car, {len(self.per_realisation)} road realisations, "
                            f"Gq(n0) = {self.config.gq:g} m^3, {self.config.speed_kmh:g} km/h")


def _valid_part(strategies):
    """Whether a stored task result has the shape that :func:`_simulate_realisation` returns."""
    def valid(value) -> bool:
        if not (isinstance(value, dict) and isinstance(value.get("metrics"), dict) and isinstance(value.get("key"), list)
                and isinstance(value.get("seed"), int)):
            return False
        m = value["metrics"]
        return all(isinstance(m.get(s), dict) and m[s] and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            for v in m[s].values()) for s in strategies)
    return valid


def run_montecarlo(config: MonteCarloConfig, workers: int | None = None, scheduler: str | None = None,
                   out_dir=None, progress: bool = True, scheduler_timeout: float = 10.0) -> MonteCarloResult:
    """Run the job; with ``out_dir``, resumable (see :mod:`msrubber.experiments.execution`)."""
    t0 = time.perf_counter()
    cfg = config.to_dict()
    tasks = [(f"r{i:06d}", (cfg, (i,))) for i in range(int(config.realizations))]
    res = run_tasks(_mc_task, tasks, out_dir=out_dir, config=cfg, workers=workers, scheduler=scheduler,
                    progress=progress, desc="montecarlo", runs_per_task=len(config.strategies), warmup=_warmup,
                    scheduler_timeout=scheduler_timeout, valid=_valid_part(config.strategies))
    per = [res[k] for k, _ in tasks]
    summary, paired = summarize(per, list(config.strategies))
    out = MonteCarloResult(config, per, summary, paired, time.perf_counter() - t0)
    if out_dir is not None:
        out.write(out_dir)
    return out


# ----------------------------------------------------------------------------------- sweeps
#: CLI name -> MonteCarloConfig field (alpha and beta redesign the gain)
SWEEP_PARAMETERS = {"speed-kmh": "speed_kmh", "gq": "gq", "alpha": "alpha", "beta": "beta", "b-upper": "B_upper",
                    "layers": "layers", "parallel-spring": "parallel_stiffness", "tau-b": "tau_B"}


def parse_sweep(spec: str) -> tuple[str, list[float]]:
    """``name=start:stop:num`` (linearly spaced) or ``name=v1,v2,...``."""
    if "=" not in spec:
        raise InputError(f"--param {spec!r}: expected NAME=START:STOP:NUM or NAME=V1,V2,...")
    name, rhs = spec.split("=", 1)
    name = name.strip()
    if name not in SWEEP_PARAMETERS:
        raise InputError(f"--param {name!r}: choose from {', '.join(SWEEP_PARAMETERS)}")
    try:
        if ":" in rhs:
            a, b, n = rhs.split(":")
            start, stop, num = float(a), float(b), int(n)
        else:
            values = [float(v) for v in rhs.split(",")]
    except (ValueError, OverflowError):
        raise InputError(f"--param {spec!r}: expected NAME=START:STOP:NUM or NAME=V1,V2,...") from None
    if ":" in rhs:
        if not 1 <= num <= MAX_SWEEP_POINTS:
            raise InputError(f"--param {spec!r}: NUM = {num} must be in [1, {MAX_SWEEP_POINTS}] "
                             "(msrubber.limits.MAX_SWEEP_POINTS)")
        values = list(np.linspace(start, stop, num))
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"--param {spec!r}: every value must be a finite number")
    if len(values) > MAX_SWEEP_POINTS:
        raise InputError(f"--param {spec!r}: {len(values)} values is more than the limit of {MAX_SWEEP_POINTS}")
    if name in ("alpha", "beta") and min(values) < 0:
        raise InputError(f"--param {spec!r}: the H-infinity weight {name} must be >= 0")
    if name == "layers" and min(values) < 1:
        raise InputError(f"--param {spec!r}: layers must be >= 1")
    if name == "layers":
        values = [float(int(round(v))) for v in values]
    return name, values


@dataclass
class SweepResult:
    """The rows of a sweep (one per grid point and strategy: the grid values and each metric's mean)."""

    names: list
    rows: list
    compute_time_s: float

    def to_dict(self) -> dict:
        return {"parameters": list(self.names), "rows": list(self.rows), "compute_time_s": self.compute_time_s}

    def summary(self) -> str:
        return f"{len(self.rows)} rows over {', '.join(self.names)} in {self.compute_time_s:.1f} s"

    def write(self, out_dir, strategies) -> None:
        d = ensure_dir(out_dir)
        cols = list(self.rows[0])
        lines = [",".join(cols)] + [",".join(str(r[c]) for c in cols) for r in self.rows]
        atomic_write_text(d / "sweep.csv", "\n".join(lines) + "\n")
        from ..plotting.experiments import plot_sweep

        for name in self.names:
            plot_sweep(self.rows, name, strategies, METRICS, d / f"sweep_{name}.png")


def run_sweep(base: MonteCarloConfig, grid: list[tuple[str, list[float]]], workers=None, scheduler=None, out_dir=None,
              progress=True, design_seed: int = 0, scheduler_timeout: float = 10.0,
              redesign: str = "design") -> SweepResult:
    """A grid over the named parameters; each point runs ``base.realizations`` roads of every strategy.

    Sweeping ``alpha`` or ``beta`` redesigns the hinf/active gain at every point
    (:func:`msrubber.scenario.design_gain` with ``redesign``: ``"design"``, centralised, or
    ``"decentralised"`` for a half or full car)."""
    t0 = time.perf_counter()
    names = [n for n, _ in grid]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"--param {dup[0]} is given twice; give all its values in one --param")
    n_points = math.prod(len(v) for _, v in grid)
    if n_points > MAX_SWEEP_POINTS:
        raise LimitError(f"the sweep has {n_points} grid points, more than the limit of {MAX_SWEEP_POINTS} "
                         "(msrubber.limits.MAX_SWEEP_POINTS)")
    check_job(n_points * int(base.realizations) * len(base.strategies), check_record(base.duration, base.dt))
    points = list(itertools.product(*[v for _, v in grid]))

    def changes_at(vals):
        return {SWEEP_PARAMETERS[n]: (int(v) if n == "layers" else float(v)) for n, v in vals.items()
                if n not in ("alpha", "beta")}

    for v in {tuple(sorted(changes_at(dict(zip(names, pt))).items())) for pt in points}:
        replace(base, **dict(v))  # every grid point is validated before any design or simulation
    gains = {}
    if redesign not in ("design", "decentralised"):
        raise InputError(f"redesign = {redesign!r}; choose 'design' or 'decentralised'")
    if any(n in ("alpha", "beta") for n in names):
        quarter = is_paper_car(base.vehicle)
        for pt in points:
            vals = dict(zip(names, pt))
            ab = (vals.get("alpha", 4.0), vals.get("beta", 10.0))
            if ab in gains:
                continue
            # the quarter car's plant, or the vehicle's (bounded as in simulate --gain design, docs V2)
            K = design_gain("quarter" if quarter else base.vehicle, redesign, alpha=ab[0], beta=ab[1],
                            seed=design_seed).K
            gains[ab] = tuple(K) if quarter else tuple(map(tuple, K))
    tasks, meta = [], {}
    for j, pt in enumerate(points):
        vals = dict(zip(names, pt))
        changes = changes_at(vals)
        if gains:
            changes["K"] = gains[(vals.get("alpha", 4.0), vals.get("beta", 10.0))]
        cfg = replace(base, **changes).to_dict()
        for i in range(int(base.realizations)):
            key = f"p{j:05d}r{i:06d}"
            tasks.append((key, (cfg, (i,))))  # the same roads at every grid point (paired across the grid)
            meta[key] = (vals, i)
    job = {"base": base.to_dict(), "grid": [[n, list(v)] for n, v in grid], "design_seed": design_seed,
           **({"redesign": redesign} if redesign != "design" else {})}
    res = run_tasks(_mc_task, tasks, out_dir=out_dir, config=job, workers=workers, scheduler=scheduler,
                    progress=progress, desc="sweep", runs_per_task=len(base.strategies), warmup=_warmup,
                    scheduler_timeout=scheduler_timeout, valid=_valid_part(base.strategies))
    rows = []
    for key, _ in tasks:
        vals, i = meta[key]
        r = res[key]
        for s in base.strategies:
            rows.append({**{n: vals[n] for n in names}, "realization": i, "seed": r["seed"], "strategy": s,
                         **r["metrics"][s]})
    out = SweepResult(names, rows, time.perf_counter() - t0)
    if out_dir is not None:
        out.write(out_dir, base.strategies)
    return out
