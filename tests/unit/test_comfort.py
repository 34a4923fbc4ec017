"""ISO 2631-1 Wk weighting, VDV, tire load, field actuator and the added controllers."""

from __future__ import annotations

import numpy as np
import pytest

from msrubber.control import LTIPlant, closed_loop_matrices, lqr_gain
from msrubber.control.strategies import ALL_STRATEGIES, ALL_STATES, make_strategy, paper_strategy
from msrubber.roads import bump_road, random_road
from msrubber.simulation import VehicleSimulation
from msrubber.vehicle import hinf_plant_matrices
from msrubber.vehicle.actuator import FieldActuator
from msrubber.vehicle.comfort import dynamic_tire_load, vdv, weighted_acceleration, weighted_rms, wk_magnitude

# ISO 2631-1:1997, Table 3: Wk weighting factors x 1000 at the nominal one-third-octave band frequencies
ISO_WK = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352, 0.5: 418, 0.63: 459,
          0.8: 477, 1: 482, 1.25: 484, 1.6: 494, 2: 531, 2.5: 631, 3.15: 804, 4: 967, 5: 1039, 6.3: 1054, 8: 1036,
          10: 988, 12.5: 902, 16: 768, 20: 636, 25: 513, 31.5: 405, 40: 314, 50: 246, 63: 186, 80: 132, 100: 88.7,
          125: 54.0, 160: 28.5, 200: 15.2, 250: 7.9, 315: 3.98, 400: 1.95}


def test_wk_matches_the_standard_table():
    f = np.array(list(ISO_WK))
    table = np.array(list(ISO_WK.values())) / 1000
    assert np.max(np.abs(wk_magnitude(f) / table - 1)) < 0.005  # the table's three digits: <= 0.3 % seen


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 1.0 / 1200, 1e-4])
@pytest.mark.parametrize("design", ["prewarped", "oversampled"])
def test_digital_weighting_matches_the_standard_table(dt, design):
    """The digital Wk's magnitude (the compiled filter's own second-order sections, at its internal rate)
    against ISO 2631-1 Table 3 over the usable band (0.5-80 Hz, up to 0.08 of the internal rate): within
    1 % up to 63 Hz (the pre-warped filter's 0.75 % at 1 kHz plus the table's rounding to three digits)
    and 2 % at 80 Hz (its 1.4 %: the bilinear map's warping of the 1/f slope above 12.5 Hz)."""
    from scipy import signal

    from msrubber.vehicle.comfort import _wk_design

    fir, m, sos = _wk_design(dt, "Wk", design)
    f = np.array([x for x in ISO_WK if 0.5 <= x <= min(80.0, 0.08 * m / dt)])
    table = np.array([ISO_WK[x] for x in f]) / 1000
    h = np.abs(signal.sosfreqz(sos, worN=f, fs=m / dt)[1])
    assert np.max(np.abs(h / table - 1)[f <= 63.0]) < 0.01
    assert np.max(np.abs(h / table - 1)) < 0.02


def test_prewarped_and_oversampled_weightings_agree_on_a_simulation():
    """The default (pre-warped at the simulation's rate) and the earlier 4 kHz filter give the same a_w
    and VDV to 3e-4 on the paper's random road (measured: 5e-5 to 1.3e-4)."""
    from msrubber.control.strategies import make_strategy
    from msrubber.roads import random_road
    from msrubber.simulation import VehicleSimulation

    res = VehicleSimulation("quarter", make_strategy("skyhook"), random_road(seed=1)).run()
    dt = 1e-3
    a = weighted_acceleration(res.body_acceleration, dt)
    b = weighted_acceleration(res.body_acceleration, dt, design="oversampled")
    assert np.sqrt(np.mean(a**2)) == pytest.approx(np.sqrt(np.mean(b**2)), rel=3e-4)
    assert np.sum(a**4) ** 0.25 == pytest.approx(np.sum(b**4) ** 0.25, rel=3e-4)


@pytest.mark.parametrize("f", [0.5, 1.0, 5.0, 12.5, 31.5, 63.0, 80.0])
def test_digital_weighting_is_accurate_in_the_usable_band(f):
    """A sine through the filter at 1 kHz: its steady a_w against the analogue Wk, within 1 % (1.5 % at
    80 Hz, where the pre-warped filter is 1.4 % low; the 4 kHz design is within 0.2 % there)."""
    dt = 1e-3
    t = np.arange(0, 30, dt)
    for design, rel in (("prewarped", 0.015 if f >= 80 else 0.01), ("oversampled", 0.01)):
        aw = weighted_acceleration(np.sin(2 * np.pi * f * t), dt, design=design)
        steady = aw[t > 10]
        assert np.sqrt(np.mean(steady**2)) / np.sqrt(0.5) == pytest.approx(float(wk_magnitude([f])[0]), rel=rel)


def test_vdv_and_weighted_rms_of_a_sine():
    dt, f = 1e-3, 5.0
    t = np.arange(0, 40, dt)
    a = 2.0 * np.sin(2 * np.pi * f * t)
    w = float(wk_magnitude([f])[0])
    assert weighted_rms(a, dt) == pytest.approx(2.0 * w / np.sqrt(2), rel=0.01)
    # VDV of a sine of amplitude A over T: A (3T/8)^(1/4)
    assert vdv(a, dt) == pytest.approx(2.0 * w * (3 * 40 / 8) ** 0.25, rel=0.01)


def test_dynamic_tire_load_definition():
    x = np.array([0.001, -0.001])
    assert dynamic_tire_load(x, 2e5, 400.0, 50.0) == pytest.approx(2e5 * 0.001 / (450 * 9.80665))


def test_lag_and_slew_shape_the_field():
    road = random_road(seed=1, duration=1.0)
    ideal = VehicleSimulation("quarter", paper_strategy("skyhook"), road).run()
    lagged = VehicleSimulation("quarter", paper_strategy("skyhook"), road, actuator=FieldActuator(tau_B=0.02)).run()
    slewed = VehicleSimulation("quarter", paper_strategy("skyhook"), road, actuator=FieldActuator(slew_rate=10.0)).run()
    assert set(np.unique(ideal.field_T)) <= {0.0, 0.83}
    assert len(np.unique(lagged.field_T)) > 10  # the lag fills in the switching
    assert np.max(np.abs(np.diff(slewed.field_T[:, 0]))) <= 10.0 * road.dt * (1 + 1e-9)
    assert lagged.rms["body_acceleration"] != ideal.rms["body_acceleration"]


def test_coil_energy():
    road = bump_road(duration=1.0)
    on = VehicleSimulation("quarter", paper_strategy("passive-on"), road).run()
    act = FieldActuator()
    assert on.coil_energy == pytest.approx(act.resistance * (0.83 / act.tesla_per_ampere) ** 2 * 1.0, rel=1e-9)
    assert VehicleSimulation("quarter", paper_strategy("passive-off"), road).run().coil_energy == 0.0


def test_lqr_stabilises_the_linear_quarter_car():
    plant = LTIPlant(**hinf_plant_matrices(measure=ALL_STATES))
    K = lqr_gain(plant)
    A_cl = closed_loop_matrices(plant, -K)[0]
    assert np.all(np.linalg.eigvals(A_cl).real < 0)


def test_new_controllers_signs():
    """Skyhook pushes against the body velocity, groundhook against the wheel velocity."""
    sky = make_strategy("skyhook-continuous")
    gh = make_strategy("groundhook")
    assert sky.kernel_spec(0, 0.83)[2][2] > 0  # u = c dz_s/dt: the body feels -u
    assert gh.kernel_spec(0, 0.83)[2][3] < 0  # u = -c dz_t/dt: the wheel feels +u


@pytest.mark.parametrize("dt", [1e-3, 5e-4, 2e-3, 1 / 3000, 2.5e-4, 1e-4])
@pytest.mark.parametrize("design", ["prewarped", "oversampled"])
def test_cached_compiled_weighting_equals_a_freshly_designed_one(dt, design):
    """The Wk filters are designed once per rate and run in one compiled pass; SciPy's resample_poly and
    sosfilt with a freshly designed filter are the reference (the same to 1e-12, in practice bit for bit)."""
    rng = np.random.default_rng(int(1 / dt))
    a = rng.normal(size=4001) + np.sin(2 * np.pi * 3.0 * dt * np.arange(4001))
    ref = weighted_acceleration(a, dt, method="scipy", design=design)
    fast = weighted_acceleration(a, dt, design=design)
    assert np.max(np.abs(fast - ref)) <= 1e-12 * np.max(np.abs(ref))
    if design == "prewarped":
        assert weighted_rms(a, dt) == pytest.approx(float(np.sqrt(np.mean(ref**2))), rel=1e-12)
        assert vdv(a, dt) == pytest.approx(float(np.sum(ref**4 * dt) ** 0.25), rel=1e-12)


def test_run_metrics_equal_the_definitions():
    """The compiled metrics of a run (one pass) against each metric computed on its own with numpy."""
    from msrubber.control.strategies import make_strategy
    from msrubber.roads import random_road
    from msrubber.simulation import VehicleSimulation

    road = random_road(seed=5, duration=3.0)
    sim = VehicleSimulation("quarter", make_strategy("skyhook"), road)
    res = sim.run()
    dt = road.dt
    ref = weighted_acceleration(res.body_acceleration, dt, method="scipy")
    car = res.to_dict()["car"]
    sd, td = res.suspension_deflection[:, 0], res.tire_deflection[:, 0]
    expected = {
        "body_acceleration": np.sqrt(np.mean(res.body_acceleration**2)),
        "suspension_deflection": np.sqrt(np.mean(sd**2)),
        "tire_deflection": np.sqrt(np.mean(td**2)),
        "weighted_body_acceleration": np.sqrt(np.mean(ref**2)),
        "dynamic_tire_load": dynamic_tire_load(td, car["k_t"], car["m_s"], car["m_t"]),
        "peak_body_acceleration": np.max(np.abs(res.body_acceleration)),
        "vdv": np.sum(ref**4 * dt) ** 0.25,
        "coil_energy_J": 4.0 * np.sum((res.field_T[1:] / 0.25) ** 2) * dt,  # R = 4 ohm, 0.25 T/A
    }
    for key, value in expected.items():
        assert res.metrics[key] == pytest.approx(float(value), rel=1e-12), key
    # Monte Carlo's path (no time series) gives the same numbers
    assert sim.measure() == pytest.approx(res.measure(), rel=1e-14)
