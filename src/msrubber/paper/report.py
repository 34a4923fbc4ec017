"""The report of ``msrubber reproduce``: ``report.md`` with the paper's numbers beside ours, the tables and
checks as CSV, the figures and the time series (:func:`write`); the computation is
:mod:`msrubber.paper.reproduce`'s."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from .._io import atomic_write_text, ensure_dir
from ..control import LTIPlant, closed_loop_frequency_response
from ..control.strategies import ALL_STRATEGIES, PAPER_STRATEGIES
from ..simulation import METRICS
from ..vehicle import hinf_plant_matrices
from ..vehicle.model import builtin_vehicle
from . import reference as ref
from .checks import TOL, claim_rows, conclusions, deviation_rows, parameter_rows
from .reproduce import (
    BEYOND_METRICS,
    FRONT_SEARCH,
    TUNE_CONSTRAINT,
    TUNE_OBJECTIVE,
    TUNE_ROADS,
    VEHICLE_LABELS,
    VEHICLE_METRICS,
    Reproduction,
    _interpretation_entries,
    _our_tables,
    _paper_tables,
)


def _fmt(v):
    return f"{v:.4g}"


@dataclass
class _Context:
    """What the report's registered writers share: the run, the folder and the tables derived once."""

    rep: Reproduction
    d: Path
    ours: dict
    paper: dict
    par_rows: list
    dev_rows: list
    cl_rows: list

    @property
    def n_dev(self) -> int:
        return sum(abs(r["ratio"] - 1) > TOL for r in self.dev_rows)

    @property
    def n_expl(self) -> int:
        return sum(abs(r["ratio"] - 1) > TOL and r["explanation"].startswith("explained") for r in self.dev_rows)


#: the writers of the figures and tables (files), and of the report's sections (Markdown lines), in order
ARTIFACTS: list = []
SECTIONS: list = []


def _artifact(fn):
    ARTIFACTS.append(fn)
    return fn


def _section(fn):
    SECTIONS.append(fn)
    return fn


def write(rep: Reproduction, out_dir) -> dict:
    """Write report.md, the tables (CSV: Tables 1-2, parameters, deviations, claims), the figures (PNG) and the
    time series into ``out_dir``; returns the output paths and the counts of ``reproduce --json``.

    Every table and figure is one registered writer (:data:`ARTIFACTS`), every section of the report one
    registered function (:data:`SECTIONS`)."""
    d = ensure_dir(out_dir)
    ensure_dir(d / "timeseries")
    ours = _our_tables(rep.results)
    paper = _paper_tables()
    staging = rep.options["staging"]
    c = _Context(rep, d, ours, paper, parameter_rows(rep.fit, staging),
                 deviation_rows(ours, paper, rep.options["hypotheses"], rep.spread, rep.design, rep.paper_K_norm),
                 claim_rows(rep, rep.options["hypotheses"]))
    for fn in ARTIFACTS:
        fn(c)
    L = [line for fn in SECTIONS for line in fn(c)]
    atomic_write_text(d / "report.md", "\n".join(L))
    beyond = rep.options.get("beyond")
    return {"outputs": {"report": str(d / "report.md"), "parameters": str(d / "parameters.csv"),
                        "deviations": str(d / "deviations.csv"), "claims": str(d / "claims.csv"),
                        "tables": [str(d / "table1_bump_rms.csv"), str(d / "table2_random_rms.csv")],
                        "hinf": str(d / "hinf.json"),
                        **({"vehicles": str(d / "vehicles.csv")} if beyond and beyond.get("vehicles") else {}),
                        "figures": sorted(str(p) for p in d.glob("*.png"))},
            "deviations_over_25_percent": c.n_dev, "deviations_explained": c.n_expl,
            "claims": len(c.cl_rows), "claims_hold": int(sum(r["holds"] for r in c.cl_rows))}


@_artifact
def _figures(c: _Context) -> None:
    """Figs. 2-5 (the fit), 6, 8 and 10-13, and the time series of the ten simulations."""
    rep, d = c.rep, c.d
    from ..plotting import (
        plot_fields,
        plot_force_deflection,
        plot_frequency_responses,
        plot_inverse_check,
        plot_responses,
    )

    figs = {}
    for p in rep.fit.plot(d):
        figs[p.name] = p
    plot_inverse_check(rep.inverse, d / "fig06_inverse_model.png")
    plant = LTIPlant(**hinf_plant_matrices(alpha=ref.HINF["alpha"], beta=ref.HINF["beta"]))
    f = np.geomspace(0.1, 100.0, 400)
    K = np.array([rep.K_used])
    ol = closed_loop_frequency_response(plant, np.zeros_like(K), f)
    clr = closed_loop_frequency_response(plant, K, f)
    labels = ["body_acceleration", "suspension_deflection", "tire_deflection"]
    unweight = [1.0, 1.0 / ref.HINF["alpha"], 1.0 / ref.HINF["beta"]]
    cols = {"frequency_Hz": f}
    for i, lab in enumerate(labels):
        cols[f"open_{lab}"] = np.abs(ol[i, 0]) * unweight[i]
        cols[f"closed_{lab}"] = np.abs(clr[i, 0]) * unweight[i]
    plot_frequency_responses(cols, labels, d / "fig08_frequency_responses.png",
                             title=f"{rep.gain} gain K = {[round(float(k), 1) for k in rep.K_used]}")
    plot_responses(rep.results["bump"], d / "fig10_bump_responses.png", title="bump (Eq. 48)", t_max=2.0)
    plot_force_deflection({"hinf": rep.results["bump"]["hinf"], "active": rep.results["bump"]["active"]},
                          d / "fig11_force_deflection.png", title="bump: force against suspension deflection")
    plot_responses(rep.results["random"], d / "fig12_random_responses.png", title="random road (Eq. 49)")
    plot_fields({"hinf": rep.results["random"]["hinf"], "skyhook": rep.results["random"]["skyhook"]},
                d / "fig13_fields.png", title="random road: field against time")
    for road, res in rep.results.items():
        for s, r in res.items():
            r.to_csv(d / "timeseries" / f"{road}_{s}.csv")


@_artifact
def _table_csvs(c: _Context) -> None:
    """Tables 1-2 beside ours (CSV)."""
    rep, d, ours, paper = c.rep, c.d, c.ours, c.paper
    for road, name in (("bump", "table1_bump_rms.csv"), ("random", "table2_random_rms.csv")):
        lines = ["strategy,metric,paper,ours,ratio,peak_ours"]
        for s in PAPER_STRATEGIES:
            for m in METRICS:
                pv, ov = paper[road][s][m], ours[road][s][m]
                lines.append(f"{s},{m},{pv!r},{ov!r},{ov / pv!r},{rep.results[road][s].peak[m]!r}")
        atomic_write_text(d / name, "\n".join(lines) + "\n")


@_artifact
def _check_csvs(c: _Context) -> None:
    """parameters.csv, deviations.csv and claims.csv."""
    d, par_rows, dev_rows, cl_rows = c.d, c.par_rows, c.dev_rows, c.cl_rows
    _write_csv(d / "parameters.csv", ("round", "parameter", "paper", "ours", "ratio", "ci95_low", "ci95_high"), par_rows)
    _write_csv(d / "deviations.csv", ("table", "road", "strategy", "metric", "paper", "ours", "ratio", "explanation",
                                      "hypothesis", "hypothesis_result"), dev_rows)
    _write_csv(d / "claims.csv", ("claim", "section", "holds", "evidence"), cl_rows)


@_artifact
def _hinf_json(c: _Context) -> None:
    """hinf.json: the design, the published gain and the gain used."""
    rep, d = c.rep, c.d
    hinf_out = {"gamma": rep.design.gamma, "K": rep.design.K.ravel().tolist(), "lmi_gamma": rep.design.lmi_gamma,
                "lmi_K": rep.design.lmi_K.ravel().tolist(), "paper_gamma": ref.HINF["gamma"], "paper_K": list(ref.HINF["K"]),
                "paper_K_norm": rep.paper_K_norm, "K_used_in_simulations": list(rep.K_used), "gain": rep.gain}
    atomic_write_text(d / "hinf.json", json.dumps(hinf_out, indent=2) + "\n")


@_section
def _section_header(c: _Context) -> list[str]:
    """Title, source and run time."""
    rep = c.rep
    L = ["# msrubber reproduction of Wang et al. (2021)", "",
         f"{ref.SOURCE}. Generated by msrubber {__version__} with `msrubber reproduce` (seed {rep.options['seed']}). "
         f"Ratios are ours / paper; deviations above {int(TOL * 100)} % are marked **and explained**.", "",
         "Run time: " + ", ".join(f"{k} {v:.1f} s" for k, v in rep.timings.items()) + ".", ""]
    return L


@_section
def _section_fit(c: _Context) -> list[str]:
    """1. Parameter identification (Sec. 2.2, Figs. 2-5)."""
    rep, par_rows, staging = c.rep, c.par_rows, c.rep.options["staging"]
    L: list[str] = []
    L += ["## 1. Parameter identification (Sec. 2.2, Figs. 2-5)", "",
          "The paper's measurements are not published; the fit runs on the shipped synthetic data set, generated "
          "from the paper's round-2/3 parameters with 2 % noise. Recovering the paper's parameters is therefore a "
          "consistency check of the identification, not a re-analysis of the measurements.", "",
          "The rounds, each with its 95 % interval (from its own Jacobian) — ours (`staging = refit`: round 2 "
          "fits the friction again, round 3 fits it with the field parameters), the paper's staging (round 2 keeps "
          "round 1's friction), ours at 0.5 % noise, and the joint refinement:", "",
          "| round | parameter | paper | ours | ratio | 95 % interval |", "|---|---|---|---|---|---|"]
    for r in par_rows:
        flag = " **!**" if r["paper"] is not None and abs(r["ratio"] - 1) > TOL else ""
        pv = "-" if r["paper"] is None else _fmt(r["paper"])
        ratio = "-" if r["paper"] is None else f"{r['ratio']:.3f}{flag}"
        L.append(f"| {r['round']} | {r['parameter']} | {pv} | {_fmt(r['ours'])} | {ratio} | "
                 f"[{_fmt(r['ci95_low'])}, {_fmt(r['ci95_high'])}] |")
    flagged = [r for r in par_rows if r["paper"] is not None and abs(r["ratio"] - 1) > TOL and r["round"] != "round1"]
    if flagged:
        L += ["", "Parameters marked **!** (more than 25 % from the values the data were made from), and whether that "
              "value lies inside our 95 % interval:", ""]
        L += [f"- {r['round']}, {r['parameter']}: ratio {r['ratio']:.3f}; the true {_fmt(r['paper'])} is "
              + ("**inside** the interval, so the deviation is within the uncertainty of the data"
                 if r["ci95_low"] <= r["paper"] <= r["ci95_high"] else "outside the interval: a bias of the round, not "
                 "noise (see below)") for r in flagged]
        L += ["", "Round 1 is the paper's fractional fit of its own measurements; on data from the Maxwell model its "
              "values are not expected to match (docs F3)."]
    L += ["", _staging_text(rep.fit, staging), "", "| relative error [%] | paper | ours |", "|---|---|---|"]
    for k in ("round1", "round2", "round3", "joint"):
        pv = ref.RELATIVE_ERROR_PERCENT.get(k)
        L.append(f"| {k} | {pv if pv is not None else '-'} | {rep.fit.relative_error_percent[k]:.3f} |")
    if rep.fit.warnings:
        L += ["", "Identifiability warnings of the joint fit (an interval wider than ±25 % of the value, or a "
              "correlation above 0.95):", ""] + [f"- {w}" for w in rep.fit.warnings]
    L += ["", "Our relative error is defined in docs F1; the paper does not define its own, and its data are real "
          "measurements, so the numbers are not comparable one to one.", "",
          "![fit, all fields](fit_all_fields.png)", "", "![fit, zero field](fit_zero_field.png)", ""]
    return L


@_section
def _section_inverse(c: _Context) -> list[str]:
    """2. The inverse model (Sec. 3.1, Fig. 6)."""
    rep = c.rep
    L: list[str] = []
    L += ["## 2. Inverse model (Sec. 3.1, Fig. 6)", "", "| mode | method | stress error (unsaturated) | saturated | "
          "missed reachable | field RMS error [T] | evaluations/solve |", "|---|---|---|---|---|---|---|"]
    for mode, runs in rep.inverse.runs.items():
        for mth, r in runs.items():
            L.append(f"| {mode} | {mth} | {r['stress_relative_rms_error']:.2e} | {100 * r['fraction_saturated']:.1f} % | "
                     f"{100 * r['fraction_missed_reachable']:.2f} % | {r['field_rms_error_T']:.3f} | "
                     f"{r['mean_evaluations']:.1f} |")
    L += ["", "The paper shows the overlap of target and predicted stress (Fig. 6); ours holds to the solver tolerance "
          "where the target is reachable. The field is not always recoverable (docs I4).", "",
          "![inverse model](fig06_inverse_model.png)", ""]
    return L


@_section
def _section_hinf(c: _Context) -> list[str]:
    """3. H-infinity static output feedback (Sec. 3.2, Fig. 8)."""
    rep = c.rep
    L: list[str] = []
    L += ["## 3. H-infinity static output feedback (Sec. 3.2, Fig. 8)", "",
          "| quantity | paper | ours | ratio |", "|---|---|---|---|",
          f"| gamma (certified exact norm) | 8.441 | {rep.design.gamma:.4f} | {rep.design.gamma / 8.441:.4f} |",
          f"| exact norm of the paper's K | 8.441 (claimed) | {rep.paper_K_norm:.4f} | {rep.paper_K_norm / 8.441:.4f} |",
          f"| LMI coordinate descent bound | - | {rep.design.lmi_gamma:.4f} | - |",
          f"| K1 [N/m] | 8945.9 | {rep.design.K.ravel()[0]:.1f} | {rep.design.K.ravel()[0] / 8945.9:.3f} **!** |",
          f"| K2 [N s/m] | 2952.2 | {rep.design.K.ravel()[1]:.1f} | {rep.design.K.ravel()[1] / 2952.2:.3f} **!** |", "",
          f"Our certified gamma {rep.design.gamma:.4f} is below the paper's 8.441, with a gain in a different basin of "
          f"this non-convex problem (docs H4); our LMI stage alone ends at K = "
          f"{[round(float(k), 1) for k in rep.design.lmi_K.ravel()]} (exact norm {rep.design.lmi_exact_gamma:.4f}, ratios "
          f"{rep.design.lmi_K.ravel()[0] / 8945.9:.2f} and {rep.design.lmi_K.ravel()[1] / 2952.2:.2f} to the published "
          f"gain). The paper's K has exact norm {rep.paper_K_norm:.4f} > 8.441 (docs H2); its measured outputs are the "
          "text's (docs H1).", "",
          f"Simulations below use the **{rep.gain}** gain K = {[round(float(k), 1) for k in rep.K_used]}.", "",
          "![frequency responses](fig08_frequency_responses.png)", ""]
    return L


@_section
def _section_tables(c: _Context) -> list[str]:
    """4a-4b. Tables 1 and 2 with the deviations explained."""
    rep, ours, paper, dev_rows, spread = c.rep, c.ours, c.paper, c.dev_rows, c.rep.spread
    L: list[str] = []
    spread = rep.spread
    for road, title, fig in (("bump", "Table 1: RMS under the bump (Sec. 4.2)", "fig10_bump_responses.png"),
                             ("random", "Table 2: RMS under the random road (Sec. 4.3)", "fig12_random_responses.png")):
        L += [f"## 4{'a' if road == 'bump' else 'b'}. {title}", "",
              "| strategy | metric | paper | ours | ratio |" + (" seeds: mean ± std |" if road == "random" and spread else ""),
              "|---|---|---|---|---|" + ("---|" if road == "random" and spread else "")]
        notes = []
        by_key = {(r["strategy"], r["metric"]): r for r in dev_rows if r["road"] == road}
        for s in PAPER_STRATEGIES:
            for m in METRICS:
                pv, ov = paper[road][s][m], ours[road][s][m]
                ratio = ov / pv
                flag = ""
                if abs(ratio - 1) > TOL:
                    r = by_key[(s, m)]
                    notes.append(f"- **{s}, {m}** (ratio {ratio:.2f}): {r['explanation']}. Tested: {r['hypothesis_result']}.")
                    flag = f" **!{len(notes)}**"
                row = f"| {s} | {m} | {_fmt(pv)} | {_fmt(ov)} | {ratio:.2f}{flag} |"
                if road == "random" and spread:
                    mean, std, _, _ = spread[s][m]
                    row += f" {_fmt(mean)} ± {std:.2g} |"
                L.append(row)
        if notes:
            L += ["", "Deviations above 25 %:", ""] + [f"{i}. {n[2:]}" for i, n in enumerate(notes, 1)]
        L += ["", f"![{road} responses]({fig})", ""]
    L += ["![force against deflection](fig11_force_deflection.png)", "", "![fields](fig13_fields.png)", ""]
    return L


@_section
def _section_variants(c: _Context) -> list[str]:
    """4. The designed gain and the other force law."""
    rep, ours = c.rep, c.ours
    L: list[str] = []
    extra = rep.options.get("designed_gain_results") or {}
    if extra:
        L += ["### The same strategies with our designed gain", "",
              f"K = {[round(float(k), 1) for k in rep.design.K.ravel()]} (certified gamma {rep.design.gamma:.4f}).", "",
              "| road | strategy | body acceleration | suspension deflection | tire deflection |", "|---|---|---|---|---|"]
        for road, dd in extra.items():
            for s, r in dd.items():
                L.append(f"| {road} | {s} | " + " | ".join(_fmt(r.rms[m]) for m in METRICS) + " |")
        L.append("")
    alt = rep.options["alt_force_results"]
    L += ["### Force law of the hinf strategy (docs S3)", "",
          f"Default `{rep.options['force_mode']}`; with `{rep.options['alt_force_mode']}` instead:", "",
          "| road | body acceleration | suspension deflection | tire deflection |", "|---|---|---|---|"]
    for road in ("bump", "random"):
        L.append(f"| {road} | " + " | ".join(f"{_fmt(alt[road]['hinf'].rms[m])} ({alt[road]['hinf'].rms[m] / ours[road]['hinf'][m]:.2f}x)"
                                              for m in METRICS) + " |")
    L.append("")
    return L


@_section
def _section_claims(c: _Context) -> list[str]:
    """5. The paper's claims, checked."""
    ours, paper, cl_rows, spread = c.ours, c.paper, c.cl_rows, c.rep.spread
    L: list[str] = []
    L += ["## 5. The paper's claims, checked", "", "Sections 2-5 of the paper in one table (also `claims.csv`); for "
          "the orderings of Tables 1-2, the verdict on the paper's own tables and on the mean over road seeds too.", "",
          "| claim | section | holds in ours | evidence |", "|---|---|---|---|"]
    pc = {c[0]: c[1] for c in conclusions(paper)}
    mc = {}
    if spread:
        mean_tables = {"bump": ours["bump"], "random": {s: {m: spread[s][m][0] for m in METRICS} for s in spread}}
        mc = {c[0]: c[1] for c in conclusions(mean_tables)}
    for r in cl_rows:
        extra_txt = ""
        if r["claim"] in pc:
            extra_txt = f" (paper's tables: {'yes' if pc[r['claim']] else 'no'}" + (
                f"; seed mean: {'yes' if mc[r['claim']] else 'no'}" if r["claim"] in mc and r["claim"].startswith("Random")
                else "") + ")"
        L.append(f"| {r['claim']} | {r['section']} | {'yes' if r['holds'] else '**no**'}{extra_txt} | {r['evidence']} |")
    n_dev, n_expl = c.n_dev, c.n_expl
    L += ["", f"{sum(r['holds'] for r in cl_rows)} of {len(cl_rows)} claims hold in ours. {n_dev} published numbers "
          f"deviate by more than 25 %; {n_expl} of them are explained by a hypothesis tested in this run, the others are "
          "stated as unexplained (`deviations.csv`).", ""]
    return L


@_section
def _section_beyond(c: _Context) -> list[str]:
    """6. Beyond the paper: controllers (tuned), comfort, actuator lag, Monte Carlo ranking."""
    rep, d = c.rep, c.d
    L: list[str] = []
    beyond = rep.options.get("beyond")
    if beyond:
        from ..plotting.simulation import plot_lag_sweep

        L += ["## 6. Beyond the paper: controllers, ride comfort, a real field actuator", "",
              "Comfort is the ISO 2631-1 Wk-weighted RMS body acceleration a_w and the VDV; road holding is the RMS "
              "dynamic tire load relative to the static wheel load. The coil energy uses P = R i^2 with i = B / (0.25 "
              "T/A) and R = 4 ohm (illustrative, docs A1).", ""]
        L += _tuning_section(beyond["tuned"])
        for road in ("bump", "random"):
            L += [f"### {road}: every strategy", "",
                  "| strategy | body acc. RMS | a_w (Wk) | VDV | susp. defl. | tire defl. | dyn. tire load | coil energy [J] |",
                  "|---|---|---|---|---|---|---|---|"]
            for s in ALL_STRATEGIES:
                v = beyond["table"][road][s]
                L.append(f"| {s} | {_fmt(v['body_acceleration'])} | {_fmt(v['weighted_body_acceleration'])} | "
                         f"{_fmt(v['vdv'])} | {_fmt(v['suspension_deflection'])} | {_fmt(v['tire_deflection'])} | "
                         f"{_fmt(v['dynamic_tire_load'])} | {v['coil_energy_J']:.1f} |")
            L.append("")
        L += ["### A field actuator with lag (random road)", "",
              "Change of each metric against the instant field (tau_B = 0, the paper's), per strategy:", "",
              "| strategy | tau_B [ms] | " + " | ".join(BEYOND_METRICS) + " | coil energy [J] |",
              "|---|---|" + "---|" * (len(BEYOND_METRICS) + 1)]
        for s, lagd in beyond["lag"].items():
            base = lagd[0.0]
            for tau, v in lagd.items():
                L.append(f"| {s} | {1e3 * tau:g} | " + " | ".join(
                    f"{_fmt(v[m])} ({100 * (v[m] / base[m] - 1):+.1f} %)" for m in BEYOND_METRICS) +
                    f" | {v['coil_energy_J']:.1f} |")
        plot_lag_sweep(beyond["lag"], BEYOND_METRICS[:3], d / "fig_actuator_lag.png")
        passive_off = beyond["table"]["random"]["passive-off"]["body_acceleration"]
        keep = []
        for s, dd in beyond["lag"].items():
            gain0 = passive_off - dd[0.0]["body_acceleration"]
            gain20 = passive_off - dd[0.02]["body_acceleration"]
            if gain0 > 0:
                keep.append(f"{s} keeps {100 * gain20 / gain0:.0f} %")
        L += ["", "Share of the body-acceleration benefit over passive-off that survives tau_B = 20 ms: " +
              (", ".join(keep) if keep else "no strategy beats passive-off here") + ".", "",
              "![actuator lag](fig_actuator_lag.png)", ""]
        mc = beyond["mc"]
        if mc is not None:
            L += [f"### Monte Carlo ranking on the random road ({len(mc.per_realisation)} realisations, paired)", "",
                  "| rank | strategy | body acc. RMS mean [95 % CI] | a_w mean | tire load mean |", "|---|---|---|---|---|"]
            order = sorted(mc.summary, key=lambda s: mc.summary[s]["body_acceleration"]["mean"])
            for i, s in enumerate(order, 1):
                b = mc.summary[s]["body_acceleration"]
                L.append(f"| {i} | {s} | {_fmt(b['mean'])} [{_fmt(b['ci95'][0])}, {_fmt(b['ci95'][1])}] | "
                         f"{_fmt(mc.summary[s]['weighted_body_acceleration']['mean'])} | "
                         f"{_fmt(mc.summary[s]['dynamic_tire_load']['mean'])} |")
            ns = [f"{a} vs {b}" for a, b in zip(order, order[1:])
                  if not (mc.paired.get(f"{a} - {b}") or mc.paired.get(f"{b} - {a}"))["body_acceleration"]["significant"]]
            L += ["", "Neighbours in this ranking whose paired difference is not significant: " +
                  (", ".join(ns) if ns else "none") + ".", ""]
    return L


@_section
def _section_front(c: _Context) -> list[str]:
    """6. The Pareto front of the paper's car."""
    front = (c.rep.options.get("beyond") or {}).get("front")
    return [] if front is None else _front_section(front, c.d)


@_section
def _section_vehicles(c: _Context) -> list[str]:
    """6b. The half and the full car."""
    vehicles = (c.rep.options.get("beyond") or {}).get("vehicles")
    return _vehicle_section(vehicles, c.rep.K_used, c.d) if vehicles else []


@_section
def _section_interpretations(c: _Context) -> list[str]:
    """7. The interpretations of the paper and their effect."""
    L: list[str] = []
    L += ["## 7. Interpretations of the paper and their effect", "",
          "Each decision is argued in docs/interpretations.md.", ""]
    for title, effect in _interpretation_entries():
        L.append(f"- **{title}** — {effect}")
    L.append("")
    return L


def _tuning_section(tuned: dict) -> list[str]:
    L = ["### Tuned constants", "",
         f"The constants of {', '.join(tuned)} are tuned here (`msrubber tune`): each minimises the mean "
         f"{TUNE_OBJECTIVE} over {TUNE_ROADS} random roads of the paper's kind subject to {TUNE_CONSTRAINT} on the "
         "same roads, and is checked on as many fresh roads. **The tables and the ranking below use these tuned "
         "constants**; the paper's five strategies keep the paper's settings.", "",
         "| strategy | tuned constants | a_w default | a_w tuned | fresh roads: default | fresh roads: tuned | "
         "evaluations |", "|---|---|---|---|---|---|---|"]
    for s, t in tuned.items():
        pars = ", ".join(f"{k} = {v:.4g}" for k, v in t.parameters.items())
        v = t.validation or {}
        L.append(f"| {s} | {pars} | {_fmt(t.baseline['objective']['mean'])} | {_fmt(t.objective['mean'])} | "
                 f"{_fmt(v.get('baseline', {}).get('mean'))} | {_fmt(v.get('objective', {}).get('mean'))} | "
                 f"{t.evaluations} |")
    return L + [""]


def _front_section(front, d) -> list[str]:
    from ..plotting.experiments import plot_fronts

    plot_fronts(front.fronts, front.objectives, d / "fig_front.png",
                title="Pareto fronts, the paper's car on the paper's random road")
    front.write(d / "front")
    f = front.findings()
    L = ["### Pareto front: what MS rubber can buy", "",
         f"Each strategy's front of {' and '.join(front.objectives)} (means over "
         f"{front.setup.realizations} random roads of the paper's kind, the same for every point) over its "
         f"constants, by NSGA-II ({FRONT_SEARCH['population']} x {FRONT_SEARCH['generations']} per strategy; "
         "`msrubber explore`, tables in `front/`). Hypervolume on objectives divided by the largest value on any "
         "front:", "", "| strategy | points | hypervolume | share of the active gain |", "|---|---|---|---|"]
    for s, pts in front.fronts.items():
        a = f["strategies"].get(s, {}).get("share_of_active_gain_percent")
        L.append(f"| {s} | {len(pts)} | {front.hypervolume[s]:.4g} | {'-' if a is None else f'{a:.0f} %'} |")
    semi = {s: v for s, v in f["strategies"].items() if "share_of_active_gain_percent" in v}
    if semi:
        best = max(semi, key=lambda s: semi[s]["hypervolume"])
        v = semi[best]
        L += ["", f"The best semi-active front ({best}) lies {v['gain_over_passive_percent']:+.1f} % in hypervolume "
              f"beyond the passive mount at its best field, and reaches {v['share_of_active_gain_percent']:.0f} % of "
              "the ideal active suspension's gain (a small search: a coarse front, not a converged one)."]
    return L + ["", "![front](fig_front.png)", ""]


def _vehicle_section(vehicles: dict, K, d) -> list[str]:
    """Section 6b of the report, vehicles.csv, and the full car's bump figure."""
    from ..plotting.simulation import plot_vehicle_responses

    L = ["## 6b. Beyond the paper: a half car and a full car with MS rubber at every corner", "",
         f"The built-in vehicles ({builtin_vehicle('full').source}); the half car is one side of the full car. "
         f"hinf and active use K = {[round(float(k), 1) for k in K]} at every corner (decentralised, on that corner's "
         "tire deflection and body velocity), lqr the vehicle's own LQR gain, the skyhook laws the body velocity at "
         "each corner. The bump spans the full width (no roll); on the random road the rear axle meets the front "
         "profile wheelbase / speed later and the full car's right track is coherent with the left (Dodds & Robson "
         "1973). Deflections and tire loads are the RMS over the corners; VTV is the ISO 2631-1 point vibration "
         "total value (heave at the centre of mass, pitch and roll with We and the axis factors).", ""]
    rows = []
    for name, roads in vehicles.items():
        for rname, res in roads.items():
            has_roll = any("roll_acceleration" in r.measure() for r in res.values())
            cols = [m for m in VEHICLE_METRICS if has_roll or m != "roll_acceleration"]
            L += [f"### {name} car, {rname}", "", "| strategy | " + " | ".join(VEHICLE_LABELS[c] for c in cols) + " |",
                  "|---|" + "---|" * len(cols)]
            for s, r in res.items():
                mt = r.measure()
                L.append(f"| {s} | " + " | ".join(f"{mt[m]:.1f}" if m == "coil_energy_J" else _fmt(mt[m])
                                                   for m in cols) + " |")
                rows += [{"vehicle": name, "road": rname, "strategy": s, "metric": m, "value": mt[m]}
                         for m in VEHICLE_METRICS if m in mt]
            L.append("")
    _write_csv(d / "vehicles.csv", ("vehicle", "road", "strategy", "metric", "value"), rows)
    full_bump = vehicles["full"]["bump"]
    plot_vehicle_responses({s: full_bump[s] for s in ("passive-off", "passive-on", "skyhook", "hinf")},
                           d / "fig_full_car_bump.png", title="full car, bump (full width)")
    L += ["![full car on the bump](fig_full_car_bump.png)", ""]
    return L


def _write_csv(path, columns, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if r.get(c) is None else (repr(float(r[c])) if isinstance(r.get(c), (float, np.floating)) else r[c])
                    for c in columns])
    atomic_write_text(path, buf.getvalue())


def _staging_text(fit, staging) -> str:
    """Why the paper's staging fails on these data, in numbers from this run."""
    truth = {**ref.ROUND2, "tau_fmax0": ref.ROUND1["tau_fmax0"], "gamma_half0": ref.ROUND1["gamma_half0"], **ref.ROUND3}
    r1 = fit.rounds["round1"].free
    paper3 = staging["paper_staging"].rounds["round3"].free
    ours3 = fit.rounds["round3"].free
    low3 = staging["low_noise"].rounds["round3"].free
    rel = lambda v, k: 100 * (v[k] / truth[k] - 1)  # noqa: E731
    far = [k for k in ("B_s", "delta1", "delta2", "delta3") if abs(rel(ours3, k)) > 10]
    corr_note = ""
    r3 = fit.rounds["round3"]
    names = list(r3.free)
    if r3.correlation is not None and "tau_fmax0" in names and "delta1" in names:
        c = float(r3.correlation[names.index("tau_fmax0"), names.index("delta1")])
        lim = lambda v: (1 + v["delta1"] * np.tanh(0.83 / v["B_s"]) ** 2) * v["tau_fmax0"]  # noqa: E731
        corr_note = (f" In round 3, tau_fmax0 and delta1 are correlated ({c:+.2f}): the data fix the friction limit at "
                     f"0.83 T, (1 + delta1 tanh^2) tau_fmax0 = {lim(ours3):.0f} Pa against {lim(truth):.0f} Pa, better "
                     "than either factor.")
    return (f"**Why the paper's staging fails here.** Round 1's fractional element cannot represent data made by three "
            f"Maxwell elements, and it turns the friction into a linear spring (tau_fmax0 = {_fmt(r1['tau_fmax0'])} Pa, "
            f"gamma_half0 = {_fmt(r1['gamma_half0'])}, against {_fmt(truth['tau_fmax0'])} Pa and "
            f"{_fmt(truth['gamma_half0'])}). The paper's round 2 keeps that friction, and round 3 can then fit the field "
            f"only with B_s = {_fmt(paper3['B_s'])}, delta1 = {_fmt(paper3['delta1'])}, delta2 = {_fmt(paper3['delta2'])} "
            f"(truth {_fmt(truth['B_s'])}, {_fmt(truth['delta1'])}, {_fmt(truth['delta2'])}). With round 2 refitting the "
            f"friction and round 3 fitting it with the field parameters (our default staging), round 3 gives "
            + ", ".join(f"{k} {rel(ours3, k):+.0f} %" for k in ("B_s", "delta1", "delta2", "delta3")) +
            (f"; {', '.join(far)} stay{'s' if len(far) == 1 else ''} outside 10 % at 2 % noise." if far else
             ": all within 10 %.") + corr_note +
            " At 0.5 % noise the same staging gives " + ", ".join(f"{k} {rel(low3, k):+.0f} %" for k in
                                                                  ("B_s", "delta1", "delta2", "delta3")) +
            ": what the staged rounds need is less noise (or repeated measurements), not another staging.")
