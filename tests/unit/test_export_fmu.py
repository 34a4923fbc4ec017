"""The mount and its controller outside the package: the C mount (msrubber_mount.c) and the FMI 2.0 FMU
(msrubber export fmu), held to the package's engine.

- fmpy validates the FMU (no messages) and steps it; its force equals the engine's device force (rubber,
  parallel spring and damper) on the engine's own deflection history, for every strategy of one device.
- A quarter car written here in plain Python (Newmark's average acceleration on the paper's masses and
  tire), with fmpy as the FMI host stepping the FMU at 1 kHz and iterating each step to convergence with
  the FMU state saved and restored, reproduces ``msrubber simulate`` on the paper's bump; a plain
  explicit master is reported.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner

from msrubber.cli import cli
from msrubber.export.c_library import C_FLAGS, MountLaw, exportable_laws, find_c_compiler, write_c_library
from msrubber.export.fmu import write_fmu
from msrubber.materials import MSRubber
from msrubber.parameter_sets import get_parameter_set
from msrubber.roads import bump_road, random_road
from msrubber.simulation.mount import mount_history
from msrubber.simulation.vehicle import VehicleSimulation
from msrubber.vehicle import WANG2021_QUARTER_CAR
from tests.fuzz._cli import invoke

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

CC = find_c_compiler()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")
MATERIAL = MSRubber(get_parameter_set("wang2021-round3"))
INPUTS = ("deflection", "deflection_velocity", "tire_deflection", "body_velocity", "wheel_velocity")
STRATEGIES = exportable_laws()


class Host:
    """fmpy as the FMI host of one FMU instance."""

    def __init__(self, path, tmp):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.dir = extract(str(path), unzipdir=str(tmp / "unzipped"))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="mount")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.t = 0.0

    def set_inputs(self, x, xd, td, vb, vw):
        self.fmu.setReal([self.vr[n] for n in INPUTS], [x, xd, td, vb, vw])

    def start(self):
        self.fmu.exitInitializationMode()

    def outputs(self):
        return self.fmu.getReal([self.vr["force"], self.vr["field"], self.vr["rubber_force"]])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _engine_run(strategy, road):
    sim = VehicleSimulation("quarter", strategy, road, speed=25.0)
    r = sim.run()
    m = r.model
    x, xd = r.q @ m.L[0], r.v @ m.L[0]
    y = np.column_stack([x, r.q @ m.T[0] - r.road_m[:, 0], r.v @ m.body_rows[0], r.v[:, 1]])
    return sim, r, x, xd, y


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmus")
    return {s: write_fmu(MATERIAL.parameters, folder / f"{s}.fmu", law=MountLaw(s)).path for s in STRATEGIES}


def test_fmpy_validates_every_fmu(fmus):
    assert set(STRATEGIES) >= {"passive-on", "passive-off", "skyhook", "hinf", "skyhook-continuous", "groundhook",
                               "hybrid"}
    for s, path in fmus.items():
        assert validate_fmu(str(path)) == [], s


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_the_fmus_force_is_the_engines_device_force_for_every_strategy(strategy, fmus, tmp_path):
    for road in (bump_road(), random_road(duration=2.0, seed=3)):
        sim, r, x, xd, y = _engine_run(strategy, road)
        host = Host(fmus[strategy], tmp_path)
        host.set_inputs(x[0], xd[0], y[0, 1], y[0, 2], y[0, 3])
        host.start()
        out = np.zeros((x.size, 3))
        out[0] = host.outputs()
        for k in range(1, x.size):
            host.set_inputs(x[k], xd[k], y[k, 1], y[k, 2], y[k, 3])
            host.fmu.doStep(currentCommunicationPoint=(k - 1) * r.dt, communicationStepSize=r.dt)  # raises on error
            out[k] = host.outputs()
        host.close()
        dev = r.model.devices[0]
        engine_force = r.device_force[:, 0] + dev.parallel_stiffness * x + dev.damping * xd
        scale = np.max(np.abs(engine_force))
        assert np.max(np.abs(out[:, 0] - engine_force)) <= 1e-9 * scale, (strategy, road.kind)
        np.testing.assert_allclose(out[:, 1], r.field_T[:, 0], rtol=0, atol=1e-9)
        # and the package's mount (simulation.mount, the engine's pieces alone): the same numbers, bit for bit
        h = mount_history(MATERIAL, dev, strategy, sim.constants(), x, xd, y, r.dt)
        np.testing.assert_array_equal(out[:, 0], h.force)
        np.testing.assert_array_equal(out[:, 2], h.rubber_force)


def _quarter_master(path, tmp, zg, dt, iterate=True, tol=1e-10):
    """The paper's quarter car (Sec. 3.2: m_s, m_t, k_t) around the FMU, which supplies the suspension's
    force (rubber, parallel spring and damper): Newmark's average acceleration; with ``iterate``, each step's
    deflection is found by the secant method on the FMU's force, the FMU state restored before every trial;
    else the FMU steps once on the deflection predicted at the start of the step."""
    car = WANG2021_QUARTER_CAR
    M = np.diag([car.m_s, car.m_t])
    K = np.array([[0.0, 0.0], [0.0, car.k_t]])
    ell = np.array([1.0, -1.0])
    c2, c4 = 2.0 / dt, 4.0 / dt**2
    A = c4 * M + K
    Ainv = np.linalg.inv(A)
    n = zg.size
    q, v, a = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    F = np.zeros(n)
    host = Host(path, tmp)
    host.set_inputs(0.0, 0.0, 0.0, 0.0, 0.0)
    host.start()
    F[0] = host.outputs()[0]
    trials = 0

    def state_at(k, d):  # the car at the end of step k for a device force, and the deflection it gives
        rhs = M @ (c4 * (q[k - 1] + dt * v[k - 1]) + a[k - 1]) + np.array([0.0, car.k_t * zg[k]])
        return rhs

    for k in range(1, n):
        rhs = state_at(k, None)

        def trial(f_dev):
            qk = Ainv @ (rhs - ell * f_dev)
            vk = c2 * (qk - q[k - 1]) - v[k - 1]
            return qk, vk

        def fmu_force(qk, vk, restore):
            nonlocal trials
            if restore is not None:
                host.fmu.setFMUstate(restore)
            host.set_inputs(ell @ qk, ell @ vk, qk[1] - zg[k], vk[0], vk[1])
            host.fmu.doStep(currentCommunicationPoint=(k - 1) * dt, communicationStepSize=dt)
            trials += 1
            return host.outputs()[0]

        if iterate:
            saved = host.fmu.getFMUstate()
            f0 = F[k - 1]
            g0 = fmu_force(*trial(f0), saved) - f0
            f1 = f0 + g0
            for _ in range(60):
                g1 = fmu_force(*trial(f1), saved) - f1
                if abs(g1) < tol:
                    break
                f0, g0, f1 = f1, g1, f1 - g1 * (f1 - f0) / (g1 - g0) if g1 != g0 else f1 + g1
            else:
                raise AssertionError(f"the master did not converge at step {k}")
            host.fmu.freeFMUstate(saved)
            F[k] = f1 + g1
            q[k], v[k] = trial(F[k])
            # the FMU holds the state of the last trial, at the converged deflection
        else:  # explicit: the force of the step from the deflection at its start, one step late
            F[k] = fmu_force(q[k - 1], v[k - 1], None)
            q[k], v[k] = trial(F[k])
        a[k] = c4 * (q[k] - q[k - 1] - dt * v[k - 1]) - a[k - 1]
    host.close()
    return q, v, a, F, trials


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("strategy", ["passive-on", "passive-off", "skyhook", "hinf"])
def test_a_quarter_car_around_the_fmu_reproduces_simulate(strategy, fmus, tmp_path):
    runner = CliRunner()
    series = tmp_path / "series.csv"
    r = runner.invoke(cli, ["simulate", "--strategy", strategy, "--json", "--out", str(series)])
    assert r.exit_code == 0, r.output
    ref = json.loads(r.output)["rms"]
    data = np.genfromtxt(series, delimiter=",", names=True)
    zg, dt = data["road_m"], float(data["time_s"][1] - data["time_s"][0])
    q, v, a, F, trials = _quarter_master(fmus[strategy], tmp_path, zg, dt)
    got = {"body_acceleration": _rms(a[:, 0]), "suspension_deflection": _rms(q[:, 0] - q[:, 1]),
           "tire_deflection": _rms(q[:, 1] - zg)}
    for key, value in got.items():  # measured: within 1e-11 (the issue asks for 1e-6)
        assert value == pytest.approx(ref[key], rel=1e-9), (strategy, key)
    assert trials < 8 * zg.size  # a few secant steps per sample
    # the explicit master (no iteration, one step late) on the same road: how far it is (reported in the guide)
    q2, _, a2, _, _ = _quarter_master(fmus[strategy], tmp_path, zg, dt, iterate=False)
    off = abs(_rms(a2[:, 0]) / ref["body_acceleration"] - 1)
    assert 1e-4 < off < 0.05  # measured: 0.4 % (hinf, skyhook) to 1.2 % (passive-on); it is a different coupling


def test_the_fmu_state_can_be_saved_serialised_and_restored(fmus, tmp_path):
    host = Host(fmus["hinf"], tmp_path)
    host.set_inputs(0.0, 0.0, 0.0, 0.0, 0.0)
    host.start()
    for k in range(20):
        host.set_inputs(1e-3 * k, 1.0, 1e-4, 0.1, -0.1)
        host.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    state = host.fmu.getFMUstate()
    blob = host.fmu.serializeFMUstate(state)
    host.set_inputs(0.021, 1.0, 1e-4, 0.1, -0.1)
    host.fmu.doStep(currentCommunicationPoint=0.02, communicationStepSize=1e-3)
    first = host.outputs()
    restored = host.fmu.deSerializeFMUstate(blob)
    host.fmu.setFMUstate(restored)
    host.set_inputs(0.021, 1.0, 1e-4, 0.1, -0.1)
    host.fmu.doStep(currentCommunicationPoint=0.02, communicationStepSize=1e-3)
    assert host.outputs() == first
    host.fmu.freeFMUstate(state)
    host.fmu.freeFMUstate(restored)
    host.close()


def test_the_mount_compiles_with_sanitizers_and_its_example_runs(tmp_path):
    lib = write_c_library(MATERIAL.parameters, tmp_path, law=MountLaw("hinf"))
    sim, r, x, xd, y = _engine_run("hinf", bump_road(duration=0.5))
    hist = tmp_path / "history.txt"
    hist.write_text("\n".join(" ".join(repr(float(v)) for v in (a, b, *row)) for a, b, row in zip(x, xd, y)) + "\n")
    exe = tmp_path / "mount"
    subprocess.run([CC, *C_FLAGS, "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                    *(str(tmp_path / f) for f in ("mount_main.c", "msrubber_mount.c", "msrubber_material.c")),
                    "-o", str(exe), "-lm"], check=True, capture_output=True)
    out = subprocess.run([str(exe), str(hist)], check=True, capture_output=True, text=True)
    rows = np.array([[float(v) for v in line.split()] for line in out.stdout.splitlines()])
    h = mount_history(MATERIAL, r.model.devices[0], "hinf", sim.constants(), x, xd, y, r.dt)
    np.testing.assert_array_equal(rows[:, 0], h.force[1:])
    np.testing.assert_array_equal(rows[:, 2], h.field[1:])
    assert lib.files


def test_the_fmu_sources_build_on_their_own(fmus, tmp_path):
    """A source FMU: its sources/ compile into the binary with the host's compiler (what a host on another
    platform does)."""
    import zipfile

    with zipfile.ZipFile(fmus["skyhook"]) as z:
        z.extractall(tmp_path / "fmu")
    src = tmp_path / "fmu" / "sources"
    for extra in ((), ("-fsanitize=address,undefined",)):  # the FMI wrapper too, under the sanitizers
        subprocess.run([CC, *C_FLAGS, *extra, "-shared", "-fPIC", *(str(p) for p in sorted(src.glob("*.c"))), "-o",
                        str(tmp_path / "m.so"), "-lm"], check=True, capture_output=True)


@pytest.mark.parametrize("args,needle", [
    (["--strategy", "active"], "acts on the whole vehicle"),
    (["--strategy", "lqr"], "acts on the whole vehicle"),
    (["--constant", "c_sky=nan"], "not a finite number"),
    (["--constant", "speed=3"], "NAME one of"),
    (["--strategy", "hinf", "--gain", "1,2,3"], "two gains"),
])
def test_export_fmu_refuses_bad_options_in_one_line(args, needle, tmp_path):
    out = tmp_path / "m.fmu"
    code, _, err = invoke(["export", "fmu", "--out", str(out), *args], tmp_path)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_export_fmu_without_a_compiler_says_so(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("PATH", str(tmp_path))
    code, _, err = invoke(["export", "fmu", "--out", str(tmp_path / "m.fmu")], tmp_path)
    assert code == 2 and "no C compiler" in err and len(err.strip().splitlines()) == 1
    r = CliRunner().invoke(cli, ["export", "fmu", "--out", str(tmp_path / "m.fmu"), "--no-compile", "--json"])
    assert r.exit_code == 0 and json.loads(r.output)["binary"] is None


# ------------------------------------------------------------------- the C mount against the package's mount
_SHIM = r"""
#include "msrubber_mount.h"

int msr_test_run(const double *p, const double *G, const double *eta, const double *dev, int code, double field,
                 const double *gain, double k_lin, int lpu, double dt, int exact, int method, double B_lo,
                 double B_hi, double tol, double tau, double slew, int predictor, int n, const double *hist,
                 double *out)
{
    msr_material m;
    msr_device d;
    msr_law law;
    msr_mount a, b;
    int i, k;
    for (i = 0; i < 7; i++) {
        m.p[i] = p[i];
    }
    for (i = 0; i < MSR_N_MAXWELL; i++) {
        m.G[i] = G[i];
        m.eta[i] = eta[i];
    }
    d.strain_per_deflection = dev[0];
    d.force_per_stress = dev[1];
    d.parallel_stiffness = dev[2];
    d.damping = dev[3];
    law.code = code;
    law.field = field;
    for (i = 0; i < MSR_N_SENSORS; i++) {
        law.gain[i] = gain[i];
    }
    law.k_lin = k_lin;
    law.linear_plus_u = lpu;
    msr_mount_init(&a, &m, &d, &law, dt, exact, method, B_lo, B_hi, tol, tau, slew, predictor, hist[0], hist[1],
                   hist + 2);
    for (k = 1; k < n; k++) {
        const double *h = hist + 6 * k;
        msr_mount_output o = msr_mount_step(&a, dt, h[0], h[1], h + 2, &b);
        out[4 * k] = o.force;
        out[4 * k + 1] = o.rubber_force;
        out[4 * k + 2] = o.field;
        out[4 * k + 3] = o.desired_force;
        a = b;
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def mount_lib(tmp_path_factory):
    import ctypes

    folder = tmp_path_factory.mktemp("mountlib")
    write_c_library(MATERIAL.parameters, folder)
    (folder / "shim.c").write_text(_SHIM)
    so = folder / "libmount.so"
    subprocess.run([CC, *C_FLAGS, "-shared", "-fPIC", *(str(folder / f) for f in ("shim.c", "msrubber_mount.c",
                                                                                   "msrubber_material.c")),
                    "-o", str(so), "-lm"], check=True, capture_output=True)
    return ctypes.CDLL(str(so))


def _c_run(dll, params, dev, code, field, gain, k_lin, lpu, dt, exact, method, B_lo, B_hi, tol, tau, slew, predictor,
           hist):
    import ctypes

    D = ctypes.POINTER(ctypes.c_double)

    def arr(a):
        a = np.ascontiguousarray(a, dtype=float)
        return a, a.ctypes.data_as(D)

    p = [params.mu_e0, params.tau_fmax0, params.gamma_half0, params.B_s, params.delta1, params.delta2, params.delta3]
    keep = [arr(p), arr(params.G), arr(params.eta), arr(dev), arr(gain), arr(hist)]
    out = np.full((hist.shape[0], 4), np.nan)
    dll.msr_test_run(*(k[1] for k in keep[:4]), ctypes.c_int(code), ctypes.c_double(field), keep[4][1],
                     ctypes.c_double(k_lin), ctypes.c_int(lpu), ctypes.c_double(dt), ctypes.c_int(exact),
                     ctypes.c_int(method), ctypes.c_double(B_lo), ctypes.c_double(B_hi), ctypes.c_double(tol),
                     ctypes.c_double(tau), ctypes.c_double(slew), ctypes.c_int(predictor), ctypes.c_int(hist.shape[0]),
                     keep[5][1], out.ctypes.data_as(D))
    return out


def test_the_c_mount_equals_the_packages_mount_for_random_materials_histories_and_laws(mount_lib):
    """Hypothesis: parameter sets within a factor of 3 of the identified ones (three Maxwell elements),
    random deflection histories with reversals and held steps, random measured outputs, every law kind with
    random fields and gains, both inverse methods, both predictors, with and without the actuator's lag and
    slew: force, rubber force, field and desired force equal to 1e-12 relative."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from msrubber.materials.parameters import MSRubberParameters
    from msrubber.simulation.mount import mount_path

    W = get_parameter_set("wang2021-round3")

    @settings(max_examples=60, deadline=None, derandomize=True, database=None)
    @given(data=st.data())
    def check(data):
        f = lambda: data.draw(st.floats(1 / 3, 3))  # noqa: E731
        params = MSRubberParameters(mu_e0=W.mu_e0 * f(), tau_fmax0=W.tau_fmax0 * f(), gamma_half0=W.gamma_half0 * f(),
                                    B_s=W.B_s * f(), delta1=W.delta1 * data.draw(st.floats(0, 3)),
                                    delta2=W.delta2 * data.draw(st.floats(0, 3)),
                                    delta3=W.delta3 * data.draw(st.floats(0, 3)),
                                    G=tuple(g * f() for g in W.G), eta=tuple(e * f() for e in W.eta))
        model = MSRubber(params)
        n = 40
        dt = data.draw(st.sampled_from([5e-4, 1e-3, 2e-3]))
        steps = data.draw(st.lists(st.sampled_from([-2e-3, -4e-4, 0.0, 3e-4, 1e-3, 2.5e-3]), min_size=n, max_size=n))
        x = np.concatenate([[0.0], np.cumsum(steps[1:])])
        xd = np.array(data.draw(st.lists(st.floats(-0.5, 0.5), min_size=n, max_size=n)))
        y = np.array(data.draw(st.lists(st.lists(st.floats(-0.3, 0.3), min_size=4, max_size=4), min_size=n,
                                        max_size=n)))
        y[:, 0] = x
        code = data.draw(st.sampled_from([0, 1, 2, 2]))
        field = data.draw(st.floats(0.0, 0.83))
        gain = np.array(data.draw(st.lists(st.sampled_from([0.0, 3000.0, -1500.0, 9000.0, 500.0]), min_size=4,
                                           max_size=4)))
        k_lin, lpu = data.draw(st.sampled_from([0.0, 8000.0])), data.draw(st.sampled_from([0, 1]))
        method, predictor = data.draw(st.sampled_from([0, 1])), data.draw(st.sampled_from([0, 1]))
        tau, slew = data.draw(st.sampled_from([0.0, 0.004])), data.draw(st.sampled_from([0.0, 20.0]))
        B_lo, B_hi, tol = data.draw(st.sampled_from([(0.0, 0.83), (0.1, 0.6)])) + (1e-6,)
        dev = np.array([5.0, 0.02, 2100.0, 200.0])
        p, Gm, eta, exact = model.kernel_arguments
        ref = mount_path(x, xd, y, dt, code, field, field, k_lin, float(lpu), gain.reshape(1, -1), p, Gm, eta, exact,
                         np.array(model.initial_state().vector), dev[0], dev[1], dev[2], dev[3], B_lo, B_hi, method,
                         tol, 9, tau, slew, predictor)
        got = _c_run(mount_lib, params, dev, code, field, gain, k_lin, lpu, dt, int(exact), method, B_lo, B_hi, tol,
                     tau, slew, predictor, np.column_stack([x, xd, y]))
        for j, r in enumerate((ref[0], ref[1], ref[2], ref[3])):
            np.testing.assert_allclose(got[1:, j], r[1:], rtol=1e-12, atol=1e-9 if j != 2 else 1e-15, equal_nan=True)

    check()
