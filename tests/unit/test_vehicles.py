"""Half and full cars: the general kernel against the quarter car, decoupling identities, a linear
reference (scipy.signal.lsim), the energy balance, and vehicle files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal

from msrubber import MSRubber, MSRubberParameters, ParameterError
from msrubber.control.strategies import make_strategy
from msrubber.roads import bump_road, random_road, random_road_pair, track_coherence
from msrubber.simulation import IntegratorOptions, VehicleSimulation
from msrubber.vehicle import WANG2021_DEVICE
from msrubber.vehicle.model import builtin_vehicle, full_vehicle, half_vehicle, load_vehicle, quarter_vehicle
from msrubber.simulation.vehicle import road_inputs

TIGHT = IntegratorOptions(newton_tol=1e-7, newton_max=80)


@pytest.mark.parametrize("strategy", ["passive-on", "passive-off", "skyhook", "hinf", "active", "skyhook-continuous"])
@pytest.mark.parametrize("road", ["bump", "random"])
def test_general_kernel_reproduces_the_quarter_car(strategy, road):
    """The quarter car's strategy object (its gain row over the extended state of Eq. 26) equals the named
    law on the vehicle's own sensor rows (relative 1e-8, both converged tightly)."""
    rd = bump_road(duration=2.0) if road == "bump" else random_road(seed=4, duration=2.0)
    a = VehicleSimulation("quarter", make_strategy(strategy), rd, integrator=TIGHT).run()
    b = VehicleSimulation("quarter", strategy, rd, integrator=TIGHT).run()
    scale = np.max(np.abs(a.body_acceleration))
    assert np.max(np.abs(a.body_acceleration - b.body_acceleration)) <= 1e-8 * scale
    assert np.max(np.abs(a.suspension_deflection - b.suspension_deflection)) <= 1e-8 * np.max(np.abs(a.suspension_deflection))
    assert b.metrics["body_acceleration"] == pytest.approx(a.rms["body_acceleration"], rel=1e-9)


def test_symmetric_half_car_is_two_quarter_cars():
    """a = b and I = m a^2: the body's two ends move as two quarter cars of half the mass, each on its own
    (delayed) road."""
    m, a = 1000.0, 1.3
    half = half_vehicle(m, m * a * a, a, a)
    road = bump_road(duration=2.0)
    speed = 20.0
    res = VehicleSimulation(half, "skyhook", road, speed=speed, integrator=TIGHT).run()
    zg = road_inputs(half, road, speed)
    quarter = quarter_vehicle(body_mass=m / 2)
    for corner, i in res.corners.items():
        rd_i = type(road)(road.time_s, zg[:, i], "file")
        q = VehicleSimulation(quarter, "skyhook", rd_i, integrator=TIGHT).run()
        assert np.allclose(res.suspension_deflection[:, i], q.suspension_deflection[:, 0], rtol=0, atol=1e-9), corner
        # the on-off decisions agree once the corner moves (at rest, velocity times deflection is rounding)
        moving = np.abs(q.suspension_deflection[:, 0]) > 1e-6
        assert moving.sum() > 100
        assert np.mean(res.field_T[moving, i] != q.field_T[moving, 0]) < 0.01, corner


@pytest.mark.parametrize("strategy", ["passive-off", "hinf"])
def test_full_car_on_identical_tracks_is_the_half_car(strategy):
    road = random_road(seed=2, duration=2.0)
    full = VehicleSimulation("full", strategy, road, speed=60 / 3.6, integrator=TIGHT).run()
    half = VehicleSimulation("half", strategy, road, speed=60 / 3.6, integrator=TIGHT).run()
    assert np.allclose(full.body_acceleration, half.body_acceleration, rtol=0, atol=1e-9)
    assert np.allclose(full.pitch_acceleration, half.pitch_acceleration, rtol=0, atol=1e-9)
    assert np.max(np.abs(full.roll_acceleration)) < 1e-9
    assert np.allclose(full.suspension_deflection[:, 0], half.suspension_deflection[:, 0], atol=1e-12)


def _linear_material():
    """An elastic rubber: a negligible Maxwell element and friction, so the vehicle is linear."""
    return MSRubber(MSRubberParameters(mu_e0=8.0e4, tau_fmax0=1e-9, gamma_half0=0.03, B_s=0.4, delta1=0, delta2=0,
                                       delta3=0, G=(1e-9,), eta=(0.01,)))


def _lsim_reference(model, zg, t, k_rubber):
    n = model.n_dof
    K = model.K + k_rubber * model.L.T @ model.L
    Minv = np.linalg.inv(model.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ model.C]])
    B = np.vstack([np.zeros((n, model.n_tires)), Minv @ model.T.T @ np.diag(model.k_tire)])
    out = signal.lsim((A, B, np.eye(2 * n), np.zeros((2 * n, model.n_tires))), zg, t, interp=True)
    return out[2][:, :n]


def test_passive_linear_half_car_against_lsim_second_order():
    mdl = builtin_vehicle("half")
    k_rubber = WANG2021_DEVICE.linear_stiffness(8.0e4)  # 8000 N/m: mu_e0 = 8e4 Pa through the device
    errs = []
    for dt in (2e-3, 1e-3):
        road = bump_road(duration=1.5, dt=dt)
        res = VehicleSimulation(mdl, "passive-off", road, speed=25.0, material=_linear_material(), integrator=TIGHT).run()
        ref = _lsim_reference(mdl, res.road_m, road.time_s, k_rubber)
        errs.append(np.max(np.abs(res.q - ref)) / np.max(np.abs(ref)))
    assert errs[1] < 2e-3
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.3)  # second order in dt


def test_energy_balance_over_a_bump():
    """Work of the road on the tires = energy dissipated in the dampers + energy stored (linear case)."""
    mdl = builtin_vehicle("full")
    road = bump_road(duration=3.0, dt=5e-4)
    res = VehicleSimulation(mdl, "passive-off", road, speed=25.0, material=_linear_material(), integrator=TIGHT).run()
    k_rubber = WANG2021_DEVICE.linear_stiffness(8.0e4)
    K = mdl.K + k_rubber * mdl.L.T @ mdl.L  # tires included, road fixed at zero: stored energy below
    q, v, zg, dt = res.q, res.v, res.road_m, res.dt
    zg_dot = np.gradient(zg, dt, axis=0)
    tire_force = (q @ mdl.T.T - zg) * mdl.k_tire  # compression force on each wheel (>0: tire stretched)
    power_road = np.sum(-tire_force * zg_dot, axis=1)
    damping = np.einsum("ki,ij,kj->k", v, mdl.C, v)
    stored = 0.5 * np.einsum("ki,ij,kj->k", v, mdl.M, v) + 0.5 * np.einsum("ki,ij,kj->k", q, K, q)
    # the tire terms of K use q alone; the road's share of the tire energy is in the work term
    tire_energy = 0.5 * np.sum(mdl.k_tire * ((q @ mdl.T.T - zg) ** 2 - (q @ mdl.T.T) ** 2), axis=1)
    work = np.trapezoid(power_road, dx=dt)
    dissipated = np.trapezoid(damping, dx=dt)
    change = (stored[-1] + tire_energy[-1]) - (stored[0] + tire_energy[0])
    assert work > 0
    assert abs(work - dissipated - change) <= 1e-3 * work


def test_track_coherence_limits_and_the_pair():
    assert track_coherence([1e-6], 1.5)[0] == pytest.approx(1.0, abs=1e-6)
    assert track_coherence([10.0], 1.5)[0] < 1e-10
    x = 2 * np.pi * 0.1 * 1.5
    from scipy.special import k1

    assert track_coherence([0.1], 1.5)[0] == pytest.approx(x * k1(x), rel=1e-12)
    left, same = random_road_pair(seed=3, tracks="identical")
    assert np.array_equal(left.elevation_m, same.elevation_m)
    left, right = random_road_pair(seed=3, tracks="correlated", duration=400.0, dt=0.01)
    assert np.array_equal(left.elevation_m, random_road(seed=3, duration=400.0, dt=0.01).elevation_m)
    assert np.std(right.elevation_m) == pytest.approx(np.std(left.elevation_m), rel=0.1)  # the same PSD
    assert 0.5 < np.corrcoef(left.elevation_m, right.elevation_m)[0, 1] < 0.99
    _, indep = random_road_pair(seed=3, tracks="independent", duration=400.0, dt=0.01)
    assert abs(np.corrcoef(left.elevation_m, indep.elevation_m)[0, 1]) < 0.2


def test_rear_axle_sees_the_front_road_later():
    mdl = builtin_vehicle("half")
    road = bump_road(duration=1.0)
    zg = road_inputs(mdl, road, 25.0)
    delay = mdl.wheelbase / 25.0
    k = int(round(delay / road.dt))
    assert np.allclose(zg[k:, 1], zg[:-k, 0], atol=2e-4)


def test_vehicle_files(tmp_path):
    spec = {"type": "half", "body_mass": 900.0, "pitch_inertia": 1200.0, "front_distance": 1.1, "rear_distance": 1.4,
            "front": {"wheel_mass": 40.0, "tire_stiffness": 2e5, "device": {"layers": 8, "stacks": 2}},
            "rear": {"wheel_mass": 45.0}}
    f = tmp_path / "car.json"
    f.write_text(json.dumps(spec))
    mdl = load_vehicle(str(f))
    assert mdl.type == "half" and mdl.M[0, 0] == 900.0 and mdl.devices[0].layers == 8
    assert mdl.static_load.sum() == pytest.approx((900.0 + 40.0 + 45.0) * 9.80665)
    for bad, needle in (({**spec, "type": "tank"}, "type"), ({**spec, "color": 1}, "color"),
                        ({k: v for k, v in spec.items() if k != "pitch_inertia"}, "pitch_inertia"),
                        ({**spec, "body_mass": -1}, "body_mass"),
                        ({**spec, "front": {"device": {"layers": 7, "stacks": 2}}}, "stacks"),
                        ({**spec, "front": {"device": {"wings": 2}}}, "wings")):
        f.write_text(json.dumps(bad))
        with pytest.raises(ParameterError, match=needle):
            load_vehicle(str(f))
    full = full_vehicle(1500, 2500, 600, 1.2, 1.4, 1.5, 1.5)
    assert full.n_dof == 7 and full.n_devices == 4 and full.corner_names[0] == "front_left"


@pytest.mark.parametrize("name", ["half", "full"])
def test_vehicle_lqr_gain_stabilises_the_mechanical_states(name):
    """The full car's warp force is invisible to the body accelerations (singular control weight); the
    floored LQR still returns a gain that makes the closed loop on [q, q'] asymptotically stable."""
    from msrubber.vehicle.model import vehicle_hinf_plant
    from msrubber.simulation.vehicle import vehicle_lqr_gain

    model = builtin_vehicle(name)
    P = vehicle_hinf_plant(model)
    n2 = 2 * model.n_dof
    R = P["Dzu"].T @ P["Dzu"]
    if name == "full":
        assert np.linalg.eigvalsh(R)[0] < 1e-12 * np.linalg.eigvalsh(R)[-1]
    K = vehicle_lqr_gain(model)
    assert K.shape == (model.n_devices, n2) and np.all(np.isfinite(K))
    closed = P["A"][:n2, :n2] - P["Bu"][:n2] @ K
    assert np.max(np.linalg.eigvals(closed).real) < -1e-3


def test_design_plant_rubber_stiffness_follows_each_device():
    """Eq. (30): k = G A_stack stacks / (layers per stack * thickness); with G = 80 kPa the paper's device
    gives 8000 N/m, and a rear device with twice the layer area gives 16000 N/m at the rear only."""
    from msrubber.vehicle.model import vehicle_hinf_plant

    big = {"device": {"layer_area": 0.02}}
    car = half_vehicle(800.0, 1200.0, 1.2, 1.4, rear=big)
    A = vehicle_hinf_plant(car)["A"]
    G, area, stacks, per_stack, t = 8.0e4, 0.02, 2, 5, 0.04
    k_rear = G * area * stacks / (per_stack * t)
    assert k_rear == pytest.approx(16000.0)
    np.testing.assert_allclose(A, vehicle_hinf_plant(car, k_lin=[8000.0, k_rear])["A"], rtol=1e-12)
    assert not np.allclose(A, vehicle_hinf_plant(car, k_lin=[8000.0, 8000.0])["A"])


def test_full_car_geometry_static_roll_and_loads():
    """Closed forms: on a road raised by h on the left and lowered by h on the right, the linear car comes
    to rest rolled by phi = h / (track / 2) with no heave or pitch and unstrained springs; the static wheel
    loads carry the whole weight with no moment about the centre of mass."""
    from msrubber.vehicle.model import GRAVITY

    m, a, b, t = 1500.0, 1.1, 1.5, 1.6
    car = full_vehicle(m, 2400.0, 600.0, a, b, t, t)
    h = 0.01
    z = np.array([h if y == 0 else -h for y in car.tire_track])
    q0 = np.linalg.solve(car.K, car.T.T @ (car.k_tire * z))
    assert q0[0] == pytest.approx(0.0, abs=1e-12) and q0[1] == pytest.approx(0.0, abs=1e-12)
    assert q0[2] == pytest.approx(h / (t / 2), rel=1e-9)
    np.testing.assert_allclose(car.L @ q0, 0.0, atol=1e-12)  # the springs are unstrained
    wheels = np.diag(car.M)[3:]
    assert car.static_load.sum() == pytest.approx((m + wheels.sum()) * GRAVITY, rel=1e-12)
    body = car.static_load - wheels * GRAVITY
    assert body @ car.tire_x == pytest.approx(0.0, abs=1e-9)
    assert body[0] == pytest.approx(body[1]) and body[2] == pytest.approx(body[3])
    assert body[0] + body[1] == pytest.approx(m * GRAVITY * b / (a + b), rel=1e-12)
    half = half_vehicle(m / 2, 1200.0, a, b)
    hw = np.diag(half.M)[2:]
    assert (half.static_load - hw * GRAVITY) @ half.tire_x == pytest.approx(0.0, abs=1e-9)


def test_strategies_per_device_by_name():
    """A symmetric half car decouples into two quarter cars, so a front under hinf and a rear under
    passive-on must each equal that quarter car under its own strategy."""
    m, a = 1000.0, 1.3
    half = half_vehicle(m, m * a * a, a, a)
    road = bump_road(duration=2.0)
    speed = 20.0
    res = VehicleSimulation(half, "hinf", road, speed=speed, integrator=TIGHT,
                            device_strategies={"rear": "passive-on"}).run()
    assert res.meta["device_strategies"] == {"front": "hinf", "rear": "passive-on"}
    zg = road_inputs(half, road, speed)
    quarter = quarter_vehicle(body_mass=m / 2)
    for corner, strategy in (("front", "hinf"), ("rear", "passive-on")):
        i = res.corners[corner]
        q = VehicleSimulation(quarter, strategy, type(road)(road.time_s, zg[:, i], "file"), integrator=TIGHT).run()
        scale = np.max(np.abs(q.suspension_deflection[:, 0]))
        assert np.max(np.abs(res.suspension_deflection[:, i] - q.suspension_deflection[:, 0])) <= 1e-9 * scale, corner
        assert np.allclose(res.field_T[:, i], q.field_T[:, 0], rtol=0, atol=1e-7), corner


@pytest.mark.parametrize("per_device, needle", [
    ({"middle": "hinf"}, "names device 'middle'"),
    ({"rear": "nope"}, "unknown strategy 'nope' for device 'rear'"),
    ({"rear": "active"}, "acts on the whole vehicle"),
    (["rear"], "must map device names"),
])
def test_bad_device_strategies(per_device, needle):
    from msrubber import InputError

    with pytest.raises(InputError, match=needle):
        VehicleSimulation("half", "hinf", bump_road(duration=0.5), device_strategies=per_device)


def test_the_engines_quarter_car_and_the_design_plant_are_one_car():
    """The quarter car lives in two forms: the engine's matrices (``quarter_vehicle``, q = [z_s, z_t]) and
    the H-infinity plant of Eqs. (19)-(27) (x = [z_s - z_t, z_t - z_g, z_s', z_t']). With the rubber
    linearised (Eq. 30: k_s = 2100 + 8000 N/m), both give the same body acceleration per unit road
    velocity at every frequency."""
    from msrubber.vehicle import WANG2021_QUARTER_CAR, hinf_plant_matrices
    from msrubber.vehicle.device import EQ30_MODULUS

    mdl = quarter_vehicle()
    k_lin = mdl.devices[0].linear_stiffness(EQ30_MODULUS)
    K = mdl.K + k_lin * np.outer(mdl.L[0], mdl.L[0])
    P = hinf_plant_matrices(WANG2021_QUARTER_CAR)  # the published values, not the model's own
    for w in (0.3, 2.0, 9.0, 60.0, 400.0):
        s = 1j * w
        # the engine's form: z_g = w_road / s, body acceleration s^2 z_s
        q = np.linalg.solve(mdl.M * s * s + mdl.C * s + K, mdl.T.T @ mdl.k_tire) / s
        engine = s * s * q[mdl.body_dofs["heave"]]
        plant = (P["Cz"][0] @ np.linalg.solve(s * np.eye(4) - P["A"], P["Bw"][:, 0])) + P["Dzw"][0, 0]
        assert engine == pytest.approx(plant, rel=1e-9), w
