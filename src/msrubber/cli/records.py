"""``msrubber records`` and ``fit-records``: test-rig records and their identification."""

from __future__ import annotations

import json

import click
import numpy as np

from ._base import (
    SEED, TAU_B, TESLA_PER_AMPERE, Quantity, _emit_json, _jsonable, _ms_rubber_device, _out_dir, _out_file,
    _quiet_option, cli,
)


@cli.group()
def records():
    """Test-rig records: force and displacement time series at a field or coil current (CSV).

    `records import` converts a rig's raw files (the UTFSM MR-damper format) into the records format,
    `records check` validates records and summarises them. The format: docs/data-format.md.
    """


@records.command("import")
@click.argument("raw", nargs=-1, required=True, type=click.Path(dir_okay=False), metavar="RAW.txt ...")
@click.option("--format", "fmt", type=click.Choice(["utfsm"]), default="utfsm", show_default=True,
              help="utfsm: whitespace columns time [s], displacement [mm], velocity [mm/s], force [N]; the current "
                   "in the file name (<amplitude>mm<frequency>Hz<current>A.txt, x for the decimal point).")
@click.option("--current-a", type=Quantity("A", low=0.0, high=100.0), default=None,
              help="Coil current [A] of every file (default: from each file's name).")
@click.option("--out-dir", type=click.Path(file_okay=False), callback=_out_dir, required=True,
              help="Folder for the records, one <name>.csv per raw file.")
@click.option("--json", "as_json", is_flag=True, help="Print {records: [{source, file, samples, ...}]}.")
@_quiet_option
def records_import(raw, fmt, current_a, out_dir, as_json, quiet):
    """Convert raw rig files into records (time_s, displacement_m, force_N, current_A)."""
    from pathlib import Path

    from .._io import ensure_dir
    from ..identification.records import import_utfsm

    stems = [Path(r).stem for r in raw]
    dup = sorted({s for s in stems if stems.count(s) > 1})
    if dup:
        raise click.UsageError(f"two raw files would both become {dup[0]}.csv")
    recs = [import_utfsm(r, current_A=current_a) for r in raw]  # every file is read before any is written
    folder = ensure_dir(out_dir)
    out = []
    for r, stem in zip(recs, stems):
        target = folder / f"{stem}.csv"
        r.to_csv(target)
        out.append({**r.to_dict(), "file": str(target)})
        if not quiet and not as_json:
            click.echo(f"wrote {target}: {r.summary()}", err=True)
    if as_json:
        _emit_json({"records": out})


@records.command("check")
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False), metavar="FILE.csv ...")
@click.option("--json", "as_json", is_flag=True, help="Print {records: [{source, samples, dt_s, ...}]}.")
def records_check(files, as_json):
    """Validate records (an error names the file, the column and the value) and summarise each."""
    from ..identification.records import read_record_csv

    recs = [read_record_csv(f) for f in files]
    if as_json:
        _emit_json({"records": [r.to_dict() for r in recs]})
        return
    for r in recs:
        click.echo(r.summary())


def _held(ctx, param, values):
    """``NAME=VALUE`` pairs of --fix as a mapping (each value a finite number)."""
    out = {}
    for item in values:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip():
            raise click.BadParameter(f"{item!r} is not NAME=VALUE", ctx=ctx, param=param)
        try:
            v = float(raw)
        except ValueError:
            raise click.BadParameter(f"{raw[:40]!r} is not a number (in {item!r})", ctx=ctx, param=param) from None
        if not np.isfinite(v):
            raise click.BadParameter(f"{item!r}: the value is not finite", ctx=ctx, param=param)
        out[name.strip()] = v
    return out


@cli.command("fit-records")
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False), metavar="FILE.csv ...")
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, required=True,
              help="Parameter file to write (JSON; the --json object, with the parameters under 'parameters'). "
                   "An MS-rubber fit in material units is a --params file of simulate, hinf and the rest.")
@click.option("--model", type=click.Choice(["msrubber", "bouc-wen"]), default="msrubber", show_default=True,
              help="msrubber: elastic + Maxwell + Berg friction with the tanh^2 field law (Wang et al. 2021); "
                   "bouc-wen: the MR-damper model of Spencer et al. (1997).")
@click.option("--units", type=click.Choice(["material", "force"]), default=None,
              help="material: strain and Pa (needs records in strain/stress_Pa or a geometry); force: m and N. "
                   "Default: material for msrubber, force for bouc-wen.")
@click.option("--device", "device_file", type=click.Path(dir_okay=False), default=None,
              help="The device's geometry: a JSON object with layers, stacks, layer_thickness [m], layer_area "
                   "[m^2] (a vehicle file's device), or a quarter-car vehicle file.")
@click.option("--layers", type=click.IntRange(1, 10_000), default=None, help="Geometry: MS-rubber layers in all.")
@click.option("--stacks", type=click.IntRange(1, 10_000), default=None, help="Geometry: parallel stacks.")
@click.option("--layer-thickness", type=Quantity("m", 0.0, 1.0, low_open=True), default=None,
              help="Geometry: thickness of one layer [m].")
@click.option("--layer-area", type=Quantity("m^2", 0.0, 10.0, low_open=True), default=None,
              help="Geometry: sheared area of one layer [m^2].")
@click.option("--tesla-per-ampere", type=TESLA_PER_AMPERE, default=None,
              help="Converts a current_A column into the field [T]. Without it the MS-rubber field law takes the "
                   "current in place of the field (B_s in A).")
@click.option("--validate", "validate", multiple=True, type=click.Path(dir_okay=False), metavar="FILE.csv",
              help="A record only predicted with the fitted parameters, reported apart (repeatable).")
@click.option("--n-maxwell", type=click.IntRange(0, 6), default=2, show_default=True,
              help="Maxwell elements of the MS-rubber model.")
@click.option("--fix", "fixed", multiple=True, callback=_held, metavar="NAME=VALUE",
              help="Hold a parameter at a value (repeatable). Bouc-Wen holds A=301 and n=2 unless given.")
@click.option("--tau-b", "tau_b", type=TAU_B, default=None,
              help="Hold the actuator's lag at this value [s]. Default: identified if a record switches its current "
                   "or field, else 0.")
@click.option("--starts", type=click.IntRange(1, 1000), default=8, show_default=True,
              help="Starts of the least squares (one from the records' scales, the rest a scrambled Halton set).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the starts.")
@click.option("--max-substep", type=Quantity("s", 1e-7, 1.0), default=1e-3, show_default=True,
              help="Bouc-Wen: the largest integration substep [s].")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Threads that simulate the records of an evaluation.")
@click.option("--plot-dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for loops_<record>.png (measured and model force against displacement and velocity).")
@click.option("--json", "as_json", is_flag=True,
              help="Print {model, units, parameters, ci95, relative_rms_error {overall, records}, "
                   "validation_relative_rms_error, warnings, ...}.")
@_quiet_option
def fit_records_cmd(files, out, model, units, device_file, layers, stacks, layer_thickness, layer_area,
                    tesla_per_ampere, validate, n_maxwell, fixed, tau_b, starts, seed, max_substep, workers,
                    plot_dir, as_json, quiet):
    """Identify a device from test-rig records (time, displacement or strain, force or stress, current or
    field; docs/data-format.md): the model is simulated over each record and the force residual minimised.
    The relative RMS error of a record is RMS(model - measured) / RMS(measured) over the whole record.
    """
    import warnings as _warnings

    from .._io import atomic_write_text
    from ..identification.fit import IdentifiabilityWarning
    from ..identification.records import read_record_csv
    from ..identification.rig_fit import Frame, fit_records
    from ..vehicle.model import load_device

    geometry = (layers, stacks, layer_thickness, layer_area)
    if device_file is not None and any(g is not None for g in geometry):
        raise click.UsageError("give the geometry either as --device or as --layers/--stacks/--layer-thickness/"
                               "--layer-area, not both")
    device = None
    if device_file is not None:
        device = _ms_rubber_device(device_file, "fit-records converts records with an MS-rubber device's geometry")
    elif any(g is not None for g in geometry):
        if any(g is None for g in geometry):
            raise click.UsageError("a geometry needs all of --layers, --stacks, --layer-thickness, --layer-area")
        device = load_device({"layers": layers, "stacks": stacks, "layer_thickness": layer_thickness,
                              "layer_area": layer_area})
    units = units or ("material" if model == "msrubber" else "force")
    frame = Frame(units, device.strain_per_deflection if device else None, device.force_per_stress if device else None,
                  tesla_per_ampere)
    recs = [read_record_csv(f) for f in files]
    checks = [read_record_csv(f) for f in validate]
    names = [r.source for r in [*recs, *checks]]
    from pathlib import Path

    base = [Path(n).name for n in names]
    dup = sorted({b for b in base if base.count(b) > 1})
    if dup:
        raise click.UsageError(f"two records are both named {dup[0]}; the results are keyed by file name")
    say = (lambda m: None) if (quiet or as_json) else (lambda m: click.echo(m, err=True))
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit_records(recs, model, frame=frame, validate=checks, n_maxwell=n_maxwell, fixed=fixed, tau_b=tau_b,
                          starts=starts, seed=seed, max_substep=max_substep, workers=workers, progress=say)
    doc = _jsonable(res.to_dict())
    atomic_write_text(out, json.dumps(doc, indent=2, allow_nan=False) + "\n")
    if plot_dir:
        res.plot(plot_dir)
    for w in res.warnings:
        click.echo(f"msrubber: warning: {w}", err=True)
    if as_json:
        _emit_json(doc)
        return
    click.echo(res.summary(warnings=False), nl=False)
