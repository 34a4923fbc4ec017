"""Identification from test-rig records: parameters and the actuator lag recovered from records that an
independent computation generated, the validation protocol on the measured MR damper, units and
geometry, and the command's JSON and errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from msrubber import DataError, InputError, ParameterError
from msrubber.identification.records import RigRecord, import_utfsm
from msrubber.identification.rig_fit import Frame, fit_records, predict_record, relative_rms_error
from msrubber.materials import MSRubber, load_parameters
from msrubber.parameter_sets import get_parameter_set
from msrubber.vehicle import WANG2021_DEVICE

RAW = Path(__file__).resolve().parents[1] / "data" / "mr-damper-utfsm"
WANG = get_parameter_set("wang2021-round3")


def _sine_record(amp, freq, dt, cycles, field, load, name, kind=("displacement_m", "force_N", "field_T")):
    t = np.arange(int(round(cycles / freq / dt)) + 1) * dt
    x = amp * np.sin(2 * math.pi * freq * t)
    return RigRecord(t, x, load(t, x), field(t), *kind, source=name)


def _lag(v, dt, tau):
    """The field actuator's first-order lag, written here as an exact zero-order-hold recursion."""
    out = np.empty_like(v)
    out[0] = v[0]
    a = math.exp(-dt / tau)
    for k in range(1, v.size):
        out[k] = a * out[k - 1] + (1 - a) * v[k]
    return out


def _ms_rubber_record(amp, freq, field, tau, name, dt=1e-3, cycles=4):
    dev = WANG2021_DEVICE
    rubber = MSRubber(WANG)

    def load(t, x):
        B = _lag(field(t), dt, tau)
        stress, _ = rubber.simulate(x[1:] * dev.strain_per_deflection, B[1:], dt)
        return np.concatenate([[0.0], stress]) * dev.force_per_stress

    return _sine_record(amp, freq, dt, cycles, field, load, name)


def test_ms_rubber_parameters_and_the_field_lag_come_back_from_records():
    """Records that MSRubber.simulate generated (the paper's round-3 material in the paper's device, the
    field switched 0 -> 0.4 T within a record and lagged by 25 ms): the fit in material units recovers the
    material, and tau_b."""
    switch = lambda t: np.where(t < 0.6, 0.0, 0.4)  # noqa: E731
    recs = [_ms_rubber_record(0.004, 2.0, switch, 0.025, "switch.csv"),
            _ms_rubber_record(0.002, 10.0, lambda t: np.full(t.size, 0.68), 0.025, "high.csv", cycles=10),
            _ms_rubber_record(0.008, 1.0, lambda t: np.full(t.size, 0.17), 0.025, "low.csv", cycles=3)]
    frame = Frame("material", WANG2021_DEVICE.strain_per_deflection, WANG2021_DEVICE.force_per_stress)
    res = fit_records(recs, "msrubber", frame=frame, n_maxwell=3, starts=2, seed=1)
    assert res.tau_b_identified and res.tau_b == pytest.approx(0.025, rel=0.02)
    assert res.relative_rms_error["overall"] < 2e-3
    for key in ("mu_e0", "tau_fmax0", "delta1", "delta3", "B_s"):
        assert res.parameters[key] == pytest.approx(getattr(WANG, key), rel=0.05), key
    p = res.material_parameters()  # a parameter file of the rest of the chain
    assert p.mu_e0 == res.parameters["mu_e0"] and "fit-records" in p.source


def _spencer_reference(p, amp, freq, u, dt, cycles, name):
    """Spencer's equations for a sine, integrated by Radau at tight tolerances (written here, apart from
    the kernels)."""
    w = 2 * math.pi * freq
    t = np.arange(int(round(cycles / freq / dt)) + 1) * dt
    alpha, c0, c1 = p["alpha_a"] + p["alpha_b"] * u, p["c0a"] + p["c0b"] * u, p["c1a"] + p["c1b"] * u

    def ydot(tt, z, y):
        return (alpha * z + c0 * amp * w * np.cos(w * tt) + p["k0"] * (amp * np.sin(w * tt) - y)) / (c0 + c1)

    def rhs(tt, s):
        z, y = s
        r = amp * w * math.cos(w * tt) - ydot(tt, z, y)
        return [-p["gamma"] * abs(r) * z * abs(z) - p["beta"] * r * z * z + p["A"] * r, ydot(tt, z, y)]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], method="Radau", t_eval=t, rtol=1e-9, atol=1e-13)
    F = c1 * ydot(t, *sol.y) + p["k1"] * amp * np.sin(w * t) + p["f0"]
    return RigRecord(t, amp * np.sin(w * t), F, np.full(t.size, u), source=name)


BW = dict(alpha_a=6000.0, alpha_b=60000.0, c0a=1500.0, c0b=7000.0, c1a=11000.0, c1b=80000.0, k0=500.0, k1=1000.0,
          f0=5.0, gamma=1.0e5, beta=1.2e5, A=301.0, n=2.0)


def test_a_bouc_wen_damper_comes_back_from_an_independent_integration():
    recs = [_spencer_reference(BW, amp, f, u, 1e-3, 2, f"{amp}-{f}-{u}.csv")
            for amp, f in ((0.005, 3.0), (0.02, 0.5)) for u in (0.0, 0.5, 1.0)]
    held = _spencer_reference(BW, 0.01, 1.0, 0.75, 1e-3, 2, "held.csv")
    res = fit_records(recs, "bouc-wen", validate=[held], starts=2)
    assert res.relative_rms_error["overall"] < 0.01  # the kernel's first-order error at 1 ms, not the model's
    assert res.validation_relative_rms_error["records"]["held.csv"] < 0.015
    for key in ("alpha_a", "alpha_b", "c0b", "c1b"):
        assert res.parameters[key] == pytest.approx(BW[key], rel=0.15), key
    assert res.fixed == {"A": 301.0, "n": 2.0, "tau_b": 0.0}
    bw = res.bouc_wen_parameters()
    assert bw.command_unit == "A" and bw.alpha_a == res.parameters["alpha_a"]


def _protocol(model, starts=3):
    files = sorted(RAW.glob("*.txt"))
    fitted = [import_utfsm(f) for f in files if f.name.startswith(("5mm3Hz", "25mm0x25Hz"))]
    held = [import_utfsm(f) for f in files if not f.name.startswith(("5mm3Hz", "25mm0x25Hz"))]
    assert len(fitted) == 10 and len(held) == 20
    return fit_records(fitted, model, frame=Frame("force"), validate=held, starts=starts)


@pytest.mark.filterwarnings("ignore::msrubber.identification.IdentifiabilityWarning")
def test_the_measured_damper_fit_on_two_excitations_predicts_the_other_four():
    """The validation protocol of the README on the 30 measured records (decimated copies): fitted on 5 mm /
    3 Hz and 25 mm / 0.25 Hz at every current, predicting 2 mm / 5 Hz, 10 mm / 1 Hz and 25 mm at 0.1 and
    0.5 Hz. The bounds are the measured figures with a margin (README, "Rig records"); the Bouc-Wen model,
    made for MR dampers, beats the MS-rubber model, whose viscous part does not grow with the current."""
    bw = _protocol("bouc-wen")
    ms = _protocol("msrubber")
    e, v = bw.relative_rms_error, bw.validation_relative_rms_error
    assert e["overall"] < 0.14 and max(v["records"].values()) < 0.23
    assert max(x for k, x in e["records"].items() if "0A" not in k) < 0.17  # above 0 A
    assert ms.relative_rms_error["overall"] < 0.23 and max(ms.validation_relative_rms_error["records"].values()) < 0.36
    assert ms.relative_rms_error["overall"] > 1.3 * e["overall"]
    # the yield force grows with the current: alpha_b, c0b > 0, and every record is predicted from its own input
    assert bw.parameters["alpha_b"] > bw.parameters["alpha_a"] and bw.parameters["c0b"] > 0
    rec = import_utfsm(RAW / "10mm1Hz1A.txt")
    assert relative_rms_error(rec.load, predict_record(bw, rec)) == pytest.approx(v["records"]["10mm1Hz1A.txt"],
                                                                                   rel=1e-12)


def test_the_relative_rms_error_is_rms_of_the_error_over_rms_of_the_measurement():
    assert relative_rms_error(np.array([1.0, -1.0, 1.0, -1.0]), np.zeros(4)) == 1.0
    assert relative_rms_error(np.array([2.0, 0.0]), np.array([1.0, 1.0])) == pytest.approx(math.sqrt(1.0 / 2.0), rel=1e-15)
    assert relative_rms_error(np.array([3.0, -4.0]), np.array([3.0, -4.0])) == 0.0


def test_units_and_geometry():
    rec = import_utfsm(RAW / "2mm5Hz1A.txt")
    with pytest.raises(DataError, match="give the device geometry"):
        fit_records([rec], "msrubber")
    with pytest.raises(InputError, match="force units"):
        fit_records([rec], "bouc-wen", frame=Frame("material", 1.0, 1.0))
    dev = WANG2021_DEVICE
    fr = Frame("material", dev.strain_per_deflection, dev.force_per_stress)
    np.testing.assert_allclose(fr.motion(rec), rec.motion / (5 * 0.04), rtol=1e-15)  # five layers in series
    np.testing.assert_allclose(fr.load(rec), rec.load / (2 * 0.01), rtol=1e-15)  # two stacks in parallel
    as_strain = RigRecord(rec.time_s, fr.motion(rec), fr.load(rec), rec.excitation, "strain", "stress_Pa",
                          source="s.csv")
    back = Frame("force", dev.strain_per_deflection, dev.force_per_stress)
    np.testing.assert_allclose(back.motion(as_strain), rec.motion, rtol=1e-15)
    np.testing.assert_allclose(back.load(as_strain), rec.load, rtol=1e-15)
    assert Frame("force", tesla_per_ampere=0.5).excitation(rec)[0] == 0.5
    with pytest.raises(InputError, match="unknown parameter 'mu'"):
        fit_records([rec], "msrubber", frame=Frame("force"), fixed={"mu": 1.0})
    with pytest.raises(InputError, match="tesla_per_ampere"):
        Frame("force", tesla_per_ampere=-1.0)
    with pytest.raises(InputError, match="beta"):
        fit_records([rec], "bouc-wen", fixed={"beta": -1.0})
    with pytest.raises(InputError, match="delta1"):
        fit_records([rec], "msrubber", frame=Frame("force"), fixed={"delta1": -2.0})


def test_a_held_parameter_is_held_and_a_single_current_holds_the_field_law():
    rec = import_utfsm(RAW / "2mm5Hz1A.txt")
    res = fit_records([rec], "bouc-wen", fixed={"k0": 100.0}, starts=1)
    assert res.parameters["k0"] == 100.0 and "k0" not in res.ci95
    assert res.fixed["alpha_b"] == 0.0 and any("one current" in n for n in res.notes)


# ----------------------------------------------------------------------------------- the command
def test_fit_records_json_and_parameter_file(tmp_path):
    from tests.fuzz._cli import invoke

    for name in ("2mm5Hz0A", "2mm5Hz1A", "5mm3Hz0x5A"):
        import_utfsm(RAW / f"{name}.txt").to_csv(tmp_path / f"{name}.csv")
    code, out, err = invoke(["fit-records", "2mm5Hz0A.csv", "2mm5Hz1A.csv", "--validate", "5mm3Hz0x5A.csv",
                             "--model", "bouc-wen", "--starts", "1", "--out", "bw.json", "--json", "--plot-dir", "loops"],
                            tmp_path)
    assert code == 0, err
    d = json.loads(out)
    for key in ("parameters", "ci95", "relative_rms_error", "validation_relative_rms_error", "warnings"):
        assert key in d
    assert set(d["relative_rms_error"]["records"]) == {"2mm5Hz0A.csv", "2mm5Hz1A.csv"}
    assert set(d["validation_relative_rms_error"]["records"]) == {"5mm3Hz0x5A.csv"}
    assert d["relative_rms_error"]["overall"] < 0.25 and d["model"] == "bouc-wen" and d["units"] == "force"
    assert json.loads((tmp_path / "bw.json").read_text()) == d
    assert sorted(p.name for p in (tmp_path / "loops").iterdir()) == [
        "loops_2mm5Hz0A.png", "loops_2mm5Hz1A.png", "loops_5mm3Hz0x5A.png"]
    from msrubber.mrdamper import load_bouc_wen

    assert load_bouc_wen(tmp_path / "bw.json").alpha_a == d["parameters"]["alpha_a"]
    # an MS-rubber fit in force units is not a material parameter file
    code, out, err = invoke(["fit-records", "2mm5Hz1A.csv", "--units", "force", "--starts", "1", "--out", "ms.json"],
                            tmp_path)
    assert code == 0, err
    with pytest.raises(ParameterError, match="force units"):
        load_parameters(tmp_path / "ms.json")
    # with the device's geometry it is one, with B_s in amperes (the current taken as the field)
    code, out, err = invoke(["fit-records", "2mm5Hz1A.csv", "2mm5Hz0A.csv", "--layers", "10", "--stacks", "2",
                             "--layer-thickness", "0.04", "--layer-area", "0.01", "--starts", "1", "--out", "m.json"],
                            tmp_path)
    assert code == 0, err
    assert "in place of the field (B_s in A)" in out
    assert load_parameters(tmp_path / "m.json").mu_e0 > 0


@pytest.mark.parametrize("args, needle", [
    (["r.csv", "--out", "p.json"], "give the device geometry"),
    (["r.csv", "--out", "p.json", "--units", "force", "--fix", "k0"], "is not NAME=VALUE"),
    (["r.csv", "--out", "p.json", "--units", "force", "--fix", "k0=nan"], "not finite"),
    (["r.csv", "--out", "p.json", "--units", "force", "--fix", "zz=1"], "unknown parameter 'zz'"),
    (["r.csv", "--out", "p.json", "--layers", "10"], "a geometry needs all of"),
    (["r.csv", "r.csv", "--out", "p.json", "--units", "force"], "both named r.csv"),
    (["missing.csv", "--out", "p.json", "--units", "force"], "missing.csv"),
])
def test_fit_records_refuses_bad_options_in_one_line(tmp_path, args, needle):
    from tests.fuzz._cli import invoke

    import_utfsm(RAW / "2mm5Hz1A.txt").to_csv(tmp_path / "r.csv")
    code, out, err = invoke(["fit-records", *args], tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err
    assert not (tmp_path / "p.json").exists()
