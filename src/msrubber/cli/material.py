"""``msrubber modulus``, ``synth-data``, ``fit``, ``inverse-check`` and ``inverse``: the material and its inverse
model."""

from __future__ import annotations

import json

import click
import numpy as np

from ..limits import MAX_FIELD_T, MAX_FREQUENCY_HZ, MAX_STRAIN_AMPLITUDE
from ._base import (
    cli, DURATION, _emit_json, FloatList, _inverse_model_options, _inverse_options, _load_params, _out_dir,
    _out_file, PAPER_FIELDS, PAPER_FREQUENCIES, PAPER_STRAINS, PARAMS_HELP, _positive_int, Quantity, _quiet_option,
    SEED, TIME_STEP,
)


@cli.command()
@click.option("--strain", type=FloatList("", 0.0, MAX_STRAIN_AMPLITUDE, low_open=True), default=None,
              help="Strain amplitude(s) gamma0 [-], > 0, comma-separated. Default: the paper's 0.01,0.02,0.05.")
@click.option("--field", type=FloatList("T", 0.0, MAX_FIELD_T), default=None,
              help="Flux density B [T], >= 0, comma-separated. Default: the paper's 0,0.17,0.34,0.51,0.68,0.83.")
@click.option("--frequency", type=FloatList("Hz", 0.0, MAX_FREQUENCY_HZ, low_open=True), default=None,
              help="Frequency f [Hz], > 0, comma-separated. Default: the paper's 1,2,5,10,...,80.")
@click.option("--params", "params", default=None, metavar="FILE.json|NAME", help=PARAMS_HELP)
@click.option("--model", type=click.Choice(["maxwell", "fractional"]), default="maxwell", show_default=True,
              help="Viscoelastic branch: N parallel Maxwell elements, or the fractional element b*D^a.")
@click.option("--method", type=click.Choice(["frequency", "time"]), default="frequency", show_default=True,
              help="frequency: Eq. (3) with the friction describing function; time: simulation to steady state.")
@click.option("--maxwell-update", type=click.Choice(["exact", "paper"]), default="exact", show_default=True,
              help="Maxwell recursion: exact for piecewise-linear strain, or Eq. (6) as printed (midpoint gain).")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object: keys magnitude_Pa and loss_factor (lists, with the grid, for lists).")
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Write the table as CSV to this file instead of standard output.")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Draw |G*| and loss factor against frequency, one line per field, per strain amplitude (PNG).")
def modulus(strain, field, frequency, params, model, method, maxwell_update, as_json, out, plot):
    """Dynamic shear modulus |G*| [Pa] and loss factor [-] under sinusoidal strain at constant field.

    With one value of each of --strain, --field and --frequency it prints the two numbers; with lists
    (or the defaults, the paper's 3 x 6 x 11 grid) it prints a CSV table with the columns
    strain_amplitude, field_T, frequency_Hz, modulus_Pa, loss_factor.
    """
    from .._io import atomic_write_text
    from ..materials import MSRubber

    p = _load_params(params, model)
    rubber = MSRubber(p, viscoelastic=model, maxwell_update=maxwell_update)
    strains = strain or PAPER_STRAINS
    fields = field or PAPER_FIELDS
    freqs = frequency or PAPER_FREQUENCIES
    g0, B, f = np.meshgrid(np.array(strains), np.array(fields), np.array(freqs), indexing="ij")
    res = rubber.dynamic_modulus(g0.ravel(), B.ravel(), f.ravel(), method=method)
    single = res.magnitude.size == 1
    if plot:
        from ..plotting import plot_modulus

        plot_modulus(rubber, strains, fields, freqs, plot, method=method)
    rows = res.to_rows()
    if as_json:
        if single:
            _emit_json({"magnitude_Pa": rows[0]["modulus_Pa"], "loss_factor": rows[0]["loss_factor"]})
        else:
            _emit_json({
                "strain_amplitude": [r["strain_amplitude"] for r in rows],
                "field_T": [r["field_T"] for r in rows],
                "frequency_Hz": [r["frequency_Hz"] for r in rows],
                "magnitude_Pa": [r["modulus_Pa"] for r in rows],
                "loss_factor": [r["loss_factor"] for r in rows],
            })
        return
    if single and not out:
        click.echo(f"|G*| = {rows[0]['modulus_Pa']:.6g} Pa, loss factor = {rows[0]['loss_factor']:.6g}")
        return
    from ..identification.data import rows_to_csv

    text = rows_to_csv(rows)
    if out:
        atomic_write_text(out, text)
    else:
        click.echo(text, nl=False)


def _data_path(data: str):
    from ..identification import SHIPPED_DATA, shipped_data_path

    return shipped_data_path() if data == SHIPPED_DATA else data


@cli.command("synth-data")
@click.option("--params", "params", default="wang2021-round3", show_default=True, metavar="FILE.json|NAME",
              help="Parameters that generate the data (a JSON file or a built-in set name).")
@click.option("--model", type=click.Choice(["maxwell", "fractional"]), default="maxwell", show_default=True,
              help="Viscoelastic branch of the generating model.")
@click.option("--noise", type=Quantity("", 0.0, 0.5, high_open=True), default=0.02, show_default=True,
              help="Relative standard deviation of the Gaussian noise on |G*| and on the loss factor [-], in [0, 0.5).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the noise (an integer >= 0).")
@click.option("--strain", type=FloatList("", 0.0, MAX_STRAIN_AMPLITUDE, low_open=True), default=None,
              help="Strain amplitudes [-] (default: the paper's 0.01,0.02,0.05).")
@click.option("--field", type=FloatList("T", 0.0, MAX_FIELD_T), default=None,
              help="Fields [T] (default: the paper's six, 0 to 0.83).")
@click.option("--frequency", type=FloatList("Hz", 0.0, MAX_FREQUENCY_HZ, low_open=True), default=None,
              help="Frequencies [Hz] (default: the paper's eleven, 1 to 80).")
@_quiet_option
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, required=True, help="Output CSV (docs/data-format.md).")
def synth_data(params, model, noise, seed, strain, field, frequency, out, quiet):
    """Synthetic rheometer data from any parameters, with seeded noise, to test identifiability."""
    from .._io import atomic_write_text
    from ..identification import PAPER_GRID, rows_to_csv, synthesize_modulus_data

    p = _load_params(params, model)
    strains, fields, freqs = strain or PAPER_GRID[0], field or PAPER_GRID[1], frequency or PAPER_GRID[2]
    data, header = synthesize_modulus_data(p, strains, fields, freqs, noise=noise, seed=seed, viscoelastic=model)
    rows = [{"strain_amplitude": a, "field_T": b, "frequency_Hz": c, "modulus_Pa": d, "loss_factor": e}
            for a, b, c, d, e in zip(data.strain_amplitude, data.field, data.frequency, data.magnitude, data.loss_factor)]
    atomic_write_text(out, rows_to_csv(rows, header_comment=header + f"\nmsrubber synth-data --params {params} "
                                       f"--model {model} --noise {noise} --seed {seed}"))
    if not quiet:
        click.echo(f"wrote {len(rows)} synthetic points to {out}", err=True)


@cli.command()
@click.argument("data", metavar="DATA.csv")
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, required=True,
              help="Parameters JSON to write (only if the fit succeeds; never half-written).")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for figures in the manner of the paper's Figs. 2-5 (PNG) and residuals.csv.")
@click.option("--report", type=click.Path(dir_okay=False), callback=_out_file, default=None, help="Write the fit report (Markdown).")
@click.option("--n-maxwell", default="3", show_default=True,
              help="Number of Maxwell elements, or 'auto' (BIC over 1..5).")
@click.option("--starts", type=click.IntRange(1, 1000), default=8, show_default=True, help="Starts per round.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the random starts.")
@click.option("--weighting", type=click.Choice(["absolute", "relative"]), default="absolute", show_default=True,
              help="absolute: Eq. (4) as printed; relative: residuals divided by |G*_mea|.")
@click.option("--no-joint", is_flag=True, help="Stop after the paper's three rounds (no joint refinement).")
@click.option("--staging", type=click.Choice(["refit", "paper"]), default="refit", show_default=True,
              help="paper: round 2 keeps round 1's friction, as printed; refit: round 2 fits the friction again and "
                   "round 3 fits it with the field parameters (docs/interpretations.md F5).")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: parameters, standard_errors, relative_error_percent (round1, round2, round3, "
                   "joint), ci95, warnings, ...")
def fit(data, out, plot_dir, report, n_maxwell, starts, seed, weighting, no_joint, staging, as_json):
    """Identify the MS-rubber model from rheometer data (|G*| and loss factor over strain amplitude,
    field and frequency; columns in docs/data-format.md). DATA may be 'wang2021-synthetic', the shipped
    synthetic set.
    """
    import warnings as _warnings

    from .._io import atomic_write_text
    from ..identification import IdentifiabilityWarning, fit_msrubber_least_squares, read_modulus_csv

    nmx = n_maxwell if n_maxwell == "auto" else _positive_int(n_maxwell, "--n-maxwell")
    d = read_modulus_csv(_data_path(data))
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = fit_msrubber_least_squares(d, nmx, starts=starts, seed=seed, weighting=weighting, joint=not no_joint,
                                         staging=staging)
    for w in res.warnings:
        click.echo(f"msrubber: warning: {w}", err=True)
    atomic_write_text(out, json.dumps({k: v for k, v in res.parameters.to_dict().items()}, indent=2) + "\n")
    if report:
        atomic_write_text(report, res.report_markdown())
    if plot_dir:
        res.plot(plot_dir)
        from pathlib import Path

        from ..identification import rows_to_csv

        rows = [{"strain_amplitude": a, "field_T": b, "frequency_Hz": c, "residual_real_Pa": r.real,
                 "residual_imag_Pa": r.imag, "relative_residual": abs(r) / abs(g)}
                for a, b, c, r, g in zip(d.strain_amplitude, d.field, d.frequency, res.residuals, d.complex_modulus)]
        atomic_write_text(Path(plot_dir) / "residuals.csv", rows_to_csv(rows, columns=tuple(rows[0])))
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.report_markdown(), nl=False)


@cli.command("inverse-check")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the random strain and field.")
@_inverse_model_options
@click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step [s].")
@click.option("--duration", type=DURATION, default=2.0, show_default=True, help="Length of the signals [s].")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Figure 6 analogue (closed loop, chosen method) as PNG.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: field_rms_error_T, stress_relative_rms_error, fraction_saturated (closed "
                   "loop, chosen method), and every run under 'runs'.")
def inverse_check_cmd(seed, method, params, b_lower, b_upper, tol, n_grid, dt, duration, plot, as_json):
    """The paper's validation of the inverse model (Figure 6), teacher-forced and closed loop.

    A band-limited Gaussian strain (0-25 Hz, RMS 0.03) and field (0-100 Hz, scaled to 0-1.5 T) drive
    the forward model; the inverse model then recovers the field from the target stress, both from the
    true history (teacher-forced) and with its own fields driving the history (closed loop).
    """
    from ..inverse import inverse_check
    from ..materials import MSRubber

    if not duration > 2 * dt:
        raise click.BadParameter(f"duration = {duration!r} must exceed two time steps [s]", param_hint="--duration")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    rubber = MSRubber(_load_params(params, "maxwell"))
    check = inverse_check(rubber, seed=seed, dt=dt, duration=duration, options=opts)
    if plot:
        from ..plotting import plot_inverse_check

        plot_inverse_check(check, plot, method=method)
    out = check.to_dict(method)
    if as_json:
        _emit_json(out)
        return
    click.echo(check.summary(b_upper))


@cli.command("inverse")
@click.option("--input", "input_file", type=click.Path(dir_okay=False), required=True,
              help="CSV with columns time_s [s], strain [-], target_stress_Pa [Pa]; the element starts at rest.")
@click.option("--out", "out_file", type=click.Path(dir_okay=False), callback=_out_file, required=True,
              help="Output CSV: the input columns plus field_T, stress_Pa and saturated (0/1).")
@_inverse_model_options
def inverse_cmd(input_file, out_file, method, params, b_lower, b_upper, tol, n_grid):
    """Fields that produce a target stress history; the history is driven by the fields it finds.

    Row k is the step from row k-1 to row k (dt = time_s[k] - time_s[k-1]; for the first row, the
    step from rest at strain 0 with dt = time_s[1] - time_s[0]).
    """
    from .._io import atomic_write_text
    from ..identification.data import read_csv_columns, rows_to_csv
    from ..inverse import inverse_along_path
    from ..materials import MSRubber

    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    rubber = MSRubber(_load_params(params, "maxwell"))
    cols = read_csv_columns(input_file, ("time_s", "strain", "target_stress_Pa"))
    t = cols["time_s"]
    if t.size < 2:
        raise click.UsageError(f"{input_file}: need at least two rows")
    dts = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    if np.any(dts <= 0):
        k = int(np.argmax(dts <= 0))
        raise click.UsageError(f"{input_file}: time_s must increase strictly (row {k + 1}: {t[k]!r} s)")
    B, s, sat, _ = inverse_along_path(rubber, cols["strain"], cols["target_stress_Pa"], dts, method=method,
                                      options=opts)
    rows = [{"time_s": t[k], "strain": cols["strain"][k], "target_stress_Pa": cols["target_stress_Pa"][k],
             "field_T": B[k], "stress_Pa": s[k], "saturated": int(sat[k])} for k in range(t.size)]
    atomic_write_text(out_file, rows_to_csv(rows, columns=("time_s", "strain", "target_stress_Pa", "field_T", "stress_Pa", "saturated")))
    click.echo(f"{t.size} steps: {int(sat.sum())} saturated ({100 * sat.mean():.2f} %); wrote {out_file}", err=True)
