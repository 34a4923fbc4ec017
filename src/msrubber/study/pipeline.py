"""Running a study: material -> H-infinity design -> every strategy on every road -> report.

Each stage is cached by the content of its inputs in ``OUT/.cache``: the material by the parameter
set's values or by the data file's bytes and the fit's options; the design by the vehicle, the weights,
the measurements, the gain option and the seed; a road by everything that changes its numbers (the
material's values, the vehicle, the gains, the control options, the actuator and the road itself, files
by their content). Changing only a road reruns only that road; changing the data refits (and reruns the
roads, whose material changed, but not the design: its plant is linearised at the Eq. (30) modulus,
which does not depend on the fit). Every cache entry is written as soon as it is complete, so an
interrupted run resumes: a Monte Carlo road from its finished realisations, a single road from its
finished strategies. ``stages.json`` logs what ran and what came from the cache.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .. import __version__
from .._io import atomic_path, atomic_write_text, ensure_dir, immediate_outputs, read_csv_columns, read_json
from ..control.laws import uses_hinf_gain
from ..exceptions import InputError
from ..experiments import MonteCarloConfig, run_montecarlo
from ..identification import IdentifiabilityWarning, fit_msrubber_least_squares, read_modulus_csv
from ..identification.records import read_record_csv
from ..identification.rig_fit import Frame, fit_records
from ..materials import MSRubber, MSRubberParameters
from ..mrdamper.parameters import BoucWenParameters
from ..parameter_sets import available_parameter_sets
from ..scenario import (
    ControlSetup,
    GainChoice,
    build_road,
    design_gain,
    is_paper_car,
    lqr_gain_for,
    resolve_parameters,
    run_strategies,
    strategy_setup,
)
from ..vehicle.actuator import FieldActuator
from ..vehicle.model import (
    BUILTIN_VEHICLES,
    builtin_vehicle_spec,
    load_device,
    load_vehicle,
    vehicle_job_value,
    with_devices,
)
from .spec import RoadSpec, Study, load_study

__all__ = ["run_study", "StudyResult", "StageRecord", "study_metrics"]

#: strategies that use the H-infinity gain
#: the quarter car's metrics of ``simulate --json``'s ``rms``, plus the coil energy [J]
_QUARTER_METRICS = ("body_acceleration", "suspension_deflection", "tire_deflection", "weighted_body_acceleration",
                    "dynamic_tire_load")


def study_metrics(vehicle_type: str) -> tuple[str, ...]:
    """The metrics that a study reports for a vehicle type: the names of ``simulate --json``'s ``rms``
    (RMS values; SI units) and ``coil_energy_J``."""
    names = list(_QUARTER_METRICS)
    if vehicle_type != "quarter":
        names.insert(4, "weighted_seat_acceleration")
        names += ["pitch_acceleration", "weighted_pitch_acceleration"]
        if vehicle_type == "full":
            names += ["roll_acceleration", "weighted_roll_acceleration"]
    return tuple(names) + ("coil_energy_J",)


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _file_hash(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass
class StageRecord:
    """One stage of a run: ``status`` is ``ran``, ``cached`` or ``skipped``; ``seconds`` its wall time."""

    stage: str
    key: str
    status: str
    seconds: float
    note: str = ""

    def to_dict(self) -> dict:
        return {"stage": self.stage, "key": self.key, "status": self.status, "seconds": round(self.seconds, 3),
                "note": self.note}


@dataclass
class StudyResult:
    """What :func:`run_study` computed and wrote.

    ``results[road][strategy][metric]`` is ``{"mean", "ci95", "n"}`` (``ci95`` None for a single run);
    ``hinf`` the :class:`~msrubber.scenario.GainChoice` as a mapping (None when no strategy needs a
    gain); ``stages`` the log; ``outputs`` the files written.
    """

    study: Study
    parameters: MSRubberParameters
    fit: dict | None
    hinf: dict | None
    results: dict
    stages: list = field(default_factory=list)
    out_dir: Path | None = None
    outputs: dict = field(default_factory=dict)
    device: dict | None = None  #: the MR damper's fit (``[device]``), as :meth:`RecordFitResult.to_dict`

    def to_dict(self) -> dict:
        """The ``study run --json`` object: parameters, hinf ``{gamma, K, ...}``, results, report, stages."""
        return {"study": self.study.name,
                "parameters": {k: v for k, v in self.parameters.to_dict().items() if k not in ("source", "calibration")},
                "hinf": self.hinf, "results": self.results,
                "report": str(self.outputs.get("report")) if self.outputs.get("report") else None,
                "stages": [s.to_dict() for s in self.stages],
                **({"device": {"parameters": self.device["parameters"],
                               "relative_rms_error": self.device["relative_rms_error"]}}
                   if self.device is not None else {})}

    def summary(self) -> str:
        """A few lines for the terminal: the stages and, per road, each strategy's first metrics."""
        lines = [f"study {self.study.name}: " + ", ".join(f"{s.stage} {s.status}" for s in self.stages)]
        if self.hinf is not None and self.hinf.get("gamma") is not None:
            lines.append(f"  H-infinity: gamma {self.hinf['gamma']:.5g}, K = {self.hinf['K']}")
        for road, per in self.results.items():
            lines.append(f"  {road}:")
            for s, mt in per.items():
                lines.append(f"    {s:20s} " + "  ".join(f"{m} {mt[m]['mean']:.4g}" for m in
                                                       ("body_acceleration", "suspension_deflection", "tire_deflection")))
        if self.outputs.get("report"):
            lines.append(f"wrote {self.outputs['report']}")
        return "\n".join(lines)


class _Cache:
    """Stage results in ``OUT/.cache``, written at once (they survive an interrupted command)."""

    def __init__(self, out: Path, force: bool):
        self.dir = out / ".cache"
        self.force = force
        self._fresh: set[Path] = set()  # folders emptied by this run (with force)

    def path(self, stage: str, key: str, suffix: str = ".json") -> Path:
        return self.dir / f"{stage}-{key}{suffix}"

    def get(self, stage: str, key: str):
        p = self.path(stage, key)
        if self.force or not p.is_file():
            return None
        try:
            return read_json(p, "cache entry", InputError)
        except InputError:
            return None  # a damaged entry is computed again

    def put(self, stage: str, key: str, value) -> None:
        with immediate_outputs():
            atomic_write_text(self.path(stage, key), json.dumps(value, indent=1) + "\n")

    def folder(self, stage: str, key: str) -> Path:
        d = self.dir / f"{stage}-{key}"
        if self.force and d not in self._fresh and d.exists():
            shutil.rmtree(d)
        self._fresh.add(d)
        with immediate_outputs():
            return ensure_dir(d)


def _say(progress):
    return progress or (lambda msg: None)


# ------------------------------------------------------------------------------------- stages
def _records_geometry(study: Study, vehicle):
    """The device that converts the study's rig records to the material: ``[material.geometry]``, else the
    vehicle's device (every corner's must then be the same)."""

    if study.geometry is not None:
        return load_device(study.geometry)
    devices = load_vehicle(vehicle).devices
    first = devices[0]
    geometry = lambda d: (d.layers, d.stacks, d.layer_thickness, d.layer_area)  # noqa: E731
    if any(geometry(d) != geometry(first) for d in devices[1:]):
        raise InputError(f"{study.origin}: the vehicle's devices differ in their geometry; give [material.geometry] "
                         "(the device the records were measured on)")
    return first


def _records_stage(study: Study, vehicle, cache: _Cache, say):
    """``[material] records``: the MS-rubber model fitted to rig records in material units (the device's
    geometry; currents converted by the actuator's tesla_per_ampere)."""
    t0 = time.perf_counter()
    dev = _records_geometry(study, vehicle)
    tpa = study.actuator["tesla_per_ampere"]
    names = ", ".join(Path(p).name for p in study.material_records)
    key = _hash({"records": [_file_hash(p) for p in study.material_records],
                 "validate": [_file_hash(p) for p in study.material_validate], "fit": study.fit,
                 "geometry": [dev.layers, dev.stacks, dev.layer_thickness, dev.layer_area], "tesla_per_ampere": tpa,
                 "version": __version__})
    hit = cache.get("material", key)
    if hit is not None:
        say(f"material: the fit of the records {names} from the cache")
        return (MSRubberParameters.from_dict(hit["parameters"]), hit["fit"],
                StageRecord("material", key, "cached", time.perf_counter() - t0, names))
    say(f"material: fitting the MS-rubber model to {len(study.material_records)} rig records ...")
    frame = Frame("material", dev.strain_per_deflection, dev.force_per_stress, tpa)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit_records([read_record_csv(p) for p in study.material_records], "msrubber", frame=frame,
                          validate=[read_record_csv(p) for p in study.material_validate],
                          n_maxwell=study.fit["n_maxwell"], starts=study.fit["starts"], seed=study.fit["seed"])
    params = res.material_parameters()
    fit = {**res.to_dict(), "kind": "records",
           "report_markdown": f"# Fit of rig records\n\n```\n{res.summary()}```\n"}
    cache.put("material", key, {"parameters": params.to_dict(), "fit": fit})
    say(f"    relative RMS force error {100 * res.relative_rms_error['overall']:.2f} % (overall)")
    return params, fit, StageRecord("material", key, "ran", time.perf_counter() - t0, names)


def _device_stage(study: Study, vehicle, cache: _Cache, say) -> tuple[dict, dict, StageRecord]:
    """``[device]``: an MR damper (Bouc-Wen) fitted to the rig records in force units, put at every corner of
    the vehicle. Returns the vehicle's mapping with the damper inline, the fit, and the stage's record."""
    t0 = time.perf_counter()
    d = study.device
    names = ", ".join(Path(p).name for p in d["records"])
    opts = {k: v for k, v in d.items() if k not in ("records", "validate")}
    key = _hash({"device": opts, "records": [_file_hash(p) for p in d["records"]],
                 "validate": [_file_hash(p) for p in d["validate"]], "version": __version__})
    records = [read_record_csv(p) for p in d["records"]]
    if any(r.excitation_kind != "current_A" for r in records):
        raise InputError(f"{study.origin}: device.records: an MR damper's records give the coil current (current_A)")
    hit = cache.get("device", key)
    if hit is not None:
        say(f"device: the fit of the damper's records {names} from the cache")
        params, fit, status = BoucWenParameters.from_dict(hit["parameters"]), hit["fit"], "cached"
    else:
        say(f"device: fitting the Bouc-Wen MR damper to {len(records)} rig records ...")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            res = fit_records(records, "bouc-wen", frame=Frame("force"),
                              validate=[read_record_csv(p) for p in d["validate"]], starts=d["fit"]["starts"],
                              seed=d["fit"]["seed"], max_substep=d["max_substep"])
        params = res.bouc_wen_parameters()
        fit = {**res.to_dict(), "kind": "device-records",
               "report_markdown": f"# Fit of the MR damper's rig records\n\n```\n{res.summary()}```\n"}
        cache.put("device", key, {"parameters": params.to_dict(), "fit": fit})
        say(f"    relative RMS force error {100 * res.relative_rms_error['overall']:.2f} % (overall)")
        status = "ran"
    top = d["command_max"] if d["command_max"] is not None else max(float(np.max(np.abs(r.excitation))) for r in records)
    device = {"type": "mr-damper", "parameters": params.to_dict(), "command_max": top,
              **{k: d[k] for k in ("parallel_stiffness", "damping", "max_substep", "coil_resistance")}}
    spec = vehicle if isinstance(vehicle, dict) else builtin_vehicle_spec(vehicle)
    return with_devices(spec, device), fit, StageRecord("device", key, status, time.perf_counter() - t0, names)


def _material_stage(study: Study, cache: _Cache, say, vehicle="quarter") -> tuple[MSRubberParameters, dict | None,
                                                                                  StageRecord]:
    t0 = time.perf_counter()
    if study.material_records:
        return _records_stage(study, vehicle, cache, say)
    if study.material_data is None:
        params = resolve_parameters(study.material_params)
        if not params.G:
            raise InputError(f"material.params = {study.material_params!r}: the vehicle simulations need a Maxwell "
                             "parameter set (a fractional one has no time-domain kernel here)")
        key = _hash({"params": params.to_dict()})
        name = study.material_params if study.material_params in available_parameter_sets() else Path(
            study.material_params).name
        return params, None, StageRecord("material", key, "loaded", time.perf_counter() - t0, name)
    key = _hash({"data": _file_hash(study.material_data), "fit": study.fit, "version": __version__})
    hit = cache.get("material", key)
    if hit is not None:
        say(f"material: the fit of {Path(study.material_data).name} from the cache")
        return (MSRubberParameters.from_dict(hit["parameters"]), hit["fit"],
                StageRecord("material", key, "cached", time.perf_counter() - t0, Path(study.material_data).name))

    say(f"material: fitting {Path(study.material_data).name} ...")
    data = read_modulus_csv(study.material_data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit_msrubber_least_squares(data, study.fit["n_maxwell"], starts=study.fit["starts"],
                                         seed=study.fit["seed"], weighting=study.fit["weighting"],
                                         joint=study.fit["joint"], staging=study.fit["staging"])
    fit = {**res.to_dict(), "report_markdown": res.report_markdown()}
    cache.put("material", key, {"parameters": res.parameters.to_dict(), "fit": fit})
    last = list(res.relative_error_percent)[-1]
    say(f"    relative error {res.relative_error_percent[last]:.3f} % ({last})")
    return res.parameters, fit, StageRecord("material", key, "ran", time.perf_counter() - t0,
                                            Path(study.material_data).name)


def _vehicle_spec(study: Study):
    """The vehicle as a job value: a built-in name, or the file's mapping with its MR dampers' parameter
    files inline (hashed by content)."""
    return vehicle_job_value(study.vehicle)


def _hinf_stage(study: Study, vehicle, cache: _Cache, say) -> tuple[dict | None, StageRecord]:
    t0 = time.perf_counter()
    if not uses_hinf_gain(study.strategies):
        return None, StageRecord("hinf", "", "skipped", 0.0, "no strategy uses the H-infinity gain")
    key = _hash({"vehicle": vehicle, "gain": study.gain, "alpha": study.alpha, "beta": study.beta,
                 "measure": list(study.measure), "seed": study.hinf_seed, "version": __version__})
    hit = cache.get("hinf", key)
    if hit is not None:
        say("hinf: the design from the cache")
        return hit, StageRecord("hinf", key, "cached", time.perf_counter() - t0)
    what = "designing" if study.gain in ("design", "decentralised", "lmi") else "checking the given gain on"
    say(f"hinf: {what} the static output feedback for alpha = {study.alpha:g}, beta = {study.beta:g} ...")
    choice: GainChoice = design_gain(vehicle, study.gain, alpha=study.alpha, beta=study.beta, measure=study.measure,
                                     seed=study.hinf_seed)
    out = choice.to_dict()
    cache.put("hinf", key, out)
    gamma = "unstable" if out["gamma"] is None else f"{out['gamma']:.5g}"
    say(f"    gamma {gamma}, K = {np.round(np.asarray(choice.K, dtype=float), 1).tolist()}")
    return out, StageRecord("hinf", key, "ran", time.perf_counter() - t0)


def _road_key(study: Study, road: RoadSpec, params: MSRubberParameters, vehicle, K, lqr) -> str:
    spec = road.to_dict()
    spec.pop("name")
    for f in ("file", "right_file"):
        if spec[f] is not None:
            spec[f] = _file_hash(spec[f])
    return _hash({"road": spec, "params": params.to_dict(), "vehicle": vehicle, "K": K, "lqr": lqr,
                  "strategies": list(study.strategies), "field": list(study.field_range_T),
                  "force_mode": study.force_mode, "inverse": study.inverse_method, "measure": list(study.measure),
                  "actuator": study.actuator, "seat": list(study.seat), "version": __version__,
                  **({"constants": study.constants} if study.constants else {})})


def _stat(values) -> dict:
    return {"mean": float(values), "ci95": None, "n": 1}


def _single_road(study, road, params, vehicle, model, setup, key, cache, say, metrics) -> tuple[dict, Path, str]:
    """A deterministic road (the bump, a file, one random realisation): every strategy once."""
    folder = cache.folder("road", key)
    todo = [s for s in study.strategies if not (folder / f"{s}.json").is_file() or not (folder / f"{s}.csv").is_file()]
    status = "cached" if not todo else "ran"
    if todo:
        left, right, speed = build_road(road, model)
        say(f"road {road.name}: {len(todo)} simulation(s) on {left.description} ...")

        def done(s, res):
            with immediate_outputs():
                res.to_csv(folder / f"{s}.csv")
                atomic_write_text(folder / f"{s}.json", json.dumps(res.to_dict(), default=float) + "\n")

        material = MSRubber(params)
        for s in todo:  # each strategy with its tuned constants (control.constants), if any
            st = strategy_setup(s, study.constants[s], setup, vehicle) if study.constants.get(s) else setup
            run_strategies((s,), left, material=material, vehicle=model if model is not None else "quarter", setup=st,
                           speed=speed, right=right, done=done)
    else:
        say(f"road {road.name}: from the cache")
    per = {}
    for s in study.strategies:
        d = read_json(folder / f"{s}.json", "cache entry", InputError)
        flat = {**d["rms"], "coil_energy_J": d["coil_energy_J"]}
        per[s] = {m: _stat(flat[m]) for m in metrics if m in flat}
    return per, folder, status


def _mc_road(study, road, params, vehicle, model, K, lqr, key, cache, say, metrics, workers, scheduler,
             progress_bars) -> tuple[dict, Path, str]:

    folder = cache.folder("road", key)
    status = "cached" if (folder / "summary.json").is_file() and not cache.force else "ran"
    p = params.to_dict()
    cfg = MonteCarloConfig(strategies=tuple(study.strategies), realizations=road.realizations,
                           speed_kmh=road.speed_kmh or 60.0, gq=road.gq, duration=road.duration or 5.0, dt=road.dt,
                           seed=road.seed, K=K if K is not None else (0.0, 0.0), force_mode=study.force_mode,
                           inverse_method=study.inverse_method, B_lower=study.field_range_T[0],
                           B_upper=study.field_range_T[1], tau_B=study.actuator["tau_B"],
                           slew_rate=study.actuator["slew_rate"], resistance=study.actuator["resistance"],
                           tesla_per_ampere=study.actuator["tesla_per_ampere"], lqr_K=lqr, vehicle=vehicle,
                           tracks=road.tracks, seat=tuple(study.seat), measure=tuple(study.measure),
                           constants=study.constants,
                           params={k: v for k, v in p.items() if k not in ("source", "calibration")})
    say(f"road {road.name}: Monte Carlo over {road.realizations} realisations"
        + (" (from the cache)" if status == "cached" else " ..."))
    with immediate_outputs():
        res = run_montecarlo(cfg, workers=workers, scheduler=scheduler, out_dir=folder, progress=progress_bars)
    per = {s: {m: {"mean": d[m]["mean"], "ci95": list(d[m]["ci95"]), "n": len(res.per_realisation)}
               for m in metrics if m in d} for s, d in res.summary.items()}
    return per, folder, status


# ------------------------------------------------------------------------------------- the run
def run_study(study: Study | str | Path, out_dir=None, *, workers: int | None = 1, scheduler: str | None = None,
              force: bool = False, progress: Callable[[str], None] | None = None,
              progress_bars: bool = False) -> StudyResult:
    """Run a study (a :class:`Study` or a study file's path) and write its outputs to ``out_dir``
    (default ``<name>-out``): ``report.md``, ``parameters.json``, ``hinf.json``, ``results.csv``
    (``road, strategy, metric, mean, ci95_low, ci95_high, n``), ``stages.json``, ``study.toml`` (the
    file as run), and per road ``roads/<name>/`` (time series or realisations, and a figure).

    ``workers``/``scheduler`` run the Monte Carlo roads on local processes or a Dask cluster;
    ``force`` ignores the cache; ``progress`` receives one line per stage.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    say = _say(progress)
    out = Path(out_dir if out_dir is not None else f"{study.name}-out")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} is a file, not a folder")
    cache = _Cache(out, force)
    stages = []

    vehicle = _vehicle_spec(study)
    device_fit = None
    if study.device is not None:
        vehicle, device_fit, rec = _device_stage(study, vehicle, cache, say)
        stages.append(rec)
    params, fit, rec = _material_stage(study, cache, say, vehicle)
    stages.append(rec)
    model = None
    vtype = "quarter"
    if not is_paper_car(vehicle):
        model = load_vehicle(vehicle)
        vtype = model.type
    hinf, rec = _hinf_stage(study, vehicle if model is None else model, cache, say)
    stages.append(rec)
    K = None if hinf is None else hinf["K"]
    if hinf is not None and hinf["gamma"] is None:
        raise InputError(f"control.gain = {json.dumps(study.gain)}: the gain does not stabilise the design plant "
                         f"of the {vtype} car (closed-loop H-infinity norm infinite)")
    lqr = None
    if "lqr" in study.strategies:
        g = lqr_gain_for(vehicle if model is None else model, study.alpha, study.beta)
        lqr = np.asarray(g, dtype=float).tolist()
    metrics = study_metrics(vtype)
    actuator = FieldActuator(**study.actuator)
    setup = ControlSetup(K=K if K is not None else (0.0, 0.0), lqr_K=lqr, field_range_T=study.field_range_T,
                         force_mode=study.force_mode, inverse_method=study.inverse_method, measure=study.measure,
                         actuator=actuator, seat=study.seat)
    results, folders = {}, {}
    for road in study.roads:
        t0 = time.perf_counter()
        key = _road_key(study, road, params, vehicle, K, lqr)
        if road.kind == "random" and road.realizations > 1:
            per, folder, status = _mc_road(study, road, params, vehicle, model, K, lqr, key, cache, say, metrics,
                                           workers, scheduler, progress_bars)
        else:
            per, folder, status = _single_road(study, road, params, vehicle, model, setup, key, cache, say, metrics)
        results[road.name], folders[road.name] = per, folder
        stages.append(StageRecord(f"road:{road.name}", key, status, time.perf_counter() - t0))
    res = StudyResult(study, params, fit, hinf, results, stages, out, device=device_fit)
    say("report: writing ...")
    res.outputs = _write(res, folders, vtype)
    return res


# ------------------------------------------------------------------------------------- outputs
def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.4g}"


def _copy(src: Path, dst: Path) -> None:
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)


def _road_outputs(res: StudyResult, road: RoadSpec, folder: Path, d: Path) -> str:
    """Copy a road's files from the cache to ``roads/<name>/`` and draw its figure; the figure's path."""
    rd = d / "roads" / road.name
    if road.kind == "random" and road.realizations > 1:
        for f in ("realizations.csv", "summary.json", "boxplots.png"):
            if (folder / f).is_file():
                _copy(folder / f, rd / f)
        return f"roads/{road.name}/boxplots.png"
    series = {}
    for s in res.study.strategies:
        _copy(folder / f"{s}.csv", rd / f"{s}.csv")
        _copy(folder / f"{s}.json", rd / f"{s}.json")
        with open(folder / f"{s}.csv", encoding="utf-8") as fh:
            header = fh.readline().strip().split(",")
        drawn = tuple(c for c in header if c == "time_s" or c.startswith(
            ("body_acceleration_m_s2", "suspension_deflection_m", "tire_deflection_m")))
        series[s] = read_csv_columns(folder / f"{s}.csv", drawn)
    from ..plotting.simulation import plot_series

    plot_series(series, rd / "responses.png", title=f"{res.study.name}: {road.name} ({road.kind})")
    return f"roads/{road.name}/responses.png"


def _write(res: StudyResult, folders: dict, vtype: str) -> dict:
    study = res.study
    d = ensure_dir(res.out_dir)
    outputs = {}
    p = d / "parameters.json"
    atomic_write_text(p, json.dumps(res.parameters.to_dict(), indent=2) + "\n")
    outputs["parameters"] = p
    p = d / "hinf.json"
    atomic_write_text(p, json.dumps(res.hinf, indent=2) + "\n")
    outputs["hinf"] = p
    rows = ["road,strategy,metric,mean,ci95_low,ci95_high,n"]
    for road, per in res.results.items():
        for s, mt in per.items():
            for m, v in mt.items():
                lo, hi = (v["ci95"] if v["ci95"] is not None else ("", ""))
                rows.append(f"{road},{s},{m},{v['mean']!r},{lo!r},{hi!r},{v['n']}".replace("'", ""))
    p = d / "results.csv"
    atomic_write_text(p, "\n".join(rows) + "\n")
    outputs["results"] = p
    p = d / "study.toml"
    atomic_write_text(p, study.text)
    outputs["study"] = p
    p = d / "stages.json"
    atomic_write_text(p, json.dumps([s.to_dict() for s in res.stages], indent=2) + "\n")
    outputs["stages"] = p
    figures = {r.name: _road_outputs(res, r, folders[r.name], d) for r in study.roads}
    if res.fit is not None:
        atomic_write_text(d / "fit.md", res.fit["report_markdown"])
        outputs["fit_report"] = d / "fit.md"
    if res.device is not None:
        atomic_write_text(d / "device_fit.md", res.device["report_markdown"])
        atomic_write_text(d / "device.json", json.dumps({k: v for k, v in res.device.items()
                                                         if k != "report_markdown"}, indent=2) + "\n")
        outputs["device_fit_report"] = d / "device_fit.md"
        outputs["device"] = d / "device.json"
    p = d / "report.md"
    atomic_write_text(p, _report(res, figures, vtype))
    outputs["report"] = p
    return outputs


def _report(res: StudyResult, figures: dict, vtype: str) -> str:
    st = res.study
    L = [f"# Study {st.name}", ""]
    if st.description:
        L += [st.description, ""]
    L += [f"msrubber {__version__}; study file `{Path(st.origin).name}` (copied as `study.toml`). Every number "
          "below comes from this run or its cache (`stages.json`).", "", "## Material", ""]
    if res.device is not None:
        e = res.device["relative_rms_error"]
        L.append(f"The devices are an MR damper (Bouc-Wen, Spencer et al. 1997) fitted to the rig records "
                 f"{', '.join(Path(p).name for p in st.device['records'])} (relative RMS force error "
                 f"{_fmt(100 * e['overall'])} % overall; `device_fit.md`, `device.json`), at every corner.")
    if res.fit is not None and res.fit.get("kind") == "records":
        e = res.fit["relative_rms_error"]
        L.append(f"Fitted to {len(e['records'])} rig records ({', '.join(f'`{n}`' for n in e['records'])}; relative RMS "
                 f"force error {_fmt(100 * e['overall'])} % overall; the fit report is `fit.md`).")
    elif res.fit is not None:
        err = res.fit.get("relative_error_percent", {})
        L.append(f"Fitted to `{Path(st.material_data).name}` ({res.fit.get('n_points')} points; joint relative error "
                 f"{_fmt(err.get('joint'))} %; the fit report is `fit.md`).")
    else:
        L.append(f"Parameter set `{res.stages[0].note}` ({res.parameters.source or 'no source given'}).")
    L += ["", "| parameter | value |", "|---|---|"]
    L += [f"| {k} | {v:.6g} |" for k, v in res.parameters.to_dict().items() if isinstance(v, (int, float))]
    L += ["", "## Vehicle and control", "",
          f"- vehicle: {st.vehicle if st.vehicle in BUILTIN_VEHICLES else Path(st.vehicle).name} "
          f"({vtype} car)",
          f"- strategies: {', '.join(st.strategies)}",
          f"- field range: [{st.field_range_T[0]:g}, {st.field_range_T[1]:g}] T (passive-off at the lower bound); "
          f"force mode {st.force_mode}, inverse model {st.inverse_method}",
          f"- actuator: tau_B {st.actuator['tau_B']:g} s, slew rate {st.actuator['slew_rate']:g} T/s (0: none)"]
    for s, values in st.constants.items():
        L.append(f"- {s}: tuned constants " + ", ".join(f"{k} = {v:g}" for k, v in values.items()))
    if res.hinf is not None:
        h = res.hinf
        gamma = "inf (unstable)" if h["gamma"] is None else f"{h['gamma']:.6g}"
        L.append(f"- H-infinity gain ({h['gain'] if isinstance(h['gain'], str) else 'given'}; alpha {h['alpha']:g}, "
                 f"beta {h['beta']:g}, measuring {', '.join(h['measure'])}): gamma = {gamma}, K = "
                 f"{np.round(np.asarray(h['K'], dtype=float), 2).tolist()}")
    L += ["", "## Results", "", "RMS values in SI units (m/s², m, dynamic tire load relative to the static load) and "
          "the coil energy [J]. A random road with several realisations gives the mean over the same road "
          "realisations for every strategy and its 95 % interval (t distribution); a single road gives one value.", ""]
    for road in st.roads:
        per = res.results[road.name]
        metrics = list(next(iter(per.values())))
        what = (f"{road.realizations} realisations, Gq(n0) = {road.gq:g} m³" if road.kind == "random"
                and road.realizations > 1 else road.kind)
        L += [f"### {road.name} ({what}, {road.speed_kmh or '-'} km/h)", "",
              "| strategy | " + " | ".join(metrics) + " |", "|---|" + "---|" * len(metrics)]
        best = {m: min(per[s][m]["mean"] for s in per) for m in metrics}
        for s, mt in per.items():
            cells = []
            for m in metrics:
                v = mt[m]
                txt = _fmt(v["mean"])
                if v["ci95"] is not None:
                    txt += f" [{_fmt(v['ci95'][0])}, {_fmt(v['ci95'][1])}]"
                cells.append(f"**{txt}**" if v["mean"] == best[m] else txt)
            L.append(f"| {s} | " + " | ".join(cells) + " |")
        L += ["", f"![{road.name}]({figures[road.name]})", ""]
    L += ["## Stages", "", "| stage | status | seconds | key |", "|---|---|---|---|"]
    L += [f"| {s.stage} | {s.status} | {s.seconds:.2f} | {s.key} |" for s in res.stages]
    return "\n".join(L) + "\n"
