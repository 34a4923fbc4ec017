"""One run, described and built: :class:`Scenario` (material, vehicle with its devices, control with its
strategy, constants and gain, actuator, integrator options, roads) and :func:`build`, which makes the
simulation of it. Beside them, what a description needs to be complete: the gain of the hinf and active
strategies (:func:`design_gain`), the lqr gain (:func:`lqr_gain_for`), a strategy's tuned constants
(:func:`strategy_setup`, :func:`check_constants`), the roads (:func:`build_road`, :func:`paper_bump`,
:func:`paper_random_road`) and the material (:func:`resolve_parameters`).

This is the one place where the chain is wired: the CLI commands (``simulate``, ``montecarlo``,
``sweep``), Monte Carlo, tuning and explore, :func:`msrubber.study.run_study` and ``reproduce`` build
their simulations through :func:`build` (or its keyword form :func:`build_simulation`), so that a
study's bump result equals ``msrubber simulate`` with the same settings by construction of one code path.
It sits below :mod:`msrubber.experiments`, :mod:`msrubber.study` and :mod:`msrubber.paper`, and imports
none of them.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .control import GainStructure, LTIPlant, closed_loop_hinf_norm, lqr_gain, synthesize_sof_hinf
from .control.laws import LAWS, Tunable, law
from .control.strategies import ALL_STATES, ALL_STRATEGIES, make_strategy
from .exceptions import InputError
from .inverse import InverseOptions
from .materials import MSRubber, MSRubberParameters, load_parameters
from .parameter_sets import DEFAULT_FRACTIONAL, DEFAULT_MAXWELL, available_parameter_sets, get_parameter_set, wang2021
from .roads import RoadProfile, bump_road, random_road, random_road_pair, road_from_csv
from .schema import check, check_field_range, check_seat
from .simulation import IntegratorOptions
from .simulation.vehicle import VehicleSimulation, track_width, vehicle_lqr_gain
from .vehicle import hinf_plant_matrices
from .vehicle.actuator import FieldActuator
from .vehicle.device import EQ30_MODULUS, WANG2021_DEVICE, MSRubberDevice
from .vehicle.model import VEHICLE_MAX_GAIN_NORM, load_vehicle, quarter_vehicle, vehicle_hinf_plant
from .vehicle.quarter_car import WANG2021_QUARTER_CAR

__all__ = ["Scenario", "build", "is_paper_car", "resolve_parameters", "quarter_plant", "design_gain", "GainChoice", "lqr_gain_for",
           "build_road", "ControlSetup", "build_simulation", "run_strategies", "paper_bump", "paper_random_road",
           "QUICK_DESIGN", "tunables", "check_constants", "strategy_setup"]


def is_paper_car(vehicle) -> bool:
    """Whether ``vehicle`` names the paper's quarter car (``"quarter"``, Sec. 3.2), which runs its strategy as
    a :class:`~msrubber.control.strategies.Strategy` object and designs on the paper's plant (Eqs. 19-27);
    any other vehicle (a built-in name, a file, a mapping or a model) runs the law table at each corner."""
    return isinstance(vehicle, str) and vehicle == "quarter"


def resolve_parameters(spec: str | None, model: str = "maxwell") -> MSRubberParameters:
    """A parameter-set name or a parameters JSON file (None: the default set of ``model``)."""
    if spec is None:
        return get_parameter_set(DEFAULT_MAXWELL if model == "maxwell" else DEFAULT_FRACTIONAL)
    if spec in available_parameter_sets():
        return get_parameter_set(spec)
    return load_parameters(spec)


def paper_bump(speed_kmh: float | None = None, duration: float | None = None, dt: float = wang2021.TIME_STEP):
    """The bump of Eq. (48) (0.04 m, 5 m) at ``speed_kmh`` (default 90) for ``duration`` [s] (default 5)."""
    b = wang2021.BUMP
    return bump_road(b["height"], b["length"], (b["speed_kmh"] if speed_kmh is None else speed_kmh) / 3.6,
                     duration=b["duration"] if duration is None else duration, dt=dt)


def paper_random_road(seed: int = 0, gq: float | None = None, speed_kmh: float | None = None,
                      duration: float | None = None, dt: float = wang2021.TIME_STEP):
    """The random road of Eq. (49) (Gq(n0) = 64e-6 m^3, 60 km/h, 5 s unless given)."""
    r = wang2021.RANDOM_ROAD
    return random_road(r["gq"] if gq is None else gq, (r["speed_kmh"] if speed_kmh is None else speed_kmh) / 3.6,
                       duration=r["duration"] if duration is None else duration, dt=dt, seed=seed)


# ------------------------------------------------------------------------------------- H-infinity
def quarter_plant(alpha: float = wang2021.HINF_ALPHA, beta: float = wang2021.HINF_BETA,
                  measure=wang2021.HINF_MEASURE, device=None) -> LTIPlant:
    """The paper's quarter-car design plant (Eqs. 19-27) for weights ``alpha``, ``beta`` [-]; with a
    ``device`` (:class:`~msrubber.vehicle.MSRubberDevice`), its linearised stiffness (Eq. 30) and damper."""
    car = WANG2021_QUARTER_CAR
    if device is not None:
        car = replace(car, k_s=device.parallel_stiffness + device.linear_stiffness(EQ30_MODULUS), c_s=device.damping)
    return LTIPlant(**hinf_plant_matrices(car, alpha=alpha, beta=beta, measure=tuple(measure)), name="quarter-car")


@dataclass(frozen=True)
class GainChoice:
    """The gain of the hinf and active strategies and where it came from.

    ``K`` is two numbers (one corner, or the same at every corner) or a full (devices x 2 devices) gain
    [N/m, N s/m]; ``gamma`` its exact closed-loop H-infinity norm on the design plant (``inf`` if it does
    not stabilise it); ``design`` the :class:`~msrubber.control.HinfDesign` when one was run.
    """

    K: list
    gamma: float
    option: object
    alpha: float
    beta: float
    measure: tuple
    design: object = None

    def to_dict(self) -> dict:
        """``{"gamma", "K", "gain", "alpha", "beta", "measure", "design"}`` (the design's ``hinf --json``)."""
        return {"gamma": self.gamma if np.isfinite(self.gamma) else None, "K": self.K,
                "gain": self.option, "alpha": self.alpha, "beta": self.beta, "measure": list(self.measure),
                "design": None if self.design is None else self.design.to_dict()}


def _expand(K, m: int) -> np.ndarray:
    """A gain as the full (m x 2m) matrix of a vehicle plant (two numbers: the same at every corner)."""
    K = np.asarray(K, dtype=float)
    if K.size == 2 * m * m:
        return K.reshape(m, 2 * m)
    if K.size != 2:
        raise InputError(f"gain has {K.size} entries; give two (tire deflection, body velocity) or {m} x {2 * m}")
    out = np.zeros((m, 2 * m))
    for i in range(m):
        out[i, 2 * i:2 * i + 2] = K.ravel()
    return out


#: a cheaper synthesis for the many redesigns of a tuning (no LMI stage, 2 random starts, 1000 norm
#: evaluations); on the quarter car it reaches the full design's gamma for (alpha, beta) = (4, 10), (8, 3)
QUICK_DESIGN = {"max_iter": 0, "restarts": 2, "max_evals": 1000}


def design_gain(vehicle="quarter", gain="design", *, alpha: float = wang2021.HINF_ALPHA,
                beta: float = wang2021.HINF_BETA, measure=wang2021.HINF_MEASURE, seed: int = 0,
                quick: bool = False, device=None) -> GainChoice:
    """The hinf/active gain for a vehicle: ``"paper"`` (the published K, at every corner),
    ``"design"`` (centralised), ``"decentralised"`` (each device on its own corner's sensors), ``"lmi"``
    (the coordinate descent's gain) or given numbers.

    ``vehicle`` is ``"quarter"`` (the paper's plant, Eqs. 19-27) or anything
    :func:`~msrubber.vehicle.model.load_vehicle` takes (the vehicle plant, whose designs are bounded at
    :data:`~msrubber.vehicle.model.VEHICLE_MAX_GAIN_NORM` in plant units, docs V2). ``quick`` uses
    :data:`QUICK_DESIGN` (for tuning, which redesigns the gain for every candidate).
    """
    quarter = is_paper_car(vehicle)
    if quarter:
        plant, model, bound, structure = quarter_plant(alpha, beta, measure, device), None, None, None
    else:
        model = load_vehicle(vehicle)
        if tuple(measure) != wang2021.HINF_MEASURE:
            raise InputError("a vehicle's plant measures (tire deflection, body velocity) at every corner")
        plant = LTIPlant(**vehicle_hinf_plant(model, alpha=alpha, beta=beta), name=f"{model.type}-car")
        bound = VEHICLE_MAX_GAIN_NORM
        structure = (GainStructure.block_diagonal([(1, 2)] * model.n_devices)
                     if gain == "decentralised" and model.n_devices > 1 else None)
    design = None
    if isinstance(gain, str) and gain in ("design", "decentralised", "lmi"):
        design = synthesize_sof_hinf(plant, seed=seed, structure=structure, max_gain_norm=bound,
                                     **(QUICK_DESIGN if quick else {}))
        Kmat = design.lmi_K if gain == "lmi" else design.K
        gamma = design.lmi_exact_gamma if gain == "lmi" else design.gamma
        K = Kmat.ravel().tolist() if Kmat.shape[0] == 1 else Kmat.tolist()
        return GainChoice(K, float(gamma), gain, alpha, beta, tuple(measure), design)
    if isinstance(gain, str) and gain == "paper":
        K = list(wang2021.HINF_K)
    elif isinstance(gain, str):
        raise InputError(f"gain = {gain!r}; choose paper, design, decentralised, lmi or give numbers")
    else:
        K = np.asarray(gain, dtype=float).tolist()
    Kmat = np.atleast_2d(np.asarray(K, dtype=float)) if quarter else _expand(K, model.n_devices)
    if quarter and Kmat.size != len(measure):
        raise InputError(f"gain has {Kmat.size} entries for {len(measure)} measured outputs")
    return GainChoice(K, float(closed_loop_hinf_norm(plant, Kmat).norm), gain, alpha, beta, tuple(measure))


def lqr_gain_for(vehicle="quarter", alpha: float = wang2021.HINF_ALPHA, beta: float = wang2021.HINF_BETA,
                 rho: float = 1.0):
    """The ``lqr`` strategy's state feedback: on the quarter car's full state with the H-infinity weights
    (``rho`` weighs the control, :func:`~msrubber.control.lqr_gain`), or on a vehicle's [q, q']
    (:func:`~msrubber.simulation.vehicle.vehicle_lqr_gain`)."""
    if is_paper_car(vehicle):
        return lqr_gain(LTIPlant(**hinf_plant_matrices(alpha=alpha, beta=beta, measure=ALL_STATES)), rho=rho).ravel()
    return vehicle_lqr_gain(load_vehicle(vehicle), alpha=alpha, beta=beta, rho=rho)


# ------------------------------------------------------------------------------------- roads
def build_road(road, model=None) -> tuple[RoadProfile, RoadProfile | None, float]:
    """``(left, right, speed [m/s])`` of a :class:`~msrubber.study.RoadSpec` for a vehicle (None: the
    paper's quarter car). A full car on a random road gets two tracks (``road.tracks``); ``right`` is
    None where the right track is the left one."""
    kind = road.kind
    full = model is not None and model.type == "full"
    if kind == "bump":
        speed = (wang2021.BUMP["speed_kmh"] if road.speed_kmh is None else road.speed_kmh) / 3.6
        left = bump_road(road.height, road.length, speed, duration=road.duration or wang2021.BUMP["duration"],
                         dt=road.dt)
        return left, None, speed
    if kind == "random":
        speed = (wang2021.RANDOM_ROAD["speed_kmh"] if road.speed_kmh is None else road.speed_kmh) / 3.6
        duration = road.duration or wang2021.RANDOM_ROAD["duration"]
        if full:
            left, right = random_road_pair(road.gq, speed, duration, road.dt, road.seed, road.tracks,
                                           track_width=track_width(model))
            return left, right, speed
        return random_road(road.gq, speed, duration=duration, dt=road.dt, seed=road.seed), None, speed
    speed = None if road.speed_kmh is None else road.speed_kmh / 3.6
    left = road_from_csv(road.file, dt=road.dt, speed=speed, duration=road.duration)
    right = None
    if road.right_file is not None:
        right = road_from_csv(road.right_file, dt=road.dt, speed=speed, duration=float(left.time_s[-1]))
    return left, right, wang2021.BUMP["speed_kmh"] / 3.6 if speed is None else speed


# ------------------------------------------------------------------------------------- simulations
@dataclass(frozen=True)
class ControlSetup:
    """Everything of the control chain that a simulation needs beyond the car and the road.

    ``K``: the hinf/active gain (see :class:`GainChoice`); ``lqr_K``: the lqr gain; ``field_range_T``
    [T]; ``measure``: the quarter car's measured outputs of ``K``; ``seat`` (x, y) [m] for a vehicle;
    ``constants``: the strategies' tunable constants by name (``c_sky``, ``c_ground`` [N s/m],
    ``hybrid_alpha`` [-], ``passive_field``, ``skyhook_field`` [T]; defaults where absent).
    """

    K: object = wang2021.HINF_K
    lqr_K: object = None
    field_range_T: tuple = wang2021.FIELD_RANGE_T
    force_mode: str = "linear+u"
    inverse_method: str = "robust"
    measure: tuple = wang2021.HINF_MEASURE
    actuator: FieldActuator = field(default_factory=FieldActuator)
    seat: tuple = (0.0, 0.0)
    device_strategies: dict | None = None
    constants: dict = field(default_factory=dict)

    def __post_init__(self):  # the shared values by the one schema (msrubber.schema)
        check_field_range("field_range_T", self.field_range_T)
        check("force_mode", self.force_mode)
        check("inverse_method", self.inverse_method)
        check_seat("seat", self.seat)

    @property
    def inverse_options(self) -> InverseOptions:
        return InverseOptions(B_lower=float(self.field_range_T[0]), B_upper=float(self.field_range_T[1]))


@dataclass(frozen=True)
class Scenario:
    """One run, described: everything :func:`build` needs, frozen.

    Parameters
    ----------
    strategy : str
        A law of the table (:data:`msrubber.control.laws.LAWS`), run by every device (except those that
        ``control.device_strategies`` names).
    material : MSRubber
        The MS rubber of every MS-rubber device (Maxwell form).
    vehicle : str, mapping or VehicleModel
        ``"quarter"``: the paper's quarter car (Sec. 3.2) with ``device``, its strategy a
        :class:`~msrubber.control.strategies.Strategy` object whose gain may measure any of the corner's
        four states (``control.measure``; the lqr gain is over the extended state of Eq. 26). Anything else
        that :func:`~msrubber.vehicle.model.load_vehicle` takes runs the named law at each corner.
    control : ControlSetup
        Gains, constants, field range, force law, inverse model, actuator, seat and per-device strategies.
    integrator : IntegratorOptions
    device : MSRubberDevice
        The paper's quarter car's device (a vehicle's devices are its own).
    speed : float
        Vehicle speed [m/s] (the rear axle meets the road ``wheelbase / speed`` after the front one).
    road, right : RoadProfile, optional
        The left-hand (or only) track and a full car's right-hand one; None where every run gives its road
        (Monte Carlo's :meth:`~msrubber.simulation.vehicle.VehicleSimulation.measure`).
    """

    strategy: str
    material: MSRubber
    vehicle: object = "quarter"
    control: ControlSetup = field(default_factory=ControlSetup)
    integrator: IntegratorOptions = field(default_factory=IntegratorOptions)
    device: MSRubberDevice = WANG2021_DEVICE
    speed: float = 25.0
    road: RoadProfile | None = None
    right: RoadProfile | None = None

    @property
    def quarter(self) -> bool:
        """Whether the vehicle is the paper's quarter car (``"quarter"``)."""
        return is_paper_car(self.vehicle)


def build(scenario: Scenario) -> VehicleSimulation:
    """The simulation of a :class:`Scenario`: one :class:`~msrubber.simulation.vehicle.VehicleSimulation`."""
    sc, setup = scenario, scenario.control
    integ = sc.integrator
    lo, hi = setup.field_range_T
    if sc.quarter:
        if setup.device_strategies:
            raise InputError("per-device strategies need a half or full car")
        device = sc.device
        strat = make_strategy(sc.strategy, K=tuple(np.ravel(setup.K)), measure=tuple(setup.measure), B_upper=hi,
                              B_lower=lo, force_mode=setup.force_mode, k_lin=device.linear_stiffness(EQ30_MODULUS),
                              active_stiffness=device.parallel_stiffness + device.linear_stiffness(EQ30_MODULUS),
                              lqr_gain=setup.lqr_K, **setup.constants)
        car = WANG2021_QUARTER_CAR
        model = quarter_vehicle(car.m_s, car.m_t, car.k_t, device, source=car.source)
        return VehicleSimulation(model, strat, sc.road, material=sc.material, inverse_method=setup.inverse_method,
                                 inverse_options=setup.inverse_options, integrator=integ, actuator=setup.actuator)
    return VehicleSimulation(sc.vehicle, sc.strategy, sc.road, speed=sc.speed, right_road=sc.right,
                             material=sc.material, gain=setup.K, lqr_gain=setup.lqr_K, force_mode=setup.force_mode,
                             inverse_method=setup.inverse_method, inverse_options=setup.inverse_options,
                             integrator=integ, actuator=setup.actuator, seat=tuple(setup.seat),
                             device_strategies=setup.device_strategies, **setup.constants)


def build_simulation(strategy: str, road: RoadProfile | None, *, material: MSRubber, vehicle="quarter",
                     setup: ControlSetup = ControlSetup(), speed: float = 25.0, right: RoadProfile | None = None,
                     integrator=None, device=WANG2021_DEVICE) -> VehicleSimulation:
    """:func:`build` of the :class:`Scenario` with these fields (``setup`` is its ``control``)."""
    return build(Scenario(strategy, material, vehicle, setup, integrator or IntegratorOptions(), device, speed, road,
                          right))


def run_strategies(strategies, road: RoadProfile, *, material: MSRubber, vehicle="quarter",
                   setup: ControlSetup = ControlSetup(), speed: float = 25.0, right: RoadProfile | None = None,
                   integrator=None, done=None) -> dict:
    """Every strategy on one road: ``{strategy: result}``; ``done(strategy, result)`` after each."""
    out = {}
    for s in strategies:
        out[s] = build_simulation(s, road, material=material, vehicle=vehicle, setup=setup, speed=speed, right=right,
                                  integrator=integrator).run()
        if done is not None:
            done(s, out[s])
    return out


# ------------------------------------------------------------------------------------- tuned constants
def tunables(strategy: str, field_range_T=wang2021.FIELD_RANGE_T) -> tuple[Tunable, ...]:
    """The free constants of ``strategy`` for a device with the field range ``field_range_T`` [T], from the
    law table (:attr:`msrubber.control.laws.LawSpec.tunables`).

    ``passive-off`` has none (it is the device at its lowest field). The H-infinity weights of ``hinf``
    and ``active`` redesign the gain for every candidate (:data:`msrubber.scenario.QUICK_DESIGN`).
    """
    if strategy not in LAWS:
        raise InputError(f"unknown strategy {strategy!r}; choose from {', '.join(ALL_STRATEGIES)}")
    return law(strategy).tunables_for(field_range_T)


def check_constants(constants, strategies, field_range_T=wang2021.FIELD_RANGE_T) -> dict:
    """Validate tuned constants ``{strategy: {name: value}}`` against :func:`tunables` (names, bounds) and
    the strategies that run; returns them as plain floats.

    Raises
    ------
    InputError
        For a strategy that does not run or has no such constant, or a value outside its bounds.
    """
    if not isinstance(constants, dict):
        raise InputError(f"constants = {constants!r} must map strategies to {{name: value}}")
    out = {}
    for s, values in constants.items():
        if s not in strategies:
            raise InputError(f"constants for {s!r}, which is not among the strategies ({', '.join(strategies)})")
        known = {t.name: t for t in tunables(s, field_range_T)}
        if not isinstance(values, dict):
            raise InputError(f"constants of {s!r} = {values!r} must map names to numbers")
        out[s] = {}
        for name, v in values.items():
            if name not in known:
                raise InputError(f"{s} has no constant {name!r}; its constants: {', '.join(known) or 'none'}")
            t = known[name]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not \
                    t.low <= v <= t.high:
                raise InputError(f"{s}.{name} = {v!r} must be a number in [{t.low:g}, {t.high:g}] {t.unit}")
            out[s][name] = float(v)
    return out


@functools.lru_cache(maxsize=256)
def _gain(vehicle_json: str, alpha: float, beta: float, seed: int, device_json: str):
    vehicle = json.loads(vehicle_json)
    device = MSRubberDevice(**json.loads(device_json)) if device_json else None
    return design_gain(vehicle, "design", alpha=alpha, beta=beta, seed=seed, quick=True, device=device).K


#: tunable name -> keyword of :class:`~msrubber.scenario.ControlSetup`'s ``constants``
_CONSTANT_NAMES = {"c_sky": "c_sky", "c_ground": "c_ground", "hybrid_alpha": "hybrid_alpha", "field_T": "passive_field",
                   "field_on_T": "skyhook_field"}


def strategy_setup(strategy: str, values: dict, base, vehicle="quarter", design_seed: int = 0, device=None):
    """``base`` (a :class:`~msrubber.scenario.ControlSetup`) with a strategy's tuned constants: the
    constants of the law, an LQR gain for lqr's weights, a redesigned gain for hinf/active's weights
    (:data:`~msrubber.scenario.QUICK_DESIGN`). ``values`` maps tunable names to values; ``vehicle`` is
    ``"quarter"``, ``"half"``, ``"full"`` or a vehicle file's mapping."""
    constants = {_CONSTANT_NAMES[k]: float(v) for k, v in values.items() if k in _CONSTANT_NAMES}
    out = replace(base, constants=constants)
    alpha, beta = values.get("alpha", wang2021.HINF_ALPHA), values.get("beta", wang2021.HINF_BETA)
    if law(strategy).hinf_gain and ("alpha" in values or "beta" in values):
        dev_json = "" if device is None else json.dumps({k: getattr(device, k) for k in (
            "layers", "stacks", "layer_thickness", "layer_area", "parallel_stiffness", "damping")})
        out = replace(out, K=_gain(json.dumps(vehicle, sort_keys=True), float(alpha), float(beta), int(design_seed),
                                   dev_json))
    if strategy == "lqr":
        out = replace(out, lqr_K=lqr_gain_for(vehicle, alpha, beta, values.get("rho", 1.0)))
    return out
