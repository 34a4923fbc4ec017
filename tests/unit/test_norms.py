"""The H-infinity norm: two independent algorithms against each other and against a frequency sweep; the
design never fails on a norm evaluation, and its quality does not depend on the seed."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from msrubber import SolverError
from msrubber.control import LTIPlant, synthesize_sof_hinf
from msrubber.control.norms import hinf_norm, sigma_max
from msrubber.vehicle import hinf_plant_matrices

warnings.filterwarnings("ignore", message="Solution may be inaccurate")

#: a closed loop of the quarter car (a trial gain of the refinement with seed 1) on which SLICOT AB13DD
#: with tol = 1e-10 stops with "the QR algorithm did not converge"; before the fallback this ended
#: `msrubber hinf --seed 1` with a traceback
AB13DD_FAILS = dict(
    A=[[0.0, 0.0, 4.0, -16.0], [0.0, 0.0, 0.0, 64.0],
       [-5.004955401387512, -1.1358882427145622, -2.4459172957619564, 1.5857284440039643],
       [10.181451612903226, -61.19735637721977, 4.975666434322206, -3.225806451612903]],
    B=[[0.0], [-64.0], [0.0], [0.0]],
    C=[[-1.251238850346878, -0.28397206067864056, -0.6114793239404891, 0.39643211100099107],
       [0.25, 0.0, 0.0, 0.0], [0.0, 0.15625, 0.0, 0.0]],
    D=[[0.0], [0.0], [0.0]],
)


def random_stable(rng):
    n, m, p = rng.integers(1, 8), rng.integers(1, 4), rng.integers(1, 4)
    A = rng.normal(size=(n, n)) * 10 ** rng.uniform(-2, 3)
    A -= (np.max(np.linalg.eigvals(A).real) + abs(rng.normal()) * 10 ** rng.uniform(-3, 1)) * np.eye(n)
    D = rng.normal(size=(p, m)) * (rng.random() < 0.5)
    return A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), D


@pytest.mark.parametrize("seed", range(40))
def test_bruinsma_steinbuch_equals_slicot(seed):
    A, B, C, D = random_stable(np.random.default_rng(seed))
    a = hinf_norm(A, B, C, D, method="slycot")
    b = hinf_norm(A, B, C, D, method="bbbs")
    assert b.norm == pytest.approx(a.norm, rel=1e-7)
    # the reported peak frequency attains the norm (a value of G, not a bound)
    assert sigma_max(A, B, C, D, b.peak_frequency) == pytest.approx(b.norm, rel=1e-7)


@pytest.mark.parametrize("seed", range(10))
def test_norm_bounds_a_dense_frequency_sweep(seed):
    A, B, C, D = random_stable(np.random.default_rng(1000 + seed))
    # a log grid, refined around every pole (lightly damped peaks are narrow)
    ev = np.linalg.eigvals(A)
    local = [abs(lam.imag) + abs(lam.real) * np.linspace(-3, 3, 601) for lam in ev]
    w = np.concatenate([[0.0], np.geomspace(1e-4, 1e5, 3000), *[x[x >= 0] for x in local]])
    swept = max(sigma_max(A, B, C, D, x) for x in w)
    res = hinf_norm(A, B, C, D, method="bbbs")
    assert swept <= res.norm * (1 + 1e-9)
    assert swept >= res.norm * (1 - 2e-2)


def test_closed_form_first_order():
    # G(s) = b c / (s + a) + d with a, b, c > 0: the peak is at w = 0, |b c / a + d|
    for a, b, c, d in ((2.0, 3.0, 0.5, 0.0), (0.1, 1.0, 1.0, -5.0), (10.0, 1.0, 1.0, 7.0)):
        val = hinf_norm([[-a]], [[b]], [[c]], [[d]], method="bbbs").norm
        assert val == pytest.approx(max(abs(b * c / a + d), abs(d)), rel=1e-9)


def test_fallback_when_ab13dd_fails(monkeypatch):
    """AB13DD's failure on this loop ('the QR algorithm did not converge' at tol 1e-10) depends on the
    processor's rounding, so it is made to happen here: the chain then takes AB13DD at 1e-8, and with
    both failing the Bruinsma-Steinbuch iteration, each giving the loop's norm (checked against a
    peak-refined dense sweep, independent of both algorithms)."""
    import slycot

    M = {k: np.array(v) for k, v in AB13DD_FAILS.items()}
    A, B, C, D = M["A"], M["B"], M["C"], M["D"]
    w = np.concatenate([[0.0], np.geomspace(1e-3, 1e4, 20001)])
    swept, w_peak = max((sigma_max(A, B, C, D, x), x) for x in w)
    fine = np.linspace(w_peak * 0.999, w_peak * 1.001, 2001)
    truth = max(sigma_max(A, B, C, D, x) for x in fine)
    real = slycot.ab13dd
    calls = []

    def fails_at_tight_tolerance(*args, tol, **kwargs):
        calls.append(tol)
        if tol < 1e-9:
            raise slycot.exceptions.SlycotArithmeticError("The QR algorithm did not converge", 1)
        return real(*args, tol=tol, **kwargs)

    monkeypatch.setattr(slycot, "ab13dd", fails_at_tight_tolerance)
    res = hinf_norm(A, B, C, D)
    assert calls == [1e-10, 1e-8] and res.method == "slycot-tol1e-8"
    assert res.norm == pytest.approx(truth, rel=1e-7)

    def broken(*args, **kwargs):
        raise slycot.exceptions.SlycotArithmeticError("The QR algorithm did not converge", 1)

    monkeypatch.setattr(slycot, "ab13dd", broken)
    res = hinf_norm(A, B, C, D)
    assert res.method == "bbbs" and res.norm == pytest.approx(truth, rel=1e-7)
    with pytest.raises(SolverError, match="QR algorithm did not converge"):
        hinf_norm(A, B, C, D, method="slycot")


@pytest.mark.slow
def test_every_seed_a_good_design():
    """For seeds 0-30 the certified gamma stays at or below the paper's 8.441 (Wang et al. 2021, Sec. 3.2)."""
    plant = LTIPlant(**hinf_plant_matrices())
    gammas = [synthesize_sof_hinf(plant, seed=s).gamma for s in range(31)]
    assert max(gammas) <= 8.441
    assert max(gammas) - min(gammas) <= 1e-4 * min(gammas)


def test_same_seed_same_gain():
    plant = LTIPlant(**hinf_plant_matrices())
    a = synthesize_sof_hinf(plant, seed=3)
    b = synthesize_sof_hinf(plant, seed=3)
    assert np.array_equal(a.K, b.K) and a.gamma == b.gamma


def test_refinement_survives_a_norm_that_always_fails(monkeypatch):
    """A trial point whose norm cannot be computed is rejected: the design still ends with a gain."""
    from msrubber import SolverError
    from msrubber.control.hinf import bounds, objective

    real = objective.closed_loop_hinf_norm
    calls = {"n": 0}

    def flaky(plant, K, method="auto", **kwargs):
        calls["n"] += 1
        if method == "auto" and calls["n"] % 3 == 0:
            raise SolverError("simulated failure of every norm algorithm")
        return real(plant, K, method=method, **kwargs)

    for module in (objective, bounds):  # every caller of the norm in the design
        monkeypatch.setattr(module, "closed_loop_hinf_norm", flaky)
    d = synthesize_sof_hinf(LTIPlant(**hinf_plant_matrices()), seed=1)
    assert d.stable and d.gamma < 8.5


def dense_sweep(A, B, C, D, w):
    n = A.shape[0]
    M = (1j * w)[:, None, None] * np.eye(n) - A
    T = C @ np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape)) + D
    return float(np.linalg.svd(T, compute_uv=False)[:, 0].max())


@pytest.mark.parametrize("name, rel", [("DIS5", 1e-6), ("TF1", 1e-5)])
def test_a_peak_that_ab13dd_misses_is_found(name, rel):
    """Gains of earlier designs (``gains`` in the data file, with a note on each) on whose closed loops
    AB13DD returns a lower local peak. ``rel``: the accuracy that the check resolves; on TF1's sharp peak
    (a resonance 1,000 times below the matrix's scale) two crossings 1e-6 below the peak are not
    resolved, 1e-5 below are."""
    import json
    from pathlib import Path

    import slycot

    from msrubber.control.plant import closed_loop_hinf_norm, closed_loop_matrices

    data = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_extra.json").read_text())
    plant = LTIPlant.from_dict(data["plants"][name])
    K = data["gains"][name]["K"]
    A, B, C, D = closed_loop_matrices(plant, np.array(K))
    poles = np.linalg.eigvals(A)
    truth = dense_sweep(A, B, C, D, np.concatenate([[0.0], np.geomspace(1e-5, 1e5, 200001), np.abs(poles.imag)]))
    n = A.shape[0]
    raw = float(slycot.ab13dd("C", "I", "N", "D" if np.any(D) else "Z", n, B.shape[1], C.shape[0], A, np.eye(n),
                              B, C, D, tol=1e-10)[0])
    if raw >= truth * (1 - rel):
        pytest.skip(f"this SLICOT build finds the peak itself ({raw:.6g})")
    for method in ("auto", "control"):
        res = closed_loop_hinf_norm(plant, np.array(K), method=method)
        assert res.norm == pytest.approx(truth, rel=rel), method
    assert hinf_norm(A, B, C, D).method != "slycot"  # the unchecked answer is not the one returned


def refined_sweep(A, B, C, D):
    """The peak of a dense log sweep (with the poles' frequencies), refined by a bounded scalar search
    between the grid neighbours of its three highest local maxima: a value the response reaches,
    computed without the Hamiltonian or SLICOT."""
    from scipy.optimize import minimize_scalar

    poles = np.linalg.eigvals(A)
    w = np.unique(np.concatenate([[0.0], np.geomspace(1e-5, 1e5, 100001), np.abs(poles.imag), np.abs(poles)]))
    n = A.shape[0]
    M = (1j * w)[:, None, None] * np.eye(n) - A
    s = np.linalg.svd(C @ np.linalg.solve(M, np.broadcast_to(B, (w.size,) + B.shape)) + D, compute_uv=False)[:, 0]
    best = float(s.max())
    inner = 1 + np.nonzero((s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:]))[0]
    for j in inner[np.argsort(-s[inner])][:3]:
        r = minimize_scalar(lambda x: -sigma_max(A, B, C, D, x), bounds=(w[j - 1], w[j + 1]), method="bounded",
                            options=dict(xatol=1e-14 * w[j + 1]))
        best = max(best, -float(r.fun))
    return max(best, float(np.linalg.norm(D, 2)))


def _check_cases():
    import json
    from pathlib import Path

    from msrubber.control.plant import closed_loop_matrices

    data = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_extra.json").read_text())
    for name in ("TF1", "DIS5"):  # closed loops in the plant's own coordinates, as closed_loop_hinf_norm has them
        plant = LTIPlant.from_dict(data["plants"][name])
        yield name, closed_loop_matrices(plant, np.array(data["gains"][name]["K"]))
    for seed in range(6):
        yield f"random-{seed}", random_stable(np.random.default_rng(500 + seed))


@pytest.mark.parametrize("case", list(_check_cases()), ids=lambda c: c[0])
def test_every_low_claim_is_refuted(case, monkeypatch):
    """The check of an AB13DD answer, without SLICOT's own answer: AB13DD is made to claim a value below
    the true peak by 50 % down to 1e-5 (the check's level is 1e-6 above a claim), and the returned norm
    is then the peak to 1e-6, from the fallback; the true value itself is accepted as SLICOT's. On TF1
    the Hamiltonian's eigenvalues leave the imaginary axis (a check of on-axis crossings alone accepted
    claims 5 % and 0.1 % below), on DIS5 the feedthrough exceeds a claim 50 % below."""
    import slycot

    _, (A, B, C, D) = case
    truth = refined_sweep(A, B, C, D)
    claim = {}

    def claims(*args, tol, **kwargs):
        return claim["g"], 1.0

    monkeypatch.setattr(slycot, "ab13dd", claims)
    for f in (0.5, 0.8, 0.9, 0.95, 0.99, 0.999, 0.9999, 1 - 1e-5):
        claim["g"] = truth * f
        res = hinf_norm(A, B, C, D)
        assert res.method == "bbbs", f
        assert res.norm == pytest.approx(truth, rel=1e-6), f
    claim["g"] = truth * (1 + 1e-7)
    assert hinf_norm(A, B, C, D).method == "slycot"


@pytest.mark.parametrize("seed", range(30))
def test_no_answer_below_the_sweep(seed):
    """On random stable systems the returned norm is never below a dense sweep (it may exceed the sweep
    only between its points)."""
    rng = np.random.default_rng(1000 + seed)
    A, B, C, D = random_stable(rng)
    ev = np.abs(np.linalg.eigvals(A))
    w = np.concatenate([[0.0], np.geomspace(1e-3 * ev.min(), 1e3 * ev.max(), 20001), np.abs(np.linalg.eigvals(A).imag)])
    assert hinf_norm(A, B, C, D).norm >= dense_sweep(A, B, C, D, w) * (1 - 1e-9)


def test_lightly_damped_modes_are_not_crossing_candidates():
    """Above the peak, a Hamiltonian of a system with lightly damped modes (damping ratio 0.01) has
    eigenvalues 1 % of their modulus off the axis, each with its mirror image -conj(lambda): genuine, not
    crossings perturbed off the axis, so no frequency is a candidate crossing; just below the peak, the
    crossings are found beside the mode's frequency."""
    from msrubber.control.norms import _crossings

    blocks = []
    for wn in (1.0, 3.0, 10.0, 30.0):
        blocks.append(np.array([[0.0, 1.0], [-wn**2, -2 * 0.01 * wn]]))
    n = 2 * len(blocks)
    A = np.zeros((n, n))
    for i, b in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    B = np.zeros((n, 1))
    B[1::2, 0] = 1.0
    C = np.zeros((1, n))
    C[0, 0::2] = 1.0
    D = np.zeros((1, 1))
    peak = hinf_norm(A, B, C, D, method="bbbs").norm
    assert _crossings(A, B, C, D, 2.0 * peak, 1.0).size == 0
    below = _crossings(A, B, C, D, 0.9 * peak, 1.0)
    assert below.size >= 2 and np.min(np.abs(below - 1.0)) < 0.05
