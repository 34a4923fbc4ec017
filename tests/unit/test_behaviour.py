"""Behaviour that a wrong model would break, checked against the definitions, not against the code.

Each test reconstructs what the paper (or a standard) says from a simulation's outputs alone: the body
velocity from the body acceleration by the trapezoid rule (the average-acceleration Newmark relation,
exact for the integrator), the suspension-deflection rate and acceleration from the deflection by the
same relations, the rubber force from the material model at the device's strain. Literal numbers come
from the paper (Wang et al. 2021, Sec. 4.1, Eqs. 30, 31, 49).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from msrubber import MSRubber, get_parameter_set
from msrubber.control.strategies import make_strategy, paper_strategy
from msrubber.experiments.montecarlo import summarize
from msrubber.roads import bump_road, random_road
from msrubber.simulation import VehicleSimulation
from msrubber.vehicle import WANG2021_DEVICE
from msrubber.vehicle.actuator import FieldActuator

PAPER_K = (8945.9, 2952.2)  # Wang et al. (2021), Sec. 3.2: gain on (tire deflection, body velocity)
B_ON = 0.83  # the field range of the paper's rheometer [T]


def newmark_rates(q, dt):
    """Rate and acceleration of a displacement history under average-acceleration Newmark, from rest."""
    v = np.zeros_like(q)
    a = np.zeros_like(q)
    for k in range(1, q.size):
        a[k] = 4.0 / dt**2 * (q[k] - q[k - 1]) - 4.0 / dt * v[k - 1] - a[k - 1]
        v[k] = v[k - 1] + 0.5 * dt * (a[k - 1] + a[k])
    return v, a


def body_velocity(res):
    dt = res.time_s[1] - res.time_s[0]
    a = res.body_acceleration
    return np.concatenate([[0.0], np.cumsum(0.5 * dt * (a[1:] + a[:-1]))])


def skyhook_command(res):
    """Eq. (31) on the measurements of the previous step: B_on if dz_s/dt (z_s - z_t) > 0, else 0."""
    vs = body_velocity(res)
    x = res.suspension_deflection[:, 0]
    prod = vs[:-1] * x[:-1]
    return np.where(prod > 0, B_ON, 0.0), np.abs(prod)


def test_skyhook_switches_on_exactly_when_body_velocity_and_deflection_agree():
    res = VehicleSimulation("quarter", paper_strategy("skyhook"), bump_road(duration=2.0)).run()
    expected, margin = skyhook_command(res)
    clear = margin > 1e-12  # away from a sign change, where rounding could tip the decision
    assert clear.mean() > 0.95
    assert np.array_equal(res.field_T[1:, 0][clear], expected[clear])
    assert 0.2 < np.mean(res.field_T[1:, 0] == B_ON) < 0.8  # it does switch


def test_field_lag_is_a_first_order_step_response():
    tau, dt = 0.02, 1e-3
    res = VehicleSimulation("quarter", paper_strategy("skyhook"), bump_road(duration=2.0), actuator=FieldActuator(tau_B=tau)).run()
    cmd, margin = skyhook_command(res)
    B = res.field_T[:, 0]
    # dB = (B_cmd - B)(1 - e^(-dt/tau)) over each step, the command held over the step
    expected = B[:-1] + (cmd - B[:-1]) * (1.0 - math.exp(-dt / tau))
    clear = margin > 1e-12
    assert np.allclose(B[1:][clear], expected[clear], rtol=0, atol=1e-12)
    assert len(np.unique(B)) > 50


def test_vanishing_lag_is_the_ideal_field():
    """tau_B -> 0 through the lag's own arithmetic (e^(-dt/tau) = 0) is the paper's instant field."""
    road = random_road(seed=1, duration=1.0)
    ideal = VehicleSimulation("quarter", paper_strategy("skyhook"), road).run()
    tiny = VehicleSimulation("quarter", paper_strategy("skyhook"), road, actuator=FieldActuator(tau_B=1e-9)).run()
    assert np.array_equal(ideal.field_T, tiny.field_T)
    slow = VehicleSimulation("quarter", paper_strategy("skyhook"), road, actuator=FieldActuator(tau_B=0.05)).run()
    assert not np.array_equal(ideal.field_T, slow.field_T)


@pytest.mark.parametrize("force_mode", ["linear+u", "u"])
def test_semi_active_desired_force_is_the_h_infinity_law(force_mode):
    """F_des = u + k_lin x (linear+u) or u, with u = K y on the previous step's measurements and x the
    step's predicted deflection; k_lin = 8000 N/m from Eq. (30)."""
    road = bump_road(duration=1.0)
    res = VehicleSimulation("quarter", make_strategy("hinf", K=PAPER_K, force_mode=force_mode), road).run()
    dt = road.dt
    x = res.suspension_deflection[:, 0]
    v1, a1 = newmark_rates(x, dt)
    u = PAPER_K[0] * res.tire_deflection[:-1, 0] + PAPER_K[1] * body_velocity(res)[:-1]
    x_pred = x[:-1] + dt * v1[:-1] + 0.5 * dt**2 * a1[:-1]
    k_lin = 8000.0 if force_mode == "linear+u" else 0.0
    expected = u + k_lin * x_pred
    got = res.desired_force[1:, 0]
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(got - expected)) <= 1e-6 * scale


def test_device_geometry_literal_values():
    """Sec. 4.1: 10 layers of 0.04 m in two stacks of five: strain per deflection 1/(5 x 0.04 m) = 5 1/m,
    force per stress 2 x (0.1 m)^2 = 0.02 m^2; Eq. (30): 8e4 Pa gives 8000 N/m."""
    assert WANG2021_DEVICE.strain_per_deflection == pytest.approx(5.0, rel=1e-12)
    assert WANG2021_DEVICE.force_per_stress == pytest.approx(0.02, rel=1e-12)
    assert WANG2021_DEVICE.linear_stiffness(8.0e4) == pytest.approx(8000.0, rel=1e-12)


def test_rubber_force_is_the_material_at_the_device_strain():
    """F_r = A tau(gamma = x / (5 x 0.04 m), B), with the stress from the material model's own API."""
    road = bump_road(duration=1.0)
    res = VehicleSimulation("quarter", paper_strategy("passive-on"), road).run()
    model = MSRubber(get_parameter_set("wang2021-round3"))
    strain = res.suspension_deflection[:, 0] / (5 * 0.04)
    stress, _ = model.simulate(strain[1:], res.field_T[1:, 0], road.dt)
    assert np.allclose(res.device_force[1:, 0], 2 * 0.1**2 * stress, rtol=1e-9, atol=1e-9)


def test_random_road_spectrum_against_eq49_literal_level_and_slope():
    """Eq. (49): Gq(f) = Gq(n0) v n0^2 / f^2; at 64e-6 m^3, 60 km/h, n0 = 0.1 1/m, 1 Hz: 1.0667e-5 m^2/Hz."""
    v = 60 / 3.6
    r = random_road(64e-6, v, duration=4000.0, dt=0.01, seed=3)
    f, P = signal.welch(r.elevation_m, fs=100.0, nperseg=16384)
    level_1hz = 64e-6 * v * 0.1**2  # written out, not through road_psd
    assert level_1hz == pytest.approx(1.0667e-5, rel=1e-4)
    near = (f > 0.8) & (f < 1.25)
    assert np.median(P[near] * f[near] ** 2) == pytest.approx(level_1hz, rel=0.1)
    band = (f > 0.5) & (f < 40.0)
    slope = np.polyfit(np.log(f[band]), np.log(P[band]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.05)


def _two_root_state():
    from msrubber.inverse import required_field  # noqa: F401 - the model under test

    model = MSRubber(get_parameter_set("wang2021-round3"))
    rng = np.random.default_rng(3)
    grid = np.linspace(0, 0.83, 400)
    for _ in range(3000):
        s = model.initial_state()
        for _ in range(rng.integers(2, 8)):
            _, s = model.step(s, rng.uniform(-0.08, 0.08), rng.uniform(0, 1.2), 1e-3)
        strain = s.strain - np.sign(s.direction or 1) * rng.uniform(0, 0.01)
        taus = np.array([model.step(s, strain, B, 1e-3)[0] for B in grid])
        i = int(np.argmax(taus))
        if 5 < i < 390 and taus[i] - max(taus[0], taus[-1]) > 1.0:
            return model, s, strain, 0.5 * (taus[i] + max(taus[0], taus[-1])), grid[i]
    pytest.fail("no two-root case found")


def test_inverse_without_a_previous_field_takes_the_lowest_root():
    from msrubber.inverse import required_field

    model, state, strain, target, peak = _two_root_state()
    first = required_field(model, state, strain, target, 1e-3)  # no previous field
    assert not first.saturated and first.field < peak
    assert first.stress == pytest.approx(target, rel=1e-6)


def test_paired_verdict_names_the_lower_strategy():
    rng = np.random.default_rng(0)
    per = [{"metrics": {"a": {"m": 1.0 + 0.01 * rng.normal()}, "b": {"m": 2.0 + 0.01 * rng.normal()}}}
           for _ in range(20)]
    _, paired = summarize(per, ["a", "b"])
    d = paired["a - b"]["m"]
    assert d["significant"] and d["lower"] == "a" and d["mean"] == pytest.approx(-1.0, abs=0.02)
    per_equal = [{"metrics": {"a": {"m": x}, "b": {"m": x + 0.01 * rng.normal()}}} for x in rng.normal(size=20)]
    _, paired = summarize(per_equal, ["a", "b"])
    assert paired["a - b"]["m"]["lower"] is None or not paired["a - b"]["m"]["significant"]
