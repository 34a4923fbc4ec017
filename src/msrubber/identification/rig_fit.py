"""Identification of a device from test-rig records (force and displacement time series).

The model is simulated over each record with the compiled kernels, the record's own motion and field
(or current) as inputs, and the force residual is minimised by :func:`scipy.optimize.least_squares` from
several starts (one from the records' own scales, the others a seeded scrambled Halton set around it).

Two models:

* ``"msrubber"``: the MS-rubber model of Wang et al. (2021): elastic spring + N Maxwell elements + Berg
  friction, field-dependent through tanh^2(B/B_s). In the material frame (strain [-], stress [Pa])
  when the records are in it or a geometry converts them; with ``units="force"`` directly in deflection
  [m] and force [N] (then mu_e0 and G are in N/m, tau_fmax0 in N, gamma_half0 in m).
* ``"bouc-wen"``: the MR-damper model of Spencer et al. (1997) (:mod:`msrubber.mrdamper`), always in
  the force frame.

Objective: the sum over records of the squared relative RMS force error of each record,
``RMS(model - measured) / RMS(measured)`` over the whole record (every record counts the same,
whatever its length and force level). Inputs per record: the motion, its rate by second-order central
differences (:func:`numpy.gradient`), and the field or current through the actuator's first-order lag
``tau_b`` (the recursion of the vehicle simulations). The model starts at rest at the first sample:
friction, Maxwell stresses and the Bouc-Wen z at zero, the Bouc-Wen internal displacement y at the
first deflection (docs/interpretations.md D3).

``tau_b`` is identified when a fitted record switches its field or current, and held (at 0 s, or the
given value) otherwise. Parameters that records at a single field cannot determine (B_s, the deltas,
the current coefficients of Bouc-Wen) are held too, with a note. Intervals: as in :mod:`.fit`, from the
Jacobian at the optimum; they assume independent errors and so understate the uncertainty where the
model's form is wrong, which the per-record errors show.
"""

from __future__ import annotations

import math
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Literal, Sequence

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from .._numba import njit
from ..exceptions import DataError, InputError, ParameterError, SolverError
from ..materials import kernels as mk
from ..materials.kernels import N_FRICTION_STATE
from ..materials.parameters import MSRubberParameters
from ..mrdamper import kernels as bw
from ..mrdamper.parameters import BoucWenParameters, simulate_force
from .fit import IdentifiabilityWarning, _sorted_maxwell, _uncertainty
from .records import RigRecord

__all__ = ["RecordFitResult", "fit_records", "predict_record", "relative_rms_error", "Frame", "MODELS"]

MODELS = ("msrubber", "bouc-wen")
#: the largest Bouc-Wen substep [s] (docs/interpretations.md D2)
MAX_SUBSTEP_S = 1.0e-3
#: a start's log-scale spread around the records' own scales (a factor of 4 either way)
_SPREAD = math.log(4.0)
#: candidates screened per start (one evaluation each; the best ``starts - 1`` are run)
SCREEN = 4


def relative_rms_error(measured: np.ndarray, model: np.ndarray) -> float:
    """``RMS(model - measured) / RMS(measured)`` [-] over the whole record."""
    return float(np.sqrt(np.mean((model - measured) ** 2) / np.mean(measured**2)))


@dataclass(frozen=True)
class Frame:
    """The units the model works in, and how a record's columns convert into them.

    ``units="material"``: strain [-] and stress [Pa]; ``units="force"``: deflection [m] and force [N].
    ``strain_per_deflection`` [1/m] and ``force_per_stress`` [m^2] (a device's geometry: see
    :class:`msrubber.vehicle.MSRubberDevice`) convert records of the other kind; ``tesla_per_ampere``
    [T/A] converts a coil current into a field. Without it a current is taken as the field itself
    (B_s then in A).
    """

    units: Literal["material", "force"] = "material"
    strain_per_deflection: float | None = None
    force_per_stress: float | None = None
    tesla_per_ampere: float | None = None

    def __post_init__(self):
        if self.units not in ("material", "force"):
            raise InputError(f"units = {self.units!r}; choose 'material' or 'force'")
        for k in ("strain_per_deflection", "force_per_stress", "tesla_per_ampere"):
            v = getattr(self, k)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{k} = {v!r} must be a finite number > 0")

    def _converted(self, rec: RigRecord, values, kind: str, material_kind: str, factor, multiply: bool) -> np.ndarray:
        """``values`` (a record column of ``kind``) in the frame's units: as they are when the kinds agree,
        else through ``factor``: into material units ``values * factor`` if ``multiply`` else
        ``values / factor``, and the inverse operation out of them."""
        if (kind == material_kind) == (self.units == "material"):
            return values
        if factor is None:
            raise DataError(f"{rec.source}: the record has {kind} and the fit works in {self.units} units; give the "
                            "device geometry (layers, stacks, layer thickness and area) or fit in "
                            f"{'material' if kind == material_kind else 'force'} units")
        return values * factor if multiply == (self.units == "material") else values / factor

    def motion(self, rec: RigRecord) -> np.ndarray:
        """The record's motion in the frame's units (strain = deflection x strain_per_deflection)."""
        return self._converted(rec, rec.motion, rec.motion_kind, "strain", self.strain_per_deflection, True)

    def load(self, rec: RigRecord) -> np.ndarray:
        """The record's load in the frame's units (stress = force / force_per_stress)."""
        return self._converted(rec, rec.load, rec.load_kind, "stress_Pa", self.force_per_stress, False)

    def excitation(self, rec: RigRecord) -> np.ndarray:
        if rec.excitation_kind == "current_A" and self.tesla_per_ampere is not None:
            return rec.excitation * self.tesla_per_ampere
        return rec.excitation

    def excitation_unit(self, records: Sequence[RigRecord]) -> str:
        kinds = {r.excitation_kind for r in records}
        if kinds == {"field_T"} or self.tesla_per_ampere is not None:
            return "T"
        if kinds == {"current_A"}:
            return "A"
        raise DataError("the records mix field_T and current_A; give tesla_per_ampere to convert the currents")

    def to_dict(self) -> dict:
        return {"units": self.units, "strain_per_deflection_per_m": self.strain_per_deflection,
                "force_per_stress_m2": self.force_per_stress, "tesla_per_ampere": self.tesla_per_ampere}


# ----------------------------------------------------------------------------------- the models
def _lagged(v: np.ndarray, dt: float, tau_b: float) -> np.ndarray:
    """The actuator's first-order lag: ``u[k] = v[k] + (u[k-1] - v[k]) exp(-dt/tau_b)``, ``u[0] = v[0]``
    (the recursion of the vehicle simulations; ``tau_b = 0``: no lag)."""
    if tau_b <= 0.0 or not np.any(np.diff(v)):
        return v
    return _lag_kernel(np.ascontiguousarray(v, dtype=float), math.exp(-dt / tau_b))


@njit(cache=True, nogil=True, error_model="numpy")
def _lag_kernel(v, lag):
    u = np.empty_like(v)
    u[0] = v[0]
    for k in range(1, v.size):
        u[k] = v[k] + (u[k - 1] - v[k]) * lag
    return u


@dataclass(frozen=True)
class _Input:
    """One record in the model's frame."""

    name: str
    dt: float
    x: np.ndarray
    xd: np.ndarray
    v: np.ndarray
    measured: np.ndarray
    switches: int

    @classmethod
    def of(cls, rec: RigRecord, frame: Frame) -> "_Input":
        x = np.ascontiguousarray(frame.motion(rec), dtype=float)
        load = np.ascontiguousarray(frame.load(rec), dtype=float)
        if not np.any(load):
            raise DataError(f"{rec.source}: the {rec.load_kind} column is zero everywhere")
        return cls(Path(rec.source).name or "record", rec.dt, x, np.gradient(x, rec.dt),
                   np.ascontiguousarray(frame.excitation(rec), dtype=float), load, rec.switches)


def _msrubber_force(values: dict, n_maxwell: int, inp: _Input, tau_b: float) -> np.ndarray:
    p = np.array([values[k] for k in ("mu_e0", "tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2", "delta3")])
    G = np.array([values[f"G{i}"] for i in range(1, n_maxwell + 1)])
    eta = np.array([values[f"eta{i}"] for i in range(1, n_maxwell + 1)])
    B = _lagged(inp.v, inp.dt, tau_b)
    state0 = np.zeros(N_FRICTION_STATE + n_maxwell)
    state0[0] = state0[2] = inp.x[0]
    out = np.empty(inp.x.size)
    mu_e, _, _ = mk.field_dependent(p, B[0])
    out[0] = mu_e * inp.x[0]
    out[1:], _ = mk.simulate_path(inp.x[1:], B[1:], inp.dt, p, G, eta, True, state0)
    return out


def _bouc_wen_force(values: dict, inp: _Input, tau_b: float, max_substep: float, failures: dict | None = None
                    ) -> np.ndarray:
    """The Bouc-Wen force over a record; ``failures`` (if given) gets the record's count of steps whose
    substeps did not converge even when split (docs/interpretations.md D2)."""
    p = np.array([values[k] for k in bw.PARAM_NAMES])
    out, bad = simulate_force(p, inp.x, inp.xd, _lagged(inp.v, inp.dt, tau_b), inp.dt, max_substep)
    if bad and failures is not None:
        failures[inp.name] = bad
    return out


# ----------------------------------------------------------------------------------- coordinates
# name -> kind: "log" (> 0), "lin" (signed, bounded), "log1p" (> -1)
def _kind(name: str) -> str:
    if name.startswith("delta"):
        return "log1p"
    if name in ("f0", "gamma_ratio"):
        return "lin"
    return "log"


def _from_x(name, x):
    k = _kind(name)
    try:
        return math.exp(x) if k == "log" else (math.expm1(x) if k == "log1p" else float(x))
    except OverflowError:
        return math.inf


def _to_x(name, v):
    k = _kind(name)
    return math.log(v) if k == "log" else (math.log1p(v) if k == "log1p" else float(v))


def _dv_dx(name, x):
    k = _kind(name)
    return math.exp(x) if k in ("log", "log1p") else 1.0


def _box(name, v, scale_load):
    """Search bounds of a coordinate around its heuristic value ``v``: six decades either way for a
    positive parameter, deltas in (-0.999, 1e4), gamma/beta in [-0.99, 1], the force offset within ten load
    scales."""
    k = _kind(name)
    if name == "gamma_ratio":  # -beta < gamma <= beta (a finite yield force)
        return -0.99, 1.0
    if name == "f0":
        return -10.0 * scale_load, 10.0 * scale_load
    if k == "log1p":
        return math.log1p(-0.999), math.log1p(1e4)
    return math.log(v) - 6 * math.log(10.0), math.log(v) + 6 * math.log(10.0)


# ----------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class RecordFitResult:
    """Result of :func:`fit_records`.

    Attributes
    ----------
    model : str
        ``"msrubber"`` or ``"bouc-wen"``.
    parameters : dict
        The model's parameters (for MS rubber the keys of a parameter file; for Bouc-Wen those of
        :data:`msrubber.mrdamper.kernels.PARAM_NAMES`), in the frame's units.
    ci95, standard_errors : dict
        Of the free coordinates (``gamma_ratio`` is gamma/beta).
    fixed : dict
        The held parameters, with their values.
    tau_b : float
        The actuator's lag [s]; ``tau_b_identified`` says whether it was fitted.
    relative_rms_error, validation_relative_rms_error : dict
        ``{"overall": value, "records": {name: value}}``; ``overall`` is the RMS over records of the
        records' values.
    """

    model: str
    parameters: dict
    ci95: dict
    standard_errors: dict
    fixed: dict
    free: list
    tau_b: float
    tau_b_identified: bool
    relative_rms_error: dict
    validation_relative_rms_error: dict
    warnings: list
    frame: Frame
    excitation_unit: str
    n_maxwell: int
    starts: int
    seed: int
    cost: float
    elapsed_s: float
    notes: list = field(default_factory=list)
    predictions: dict = field(default_factory=dict, repr=False, compare=False)

    def material_parameters(self) -> MSRubberParameters:
        """The MS-rubber parameters (only for ``model="msrubber"`` in the material frame)."""
        if self.model != "msrubber":
            raise InputError(f"a {self.model} fit has no MS-rubber parameters")
        if self.frame.units != "material":
            raise InputError("this fit is in force units (N, m); fit with a geometry to get material parameters")
        return MSRubberParameters.from_dict({k: v for k, v in self.parameters.items()},
                                            origin="fit-records").with_values(source=self._source())

    def bouc_wen_parameters(self) -> BoucWenParameters:
        if self.model != "bouc-wen":
            raise InputError(f"a {self.model} fit has no Bouc-Wen parameters")
        return BoucWenParameters(**self.parameters, command_unit=self.excitation_unit, source=self._source())

    def _source(self) -> str:
        names = ", ".join(sorted(self.relative_rms_error["records"]))
        return f"msrubber fit-records ({self.model}) on {names}"

    def to_dict(self) -> dict:
        """The ``--json`` object; also the parameter file (``parameters`` nested, as ``fit`` writes)."""
        return {
            "model": self.model,
            "units": self.frame.units,
            "excitation_unit": self.excitation_unit,
            "parameters": dict(self.parameters),
            # an interval end beyond the double range (an unidentified parameter) is null
            "ci95": {k: [e if math.isfinite(e) else None for e in v] for k, v in self.ci95.items()},
            "standard_errors": dict(self.standard_errors),
            "fixed": dict(self.fixed),
            "actuator": {"tau_b_s": self.tau_b, "identified": self.tau_b_identified},
            "relative_rms_error": self.relative_rms_error,
            "validation_relative_rms_error": self.validation_relative_rms_error,
            "warnings": list(self.warnings),
            "notes": list(self.notes),
            "frame": self.frame.to_dict(),
            "n_maxwell": self.n_maxwell if self.model == "msrubber" else None,
            "starts": self.starts,
            "seed": self.seed,
            "elapsed_s": self.elapsed_s,
            "source": self._source(),
        }

    def summary(self, warnings: bool = True) -> str:
        """A plain-text report: the parameters with their intervals, the errors per record, the notes and
        (with ``warnings``) the identifiability warnings."""
        lines = [f"{self.model} fit on {len(self.relative_rms_error['records'])} records ({self.frame.units} units, "
                 f"excitation in {self.excitation_unit}), {self.starts} starts, {self.elapsed_s:.1f} s"]
        w = max(len(k) for k in self.parameters)
        for k, v in self.parameters.items():
            ci = self.ci95.get(k)
            lines.append(f"  {k:<{w}} = {v:.6g}" + (f"   95 % [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else
                                                    ("   (held)" if k in self.fixed else "")))
        lines.append(f"  tau_b = {self.tau_b:.4g} s ({'identified' if self.tau_b_identified else 'held'})")
        for title, err in (("fitted", self.relative_rms_error), ("validation", self.validation_relative_rms_error)):
            if not err["records"]:
                continue
            lines.append(f"relative RMS force error, {title} records: overall {100 * err['overall']:.2f} %")
            for name, e in err["records"].items():
                lines.append(f"  {name}: {100 * e:.2f} %")
        lines += [f"note: {n}" for n in self.notes] + ([f"warning: {m}" for m in self.warnings] if warnings else [])
        return "\n".join(lines) + "\n"

    def plot(self, directory) -> list:
        """Measured and model loops per record (force against displacement and against velocity), one
        PNG each; returns the paths."""
        from ..plotting.records import plot_record_loops

        return plot_record_loops(self, directory)


# ----------------------------------------------------------------------------------- the fit
class _Problem:
    def __init__(self, model, inputs, fixed, free, n_maxwell, max_substep, workers):
        self.model, self.inputs, self.fixed, self.free = model, inputs, dict(fixed), list(free)
        self.n_maxwell, self.max_substep = n_maxwell, max_substep
        self.scale = [1.0 / (math.sqrt(np.mean(i.measured**2)) * math.sqrt(i.measured.size)) for i in inputs]
        self.pool = ThreadPoolExecutor(workers) if workers > 1 and len(inputs) > 1 else None
        self.evaluations = 0
        self.failures = None  # a dict while the final forces are computed

    def values(self, x) -> dict:
        v = dict(self.fixed)
        for name, xi in zip(self.free, x):
            v[name] = _from_x(name, xi)
        if self.model == "bouc-wen":
            v["gamma"] = v.pop("gamma_ratio") * v["beta"]
        return v

    def _one(self, values, tau_b, inp):
        if self.model == "msrubber":
            return _msrubber_force(values, self.n_maxwell, inp, tau_b)
        return _bouc_wen_force(values, inp, tau_b, self.max_substep, self.failures)

    def forces(self, x, inputs=None) -> list:
        v = self.values(x)
        tau_b = v.pop("tau_b")
        inputs = self.inputs if inputs is None else inputs
        if self.pool is not None:
            return list(self.pool.map(lambda i: self._one(v, tau_b, i), inputs))
        return [self._one(v, tau_b, i) for i in inputs]

    def residuals(self, x):
        self.evaluations += 1
        with np.errstate(all="ignore"):
            f = self.forces(x)
        r = np.concatenate([(fk - i.measured) * s for fk, i, s in zip(f, self.inputs, self.scale)])
        return np.where(np.isfinite(r), r, 1e6)

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


def _levels(inputs):
    v = np.concatenate([i.v for i in inputs])
    return float(np.min(v)), float(np.max(v))


def _scales(inputs):
    """Load and motion scales of the records: the peak load of the records at the lowest and at the
    highest excitation (a record's excitation: its median), the median motion amplitude and rate."""
    peak = np.array([np.max(np.abs(i.measured)) for i in inputs])
    lev = np.array([np.median(i.v) for i in inputs])
    L_lo = float(np.median(peak[lev == np.min(lev)]))
    L_hi = float(np.median(peak[lev == np.max(lev)]))
    X = float(np.median([np.max(np.abs(i.x - np.mean(i.x))) for i in inputs]))
    V = float(np.median([np.max(np.abs(i.xd)) for i in inputs]))
    return L_lo, max(L_hi, L_lo), X, V


def _heuristic(model, inputs, n_maxwell):
    e_lo, e_hi = _levels(inputs)
    L, L_hi, X, V = _scales(inputs)
    ratio = L_hi / L - 1.0
    if model == "msrubber":
        h = {"mu_e0": 0.1 * L / X, "tau_fmax0": 0.5 * L, "gamma_half0": 0.05 * X,
             "B_s": max(0.5 * e_hi, 1e-3), "delta1": max(ratio, 0.1), "delta2": 0.1, "delta3": max(ratio, 0.1)}
        c = 0.4 * L / V
        taus = np.geomspace(1e-3, 1e-1, n_maxwell) if n_maxwell > 1 else np.array([1e-2])
        for i, tau in enumerate(taus, start=1):
            h[f"eta{i}"] = float(tau)
            h[f"G{i}"] = float(c / n_maxwell / tau)
        return h
    z = 0.02 * X
    A = 301.0
    du = max(e_hi, 1e-12)
    return {"alpha_a": 0.6 * L / z, "alpha_b": max(0.6 * (L_hi - L), 0.05 * L) / z / du,
            "c0a": 0.3 * L / V, "c0b": max(0.3 * (L_hi - L), 0.05 * L) / V / du,
            "c1a": 3.0 * L / V, "c1b": max(3.0 * (L_hi - L), 0.5 * L) / V / du,
            "k0": 0.05 * L / X, "k1": 0.01 * L / X, "f0": 0.0, "gamma_ratio": 0.5, "beta": A / (1.5 * z * z),
            "A": A, "n": 2.0}


def _parameter_names(model, n_maxwell):
    if model == "msrubber":
        return (["mu_e0"] + [f"G{i}" for i in range(1, n_maxwell + 1)] + [f"eta{i}" for i in range(1, n_maxwell + 1)]
                + ["tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2", "delta3"])
    return [n if n != "gamma" else "gamma_ratio" for n in bw.PARAM_NAMES]


#: held by default: Bouc-Wen's A (with alpha, gamma and beta it is redundant: z can be rescaled) and n
_DEFAULT_FIXED = {"bouc-wen": ("A", "n"), "msrubber": ()}
#: held when every fitted record has the same field: what a field dependence needs
_FIELD_PARAMETERS = {"msrubber": ("B_s", "delta1", "delta2", "delta3"), "bouc-wen": ("alpha_b", "c0b", "c1b")}


def _check_held(model, heur, held, n_maxwell) -> None:
    """Refuse held values that no valid parameter set has (a negative beta, gamma beyond beta, a delta
    at or below -1), before any work."""
    v = {**heur, **{k: x for k, x in held.items() if k != "tau_b"}}
    try:
        if model == "bouc-wen":
            v["gamma"] = v.pop("gamma_ratio") * v["beta"]
            BoucWenParameters(**{k: v[k] for k in bw.PARAM_NAMES})
        else:
            MSRubberParameters(**{k: v[k] for k in ("mu_e0", "tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2",
                                                    "delta3")},
                               G=tuple(v[f"G{i}"] for i in range(1, n_maxwell + 1)),
                               eta=tuple(v[f"eta{i}"] for i in range(1, n_maxwell + 1)))
    except ParameterError as exc:
        raise InputError(f"a held value gives no valid {model} model: {exc}") from None


def fit_records(
    records: Sequence[RigRecord],
    model: Literal["msrubber", "bouc-wen"] = "msrubber",
    *,
    frame: Frame | None = None,
    validate: Sequence[RigRecord] = (),
    n_maxwell: int = 2,
    fixed: dict | None = None,
    tau_b: float | None = None,
    starts: int = 8,
    seed: int = 0,
    max_substep: float = MAX_SUBSTEP_S,
    workers: int = 2,
    max_nfev: int = 200,
    progress: Callable[[str], None] | None = None,
) -> RecordFitResult:
    """Identify ``model`` from rig records (see the module docstring).

    Parameters
    ----------
    records : sequence of RigRecord
        The records fitted.
    model : {"msrubber", "bouc-wen"}
    frame : Frame
        Units and conversions (default: material units for MS rubber, force units for Bouc-Wen, no
        geometry).
    validate : sequence of RigRecord
        Records only predicted with the fitted parameters, reported apart.
    n_maxwell : int
        Maxwell elements of the MS-rubber model.
    fixed : dict
        Parameters held at given values (a Bouc-Wen ``gamma`` is given as ``gamma``; it is held as
        gamma/beta). By default Bouc-Wen holds A = 301 and n = 2.
    tau_b : float or None
        The actuator's lag [s]: held at this value; None: identified if a record switches its
        excitation, else held at 0.
    starts : int
        One start from the records' scales plus the ``starts - 1`` best by objective of ``4 (starts - 1)``
        seeded scrambled-Halton points around it.
    seed : int
        Seed of the starts.
    max_substep : float
        Largest Bouc-Wen substep [s].
    workers : int
        Threads that simulate the records of one evaluation (the kernels release the GIL).
    max_nfev : int
        Evaluations per start.

    Raises
    ------
    InputError
        An unknown model or parameter, a bad option.
    DataError
        A record that the frame cannot convert, or an all-zero load.
    SolverError
        If the optimiser fails from every start.
    """
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    _check_fit_options(model, records, n_maxwell, starts, max_substep, tau_b)
    frame = frame or Frame("material" if model == "msrubber" else "force")
    if model == "bouc-wen" and frame.units != "force":
        raise InputError("the Bouc-Wen model works in force units (N, m): use units='force'")
    unit = frame.excitation_unit([*records, *validate])
    inputs = [_Input.of(r, frame) for r in records]
    checks = [_Input.of(r, frame) for r in validate]
    names = _parameter_names(model, n_maxwell)
    heur = _heuristic(model, inputs, n_maxwell)
    notes = []
    held = _held_parameters(model, names, heur, fixed, inputs, unit, n_maxwell, notes)
    switching = any(i.switches for i in inputs)
    tau_identified = tau_b is None and switching
    if not tau_identified:
        held["tau_b"] = 0.0 if tau_b is None else float(tau_b)
        if tau_b is None:
            notes.append("no fitted record switches its excitation: tau_b is not identifiable and is held at 0 s")
    free = [n for n in names if n not in held] + (["tau_b"] if tau_identified else [])
    if tau_identified:
        heur["tau_b"] = 10.0 * max(i.dt for i in inputs)
    if not free:
        raise InputError("every parameter is held; nothing to fit")
    scale_load = max(np.max(np.abs(i.measured)) for i in inputs)
    lo, hi, xs = _search_starts(free, heur, scale_load, starts, seed)
    prob = _Problem(model, inputs, held, free, n_maxwell, max_substep, workers)
    try:
        best, xs = _best_start(prob, xs, lo, hi, starts, max_nfev, say)
        se, ci, _, _, warn = _uncertainty(prob, best.x, free, _from_x, _dv_dx, jacobian=best.jac)
        values = prob.values(best.x)
        prob.failures = {}
        fitted_forces = prob.forces(best.x)
        check_forces = prob.forces(best.x, checks) if checks else []
        for name, count in prob.failures.items():
            warn.append(f"{name}: the Bouc-Wen integration did not converge in {count} steps even with split "
                        "substeps; give a smaller max_substep")
    finally:
        prob.close()
    for j, n in enumerate(free):
        if min(best.x[j] - lo[j], hi[j] - best.x[j]) <= 1e-6 * (hi[j] - lo[j]):
            warn.append(f"{n} = {_from_x(n, best.x[j]):.6g} ran to the bound of the search: the records do not "
                        "determine it; hold it (fixed) or give records that excite it")
    tau_value = values.pop("tau_b")
    params = {k: values[k] for k in (bw.PARAM_NAMES if model == "bouc-wen" else names)}
    if model == "msrubber":
        params = _sorted_maxwell(params, n_maxwell)

    def errors(inps, forces):
        recs = {i.name: relative_rms_error(i.measured, f) for i, f in zip(inps, forces)}
        overall = float(np.sqrt(np.mean(np.square(list(recs.values()))))) if recs else None
        return {"overall": overall, "records": recs}

    for m in warn:
        warnings.warn(m, IdentifiabilityWarning, stacklevel=2)
    predictions = {i.name: (i, f) for i, f in zip([*inputs, *checks], [*fitted_forces, *check_forces])}
    return RecordFitResult(
        model=model, parameters=params, ci95=ci, standard_errors=se,
        fixed={("gamma" if k == "gamma_ratio" and "gamma" in (fixed or {}) else k): v for k, v in held.items()},
        free=free, tau_b=float(tau_value), tau_b_identified=tau_identified,
        relative_rms_error=errors(inputs, fitted_forces), validation_relative_rms_error=errors(checks, check_forces),
        warnings=warn, frame=frame, excitation_unit=unit, n_maxwell=n_maxwell, starts=len(xs), seed=seed,
        cost=float(2 * best.cost), elapsed_s=time.perf_counter() - t0, notes=notes, predictions=predictions)


def _check_fit_options(model, records, n_maxwell, starts, max_substep, tau_b) -> None:
    """Refuse an unknown model, no records, or an option out of its range (:func:`fit_records`)."""
    if model not in MODELS:
        raise InputError(f"model = {model!r}; choose one of {', '.join(MODELS)}")
    if not records:
        raise InputError("give at least one record to fit")
    if not (isinstance(n_maxwell, int) and 0 <= n_maxwell <= 6):
        raise InputError(f"n_maxwell = {n_maxwell!r} must be an integer in 0..6")
    if not (isinstance(starts, int) and 1 <= starts <= 1000):
        raise InputError(f"starts = {starts!r} must be an integer in 1..1000")
    if not (math.isfinite(max_substep) and max_substep > 0):
        raise InputError(f"max_substep = {max_substep!r} must be > 0 s")
    if tau_b is not None and not (math.isfinite(tau_b) and 0 <= tau_b <= 10.0):
        raise InputError(f"tau_b = {tau_b!r} must lie in [0, 10] s")


def _held_parameters(model, names, heur, fixed, inputs, unit, n_maxwell, notes) -> dict:
    """The parameters held: the model's defaults, the field law's when every record is at one excitation,
    and the user's ``fixed`` (a Bouc-Wen ``gamma`` held as gamma/beta); ``notes`` gets why."""
    held = {k: heur[k] for k in _DEFAULT_FIXED[model]}
    e_lo, e_hi = _levels(inputs)
    if e_hi == e_lo:
        for k in _FIELD_PARAMETERS[model]:
            held[k] = 0.0 if k != "B_s" else heur[k]
        notes.append(f"every fitted record is at one {'field' if unit == 'T' else 'current'} ({e_hi:g} {unit}): "
                     f"{', '.join(_FIELD_PARAMETERS[model])} held")
    if model == "msrubber" and unit == "A":
        notes.append("the excitation is a coil current without tesla_per_ampere: the field law takes the current "
                     "in place of the field (B_s in A)")
    for k, v in (fixed or {}).items():
        key = "gamma_ratio" if (model == "bouc-wen" and k == "gamma") else k
        if key not in names:
            raise InputError(f"unknown parameter {k!r} to hold; the {model} model has {', '.join(names)}")
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise InputError(f"held parameter {k} = {v!r} is not a finite number")
        held[key] = float(v)
    if model == "bouc-wen" and "gamma_ratio" in held and "gamma" in (fixed or {}):
        beta = held.get("beta")
        if beta is None:
            raise InputError("holding gamma needs beta held too (it is fitted as gamma/beta)")
        held["gamma_ratio"] = held["gamma_ratio"] / beta
    _check_held(model, heur, held, n_maxwell)
    return held


def _search_starts(free, heur, scale_load, starts: int, seed: int):
    """The search box of the free parameters and the starts: the records' scales, then ``SCREEN (starts - 1)``
    seeded scrambled-Halton points around them (``(lo, hi, xs)``, in the search coordinates)."""
    lo = np.array([_box(n, heur[n], scale_load)[0] for n in free])
    hi = np.array([_box(n, heur[n], scale_load)[1] for n in free])
    x_h = np.array([_to_x(n, heur[n]) for n in free])
    xs = [np.clip(x_h, lo, hi)]
    if starts > 1:  # SCREEN times as many candidates as starts, of which the best by objective are run
        u = qmc.Halton(len(free), scramble=True, seed=seed).random(SCREEN * (starts - 1))
        for row in u:
            x = x_h.copy()
            for j, n in enumerate(free):
                if n == "gamma_ratio":  # starts in the hysteretic regime 0 <= gamma <= beta
                    x[j] = row[j]
                elif n == "f0":
                    x[j] = (2.0 * row[j] - 1.0) * 0.05 * scale_load
                else:
                    x[j] = x_h[j] + (2.0 * row[j] - 1.0) * _SPREAD
            xs.append(np.clip(x, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo)))
    return lo, hi, xs


def _best_start(prob, xs, lo, hi, starts: int, max_nfev: int, say):
    """Screen the candidate starts by objective (keeping ``starts``), run least squares from each, and return
    the best result with the starts run."""
    if len(xs) > starts:
        screened = [float(np.sum(prob.residuals(x) ** 2)) for x in xs[1:]]
        xs = [xs[0]] + [xs[1 + k] for k in np.argsort(screened, kind="stable")[: starts - 1]]
    best = None
    for k, x0 in enumerate(xs):
        try:
            res = least_squares(prob.residuals, x0, bounds=(lo, hi), method="trf", x_scale=1.0, xtol=1e-10,
                                ftol=1e-10, gtol=1e-10, max_nfev=max_nfev)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            continue
        if np.all(np.isfinite(res.fun)) and (best is None or res.cost < best.cost):
            best = res
        say(f"start {k + 1}/{len(xs)}: objective {2 * res.cost:.5g} (best {2 * best.cost:.5g})"
            if best is not None else f"start {k + 1}/{len(xs)}: failed")
    if best is None:
        raise SolverError(f"least squares failed from every start (free parameters: {', '.join(prob.free)})")
    return best, xs


def predict_record(result_or_params, record: RigRecord, *, model: str | None = None, frame: Frame | None = None,
                   tau_b: float = 0.0, n_maxwell: int | None = None, max_substep: float = MAX_SUBSTEP_S) -> np.ndarray:
    """The model's force (or stress, in the frame's units) over ``record``, from a
    :class:`RecordFitResult` or a parameter mapping."""
    if isinstance(result_or_params, RecordFitResult):
        r = result_or_params
        params, model, frame, tau_b, n_maxwell = r.parameters, r.model, r.frame, r.tau_b, r.n_maxwell
    else:
        params = dict(result_or_params)
        if model not in MODELS:
            raise InputError(f"model = {model!r}; choose one of {', '.join(MODELS)}")
        frame = frame or Frame("material" if model == "msrubber" else "force")
        if n_maxwell is None:
            n_maxwell = sum(1 for k in params if k.startswith("eta"))
    inp = _Input.of(record, frame)
    if model == "msrubber":
        return _msrubber_force(params, n_maxwell, inp, tau_b)
    return _bouc_wen_force(params, inp, tau_b, max_substep)
