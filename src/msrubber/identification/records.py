"""Test-rig records: force and displacement time series of a device at a field or coil current.

A record is what a servo-hydraulic rig writes for a field-controlled mount or damper: the time, the
imposed motion, the measured load and, per sample, the magnetic field or the coil current (a record may
switch its current). The CSV format (docs/data-format.md) has one header line, ``#`` comments allowed:

* ``time_s`` [s], strictly increasing at a uniform step (within 0.1 % of it, the rounding of printed
  times; resample otherwise);
* ``displacement_m`` [m] (the device's deflection) or ``strain`` [-] (the material's shear strain);
* ``force_N`` [N] or ``stress_Pa`` [Pa];
* ``field_T`` [T] or ``current_A`` [A], per sample.

Exactly one column of each pair. Other columns (a measured velocity, say) are allowed and ignored. The
reader refuses what cannot be a rig record, with the file, the column and the value: unit mistakes among
them, by physical limits (:data:`RECORD_LIMITS`): millimetres given as metres (a displacement beyond
1 m), kilonewtons given as newtons where the force then looks like no load cell's (below 1e-3 N at its
peak), a field beyond 3 T, a current beyond 100 A, a strain beyond 10.

:func:`import_utfsm` reads the raw files of the MR-damper data set of ``shared/data/mr-damper-utfsm``
(whitespace columns: time [s], displacement [mm], velocity [mm/s], force [N]; the current in the file
name), the example of how a rig's own files come in.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import atomic_write_text, read_csv_columns, read_csv_header, read_text
from ..exceptions import DataError
from ..limits import MAX_FIELD_T, MAX_RECORD_STEPS, MAX_STRAIN_AMPLITUDE

__all__ = ["RigRecord", "read_record_csv", "import_utfsm", "RECORD_LIMITS", "MOTION_COLUMNS", "LOAD_COLUMNS",
           "EXCITATION_COLUMNS"]

MOTION_COLUMNS = ("displacement_m", "strain")
LOAD_COLUMNS = ("force_N", "stress_Pa")
EXCITATION_COLUMNS = ("field_T", "current_A")
#: fewest samples of a record
MIN_SAMPLES = 16
#: column -> (largest magnitude, what a larger one usually is); and the smallest peak force [N]
RECORD_LIMITS = {
    "displacement_m": (1.0, "millimetres given as metres?"),
    "strain": (MAX_STRAIN_AMPLITUDE, "a percentage given as a fraction?"),
    "force_N": (1.0e7, "beyond a 1000 t press: a wrong unit?"),
    "stress_Pa": (1.0e9, "beyond the strength of any elastomer: a wrong unit?"),
    "field_T": (MAX_FIELD_T, "milliteslas given as teslas?"),
    "current_A": (100.0, "milliamperes given as amperes?"),
}
MIN_PEAK_FORCE_N = 1.0e-3


@dataclass(frozen=True)
class RigRecord:
    """One record (SI units; see the module docstring).

    Attributes
    ----------
    time_s : numpy.ndarray
        Sample times [s], uniform.
    motion : numpy.ndarray
        Displacement [m] or strain [-] (``motion_kind``).
    load : numpy.ndarray
        Force [N] or stress [Pa] (``load_kind``).
    excitation : numpy.ndarray
        Field [T] or coil current [A] (``excitation_kind``), per sample.
    source : str
        Where it came from (a file name).
    """

    time_s: np.ndarray
    motion: np.ndarray
    load: np.ndarray
    excitation: np.ndarray
    motion_kind: str = "displacement_m"
    load_kind: str = "force_N"
    excitation_kind: str = "current_A"
    source: str = ""

    @property
    def dt(self) -> float:
        """Sampling step [s]."""
        return float((self.time_s[-1] - self.time_s[0]) / (self.time_s.size - 1))

    @property
    def switches(self) -> int:
        """How many times the field or current changes within the record."""
        return int(np.count_nonzero(np.diff(self.excitation)))

    def summary(self) -> str:
        lev = np.unique(self.excitation)
        levels = ", ".join(f"{v:g}" for v in lev[:6]) + (", ..." if lev.size > 6 else "")
        return (f"{self.source or 'record'}: {self.time_s.size} samples at {self.dt:.4g} s ({self.time_s[-1] - self.time_s[0]:.4g} s); "
                f"{self.motion_kind} {np.min(self.motion):.4g} .. {np.max(self.motion):.4g}, {self.load_kind} "
                f"{np.min(self.load):.4g} .. {np.max(self.load):.4g}, {self.excitation_kind} {levels}"
                f"{f' ({self.switches} switches)' if self.switches else ''}")

    def to_dict(self) -> dict:
        return {"source": self.source, "samples": int(self.time_s.size), "dt_s": self.dt,
                "duration_s": float(self.time_s[-1] - self.time_s[0]), "motion": self.motion_kind,
                "load": self.load_kind, "excitation": self.excitation_kind,
                "levels": np.unique(self.excitation).tolist(), "switches": self.switches,
                "motion_range": [float(np.min(self.motion)), float(np.max(self.motion))],
                "load_range": [float(np.min(self.load)), float(np.max(self.load))]}

    def to_csv(self, path) -> None:
        """Write the record in the CSV format of :func:`read_record_csv`, atomically."""
        head = f"time_s,{self.motion_kind},{self.load_kind},{self.excitation_kind}"
        rows = [f"{t!r},{x!r},{f!r},{e!r}" for t, x, f, e in zip(self.time_s.tolist(), self.motion.tolist(),
                                                                 self.load.tolist(), self.excitation.tolist())]
        comment = f"# {self.source}\n" if self.source else ""
        atomic_write_text(path, comment + head + "\n" + "\n".join(rows) + "\n")


def _one_of(names, pair, where) -> str:
    got = [c for c in pair if c in names]
    if len(got) != 1:
        raise DataError(f"{where}: give exactly one of the columns {' or '.join(pair)} (header is {', '.join(names)})")
    return got[0]


def _validated(t, motion, load, excitation, kinds, where) -> RigRecord:
    mk, lk, ek = kinds
    if t.size < MIN_SAMPLES:
        raise DataError(f"{where}: {t.size} samples; a record needs at least {MIN_SAMPLES}")
    if t.size > MAX_RECORD_STEPS:
        raise DataError(f"{where}: {t.size} samples is more than the limit of {MAX_RECORD_STEPS} "
                        "(msrubber.limits.MAX_RECORD_STEPS); split the record")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise DataError(f"{where}: time_s must increase strictly; data row {k + 2} has {float(t[k + 1])!r} after "
                        f"{float(t[k])!r}")
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > 1e-3 * dt:
        k = int(np.argmax(np.abs(steps - dt)))
        raise DataError(f"{where}: time_s is not uniform (step {steps[k]:.6g} s at data row {k + 2}, median "
                        f"{dt:.6g} s); resample the record onto a uniform step")
    for name, v in ((mk, motion), (lk, load), (ek, excitation)):
        high, why = RECORD_LIMITS[name]
        k = int(np.argmax(np.abs(v)))
        if abs(v[k]) > high:
            raise DataError(f"{where}: column {name} reaches {float(v[k])!r} in data row {k + 1}, beyond {high:g} "
                            f"({why})")
    if ek in ("field_T", "current_A") and np.any(excitation < 0):
        k = int(np.argmax(excitation < 0))
        raise DataError(f"{where}: column {ek} is {float(excitation[k])!r} in data row {k + 1}; it must be >= 0")
    if lk == "force_N" and np.max(np.abs(load)) < MIN_PEAK_FORCE_N:
        raise DataError(f"{where}: column force_N peaks at {np.max(np.abs(load)):.3g} N, below any load cell's "
                        f"resolution ({MIN_PEAK_FORCE_N:g} N): kilonewtons given as newtons?")
    if np.ptp(motion) == 0:
        raise DataError(f"{where}: column {mk} is constant; a record needs a motion")
    return RigRecord(t - t[0], motion, load, excitation, mk, lk, ek, where)


def read_record_csv(path) -> RigRecord:
    """Read and validate a rig record (the module docstring's format).

    Raises
    ------
    DataError
        Naming the file, the column and the value: a missing or ambiguous column, a cell that is not a
        finite number, fewer than 16 or more than 2e7 samples, times that do not increase at a uniform
        step, a value beyond its physical limit (a unit mistake), a negative field or current, a constant
        motion.
    """
    p = Path(path)
    names = read_csv_header(p, "record file", DataError)
    if "time_s" not in names:
        raise DataError(f"{p}: missing column time_s (header is {', '.join(names) or 'empty'})")
    kinds = tuple(_one_of(names, pair, str(p)) for pair in (MOTION_COLUMNS, LOAD_COLUMNS, EXCITATION_COLUMNS))
    cols = read_csv_columns(p, ("time_s", *kinds))
    return _validated(cols["time_s"], cols[kinds[0]], cols[kinds[1]], cols[kinds[2]], kinds, str(p))


_UTFSM_NAME = re.compile(r"^(?P<amp>[0-9x]+)mm(?P<freq>[0-9x]+)Hz(?P<current>[0-9x]+)A$")


def import_utfsm(path, current_A: float | None = None) -> RigRecord:
    """A raw file of the UTFSM MR-damper data set as a record (displacement in m, force in N, the coil
    current constant over the record).

    ``current_A`` [A]: the coil current; by default read from the file name ``<amplitude>mm<frequency>Hz
    <current>A.txt`` (``x`` for the decimal point: ``25mm0x25Hz0x5A.txt`` is 0.5 A).

    Raises
    ------
    DataError
        For a line that is not four numbers, a name without the current (and no ``current_A``), or any
        reason of :func:`read_record_csv`.
    """
    p = Path(path)
    text = read_text(p, "raw record", DataError)
    if current_A is None:
        m = _UTFSM_NAME.match(p.stem)
        if m is None:
            raise DataError(f"{p}: the name does not give the current (<amplitude>mm<frequency>Hz<current>A.txt); "
                            "give it (--current-a)")
        current_A = float(m["current"].replace("x", "."))
    if not (math.isfinite(current_A) and 0 <= current_A <= RECORD_LIMITS["current_A"][0]):
        raise DataError(f"{p}: current {current_A!r} A must lie in [0, {RECORD_LIMITS['current_A'][0]:g}] A")
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = line.split()
        if len(cells) != 4:
            raise DataError(f"{p}, line {lineno}: {len(cells)} columns; the raw format has four (time s, "
                            "displacement mm, velocity mm/s, force N)")
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            raise DataError(f"{p}, line {lineno}: {line.strip()[:60]!r} is not four numbers") from None
        if not all(math.isfinite(v) for v in vals):
            raise DataError(f"{p}, line {lineno}: a value is not finite")
        rows.append(vals)
    if not rows:
        raise DataError(f"{p}: no data")
    a = np.array(rows)
    return _validated(a[:, 0], a[:, 1] * 1e-3, a[:, 3], np.full(a.shape[0], float(current_A)),
                      ("displacement_m", "force_N", "current_A"), p.name)
