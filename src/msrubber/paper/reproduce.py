"""``msrubber reproduce``: the whole paper on built-in defaults, in one report.

1. the fit on the shipped synthetic data (Sec. 2.2; Figs. 2-5);
2. the inverse-model check (Sec. 3.1; Fig. 6);
3. the H-infinity design (Sec. 3.2; Fig. 8);
4. the ten simulations: five strategies on the bump and on the random road (Sec. 4; Tables 1-2,
   Figs. 10-13), plus the spread of the random-road RMS values over further road seeds.

Everything is seeded; the same command gives the same numbers.
"""

from __future__ import annotations

import os
import re
import time
import warnings
from dataclasses import dataclass, field, replace
from importlib import resources
from types import SimpleNamespace
from typing import Callable

import numpy as np

from ..control import LTIPlant, closed_loop_hinf_norm, synthesize_sof_hinf
from ..control.strategies import ALL_STRATEGIES, PAPER_STRATEGIES
from ..exceptions import InputError
from ..experiments.explore import explore
from ..experiments.montecarlo import summarize
from ..experiments.tuning import EvaluationSetup, evaluate, tune
from ..identification import IdentifiabilityWarning, fit_msrubber_least_squares, read_modulus_csv, shipped_data_path
from ..inverse import inverse_check
from ..materials import MSRubber
from ..parameter_sets import DEFAULT_MAXWELL, get_parameter_set, wang2021
from ..scenario import (
    ControlSetup,
    build_road,
    lqr_gain_for,
    paper_bump,
    paper_random_road,
    resolve_parameters,
    run_strategies,
    strategy_setup,
)
from ..simulation import METRICS
from ..study import RoadSpec, paper_study_text, parse_study
from ..vehicle import hinf_plant_matrices
from ..vehicle.actuator import FieldActuator
from ..vehicle.model import builtin_vehicle
from . import reference as ref
from .checks import conclusions, hypothesis_runs, staging_evidence

__all__ = ["Reproduction", "reproduce", "simulate_paper_cases", "conclusions", "vehicle_cases", "paper_study"]


@dataclass
class Reproduction:
    """Everything ``reproduce`` computed; ``write`` puts it in a folder."""

    fit: object
    inverse: object
    design: object
    paper_K_norm: float
    K_used: tuple
    gain: str
    results: dict
    spread: dict
    timings: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)


def _paper_material() -> MSRubber:
    return MSRubber(get_parameter_set(DEFAULT_MAXWELL))


def paper_study():
    """The paper's study (package data, ``msrubber study init --from paper``): its material, strategies,
    field range and roads are the scenario that ``reproduce`` runs."""

    return parse_study(paper_study_text(), "paper.toml")


def simulate_paper_cases(K, bump_duration=5.0, random_seed=0, force_mode="linear+u", inverse_method="robust"):
    """The ten simulations: ``{"bump": {strategy: result}, "random": {...}}``: the paper's study
    (:func:`paper_study`) through the study's builder, with the gain ``K``."""
    st = paper_study()
    setup = ControlSetup(K=tuple(np.ravel(K)), field_range_T=st.field_range_T, force_mode=force_mode,
                         inverse_method=inverse_method)
    roads = {"bump": build_road(replace(st.road("bump"), duration=bump_duration))[0],
             "random": build_road(replace(st.road("random"), seed=random_seed))[0]}
    material = MSRubber(resolve_parameters(st.material_params))
    return {rname: run_strategies(st.strategies, road, material=material, setup=setup)
            for rname, road in roads.items()}


def _spread(K, seeds, force_mode, inverse_method):
    """Random-road RMS over several seeds: {strategy: {metric: (mean, std, min, max)}}."""
    material = _paper_material()
    setup = ControlSetup(K=tuple(np.ravel(K)), force_mode=force_mode, inverse_method=inverse_method)
    vals = {s: {m: [] for m in METRICS} for s in PAPER_STRATEGIES}
    for seed in seeds:
        runs = run_strategies(PAPER_STRATEGIES, paper_random_road(int(seed)), material=material, setup=setup)
        for s, r in runs.items():
            for m in METRICS:
                vals[s][m].append(r.rms[m])
    return {s: {m: (float(np.mean(v)), float(np.std(v, ddof=1)), float(np.min(v)), float(np.max(v)))
                for m, v in d.items()} for s, d in vals.items()}


def reproduce(gain: str = "paper", seed: int = 0, spread_seeds: int = 10, force_mode: str = "linear+u",
              inverse_method: str = "robust", progress: Callable[[str], None] | None = None,
              mc_realizations: int = 40) -> Reproduction:
    """Run the whole chain. ``gain``: ``"paper"`` (the published K, default), ``"design"`` (our certified
    design) or ``"lmi"`` (our coordinate-descent gain) for the hinf and active strategies."""
    if gain not in ("paper", "design", "lmi"):
        raise InputError(f"gain = {gain!r}; choose 'paper', 'design' or 'lmi'")
    say = progress or (lambda msg: None)
    timings = {}

    t = time.perf_counter()
    say("1/4 fitting the model to the shipped synthetic data (3 rounds + joint) ...")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        fit = fit_msrubber_least_squares(read_modulus_csv(shipped_data_path()), seed=seed)
    timings["fit"] = time.perf_counter() - t
    say(f"    joint relative error {fit.relative_error_percent['joint']:.3f} % ({timings['fit']:.1f} s)")

    t = time.perf_counter()
    say("2/4 inverse-model check (Fig. 6) ...")
    inv = inverse_check(MSRubber(get_parameter_set("wang2021-round3")), seed=seed)
    timings["inverse"] = time.perf_counter() - t
    cl = inv.runs["closed_loop"]["robust"]
    say(f"    closed loop: stress error {cl['stress_relative_rms_error']:.1e}, saturated "
        f"{100 * cl['fraction_saturated']:.1f} % ({timings['inverse']:.1f} s)")

    t = time.perf_counter()
    say("3/4 H-infinity static output feedback design (alpha = 4, beta = 10) ...")
    plant = LTIPlant(**hinf_plant_matrices(alpha=ref.HINF["alpha"], beta=ref.HINF["beta"]), name="quarter-car")
    design = synthesize_sof_hinf(plant, seed=seed)
    paper_norm = closed_loop_hinf_norm(plant, np.array([ref.HINF["K"]])).norm
    timings["hinf"] = time.perf_counter() - t
    say(f"    certified gamma {design.gamma:.4f} (paper 8.441; exact norm of the paper's K {paper_norm:.4f}) "
        f"({timings['hinf']:.1f} s)")
    K_used = {"paper": tuple(ref.HINF["K"]), "design": tuple(design.K.ravel()), "lmi": tuple(design.lmi_K.ravel())}[gain]

    t = time.perf_counter()
    say(f"4/4 ten simulations with the {gain} gain K = {[round(float(k), 1) for k in K_used]} ...")
    results = simulate_paper_cases(K_used, random_seed=seed, force_mode=force_mode, inverse_method=inverse_method)
    extra = {}
    if gain == "paper":
        extra = simulate_paper_cases(tuple(design.K.ravel()), random_seed=seed, force_mode=force_mode,
                                     inverse_method=inverse_method)
        extra = {r: {s: v for s, v in d.items() if s in ("hinf", "active")} for r, d in extra.items()}
    alt_mode = "u" if force_mode == "linear+u" else "linear+u"
    alt = simulate_paper_cases(K_used, random_seed=seed, force_mode=alt_mode, inverse_method=inverse_method)
    spread = _spread(K_used, range(seed, seed + spread_seeds), force_mode, inverse_method) if spread_seeds > 1 else {}
    timings["simulations"] = time.perf_counter() - t
    say(f"    done ({timings['simulations']:.1f} s, including {spread_seeds} random-road seeds for the spread)")
    t = time.perf_counter()
    say("the hypotheses behind each deviation and the paper's staged identification ...")
    hyp = hypothesis_runs(results, K_used, design.K.ravel(), seed, force_mode, inverse_method)
    staging = staging_evidence(seed)
    timings["hypotheses"] = time.perf_counter() - t
    t = time.perf_counter()
    say(f"beyond the paper: all controllers, ride comfort, a field actuator with lag, Monte Carlo ranking "
        f"({mc_realizations} roads), a half and a full car ...")
    beyond = _beyond(K_used, seed, force_mode, inverse_method, mc_realizations)
    timings["beyond"] = time.perf_counter() - t
    say(f"    done ({timings['beyond']:.1f} s)")
    return Reproduction(fit, inv, design, paper_norm, K_used, gain, results, spread, timings,
                        {"seed": seed, "spread_seeds": spread_seeds, "force_mode": force_mode, "alt_force_mode": alt_mode,
                         "inverse_method": inverse_method, "designed_gain_results": extra, "alt_force_results": alt,
                         "beyond": beyond, "hypotheses": hyp, "staging": staging})


TAU_SWEEP = (0.0, 0.005, 0.01, 0.02)
LAG_STRATEGIES = ("skyhook", "hinf", "skyhook-continuous", "lqr")
BEYOND_METRICS = ("body_acceleration", "weighted_body_acceleration", "suspension_deflection", "tire_deflection",
                  "dynamic_tire_load")


#: the controllers whose constants the report tunes (their defaults are illustrative, not the paper's),
#: with the budget of each tuning, and the tuning's objective and constraint
TUNED = {"skyhook-continuous": 40, "groundhook": 40, "hybrid": 60, "lqr": 60}
TUNE_OBJECTIVE = "weighted_body_acceleration"
TUNE_CONSTRAINT = "suspension_deflection<=passive-off"
TUNE_ROADS = 8
#: the strategies and the search of the report's Pareto front
FRONT_STRATEGIES = ("passive-on", "skyhook-continuous", "hinf", "active")
FRONT_OBJECTIVES = ("weighted_body_acceleration", "dynamic_tire_load")
FRONT_SEARCH = {"realizations": 4, "population": 8, "generations": 3}


def _tuning(K, seed, force_mode, inverse_method):
    """The illustrative controllers tuned on the paper's random road (common random roads, the published or
    designed gain for hinf and active), each checked on as many fresh roads."""

    setup = EvaluationSetup(realizations=TUNE_ROADS, seed=seed, gain=list(np.ravel(K)), force_mode=force_mode,
                            inverse_method=inverse_method)
    return {s: tune(s, TUNE_OBJECTIVE, [TUNE_CONSTRAINT], setup=setup, evaluations=n, validate=TUNE_ROADS,
                    workers=os.cpu_count() or 1) for s, n in TUNED.items()}


def _front(K, seed, force_mode, inverse_method):
    setup = EvaluationSetup(realizations=FRONT_SEARCH["realizations"], seed=seed, force_mode=force_mode,
                            inverse_method=inverse_method)
    return explore(FRONT_STRATEGIES, FRONT_OBJECTIVES, setup=setup, population=FRONT_SEARCH["population"],
                   generations=FRONT_SEARCH["generations"], workers=os.cpu_count() or 1)


def _beyond(K, seed, force_mode, inverse_method, mc_realizations):
    """Every controller on both roads (with comfort metrics and coil energy), the actuator-lag sweep, and a
    Monte Carlo ranking of all strategies on the random road; the illustrative controllers with their tuned
    constants (:func:`_tuning`); and the Pareto front of the paper's car on the paper's random road."""

    material = _paper_material()
    tuned = _tuning(K, seed, force_mode, inverse_method)
    values = {s: t.parameters for s, t in tuned.items()}
    base = ControlSetup(K=tuple(np.ravel(K)), force_mode=force_mode, inverse_method=inverse_method)
    setups = {s: strategy_setup(s, values.get(s, {}), base) for s in ALL_STRATEGIES}
    roads = {"bump": paper_bump(), "random": paper_random_road(seed)}
    table = {}
    for rname, road in roads.items():
        table[rname] = {}
        for s in ALL_STRATEGIES:
            r = run_strategies((s,), road, material=material, setup=setups[s])[s]
            table[rname][s] = {**r.rms, "vdv": r.vdv, "coil_energy_J": r.coil_energy}
    lag = {}
    for s in LAG_STRATEGIES:
        lag[s] = {}
        for tau in TAU_SWEEP:
            r = run_strategies((s,), roads["random"], material=material,
                               setup=replace(setups[s], actuator=FieldActuator(tau_B=tau)))[s]
            lag[s][tau] = {**r.rms, "coil_energy_J": r.coil_energy}
    mc = None
    if mc_realizations >= 2:  # the roads of `msrubber montecarlo --seed`, every strategy with its tuned constants
        ev = EvaluationSetup(realizations=mc_realizations, seed=seed, gain=list(np.ravel(K)), force_mode=force_mode,
                             inverse_method=inverse_method)
        res = {s: evaluate(ev, s, [values.get(s, {})], workers=os.cpu_count() or 1)[0] for s in ALL_STRATEGIES}
        for s, r in res.items():
            if "failed" in r:
                raise InputError(f"the Monte Carlo ranking: {s} failed: {r['failed']}")
        per = [{"key": [i], "metrics": {s: {m: float(v[i]) for m, v in res[s].items()} for s in ALL_STRATEGIES}}
               for i in range(mc_realizations)]
        summary, paired = summarize(per, list(ALL_STRATEGIES))
        mc = SimpleNamespace(per_realisation=per, summary=summary, paired=paired)
    return {"table": table, "lag": lag, "mc": mc, "tuned": tuned, "front": _front(K, seed, force_mode, inverse_method),
            "vehicles": vehicle_cases(K, seed, force_mode, inverse_method)}


VEHICLE_METRICS = ("body_acceleration", "weighted_body_acceleration", "pitch_acceleration", "roll_acceleration",
                   "vibration_total_value", "suspension_deflection", "tire_deflection", "dynamic_tire_load",
                   "coil_energy_J")


VEHICLE_LABELS = {"body_acceleration": "heave acc. [m/s²]", "weighted_body_acceleration": "a_w Wk [m/s²]",
                  "pitch_acceleration": "pitch acc. [rad/s²]", "roll_acceleration": "roll acc. [rad/s²]",
                  "vibration_total_value": "VTV [m/s²]", "suspension_deflection": "susp. defl. [m]",
                  "tire_deflection": "tire defl. [m]", "dynamic_tire_load": "dyn. tire load [-]",
                  "coil_energy_J": "coil energy [J]"}


def vehicle_cases(K, seed: int = 0, force_mode: str = "linear+u", inverse_method: str = "robust") -> dict:
    """The built-in half and full cars, every strategy, on the bump (full width, 25 m/s) and the random road
    (60 km/h; the full car's right track coherent with the left, Dodds & Robson): ``{vehicle: {road:
    {strategy: VehicleResult}}}``. hinf and active use ``K`` at every corner (decentralised), lqr the
    vehicle's own LQR gain."""

    material = _paper_material()
    b, r = wang2021.BUMP, wang2021.RANDOM_ROAD
    roads = {"bump": RoadSpec("bump", "bump", b["speed_kmh"], b["duration"], wang2021.TIME_STEP),
             "random": RoadSpec("random", "random", r["speed_kmh"], r["duration"], wang2021.TIME_STEP, gq=r["gq"],
                                seed=seed, tracks="correlated")}
    out = {}
    for name in ("half", "full"):
        model = builtin_vehicle(name)
        setup = ControlSetup(K=K, lqr_K=lqr_gain_for(model), force_mode=force_mode, inverse_method=inverse_method)
        out[name] = {}
        for rname, spec in roads.items():
            left, right, speed = build_road(spec, model)
            out[name][rname] = run_strategies(ALL_STRATEGIES, left, material=material, vehicle=model, setup=setup,
                                              speed=speed, right=right)
    return out


def _paper_tables():
    return {"bump": {s: dict(zip(ref.METRIC_ORDER, v)) for s, v in ref.TABLE1.items()},
            "random": {s: dict(zip(ref.METRIC_ORDER, v)) for s, v in ref.TABLE2.items()}}


def _our_tables(results):
    return {road: {s: res.rms for s, res in d.items()} for road, d in results.items()}


# ----------------------------------------------------------------------------------- report
def _interpretation_entries() -> list[tuple[str, str]]:
    text = (resources.files("msrubber") / "data" / "interpretations.md").read_text(encoding="utf-8")
    entries = []
    for block in re.split(r"\n(?=### )", text):
        if not block.startswith("### "):
            continue
        title = block.splitlines()[0][4:].strip()
        block = re.split(r"\n#", block)[0]
        m = re.search(r"- \*\*Effect[^*]*:\*\*(.*?)(?=\n- \*\*|\Z)", block, re.S)
        effect = " ".join(m.group(1).split()) if m else "see docs/interpretations.md"
        entries.append((title, effect))
    return entries
