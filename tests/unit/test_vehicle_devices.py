"""The MR damper (Bouc-Wen, Spencer et al. 1997) as a vehicle device in the one engine, beside MS rubber.

Independent checks: the quarter car with the damper against a stiff ODE solver (scipy's Radau on the
continuous equations, written here), the damper's force in a car against the damper kernel driven by the
car's own deflection history, dissipation, each law's command in the damper's range, and the vehicle
file's errors.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from msrubber.cli import cli
from msrubber.exceptions import ParameterError
from msrubber.mrdamper.kernels import simulate_path
from msrubber.parameter_sets import spencer1997
from msrubber.roads import RoadProfile, bump_road
from msrubber.simulation.vehicle import VehicleSimulation
from msrubber.vehicle.device import MRDamperDevice
from msrubber.vehicle.model import load_vehicle, vehicle_from_dict

SPENCER = spencer1997.damper
QUARTER_MR = {"type": "quarter", "device": {"type": "mr-damper", "parameters": "spencer1997"}}


def _smooth_road(duration=0.6, dt=1e-4, height=0.03, f=3.0):
    """A raised-cosine bump of one period 1/f [s], smooth enough for a stiff ODE solver."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    z = np.where(t < 1 / f, 0.5 * height * (1 - np.cos(2 * np.pi * f * t)), 0.0)
    return RoadProfile(t, z, "file", "raised cosine"), (lambda s: 0.5 * height * (1 - np.cos(2 * np.pi * f * s))
                                                         if s < 1 / f else 0.0)


def _radau_quarter_car(zg, duration, u, model, dev):
    """The quarter car with the damper, written from Spencer's equations as one ODE (states z_s, z_t, their
    rates, Bouc-Wen z and y) and solved by Radau: ``m_s z_s'' = -k_p x - c_p x' - F``, ``m_t z_t'' = k_p x
    + c_p x' + F - k_t (z_t - z_g)``, ``F = c1 y' + k1 x`` (the preload left out), x = z_s - z_t."""
    p = dev.parameters
    alpha, c0, c1 = p.alpha_a + p.alpha_b * u, p.c0a + p.c0b * u, p.c1a + p.c1b * u
    ms, mt = model.M[0, 0], model.M[1, 1]
    kp, cp, kt = dev.parallel_stiffness, dev.damping, model.k_tire[0]

    def rhs(t, s):
        zs, zt, vs, vt, z, y = s
        x, xd = zs - zt, vs - vt
        yd = (alpha * z + c0 * xd + p.k0 * (x - y)) / (c0 + c1)
        w = xd - yd
        zd = -p.gamma * abs(w) * z * abs(z) ** (p.n - 1) - p.beta * w * abs(z) ** p.n + p.A * w
        F = c1 * yd + p.k1 * x
        return [vs, vt, (-kp * x - cp * xd - F) / ms, (kp * x + cp * xd + F - kt * (zt - zg(t))) / mt, zd, yd]

    t_eval = np.linspace(0.0, duration, 601)
    sol = solve_ivp(rhs, (0.0, duration), np.zeros(6), method="Radau", rtol=1e-10, atol=1e-12, t_eval=t_eval,
                    max_step=2e-4)
    assert sol.success
    return sol.t, sol.y


@pytest.mark.parametrize("strategy,u", [("passive-off", 0.0), ("passive-on", spencer1997.COMMAND_MAX_V)])
def test_the_quarter_car_with_an_mr_damper_agrees_with_a_stiff_ode_solver(strategy, u):
    road, zg = _smooth_road()
    dev = MRDamperDevice(SPENCER, spencer1997.COMMAND_MAX_V, max_substep=1e-5)
    model = vehicle_from_dict({"type": "quarter", "device": dev})
    res = VehicleSimulation(model, strategy, road).run()
    t, y = _radau_quarter_car(zg, 0.6, u, model, dev)
    idx = np.rint(t / road.dt).astype(int)
    for engine, ref in ((res.q[idx, 0], y[0]), (res.q[idx, 1], y[1]), (res.v[idx, 0], y[2])):
        assert np.max(np.abs(engine - ref)) < 3e-5 * np.max(np.abs(ref)), strategy  # measured: 6e-6
    assert np.all(res.field_T[1:, 0] == u)


@pytest.mark.parametrize("road", ["bump", "random"])
def test_the_dampers_force_in_a_car_is_the_damper_kernels_force_on_the_cars_deflection(road):
    """MS rubber and the damper in one car under on-off skyhook: the damper's force equals the damper model
    run alone on its deflection, Newmark rate and applied command, from rest at its start deflection
    (``[x, x', z, y] = [x0, 0, 0, x0]``). A half car on the bump (the damper at the rear; x0 = 0), and a full
    car on a random road with independent tracks (the damper at the rear left): its four tires start at
    elevations off one plane, so the static position warps the body and x0 is not 0."""
    from msrubber.roads import random_road_pair

    damper = {"device": {"type": "mr-damper", "parameters": "spencer1997"}}
    if road == "bump":
        model = vehicle_from_dict({"type": "half", "body_mass": 1043.0, "pitch_inertia": 1478.0,
                                   "front_distance": 1.194, "rear_distance": 1.306, "rear": damper})
        res = VehicleSimulation(model, "skyhook", bump_road(duration=1.0)).run()
        rear = model.device_names.index("rear")
    else:
        model = vehicle_from_dict({"type": "full", "body_mass": 2086.5, "pitch_inertia": 2955.7, "roll_inertia": 1078.5,
                                   "front_distance": 1.194, "rear_distance": 1.306, "front_track": 2.2,
                                   "rear_track": 2.2, "rear_left": damper})
        left, right = random_road_pair(64e-6, 60 / 3.6, 1.0, 1e-3, 2, "independent")
        res = VehicleSimulation(model, "skyhook", left, speed=60 / 3.6, right_road=right).run()
        rear = model.device_names.index("rear_left")
    dev = model.devices[rear]
    x = res.q @ model.L[rear]
    xd = res.v @ model.L[rear]
    u = res.field_T[:, rear]
    assert set(np.unique(u[1:])) == {0.0, spencer1997.COMMAND_MAX_V}  # on-off between the damper's bounds
    assert (abs(x[0]) > 1e-6) == (road == "random")  # random: 25 um
    F, _, bad = simulate_path(x[1:], xd[1:], u[1:], res.dt, dev.substeps(res.dt), SPENCER.as_array(),
                              np.array([x[0], xd[0], 0.0, x[0]]))
    assert bad == 0
    np.testing.assert_allclose(res.device_force[1:, rear], F - SPENCER.f0, rtol=0, atol=1e-6 * np.max(np.abs(F)))
    # the others are MS rubber: their field is in tesla, on-off between 0 and the top of the field range
    assert set(np.unique(np.delete(res.field_T[1:], rear, axis=1))) <= {0.0, 0.83}


@pytest.mark.parametrize("strategy", ["passive-off", "passive-on", "skyhook", "hinf", "skyhook-continuous",
                                      "groundhook", "hybrid"])
def test_every_law_runs_with_the_damper_and_its_commands_stay_in_range_and_it_dissipates(strategy):
    model = load_vehicle(QUARTER_MR)
    res = VehicleSimulation(model, strategy, bump_road(duration=1.0)).run()
    u = res.field_T[:, 0]
    assert np.all((u >= 0.0) & (u <= spencer1997.COMMAND_MAX_V))
    # the damper's work on the car over the run: the Bouc-Wen loop dissipates (its power integrated, less the
    # elastic k1 part, whose work is a potential)
    x = res.q @ model.L[0]
    xd = res.v @ model.L[0]
    F = res.device_force[:, 0] - SPENCER.k1 * x
    work = np.sum(0.5 * (F[1:] * xd[1:] + F[:-1] * xd[:-1])) * res.dt
    assert work > 0.0
    d = res.to_dict()
    assert np.isfinite(d["rms"]["body_acceleration"])
    if strategy == "passive-off":
        assert d["coil_energy_J"] == 0.0
    if strategy == "passive-on":  # u^2 / R over the run
        assert d["coil_energy_J"] == pytest.approx(2.25**2 / 4.0 * 1.0, rel=1e-9)


def test_the_semi_active_force_law_gets_its_force_from_the_dampers_inverse():
    """Where the command is inside its range, the damper's force on the step equals the desired force up to the
    inverse's prediction of the deflection (the force is commanded on the predicted deflection, then the
    deflection moves by Newton): the median mismatch is small compared with the force."""
    model = load_vehicle(QUARTER_MR)
    res = VehicleSimulation(model, "skyhook-continuous", bump_road(duration=0.5), force_mode="u").run()
    u = res.field_T[1:, 0]
    inside = (u > 1e-3) & (u < spencer1997.COMMAND_MAX_V - 1e-3)
    assert inside.sum() > 20
    err = np.abs(res.device_force[1:, 0] - res.desired_force[1:, 0])[inside]
    assert np.median(err) < 0.05 * np.median(np.abs(res.desired_force[1:, 0][inside]))


def test_the_damper_tangent_options_agree():
    model = load_vehicle(QUARTER_MR)
    from msrubber.simulation.options import IntegratorOptions

    a = VehicleSimulation(model, "hinf", bump_road(duration=0.5)).run()
    b = VehicleSimulation(model, "hinf", bump_road(duration=0.5), integrator=IntegratorOptions(tangent="fd")).run()
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)


def test_the_damper_in_a_vehicle_file_and_on_the_command_line(tmp_path):
    bw = tmp_path / "damper.json"
    bw.write_text(json.dumps(SPENCER.to_dict()))
    (tmp_path / "car.json").write_text(json.dumps(
        {"type": "quarter", "device": {"type": "mr-damper", "parameters": "damper.json", "command_max": 2.25}}))
    model = load_vehicle(str(tmp_path / "car.json"))  # the parameter file relative to the vehicle file
    assert model.devices[0].parameters == SPENCER.__class__.from_dict(SPENCER.to_dict())
    r = CliRunner().invoke(cli, ["simulate", "--vehicle", str(tmp_path / "car.json"), "--strategy", "skyhook",
                                 "--json", "--duration", "0.5"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["vehicle"] == "quarter" and d["rms"]["body_acceleration"] > 0


@pytest.mark.parametrize("device,message", [
    ({"type": "mr-damper"}, "needs 'parameters'"),
    ({"type": "mr-damper", "parameters": "nope"}, "nope"),
    ({"type": "mr-damper", "parameters": "spencer1997", "layers": 4}, "unknown key 'layers'"),
    ({"type": "mr-damper", "parameters": "spencer1997", "command_max": -1.0}, "command_max"),
    ({"type": "mr-damper", "parameters": "spencer1997", "command_max": float("nan")}, "command_max"),
    ({"type": "mr-damper", "parameters": "spencer1997", "parallel_stiffness": -5.0}, "parallel_stiffness"),
    ({"type": "mr-damper", "parameters": {**SPENCER.to_dict(), "c1b": -1e5}, "command_max": 2.0}, "c1"),
    ({"type": "mr-damper", "parameters": {**SPENCER.to_dict()}}, "command_max"),
    ({"type": "magnet"}, "type"),
])
def test_a_bad_damper_in_a_vehicle_file_is_refused_by_name(device, message):
    with pytest.raises(ParameterError, match=message):
        vehicle_from_dict({"type": "quarter", "device": device})


@pytest.mark.parametrize("name", ["quarter", "half", "full"])
def test_the_built_in_cars_with_the_damper_have_the_ms_rubber_cars_static_stiffness(name):
    """``<car>-mr`` is the car with Spencer's damper at every corner beside a spring of the MS-rubber corner's
    static stiffness: its K is the MS-rubber car's plus the rubber's Eq. (30) 8000 N/m at every device, and
    M, L and the tires are the same."""
    ms, mr = load_vehicle(name), load_vehicle(f"{name}-mr")
    assert all(d.type_name == "mr-damper" for d in mr.devices) and mr.device_names == ms.device_names
    np.testing.assert_array_equal(mr.M, ms.M)
    np.testing.assert_array_equal(mr.L, ms.L)
    np.testing.assert_allclose(mr.K, ms.K + sum(8000.0 * np.outer(ell, ell) for ell in ms.L), rtol=1e-14)
    np.testing.assert_allclose(mr.C, ms.C - sum(200.0 * np.outer(ell, ell) for ell in ms.L), atol=1e-9)


def test_montecarlo_runs_a_car_with_a_damper_file_from_another_folder(tmp_path, monkeypatch):
    """The job stores the vehicle with the damper's parameters inline, so it runs (and resumes) wherever it is
    started; the damper's realisation equals VehicleSimulation.measure on the same road."""
    folder = tmp_path / "cars"
    folder.mkdir()
    (folder / "damper.json").write_text(json.dumps(SPENCER.to_dict()))
    (folder / "car.json").write_text(json.dumps(
        {"type": "half", "body_mass": 1043.0, "pitch_inertia": 1478.0, "front_distance": 1.194,
         "rear_distance": 1.306, "front": {"device": {"type": "mr-damper", "parameters": "damper.json",
                                                       "command_max": 2.25}}}))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "mc"
    r = CliRunner().invoke(cli, ["montecarlo", "--vehicle", "cars/car.json", "--strategies", "passive-off,skyhook",
                                 "--realizations", "2", "--duration", "0.5", "--workers", "1", "--json", "--quiet",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    job = json.loads((out / "manifest.json").read_text())["config"]
    assert "damper.json" not in json.dumps(job) and json.dumps(job).count('"alpha_b"') == 1  # inline
    d = json.loads(r.output)
    assert set(d["strategies"]) == {"passive-off", "skyhook"}
    assert all(np.isfinite(v["body_acceleration"]["mean"]) for v in d["strategies"].values())


def test_a_study_takes_a_built_in_car_with_the_damper():
    from msrubber.study.spec import parse_study

    st = parse_study('[study]\nname = "mr"\n[vehicle]\ntype = "half-mr"\n[[roads]]\nname = "bump"\n'
                     'kind = "bump"\nspeed_kmh = 30\n')
    assert st.vehicle == "half-mr" and not st.builtin_quarter


def test_the_shipped_utfsm_damper_reproduces_the_measured_records():
    """The built-in ``utfsm2022`` set (identified from the 30 full records) predicts the decimated records in
    tests/data to the per-record errors of its fit (7.7-20 %), at every current: measured data, not the
    model's own."""
    from pathlib import Path

    from msrubber.identification.records import import_utfsm
    from msrubber.identification.rig_fit import relative_rms_error
    from msrubber.mrdamper import simulate_force
    from msrubber.parameter_sets import get_damper_parameter_set

    params, top = get_damper_parameter_set("utfsm2022")
    assert top == 1.0 and params.command_unit == "A"
    folder = Path(__file__).resolve().parents[1] / "data" / "mr-damper-utfsm"
    errors = {}
    for f in sorted(folder.glob("*.txt")):
        rec = import_utfsm(f)
        force, bad = simulate_force(params, rec.motion, np.gradient(rec.motion, rec.dt), rec.excitation, rec.dt)
        assert bad == 0
        errors[f.name] = relative_rms_error(rec.load, force)
    assert len(errors) == 30 and max(errors.values()) < 0.25 and np.median(list(errors.values())) < 0.16, errors
    # a car with it runs every law
    res = VehicleSimulation(vehicle_from_dict({"type": "quarter", "device": {"type": "mr-damper",
                                                                             "parameters": "utfsm2022"}}),
                            "skyhook", bump_road(duration=0.5)).run()
    assert set(np.unique(res.field_T[1:, 0])) <= {0.0, 1.0}


def test_a_study_identifies_an_mr_damper_from_rig_records_and_runs_it_in_the_car(tmp_path):
    """``[device] model = "bouc-wen"`` with records: the damper is fitted (then cached), put at every corner,
    and the strategies run with it; its simulation equals VehicleSimulation of the same car built by hand
    from the fitted parameters. Errors name the key."""
    from msrubber.scenario import build_road
    from msrubber.study.pipeline import run_study
    from msrubber.study.spec import StudyError, parse_study

    data = Path(__file__).resolve().parents[1] / "data" / "mr-damper-utfsm"
    r = CliRunner().invoke(cli, ["records", "import", str(data / "5mm3Hz0A.txt"), str(data / "5mm3Hz1A.txt"),
                                 "--out-dir", str(tmp_path), "-q"])
    assert r.exit_code == 0, r.output
    text = ('[study]\nname = "mr"\n[device]\nrecords = ["5mm3Hz0A.csv", "5mm3Hz1A.csv"]\n[device.fit]\nstarts = 1\n'
            '[control]\nstrategies = ["passive-off", "skyhook"]\n'
            '[[roads]]\nname = "bump"\nkind = "bump"\nspeed_kmh = 90.0\nduration = 0.5\n')
    (tmp_path / "mr.toml").write_text(text)
    res = run_study(tmp_path / "mr.toml", tmp_path / "out")
    assert [s.stage for s in res.stages][:2] == ["device", "material"] and res.stages[0].status == "ran"
    assert res.device["relative_rms_error"]["overall"] < 0.25
    params = res.device["parameters"]
    car = vehicle_from_dict({"type": "quarter", "device": {"type": "mr-damper", "parameters": params,
                                                           "command_max": 1.0}})
    left, _, speed = build_road(res.study.roads[0], car)
    ref = VehicleSimulation(car, "skyhook", left, speed=speed).run().metrics
    assert res.results["bump"]["skyhook"]["body_acceleration"]["mean"] == pytest.approx(ref["body_acceleration"],
                                                                                       rel=1e-12)
    assert (tmp_path / "out" / "device.json").exists() and "MR damper" in (tmp_path / "out" / "report.md").read_text()
    again = run_study(tmp_path / "mr.toml", tmp_path / "out")
    assert again.stages[0].status == "cached"
    with pytest.raises(StudyError, match="device.records"):
        parse_study(text.replace('records = ["5mm3Hz0A.csv", "5mm3Hz1A.csv"]\n', 'command_max = 1.0\n'),
                    base=tmp_path)
    with pytest.raises(StudyError, match="not both"):
        parse_study('[material]\nrecords = ["5mm3Hz0A.csv"]\n' + text, base=tmp_path)



def test_explore_takes_a_car_with_the_damper(tmp_path):
    """The Pareto search runs on ``quarter-mr`` (the damper's car by its built-in name) and on a
    vehicle file with a damper file beside it."""
    (tmp_path / "damper.json").write_text(json.dumps(SPENCER.to_dict()))
    (tmp_path / "car.json").write_text(json.dumps(
        {"type": "quarter", "device": {"type": "mr-damper", "parameters": "damper.json", "command_max": 2.25}}))
    for i, vehicle in enumerate(("quarter-mr", str(tmp_path / "car.json"))):
        r = CliRunner().invoke(cli, ["explore", "--vehicle", vehicle, "--out", str(tmp_path / f"ex{i}"),
                                     "--strategies", "skyhook-continuous",
                                     "--objectives", "weighted_body_acceleration,dynamic_tire_load", "--population",
                                     "4", "--generations", "1", "--realizations", "2", "--duration", "0.5",
                                     "--workers", "1", "--json", "-q"])
        assert r.exit_code == 0, r.output
        assert json.loads(r.output)["strategies"]["skyhook-continuous"]["front"]
