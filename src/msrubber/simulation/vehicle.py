"""Any vehicle on a road under a strategy: one object that combines vehicle, material, strategy, road and
integrator, over the one engine (:mod:`msrubber.simulation.engine`).

>>> from msrubber.simulation.vehicle import VehicleSimulation
>>> from msrubber.roads import bump_road
>>> res = VehicleSimulation("half", "passive-off", bump_road(duration=0.5)).run()
>>> sorted(res.corners)
['front', 'rear']
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields
from typing import Mapping, NamedTuple

import numpy as np

from ..control import LTIPlant, lqr_gain
from ..control.laws import (GROUNDHOOK_C, HYBRID_ALPHA, LAWS, SENSORS, SKYHOOK_C, Law, LawConstants, law,
                            resolve_device_strategies)
from ..control.strategies import ActiveForce, Strategy
from ..exceptions import ConvergenceError, InputError, ParameterError
from ..inverse.solver import InverseOptions, _method_code
from ..materials.model import MSRubber
from ..parameter_sets import DEFAULT_MAXWELL, get_parameter_set, wang2021
from ..roads import RoadProfile
from ..schema import check
from ..vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from ..vehicle.comfort import _wk_design
from ..vehicle.device import EQ30_MODULUS, DeviceKind
from ..vehicle.model import VehicleModel, load_vehicle, vehicle_hinf_plant
from .engine import MR_DAMPER_STATE, N_DEVICE_PARAMS, KernelRun, KernelStatus, run_and_measure, run_vehicle
from .metrics import CORNER_SIGNALS, metric_parameters, metrics_dict
from .options import IntegratorOptions
from .results import VehicleResult

__all__ = ["VehicleSimulation", "VehicleResult", "LawArrays", "engine_arguments", "device_arrays", "start_position",
           "road_inputs", "CORNER_SIGNALS", "EQ30_MODULUS", "vehicle_sensors", "vehicle_lqr_gain",
           "track_width"]


def vehicle_lqr_gain(model: VehicleModel, r_floor: float = 1e-3, alpha: float = 4.0, beta: float = 10.0,
                     rho: float = 1.0):
    """LQR state feedback ``u = -K [q, q']`` on the vehicle plant with the H-infinity design's weights.

    The road states are not measured, so their columns are dropped. When the device forces have a
    combination that no body acceleration sees (a full car's warp), the control weight is singular and
    gets a floor of ``r_floor`` times its largest eigenvalue (docs/interpretations.md V2).
    """
    plant = LTIPlant(**vehicle_hinf_plant(model, alpha=alpha, beta=beta))
    R = rho * plant.Dzu.T @ plant.Dzu
    ev = np.linalg.eigvalsh(R)
    floor = r_floor if ev[0] < 1e-9 * ev[-1] else 0.0
    return lqr_gain(plant, rho=rho, r_floor=floor)[:, :2 * model.n_dof]


def track_width(model: VehicleModel) -> float:
    """Distance between the left and right tracks [m] (the front axle's; 0 without two tracks)."""
    if "roll" not in model.body_dofs:
        return 0.0
    col = model.body_dofs["roll"]
    return float(abs(model.body_rows[0, col] - model.body_rows[1, col]))


def vehicle_sensors(model: VehicleModel, measure=("tire-deflection", "body-velocity")):
    """Sensor matrices over the kernel's state: ``y = Cq q + Cv v + Cz z_g``, one block per corner in the
    order of ``measure`` (corner-major: all of corner 1, then corner 2, ...)."""
    n, p = model.n_dof, model.n_tires
    rows_q, rows_v, rows_z = [], [], []
    for i in range(model.n_devices):
        wheel = int(np.argmax(model.T[i]))
        for mname in measure:
            cq, cv, cz = np.zeros(n), np.zeros(n), np.zeros(p)
            if mname == "suspension-deflection":
                cq = model.L[i].copy()
            elif mname == "tire-deflection":
                cq = model.T[i].copy()
                cz[i] = -1.0
            elif mname == "body-velocity":
                cv = model.body_rows[i].copy()
            elif mname == "wheel-velocity":
                cv[wheel] = 1.0
            else:
                raise ParameterError(f"unknown measured output {mname!r}; choose from {', '.join(SENSORS)}")
            rows_q.append(cq)
            rows_v.append(cv)
            rows_z.append(cz)
    return np.array(rows_q), np.array(rows_v), np.array(rows_z)


def _decentralised(per_corner, m):
    """The same corner gain at every corner: a block-diagonal (m x m len(per_corner)) gain."""
    k = np.asarray(per_corner, dtype=float).ravel()
    G = np.zeros((m, m * k.size))
    for i in range(m):
        G[i, i * k.size:(i + 1) * k.size] = k
    return G


def road_inputs(model: VehicleModel, left: RoadProfile, speed: float, right: RoadProfile | None = None) -> np.ndarray:
    """Road elevation under every tire [m], shape (steps, tires): the front axle on the profile, each
    axle behind it on the same profile delayed by its distance / ``speed`` [m/s]; right-hand tires on
    ``right`` (default: the same as the left). A random road is periodic (FFT), so a delay wraps
    around it; other profiles hold their first sample before they start."""
    if not (math.isfinite(speed) and speed > 0):
        raise InputError(f"speed = {speed!r} m/s must be > 0")
    t = left.time_s
    tracks = (left, right if right is not None else left)
    if tracks[1].time_s.size != t.size or abs(tracks[1].dt - left.dt) > 1e-12:
        raise InputError("the right-hand road must have the left one's time grid")
    front = float(np.max(model.tire_x))
    out = np.empty((t.size, model.n_tires))
    for j in range(model.n_tires):
        prof = tracks[int(model.tire_track[j])]
        delay = (front - model.tire_x[j]) / speed
        if delay == 0.0:
            out[:, j] = prof.elevation_m
        elif prof.kind == "random":
            period = t[-1] - t[0]
            out[:, j] = np.interp(np.mod(t - delay, period), t, prof.elevation_m)
        else:
            out[:, j] = np.interp(t - delay, t, prof.elevation_m, left=prof.elevation_m[0])
    return out


class LawArrays(NamedTuple):
    """Each device's law as the engine reads it (:func:`msrubber.simulation.engine.run_vehicle`)."""

    codes: np.ndarray  #: :class:`~msrubber.control.laws.Law` of each device (int64)
    Bconst: np.ndarray  #: constant field of each device [T]
    Bon: np.ndarray  #: on field of the on-off law [T]
    klin: np.ndarray  #: linearised rubber stiffness [N/m]: the ``linear+u`` share, and the active law's spring
    mode: float  #: 1.0 for the ``linear+u`` force law, 0.0 for ``u``
    G: np.ndarray  #: gain (devices x outputs)
    Cq: np.ndarray  #: outputs over the displacements
    Cv: np.ndarray  #: outputs over the velocities
    Cz: np.ndarray  #: outputs over the road under each tire


def engine_arguments(model: VehicleModel, laws: LawArrays, material: MSRubber, inverse_method: str,
                     inverse_options: InverseOptions, integrator: IntegratorOptions, actuator: FieldActuator,
                     dt: float) -> tuple:
    """Every argument of :func:`~msrubber.simulation.engine.run_vehicle` after the road and before the start
    position: the one place where a model, its laws and the options become the engine's arrays.

    For the active law the ideal actuator replaces the rubber by its linearised stiffness ``klin`` beside the
    parallel spring (Eq. 30), and the feedback is folded into the step's matrix.
    """
    c2, c4 = 2.0 / dt, 4.0 / (dt * dt)
    active = bool(laws.codes[0] == Law.ACTIVE)
    K, C = model.K.copy(), model.C.copy()
    if active:
        K = K + sum(k * np.outer(ell, ell) for k, ell in zip(laws.klin, model.L))
    A = c4 * model.M + c2 * C + K
    if active:
        A = A + model.L.T @ laws.G @ laws.Cq + c2 * model.L.T @ laws.G @ laws.Cv
    Ainv = np.linalg.inv(A)
    S = model.L @ Ainv @ model.L.T
    Af = np.array([d.force_per_stress for d in model.devices])
    sd = np.array([d.strain_per_deflection for d in model.devices])
    p, Gm, eta, exact = material.kernel_arguments
    ms_state = np.array(material.initial_state().vector)
    state0 = np.zeros((model.n_devices, max(ms_state.size, MR_DAMPER_STATE)))
    state0[:, :ms_state.size] = ms_state  # an MR damper's row: the engine sets it from the start position
    kinds, dpar = device_arrays(model, dt)
    opts = inverse_options
    f = np.ascontiguousarray
    return (dt, f(model.M), f(C), f(model.L), f(model.body_rows), f(model.T), f(model.k_tire), Af, sd, f(Ainv),
            f(Ainv @ model.L.T), f(S), f(np.linalg.inv(S)), f(laws.codes, dtype=np.int64), f(laws.Bconst, dtype=float),
            f(laws.Bon, dtype=float), float(opts.B_lower), float(opts.B_upper), f(laws.klin, dtype=float),
            float(laws.mode), f(laws.Cq, dtype=float), f(laws.Cv, dtype=float), f(laws.Cz, dtype=float),
            f(laws.G, dtype=float), p, Gm, eta, exact, state0, _method_code(inverse_method), float(opts.tol),
            int(opts.n_grid), float(integrator.newton_tol), int(integrator.newton_max), float(actuator.tau_B),
            actuator.kernel_slew, integrator.tangent == "fd", bool(integrator.paper_start), f(K),
            f(np.linalg.inv(model.M)), kinds, dpar)


def device_arrays(model: VehicleModel, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Each device's :class:`~msrubber.vehicle.device.DeviceKind` (int64) and its row of the engine's
    ``dpar`` (:data:`~msrubber.simulation.engine.DEVICE_ROW`: an MR damper's Bouc-Wen parameters, its
    substeps of ``dt`` [s] and its command range; zeros for an MS-rubber device)."""
    m = model.n_devices
    kinds = np.array([int(d.kind) for d in model.devices], dtype=np.int64)
    dpar = np.zeros((m, N_DEVICE_PARAMS))
    for i, d in enumerate(model.devices):
        if d.kind is DeviceKind.MR_DAMPER:
            dpar[i, :-3] = d.parameters.as_array()
            dpar[i, -3:] = (d.substeps(dt), 0.0, d.command_max)
    return kinds, dpar


def start_position(model: VehicleModel, zg: np.ndarray) -> np.ndarray:
    """At rest on the first road samples: the static position of the linear part (rubber unstrained); the
    whole car lifted alike when every tire starts at one elevation [m, rad]."""
    return np.ascontiguousarray(np.linalg.solve(model.K, model.T.T @ (model.k_tire * zg[0])))


_WARM: set = set()


@dataclass
class VehicleSimulation:
    """A vehicle (``quarter``, ``half``, ``full``, a file or a :class:`VehicleModel`) on a road.

    Parameters
    ----------
    vehicle : str or VehicleModel
    strategy : str or Strategy
        A name of :data:`~msrubber.control.strategies.ALL_STRATEGIES`; every device runs it at its corner,
        except those named in ``device_strategies``. Or, on a one-device vehicle (a quarter car), a
        :class:`~msrubber.control.strategies.Strategy` object, whose gain row is over the corner's extended
        state ``[z_s - z_t, z_t - z_g, dz_s/dt, dz_t/dt]`` (Eq. 26; the quarter car's H-infinity design
        measures any of these); its constants are its own, and ``gain``, ``lqr_gain``, ``force_mode`` and
        the named laws' constants are not read.
    road : RoadProfile, optional
        The left-hand track (and the only one of a quarter or half car). May be left out when every run
        gives its road to :meth:`measure` (Monte Carlo).
    speed : float
        Vehicle speed [m/s]: the rear axle meets the road ``wheelbase / speed`` after the front one.
    right_road : RoadProfile, optional
        The right-hand track of a full car (default: the left one).
    gain : array_like, optional
        ``hinf``/``active``: a full gain (m x 2m) on (tire deflection, body velocity) at every corner, or
        one corner's two gains, used at every corner (default: the published K, decentralised).
    lqr_gain : array_like, optional
        ``lqr``: the state-feedback gain (m x 2n) over [q, v].
    seat : (float, float)
        Seat point (x forward, y left) from the centre of mass [m], for the seat acceleration.
    passive_field, skyhook_field : float, optional
        The field of ``passive-on`` and the "on" field of ``skyhook`` [T] (default: the upper bound of the
        field range); with ``c_sky``, ``c_ground`` [N s/m] and ``hybrid_alpha`` [-], the strategies'
        tunable constants (:data:`msrubber.experiments.tuning.TUNABLE`).
    device_strategies : mapping, optional
        Device name (``front``, ``rear``, or ``front_left`` ...) -> strategy for that device, e.g. a
        semi-active front axle over a passive rear: ``{"rear": "passive-off"}``. ``active`` and ``lqr``
        act on the whole vehicle and cannot be mixed with other laws.
    """

    vehicle: object
    strategy: str | Strategy
    road: RoadProfile | None = None
    speed: float = 25.0
    right_road: RoadProfile | None = None
    material: MSRubber | None = None
    gain: object = None
    lqr_gain: object = None
    force_mode: str = "linear+u"
    inverse_method: str = "robust"
    inverse_options: InverseOptions = field(default_factory=InverseOptions)
    integrator: IntegratorOptions = field(default_factory=IntegratorOptions)
    actuator: FieldActuator = IDEAL_ACTUATOR
    seat: tuple = (0.0, 0.0)
    c_sky: float = SKYHOOK_C
    c_ground: float = GROUNDHOOK_C
    hybrid_alpha: float = HYBRID_ALPHA
    device_strategies: dict | None = None
    passive_field: float | None = None
    skyhook_field: float | None = None

    def __post_init__(self):
        self.model = load_vehicle(self.vehicle)
        if self.material is None:
            self.material = MSRubber(get_parameter_set(DEFAULT_MAXWELL))
        if self.material.viscoelastic != "maxwell":
            raise InputError("the vehicle simulation needs the Maxwell model")
        if isinstance(self.strategy, Strategy):
            if self.model.n_devices != 1 or self.device_strategies:
                raise InputError(f"a {type(self.strategy).__name__} object drives a one-device vehicle; this "
                                 f"{self.model.type} car has {self.model.n_devices} devices: name the strategy")
        elif not isinstance(self.strategy, str) or self.strategy not in LAWS:
            raise InputError(f"unknown strategy {self.strategy!r}; choose from {', '.join(LAWS)}")
        check("force_mode", self.force_mode)
        _method_code(self.inverse_method)
        try:
            self.seat = tuple(float(v) for v in self.seat)
        except (TypeError, ValueError):
            raise InputError(f"seat = {self.seat!r} must be two numbers (x, y) [m]") from None
        if len(self.seat) != 2 or not all(math.isfinite(v) and abs(v) <= 10 for v in self.seat):
            raise InputError(f"seat = {self.seat!r} must be two finite numbers (x, y) within 10 m [m]")
        if self.device_strategies is not None and not isinstance(self.device_strategies, Mapping):
            raise InputError(f"device_strategies = {self.device_strategies!r} must map device names to strategies")
        self.device_strategy_names()  # unknown names and mixtures are refused now, not at run()

    # ------------------------------------------------------------------ kernel arguments
    @property
    def strategy_name(self) -> str:
        """The strategy's name (a :class:`~msrubber.control.strategies.Strategy` object's ``name``)."""
        return self.strategy.name if isinstance(self.strategy, Strategy) else self.strategy

    @property
    def counts_coil(self) -> bool:
        """Whether a field coil works (not under the ideal active law)."""
        if isinstance(self.strategy, Strategy):
            return not isinstance(self.strategy, ActiveForce)
        return not any(LAWS[s].code is Law.ACTIVE for s in self.device_strategy_names())

    def device_strategy_names(self) -> tuple:
        """The strategy of every device, in device order: ``strategy`` unless ``device_strategies`` names
        the device (resolved by name here, once, so that the kernel sees only indices)."""
        if isinstance(self.strategy, Strategy):
            return (self.strategy.name,)
        return resolve_device_strategies(self.model.device_names, self.strategy, self.device_strategies,
                                         self.model.type)

    def constants(self, device=None) -> LawConstants:
        """The numbers that the laws read (:class:`~msrubber.control.laws.LawConstants`). For an MR damper
        (``device``) the range is its command range, and ``passive-on`` and ``skyhook`` use its top
        (``passive_field`` and ``skyhook_field`` are an MS rubber's fields [T])."""
        opts = self.inverse_options
        gain = wang2021.HINF_K if self.gain is None else self.gain
        if device is not None and device.kind is DeviceKind.MR_DAMPER:
            return LawConstants(0.0, float(device.command_max), gain, self.c_sky, self.c_ground, self.hybrid_alpha,
                                None, None, self.lqr_gain)
        return LawConstants(float(opts.B_lower), float(opts.B_upper), gain, self.c_sky, self.c_ground,
                            self.hybrid_alpha, self.passive_field, self.skyhook_field, self.lqr_gain)

    def _law(self, s: str, m: int):
        """``(code, measured outputs, G)`` of one law at every corner (G: m x ny), from the law table
        (:data:`~msrubber.control.laws.LAWS`)."""
        spec = law(s)
        c = self.constants()
        if spec.code in (Law.CONSTANT_FIELD, Law.SKYHOOK_ON_OFF):
            return spec.code, (), np.zeros((m, 0))
        meas = spec.measure
        try:
            g = np.asarray(spec.gain(c), dtype=float).ravel()
        except (TypeError, ValueError):
            raise ParameterError(f"the gain of {s} must be numbers, got {spec.gain(c)!r}") from None
        k = len(meas)
        if g.size not in (k, k * m * m) or not np.all(np.isfinite(g)):
            raise ParameterError(f"gain has {g.size} entries; give {k} finite gains ({', '.join(meas)}) for every "
                                 f"corner or a full {m} x {k * m} gain")
        G = g.reshape(m, k * m) if g.size == k * m * m and m > 1 else _decentralised(g, m)
        return spec.code, meas, G

    def _object_arrays(self):
        """The law arrays of a :class:`~msrubber.control.strategies.Strategy` object on a one-device vehicle:
        its gain row ``Kc`` over ``x = [L q, T q - z_g, b v, v_wheel]`` (the deflection, the tire deflection,
        the body point's and the wheel's velocities) as one output ``y = Kc x`` with gain 1. The active law's
        spring is the strategy's ``suspension_stiffness`` (the device's parallel spring plus ``klin``)."""
        mdl, opts = self.model, self.inverse_options
        code, sp, Kc = self.strategy.kernel_spec(opts.B_lower, opts.B_upper)
        Kc = np.asarray(Kc, dtype=float)
        wheel = np.zeros(mdl.n_dof)
        wheel[int(np.argmax(mdl.T[0]))] = 1.0
        Cq = (Kc[0] * mdl.L[0] + Kc[1] * mdl.T[0])[None, :]
        Cv = (Kc[2] * mdl.body_rows[0] + Kc[3] * wheel)[None, :]
        Cz = np.array([[-Kc[1]]])
        klin = float(sp[4])
        if isinstance(self.strategy, ActiveForce):
            klin = float(self.strategy.suspension_stiffness) - float(mdl.devices[0].parallel_stiffness)
        laws = LawArrays(np.array([int(code)]), np.array([sp[0]]), np.array([sp[1]]), np.array([klin]), float(sp[5]),
                         np.ones((1, 1)), Cq, Cv, Cz)
        return laws

    def _strategy_arrays(self):
        mdl = self.model
        m = mdl.n_devices
        k_lin = np.array([d.linear_stiffness(EQ30_MODULUS) for d in mdl.devices])
        per_device = self.device_strategy_names()
        codes = np.zeros(m, dtype=np.int64)
        Bconst = np.zeros(m)
        Bon = np.zeros(m)
        if law(per_device[0]).full_state:  # a state feedback over [q, v] (whole vehicle: every device)
            if self.lqr_gain is None:
                raise ParameterError(f"the {per_device[0]} strategy needs lqr_gain (m x 2n over [q, v])")
            Kl = np.asarray(self.lqr_gain, dtype=float)
            if Kl.shape != (m, 2 * mdl.n_dof):
                raise ParameterError(f"lqr_gain must have shape ({m}, {2 * mdl.n_dof}), got {Kl.shape}")
            Cq = np.vstack([np.eye(mdl.n_dof), np.zeros((mdl.n_dof, mdl.n_dof))])
            Cv = np.vstack([np.zeros((mdl.n_dof, mdl.n_dof)), np.eye(mdl.n_dof)])
            codes[:] = Law.SEMI_ACTIVE_FORCE
            return codes, Bconst, Bon, k_lin, -Kl, Cq, Cv, np.zeros((2 * mdl.n_dof, mdl.n_tires))
        # one block of sensors per distinct strategy; each device's row of G reads its own strategy's block
        blocks_q, blocks_v, blocks_z, blocks_G = [], [], [], []
        for s in dict.fromkeys(per_device):  # distinct, in device order
            code, meas, G_s = self._law(s, m)
            rows = np.array([st == s for st in per_device])
            codes[rows] = code
            for i in np.flatnonzero(rows):  # each device's field (an MR damper's command) in its own range
                if code == Law.CONSTANT_FIELD:
                    Bconst[i] = law(s).field_of(self.constants(mdl.devices[i]))
                elif code == Law.SKYHOOK_ON_OFF:
                    Bon[i] = law(s).field_of(self.constants(mdl.devices[i]))
            if meas:
                Cq_s, Cv_s, Cz_s = vehicle_sensors(mdl, meas)
                blocks_q.append(Cq_s)
                blocks_v.append(Cv_s)
                blocks_z.append(Cz_s)
                blocks_G.append(np.where(rows[:, None], G_s, 0.0))
        if blocks_G:
            Cq, Cv, Cz, G = np.vstack(blocks_q), np.vstack(blocks_v), np.vstack(blocks_z), np.hstack(blocks_G)
        else:  # no sensors needed (passive and on-off laws): one dummy row the kernel never reads
            Cq, Cv, Cz = vehicle_sensors(mdl, ("body-velocity",))
            G = np.zeros((m, Cq.shape[0]))
        return codes, Bconst, Bon, k_lin, G, Cq, Cv, Cz

    def _kernel_arguments(self, dt: float) -> tuple:
        """Every engine argument after the road and before the start position, built once per simulation and
        step (Monte Carlo measures many roads of one step)."""
        key = (dt, *(getattr(self, f.name) for f in fields(self)))  # the objects themselves: no reused ids
        cached = getattr(self, "_args_cache", None)
        if cached is not None and cached[0][0] == dt and all(a is b for a, b in zip(cached[0][1:], key[1:])):
            return cached[1]
        if isinstance(self.strategy, Strategy):
            laws = self._object_arrays()
        else:
            codes, Bconst, Bon, k_lin, G, Cq, Cv, Cz = self._strategy_arrays()
            laws = LawArrays(codes, Bconst, Bon, k_lin, 1.0 if self.force_mode == "linear+u" else 0.0, G, Cq, Cv, Cz)
        args = engine_arguments(self.model, laws, self.material, self.inverse_method, self.inverse_options,
                                self.integrator, self.actuator, dt)
        self._args_cache = (key, args)
        return args

    def _prepared(self, road, right_road):
        """The road under every tire, its step, and every argument of the engine after the road."""
        if not isinstance(road, RoadProfile):
            raise InputError(f"the simulation needs a road (a RoadProfile), got {type(road).__name__}")
        dt = road.dt
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"road time step dt = {dt!r} s must be > 0")
        zg = np.ascontiguousarray(road_inputs(self.model, road, self.speed, right_road))
        if zg.shape[0] < 2 or not np.all(np.isfinite(zg)):
            raise InputError("the road profile needs at least two samples, every one finite")
        return zg, dt, self._kernel_arguments(dt) + (start_position(self.model, zg),)

    def _failure(self, status: KernelStatus, fail_step: int, fail_residual: float, dt: float) -> ConvergenceError:
        return ConvergenceError(
            f"{status.message} at t = {fail_step * dt:.6g} s (step {fail_step}): force residual {fail_residual:.4g} N "
            f"after {self.integrator.newton_max} iterations (tolerance {self.integrator.newton_tol:g} N); try a "
            "smaller dt or other parameters")

    def measure(self, road: RoadProfile | None = None, right_road: RoadProfile | None = None) -> dict:
        """The flat metrics of a run on ``road`` (and ``right_road``; default: this simulation's), for Monte
        Carlo: one compiled call does the run and every metric, so no time series crosses into Python (the
        same numbers as :attr:`VehicleResult.metrics` without ``corners``)."""
        if road is None:
            road, right_road = self.road, self.right_road
        zg, dt, args = self._prepared(road, right_road)
        mdl = self.model
        mp = metric_parameters(mdl.body_dofs, self.seat, self.actuator, self.counts_coil, mdl.devices)
        flat, corners, _, status, fail_k, fail_res = run_and_measure(
            zg, *args, mp, mdl.static_load, _wk_design(dt), _wk_design(dt, "We"))
        if status != 0:
            raise self._failure(KernelStatus(int(status)), int(fail_k), float(fail_res), dt)
        return {k: v for k, v in metrics_dict(mdl, flat, corners).items() if k != "corners"}

    def run(self) -> VehicleResult:
        """Integrate; raises :class:`ConvergenceError` (naming the time and residual) if Newton fails."""
        road = self.road
        zg, dt, args = self._prepared(road, self.right_road)
        mdl = self.model
        if run_vehicle not in _WARM:
            run_vehicle(zg[:2], *args)
            _WARM.add(run_vehicle)
        t0 = time.perf_counter()
        out = KernelRun.of(run_vehicle(zg, *args))
        elapsed = time.perf_counter() - t0
        if out.status is not KernelStatus.OK:
            raise self._failure(out.status, out.fail_step, out.fail_residual, dt)
        per = self.device_strategy_names()
        return VehicleResult(self.strategy_name, self.model, road.time_s, zg, out.q, out.v, out.a, out.field,
                             out.force, out.desired_force, int(out.iterations.sum()), elapsed, self.seat,
                             self.actuator, {"dt_s": dt, "road": road.description, "road_kind": road.kind,
                                             "speed_m_s": self.speed,
                                             **({"device_strategies": dict(zip(mdl.device_names, per))}
                                                if self.device_strategies else {})},
                             counts_coil=self.counts_coil)
