"""Static-output-feedback H-infinity on COMPleib plants: value and time, against the paper's method alone.

Run: ``python benchmarks/bench_hinf.py [NAME ...] [--max-states N] [--seeds 0,1,2] [--workers N]``. Default: a
representative set (small, lightly damped, singular, and the 40-state DLR2). For every plant and seed
it runs the full design (LMI coordinate descent + nonsmooth stage) and, as the baseline in the same run,
the paper's method alone (the LMI coordinate descent, 100 iterations, no refinement; only up to 12
states, beyond which its SDPs take minutes each iteration), and prints gamma,
the time on one core, the number of exact-norm evaluations, the ratio of the two gammas, the full-order
lower bound where the plant is regular, and the published value where one is known:

* HE1 0.1539, AC2 0.1115, AC17 6.6124: Apkarian & Noll (2006), IEEE TAC 51(1):71-86, static controllers;
* HE4 22.84 (HIFOO) and 22.8 (hinfstruct), and AC4 0.93547 (a global search over its two gains), as
  quoted in the issue that set the targets.

Targets (the H-infinity issues): within 0.5 % of the published value, at most 10 s for plants with at
most 10 states and 60 s at 40 states, and with several seeds (``--seeds 0,1,2,3,4``) every seed within
0.5 % of the best over the seeds (or within 1e-6 absolute where the best is below 1e-4). Per plant it
prints the best and the worst value over the seeds, their spread, whether it is within that target, and
the median and largest time; at the end, the counts. A plant that is refused prints the reason (a PBH
proof, or the root-locus bound of a one-entry gain). The timings are medians over the seeds; the
machine is noisy, so read the ratios and the evaluation counts first.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings
from pathlib import Path

DATA = Path(__file__).parent / "data" / "compleib.json"
PUBLISHED = {"HE1": 0.1539, "AC2": 0.1115, "AC17": 6.6124, "HE4": 22.84, "AC4": 0.93547}
DEFAULT = ["AC4", "AC9", "AC15", "HE1", "HE4", "REA1", "HF2D11", "AC8", "DLR2"]


def main() -> None:
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the targets say
    from msrubber.control import LTIPlant, synthesize_sof_hinf
    from msrubber.control.hinf import LMI_AUTO_MAX_STATES

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="COMPleib names (default: a representative set)")
    ap.add_argument("--all", action="store_true", help="every plant in the data file (at most --max-states)")
    ap.add_argument("--max-states", type=int, default=50)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--no-baseline", action="store_true", help="skip the LMI-only baseline")
    ap.add_argument("--min-states", type=int, default=0)
    ap.add_argument("--max-iter", type=int, default=None,
                    help="LMI iterations of the full design (default: the design's own rule by plant size)")
    ap.add_argument("--jsonl", default=None, help="also append one JSON line per plant to this file")
    ap.add_argument("--workers", type=int, default=1,
                    help="processes of the nonsmooth stage (the answer is the same for any number)")
    args = ap.parse_args()
    plants = json.loads(DATA.read_text())["plants"]
    names = sorted(plants) if args.all else (args.names or DEFAULT)
    seeds = [int(s) for s in args.seeds.split(",")]
    warnings.simplefilter("ignore")
    print(f"{'plant':8s} {'nx':>3s} {'gamma':>12s} {'worst':>12s} {'spread%':>8s} {'seeds':>5s} {'time_s':>7s} "
          f"{'t_max':>6s} {'evals':>6s} {'LMI-only':>12s} {'ratio':>6s} {'t_LMI':>6s} {'full':>10s} {'published':>10s} "
          f"{'gap%':>6s}")
    counts = {"designed": 0, "robust": 0, "refused": 0, "slow": 0, "small": 0}
    for name in names:
        plant = LTIPlant.from_dict(plants[name], name=name)
        nx = plant.dims["nx"]
        if nx > args.max_states or nx < args.min_states:
            continue
        runs = []
        for seed in seeds:
            t = time.perf_counter()
            try:
                d = synthesize_sof_hinf(plant, seed=seed, max_iter=args.max_iter, workers=args.workers)
            except Exception as exc:  # noqa: BLE001 - report and go on to the next plant
                print(f"{name:8s} {nx:3d} refused: {type(exc).__name__}: {exc}", flush=True)
                counts["refused"] += 1
                break
            runs.append((d, time.perf_counter() - t))
        if not runs:
            continue
        gamma = min(d.gamma for d, _ in runs)
        worst = max(d.gamma for d, _ in runs)
        robust = worst <= gamma * 1.005 or (gamma < 1e-4 and worst - gamma <= 1e-6)
        spread = 100 * (worst / gamma - 1) if gamma > 0 else 0.0
        t_med = statistics.median(t for _, t in runs)
        t_max = max(t for _, t in runs)
        evals = statistics.median(d.evaluations for d, _ in runs)
        counts["designed"] += 1
        counts["robust"] += robust
        if nx <= 10:
            counts["small"] += 1
            counts["slow"] += t_med > 10.0
        base, t_base = float("nan"), float("nan")
        if not args.no_baseline and nx <= LMI_AUTO_MAX_STATES:  # beyond, 100 iterations take up to an hour
            t = time.perf_counter()
            try:
                base = synthesize_sof_hinf(plant, max_iter=100, refine=False, lower_bound=False).gamma
            except Exception:  # noqa: BLE001 - the baseline may fail where the full design does not
                pass
            t_base = time.perf_counter() - t
        pub = PUBLISHED.get(name)
        gap = "" if pub is None else f"{100 * (worst / pub - 1):+6.2f}"
        full = runs[0][0].full_order_gamma
        print(f"{name:8s} {nx:3d} {gamma:12.6g} {worst:12.6g} {spread:8.2f} {'ok' if robust else 'WIDE':>5s} {t_med:7.1f} "
              f"{t_max:6.1f} {evals:6.0f} {base:12.6g} {base / gamma if gamma > 0 else float('nan'):6.2f} {t_base:6.1f} "
              f"{'' if full is None else f'{full:.5g}':>10s} {'' if pub is None else f'{pub:.5g}':>10s} {gap:>6s}",
              flush=True)
        if args.jsonl:
            with open(args.jsonl, "a") as fh:
                fh.write(json.dumps({"name": name, "nx": nx, "gamma": gamma, "worst_gamma": worst,
                                     "gammas": [d.gamma for d, _ in runs], "seeds": seeds, "robust": robust,
                                     "time_s": t_med, "time_max_s": t_max, "times_s": [t for _, t in runs],
                                     "evaluations": evals, "lmi_only_gamma": base, "lmi_only_time_s": t_base,
                                     "full_order_gamma": full, "published": pub, "workers": args.workers}) + "\n")
    print(f"designed {counts['designed']}, refused {counts['refused']}; over seeds {','.join(map(str, seeds))}: "
          f"{counts['robust']} of {counts['designed']} within 0.5 % of their best (1e-6 absolute below 1e-4); "
          f"of {counts['small']} with at most 10 states, {counts['slow']} take more than 10 s (median)")


if __name__ == "__main__":
    main()
