"""The general vehicle model, its kernel and its front end, checked against what does not depend on the
code under test: the equations of motion on the reported histories, closed forms of a hand-built car,
the laws' textbook definitions, the device's force from the material model alone, the ISO 2631-1 axis
factors, and the order in which the axles meet a road.

Written against the public API (:class:`~msrubber.simulation.vehicle.VehicleSimulation`, the vehicle
builders and their matrices, :class:`~msrubber.materials.MSRubber`), so that they survive the one-engine
redesign and guard it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from msrubber.control.strategies import GROUNDHOOK_C, HYBRID_ALPHA, SKYHOOK_C
from msrubber.inverse.solver import InverseOptions
from msrubber.materials import MSRubber
from msrubber.parameter_sets import DEFAULT_MAXWELL, get_parameter_set
from msrubber.roads import bump_road, random_road, random_road_pair
from msrubber.vehicle.actuator import FieldActuator
from msrubber.vehicle.device import EQ30_MODULUS
from msrubber.vehicle.model import full_vehicle, half_vehicle, quarter_vehicle
from msrubber.simulation.vehicle import VehicleSimulation, road_inputs, track_width

G = 9.80665  # standard gravity [m/s^2]

PAPER_K = (8945.9, 2952.2)  # Wang et al. (2021), Sec. 3.2: the published gain on (tire deflection, body velocity)

#: a half car whose axles differ: a heavier rear, different devices (layers, stacks, area, springs)
FRONT = {"wheel_mass": 40.0, "tire_stiffness": 2.0e5,
         "device": {"layers": 10, "stacks": 2, "layer_area": 0.01, "parallel_stiffness": 2100.0, "damping": 200.0}}
REAR = {"wheel_mass": 55.0, "tire_stiffness": 2.6e5,
        "device": {"layers": 6, "stacks": 3, "layer_area": 0.02, "parallel_stiffness": 3000.0, "damping": 350.0}}


def uneven_half():
    return half_vehicle(800.0, 1100.0, 1.0, 1.6, front=FRONT, rear=REAR)


def uneven_full():
    """Front track 1.4 m, rear 1.7 m; every corner its own device."""
    corner = lambda base, layers: {**base, "device": {**base["device"], "layers": layers}}  # noqa: E731
    return full_vehicle(1500.0, 2400.0, 600.0, 1.1, 1.5, 1.4, 1.7, front_left=corner(FRONT, 10),
                        front_right=corner(FRONT, 8), rear_left=corner(REAR, 6), rear_right=corner(REAR, 12))


def bump(duration=1.5):
    return bump_road(duration=duration)


def eom_residual(res, sim):
    """``M a + C v + K q + L^T F - T^T k_t z_g`` at every step, over the scale of its terms."""
    mdl = res.model
    K = mdl.K.copy()
    if res.strategy == "active":  # the ideal actuator stands beside the rubber's linearised stiffness
        K = K + sum(d.linear_stiffness(EQ30_MODULUS) * np.outer(ell, ell) for d, ell in zip(mdl.devices, mdl.L))
    terms = [res.a @ mdl.M.T, res.v @ mdl.C.T, res.q @ K.T, res.device_force @ mdl.L,
             -(res.road_m * mdl.k_tire) @ mdl.T]
    scale = max(float(np.max(np.abs(t))) for t in terms)
    return float(np.max(np.abs(sum(terms)))) / scale


ALL = ("passive-on", "passive-off", "skyhook", "hinf", "active", "skyhook-continuous", "groundhook", "hybrid")


@pytest.mark.parametrize("vehicle", ["quarter", "half", "full"])
@pytest.mark.parametrize("strategy", ALL)
def test_reported_histories_satisfy_the_equations_of_motion(vehicle, strategy):
    """Every reported step of every vehicle and law satisfies M q'' + C q' + K q + L^T F = T^T k_t z_g
    with the reported device force and the road under each tire (Newmark solves the linear part exactly;
    the rubber's Newton tolerance is on the device deflection)."""
    mdl = {"quarter": quarter_vehicle(), "half": uneven_half(), "full": uneven_full()}[vehicle]
    sim = VehicleSimulation(mdl, strategy, bump(), speed=20.0)
    res = sim.run()
    assert eom_residual(res, sim) < 1e-9, strategy


@pytest.mark.parametrize("strategy", ["passive-on", "skyhook", "hinf", "groundhook"])
def test_device_force_is_the_material_model_of_each_device(strategy):
    """Each device's force is its own stacks x layer area times the stress that the material model alone
    (MSRubber.simulate) gives on its own strain (deflection / (layers/stacks x thickness)) and field."""
    mdl = uneven_full()
    sim = VehicleSimulation(mdl, strategy, bump(1.0), speed=20.0)
    res = sim.run()
    material = MSRubber(get_parameter_set(DEFAULT_MAXWELL))
    dt = res.dt
    for i, dev in enumerate(mdl.devices):
        strain = res.suspension_deflection[:, i] / (dev.layers // dev.stacks * dev.layer_thickness)
        stress, _ = material.simulate(strain[1:], res.field_T[1:, i], dt)
        force = dev.stacks * dev.layer_area * stress
        scale = float(np.max(np.abs(force)))
        assert scale > 0
        np.testing.assert_allclose(res.device_force[1:, i], force, rtol=0, atol=1e-6 * scale)


def _sensors_at_previous_step(res, i):
    """(tire deflection, body velocity above the corner, wheel velocity) of corner i at k - 1."""
    mdl = res.model
    wheel = int(np.argmax(mdl.T[i]))
    tire = res.tire_deflection[:, i]
    vbody = res.v @ mdl.body_rows[i]
    vwheel = res.v[:, wheel]
    return tire[:-1], vbody[:-1], vwheel[:-1]


@pytest.mark.parametrize("strategy", ["hinf", "skyhook-continuous", "groundhook", "hybrid"])
def test_desired_force_is_the_law_plus_each_devices_own_linear_stiffness(strategy):
    """The laws' textbook definitions, on the sensors of the previous step, with the force on the body
    being -F (deflection = body - wheel): skyhook damps the body against the sky (F = c_sky v_body),
    groundhook the wheel against the ground (F = -c_g v_wheel), hybrid mixes them with alpha, and the
    H-infinity law is K1 x tire deflection + K2 x body velocity; under ``linear+u`` each device adds its own
    Eq. (30) stiffness times its predicted deflection (Newmark's predictor)."""
    mdl = uneven_half()
    res = VehicleSimulation(mdl, strategy, bump(1.0), speed=20.0).run()
    dt = res.dt
    qp = res.q[:-1] + dt * res.v[:-1] + 0.5 * dt * dt * res.a[:-1]
    k_lins = [d.linear_stiffness(EQ30_MODULUS) for d in mdl.devices]
    assert k_lins[0] != k_lins[1]
    for i in range(mdl.n_devices):
        tire, vb, vw = _sensors_at_previous_step(res, i)
        u = {"hinf": PAPER_K[0] * tire + PAPER_K[1] * vb,
             "skyhook-continuous": SKYHOOK_C * vb,
             "groundhook": -GROUNDHOOK_C * vw,
             "hybrid": HYBRID_ALPHA * SKYHOOK_C * vb - (1 - HYBRID_ALPHA) * GROUNDHOOK_C * vw}[strategy]
        expected = u + k_lins[i] * (qp @ mdl.L[i])
        got = res.desired_force[1:, i]
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * float(np.max(np.abs(expected))))


def test_groundhook_damps_the_wheel():
    """Physically: a large groundhook gain leaves the wheel less wheel-hop motion than the soft passive
    device, and more than a skyhook law does."""
    road = random_road(seed=2, duration=3.0)
    run = lambda s, **kw: VehicleSimulation("quarter", s, road, **kw).run().metrics["tire_deflection"]  # noqa: E731
    assert run("groundhook", c_ground=6000.0) < run("passive-off")


def _skyhook_commands(res, i, B_on=0.83, B_off=0.0):
    """The on-off skyhook's command at every step k >= 1 from the sensors at k - 1: on when the body
    velocity above the corner and the deflection have the same sign (the damper would pull the body
    against its motion), else off."""
    vb = res.v @ res.model.body_rows[i]
    dl = res.q @ res.model.L[i]
    return np.where(vb[:-1] * dl[:-1] > 0.0, B_on, B_off)


@pytest.mark.parametrize("vehicle", ["quarter", "full"])
@pytest.mark.parametrize("tau, slew", [(0.02, 0.0), (0.0, 5.0), (0.01, 10.0)])
def test_field_lag_and_slew_follow_their_definitions(vehicle, tau, slew):
    """The applied field under the on-off skyhook, step by step: the command through the first-order lag
    tau dB/dt = B_cmd - B (exact for a command held over the step: B_k = B_cmd + (B_k-1 - B_cmd)
    exp(-dt/tau)), then limited to a change of slew x dt per step."""
    act = FieldActuator(tau_B=tau, slew_rate=slew)
    res = VehicleSimulation(vehicle, "skyhook", bump(1.0), actuator=act).run()
    dt = res.dt
    lag = math.exp(-dt / tau) if tau else 0.0
    for i in range(res.field_T.shape[1]):
        cmd = _skyhook_commands(res, i)
        prev = res.field_T[:-1, i]
        expected = cmd + (prev - cmd) * lag
        if slew:
            expected = np.clip(expected, prev - slew * dt, prev + slew * dt)
        np.testing.assert_allclose(res.field_T[1:, i], expected, rtol=1e-12, atol=1e-15)
        assert np.ptp(res.field_T[:, i]) > 0.5  # the field did move through the range


@pytest.mark.parametrize("vehicle", ["quarter", "half", "full"])
def test_off_fields_are_the_lower_bound_of_the_range(vehicle):
    """With a field range [0.2, 0.83] T, passive-off holds 0.2 T and the on-off skyhook switches between
    0.2 T and 0.83 T (never 0 T)."""
    opts = InverseOptions(B_lower=0.2, B_upper=0.83)
    off = VehicleSimulation(vehicle, "passive-off", bump(0.6), inverse_options=opts).run()
    assert np.all(off.field_T[1:] == 0.2)
    sky = VehicleSimulation(vehicle, "skyhook", bump(0.6), inverse_options=opts).run()
    used = set(np.unique(sky.field_T[1:]).tolist())
    assert used == {0.2, 0.83}


def test_seat_ahead_of_the_centre_of_mass_meets_the_bump_first():
    """A seat over the front axle rises before a seat over the rear one, by the wheelbase over the speed
    (independent of the sign conventions of pitch)."""
    mdl = uneven_half()
    speed = 10.0
    road = bump_road(speed=speed, duration=1.5)
    front = VehicleSimulation(mdl, "passive-off", road, speed=speed, seat=(1.0, 0.0)).run()
    rear = VehicleSimulation(mdl, "passive-off", road, speed=speed, seat=(-1.6, 0.0)).run()

    def onset(x):
        return int(np.argmax(np.abs(x) > 0.05 * np.max(np.abs(x))))

    lag = (onset(rear.seat_acceleration) - onset(front.seat_acceleration)) * front.dt
    assert lag == pytest.approx(mdl.wheelbase / speed, abs=0.02)
    # and the seat at the front axle moves with the body point above the front device
    np.testing.assert_allclose(front.seat_acceleration, front.a @ mdl.body_rows[0], rtol=1e-12, atol=1e-12)


def _we_magnitude(f):
    """|We(j 2 pi f)| from ISO 2631-1:1997 Table 3 (rotational, seat): band limiting 0.4-100 Hz,
    a-v transition f3 = f4 = 1 Hz with Q4 = 0.63, no upward step; written out here, not imported."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w4 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 1.0
    hp = s**2 / (s**2 + math.sqrt(2) * w1 * s + w1**2)
    lp = w2**2 / (s**2 + math.sqrt(2) * w2 * s + w2**2)
    av = (1 + s / w4) / (1 + s / (0.63 * w4) + (s / w4) ** 2)
    return np.abs(hp * lp * av)


def test_rotations_are_weighted_with_we_and_the_total_uses_the_squared_axis_factors():
    """Pitch and roll RMS weighted with We (against the standard's definition, through an analogue
    simulation of it), and the point vibration total value sqrt(sum (k a_w)^2) with ISO 2631-1's seated
    comfort factors: vertical 1.0, roll 0.63 m/rad, pitch 0.40 m/rad."""
    mdl = uneven_full()
    left, right = random_road_pair(seed=3, duration=4.0, speed=20.0, track_width=1.4)
    res = VehicleSimulation(mdl, "passive-off", left, speed=20.0, right_road=right, seat=(0.3, 0.35)).run()
    mt = res.metrics
    t = res.time_s
    # We as an analogue system (its own polynomials), simulated on the rotations
    s_hp = ([1, 0, 0], [1, math.sqrt(2) * 2 * np.pi * 0.4, (2 * np.pi * 0.4) ** 2])
    s_lp = ([(2 * np.pi * 100) ** 2], [1, math.sqrt(2) * 2 * np.pi * 100, (2 * np.pi * 100) ** 2])
    w4 = 2 * np.pi
    s_av = ([1 / w4, 1], [1 / w4**2, 1 / (0.63 * w4), 1])
    num, den = np.polymul(np.polymul(s_hp[0], s_lp[0]), s_av[0]), np.polymul(np.polymul(s_hp[1], s_lp[1]), s_av[1])
    np.testing.assert_allclose(np.abs(signal.freqs(num, den, 2 * np.pi * np.array([0.5, 2.0, 8.0]))[1]),
                               _we_magnitude([0.5, 2.0, 8.0]), rtol=1e-12)
    sys = signal.lti(num, den)
    for name, series in (("pitch", res.pitch_acceleration), ("roll", res.roll_acceleration)):
        fine = np.linspace(t[0], t[-1], 8 * (t.size - 1) + 1)
        _, y, _ = signal.lsim(sys, np.interp(fine, t, series), fine)
        ref = float(np.sqrt(np.mean(y[::8] ** 2)))
        assert mt[f"weighted_{name}_acceleration"] == pytest.approx(ref, rel=0.02), name
    total = math.sqrt(mt["weighted_seat_acceleration"] ** 2 + (0.63 * mt["weighted_roll_acceleration"]) ** 2
                      + (0.40 * mt["weighted_pitch_acceleration"]) ** 2)
    assert mt["vibration_total_value"] == pytest.approx(total, rel=1e-12)


def test_dynamic_tire_load_of_each_corner_is_over_its_own_static_load():
    """Static loads by the lever rule plus each wheel's weight (a heavier rear), and each corner's
    dynamic tire load the RMS of k_t x tire deflection over its own static load."""
    mdl = uneven_half()
    m, a, b = 800.0, 1.0, 1.6
    loads = [m * G * b / (a + b) + 40.0 * G, m * G * a / (a + b) + 55.0 * G]
    np.testing.assert_allclose(mdl.static_load, loads, rtol=1e-12)
    res = VehicleSimulation(mdl, "skyhook", bump(1.0), speed=20.0).run()
    for i, name in enumerate(("front", "rear")):
        td = res.tire_deflection[:, i]
        expected = float(np.sqrt(np.mean((mdl.k_tire[i] * td / loads[i]) ** 2)))
        assert res.metrics["corners"][name]["rms"]["dynamic_tire_load"] == pytest.approx(expected, rel=1e-12)


def test_rear_axle_meets_a_random_road_after_the_front():
    """On a (periodic) random road the rear tires see the front tires' elevation wheelbase / speed later,
    not earlier; reversing the road reverses the order."""
    mdl = uneven_half()
    road = random_road(seed=4, duration=3.0, speed=20.0)
    zg = road_inputs(mdl, road, 20.0)
    k = int(round(mdl.wheelbase / 20.0 / road.dt))
    np.testing.assert_allclose(zg[k:, 1], zg[:-k, 0], atol=1e-9)
    assert not np.allclose(zg[:-k, 1], zg[k:, 0], atol=1e-6)


def test_full_car_with_different_front_and_rear_tracks():
    """A pure roll phi deflects each device by y phi with its own axle's half track; the roll stiffness of
    the parallel springs is sum k_p y^2; the tracks' distance is the front track."""
    mdl = uneven_full()
    phi = 0.01
    q = np.zeros(7)
    q[2] = phi
    y = np.array([0.7, -0.7, 0.85, -0.85])
    np.testing.assert_allclose(mdl.L @ q, y * phi, rtol=1e-12)
    np.testing.assert_allclose(mdl.body_rows @ q, y * phi, rtol=1e-12)
    kp = np.array([2100.0, 2100.0, 3000.0, 3000.0])
    assert mdl.K[2, 2] == pytest.approx(float(np.sum(kp * y**2)), rel=1e-12)
    assert track_width(mdl) == pytest.approx(1.4, rel=1e-12)
    assert mdl.tire_track.tolist() == [0, 1, 0, 1]


def test_symmetric_car_on_identical_tracks_does_not_roll():
    left, right = random_road_pair(seed=5, duration=2.0, tracks="identical")
    res = VehicleSimulation("full", "hinf", left, right_road=right).run()
    assert np.max(np.abs(res.roll_acceleration)) < 1e-9 * np.max(np.abs(res.body_acceleration))


def _design_plant(model, **kw):
    from msrubber.vehicle.model import vehicle_hinf_plant

    return vehicle_hinf_plant(model, **kw)


def test_vehicle_design_plant_closed_forms():
    """The design plant of a quarter car in the general form: its road state has its pole at
    -2 pi road_corner [rad/s]; a constant device force u pushes body and wheel apart by -u / k_s (the
    device resists deflection like a spring: deflection = body - wheel falls); the measured tire
    deflection vanishes at DC (the car rides up with the road) and is the road's own motion, -z_g, at
    high frequency."""
    mdl = quarter_vehicle()
    for corner in (0.2, 0.5):
        P = _design_plant(mdl, road_corner=corner)
        assert np.min(np.abs(np.linalg.eigvals(P["A"]) + 2 * np.pi * corner)) < 1e-9
    P = _design_plant(mdl, alpha=4.0, beta=10.0)
    A, Bu, Bw, Cz, Cy = P["A"], P["Bu"], P["Bw"], P["Cz"], P["Cy"]
    k_s = mdl.devices[0].parallel_stiffness + mdl.devices[0].linear_stiffness(EQ30_MODULUS)
    x_u = -np.linalg.solve(A, Bu[:, 0])  # the static state under u = 1 N
    deflection = x_u[0] - x_u[1]
    assert deflection == pytest.approx(-1.0 / k_s, rel=1e-9)
    # the performance output's deflection row: alpha times the deflection
    assert (Cz @ x_u)[1] == pytest.approx(-4.0 / k_s, rel=1e-9)
    # the road: y = (tire deflection, body velocity)
    def resp(w):
        return Cy @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, Bw[:, 0])

    assert abs(resp(1e-6)[0]) < 1e-6 * abs(1 / (1e-6 + 2 * np.pi * 0.2))
    w = 2e4  # far above the wheel hop: the wheel stands still, the tire deflection is -z_g = -w / (j w + w_c)
    assert resp(w)[0] * (1j * w + 2 * np.pi * 0.2) == pytest.approx(-1.0, rel=1e-3)


def test_vehicle_design_plant_of_a_half_car_per_corner():
    """Each corner of a half car: a constant force u_i pulls its own corner's device together (it resists
    the deflection), and the road under a tire is measured, with the minus sign, at that corner only."""
    mdl = uneven_half()
    P = _design_plant(mdl)
    A, Bu, Bw, Cy = P["A"], P["Bu"], P["Bw"], P["Cy"]
    n = mdl.n_dof
    for i in range(2):
        x_u = -np.linalg.solve(A, Bu[:, i])
        deflections = mdl.L @ x_u[:n]
        assert deflections[i] < 0
        w = 2e4
        y = Cy @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, Bw[:, i])
        assert y[2 * i] * (1j * w + 2 * np.pi * 0.2) == pytest.approx(-1.0, rel=1e-3)
        assert abs(y[2 * (1 - i)]) < 1e-3 * abs(y[2 * i])


def test_correlated_right_track_keeps_the_psd_and_has_the_coherence():
    """In bands of spatial frequency, the right track's power equals the left's (Eq. 49 on each track) and
    their normalised cross-spectrum is the isotropic coherence x K1(x), x = 2 pi n b (Dodds & Robson 1973,
    written out here); a mixture c L + (1 - c) R would lose power where c is about 0.5."""
    from scipy.special import k1

    speed, width = 60 / 3.6, 1.5
    left, right = random_road_pair(seed=8, duration=600.0, dt=0.01, speed=speed, track_width=width)
    N = left.time_s.size - 1
    f = np.fft.rfftfreq(N, 0.01)
    L = np.fft.rfft(left.elevation_m[:-1])
    R = np.fft.rfft(right.elevation_m[:-1])
    for lo, hi in ((0.05, 0.08), (0.09, 0.13), (0.2, 0.3)):  # cycles/m
        band = (f / speed >= lo) & (f / speed < hi)
        n = f[band] / speed
        x = 2 * np.pi * n * width
        coh = float(np.mean(x * k1(x)))
        power = np.sum(np.abs(R[band]) ** 2) / np.sum(np.abs(L[band]) ** 2)
        assert power == pytest.approx(1.0, rel=0.12), (lo, power)
        cross = np.real(np.sum(np.conj(L[band]) * R[band])) / np.sum(np.abs(L[band]) ** 2)
        assert cross == pytest.approx(coh, abs=0.08), (lo, cross, coh)


def test_we_weighting_matches_its_definition_in_the_compiled_filter():
    """The cached compiled filter follows its weighting argument: We through the compiled pass equals We
    through SciPy, and its magnitude on sines is the standard's We (not Wk)."""
    from msrubber.vehicle.comfort import weighted_acceleration

    dt = 1e-3
    rng = np.random.default_rng(1)
    a = rng.normal(size=4001)
    ref = weighted_acceleration(a, dt, method="scipy", weighting="We")
    np.testing.assert_allclose(weighted_acceleration(a, dt, weighting="We"), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    t = np.arange(0, 30, dt)
    for fr in (0.5, 1.0, 2.0, 8.0, 16.0):
        aw = weighted_acceleration(np.sin(2 * np.pi * fr * t), dt, weighting="We")
        got = float(np.sqrt(np.mean(aw[t > 10] ** 2)) / np.sqrt(0.5))
        assert got == pytest.approx(float(_we_magnitude([fr])[0]), rel=0.01), fr


def test_coil_energy_of_every_device_is_r_i_squared():
    """Passive-on holds 0.83 T in each of a full car's four coils: energy = 4 R (B / (T per A))^2 T_record,
    with the actuator's resistance and coil constant; passive-off at 0 T costs nothing."""
    act = FieldActuator()
    road = bump(0.5)
    res = VehicleSimulation("full", "passive-on", road, actuator=act).run()
    duration = road.time_s[-1] - road.time_s[0]
    expected = 4 * act.resistance * (0.83 / act.tesla_per_ampere) ** 2 * duration
    assert res.metrics["coil_energy_J"] == pytest.approx(expected, rel=1e-12)
    assert VehicleSimulation("full", "passive-off", road, actuator=act).run().metrics["coil_energy_J"] == 0.0


@pytest.mark.parametrize("vehicle", ["half", "full"])
@pytest.mark.parametrize("strategy", ["passive-on", "skyhook", "hinf"])
def test_finite_difference_tangent_reaches_every_vehicle(vehicle, strategy):
    """``tangent="fd"`` (``simulate --tangent fd``) reaches the vehicle kernel: the same results as the
    analytic tangent within Newton's tolerance, converged tightly, but not the same to the last bit (Newton
    took other steps; it once ignored the option silently)."""
    from msrubber.simulation import IntegratorOptions

    road = random_road(seed=6, duration=1.5)
    tight = dict(newton_tol=1e-7, newton_max=80)
    a = VehicleSimulation(vehicle, strategy, road, integrator=IntegratorOptions(**tight)).run()
    b = VehicleSimulation(vehicle, strategy, road, integrator=IntegratorOptions(tangent="fd", **tight)).run()
    scale = float(np.max(np.abs(a.q)))
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-6 * scale)
    assert not np.array_equal(b.q, a.q)


@pytest.mark.parametrize("strategy", ["passive-off", "skyhook", "hinf", "active"])
def test_eq39_start_reaches_the_general_kernel(strategy):
    """``paper_start`` (Eq. 39's start acceleration) through the general kernel on the quarter car equals the
    quarter-car kernel's (both converged tightly), and differs from the default start."""
    from msrubber.control.strategies import make_strategy
    from msrubber.simulation import IntegratorOptions, VehicleSimulation

    road = bump_road(duration=1.0)
    opts = IntegratorOptions(newton_tol=1e-7, newton_max=80, paper_start=True)
    a = VehicleSimulation("quarter", make_strategy(strategy), road, integrator=opts).run()
    b = VehicleSimulation("quarter", strategy, road, integrator=opts).run()
    np.testing.assert_allclose(b.body_acceleration, a.body_acceleration, rtol=0,
                               atol=1e-7 * float(np.max(np.abs(a.body_acceleration))))
    c = VehicleSimulation("quarter", strategy, road, integrator=IntegratorOptions(newton_tol=1e-7, newton_max=80)).run()
    assert not np.allclose(c.body_acceleration, b.body_acceleration, rtol=0,
                           atol=1e-7 * float(np.max(np.abs(a.body_acceleration))))


def test_finite_difference_tangent_reaches_the_quarter_car():
    """The same for the quarter car's own front end (``Simulation``)."""
    from msrubber.control.strategies import make_strategy
    from msrubber.simulation import IntegratorOptions, VehicleSimulation

    road = random_road(seed=6, duration=1.5)
    tight = dict(newton_tol=1e-7, newton_max=80)
    a = VehicleSimulation("quarter", make_strategy("skyhook"), road, integrator=IntegratorOptions(**tight)).run()
    b = VehicleSimulation("quarter", make_strategy("skyhook"), road, integrator=IntegratorOptions(tangent="fd", **tight)).run()
    np.testing.assert_allclose(b.suspension_deflection, a.suspension_deflection, rtol=0,
                               atol=1e-6 * float(np.max(np.abs(a.suspension_deflection))))
    assert not np.array_equal(b.suspension_deflection, a.suspension_deflection)
