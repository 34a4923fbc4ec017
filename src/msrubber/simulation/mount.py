"""One MS-rubber mount and its controller alone, driven by a prescribed deflection history: what the FMU
and the C library's ``msr_mount_step`` compute (:mod:`msrubber.export`), by the engine's own pieces.

A vehicle run integrates the car and the device together (:mod:`msrubber.simulation.engine`). A host that
owns the car (CarMaker, Simulink, Modelica, Chrono) gives the device its deflection and rate at the end
of each step and the corner's measured outputs; this module steps the device along such a history with
the engine's law (:func:`~msrubber.simulation.engine._law_command`), inverse model
(:func:`~msrubber.simulation.engine._inverse_command`) and actuator
(:func:`~msrubber.simulation.engine._actuate`), so that the exported component and the package have one
definition of each.

Step k (from t_{k-1} to t_k) reads, as the engine does, the measured outputs of step k-1 and a predicted
deflection ``d_pred = d_{k-1} + dt r_{k-1} + dt^2/2 a_{k-1}`` for the inverse model (``a`` the deflection's
Newmark acceleration, ``a_k = 4/dt^2 (d_k - d_{k-1} - dt r_{k-1}) - a_{k-1}`` from 0 at rest; ``predictor
= 1``: the acceleration left out, for hosts whose rates do not follow Newmark's relations), then the
device's force at the given ``d_k`` and the field of the step.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._numba import njit
from ..control.laws import SENSORS, Law, corner_law
from ..exceptions import InputError
from ..inverse.kernels import PATH_ROWS, field_table
from ..inverse.solver import InverseOptions, _method_code
from ..materials.kernels import field_dependent, maxwell_coefficients, step_params_into
from ..vehicle.device import EQ30_MODULUS
from .engine import N_DEVICE_PARAMS, _actuate, _inverse_command, _law_command

__all__ = ["mount_path", "mount_history", "MountHistory", "PREDICTORS", "SENSORS"]

#: the predictor of the inverse model's deflection: 0 Newmark's (the engine's), 1 without the acceleration
PREDICTORS = ("newmark", "rate")
_CONSTANT = int(Law.CONSTANT_FIELD)
_FORCE = int(Law.SEMI_ACTIVE_FORCE)


class MountHistory(NamedTuple):
    """The device's outputs along a history (one row per sample; sample 0 is the start at rest)."""

    force: np.ndarray  #: the device's force on the body, parallel spring and damper included [N]
    rubber_force: np.ndarray  #: the rubber's force alone [N] (simulate's ``rubber_force_N``)
    field: np.ndarray  #: the applied field [T]
    desired_force: np.ndarray  #: the desired force [N] (NaN without one)


@njit(cache=True, nogil=True, error_model="numpy")
def mount_path(deflection, rate, y, dt, code, B_const, B_on, klin, mode, G, p, Gm, eta, exact, state0, sd, Af, kp, cp,
               B_lo, B_hi, inv_method, inv_tol, inv_grid, tau_B, slew, predictor):
    """The device along ``deflection[k]`` [m], ``rate[k]`` [m/s] and the measured outputs ``y[k]`` (the order
    of :data:`~msrubber.control.laws.SENSORS`) at ``t = k dt`` [s], from rest at sample 0 (the material
    at ``state0``, unstrained). ``code`` is the law (:class:`~msrubber.control.laws.Law`, not ACTIVE),
    ``B_const``/``B_on`` its fields [T], ``G`` (1 x 4) its gain on ``y``, ``klin`` [N/m] and ``mode`` (1:
    ``linear+u``) the desired force; ``sd`` [1/m], ``Af`` [m^2], ``kp`` [N/m], ``cp`` [N s/m] the device.
    Returns ``(force, rubber_force, field, desired_force)``."""
    n = deflection.shape[0]
    force = np.zeros(n)
    rubber = np.zeros(n)
    field = np.zeros(n)
    desired = np.full((n, 1), np.nan)
    decay, gain_m = maxwell_coefficients(Gm, eta, dt, exact)
    cur = state0.reshape(1, -1).copy()
    trial = cur.copy()
    probe = cur.copy()
    table = field_table(B_lo, B_hi, inv_tol, inv_grid, p) if code == _FORCE else np.empty((0, 5))
    inv_work = np.empty(max(inv_grid, 2) + PATH_ROWS)
    # the engine's arrays for one device: its deflection is q[0] and its body velocity v[1]
    L = np.array([[1.0, 0.0]])
    Bd = np.array([[0.0, 1.0]])
    Q = np.zeros((n, 2))
    V = np.zeros((n, 2))
    kinds = np.zeros(1, dtype=np.int64)
    dpar = np.zeros((1, N_DEVICE_PARAMS))  # unused for an MS-rubber device (its kind, 0)
    Bconst = np.array([B_const])
    Bon = np.array([B_on])
    kl = np.array([klin])
    sdv = np.array([sd])
    Afv = np.array([Af])
    delta = np.zeros(1)
    B_prev = np.array([-1.0])
    B_act = B_const if code == _CONSTANT else 0.0
    field[0] = B_act
    force[0] = kp * deflection[0] + cp * rate[0]
    lag = np.exp(-dt / tau_B) if tau_B > 0.0 else 0.0
    acc = 0.0
    B_fp = np.nan
    mu = tf = gh = 0.0
    ysz = y.shape[1]
    for k in range(n):
        Q[k, 0] = deflection[k]
        V[k, 0] = rate[k]
        V[k, 1] = y[k, 2]
    for k in range(1, n):
        pred = deflection[k - 1] + dt * rate[k - 1]
        if predictor == 0:
            pred += 0.5 * dt * dt * acc
        delta[0] = pred
        yk = y[k - 1, :ysz].copy()
        B, held = _law_command(k, 0, code, Bconst, Bon, B_lo, kl, mode, G, L, Bd, Q, V, yk, desired, delta, kinds,
                               dpar, False, 2)
        if not held:
            B = _inverse_command(0, B, delta, cur, probe, sdv, Afv, B_lo, B_hi, B_prev, p, decay, gain_m, inv_method,
                                 inv_tol, inv_grid, table, inv_work, kinds, dpar, dt, False)
        B = _actuate(B, B_act, lag, slew, dt)
        B_act = B
        B_prev[0] = B
        if B != B_fp:
            mu, tf, gh = field_dependent(p, B)
            B_fp = B
        stress, _ = step_params_into(cur[0], deflection[k] * sd, mu, tf, gh, decay, gain_m, trial[0])
        rubber[k] = Af * stress
        force[k] = rubber[k] + kp * deflection[k] + cp * rate[k]
        field[k] = B
        acc = 4.0 / (dt * dt) * (deflection[k] - deflection[k - 1] - dt * rate[k - 1]) - acc
        cur, trial = trial, cur
    return force, rubber, field, desired[:, 0]


def mount_history(material, device, law_name: str, constants, deflection, rate, y, dt: float, *,
                  force_mode: str = "linear+u", inverse_method: str = "robust", inverse_options=None, tau_B: float = 0.0,
                  slew: float = 0.0, predictor: str = "newmark", k_lin: float | None = None) -> MountHistory:
    """:func:`mount_path` for an MS-rubber ``material`` (Maxwell), an
    :class:`~msrubber.vehicle.device.MSRubberDevice` and a law of the table by name with its
    :class:`~msrubber.control.laws.LawConstants`; ``y`` has a column per :data:`SENSORS` name."""
    if predictor not in PREDICTORS:
        raise InputError(f"predictor = {predictor!r}; choose {' or '.join(PREDICTORS)}")
    code, B_field, gain = corner_law(law_name, constants)
    opts = inverse_options or InverseOptions()
    p, Gm, eta, exact = material.kernel_arguments
    f = np.ascontiguousarray
    kl = device.linear_stiffness(EQ30_MODULUS) if k_lin is None else float(k_lin)
    out = mount_path(f(deflection, dtype=float), f(rate, dtype=float), f(y, dtype=float), float(dt), int(code),
                     B_field, B_field, kl, 1.0 if force_mode == "linear+u" else 0.0, gain.reshape(1, -1), p, Gm, eta,
                     exact, np.array(material.initial_state().vector), device.strain_per_deflection,
                     device.force_per_stress, device.parallel_stiffness, device.damping, float(opts.B_lower),
                     float(opts.B_upper), _method_code(inverse_method), float(opts.tol), int(opts.n_grid), float(tau_B),
                     float(slew), PREDICTORS.index(predictor))
    return MountHistory(*out)
