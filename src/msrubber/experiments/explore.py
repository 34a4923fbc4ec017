"""Pareto fronts of the strategies over their constants (and the device's design variables): NSGA-II (pymoo)
on the Monte Carlo metrics of :mod:`msrubber.experiments.tuning`, every candidate on the same roads."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import atomic_write_text, ensure_dir
from ..exceptions import InputError
from ..limits import check_job, check_record
from .tuning import EvaluationSetup, _check_variables, _metric, _stat, effective_values, evaluate

__all__ = ["explore", "ExploreResult", "non_dominated"]

def non_dominated(F: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``F`` (to be minimised) that no other row dominates (duplicates keep one)."""
    F = np.asarray(F, dtype=float)
    keep = []
    for i in range(F.shape[0]):
        dominated = np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
        duplicate = any(np.array_equal(F[i], F[j]) for j in keep)
        if not dominated and not duplicate:
            keep.append(i)
    return np.array(keep, dtype=int)


@dataclass
class ExploreResult:
    """Pareto fronts per strategy; see :meth:`to_dict` and :meth:`write`."""

    objectives: tuple
    design: tuple
    fronts: dict
    hypervolume: dict
    reference: dict
    setup: EvaluationSetup
    evaluations: dict
    variables: dict
    compute_time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"objectives": list(self.objectives), "design": list(self.design),
                "strategies": {s: {"front": pts, "hypervolume": self.hypervolume[s], "evaluations": self.evaluations[s],
                                   "variables": [v.to_dict() for v in self.variables[s]]}
                               for s, pts in self.fronts.items()},
                "reference_point": self.reference, "realizations": int(self.setup.realizations),
                "seed": self.setup.seed, "compute_time_s": self.compute_time_s, "findings": self.findings()}

    def findings(self) -> dict:
        """How far the semi-active fronts move beyond the best passive mount, and how much of the ideal active
        suspension's gain they reach, in hypervolume (normalised objectives, common reference point)."""
        hv = self.hypervolume
        passive = max([hv[s] for s in ("passive-on", "passive-off") if s in hv], default=None)
        active = hv.get("active")
        out = {"passive_hypervolume": passive, "active_hypervolume": active, "strategies": {}}
        for s, v in hv.items():
            if s in ("passive-on", "passive-off", "active"):
                continue
            d = {"hypervolume": v}
            if passive is not None and passive > 0:
                d["gain_over_passive_percent"] = 100 * (v / passive - 1)
            if passive is not None and active is not None and active > passive:
                d["share_of_active_gain_percent"] = 100 * (v - passive) / (active - passive)
            out["strategies"][s] = d
        first = self.objectives[0]
        best = {s: min(p[first]["mean"] for p in pts) for s, pts in self.fronts.items()}
        out["best_" + first] = best
        return out

    def write(self, out_dir) -> None:
        """front.csv, front.png, explore.json and report.md."""
        d = ensure_dir(out_dir)
        names = sorted({v.name for vs in self.variables.values() for v in vs})
        cols = ["strategy", *names] + [c for o in self.objectives for c in (o, f"{o}_ci95")]
        lines = [",".join(cols)]
        for s, pts in self.fronts.items():
            for p in pts:
                row = [s] + [repr(p["parameters"][n]) if n in p["parameters"] else "" for n in names]
                for o in self.objectives:
                    ci = p[o]["ci95"]
                    row += [repr(p[o]["mean"]), "" if ci is None else repr((ci[1] - ci[0]) / 2)]
                lines.append(",".join(row))
        atomic_write_text(d / "front.csv", "\n".join(lines) + "\n")
        atomic_write_text(d / "explore.json", json.dumps(self.to_dict(), indent=2) + "\n")
        from ..plotting.experiments import plot_fronts

        plot_fronts(self.fronts, self.objectives, d / "front.png")
        atomic_write_text(d / "report.md", self.report_markdown())

    def summary(self) -> str:
        """One line per strategy: points, hypervolume, share of the active gain."""
        f = self.findings()
        lines = []
        for s, pts in self.fronts.items():
            a = f["strategies"].get(s, {}).get("share_of_active_gain_percent")
            lines.append(f"{s:20s} {len(pts):3d} points, hypervolume {self.hypervolume[s]:.4g}"
                         + ("" if a is None else f", {a:.0f} % of the active gain"))
        return "\n".join(lines)

    def report_markdown(self) -> str:
        f = self.findings()
        o = self.objectives
        L = ["# Pareto fronts", "",
             f"Objectives (mean over {self.setup.realizations} random roads, Gq(n0) = {self.setup.gq:g} m³, "
             f"{self.setup.speed_kmh:g} km/h, {self.setup.duration:g} s; the same roads for every point): "
             + ", ".join(o) + ". " + (f"Device design variables: {', '.join(self.design)}." if self.design else
                                      "The device is the paper's."), "",
             "| strategy | points | hypervolume | gain over the best passive | share of the active gain | "
             f"best {o[0]} |", "|---|---|---|---|---|---|"]
        for s, pts in self.fronts.items():
            st = f["strategies"].get(s, {})
            g = st.get("gain_over_passive_percent")
            a = st.get("share_of_active_gain_percent")
            L.append(f"| {s} | {len(pts)} | {self.hypervolume[s]:.4g} | {'-' if g is None else f'{g:+.1f} %'} | "
                     f"{'-' if a is None else f'{a:.0f} %'} | {f['best_' + o[0]][s]:.4g} |")
        L += ["", "Hypervolume of each strategy's front in objectives divided by the largest value on any front "
              f"(reference point {self.reference['point']}); a larger one is a better front.", ""]
        semi = {s: v for s, v in f["strategies"].items() if "share_of_active_gain_percent" in v}
        if semi:
            best = max(semi, key=lambda s: semi[s]["hypervolume"])
            v = semi[best]
            L.append(f"**Answer.** The best semi-active MS-rubber front ({best}) moves the front "
                     f"{v['gain_over_passive_percent']:+.1f} % in hypervolume beyond the best passive mount, and "
                     f"reaches {v['share_of_active_gain_percent']:.0f} % of the ideal active suspension's gain.")
        else:
            L.append("**Answer.** Add a passive strategy and `active` to the strategies to compare the semi-active "
                     "fronts with the passive envelope and the ideal active suspension.")
        L += ["", "![front](front.png)", ""]
        return "\n".join(L) + "\n"


def explore(strategies=("passive-on", "skyhook-continuous", "hinf", "active"),
            objectives=("weighted_body_acceleration", "dynamic_tire_load"), design=(), *,
            setup: EvaluationSetup | None = None, population: int = 20, generations: int = 10,
            workers: int | None = 1, scheduler: str | None = None, out_dir=None, progress: bool = False) -> ExploreResult:
    """Each strategy's Pareto front over its constants (and the device ``design`` variables), by NSGA-II.

    Every point is evaluated on the same roads. A strategy without variables (passive-off without design
    variables) is one point. The front is the non-dominated set of every evaluated point of the strategy.
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2  # heavy and optional: only here
    from pymoo.core.problem import Problem
    from pymoo.indicators.hv import HV
    from pymoo.optimize import minimize

    t0 = time.perf_counter()
    setup = setup or EvaluationSetup()
    objs = tuple(dict.fromkeys(_metric(o) for o in objectives))
    if len(objs) < 2:
        raise InputError(f"objectives = {','.join(objectives)}: a front needs at least two different metrics")
    if not strategies:
        raise InputError("no strategy given")
    for name, v in (("population", population), ("generations", generations)):
        if isinstance(v, bool) or int(v) != v or v < (4 if name == "population" else 1):
            raise InputError(f"{name} = {v!r} must be an integer >= {4 if name == 'population' else 1}")
    steps = check_record(setup.duration, setup.dt)
    check_job(int(population) * (int(generations) + 1) * len(strategies) * int(setup.realizations), steps,
              realizations=int(setup.realizations))
    parts = None if out_dir is None else Path(out_dir) / "evaluations"
    fronts, evals, variables = {}, {}, {}
    for s in strategies:
        vs = _check_variables(s, design, setup)
        variables[s] = vs
        archive: list = []
        failures: list = []

        def run(cands, s=s):
            res = evaluate(setup, s, cands, workers=workers, scheduler=scheduler, out_dir=parts, progress=progress,
                           desc=f"explore {s}")
            archive.extend((effective_values(c, setup.field_range_T), r) for c, r in zip(cands, res)
                           if "failed" not in r)
            failures.extend(r["failed"] for r in res if "failed" in r)
            # a failed candidate is dominated by every other (NSGA-II needs finite objectives)
            return np.array([[1e30] * len(objs) if "failed" in r else [float(np.mean(r[o])) for o in objs]
                             for r in res])

        if not vs:
            run([{}])
        else:
            class _Problem(Problem):
                def __init__(self):
                    super().__init__(n_var=len(vs), n_obj=len(objs), xl=np.array([v.lower() for v in vs]),
                                     xu=np.array([v.upper() for v in vs]))

                def _evaluate(self, X, out, *args, **kwargs):
                    out["F"] = run([{v.name: v.to_value(u) for v, u in zip(vs, x)} for x in X])

            minimize(_Problem(), NSGA2(pop_size=int(population)), ("n_gen", int(generations)), seed=setup.seed,
                     verbose=False)
        if not archive:
            raise InputError(f"every point of {s} failed; the first: {failures[0]}")
        F = np.array([[float(np.mean(r[o])) for o in objs] for _, r in archive])
        idx = non_dominated(F)
        fronts[s] = [{"parameters": dict(archive[i][0]), **{o: _stat(archive[i][1][o]) for o in objs}}
                     for i in sorted(idx, key=lambda i: tuple(F[i]))]
        evals[s] = len(archive)
    allF = np.array([[p[o]["mean"] for o in objs] for pts in fronts.values() for p in pts])
    scale = np.where(allF.max(axis=0) > 0, allF.max(axis=0), 1.0)
    ref_point = np.full(len(objs), 1.1)
    hv = HV(ref_point=ref_point)
    hvs = {s: float(hv(np.array([[p[o]["mean"] for o in objs] for p in pts]) / scale)) for s, pts in fronts.items()}
    reference = {"scale": dict(zip(objs, scale.tolist())), "point": ref_point.tolist()}
    return ExploreResult(objs, tuple(design), fronts, hvs, reference, setup, evals, variables,
                         time.perf_counter() - t0)
