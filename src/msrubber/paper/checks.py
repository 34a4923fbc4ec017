"""Evidence for the reproduction report: every deviation tested against named hypotheses, every
qualitative claim of the paper checked, the staged identification compared round by round.

Everything here is computed in the same run as the report (nothing is quoted from an earlier run):

* :func:`staging_evidence` fits the shipped data with the paper's staging and at a lower noise;
* :func:`hypothesis_runs` runs the simulations that the hypotheses need (other record lengths of the
  bump, the printed Eq. (6), Eq. (39)'s start, the paper's bisection);
* :func:`deviation_rows` gives one row per published number of Tables 1-2 and of the H-infinity design,
  with, for each deviation over 25 %, every hypothesis tested and its measured result;
* :func:`claim_rows` checks each qualitative claim of the paper on our results.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..control import LTIPlant, closed_loop_frequency_response
from ..control.strategies import PAPER_STRATEGIES
from ..identification import (
    IdentifiabilityWarning,
    fit_msrubber_least_squares,
    read_modulus_csv,
    shipped_data_path,
    synthesize_modulus_data,
)
from ..materials import MSRubber
from ..parameter_sets import get_parameter_set
from ..scenario import ControlSetup, build_simulation, paper_bump, paper_random_road
from ..simulation import METRICS, IntegratorOptions
from ..vehicle import hinf_plant_matrices
from . import reference as ref

__all__ = ["TOL", "BUMP_LENGTHS", "staging_evidence", "hypothesis_runs", "deviation_rows", "claim_rows", "conclusions",
           "parameter_rows"]

TOL = 0.25  # deviations above 25 % are explained in the report
#: record lengths of the bump tried by the record-length hypothesis [s] (the paper does not state its own)
BUMP_LENGTHS = (1.0, 2.0, 5.0, 10.0)
#: the noise that the low-noise staging check uses [-]
LOW_NOISE = 0.005


def _quiet_fit(data, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        return fit_msrubber_least_squares(data, **kw)


def staging_evidence(seed: int = 0) -> dict:
    """The paper's staging on the shipped data, and our staging on data with less noise."""
    shipped = read_modulus_csv(shipped_data_path())
    paper = _quiet_fit(shipped, seed=seed, joint=False, staging="paper")
    low, _ = synthesize_modulus_data(get_parameter_set("wang2021-round3"), noise=LOW_NOISE, seed=seed)
    low_fit = _quiet_fit(low, seed=seed, joint=False)
    return {"paper_staging": paper, "low_noise": low_fit}


def _truth() -> dict:
    """The parameters the shipped data were generated from (the paper's rounds 2 and 3)."""
    return {**ref.ROUND2, "tau_fmax0": ref.ROUND1["tau_fmax0"], "gamma_half0": ref.ROUND1["gamma_half0"], **ref.ROUND3}


def parameter_rows(fit, staging: dict) -> list[dict]:
    """``parameters.csv``: round, parameter, paper, ours, ratio, ci95_low, ci95_high."""
    rows = []
    truth = _truth()

    def add(round_name, values, ci, paper_values):
        for k, v in values.items():
            pv = paper_values.get(k)
            lo, hi = ci.get(k, (float("nan"), float("nan")))
            rows.append({"round": round_name, "parameter": k, "paper": pv, "ours": v,
                         "ratio": v / pv if pv not in (None, 0) else float("nan"), "ci95_low": lo, "ci95_high": hi})

    for name in ("round1", "round2", "round3"):
        r = fit.rounds[name]
        add(name, r.free, r.ci95, ref.ROUND1 if name == "round1" else truth)
    for name in ("round2", "round3"):
        r = staging["paper_staging"].rounds[name]
        add(f"{name}_paper_staging", r.free, r.ci95, truth)
    r = staging["low_noise"].rounds["round3"]
    add(f"round3_noise_{LOW_NOISE:g}", r.free, r.ci95, truth)
    if "joint" in fit.rounds:
        params = fit.parameters.to_dict()
        add("joint", {k: params[k] for k in fit.names}, fit.ci95, truth)
    return rows


def hypothesis_runs(results: dict, K, design_K, seed: int, force_mode: str, inverse_method: str) -> dict:
    """The simulations behind the hypotheses: ``{name: {road: {strategy: rms}}}``; ``results`` are the
    report's own runs (their RMS window is the last hypothesis)."""
    material = MSRubber(get_parameter_set("wang2021-round3"))
    exact_off = MSRubber(get_parameter_set("wang2021-round3"), maxwell_update="paper")
    roads = {"bump": paper_bump(), "random": paper_random_road(seed)}
    out: dict = {}

    def run(name, road_name, road, strategy, material=material, integrator=None, **kw):
        setup = ControlSetup(K=kw.get("K", K), force_mode=kw.get("force_mode", force_mode),
                             inverse_method=kw.get("inverse_method", inverse_method))
        res = build_simulation(strategy, road, material=material, setup=setup, integrator=integrator).run()
        out.setdefault(name, {}).setdefault(road_name, {})[strategy] = res.rms
        return res

    for L in BUMP_LENGTHS:
        road = paper_bump(duration=L)
        for s in PAPER_STRATEGIES:
            run(f"bump record {L:g} s", "bump", road, s)
    for rname, road in roads.items():
        for s in PAPER_STRATEGIES:
            run("Eq. (6) as printed (midpoint Maxwell gain)", rname, road, s, material=exact_off)
            run("Eq. (39) start acceleration", rname, road, s, integrator=IntegratorOptions(paper_start=True))
            if s == "hinf":
                run("the paper's bisection inverse", rname, road, s, inverse_method="bisection")
                run("the other force law (docs S3)", rname, road, s,
                    force_mode="u" if force_mode == "linear+u" else "linear+u")
            if s in ("hinf", "active"):
                run("our designed gain", rname, road, s, K=tuple(design_K))
        # the RMS window: without the first second (a start-up transient that a longer record would dilute)
        for s in PAPER_STRATEGIES:
            res = results[rname][s]
            keep = res.time_s >= 1.0
            series = {"body_acceleration": res.body_acceleration, "suspension_deflection": res.suspension_deflection[:, 0],
                      "tire_deflection": res.tire_deflection[:, 0]}
            out.setdefault("RMS over t >= 1 s", {}).setdefault(rname, {})[s] = {
                m: float(np.sqrt(np.mean(series[m][keep] ** 2))) for m in METRICS}
    return out


def _within(ratio: float) -> bool:
    return abs(ratio - 1.0) <= TOL


def deviation_rows(ours: dict, paper: dict, hyp: dict, spread: dict, design, paper_K_norm: float) -> list[dict]:
    """``deviations.csv``: every published number of Tables 1-2 and of the H-infinity design."""
    rows = []
    # one record length must explain every row of Table 1, or it explains none
    fits_all = {name for name, runs in hyp.items() if name.startswith("bump record") and all(
        _within(runs["bump"][s][m] / paper["bump"][s][m]) for s in PAPER_STRATEGIES for m in METRICS)}
    for road, table in (("bump", "Table 1"), ("random", "Table 2")):
        for s in PAPER_STRATEGIES:
            for m in METRICS:
                pv, ov = paper[road][s][m], ours[road][s][m]
                row = {"table": table, "road": road, "strategy": s, "metric": m, "paper": pv, "ours": ov,
                       "ratio": ov / pv, "explanation": "", "hypothesis": "", "hypothesis_result": ""}
                if not _within(ov / pv):
                    _explain_row(row, hyp, spread, fits_all)
                rows.append(row)
    rows += _hinf_rows(design, paper_K_norm)
    return rows


def _explain_row(row: dict, hyp: dict, spread: dict, fits_all: set) -> None:
    road, s, m, pv, ov = row["road"], row["strategy"], row["metric"], row["paper"], row["ours"]
    tested = []  # (hypothesis, result text, explains)
    for name, runs in hyp.items():
        if name.startswith("bump record") and road != "bump":
            continue
        v = runs.get(road, {}).get(s, {}).get(m)
        if v is None:
            continue
        r = v / pv
        if name.startswith("bump record") and _within(r) and name not in fits_all:
            tested.append((name, f"ratio {r:.2f}, but at this length other rows of Table 1 leave the 25 % band", False))
            continue
        tested.append((name, f"ratio {r:.2f}", _within(r)))
    if road == "random" and spread:
        mean, std, lo, hi = spread[s][m]
        inside = lo <= pv <= hi
        tested.append(("another road seed", f"over our seeds {lo:.3g}-{hi:.3g}; the paper's value is "
                       f"{'inside' if inside else 'outside'}", inside))
    for factor in (10.0, 0.1):
        r = ov / (pv * factor)
        if _within(r):
            tested.append((f"a slip of a factor {factor:g} in the paper's value", f"ratio {r:.2f}", True))
    if not any(t[0].startswith("a slip") for t in tested):
        tested.append(("a slip of a factor 10 in the paper's value", f"ratios {ov / (10 * pv):.2f} and {ov / (0.1 * pv):.2f}",
                       False))
    explains = [t for t in tested if t[2]]
    row["hypothesis"] = "; ".join(t[0] for t in tested)
    row["hypothesis_result"] = "; ".join(f"{t[0]}: {t[1]} ({'explains' if t[2] else 'refuted'})" for t in tested)
    if explains:
        row["explanation"] = "explained by " + "; ".join(f"{t[0]} ({t[1]})" for t in explains)
    else:
        row["explanation"] = ("not explained by any tested hypothesis (" + ", ".join(t[0] for t in tested) +
                              "); the deviation stands")


def _hinf_rows(design, paper_K_norm: float) -> list[dict]:
    K = design.K.ravel()
    lmi = design.lmi_K.ravel()
    pK = ref.HINF["K"]
    rows = [{"table": "Sec. 3.2", "road": "", "strategy": "hinf design", "metric": "gamma", "paper": ref.HINF["gamma"],
             "ours": design.gamma, "ratio": design.gamma / ref.HINF["gamma"], "explanation": "", "hypothesis": "",
             "hypothesis_result": ""}]
    for i, unit in ((0, "K1 [N/m]"), (1, "K2 [N s/m]")):
        row = {"table": "Sec. 3.2", "road": "", "strategy": "hinf design", "metric": unit, "paper": pK[i], "ours": K[i],
               "ratio": K[i] / pK[i], "explanation": "", "hypothesis": "", "hypothesis_result": ""}
        if not _within(K[i] / pK[i]):
            r_lmi = lmi[i] / pK[i]
            same_gamma = abs(paper_K_norm / design.gamma - 1) < 0.01
            tested = [("several near-optimal gains: the published K has nearly our norm",
                       f"exact norm {paper_K_norm:.4f} against our {design.gamma:.4f}", same_gamma),
                      ("the paper's method (our LMI coordinate descent alone) reaches the published gain",
                       f"our LMI gain has ratio {r_lmi:.3f}", _within(r_lmi))]
            row["hypothesis"] = "; ".join(t[0] for t in tested)
            row["hypothesis_result"] = "; ".join(f"{t[0]}: {t[1]} ({'explains' if t[2] else 'refuted'})" for t in tested)
            ok = [t for t in tested if t[2]]
            row["explanation"] = ("explained by " + "; ".join(f"{t[0]} ({t[1]})" for t in ok) + "; the H-infinity "
                                  "problem in K is non-convex with more than one basin of nearly the same norm (docs H4)"
                                  if ok else "not explained by the tested hypotheses")
        rows.append(row)
    return rows


def _order_ok(vals, order):
    return all(vals[a] < vals[b] for a, b in zip(order, order[1:]))


def conclusions(tables: dict) -> list[tuple[str, bool, str]]:
    """Section 4's qualitative claims, checked on ``tables[road][strategy][metric]``."""
    b, r = tables["bump"], tables["random"]
    acc_b = {s: b[s]["body_acceleration"] for s in b}
    out = []
    order = ("active", "hinf", "skyhook", "passive-off", "passive-on")
    out.append(("Bump: body acceleration active < hinf < skyhook < passive-off < passive-on", _order_ok(acc_b, order),
                " < ".join(f"{s} {acc_b[s]:.3g}" for s in sorted(acc_b, key=acc_b.get))))
    sd = {s: b[s]["suspension_deflection"] for s in b}
    ok = all(sd[s] < min(sd["passive-on"], sd["passive-off"]) for s in ("hinf", "skyhook", "active"))
    out.append(("Bump: hinf, skyhook and active reduce suspension deflection below both passive cases", ok,
                ", ".join(f"{s} {sd[s]:.3g}" for s in sd)))
    acc_r = {s: r[s]["body_acceleration"] for s in r}
    out.append(("Random: hinf has lower body acceleration than both passive cases",
                acc_r["hinf"] < min(acc_r["passive-on"], acc_r["passive-off"]),
                ", ".join(f"{s} {acc_r[s]:.3g}" for s in acc_r)))
    sdr = {s: r[s]["suspension_deflection"] for s in r}
    tdr = {s: r[s]["tire_deflection"] for s in r}
    ok = (max(acc_r, key=acc_r.get) == "passive-on" and min(sdr, key=sdr.get) == "passive-on"
          and min(tdr, key=tdr.get) == "passive-on")
    out.append(("Random: passive-on has the largest body acceleration but the smallest suspension and tire deflections",
                ok, f"largest acc: {max(acc_r, key=acc_r.get)}; smallest susp.: {min(sdr, key=sdr.get)}; smallest tire: "
                f"{min(tdr, key=tdr.get)}"))
    out.append(("Random: hinf beats skyhook on body acceleration (text; Table 2 says the opposite)",
                acc_r["hinf"] < acc_r["skyhook"], f"hinf {acc_r['hinf']:.3g}, skyhook {acc_r['skyhook']:.3g}"))
    return out


def claim_rows(rep, hyp: dict) -> list[dict]:
    """``claims.csv``: claim, section, holds, evidence (one row per qualitative claim of the paper)."""
    ours = {road: {s: r.rms for s, r in d.items()} for road, d in rep.results.items()}
    rows = [{"claim": c, "section": "4.2" if c.startswith("Bump") else "4.3", "holds": ok, "evidence": ev}
            for c, ok, ev in conclusions(ours)]

    def add(claim, section, holds, evidence):
        rows.append({"claim": claim, "section": section, "holds": bool(holds), "evidence": evidence})

    # Figure 8: all peaks reduced with the published gain
    plant = LTIPlant(**hinf_plant_matrices(alpha=ref.HINF["alpha"], beta=ref.HINF["beta"]))
    f = np.geomspace(0.1, 100.0, 2000)
    K = np.array([ref.HINF["K"]])
    ol = np.abs(closed_loop_frequency_response(plant, np.zeros_like(K), f))[:, 0]
    cl = np.abs(closed_loop_frequency_response(plant, K, f))[:, 0]
    names = ("body acceleration", "suspension deflection", "tire deflection")
    unweight = (1.0, 1.0 / ref.HINF["alpha"], 1.0 / ref.HINF["beta"])
    reduced = [cl[i].max() < ol[i].max() for i in range(3)]
    add("Fig. 8: with the published K the peak gains of body acceleration, suspension and tire deflection are all "
        "reduced", "3.2", all(reduced), "; ".join(f"{n}: open {ol[i].max() * unweight[i]:.4g}, closed "
                                                 f"{cl[i].max() * unweight[i]:.4g}" for i, n in enumerate(names)))
    # the loss factor is relatively constant over the field
    model = MSRubber(get_parameter_set("wang2021-round3"))
    spans = []
    for g0 in (0.01, 0.05):
        res = model.dynamic_modulus(g0, np.array([0.0, 0.83]), np.array([1.0, 80.0])[:, None])
        eta = np.asarray(res.loss_factor)
        spans.append((g0, eta[:, 0], eta[:, 1]))
    ratio = max(float(np.max(e0 / e1)) for _, e0, e1 in spans)
    add("Sec. 2.2: the loss factor stays relatively constant with the field (tanh^2 in the elastic part too)", "2.2",
        ratio <= 1.25, "; ".join(f"strain {g0:g}: {e0.min():.3f}-{e0.max():.3f} at 0 T, {e1.min():.3f}-{e1.max():.3f} at "
                                 f"0.83 T (1-80 Hz)" for g0, e0, e1 in spans) + f"; largest fall {ratio:.2f}x")
    # Eq. (30): the modulus at 5 % strain and 1 Hz
    G = float(model.dynamic_modulus(0.05, 0.0, 1.0).magnitude)
    ks = 2 * 0.10**2 * G / (5 * 0.04) + 2100
    add("Eq. (30): the shear modulus at 5 % strain and 1 Hz is 8e4 Pa, so k_s = 10100 N/m", "4.1",
        abs(G / 8e4 - 1) <= 0.02, f"|G*| = {G / 1e3:.1f} kPa (ratio {G / 8e4:.3f}), giving k_s = {ks:.0f} N/m")
    # skyhook flutter against hinf: high-frequency content of the body acceleration
    def hf_share(res):
        a = res.body_acceleration
        spec = np.abs(np.fft.rfft(a - a.mean())) ** 2
        fr = np.fft.rfftfreq(a.size, res.time_s[1] - res.time_s[0])
        return float(spec[fr > 10.0].sum() / spec.sum())

    sky, hinf = rep.results["random"]["skyhook"], rep.results["random"]["hinf"]
    add("Sec. 4.3: the skyhook on-off body acceleration flutters, the H-infinity one does not", "4.3",
        hf_share(sky) > 1.5 * hf_share(hinf),
        f"share of body-acceleration power above 10 Hz: skyhook {100 * hf_share(sky):.1f} %, hinf {100 * hf_share(hinf):.1f} %")
    # H-infinity adjusts the field continuously
    B = hinf.field_T[1:, 0]
    at_bounds = float(np.mean((B <= 1e-9) | (B >= 0.83 - 1e-9)))
    add("Sec. 4.3: the H-infinity strategy adjusts the field continuously (unlike on-off skyhook)", "4.3", at_bounds < 0.5,
        f"random road: {100 * np.mean(B <= 1e-9):.0f} % of steps at 0 T, {100 * np.mean(B >= 0.83 - 1e-9):.0f} % at 0.83 T, "
        f"{100 * (1 - at_bounds):.0f} % in between")
    # Section 4.2: better control than passive for hinf, skyhook, active (bump)
    b = ours["bump"]
    ok = all(b[s]["body_acceleration"] < min(b["passive-on"]["body_acceleration"], b["passive-off"]["body_acceleration"])
             for s in ("hinf", "skyhook", "active"))
    add("Sec. 4.2: on the bump, hinf, skyhook and active control the body acceleration better than both passive cases",
        "4.2", ok, ", ".join(f"{s} {b[s]['body_acceleration']:.3g}" for s in PAPER_STRATEGIES))
    # Figure 11: the MS rubber cannot supply the whole active force
    res = rep.results["bump"]["hinf"]
    des, app = res.desired_force[1:, 0], res.device_force[1:, 0]
    close = float(np.mean(np.abs(app - des) <= 0.1 * np.maximum(np.abs(des), 1.0)))
    add("Fig. 11: the MS rubber supplies the desired force only in part (positive shear modulus, limited MR effect)",
        "4.2", close < 0.9, f"hinf on the bump: the applied force is within 10 % of the desired one at {100 * close:.0f} % of "
        "the steps")
    # Section 5: hinf better than passive and skyhook on both roads
    ok = all(ours[r]["hinf"]["body_acceleration"] < min(ours[r][s]["body_acceleration"]
                                                         for s in ("passive-on", "passive-off", "skyhook"))
             for r in ("bump", "random"))
    add("Sec. 5: the H-infinity semi-active suspension reduces vibration more than the passive and skyhook cases", "5",
        ok, "; ".join(f"{r}: hinf {ours[r]['hinf']['body_acceleration']:.3g}, best other "
                      f"{min(ours[r][s]['body_acceleration'] for s in ('passive-on', 'passive-off', 'skyhook')):.3g}"
                      for r in ("bump", "random")))
    # Section 5: the inverse model tracks the desired force with high accuracy
    cl_run = rep.inverse.runs["closed_loop"]["robust"]
    add("Sec. 5: the inverse model tracks the target stress with high accuracy", "5",
        cl_run["stress_relative_rms_error"] < 1e-3,
        f"closed loop, robust method: relative RMS stress error {cl_run['stress_relative_rms_error']:.1e} where the "
        f"target is reachable ({100 * cl_run['fraction_saturated']:.0f} % of steps saturated)")
    # Section 5: the MR effect weakens as the deflection grows (0.2 lies beyond the fitted grid, on purpose)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mr = [float(model.dynamic_modulus(g0, 0.83, 10.0).magnitude / model.dynamic_modulus(g0, 0.0, 10.0).magnitude)
              for g0 in (0.01, 0.05, 0.2)]
    add("Sec. 5: as the deflection grows the MR effect weakens", "5", mr[0] > mr[1] > mr[2],
        "|G*(0.83 T)| / |G*(0 T)| at 10 Hz: " + ", ".join(f"{r:.2f} at strain {g:g}" for r, g in zip(mr, (0.01, 0.05, 0.2))))
    # Section 5: the model depicts the dependences with accuracy
    err = rep.fit.relative_error_percent.get("joint", rep.fit.relative_error_percent["round3"])
    add("Sec. 5: the model depicts the field-, frequency- and amplitude-dependent modulus with accuracy", "5",
        err < ref.RELATIVE_ERROR_PERCENT["round3"], f"relative error of our fit {err:.2f} % on the shipped synthetic "
        f"data (2 % noise), the paper's {ref.RELATIVE_ERROR_PERCENT['round3']} % on its measurements")
    return rows
