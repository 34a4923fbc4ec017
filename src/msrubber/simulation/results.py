"""The one result type of a simulation, for every vehicle (:class:`VehicleResult`).

Every per-device series is an array of shape (steps, devices): one column per corner, also for the
quarter car's one corner (``res.suspension_deflection[:, 0]``). The metrics are those of
:mod:`msrubber.simulation.metrics`, computed once, by the same compiled function as Monte Carlo uses.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .._io import atomic_write_text
from ..vehicle.actuator import IDEAL_ACTUATOR, FieldActuator
from ..vehicle.comfort import _wk_design
from ..vehicle.device import DeviceKind
from ..vehicle.model import VehicleModel
from .metrics import metric_parameters, metrics_dict, run_metrics

__all__ = ["VehicleResult", "METRICS", "TIME_SERIES_COLUMNS", "rms_of"]

#: the metrics of the paper's Tables 1-2 (RMS over the whole record)
METRICS = ("body_acceleration", "suspension_deflection", "tire_deflection")
#: the time-series columns of a one-corner vehicle (the paper's quarter car); a vehicle with several corners
#: has one column per corner and signal, ``<signal>_<corner>`` (:meth:`VehicleResult.columns`)
TIME_SERIES_COLUMNS = ("time_s", "road_m", "body_acceleration_m_s2", "suspension_deflection_m", "tire_deflection_m",
                       "field_T", "rubber_force_N", "desired_force_N")
#: the ``rms`` keys of a result (:attr:`VehicleResult.rms`), rotations added where the body has them
_RMS_KEYS = METRICS + ("weighted_body_acceleration", "weighted_seat_acceleration", "dynamic_tire_load")
_PEAK_KEYS = METRICS + ("dynamic_tire_load",)


def rms_of(metrics: dict) -> dict[str, float]:
    """The ``rms`` mapping of ``simulate --json`` from a metrics mapping (the finite values of the RMS
    metrics, with the pitch and roll accelerations where the mapping has them)."""
    keys = list(_RMS_KEYS)
    for name in ("pitch", "roll"):
        if f"{name}_acceleration" in metrics:
            keys += [f"{name}_acceleration", f"weighted_{name}_acceleration"]
    return {k: metrics[k] for k in keys if k in metrics and math.isfinite(metrics[k])}


@dataclass(frozen=True)
class VehicleResult:
    """Time series (SI units) of a run of any vehicle; ``corners`` maps a corner name to its column.

    ``q``, ``v``, ``a`` are (steps, degrees of freedom) [m, rad and their rates]; ``road_m`` (steps, tires)
    [m]; ``field_T`` (the field [T], or an MR damper's command [A or V]), ``device_force`` and
    ``desired_force`` [N] are (steps, devices). ``counts_coil`` is False for the ideal active law, whose
    actuator has no field coil.
    """

    strategy: str
    model: VehicleModel
    time_s: np.ndarray
    road_m: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    field_T: np.ndarray
    device_force: np.ndarray
    desired_force: np.ndarray
    newton_iterations: int
    compute_time_s: float
    seat: tuple = (0.0, 0.0)
    actuator: FieldActuator = IDEAL_ACTUATOR
    meta: dict = field(default_factory=dict)
    counts_coil: bool = True

    @property
    def dt(self) -> float:
        return float(self.time_s[1] - self.time_s[0])

    @property
    def corners(self) -> dict:
        return {name: i for i, name in enumerate(self.model.corner_names)}

    @property
    def body_acceleration(self) -> np.ndarray:
        """Vertical acceleration at the centre of mass [m/s^2]."""
        return self.a[:, self.model.body_dofs["heave"]]

    @property
    def pitch_acceleration(self) -> np.ndarray | None:
        """Pitch acceleration [rad/s^2] (nose up positive), or None."""
        i = self.model.body_dofs.get("pitch")
        return None if i is None else self.a[:, i]

    @property
    def roll_acceleration(self) -> np.ndarray | None:
        """Roll acceleration [rad/s^2] (left side up positive), or None."""
        i = self.model.body_dofs.get("roll")
        return None if i is None else self.a[:, i]

    @property
    def seat_acceleration(self) -> np.ndarray:
        """Vertical acceleration at the seat point (x, y) from the centre of mass [m/s^2]."""
        out = self.body_acceleration.copy()
        x, y = self.seat
        if self.pitch_acceleration is not None:
            out = out + x * self.pitch_acceleration
        if self.roll_acceleration is not None:
            out = out + y * self.roll_acceleration
        return out

    @property
    def suspension_deflection(self) -> np.ndarray:
        """Each device's deflection ``L_i q`` [m], (steps, devices)."""
        return self.q @ self.model.L.T

    @property
    def tire_deflection(self) -> np.ndarray:
        """Each corner's tire deflection ``T_i q - z_g`` [m], (steps, devices)."""
        return self.q @ self.model.T.T - self.road_m[:, :self.model.n_devices]

    @functools.cached_property
    def metrics(self) -> dict:
        """Every metric of the run (:mod:`msrubber.simulation.metrics`: the paper's names, rotations where the
        body has them, and ``corners``), by the same compiled function as Monte Carlo uses."""
        mdl, dt, f = self.model, self.dt, np.ascontiguousarray
        mp = metric_parameters(mdl.body_dofs, self.seat, self.actuator, self.counts_coil, mdl.devices)
        flat, corners = run_metrics(f(self.q), f(self.a), f(self.field_T), f(self.road_m), dt, mdl.L, mdl.T, mdl.k_tire,
                                    mdl.static_load, mp, _wk_design(dt), _wk_design(dt, "We"))
        return metrics_dict(mdl, flat, corners)

    def measure(self) -> dict:
        """The flat metrics of a Monte Carlo run (no per-corner mapping)."""
        return {k: v for k, v in self.metrics.items() if k != "corners"}

    @property
    def rms(self) -> dict[str, float]:
        """RMS over the whole record (Tables 1-2; over every corner, the root mean square of the corners'),
        the ISO 2631-1 Wk-weighted body and seat accelerations [m/s^2], the dynamic tire load relative to the
        static wheel load [-], and the pitch and roll accelerations where the body has them."""
        return rms_of(self.metrics)

    @property
    def peak(self) -> dict[str, float]:
        """Largest absolute value over the record (over every corner), with the rotations where the body has
        them."""
        mt = self.metrics
        keys = list(_PEAK_KEYS) + [f"{r}_acceleration" for r in ("pitch", "roll") if f"peak_{r}_acceleration" in mt]
        return {k: mt[f"peak_{k}"] for k in keys}

    @property
    def vdv(self) -> float:
        """Vibration dose value of the Wk-weighted seat acceleration (the body's on a quarter car)
        [m/s^1.75]."""
        return self.metrics["vdv"]

    @property
    def coil_energy(self) -> float:
        """Energy of the field coils over the record [J] (:class:`~msrubber.vehicle.actuator.FieldActuator`)."""
        return self.metrics["coil_energy_J"]

    def summary(self) -> str:
        """A few lines for the terminal (``msrubber simulate``)."""
        d = self.to_dict()
        lines = [f"{self.strategy} on {self.meta.get('road_kind', 'the road')} ({self.meta.get('road', '')}), "
                 f"{self.model.type} car, {d['steps']} steps of {self.dt:g} s in {d['compute_time_s']:.3f} s, "
                 f"{d['newton_iterations']} Newton iterations"]
        lines += [f"  {m:30s} RMS {v:.5g}" + (f"  peak {d['peak'][m]:.5g}" if m in d["peak"] else "")
                  for m, v in d["rms"].items()]
        lines.append(f"  VDV {d['vdv']:.5g} m/s^1.75, coil energy {d['coil_energy_J']:.4g} J")
        if len(d["corners"]) > 1:
            lines += [f"  {c:12s} " + "  ".join(f"{m} {v:.4g}" for m, v in dd["rms"].items())
                      for c, dd in d["corners"].items()]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The ``simulate --json`` object: ``strategy``, ``vehicle``, ``rms``, ``peak``, ``vdv``,
        ``vibration_total_value``, ``coil_energy_J``, ``mean_coil_power_W``, ``corners``, ``compute_time_s``,
        ``newton_iterations``, ``steps``, ``seat_m``, ``actuator``, the run's description (``dt_s``, ``road``,
        ``road_kind``, ``speed_m_s``) and, for a one-corner car, ``car`` (its masses and tire stiffness)."""
        mt = self.metrics
        duration = float(self.time_s[-1] - self.time_s[0])
        out = {"strategy": self.strategy, "vehicle": self.model.type, "rms": self.rms, "peak": self.peak,
               "vdv": mt["vdv"], "vibration_total_value": mt["vibration_total_value"],
               "coil_energy_J": mt["coil_energy_J"], "mean_coil_power_W": mt["coil_energy_J"] / duration,
               "corners": mt["corners"], "compute_time_s": self.compute_time_s,
               "newton_iterations": self.newton_iterations, "steps": int(self.time_s.size - 1),
               "seat_m": list(self.seat),
               "actuator": {"tau_B_s": self.actuator.tau_B, "slew_rate_T_s": self.actuator.slew_rate}}
        mdl = self.model
        if mdl.n_devices == 1 and mdl.n_dof == 2:
            wheel = int(np.argmax(mdl.T[0]))
            body = mdl.body_dofs["heave"]
            out["car"] = {"k_t": float(mdl.k_tire[0]), "m_s": float(mdl.M[body, body]),
                          "m_t": float(mdl.M[wheel, wheel])}
        return {**out, **self.meta}

    def columns(self) -> dict:
        """The time series by column name: :data:`TIME_SERIES_COLUMNS` for a one-corner car; else the body's
        accelerations and one column per corner and signal, ``<signal>_<corner>``. An MR damper's command is
        ``command_A`` or ``command_V`` (its unit) where an MS rubber's field is ``field_T``."""
        one = self.model.n_devices == 1
        cols = {"time_s": self.time_s}
        if not one:
            cols["body_acceleration_m_s2"] = self.body_acceleration
            if self.pitch_acceleration is not None:
                cols["pitch_acceleration_rad_s2"] = self.pitch_acceleration
            if self.roll_acceleration is not None:
                cols["roll_acceleration_rad_s2"] = self.roll_acceleration
            cols["seat_acceleration_m_s2"] = self.seat_acceleration
        sd, td = self.suspension_deflection, self.tire_deflection
        for name, i in self.corners.items():
            tail = "" if one else f"_{name}"
            cols[f"road_m{tail}"] = self.road_m[:, i]
            if one:
                cols["body_acceleration_m_s2"] = self.body_acceleration
            cols[f"suspension_deflection_m{tail}"] = sd[:, i]
            cols[f"tire_deflection_m{tail}"] = td[:, i]
            dev = self.model.devices[i]
            unit = "T" if dev.kind is DeviceKind.MS_RUBBER else dev.command_unit
            cols[f"{'field' if unit == 'T' else 'command'}_{unit}{tail}"] = self.field_T[:, i]
            force = "rubber_force_N" if one and dev.kind is DeviceKind.MS_RUBBER else "device_force_N"
            cols[f"{force}{tail}"] = self.device_force[:, i]
            cols[f"desired_force_N{tail}"] = self.desired_force[:, i]
        return cols

    def to_csv(self, path) -> None:
        """Write the time series (:meth:`columns`), atomically."""
        cols = self.columns()
        arr = np.column_stack(list(cols.values()))
        lines = [",".join(cols)] + [",".join(repr(float(v)) for v in row) for row in arr]
        atomic_write_text(path, "\n".join(lines) + "\n")
