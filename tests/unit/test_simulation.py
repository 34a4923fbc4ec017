"""Roads, the Newmark integrator and the quarter-car simulation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from msrubber import ConvergenceError, InputError, MSRubber, get_parameter_set
from msrubber.control.strategies import ActiveForce, ConstantField, paper_strategy
from msrubber.integrators import solve_newmark
from msrubber.roads import ISO8608_CLASSES, RoadProfile, bump_road, iso8608_gq, random_road, road_from_csv, road_psd
from msrubber.simulation import IntegratorOptions, VehicleSimulation
from msrubber.vehicle import WANG2021_DEVICE, WANG2021_QUARTER_CAR

CAR = WANG2021_QUARTER_CAR
PAPER_K = (8945.9, 2952.2)


# ----------------------------------------------------------------------------------- roads
def test_random_road_is_seeded_and_starts_in_band():
    a, b, c = random_road(seed=1), random_road(seed=1), random_road(seed=2)
    assert np.array_equal(a.elevation_m, b.elevation_m) and not np.array_equal(a.elevation_m, c.elevation_m)
    assert a.time_s[-1] == pytest.approx(5.0) and a.dt == pytest.approx(1e-3)


def test_bump_eq48():
    b = bump_road(0.04, 5.0, 25.0, duration=1.0)
    assert b.elevation_m.max() == pytest.approx(0.04)
    assert b.elevation_m[np.argmin(np.abs(b.time_s - 0.1))] == pytest.approx(0.04)
    assert np.all(b.elevation_m[b.time_s > 0.2] == 0.0)


def test_iso_classes():
    assert iso8608_gq("A") == 16e-6 and iso8608_gq("b") == 64e-6 and iso8608_gq("C") == 256e-6
    assert len(ISO8608_CLASSES) == 8
    with pytest.raises(InputError):
        iso8608_gq("Z")


def test_road_from_csv_time_and_distance(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("# a profile\ndistance_m,elevation_m\n0,0\n10,0.01\n20,0\n")
    r = road_from_csv(p, dt=0.01, speed=10.0)
    assert r.time_s[-1] == pytest.approx(2.0) and r.elevation_m[100] == pytest.approx(0.01)
    q = tmp_path / "t.csv"
    bump_road(duration=0.5).to_csv(q)
    assert np.allclose(road_from_csv(q).elevation_m, bump_road(duration=0.5).elevation_m)
    from msrubber import DataError

    with pytest.raises(DataError, match="speed"):
        road_from_csv(p)
    p.write_text("time_s,elevation_m\n0,0\n0,1\n")
    with pytest.raises(DataError, match="increase"):
        road_from_csv(p)


# ----------------------------------------------------------------------------------- Newmark
def _oscillator(m=2.0, k=50.0):
    M = np.array([[m]])
    res = lambda t, q, v, a: M @ a + k * q  # noqa: E731
    jac = lambda t, q, v, a, dt: np.array([[4 * m / dt**2 + k]])  # noqa: E731
    return M, res, jac, math.sqrt(k / m)


def test_newmark_second_order_on_undamped_oscillator():
    M, res, jac, w = _oscillator()
    T = 2.0
    errs = []
    for n in (100, 200, 400):
        r = solve_newmark(M, res, jac, [1.0], [0.0], T / n, n, tol=1e-12)
        errs.append(abs(r.q[-1, 0] - math.cos(w * T)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), orders


def test_newmark_conserves_energy():
    m, k = 2.0, 50.0
    M, res, jac, _ = _oscillator(m, k)
    r = solve_newmark(M, res, jac, [1.0], [0.3], 0.05, 2000, tol=1e-12)
    E = 0.5 * m * r.v[:, 0] ** 2 + 0.5 * k * r.q[:, 0] ** 2
    assert np.max(np.abs(E / E[0] - 1)) < 1e-10


def test_newmark_raises_on_non_convergence():
    M = np.array([[1.0]])
    res = lambda t, q, v, a: M @ a + np.sign(q) * 1e3 + q  # noqa: E731  (a discontinuous force)
    jac = lambda t, q, v, a, dt: np.array([[4 / dt**2 + 1.0]])  # noqa: E731
    with pytest.raises(ConvergenceError, match=r"t = .* s: residual"):
        solve_newmark(M, res, jac, [1e-3], [-1.0], 0.01, 100, max_iter=5)


# ----------------------------------------------------------------------------------- quarter car
def _linear_quarter_car_lsim(road: RoadProfile, ks, cs, K=(0.0, 0.0)):
    """Independent: state-space [z_s, z_t, dz_s, dz_t] with input z_g, u = K [z_t - z_g, dz_s], by lsim."""
    ms, mt, kt = CAR.m_s, CAR.m_t, CAR.k_t
    k1, k2 = K
    # u acts like the spring force: m_s z_s'' = -ks x - cs x' - u, m_t z_t'' = ks x + cs x' + u - kt (z_t - z_g)
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                  [-ks / ms, (ks - k1) / ms, -(cs + k2) / ms, cs / ms],
                  [ks / mt, (-ks - kt + k1) / mt, (cs + k2) / mt, -cs / mt]])
    B = np.array([[0], [0], [k1 / ms], [(kt - k1) / mt]])
    C = np.vstack([A[2], [1, -1, 0, 0], [0, 1, 0, 0]])
    D = np.array([[B[2, 0]], [0], [-1]])
    x0 = [road.elevation_m[0], road.elevation_m[0], 0, 0]
    _, y, _ = signal.lsim((A, B, C, D), road.elevation_m, road.time_s, X0=x0)
    return y


def _lsim_errors(K, make_road, dt):
    road = make_road(dt)
    res = VehicleSimulation("quarter", ActiveForce(K), road).run()
    y = _linear_quarter_car_lsim(road, 10100.0, 200.0, K)
    got = (res.body_acceleration, res.suspension_deflection[:, 0], res.tire_deflection[:, 0])
    return np.array([np.sqrt(np.mean((g - y[:, i]) ** 2)) / np.sqrt(np.mean(y[:, i] ** 2)) for i, g in enumerate(got)])


@pytest.mark.parametrize("K", [(0.0, 0.0), PAPER_K])
@pytest.mark.parametrize("make_road", [lambda dt: bump_road(duration=2.0, dt=dt),
                                       lambda dt: random_road(seed=4, duration=2.0, dt=dt)])
def test_linear_cases_agree_with_lsim(K, make_road):
    """Linear passive (K = 0) and active quarter car against scipy.signal.lsim (exact for piecewise-linear
    input): Newmark's error is second order; at dt = 1 ms it is below 0.6 % (the 10 Hz wheel mode has
    the largest phase error)."""
    e1 = _lsim_errors(K, make_road, 1e-3)
    e2 = _lsim_errors(K, make_road, 5e-4)
    assert np.all(e1 < 6e-3), e1
    assert np.all(np.log2(e1 / e2) > 1.8), np.log2(e1 / e2)


def _independent_passive(field, road, material):
    """The same equations through another path: the Python material API and the generic Newmark driver."""
    ms, mt, kt = CAR.m_s, CAR.m_t, CAR.k_t
    ks, cs = WANG2021_DEVICE.parallel_stiffness, WANG2021_DEVICE.damping
    sd, Af = WANG2021_DEVICE.strain_per_deflection, WANG2021_DEVICE.force_per_stress
    M = np.array([[ms, ms], [mt, 0.0]])
    zg = road.elevation_m
    dt = road.dt
    holder = {"state": material.initial_state(), "trial": None}

    def force(q):
        s, tan, new = material.stress_and_tangent(holder["state"], q[1] * sd, field, dt)
        holder["trial"] = new
        return Af * s, Af * tan * sd

    def residual(t, q, v, a):
        k = int(round(t / dt))
        F = force(q)[0] if k > 0 else 0.0
        return np.array([ms * (a[0] + a[1]) + ks * q[1] + cs * v[1] + F,
                         mt * a[0] + kt * q[0] - ks * q[1] - cs * v[1] - F - kt * zg[k]])

    def jacobian(t, q, v, a, dt_):
        _, dF = force(q)
        c4, c2 = 4 / dt_**2, 2 / dt_
        return np.array([[c4 * ms, c4 * ms + c2 * cs + ks + dF], [c4 * mt + kt, -c2 * cs - ks - dF]])

    def commit(k, q, v, a):
        holder["state"] = holder["trial"]

    n = zg.size - 1
    return solve_newmark(M, residual, jacobian, [zg[0], 0.0], [0.0, 0.0], dt, n, tol=1e-6, on_step=commit)


@pytest.mark.parametrize("field", [0.0, 0.83])
def test_passive_agrees_with_independent_implementation(field):
    road = bump_road(duration=0.6)
    material = MSRubber(get_parameter_set("wang2021-round3"))
    res = VehicleSimulation("quarter", ConstantField(field), road, material=material,
                     integrator=IntegratorOptions(newton_tol=1e-6)).run()
    ind = _independent_passive(field, road, material)
    x_ind = ind.q[:, 1]
    acc_ind = ind.a[:, 0] + ind.a[:, 1]
    assert np.max(np.abs(res.suspension_deflection[:, 0] - x_ind)) < 1e-6 * np.max(np.abs(x_ind)) + 1e-9
    assert np.max(np.abs(res.body_acceleration - acc_ind)) < 1e-5 * np.max(np.abs(acc_ind)) + 1e-9


def test_rubber_acts_between_body_and_wheel():
    """Eq. (37) corrected: the device force brakes the relative motion (body and wheel opposite)."""
    road = bump_road(duration=1.0)
    on = VehicleSimulation("quarter", ConstantField(0.83), road).run()
    # the body feels -(k_p x + c_s x' + F_r): the device force restores the deflection
    x, force, tire = on.suspension_deflection[:, 0], on.device_force[:, 0], on.tire_deflection[:, 0]
    xd = np.gradient(x, road.dt)
    body = -(WANG2021_DEVICE.parallel_stiffness * x + WANG2021_DEVICE.damping * xd + force) / CAR.m_s
    assert np.max(np.abs(body[2:-2] - on.body_acceleration[2:-2])) < 0.01 * np.max(np.abs(on.body_acceleration))
    assert np.corrcoef(force[1:], x[1:])[0, 1] > 0.9  # a spring-like force, not an anti-spring
    # momentum: m_s a_s + m_t a_t = k_t (z_g - z_t), whatever the suspension force
    a_t = np.gradient(np.gradient(tire + on.road_m[:, 0], road.dt), road.dt)
    lhs = CAR.m_s * on.body_acceleration[2:-2] + CAR.m_t * a_t[2:-2]
    rhs = -CAR.k_t * tire[2:-2]
    assert np.max(np.abs(lhs - rhs)) < 0.02 * np.max(np.abs(rhs))


def test_paper_strategies_run_and_semi_active_stays_in_range():
    road = random_road(seed=0, duration=1.0)
    for name in ("passive-on", "passive-off", "skyhook", "hinf", "active"):
        r = VehicleSimulation("quarter", paper_strategy(name), road).run()
        assert all(np.isfinite(v) for v in r.rms.values())
        if name != "active":
            assert np.all((r.field_T >= 0) & (r.field_T <= 0.83))
    sky = VehicleSimulation("quarter", paper_strategy("skyhook"), road).run()
    assert set(np.unique(sky.field_T[1:])) <= {0.0, 0.83}


def test_same_inputs_same_numbers():
    road = random_road(seed=7, duration=1.0)
    a = VehicleSimulation("quarter", paper_strategy("hinf"), road).run()
    b = VehicleSimulation("quarter", paper_strategy("hinf"), road).run()
    assert np.array_equal(a.body_acceleration, b.body_acceleration)


def test_fd_and_analytic_tangent_agree():
    road = bump_road(duration=1.0)
    a = VehicleSimulation("quarter", paper_strategy("hinf"), road).run()
    b = VehicleSimulation("quarter", paper_strategy("hinf"), road, integrator=IntegratorOptions(tangent="fd")).run()
    for m in a.rms:
        assert a.rms[m] == pytest.approx(b.rms[m], rel=1e-4)


def test_paper_start_option_changes_little():
    road = bump_road(duration=2.0)
    a = VehicleSimulation("quarter", paper_strategy("passive-off"), road).run()
    b = VehicleSimulation("quarter", paper_strategy("passive-off"), road, integrator=IntegratorOptions(paper_start=True)).run()
    for m in a.rms:
        assert a.rms[m] == pytest.approx(b.rms[m], rel=2e-2)


def test_newton_failure_raises_with_time():
    road = bump_road(duration=0.5)
    with pytest.raises(ConvergenceError, match=r"t = .* s .*residual"):
        VehicleSimulation("quarter", paper_strategy("passive-on"), road, integrator=IntegratorOptions(newton_max=1, newton_tol=1e-12)).run()


@pytest.mark.parametrize("kwargs", [dict(newton_tol=0), dict(newton_max=0), dict(tangent="x")])
def test_bad_integrator_options(kwargs):
    with pytest.raises(InputError):
        IntegratorOptions(**kwargs)


def test_safeguarded_newton_converges_where_newton_cycles():
    """r(x) = sign(x) sqrt|x| (increasing, infinite slope at the root): plain Newton maps x to -x forever;
    the kernels' safeguarded step brackets the root and converges (to 1e-12 in well under 100 steps)."""
    from msrubber.integrators.newton import safeguarded_step

    def r(x):
        return math.copysign(math.sqrt(abs(x)), x)

    def newton(x):
        return x - r(x) / (0.5 / math.sqrt(abs(x)))

    x = 0.3
    assert newton(newton(x)) == pytest.approx(x)  # the cycle
    lo, hi = -math.inf, math.inf
    for _ in range(100):
        if abs(x) < 1e-12:
            break
        x, lo, hi = safeguarded_step(x, r(x), newton(x), x - r(x), lo, hi)
        assert lo <= 0.0 <= hi
    assert abs(x) < 1e-12
    # the rule: inside the bracket the Newton iterate; outside, the midpoint; no bracket and no Newton
    # iterate, the fallback
    assert safeguarded_step(1.0, 2.0, 0.25, -9.0, 0.0, math.inf) == (0.25, 0.0, 1.0)
    assert safeguarded_step(1.0, 2.0, -3.0, -9.0, 0.0, math.inf) == (0.5, 0.0, 1.0)
    assert safeguarded_step(1.0, -2.0, math.nan, 7.0, -math.inf, math.inf) == (7.0, 1.0, math.inf)


def test_deprecated_quarter_car_front_end_is_the_vehicle_simulation():
    """``Simulation`` (kept for one release) builds the one-corner vehicle of the one front end: the same
    numbers, bit for bit, as the built-in quarter car; under the active law its car's c_s is the damper."""
    from msrubber.simulation import Simulation, SimulationResult, VehicleResult

    road = random_road(seed=2, duration=0.5)
    for strat in (paper_strategy("hinf"), paper_strategy("active")):
        old = Simulation(strat, road).run()
        new = VehicleSimulation("quarter", strat, road).run()
        assert isinstance(old, VehicleResult) and SimulationResult is VehicleResult
        assert np.array_equal(old.q, new.q) and np.array_equal(old.field_T, new.field_T)
    stiff = Simulation(paper_strategy("active"), road, car=dataclasses.replace(CAR, c_s=2000.0)).run()
    assert stiff.model.C[0, 0] == pytest.approx(2000.0)


def test_a_strategy_object_needs_a_one_device_vehicle():
    with pytest.raises(InputError, match="one-device vehicle"):
        VehicleSimulation("half", paper_strategy("hinf"), bump_road(duration=0.2))


def test_a_changed_simulation_is_rebuilt_not_served_from_its_cache():
    """The engine's arguments are built once per simulation and step, and again when a field changes."""
    from msrubber.vehicle.actuator import FieldActuator

    road = bump_road(duration=0.5)
    sim = VehicleSimulation("quarter", paper_strategy("skyhook"), road)
    first = sim.measure()
    sim.actuator = FieldActuator(tau_B=0.05)
    lagged = sim.measure()
    assert lagged == VehicleSimulation("quarter", paper_strategy("skyhook"), road,
                                       actuator=FieldActuator(tau_B=0.05)).measure()
    assert lagged["body_acceleration"] != first["body_acceleration"]
