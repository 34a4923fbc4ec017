"""Tuning and Pareto fronts: the optimiser against a problem with an exact optimum, the tuned
controllers against their defaults on the tuning roads and on fresh ones, and the fronts' dominance."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import linalg, optimize, signal

from msrubber.experiments.explore import explore, non_dominated
from msrubber.experiments.tuning import EvaluationSetup, Tunable, TUNABLE, evaluate, minimise, parse_constraint, tune
from msrubber.exceptions import InputError

MS, MT, KS, KT = 504.5, 62.0, 10100.0, 252000.0  # the paper's quarter car (Sec. 3.2)


def _linear_car(c):
    """x = [z_s - z_t, z_t - z_g, v_s, v_t], input w = dz_g/dt; outputs body acceleration, deflection."""
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-KS / MS, 0, -c / MS, c / MS], [KS / MT, -KT / MT, c / MT, -c / MT]])
    B = np.array([[0.0], [-1.0], [0.0], [0.0]])
    C = np.array([[-KS / MS, 0, -c / MS, c / MS], [1.0, 0, 0, 0]])
    return A, B, C


def _exact_variances(c, q=1.0):
    """Stationary variances of body acceleration and suspension deflection for white-noise road velocity
    of intensity q [m^2/s] (Lyapunov: A P + P A^T + q B B^T = 0)."""
    A, B, C = _linear_car(c)
    P = linalg.solve_continuous_lyapunov(A, -q * B @ B.T)
    return np.diag(C @ P @ C.T)


def _simulated(cands, roads, dt):
    """The same car in discrete time (zero-order hold) on sampled white-noise velocity roads."""
    out = []
    for cand in cands:
        A, B, C = _linear_car(cand["c"])
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, np.zeros((2, 1))), dt, method="zoh")
        acc, defl = [], []
        for w in roads:
            _, y, _ = signal.dlsim((Ad, Bd, Cd, Dd, dt), w)
            acc.append(np.mean(y[2000:, 0] ** 2))
            defl.append(np.mean(y[2000:, 1] ** 2))
        out.append({"acc_var": np.array(acc), "defl_var": np.array(defl)})
    return out


def test_tuning_finds_the_exact_optimum_damping_of_a_linear_quarter_car():
    """The damping that minimises the body-acceleration variance under white-noise road velocity, with
    and without a bound on the suspension deflection, against the Lyapunov solution."""
    dt = 2e-3
    rng = np.random.default_rng(5)
    roads = [rng.standard_normal(15000) / np.sqrt(dt) for _ in range(6)]  # intensity 1 m^2/s
    c_var = (Tunable("c", "N s/m", 100.0, 20000.0, 3000.0, log=True),)
    run = lambda cands: _simulated(cands, roads, dt)  # noqa: E731

    exact = optimize.minimize_scalar(lambda lc: _exact_variances(10 ** lc)[0], bounds=(2, 4.3), method="bounded",
                                     options={"xatol": 1e-6})
    c_star, j_star = 10 ** exact.x, exact.fun
    assert 300 < c_star < 5000  # an interior optimum
    best, score = minimise(run, c_var, "acc_var", evaluations=60, seed=0)
    c = best["parameters"]["c"]
    assert _exact_variances(c)[0] <= 1.03 * j_star, (c, c_star)
    assert abs(np.log(c / c_star)) < np.log(1.35), (c, c_star)
    assert len(score.history) <= 60  # the budget is kept

    # a bound on the deflection variance that the unconstrained optimum violates: the optimum moves to
    # the damping where the bound is met exactly (the deflection variance falls with damping)
    bound = 0.8 * _exact_variances(c_star)[1]
    c_bound = optimize.brentq(lambda x: _exact_variances(x)[1] - bound, c_star, 1e5)
    best, _ = minimise(run, c_var, "acc_var", [("defl_var", bound)], evaluations=60, seed=0)
    assert best["feasible"]
    assert abs(np.log(best["parameters"]["c"] / c_bound)) < np.log(1.25), (best["parameters"]["c"], c_bound)


def test_infeasible_candidates_rank_below_every_feasible_one():
    """minimise x^2 subject to 1/x <= 0.1 (x >= 10) on [1, 100]: the search must not be drawn into the
    infeasible region, where a score proportional to the objective (x^2 (1 + violation) = 10 x) would
    fall towards x = 1; the constrained optimum x = 10 is found to 3 %."""
    x_var = (Tunable("x", "-", 1.0, 100.0, 50.0, log=True),)

    def run(cands):
        return [{"obj": np.array([c["x"] ** 2]), "g": np.array([1.0 / c["x"]])} for c in cands]

    best, score = minimise(run, x_var, "obj", [("g", 0.1)], evaluations=60, seed=0)
    assert best["feasible"] and best["parameters"]["x"] >= 10.0
    assert best["parameters"]["x"] == pytest.approx(10.0, rel=0.03)
    ran = [h for h in score.history if not h["feasible"]]
    assert ran and all(h["parameters"]["x"] < 10.0 for h in ran)


def test_a_constraint_factor_scales_the_reference_strategys_value(tmp_path):
    """METRIC<=FACTOR*STRATEGY: the bound is FACTOR times the reference strategy's Monte Carlo mean on the
    tuning roads (evaluated independently here)."""
    setup = EvaluationSetup(realizations=2, duration=0.5, seed=2)
    res = tune("skyhook-continuous", "body_acceleration", ["suspension_deflection<=1.3*passive-off"], setup=setup,
               evaluations=12, out_dir=tmp_path)
    ref = float(np.mean(evaluate(setup, "passive-off", [{}])[0]["suspension_deflection"]))
    c = res.constraints["suspension_deflection<=1.3*passive-off"]
    assert c["factor"] == 1.3 and c["reference"] == "passive-off"
    assert c["bound"] == pytest.approx(1.3 * ref, rel=1e-12)
    assert c["satisfied"] == (c["mean"] <= 1.3 * ref)


def test_every_strategy_declares_its_constants():
    for s, vs in TUNABLE.items():
        for v in vs:
            assert v.unit and v.low < v.high and v.low <= v.default <= v.high, (s, v)
    assert TUNABLE["passive-off"] == ()
    assert {v.name for v in TUNABLE["hybrid"]} == {"c_sky", "c_ground", "hybrid_alpha"}


@pytest.mark.parametrize("text,expected", [
    ("suspension_deflection<=passive-off", ("suspension_deflection", None, "passive-off", 1.0)),
    ("dynamic_tire_load <= 0.2", ("dynamic_tire_load", 0.2, None, 1.0)),
    ("coil_energy<=1.5*skyhook", ("coil_energy_J", None, "skyhook", 1.5)),
])
def test_parse_constraint(text, expected):
    assert parse_constraint(text) == expected


@pytest.mark.parametrize("text", ["x<=1", "body_acceleration>=1", "body_acceleration<=nope", "body_acceleration<=inf",
                                  "body_acceleration<=-2*skyhook", ""])
def test_parse_constraint_refuses(text):
    with pytest.raises(InputError):
        parse_constraint(text)


def test_tuned_skyhook_is_no_worse_than_the_default_and_is_checked_on_fresh_roads(tmp_path):
    setup = EvaluationSetup(realizations=5, duration=2.0, seed=3)
    res = tune("skyhook-continuous", "weighted_body_acceleration", ["suspension_deflection<=passive-off"], setup=setup,
               evaluations=30, validate=5, out_dir=tmp_path)
    assert res.objective["mean"] <= res.baseline["objective"]["mean"]
    assert all(c["satisfied"] for c in res.constraints.values())
    # the tuned constant's objective is its Monte Carlo mean on the tuning roads, recomputed independently
    again = evaluate(setup, "skyhook-continuous", [res.parameters])[0]
    assert res.objective["mean"] == pytest.approx(np.mean(again["weighted_body_acceleration"]), rel=1e-12)
    # fresh roads: realisations after the tuning ones (not the same numbers as on the tuning roads)
    v = res.validation
    assert v["realizations"] == 5 and v["objective"]["mean"] != res.objective["mean"]
    assert np.isfinite(v["objective"]["mean"]) and np.isfinite(v["baseline"]["mean"])
    d = res.to_dict()
    assert set(d) >= {"strategy", "parameters", "objective", "constraints", "baseline", "evaluations"}
    assert set(d["baseline"]) == {"parameters", "objective"} and set(d["objective"]) == {"mean", "ci95"}
    res.write(tmp_path)
    assert json.loads((tmp_path / "tune.json").read_text())["parameters"] == res.parameters
    assert len((tmp_path / "history.csv").read_text().splitlines()) == res.evaluations + 1
    # the same command again: the same answer, from the stored evaluations
    res2 = tune("skyhook-continuous", "weighted_body_acceleration", ["suspension_deflection<=passive-off"],
                setup=setup, evaluations=30, validate=5, out_dir=tmp_path)
    assert res2.parameters == res.parameters and res2.objective == res.objective


def test_tuning_roads_are_the_montecarlo_roads():
    from msrubber.experiments import MonteCarloConfig, run_montecarlo

    setup = EvaluationSetup(realizations=3, duration=0.5, seed=11)
    ours = evaluate(setup, "skyhook", [{}])[0]
    mc = run_montecarlo(MonteCarloConfig(strategies=("skyhook",), realizations=3, duration=0.5, seed=11),
                        workers=1, progress=False)
    got = [r["metrics"]["skyhook"]["body_acceleration"] for r in mc.per_realisation]
    assert ours["body_acceleration"].tolist() == pytest.approx(got, rel=1e-12)


def test_refuses_what_cannot_be_tuned():
    with pytest.raises(InputError, match="no free constant"):
        tune("passive-off", "body_acceleration", setup=EvaluationSetup(realizations=2, duration=0.2))
    with pytest.raises(InputError, match="unknown metric"):
        tune("skyhook", "comfort", setup=EvaluationSetup(realizations=2, duration=0.2))
    with pytest.raises(InputError, match="evaluations"):
        tune("hybrid", "body_acceleration", setup=EvaluationSetup(realizations=2, duration=0.2), evaluations=5)


def test_non_dominated():
    F = np.array([[1, 5], [2, 2], [3, 1], [2, 3], [2, 2], [4, 4]], dtype=float)
    assert sorted(non_dominated(F).tolist()) == [0, 1, 2]


def test_front_points_are_non_dominated_within_their_strategy(tmp_path):
    setup = EvaluationSetup(realizations=2, duration=1.0, seed=1)
    res = explore(("passive-on", "skyhook-continuous", "passive-off"), ("weighted_body_acceleration",
                  "dynamic_tire_load"), setup=setup, population=6, generations=2, out_dir=tmp_path)
    res.write(tmp_path)
    rows = [ln.split(",") for ln in (tmp_path / "front.csv").read_text().splitlines()]
    head = rows[0]
    assert head[:1] == ["strategy"] and "weighted_body_acceleration_ci95" in head
    io, it = head.index("weighted_body_acceleration"), head.index("dynamic_tire_load")
    by = {}
    for r in rows[1:]:
        by.setdefault(r[0], []).append((float(r[io]), float(r[it])))
    assert set(by) == {"passive-on", "skyhook-continuous", "passive-off"} and len(by["passive-off"]) == 1
    for s, pts in by.items():
        for a in pts:
            assert not any(b[0] <= a[0] and b[1] <= a[1] and b != a for b in pts), (s, a)
    # every point of a front is what an independent evaluation of its constants gives
    p = res.fronts["skyhook-continuous"][0]
    again = evaluate(setup, "skyhook-continuous", [p["parameters"]])[0]
    assert p["dynamic_tire_load"]["mean"] == pytest.approx(np.mean(again["dynamic_tire_load"]), rel=1e-12)
    assert (tmp_path / "front.png").stat().st_size > 0 and "hypervolume" in (tmp_path / "report.md").read_text()
    assert all(h >= 0 for h in res.hypervolume.values())
    # the hypervolume of each front, by hand: the objectives divided by their largest value over every
    # front, the area dominated up to the reference point (1.1, 1.1) (a staircase in two objectives)
    objs = ("weighted_body_acceleration", "dynamic_tire_load")
    allF = np.array([[p[o]["mean"] for o in objs] for pts in res.fronts.values() for p in pts])
    scale = allF.max(axis=0)
    assert [res.reference["scale"][o] for o in objs] == pytest.approx(scale.tolist(), rel=1e-12)
    for s, pts in res.fronts.items():
        F = sorted(tuple(np.array([p[o]["mean"] for o in objs]) / scale) for p in pts)
        area, y_prev = 0.0, 1.1
        for x, y in F:
            if y < y_prev:
                area += (1.1 - x) * (y_prev - y)
                y_prev = y
        assert res.hypervolume[s] == pytest.approx(area, rel=1e-9, abs=1e-12), s


def test_a_field_constant_above_the_designed_field_limit_is_clamped():
    from msrubber.experiments.tuning import effective_values

    assert effective_values({"field_T": 0.8, "field_max": 0.4}, (0.0, 0.83)) == {"field_T": 0.4, "field_max": 0.4}
    assert effective_values({"field_T": 0.3, "field_max": 0.4}, (0.0, 0.83)) == {"field_T": 0.3, "field_max": 0.4}
    setup = EvaluationSetup(realizations=1, duration=0.3, seed=2)
    a, b = evaluate(setup, "passive-on", [{"field_T": 0.8, "field_max": 0.4}, {"field_T": 0.4, "field_max": 0.4}])
    assert a["body_acceleration"].tolist() == b["body_acceleration"].tolist()
