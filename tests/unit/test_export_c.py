"""The C library of the material, the inverse model and the actuator (msrubber export c), held to the
compiled Python kernels by a differential test: random parameter sets from around the identified ones,
random strain and field histories, both inverse methods; equal to 1e-12 relative (in practice bit for
bit, since the operations are the same and contraction into FMA is off)."""

from __future__ import annotations

import ctypes
import json
import math
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msrubber import MSRubberParameters, get_parameter_set
from msrubber.export.c_library import C_FLAGS, compile_library, find_c_compiler, write_c_library
from msrubber.inverse import kernels as ik
from msrubber.inverse.solver import InverseOptions
from msrubber.materials import kernels as mk

CC = find_c_compiler()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")
WANG = get_parameter_set("wang2021-round3")
N_GRID = 9


def _structs(n):
    na = max(n, 1)

    class Material(ctypes.Structure):
        _fields_ = [("p", ctypes.c_double * 7), ("G", ctypes.c_double * na), ("eta", ctypes.c_double * na)]

    class State(ctypes.Structure):
        _fields_ = [("gamma_prev", ctypes.c_double), ("direction", ctypes.c_double), ("gamma_s", ctypes.c_double),
                    ("tau_fs", ctypes.c_double), ("tau_f_prev", ctypes.c_double), ("tau_m", ctypes.c_double * na)]

    class Coeffs(ctypes.Structure):
        _fields_ = [("decay", ctypes.c_double * na), ("gain", ctypes.c_double * na)]

    class Result(ctypes.Structure):
        _fields_ = [("field", ctypes.c_double), ("stress", ctypes.c_double), ("saturated", ctypes.c_int),
                    ("evaluations", ctypes.c_int)]

    class Device(ctypes.Structure):
        _fields_ = [("strain_per_deflection", ctypes.c_double), ("force_per_stress", ctypes.c_double),
                    ("parallel_stiffness", ctypes.c_double), ("damping", ctypes.c_double)]

    class Actuator(ctypes.Structure):
        _fields_ = [("tau_b", ctypes.c_double), ("slew", ctypes.c_double), ("lag", ctypes.c_double),
                    ("dt", ctypes.c_double), ("field", ctypes.c_double)]

    return Material, State, Coeffs, Result, Actuator, Device


class Lib:
    def __init__(self, folder, n):
        so = folder / "libmsr.so"
        subprocess.run([CC, *C_FLAGS, "-shared", "-fPIC", str(folder / "msrubber_material.c"), "-o", str(so), "-lm"],
                       check=True, capture_output=True)
        self.dll = ctypes.CDLL(str(so))
        self.n = n
        self.Material, self.State, self.Coeffs, self.Result, self.Actuator, self.Device = _structs(n)
        d = self.dll
        P = ctypes.POINTER
        d.msr_step.restype = ctypes.c_double
        d.msr_step.argtypes = [P(self.Material), P(self.Coeffs), P(self.State), ctypes.c_double, ctypes.c_double,
                               P(self.State), P(ctypes.c_double)]
        d.msr_maxwell_coefficients.argtypes = [P(self.Material), ctypes.c_double, ctypes.c_int, P(self.Coeffs)]
        d.msr_inverse.restype = self.Result
        d.msr_inverse.argtypes = [ctypes.c_int, P(self.Material), P(self.Coeffs), ctypes.c_void_p, P(self.State),
                                  ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                  ctypes.c_double]
        d.msr_grid_table_init.argtypes = [ctypes.c_void_p, P(self.Material), ctypes.c_double, ctypes.c_double]
        d.msr_device_step.restype = ctypes.c_double
        d.msr_device_step.argtypes = [P(self.Device), P(self.Material), P(self.Coeffs), P(self.State), ctypes.c_double,
                                      ctypes.c_double, ctypes.c_double, P(self.State), P(ctypes.c_double)]
        d.msr_device_required_field.restype = self.Result
        d.msr_device_required_field.argtypes = [ctypes.c_int, P(self.Device), P(self.Material), P(self.Coeffs),
                                                ctypes.c_void_p, P(self.State), ctypes.c_double, ctypes.c_double,
                                                ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double]
        d.msr_actuator_init.argtypes = [P(self.Actuator), ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                        ctypes.c_double]
        d.msr_actuator_step.restype = ctypes.c_double
        d.msr_actuator_step.argtypes = [P(self.Actuator), ctypes.c_double]

    def material(self, params):
        m = self.Material()
        for i, v in enumerate([params.mu_e0, params.tau_fmax0, params.gamma_half0, params.B_s, params.delta1,
                               params.delta2, params.delta3]):
            m.p[i] = v
        for i, (g, e) in enumerate(zip(params.G, params.eta)):
            m.G[i], m.eta[i] = g, e
        return m

    def state(self, vec):
        s = self.State()
        s.gamma_prev, s.direction, s.gamma_s, s.tau_fs, s.tau_f_prev = vec[:5]
        for i in range(self.n):
            s.tau_m[i] = vec[5 + i]
        return s

    @staticmethod
    def vector(s, n):
        return np.array([s.gamma_prev, s.direction, s.gamma_s, s.tau_fs, s.tau_f_prev, *[s.tau_m[i] for i in range(n)]])


@pytest.fixture(scope="module", params=[1, 3])
def lib(request, tmp_path_factory):
    n = request.param
    params = WANG if n == 3 else MSRubberParameters(**{**_scalars(WANG), "G": (4e4,), "eta": (0.02,)})
    folder = tmp_path_factory.mktemp(f"clib{n}")
    write_c_library(params, folder, inverse=InverseOptions(n_grid=N_GRID))
    return Lib(folder, n)


def _scalars(p):
    return {k: getattr(p, k) for k in ("mu_e0", "tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2", "delta3")}


@st.composite
def parameter_sets(draw, n):
    """Around the identified round-3 set: each value within a factor of 3 (deltas within [0, 3 delta])."""
    f = lambda: draw(st.floats(1 / 3, 3))  # noqa: E731
    G = tuple(g * f() for g in (WANG.G * 2)[:n])
    eta = tuple(e * f() for e in (WANG.eta * 2)[:n])
    return MSRubberParameters(mu_e0=WANG.mu_e0 * f(), tau_fmax0=WANG.tau_fmax0 * f(), gamma_half0=WANG.gamma_half0 * f(),
                              B_s=WANG.B_s * f(), delta1=WANG.delta1 * draw(st.floats(0, 3)),
                              delta2=WANG.delta2 * draw(st.floats(0, 3)), delta3=WANG.delta3 * draw(st.floats(0, 3)),
                              G=G, eta=eta)


def _history(draw, k):
    """A strain random walk with reversals and held steps, and a field that jumps and holds."""
    steps = draw(st.lists(st.sampled_from([-2e-3, -5e-4, 0.0, 3e-4, 1e-3, 2.5e-3]), min_size=k, max_size=k))
    fields = draw(st.lists(st.sampled_from([0.0, 0.1, 0.34, 0.6, 0.83, 1.2]), min_size=k, max_size=k))
    return np.cumsum(steps), np.array(fields)


@settings(max_examples=60, deadline=None)
@given(data=st.data(), exact=st.booleans(), dt=st.sampled_from([1e-4, 1e-3, 5e-3]))
def test_the_c_material_step_equals_the_kernel(lib, data, exact, dt):
    params = data.draw(parameter_sets(lib.n))
    gammas, Bs = _history(data.draw, 40)
    p = np.array([params.mu_e0, params.tau_fmax0, params.gamma_half0, params.B_s, params.delta1, params.delta2,
                  params.delta3])
    G, eta = np.array(params.G), np.array(params.eta)
    decay, gain = mk.maxwell_coefficients(G, eta, dt, exact)
    m, c = lib.material(params), lib.Coeffs()
    lib.dll.msr_maxwell_coefficients(m, dt, int(exact), c)
    np.testing.assert_array_equal([c.decay[i] for i in range(lib.n)], decay)
    np.testing.assert_array_equal([c.gain[i] for i in range(lib.n)], gain)
    state = np.zeros(5 + lib.n)
    for g, B in zip(gammas, Bs):
        out = np.empty_like(state)
        s_py, t_py = mk.step_coeffs_into(state, g, B, p, decay, gain, out)
        cout, tan = lib.State(), ctypes.c_double()
        s_c = lib.dll.msr_step(m, c, lib.state(state), g, B, cout, ctypes.byref(tan))
        assert s_c == pytest.approx(s_py, rel=1e-12, abs=1e-9) and tan.value == pytest.approx(t_py, rel=1e-12)
        np.testing.assert_allclose(lib.vector(cout, lib.n), out, rtol=1e-12, atol=1e-12)
        state = out


@settings(max_examples=60, deadline=None)
@given(data=st.data(), method=st.sampled_from([0, 1]), tol=st.sampled_from([1e-6, 1e-3]),
       B_hi=st.sampled_from([0.83, 0.5, 1.5]))
def test_the_c_inverse_model_equals_the_kernel(lib, data, method, tol, B_hi):
    """Both methods, in range and out of it (targets from a field up to 1.5 x the range), with and
    without a previous field: the same field, stress, saturation flag and evaluation count."""
    params = data.draw(parameter_sets(lib.n))
    gammas, Bs = _history(data.draw, 12)
    p = np.array([params.mu_e0, params.tau_fmax0, params.gamma_half0, params.B_s, params.delta1, params.delta2,
                  params.delta3])
    decay, gain = mk.maxwell_coefficients(np.array(params.G), np.array(params.eta), 1e-3, True)
    m, c = lib.material(params), lib.Coeffs()
    lib.dll.msr_maxwell_coefficients(m, 1e-3, 1, c)
    work = np.empty(ik.work_size(N_GRID))
    table, other = ctypes.create_string_buffer(16 + 24 * N_GRID), ctypes.create_string_buffer(16 + 24 * N_GRID)
    lib.dll.msr_grid_table_init(table, m, 0.0, B_hi)
    lib.dll.msr_grid_table_init(other, m, 0.1, B_hi)
    state = np.zeros(5 + lib.n)
    B_prev = -1.0
    for g, B in zip(gammas, Bs):
        trial = np.empty_like(state)
        target, _ = mk.step_coeffs_into(state, g, B * data.draw(st.sampled_from([0.5, 1.0, 1.5])), p, decay, gain, trial)
        target += data.draw(st.sampled_from([0.0, 1.0, -50.0]))
        ref = ik.solve_into(method, state, g, target, 0.0, B_hi, tol, N_GRID, B_prev, p, decay, gain, ik.NO_TABLE, work)
        r = lib.dll.msr_inverse(method, m, c, None, lib.state(state), g, target, 0.0, B_hi, tol, B_prev)
        assert r.field == pytest.approx(ref[0], rel=1e-12, abs=1e-15)
        assert r.stress == pytest.approx(ref[1], rel=1e-12, abs=1e-9)
        assert bool(r.saturated) == bool(ref[2]) and r.evaluations == ref[3]
        # with the grid's field law tabulated once: the same numbers (the other range's table is not used)
        rt = lib.dll.msr_inverse(method, m, c, table if data.draw(st.booleans()) else other, lib.state(state), g, target,
                                 0.0, B_hi, tol, B_prev)
        assert (rt.field, rt.stress, rt.saturated, rt.evaluations) == (r.field, r.stress, r.saturated, r.evaluations)
        out = np.empty_like(state)
        mk.step_coeffs_into(state, g, ref[0], p, decay, gain, out)
        state = out
        B_prev = ref[0] if data.draw(st.booleans()) else -1.0


@settings(max_examples=30, deadline=None)
@given(tau=st.sampled_from([0.0, 0.004, 0.02]), slew=st.sampled_from([0.0, 5.0, 50.0]),
       commands=st.lists(st.floats(0, 0.83), min_size=5, max_size=30))
def test_the_c_actuator_is_the_lag_then_the_slew_limit(lib, tau, slew, commands):
    """The vehicle kernel's actuator, written here from its definition (docs/interpretations.md A1): a
    first-order lag exp(-dt/tau_b), then a slew limit of slew * dt per step."""
    dt = 1e-3
    a = lib.Actuator()
    lib.dll.msr_actuator_init(a, tau, slew, dt, 0.0)
    applied = 0.0
    for B in commands:
        want = B
        if tau > 0:
            want = B + (applied - B) * math.exp(-dt / tau)
        if slew > 0:
            want = min(max(want, applied - slew * dt), applied + slew * dt)
        applied = want
        assert lib.dll.msr_actuator_step(a, B) == pytest.approx(applied, rel=1e-15, abs=0.0)


def test_the_library_builds_with_warnings_as_errors_and_sanitizers(tmp_path):
    """-std=c99 -Wall -Wextra -Werror -O2, and the example program under AddressSanitizer and UBSan on a
    strain history, its output the kernels' own."""
    lib = compile_library(write_c_library(WANG, tmp_path, origin="wang2021-round3"))
    assert lib.code_bytes > 1000 and lib.state_bytes == 8 * (5 + 3)
    header = (tmp_path / "msrubber_params.h").read_text()
    assert "wang2021-round3" in header and "Digest" in header and "#define MSR_N_MAXWELL 3" in header
    exe = tmp_path / "ex"
    r = subprocess.run([CC, *C_FLAGS, "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                        str(tmp_path / "example_main.c"), str(tmp_path / "msrubber_material.c"), "-o", str(exe), "-lm"],
                       capture_output=True, text=True)
    if r.returncode != 0 and "sanitizer" in (r.stderr + r.stdout).lower():
        pytest.skip("this compiler has no sanitizer runtime")
    assert r.returncode == 0, r.stderr
    k = np.arange(1, 300)
    gam, tgt = 0.02 * np.sin(k / 20), 1500 * np.sin(k / 20)
    run = subprocess.run([str(exe)], input="".join(f"{a:.17g} {b:.17g}\n" for a, b in zip(gam, tgt)), capture_output=True,
                         text=True, check=True)
    assert run.stderr == ""
    rows = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    from msrubber import MSRubber
    from msrubber.inverse import inverse_along_path

    field, stress, saturated, _ = inverse_along_path(MSRubber(WANG), gam, tgt, 1e-3)
    np.testing.assert_allclose(rows[:, 0], field, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rows[:, 2], stress, rtol=1e-12)
    np.testing.assert_array_equal(rows[:, 3].astype(bool), saturated)


def test_export_c_command(tmp_path, monkeypatch):
    from tests.fuzz._cli import invoke

    code, out, err = invoke(["export", "c", "--out", "lib", "--json", "--method", "bisection", "--tau-b", "0.01"],
                            tmp_path)
    assert code == 0, err
    d = json.loads(out)
    assert d["state_bytes"] == 64 and d["code_bytes"] > 0 and d["method"] == "bisection"
    assert sorted(p.name for p in (tmp_path / "lib").iterdir()) == ["example_main.c", "mount_main.c",
                                                                    "msrubber_material.c", "msrubber_material.h",
                                                                    "msrubber_mount.c", "msrubber_mount.h",
                                                                    "msrubber_params.h"]
    assert d["mount_state_bytes"] > d["state_bytes"]
    assert "#define MSR_METHOD 0" in (tmp_path / "lib" / "msrubber_params.h").read_text()
    (tmp_path / "dev.json").write_text(json.dumps({"device": {"layers": 8, "stacks": 4, "layer_area": 0.02}}))
    code, out, err = invoke(["export", "c", "--out", "libd", "--device", "dev.json", "--no-compile"], tmp_path)
    assert code == 0, err
    head = (tmp_path / "libd" / "msrubber_params.h").read_text()
    assert "#define MSR_DEVICE_INIT { 12.5, 0.08, 2100.0, 200.0 }" in head and "8 layers in 4 stacks" in head
    monkeypatch.setenv("CC", "/nonexistent/cc")
    code, out, err = invoke(["export", "c", "--out", "lib2"], tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "no C compiler" in err
    assert not (tmp_path / "lib2").exists()
    code, out, err = invoke(["export", "c", "--out", "lib3", "--no-compile", "--params", "wang2021-round1"], tmp_path)
    assert code == 2 and "Maxwell" in err and not (tmp_path / "lib3").exists()


def test_the_guide_s_c_example_compiles_and_runs(tmp_path):
    """The C API example of docs/guide/export.md, as printed, against an exported library."""
    import re
    from pathlib import Path

    guide = (Path(__file__).resolve().parents[2] / "docs" / "guide" / "export.md").read_text()
    code = re.search(r"```c\n(.*?)```", guide, re.S).group(1)
    write_c_library(WANG, tmp_path)
    (tmp_path / "guide.c").write_text(code)
    exe = tmp_path / "guide"
    r = subprocess.run([CC, *C_FLAGS, str(tmp_path / "guide.c"), str(tmp_path / "msrubber_material.c"), "-o", str(exe),
                        "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(exe)], capture_output=True).returncode == 0


def test_the_c_device_is_the_vehicle_device(lib):
    """The device's force on the body: force_per_stress x stress at deflection x strain_per_deflection,
    plus the parallel spring and damper (msrubber.vehicle.MSRubberDevice); its inverse is the material's on
    the stress force / force_per_stress."""
    from msrubber.vehicle import MSRubberDevice

    dev = MSRubberDevice(layers=8, stacks=2, layer_thickness=0.03, layer_area=0.012, parallel_stiffness=1800.0,
                         damping=150.0)
    d = lib.Device(dev.strain_per_deflection, dev.force_per_stress, dev.parallel_stiffness, dev.damping)
    params = WANG if lib.n == 3 else MSRubberParameters(**{**_scalars(WANG), "G": (4e4,), "eta": (0.02,)})
    p = np.array(list(_scalars(params).values()))
    decay, gain = mk.maxwell_coefficients(np.array(params.G), np.array(params.eta), 1e-3, True)
    m, c = lib.material(params), lib.Coeffs()
    lib.dll.msr_maxwell_coefficients(m, 1e-3, 1, c)
    state = np.zeros(5 + lib.n)
    work = np.empty(ik.work_size(N_GRID))
    for k in range(1, 60):
        q, v, B = 0.02 * math.sin(k / 7), 0.02 / 7e-3 * math.cos(k / 7), 0.83 * (k % 5) / 4
        out = np.empty_like(state)
        stress, _ = mk.step_coeffs_into(state, q * dev.strain_per_deflection, B, p, decay, gain, out)
        fr = ctypes.c_double()
        total = lib.dll.msr_device_step(d, m, c, lib.state(state), q, v, B, lib.State(), ctypes.byref(fr))
        assert fr.value == pytest.approx(dev.force_per_stress * stress, rel=1e-13)
        assert total == pytest.approx(dev.force_per_stress * stress + dev.parallel_stiffness * q + dev.damping * v,
                                      rel=1e-13)
        ref = ik.solve_into(1, state, q * dev.strain_per_deflection, 400.0 / dev.force_per_stress, 0.0, 0.83, 1e-6,
                            N_GRID, -1.0, p, decay, gain, ik.NO_TABLE, work)
        r = lib.dll.msr_device_required_field(1, d, m, c, None, lib.state(state), q, 400.0, 0.0, 0.83, 1e-6, -1.0)
        assert (r.field, r.stress, bool(r.saturated)) == (ref[0], ref[1], bool(ref[2]))
        state = out
