"""One object that combines material, vehicle, device, strategy, road and integrator.

>>> from msrubber.simulation import Simulation
>>> from msrubber.roads import bump_road
>>> from msrubber.control.strategies import ConstantField
>>> res = Simulation(strategy=ConstantField(0.0), road=bump_road(duration=0.5)).run()
>>> sorted(res.rms)
['body_acceleration', 'suspension_deflection', 'tire_deflection']
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .control.strategies import ActiveForce, Strategy
from .exceptions import ConvergenceError, InputError
from .inverse.solver import InverseOptions, _method_code
from .materials.model import MSRubber
from .parameter_sets import DEFAULT_MAXWELL, get_parameter_set
from .roads import RoadProfile
from .simulation_kernel import METRIC_LAYOUT, run_metrics, run_quarter_car, simulate_metrics
from .vehicle import WANG2021_DEVICE, WANG2021_QUARTER_CAR, MSRubberDevice, QuarterCarParameters
from .vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from .vehicle.comfort import _wk_design

__all__ = ["IntegratorOptions", "Simulation", "SimulationResult", "TIME_SERIES_COLUMNS", "METRICS"]

TIME_SERIES_COLUMNS = ("time_s", "road_m", "body_acceleration_m_s2", "suspension_deflection_m", "tire_deflection_m",
                       "field_T", "rubber_force_N", "desired_force_N")
METRICS = ("body_acceleration", "suspension_deflection", "tire_deflection")


@dataclass(frozen=True)
class IntegratorOptions:
    """Newmark average acceleration with Newton (Eqs. 39-47).

    Attributes
    ----------
    newton_tol : float
        Residual tolerance [N] (the paper: 1e-3 N).
    newton_max : int
        Newton iterations per step before :class:`~msrubber.exceptions.ConvergenceError`.
    tangent : {"analytic", "fd"}
        Rubber tangent from the material kernel, or by finite differences (the paper's choice).
    paper_start : bool
        Use Eq. (39) (equilibrium with the new load and the old state) as the start acceleration of each
        step instead of the converged acceleration of the previous step (docs S2).
    """

    newton_tol: float = 1e-3
    newton_max: int = 30
    tangent: str = "analytic"
    paper_start: bool = False

    def __post_init__(self):
        if not (self.newton_tol > 0 and math.isfinite(self.newton_tol)):
            raise InputError(f"newton_tol = {self.newton_tol!r} N must be > 0")
        if int(self.newton_max) < 1:
            raise InputError(f"newton_max = {self.newton_max!r} must be >= 1")
        if self.tangent not in ("analytic", "fd"):
            raise InputError(f"tangent = {self.tangent!r}; choose 'analytic' or 'fd'")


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

    @functools.cached_property
    def metrics(self) -> dict[str, float]:
        """Every metric of the run (keys of :data:`~msrubber.simulation_kernel.METRIC_LAYOUT`), computed
        once, by the same compiled function as Monte Carlo uses."""
        dt = float(self.time_s[1] - self.time_s[0])
        car = self.meta.get("car") or {"k_t": math.nan, "m_s": 1.0, "m_t": 1.0}
        act = self.meta.get("actuator_model") or IDEAL_ACTUATOR
        mp = _metric_parameters(car["k_t"], car["m_s"], car["m_t"], act, counts=self.strategy != "active")
        values = run_metrics(np.ascontiguousarray(self.body_acceleration), np.ascontiguousarray(self.suspension_deflection),
                             np.ascontiguousarray(self.tire_deflection), np.ascontiguousarray(self.field_T), dt, mp,
                             *_wk_design(dt))
        return dict(zip(METRIC_LAYOUT, (float(v) for v in values)))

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
        from ._io import atomic_write_text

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


def _metric_parameters(k_t, m_s, m_t, actuator: FieldActuator, counts: bool) -> np.ndarray:
    """The ``mp`` vector of :func:`~msrubber.simulation_kernel.run_metrics`."""
    return np.array([k_t, m_s, m_t, actuator.resistance, actuator.tesla_per_ampere, 1.0 if counts else 0.0])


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

    def _kernel_arguments(self, dt: float) -> tuple:
        """Every argument of the compiled run after the road samples (built once per simulation)."""
        key = (dt, id(self.strategy), id(self.material), id(self.car), id(self.device), self.inverse_method,
               id(self.inverse_options), id(self.integrator), id(self.actuator))
        cached = getattr(self, "_args_cache", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        active = isinstance(self.strategy, ActiveForce)
        ks = self.strategy.suspension_stiffness if active else self.device.parallel_stiffness
        cs = self.car.c_s if active else self.device.damping
        veh = np.array([self.car.m_s, self.car.m_t, ks, cs, self.car.k_t, self.device.force_per_stress,
                        self.device.strain_per_deflection])
        opts = self.inverse_options
        code, sp, Kc = self.strategy.kernel_spec(opts.B_lower, opts.B_upper)
        p, G, eta, exact = self.material.kernel_arguments
        state0 = np.array(self.material.initial_state().vector)
        integ = self.integrator
        args = (dt, veh, code, sp, np.ascontiguousarray(Kc, dtype=float), p, G, eta, exact, state0,
                _method_code(self.inverse_method), opts.tol, int(opts.n_grid), integ.newton_tol, int(integ.newton_max),
                integ.tangent == "fd", bool(integ.paper_start), float(self.actuator.tau_B), self.actuator.kernel_slew)
        self._args_cache = (key, args)
        return args

    def _failure(self, fail_k, fail_res, dt) -> ConvergenceError:
        integ = self.integrator
        return ConvergenceError(
            f"Newton did not converge at t = {fail_k * dt:.6g} s (step {fail_k}): residual {fail_res:.4g} N after "
            f"{integ.newton_max} iterations (tolerance {integ.newton_tol:g} N); try a smaller dt or other parameters")

    def measure(self, road: RoadProfile | None = None) -> dict[str, float]:
        """The metrics of a run on ``road`` (default: this simulation's road), without time series.

        One compiled call does the simulation and every metric (:data:`~msrubber.simulation_kernel.METRIC_LAYOUT`,
        the same numbers as :attr:`SimulationResult.metrics`); Monte Carlo calls this once per road.
        """
        zg, dt = self._road_samples(road if road is not None else self.road)
        args = self._kernel_arguments(dt)
        mp = _metric_parameters(self.car.k_t, self.car.m_s, self.car.m_t, self.actuator,
                                counts=not isinstance(self.strategy, ActiveForce))
        values, _, status, fail_k, fail_res = simulate_metrics(zg, *args, mp, *_wk_design(dt))
        if status != 0:
            raise self._failure(fail_k, fail_res, dt)
        return dict(zip(METRIC_LAYOUT, values.tolist()))

    def run(self) -> SimulationResult:
        """Integrate; raises :class:`ConvergenceError` (naming the time and residual) if Newton fails."""
        road = self.road
        zg, dt = self._road_samples(road)
        args = self._kernel_arguments(dt)
        integ = self.integrator
        if run_quarter_car not in _WARM:  # compile (or load from the cache) outside the timed run
            run_quarter_car(zg[:2], *args)
            _WARM.add(run_quarter_car)
        t0 = time.perf_counter()
        Q, V, A, B, Fr, Fd, iters, status, fail_k, fail_res = run_quarter_car(zg, *args)
        elapsed = time.perf_counter() - t0
        if status != 0:
            raise self._failure(fail_k, fail_res, dt)
        body_acc = A[:, 0] + A[:, 1]
        return SimulationResult(
            strategy=self.strategy.name, time_s=road.time_s, road_m=zg, body_acceleration=body_acc,
            suspension_deflection=Q[:, 1], tire_deflection=Q[:, 0] - zg, field_T=B, rubber_force=Fr,
            desired_force=Fd, newton_iterations=int(iters.sum()), compute_time_s=elapsed, road_kind=road.kind,
            meta={"dt_s": dt, "road": road.description, "actuator": {"tau_B_s": self.actuator.tau_B,
                  "slew_rate_T_s": self.actuator.slew_rate}, "actuator_model": self.actuator,
                  "car": {"k_t": self.car.k_t, "m_s": self.car.m_s, "m_t": self.car.m_t}},
        )
