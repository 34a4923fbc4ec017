"""From a description (a study, or CLI options) to plants, gains, roads and simulations.

This is the one place where the chain is wired: the CLI commands (``simulate``, ``montecarlo``,
``sweep``), :func:`msrubber.study.run_study` and ``reproduce`` call these builders, so that a study's
bump result equals ``msrubber simulate`` with the same settings by construction of one code path.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..control import GainStructure, LTIPlant, closed_loop_hinf_norm, lqr_gain, synthesize_sof_hinf
from ..control.strategies import ALL_STATES, make_strategy
from ..exceptions import InputError
from ..inverse import InverseOptions
from ..materials import MSRubber, MSRubberParameters, load_parameters
from ..parameter_sets import DEFAULT_FRACTIONAL, DEFAULT_MAXWELL, available_parameter_sets, get_parameter_set, wang2021
from ..roads import RoadProfile, bump_road, random_road, random_road_pair, road_from_csv
from ..simulation import IntegratorOptions, Simulation
from ..simulation.vehicle import VehicleSimulation, track_width, vehicle_lqr_gain
from ..vehicle import hinf_plant_matrices
from ..vehicle.actuator import FieldActuator
from ..vehicle.device import EQ30_MODULUS, WANG2021_DEVICE
from ..vehicle.model import VEHICLE_MAX_GAIN_NORM, load_vehicle, vehicle_hinf_plant
from ..vehicle.quarter_car import WANG2021_QUARTER_CAR

__all__ = ["resolve_parameters", "quarter_plant", "design_gain", "GainChoice", "lqr_gain_for", "build_road",
           "ControlSetup", "build_simulation", "run_strategies", "paper_bump", "paper_random_road"]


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
    quarter = isinstance(vehicle, str) and vehicle == "quarter"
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
    if isinstance(vehicle, str) and vehicle == "quarter":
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

    @property
    def inverse_options(self) -> InverseOptions:
        return InverseOptions(B_lower=float(self.field_range_T[0]), B_upper=float(self.field_range_T[1]))


def build_simulation(strategy: str, road: RoadProfile | None, *, material: MSRubber, vehicle="quarter",
                     setup: ControlSetup = ControlSetup(), speed: float = 25.0, right: RoadProfile | None = None,
                     integrator=None, device=WANG2021_DEVICE):
    """One simulation: the quarter-car fast path (:class:`~msrubber.simulation.Simulation`) for the
    paper's car, else a :class:`~msrubber.simulation.vehicle.VehicleSimulation`."""
    integ = integrator or IntegratorOptions()
    lo, hi = setup.field_range_T
    if isinstance(vehicle, str) and vehicle == "quarter":
        if setup.device_strategies:
            raise InputError("per-device strategies need a half or full car")
        strat = make_strategy(strategy, K=tuple(np.ravel(setup.K)), measure=tuple(setup.measure), B_upper=hi,
                              B_lower=lo, force_mode=setup.force_mode, k_lin=device.linear_stiffness(EQ30_MODULUS),
                              active_stiffness=device.parallel_stiffness + device.linear_stiffness(EQ30_MODULUS),
                              lqr_gain=setup.lqr_K, **setup.constants)
        return Simulation(strat, road, material=material, device=device, inverse_method=setup.inverse_method,
                          inverse_options=setup.inverse_options, integrator=integ, actuator=setup.actuator)
    return VehicleSimulation(vehicle, strategy, road, speed=speed, right_road=right, material=material,
                             gain=setup.K, lqr_gain=setup.lqr_K, force_mode=setup.force_mode,
                             inverse_method=setup.inverse_method, inverse_options=setup.inverse_options,
                             integrator=integ, actuator=setup.actuator, seat=tuple(setup.seat),
                             device_strategies=setup.device_strategies, **setup.constants)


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
