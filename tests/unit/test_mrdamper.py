"""The Bouc-Wen MR-damper model (Spencer et al. 1997): the compiled step against a stiff ODE solver, its
closed-form limits, its dissipation, and its parameter checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from msrubber.exceptions import ParameterError
from msrubber.mrdamper import BoucWenParameters, load_bouc_wen, save_bouc_wen
from msrubber.mrdamper import kernels as K
from msrubber.parameter_sets import spencer1997

#: an MR damper of the size of the measured one (N, m; per ampere)
P = dict(alpha_a=6000.0, alpha_b=60000.0, c0a=1500.0, c0b=7000.0, c1a=11000.0, c1b=80000.0, k0=4690.0, k1=1000.0,
         f0=1.2, gamma=1.0e5, beta=1.2e5, A=301.0, n=2.0)


def _arr(p):
    return np.array([p[k] for k in K.PARAM_NAMES])


def _sine(amp, freq, dt, cycles):
    w = 2 * math.pi * freq
    t = np.arange(int(round(cycles / freq / dt)) + 1) * dt
    return t, amp * np.sin(w * t), amp * w * np.cos(w * t), w


def _reference_force(p, amp, w, t, u):
    """Spencer's equations integrated by Radau at tight tolerances, written here from the paper."""
    alpha, c0, c1 = p["alpha_a"] + p["alpha_b"] * u, p["c0a"] + p["c0b"] * u, p["c1a"] + p["c1b"] * u

    def rhs(tt, s):
        z, y = s
        x, xd = amp * math.sin(w * tt), amp * w * math.cos(w * tt)
        yd = (alpha * z + c0 * xd + p["k0"] * (x - y)) / (c0 + c1)
        r = xd - yd
        return [-p["gamma"] * abs(r) * z * abs(z) ** (p["n"] - 1) - p["beta"] * r * abs(z) ** p["n"] + p["A"] * r, yd]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], method="Radau", t_eval=t, rtol=1e-10, atol=1e-14)
    z, y = sol.y
    x, xd = amp * np.sin(w * t), amp * w * np.cos(w * t)
    yd = (alpha * z + c0 * xd + p["k0"] * (x - y)) / (c0 + c1)
    return c1 * yd + p["k1"] * x + p["f0"]


#: a damper whose internal spring k0 relaxes y within milliseconds, so that the deflection's path inside a
#: step matters (in P it hardly does: k0 / (c0 + c1) is 0.05 1/s)
STIFF_K0 = dict(P, c0a=50.0, c0b=0.0, c1a=500.0, c1b=0.0, k0=2.0e4)


@pytest.mark.parametrize("p, amp, freq, dt, order", [(P, 0.025, 0.25, 0.005, True), (P, 0.005, 3.0, 0.001, True),
                                                     (STIFF_K0, 0.01, 2.0, 0.005, False)])
def test_the_step_converges_at_first_order_to_a_stiff_solver(p, amp, freq, dt, order):
    """Against Radau on the exact sine. With a fast internal spring the error has a floor, 3e-5 of the RMS
    force: the step takes the deflection linear between samples 5 ms apart; it is held there to 1e-4."""
    t, x, xd, w = _sine(amp, freq, dt, 2)
    ref = _reference_force(p, amp, w, t, 1.0)[1:]
    errs = []
    for h in (1e-3, 5e-4, 2.5e-4):
        F, _, bad = K.simulate_path(x[1:], xd[1:], np.ones(t.size - 1), dt, K.substeps_for(dt, h), _arr(p),
                                    np.array([0.0, xd[0], 0.0, 0.0]))
        assert bad == 0
        errs.append(np.sqrt(np.mean((F - ref) ** 2) / np.mean(ref**2)))
    assert errs[-1] < 3e-3
    if not order:
        assert max(errs) < 1e-4
        return
    for a, b in zip(errs, errs[1:]):  # backward Euler: halving the substep halves the error
        assert 1.6 < a / b < 2.4


def test_without_hysteresis_the_model_is_two_dashpots_in_series():
    p = dict(P, alpha_a=0.0, alpha_b=0.0, k0=0.0)
    t, x, xd, _ = _sine(0.01, 2.0, 0.002, 1.5)
    u = np.full(t.size - 1, 0.5)
    F, _, _ = K.simulate_path(x[1:], xd[1:], u, 0.002, 3, _arr(p), np.array([0.0, xd[0], 0.0, 0.0]))
    c0, c1 = p["c0a"] + 0.5 * p["c0b"], p["c1a"] + 0.5 * p["c1b"]
    np.testing.assert_allclose(F, c0 * c1 / (c0 + c1) * xd[1:] + p["k1"] * x[1:] + p["f0"], rtol=1e-12, atol=1e-9)


def test_a_long_stroke_reaches_the_closed_form_yield_force():
    """At constant velocity v with no springs, z saturates at (A/(beta+gamma))^(1/n) and the force is
    c1 (alpha z_sat + c0 v) / (c0 + c1)."""
    p = dict(P, k0=0.0, k1=0.0, f0=0.0)
    v, dt = 0.05, 1e-3
    t = np.arange(1, 401) * dt
    F, state, _ = K.simulate_path(v * t, np.full(t.size, v), np.zeros(t.size), dt, 4, _arr(p),
                                  np.array([0.0, v, 0.0, 0.0]))
    z_sat = (p["A"] / (p["beta"] + p["gamma"])) ** (1 / p["n"])
    assert state[2] == pytest.approx(z_sat, rel=1e-9)
    assert F[-1] == pytest.approx(p["c1a"] * (p["alpha_a"] * z_sat + p["c0a"] * v) / (p["c0a"] + p["c1a"]), rel=1e-9)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(alpha=st.floats(1e2, 1e5), c0=st.floats(1e1, 1e4), c1=st.floats(1e2, 1e5), kappa=st.floats(0.5, 5),
       zfrac=st.floats(0.01, 0.5), ratio=st.floats(0.05, 1), n=st.floats(1, 3), u=st.floats(0, 1),
       amp=st.floats(1e-3, 3e-2), freq=st.floats(0.2, 5))
def test_a_steady_cycle_dissipates_energy(alpha, c0, c1, kappa, zfrac, ratio, n, u, amp, freq):
    """For 0 < gamma <= beta (the hysteretic regime of MR dampers; Spencer's gamma = beta) the hysteretic
    element and the dashpots dissipate: the work done on the damper over a closed steady cycle (the loop's
    area) is >= 0; the springs k0, k1 and f0 add none. The regime is that of a damper: z can saturate within
    a stroke (z_sat = zfrac * amp, so beta follows from zfrac), and k0 lets the internal displacement y
    relax within a cycle, so that the cycle nearly closes; what it has not closed bounds the springs' and
    z's share of the work. (Where z_sat exceeds the stroke, z keeps a memory of its start for many cycles;
    at gamma = 0 with n = 1 the hysteresis vanishes.)"""
    w = 2 * math.pi * freq
    beta = P["A"] / ((1 + ratio) * (zfrac * amp) ** n)
    p = dict(P, alpha_a=alpha, alpha_b=0.0, c0a=c0, c0b=0.0, c1a=c1, c1b=0.0, k0=kappa * (c0 + c1) * w, beta=beta,
             gamma=ratio * beta, n=n)
    dt = 1.0 / freq / 400
    t, x, xd, _ = _sine(amp, freq, dt, 12)
    state = np.array([0.0, xd[0], 0.0, 0.0])
    F, end, bad = K.simulate_path(x[1:], xd[1:], np.full(t.size - 1, u), dt, 2, _arr(p), state)
    _, start, _ = K.simulate_path(x[1:-400], xd[1:-400], np.full(t.size - 401, u), dt, 2, _arr(p), state)
    assert bad == 0
    z_sat = (p["A"] / (p["beta"] + p["gamma"])) ** (1 / n)
    last = slice(t.size - 1 - 400, t.size - 1)
    work = np.sum(0.5 * (F[last][1:] + F[last][:-1]) * np.diff(x[1:][last]))  # trapezoidal loop integral
    # W = c1 int yd^2 + c0 int (xd - yd)^2 + alpha int z du + k0 int u du (u = x - y): where the cycle has
    # not quite closed (y drifts by dy), the last two may differ from a closed loop's by at most
    # (alpha z_sat + k0 max|u|) |dy|
    dy = abs(end[3] - start[3])
    slack = (alpha * z_sat + p["k0"] * (amp + max(abs(end[3]), abs(start[3])))) * dy
    assert dy < 0.05 * amp  # the cycle has nearly closed
    assert work >= -1e-3 * np.max(np.abs(F)) * amp - slack


def test_spencers_published_set_and_its_file_round_trip(tmp_path):
    s = spencer1997.damper
    assert s.command_unit == "V" and s.gamma == s.beta == 3.63e6 and s.alpha_b == 6.95e4
    save_bouc_wen(s, tmp_path / "bw.json")
    assert load_bouc_wen(tmp_path / "bw.json") == s


@pytest.mark.parametrize("change, needle", [
    ({"beta": -1.0}, "beta"), ({"gamma": 2e5}, "-beta < gamma <= beta"), ({"gamma": -1.2e5}, "-beta < gamma"), ({"n": 0.5}, "n = 0.5"),
    ({"c0a": float("nan")}, "c0a"), ({"k1": True}, "k1"), ({"A": 0.0}, "A = 0.0"), ({"c1a": "1"}, "c1a"),
])
def test_bad_parameters_are_refused_by_name(change, needle):
    with pytest.raises(ParameterError, match=None) as e:
        BoucWenParameters(**{**P, **change})
    assert needle in str(e.value)


def test_a_command_range_that_turns_a_coefficient_negative_is_refused():
    p = BoucWenParameters(**{**P, "c1b": -20000.0})
    p.check_command_range(0.5)
    with pytest.raises(ParameterError, match="c1"):
        p.check_command_range(1.0)


def test_an_ms_rubber_loader_refuses_a_bouc_wen_file(tmp_path):
    from msrubber.materials import load_parameters

    save_bouc_wen(spencer1997.damper, tmp_path / "bw.json")
    with pytest.raises(ParameterError, match="Bouc-Wen"):
        load_parameters(tmp_path / "bw.json")


def test_the_inverse_finds_the_command_of_a_force_and_leaves_the_state_alone():
    """The damper's inverse model: for a force that some command in range gives, that command (within the
    tolerance) and that force; for one out of range, the closest command, saturated; the state untouched."""
    rng = np.random.default_rng(4)
    p = _arr(P)
    t, x, xd, _ = _sine(0.01, 2.0, 1e-3, 1.3)
    state = np.array([0.0, xd[0], 0.0, 0.0])
    _, state, _ = K.simulate_path(x[1:-1], xd[1:-1], np.full(t.size - 2, 0.4), 1e-3, 1, p, state)
    before = state.copy()
    work = np.empty(4)
    for u_true in rng.uniform(0.05, 0.95, size=8):
        target, _ = K.step_into(state, x[-1], xd[-1], u_true, 1e-3, 1, p, work)
        u, f, sat, n = K.required_current(state, x[-1], xd[-1], target, 0.0, 1.0, 1e-9, 9, -1.0, 1e-3, 1, p, work)
        assert not sat and abs(u - u_true) < 1e-6 and f == pytest.approx(target, rel=1e-6) and n > 9
    np.testing.assert_array_equal(state, before)
    f_hi, _ = K.step_into(state, x[-1], xd[-1], 1.0, 1e-3, 1, p, work)
    f_lo, _ = K.step_into(state, x[-1], xd[-1], 0.0, 1e-3, 1, p, work)
    u, f, sat, _ = K.required_current(state, x[-1], xd[-1], f_hi + 2 * (f_hi - f_lo), 0.0, 1.0, 1e-9, 9, -1.0, 1e-3, 1,
                                      p, work)
    assert sat and u == 1.0 and f == f_hi


def test_simulate_force_starts_at_rest_and_follows_the_kernel():
    from msrubber.mrdamper import simulate_force

    t, x, xd, _ = _sine(0.01, 2.0, 1e-3, 1.0)
    u = np.full(t.size, 0.5)
    F, bad = simulate_force(BoucWenParameters(**P), x, xd, u, 1e-3)
    assert bad == 0 and F.shape == x.shape
    c0, c1 = P["c0a"] + 0.5 * P["c0b"], P["c1a"] + 0.5 * P["c1b"]
    assert F[0] == pytest.approx(c0 * c1 / (c0 + c1) * xd[0] + P["f0"], rel=1e-12)  # z = 0, y = x at rest
    ref, _, _ = K.simulate_path(x[1:], xd[1:], u[1:], 1e-3, 1, _arr(P), np.array([0.0, xd[0], 0.0, 0.0]))
    np.testing.assert_array_equal(F[1:], ref)
    with pytest.raises(ParameterError, match="one length"):
        simulate_force(BoucWenParameters(**P), x, xd[:-1], u, 1e-3)
