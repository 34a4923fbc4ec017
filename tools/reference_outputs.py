"""Record, or compare against, the reference outputs that guard the one-engine redesign (issue #27, goal 5).

Before the quarter-car engine goes, the numbers that users read are recorded from the command line, the
way users get them: ``simulate --json`` for every strategy on the bump and the random road, on the
quarter car and on the full car; a Monte Carlo summary of the quarter and the half car; and, with
``--reproduce``, the tables of ``msrubber reproduce`` (Tables 1 and 2, the vehicles' table). After the
redesign they must be equal to 1e-12 relative (bit for bit where the arithmetic did not change).

This is a regression guard, not a test of correctness: each number was checked by the physics tests when
it was recorded. A change that is meant to change numbers re-records them and says why in its commit.

Usage::

    python tools/reference_outputs.py --record [--reproduce]    # writes tests/data/reference_outputs.json
    python tools/reference_outputs.py --compare [--reproduce]   # prints the differences, exit 1 if any
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile
from contextlib import redirect_stderr, redirect_stdout
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "reference_outputs.json"
STRATEGIES = ("passive-on", "passive-off", "skyhook", "hinf", "active", "skyhook-continuous", "groundhook", "hybrid",
              "lqr")
#: keys that are not results (times, paths)
VOLATILE = {"compute_time_s", "outputs", "report", "path"}
#: the runs: (name, arguments of msrubber)
RUNS = [(f"simulate/{v}/{road}/{s}", ["simulate", "--vehicle", v, "--road", road, "--strategy", s, "--duration",
                                     "2.0" if v == "full" else "5.0", "--json"])
        for v in ("quarter", "full") for road in ("bump", "random") for s in STRATEGIES]
RUNS += [(f"montecarlo/{v}", ["montecarlo", "--vehicle", v, "--realizations", "6", "--duration", "1.0", "--workers",
                              "1", "--seed", "3", "--json", "--quiet"]) for v in ("quarter", "half")]
REPRODUCE_TABLES = ("table1_bump_rms.csv", "table2_random_rms.csv", "vehicles.csv")


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def run_cli(args) -> dict:
    """``msrubber ARGS`` in this process; its JSON output without times and paths."""
    from msrubber.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            main(list(args))
        except SystemExit as exc:
            if exc.code not in (0, None):
                raise RuntimeError(f"msrubber {' '.join(args)}: {err.getvalue().strip()}") from None
    return _strip(json.loads(out.getvalue()))


def reproduce_tables() -> dict:
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run([sys.executable, "-m", "msrubber", "reproduce", "--out", d, "--spread-seeds", "2",
                            "--mc-realizations", "4", "--quiet"], capture_output=True, text=True,
                           env={k: v for k, v in os.environ.items() if k != "MSRUBBER_DEBUG"})
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        return {name: list(csv.DictReader((Path(d) / name).read_text().splitlines())) for name in REPRODUCE_TABLES}


def record(with_reproduce: bool) -> dict:
    data = {name: run_cli(args) for name, args in RUNS}
    if with_reproduce:
        data["reproduce"] = reproduce_tables()
    return data


def differences(ref, new, path="", rel=1e-12) -> list[str]:
    """Every place where ``new`` differs from ``ref`` by more than ``rel`` (numbers) or at all (the rest)."""
    out = []
    if isinstance(ref, dict) and isinstance(new, dict):
        for k in sorted(set(ref) | set(new)):
            if k not in new or k not in ref:
                out.append(f"{path}/{k}: {'missing' if k not in new else 'new'}")
            else:
                out += differences(ref[k], new[k], f"{path}/{k}", rel)
        return out
    if isinstance(ref, list) and isinstance(new, list):
        if len(ref) != len(new):
            return [f"{path}: {len(ref)} items, now {len(new)}"]
        for i, (a, b) in enumerate(zip(ref, new)):
            out += differences(a, b, f"{path}[{i}]", rel)
        return out
    if isinstance(ref, bool) or isinstance(new, bool) or ref is None or new is None:
        return [] if ref == new else [f"{path}: {ref!r} -> {new!r}"]
    try:  # numbers, also as the text of a CSV cell
        fa, fb = float(ref), float(new)
    except (TypeError, ValueError):
        return [] if ref == new else [f"{path}: {ref!r} -> {new!r}"]
    if fa == fb or (math.isnan(fa) and math.isnan(fb)):
        return []
    if abs(fb - fa) > rel * max(abs(fa), abs(fb)):
        return [f"{path}: {fa!r} -> {fb!r} (relative {abs(fb - fa) / max(abs(fa), abs(fb)):.3g})"]
    return []


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--record", action="store_true", help="write tests/data/reference_outputs.json")
    g.add_argument("--compare", action="store_true", help="compare with the recorded outputs")
    ap.add_argument("--reproduce", action="store_true", help="include the tables of msrubber reproduce (4 minutes)")
    args = ap.parse_args(argv)
    os.environ.pop("MSRUBBER_DEBUG", None)
    if args.record:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout
        data = {"provenance": f"recorded by tools/reference_outputs.py --record{' --reproduce' * args.reproduce} at "
                              f"commit {commit.strip()} on {date.today().isoformat()}, before the one-engine redesign "
                              "(issue #27, goal 5); times and paths left out",
                "outputs": record(args.reproduce)}
        OUT.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        print(f"wrote {OUT} ({len(data['outputs'])} runs)")
        return 0
    ref = json.loads(OUT.read_text())["outputs"]
    new = record(args.reproduce)
    if not args.reproduce:
        ref = {k: v for k, v in ref.items() if k != "reproduce"}
    diff = differences(ref, new)
    print("\n".join(diff) if diff else f"equal to 1e-12: {len(new)} runs")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
