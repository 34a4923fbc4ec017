"""The paper's quarter car under a strategy object: a front end of the one engine (:mod:`.engine`).

>>> from msrubber.simulation import Simulation
>>> from msrubber.roads import bump_road
>>> from msrubber.control.strategies import ConstantField
>>> res = Simulation(strategy=ConstantField(0.0), road=bump_road(duration=0.5)).run()
>>> sorted(res.rms)
['body_acceleration', 'dynamic_tire_load', 'suspension_deflection', 'tire_deflection', 'weighted_body_acceleration']
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._io import atomic_write_text
from ..control.strategies import ActiveForce, Strategy
from ..exceptions import ConvergenceError, InputError
from ..inverse.solver import InverseOptions, _method_code
from ..materials.model import MSRubber
from ..parameter_sets import DEFAULT_MAXWELL, get_parameter_set
from ..roads import RoadProfile
from ..vehicle import WANG2021_DEVICE, WANG2021_QUARTER_CAR, MSRubberDevice, QuarterCarParameters
from ..vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from ..vehicle.comfort import _wk_design
from ..vehicle.model import VehicleModel, quarter_vehicle
from .engine import KernelRun, KernelStatus, run_and_measure, run_vehicle
from .metrics import metric_parameters, metrics_dict, run_metrics
from .options import IntegratorOptions
from .vehicle import LawArrays, engine_arguments, start_position

__all__ = ["IntegratorOptions", "Simulation", "SimulationResult", "TIME_SERIES_COLUMNS", "METRICS"]

TIME_SERIES_COLUMNS = ("time_s", "road_m", "body_acceleration_m_s2", "suspension_deflection_m", "tire_deflection_m",
                       "field_T", "rubber_force_N", "desired_force_N")
METRICS = ("body_acceleration", "suspension_deflection", "tire_deflection")


@dataclass(frozen=True)
class SimulationResult:
    """Time series and metrics of one simulation (SI units; columns of :data:`TIME_SERIES_COLUMNS`)."""

    strategy: str
    time_s: np.ndarray
    road_m: np.ndarray
    body_acceleration: np.ndarray
    suspension_deflection: np.ndarray
    tire_deflection: np.ndarray
    field_T: np.ndarray
    rubber_force: np.ndarray
    desired_force: np.ndarray
    newton_iterations: int
    compute_time_s: float
    road_kind: str = ""
    meta: dict = field(default_factory=dict)
    model: VehicleModel | None = None  #: the quarter car as the engine ran it (q = [z_s, z_t])
    q: np.ndarray | None = None  #: displacements [z_s, z_t] [m]
    a: np.ndarray | None = None  #: accelerations [m/s^2]

    @functools.cached_property
    def metrics(self) -> dict[str, float]:
        """Every metric of the run (:mod:`msrubber.simulation.metrics`; a quarter car has no rotations or
        seat of its own), computed once, by the same compiled function as Monte Carlo uses."""
        dt = float(self.time_s[1] - self.time_s[0])
        model, q, a = self.model, self.q, self.a
        if model is None or q is None or a is None:  # a result built from its series: the quarter car's q and a
            car = self.meta.get("car") or {"k_t": WANG2021_QUARTER_CAR.k_t, "m_s": WANG2021_QUARTER_CAR.m_s,
                                           "m_t": WANG2021_QUARTER_CAR.m_t}
            model = quarter_vehicle(car["m_s"], car["m_t"], car["k_t"])
            wheel = self.tire_deflection + self.road_m
            q = np.column_stack([self.suspension_deflection + wheel, wheel])
            a = np.column_stack([self.body_acceleration, np.zeros_like(self.body_acceleration)])
        act = self.meta.get("actuator_model") or IDEAL_ACTUATOR
        mp = metric_parameters(model.body_dofs, (0.0, 0.0), act, counts=self.strategy != "active")
        f = np.ascontiguousarray
        flat, corners = run_metrics(f(q), f(a), f(self.field_T.reshape(-1, 1)), f(self.road_m.reshape(-1, 1)), dt,
                                    model.L, model.T, model.k_tire, model.static_load, mp, _wk_design(dt),
                                    _wk_design(dt, "We"))
        return {k: v for k, v in metrics_dict(model, flat, corners).items() if k != "corners"}

    @property
    def rms(self) -> dict[str, float]:
        """RMS over the whole record (Tables 1-2), plus the ISO 2631-1 Wk-weighted body acceleration
        [m/s^2] and the dynamic tire load relative to the static wheel load [-]."""
        return rms_of(self.metrics)

    @property
    def vdv(self) -> float:
        """Vibration dose value of the Wk-weighted body acceleration [m/s^1.75]."""
        return self.metrics["vdv"]

    @property
    def coil_energy(self) -> float:
        """Energy of the field coil over the record [J] (:class:`~msrubber.vehicle.actuator.FieldActuator`)."""
        return self.metrics["coil_energy_J"]

    @property
    def peak(self) -> dict[str, float]:
        """Largest absolute value over the record."""
        return {m: self.metrics[f"peak_{m}"] for m in METRICS}

    def columns(self) -> dict[str, np.ndarray]:
        return dict(zip(TIME_SERIES_COLUMNS, (self.time_s, self.road_m, self.body_acceleration,
                                              self.suspension_deflection, self.tire_deflection, self.field_T,
                                              self.rubber_force, self.desired_force)))

    def to_csv(self, path) -> None:
        """Write the time series (atomically)."""
        cols = self.columns()
        lines = [",".join(cols)]
        arr = np.column_stack(list(cols.values()))
        lines += [",".join(repr(float(v)) for v in row) for row in arr]
        atomic_write_text(path, "\n".join(lines) + "\n")

    def summary(self) -> str:
        """A few lines for the terminal (``msrubber simulate``)."""
        d = self.to_dict()
        lines = [f"{self.strategy} on {self.road_kind} ({self.meta.get('road', '')}), {d['steps']} steps of "
                 f"{self.meta.get('dt_s', float('nan')):g} s in {d['compute_time_s']:.3f} s, {d['newton_iterations']} "
                 "Newton iterations"]
        lines += [f"  {m:22s} RMS {d['rms'][m]:.5g}  peak {d['peak'][m]:.5g}" for m in METRICS]
        lines.append(f"  Wk-weighted body acceleration {d['rms'].get('weighted_body_acceleration', float('nan')):.5g} "
                     f"m/s2, VDV {d['vdv']:.5g} m/s^1.75, dynamic tire load "
                     f"{d['rms'].get('dynamic_tire_load', float('nan')):.4g}, coil energy {d['coil_energy_J']:.4g} J")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        duration = float(self.time_s[-1] - self.time_s[0])
        meta = {k: v for k, v in self.meta.items() if k != "actuator_model"}
        return {"strategy": self.strategy, "rms": self.rms, "peak": self.peak, "vdv": self.vdv,
                "coil_energy_J": self.coil_energy, "mean_coil_power_W": self.coil_energy / duration,
                "compute_time_s": self.compute_time_s, "newton_iterations": self.newton_iterations,
                "steps": int(self.time_s.size - 1), **meta}


def rms_of(metrics: dict) -> dict[str, float]:
    """The ``rms`` mapping of ``simulate --json`` from a metrics mapping."""
    keys = METRICS + ("weighted_body_acceleration", "dynamic_tire_load")
    return {k: metrics[k] for k in keys if math.isfinite(metrics[k])}


#: kernels that have been called once in this process (compiled, or loaded from the cache)
_WARM: set = set()


@dataclass
class Simulation:
    """Quarter car with an MS-rubber suspension (or an ideal active one), on a road, under a strategy.

    Parameters
    ----------
    strategy : Strategy
        How the field (or, for :class:`ActiveForce`, the force) is chosen.
    road : RoadProfile, optional
        Elevation at ``t = k dt``; its step is the integration step. May be left out when every run
        gives its road to :meth:`measure` (Monte Carlo).
    material : MSRubber, optional
        Maxwell-type MS-rubber model (default: the paper's round-3 parameters).
    car : QuarterCarParameters
        Masses and tire stiffness (the suspension stiffness of the car is used only by the active case).
    device : MSRubberDevice
        Layers, parallel spring and damper.
    inverse_method : {"robust", "bisection"}
        Inverse model of the semi-active force strategy.
    inverse_options : InverseOptions
        Field bounds [0, 0.83] T, tolerance, grid.
    integrator : IntegratorOptions
    actuator : FieldActuator
        Lag and slew limit of the field, and the coil-power model (default: the paper's ideal field).
    """

    strategy: Strategy
    road: RoadProfile | None = None
    material: MSRubber | None = None
    car: QuarterCarParameters = WANG2021_QUARTER_CAR
    device: MSRubberDevice = WANG2021_DEVICE
    inverse_method: str = "robust"
    inverse_options: InverseOptions = field(default_factory=InverseOptions)
    integrator: IntegratorOptions = field(default_factory=IntegratorOptions)
    actuator: FieldActuator = IDEAL_ACTUATOR

    def __post_init__(self):
        if self.material is None:
            self.material = MSRubber(get_parameter_set(DEFAULT_MAXWELL))
        if self.material.viscoelastic != "maxwell":
            raise InputError("the vehicle simulation needs the Maxwell model (use prony_approximation for a fractional element)")
        if not isinstance(self.strategy, Strategy):
            raise InputError(f"strategy must be a Strategy, got {type(self.strategy).__name__}")
        _method_code(self.inverse_method)

    @staticmethod
    def _road_samples(road: RoadProfile | None):
        if not isinstance(road, RoadProfile):
            raise InputError(f"the simulation needs a road (a RoadProfile), got {type(road).__name__}")
        zg = np.ascontiguousarray(road.elevation_m, dtype=float)
        if zg.size < 2 or not np.all(np.isfinite(zg)):
            raise InputError("the road profile needs at least two finite samples")
        dt = road.dt
        if not (dt > 0 and math.isfinite(dt)):
            raise InputError(f"road time step dt = {dt!r} s must be > 0")
        return zg, dt

    def _model(self) -> VehicleModel:
        """The quarter car in the engine's form (q = [z_s, z_t]); for the active law the suspension is the
        strategy's linear spring and the car's damper."""
        device = self.device
        if isinstance(self.strategy, ActiveForce):
            device = dataclasses.replace(device, parallel_stiffness=float(self.strategy.suspension_stiffness),
                                         damping=float(self.car.c_s))
        return quarter_vehicle(self.car.m_s, self.car.m_t, self.car.k_t, device, source=self.car.source)

    def _laws(self) -> LawArrays:
        """The strategy as the engine's law arrays. Its gain row ``Kc`` is over the extended state
        ``x = [z_s - z_t, z_t - z_g, dz_s/dt, dz_t/dt]`` (Eq. 26), one output ``y = Kc x`` with gain 1."""
        opts = self.inverse_options
        code, sp, Kc = self.strategy.kernel_spec(opts.B_lower, opts.B_upper)
        Kc = np.asarray(Kc, dtype=float)
        Cq = np.array([[Kc[0], Kc[1] - Kc[0]]])
        Cv = np.array([[Kc[2], Kc[3]]])
        Cz = np.array([[-Kc[1]]])
        return LawArrays(np.array([int(code)]), np.array([sp[0]]), np.array([sp[1]]), np.array([sp[4]]), float(sp[5]),
                         np.ones((1, 1)), Cq, Cv, Cz)

    def _kernel_arguments(self, dt: float) -> tuple:
        """The quarter car, its law arrays and every engine argument after the road (built once per
        simulation and step)."""
        key = (dt, id(self.strategy), id(self.material), id(self.car), id(self.device), self.inverse_method,
               id(self.inverse_options), id(self.integrator), id(self.actuator))
        cached = getattr(self, "_args_cache", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        model = self._model()
        args = engine_arguments(model, self._laws(), self.material, self.inverse_method, self.inverse_options,
                                self.integrator, self.actuator, dt)
        self._args_cache = (key, (model, args))
        return model, args

    def _failure(self, fail_k, fail_res, dt) -> ConvergenceError:
        integ = self.integrator
        return ConvergenceError(
            f"Newton did not converge at t = {fail_k * dt:.6g} s (step {fail_k}): residual {fail_res:.4g} N after "
            f"{integ.newton_max} iterations (tolerance {integ.newton_tol:g} N); try a smaller dt or other parameters")

    def measure(self, road: RoadProfile | None = None) -> dict[str, float]:
        """The metrics of a run on ``road`` (default: this simulation's road), without time series.

        One compiled call does the simulation and every metric (:mod:`msrubber.simulation.metrics`, the
        same numbers as :attr:`SimulationResult.metrics`); Monte Carlo calls this once per road.
        """
        zg, dt = self._road_samples(road if road is not None else self.road)
        model, args = self._kernel_arguments(dt)
        zg2 = zg.reshape(-1, 1)
        mp = metric_parameters(model.body_dofs, (0.0, 0.0), self.actuator,
                               counts=not isinstance(self.strategy, ActiveForce))
        flat, corners, _, status, fail_k, fail_res = run_and_measure(
            zg2, *args, start_position(model, zg2), mp, model.static_load, _wk_design(dt), _wk_design(dt, "We"))
        if status != 0:
            raise self._failure(fail_k, fail_res, dt)
        return {k: v for k, v in metrics_dict(model, flat, corners).items() if k != "corners"}

    def run(self) -> SimulationResult:
        """Integrate; raises :class:`ConvergenceError` (naming the time and residual) if Newton fails."""
        road = self.road
        zg, dt = self._road_samples(road)
        model, args = self._kernel_arguments(dt)
        zg2 = zg.reshape(-1, 1)
        q0 = start_position(model, zg2)
        if run_vehicle not in _WARM:  # compile (or load from the cache) outside the timed run
            run_vehicle(zg2[:2], *args, q0)
            _WARM.add(run_vehicle)
        t0 = time.perf_counter()
        out = KernelRun.of(run_vehicle(zg2, *args, q0))
        elapsed = time.perf_counter() - t0
        if out.status is not KernelStatus.OK:
            raise self._failure(out.fail_step, out.fail_residual, dt)
        Q = out.q
        return SimulationResult(
            strategy=self.strategy.name, time_s=road.time_s, road_m=zg, body_acceleration=out.a[:, 0],
            suspension_deflection=Q @ model.L[0], tire_deflection=Q @ model.T[0] - zg, field_T=out.field[:, 0],
            rubber_force=out.force[:, 0], desired_force=out.desired_force[:, 0],
            newton_iterations=int(out.iterations.sum()), compute_time_s=elapsed, road_kind=road.kind,
            meta={"dt_s": dt, "road": road.description, "actuator": {"tau_B_s": self.actuator.tau_B,
                  "slew_rate_T_s": self.actuator.slew_rate}, "actuator_model": self.actuator,
                  "car": {"k_t": self.car.k_t, "m_s": self.car.m_s, "m_t": self.car.m_t}},
            model=model, q=Q, a=out.a)
