"""Identification from rig records on the measured MR damper: the validation protocol, the time of a fit of
all 30 records, and the Bouc-Wen kernel compiled vs plain Python, in one run.

Run: ``python benchmarks/bench_fit_records.py [FOLDER] [--starts N]``; FOLDER holds the raw UTFSM files
(default: ``../shared/data/mr-damper-utfsm`` beside the checkout if it is there, else the decimated copies
in tests/data). Targets (issue #28): each model within 15 % relative RMS force error on the records it was
fitted on and within 25 % on the held-out excitations, at every current; a fit of all 30 records in at
most 2 minutes on 2 cores. Prints the figures whatever they are.

Protocol: fit on 5 mm / 3 Hz and 25 mm / 0.25 Hz at the five currents (10 records); predict 2 mm / 5 Hz,
10 mm / 1 Hz, 25 mm / 0.1 Hz and 25 mm / 0.5 Hz (20 records), in force units, default options.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import numpy as np

from _common import median_time, run_plain

ROOT = Path(__file__).resolve().parents[1]
FIT = ("5mm3Hz", "25mm0x25Hz")


def _folder(arg):
    if arg:
        return Path(arg)
    shared = ROOT.parent / "shared" / "data" / "mr-damper-utfsm"
    return shared if shared.is_dir() else ROOT / "tests" / "data" / "mr-damper-utfsm"


def _current(name: str) -> str:
    return name.split("Hz")[1].rsplit(".", 1)[0].replace("x", ".")


def protocol(folder: Path, starts: int):
    from msrubber.identification import IdentifiabilityWarning
    from msrubber.identification.records import import_utfsm
    from msrubber.identification.rig_fit import Frame, fit_records

    files = sorted(folder.glob("*.txt"))
    fitted = [import_utfsm(f) for f in files if f.name.startswith(FIT)]
    held = [import_utfsm(f) for f in files if not f.name.startswith(FIT)]
    out = {}
    for model in ("bouc-wen", "msrubber"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            res = fit_records(fitted, model, frame=Frame("force"), validate=held, starts=starts)
        out[model] = res
        for title, err, target in (("fitted", res.relative_rms_error, 0.15),
                                   ("held out", res.validation_relative_rms_error, 0.25)):
            by_current = {}
            for name, e in err["records"].items():
                by_current.setdefault(_current(name), []).append(e)
            worst = {c: max(v) for c, v in sorted(by_current.items())}
            print(f"{model:9s} {title:8s}: overall {100 * err['overall']:5.1f} %, worst per current "
                  + ", ".join(f"{c}: {100 * w:4.1f} %" for c, w in worst.items())
                  + f"; target {100 * target:.0f} % at every current: "
                  + ("met" if max(worst.values()) <= target else "NOT met"))
        print(f"{model:9s} fit time {res.elapsed_s:.1f} s ({starts} starts)")
    print("per record (relative RMS force error, %): record, bouc-wen, msrubber")
    for name in sorted({**out["bouc-wen"].relative_rms_error["records"],
                        **out["bouc-wen"].validation_relative_rms_error["records"]}):
        vals = []
        for m in ("bouc-wen", "msrubber"):
            r = out[m]
            vals.append({**r.relative_rms_error["records"], **r.validation_relative_rms_error["records"]}[name])
        print(f"  {name:22s} {'fit ' if name.startswith(FIT) else 'held'} {100 * vals[0]:5.1f} {100 * vals[1]:5.1f}")
    return out


def all_records_time(folder: Path, starts: int):
    from msrubber.identification import IdentifiabilityWarning
    from msrubber.identification.records import import_utfsm
    from msrubber.identification.rig_fit import Frame, fit_records

    recs = [import_utfsm(f) for f in sorted(folder.glob("*.txt"))]
    for model in ("msrubber", "bouc-wen"):
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            res = fit_records(recs, model, frame=Frame("force"), starts=starts, workers=2)
        dt = time.perf_counter() - t
        print(f"all {len(recs)} records, {model}: {dt:.1f} s on 2 threads ({starts} starts), overall "
              f"{100 * res.relative_rms_error['overall']:.1f} %; target <= 120 s: {'met' if dt <= 120 else 'NOT met'}")


def bouc_wen_steps_per_second(n: int, repeat: int = 5) -> float:
    from msrubber.mrdamper import kernels as K

    p = np.array([6000.0, 60000.0, 1500.0, 7000.0, 11000.0, 80000.0, 50.0, 1000.0, 0.0, 1e5, 1.2e5, 301.0, 2.0])
    dt = 1e-3
    t = np.arange(1, n + 1) * dt
    w = 2 * math.pi * 2.0
    x, xd = 0.01 * np.sin(w * t), 0.01 * w * np.cos(w * t)
    u = np.full(n, 0.5)
    s0 = np.array([0.0, 0.01 * w, 0.0, 0.0])
    return n / median_time(lambda: K.simulate_path(x, xd, u, dt, 1, p, s0), repeat=repeat)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?")
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--skip-all", action="store_true", help="skip the fit of all 30 records")
    a = ap.parse_args()
    folder = _folder(a.folder)
    print(f"records: {folder}")
    protocol(folder, a.starts)
    if not a.skip_all:
        all_records_time(folder, a.starts)
    fast = bouc_wen_steps_per_second(200_000)
    plain = run_plain("bench_fit_records", "bouc_wen_steps_per_second", 2_000, 3)
    print(f"Bouc-Wen step (1 ms, one substep): compiled {fast:.3e} steps/s, plain Python {plain:.3e} steps/s, "
          f"ratio {fast / plain:.0f}x")
