"""One object that combines material, vehicle, device, strategy, road and integrator.

>>> from msrubber.simulation import Simulation
>>> from msrubber.roads import bump_road
>>> from msrubber.control.strategies import ConstantField
>>> res = Simulation(strategy=ConstantField(0.0), road=bump_road(duration=0.5)).run()
>>> sorted(res.rms)
['body_acceleration', 'suspension_deflection', 'tire_deflection']
"""

from __future__ import annotations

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
from .simulation_kernel import run_quarter_car
from .vehicle import WANG2021_DEVICE, WANG2021_QUARTER_CAR, MSRubberDevice, QuarterCarParameters
from .vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from .vehicle.comfort import dynamic_tire_load, vdv, weighted_rms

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

    @property
    def rms(self) -> dict[str, float]:
        """RMS over the whole record (Tables 1-2), plus the ISO 2631-1 Wk-weighted body acceleration
        [m/s^2] and the dynamic tire load relative to the static wheel load [-]."""
        out = {m: float(np.sqrt(np.mean(getattr(self, m) ** 2))) for m in METRICS}
        dt = float(self.time_s[1] - self.time_s[0])
        out["weighted_body_acceleration"] = weighted_rms(self.body_acceleration, dt)
        car = self.meta.get("car")
        if car is not None:
            out["dynamic_tire_load"] = dynamic_tire_load(self.tire_deflection, car["k_t"], car["m_s"], car["m_t"])
        return out

    @property
    def vdv(self) -> float:
        """Vibration dose value of the Wk-weighted body acceleration [m/s^1.75]."""
        return vdv(self.body_acceleration, float(self.time_s[1] - self.time_s[0]))

    @property
    def coil_energy(self) -> float:
        """Energy of the field coil over the record [J] (:class:`~msrubber.vehicle.actuator.FieldActuator`)."""
        act = self.meta.get("actuator_model")
        if act is None or self.strategy == "active":
            return 0.0
        return act.energy(self.field_T, float(self.time_s[1] - self.time_s[0]))

    @property
    def peak(self) -> dict[str, float]:
        """Largest absolute value over the record."""
        return {m: float(np.max(np.abs(getattr(self, m)))) for m in METRICS}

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

    def to_dict(self) -> dict:
        duration = float(self.time_s[-1] - self.time_s[0])
        meta = {k: v for k, v in self.meta.items() if k != "actuator_model"}
        return {"strategy": self.strategy, "rms": self.rms, "peak": self.peak, "vdv": self.vdv,
                "coil_energy_J": self.coil_energy, "mean_coil_power_W": self.coil_energy / duration,
                "compute_time_s": self.compute_time_s, "newton_iterations": self.newton_iterations,
                "steps": int(self.time_s.size - 1), **meta}


@dataclass
class Simulation:
    """Quarter car with an MS-rubber suspension (or an ideal active one), on a road, under a strategy.

    Parameters
    ----------
    strategy : Strategy
        How the field (or, for :class:`ActiveForce`, the force) is chosen.
    road : RoadProfile
        Elevation at ``t = k dt``; its step is the integration step.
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
    road: RoadProfile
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

    def run(self) -> SimulationResult:
        """Integrate; raises :class:`ConvergenceError` (naming the time and residual) if Newton fails."""
        road = self.road
        zg = np.ascontiguousarray(road.elevation_m, dtype=float)
        if zg.size < 2 or not np.all(np.isfinite(zg)):
            raise InputError("the road profile needs at least two finite samples")
        dt = road.dt
        if not (dt > 0 and math.isfinite(dt)):
            raise InputError(f"road time step dt = {dt!r} s must be > 0")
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
        args = (zg, dt, veh, code, sp, np.ascontiguousarray(Kc, dtype=float), p, G, eta, exact, state0,
                _method_code(self.inverse_method), opts.tol, int(opts.n_grid), integ.newton_tol, int(integ.newton_max),
                integ.tangent == "fd", bool(integ.paper_start), float(self.actuator.tau_B), self.actuator.kernel_slew)
        run_quarter_car(zg[:2], *args[1:])  # compile (or load from cache) outside the timed run
        t0 = time.perf_counter()
        Q, V, A, B, Fr, Fd, iters, status, fail_k, fail_res = run_quarter_car(*args)
        elapsed = time.perf_counter() - t0
        if status != 0:
            raise ConvergenceError(
                f"Newton did not converge at t = {fail_k * dt:.6g} s (step {fail_k}): residual {fail_res:.4g} N after "
                f"{integ.newton_max} iterations (tolerance {integ.newton_tol:g} N); try a smaller dt or other parameters")
        body_acc = A[:, 0] + A[:, 1]
        return SimulationResult(
            strategy=self.strategy.name, time_s=road.time_s, road_m=zg, body_acceleration=body_acc,
            suspension_deflection=Q[:, 1], tire_deflection=Q[:, 0] - zg, field_T=B, rubber_force=Fr,
            desired_force=Fd, newton_iterations=int(iters.sum()), compute_time_s=elapsed, road_kind=road.kind,
            meta={"dt_s": dt, "road": road.description, "actuator": {"tau_B_s": self.actuator.tau_B,
                  "slew_rate_T_s": self.actuator.slew_rate}, "actuator_model": self.actuator,
                  "car": {"k_t": self.car.k_t, "m_s": self.car.m_s, "m_t": self.car.m_t}},
        )
