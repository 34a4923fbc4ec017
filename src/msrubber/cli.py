"""The ``msrubber`` command line: thin wrappers over the public API.

Errors print one line on stderr (``msrubber: error: ...``) and exit with status 2, with no
traceback and no output file left behind.
"""

from __future__ import annotations

import json
import math
import sys
import click
import numpy as np

from .control.laws import LawNames
from .exceptions import MSRubberError
from .parameter_sets import wang2021
from .limits import (
    MAX_FIELD_T, MAX_FREQUENCY_HZ, MAX_REALIZATIONS, MAX_SEED, MAX_SPEED_KMH, MAX_STRAIN_AMPLITUDE, MIN_DT_S,
)

class LawChoice(click.Choice):
    """The strategies of the law table (:data:`msrubber.control.laws.LAWS`), read when an option is parsed or
    shown, so that a law registered after the CLI was imported is offered too."""

    def __init__(self):
        super().__init__(tuple(LawNames()))

    @property
    def choices(self):
        return tuple(LawNames())

    @choices.setter
    def choices(self, value):  # click sets it in __init__; the table is the one source
        pass


PAPER_STRAINS = (0.01, 0.02, 0.05)
PAPER_FIELDS = (0.0, 0.17, 0.34, 0.51, 0.68, 0.83)
PAPER_FREQUENCIES = (1, 2, 5, 10, 20, 30, 40, 50, 60, 70, 80)


def _bounds_text(unit, low, high, low_open, high_open) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    return " and ".join(parts) + (f" {unit}" if unit and unit != "-" else "")


class Quantity(click.ParamType):
    """A finite float with its unit and physical bounds (NaN, inf and out-of-range values are refused)."""

    name = "FLOAT"

    def __init__(self, unit: str, low=None, high=None, low_open=False, high_open=False):
        self.unit, self.low, self.high, self.low_open, self.high_open = unit, low, high, low_open, high_open

    def check(self, v: float, raw, param, ctx) -> float:
        if not np.isfinite(v):
            self.fail(f"{raw!r} is not a finite number", param, ctx)
        if (self.low is not None and (v < self.low or (self.low_open and v == self.low))) or \
                (self.high is not None and (v > self.high or (self.high_open and v == self.high))):
            self.fail(f"{v!r} must be {_bounds_text(self.unit, self.low, self.high, self.low_open, self.high_open)}",
                      param, ctx)
        return v

    def convert(self, value, param, ctx):
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            self.fail(f"{str(value)[:40]!r} is not a number", param, ctx)
        return self.check(v, value, param, ctx)


class FloatList(Quantity):
    """A comma-separated list of finite floats within bounds, e.g. ``0.01,0.02,0.05``."""

    name = "LIST"

    def __init__(self, unit: str = "", low=None, high=None, low_open=False, high_open=False):
        super().__init__(unit, low, high, low_open, high_open)

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        out = []
        for item in str(value).split(","):
            item = item.strip()
            try:
                v = float(item)
            except (ValueError, OverflowError):
                self.fail(f"{item[:40]!r} is not a number", param, ctx)
            out.append(self.check(v, item, param, ctx))
        if not out:
            self.fail("empty list", param, ctx)
        return tuple(out)


FLOATS = FloatList()
SEED = click.IntRange(0, MAX_SEED)
TIME_STEP = Quantity("s", low=MIN_DT_S, high=1.0)
DURATION = Quantity("s", low=0.0, low_open=True)
SPEED = Quantity("km/h", low=0.0, low_open=True, high=MAX_SPEED_KMH)
GQ = Quantity("m^3", low=0.0, low_open=True, high=1.0)
FIELD = Quantity("T", low=0.0, high=MAX_FIELD_T)


def _out_file(ctx, param, value):
    """Refuse, before any work, an output file that cannot be written."""
    if value is not None:
        from ._io import check_writable

        check_writable(value)
    return value


def _out_dir(ctx, param, value):
    """Refuse, before any work, an output folder that cannot be written."""
    if value is not None:
        from ._io import check_writable

        check_writable(value, folder=True)
    return value


def _quiet_option(f):
    return click.option("-q", "--quiet", is_flag=True, help="No progress messages or bars on stderr.")(f)


def _load_params(params: str | None, model: str):
    from .study.build import resolve_parameters

    return resolve_parameters(params, model)


def _jsonable(obj, path="result"):
    """``obj`` with numpy scalars and arrays as Python values; refuses a non-finite number (naming it)."""
    from .exceptions import NumericalError

    if isinstance(obj, dict):
        return {str(k): _jsonable(v, f"{path}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v, f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist(), path)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        raise NumericalError(f"the result {path} is not finite ({obj!r}); no JSON written")
    return obj


def _emit_json(obj) -> None:
    click.echo(json.dumps(_jsonable(obj), indent=2, allow_nan=False))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="msrubber")
def cli():
    """msrubber: magneto-sensitive rubber for semi-active vibration control.

    Implements the chain of Wang et al. (2021), Front. Mater. 8:659780: the constitutive model of MS
    rubber and its dynamic modulus, identification from rheometer data, the inverse model,
    H-infinity static output feedback, quarter-car simulation, Monte Carlo and sweeps. Start with
    `msrubber reproduce`. All quantities are SI: strain [-], stress and modulus [Pa], flux density
    [T], frequency [Hz], time [s], speed [km/h] at the command line.
    """


PARAMS_HELP = ("Material parameters: a JSON file with the keys mu_e0, G1.., eta1.., tau_fmax0, gamma_half0, B_s, "
               "delta1..3 (and a, b), or a built-in set name (wang2021-round1, wang2021-round2, wang2021-round3). "
               "Default: wang2021-round3 for maxwell, wang2021-round1 for fractional.")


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
    from ._io import atomic_write_text
    from .materials import MSRubber

    p = _load_params(params, model)
    rubber = MSRubber(p, viscoelastic=model, maxwell_update=maxwell_update)
    strains = strain or PAPER_STRAINS
    fields = field or PAPER_FIELDS
    freqs = frequency or PAPER_FREQUENCIES
    g0, B, f = np.meshgrid(np.array(strains), np.array(fields), np.array(freqs), indexing="ij")
    res = rubber.dynamic_modulus(g0.ravel(), B.ravel(), f.ravel(), method=method)
    single = res.magnitude.size == 1
    if plot:
        from .plotting import plot_modulus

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
    from .identification.data import rows_to_csv

    text = rows_to_csv(rows)
    if out:
        atomic_write_text(out, text)
    else:
        click.echo(text, nl=False)


def _data_path(data: str):
    from .identification import SHIPPED_DATA, shipped_data_path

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
    from ._io import atomic_write_text
    from .identification import PAPER_GRID, rows_to_csv, synthesize_modulus_data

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

    from ._io import atomic_write_text
    from .identification import IdentifiabilityWarning, fit_msrubber_least_squares, read_modulus_csv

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

        from .identification import rows_to_csv

        rows = [{"strain_amplitude": a, "field_T": b, "frequency_Hz": c, "residual_real_Pa": r.real,
                 "residual_imag_Pa": r.imag, "relative_residual": abs(r) / abs(g)}
                for a, b, c, r, g in zip(d.strain_amplitude, d.field, d.frequency, res.residuals, d.complex_modulus)]
        atomic_write_text(Path(plot_dir) / "residuals.csv", rows_to_csv(rows, columns=tuple(rows[0])))
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.report_markdown(), nl=False)


def _positive_int(value: str, name: str) -> int:
    try:
        v = int(value)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not an integer or 'auto'", param_hint=name) from None
    if v < 1:
        raise click.BadParameter(f"{v} must be >= 1", param_hint=name)
    return v


def _inverse_options(b_lower, b_upper, tol, n_grid):
    from .inverse import InverseOptions

    return InverseOptions(B_lower=b_lower, B_upper=b_upper, tol=tol, n_grid=n_grid)


def _inverse_model_options(f):
    f = click.option("--n-grid", type=click.IntRange(2, 10_000), default=9, show_default=True,
                     help="Robust method: fields scanned for sign changes.")(f)
    f = click.option("--tol", type=Quantity("T", 0.0, 1.0, low_open=True), default=1e-6, show_default=True,
                     help="Tolerance on the field [T].")(f)
    f = click.option("--b-upper", type=Quantity("T", 0.0, MAX_FIELD_T, low_open=True), default=wang2021.FIELD_RANGE_T[1], show_default=True,
                     help="Upper field bound [T].")(f)
    f = click.option("--b-lower", type=FIELD, default=0.0, show_default=True, help="Lower field bound [T], >= 0.")(f)
    f = click.option("--params", "params", default=None, metavar="FILE.json|NAME",
                     help="Material parameters (Maxwell model): a JSON file or a built-in set name. "
                          "Default: wang2021-round3.")(f)
    f = click.option("--method", type=click.Choice(["robust", "bisection"]), default="robust", show_default=True,
                     help="bisection: the paper's Eqs. (12)-(18); robust: grid scan + Brent, root nearest the "
                          "previous field.")(f)
    return f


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
    from .inverse import inverse_check
    from .materials import MSRubber

    if not duration > 2 * dt:
        raise click.BadParameter(f"duration = {duration!r} must exceed two time steps [s]", param_hint="--duration")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    rubber = MSRubber(_load_params(params, "maxwell"))
    check = inverse_check(rubber, seed=seed, dt=dt, duration=duration, options=opts)
    if plot:
        from .plotting import plot_inverse_check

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
    from ._io import atomic_write_text
    from .identification.data import read_csv_columns, rows_to_csv
    from .inverse import inverse_along_path
    from .materials import MSRubber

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


PAPER_HINF_K = wang2021.HINF_K  # Wang et al. (2021), Sec. 3.2, for alpha = 4, beta = 10


@cli.command()
@click.option("--alpha", type=Quantity("", 0.0, 1e6), default=4.0, show_default=True,
              help="Weight of the suspension deflection in z [-] (quarter car only).")
@click.option("--beta", type=Quantity("", 0.0, 1e6), default=10.0, show_default=True,
              help="Weight of the tire deflection in z [-] (quarter car only).")
@click.option("--measure", default="tire-deflection,body-velocity", show_default=True,
              help="Measured outputs y, comma-separated, from: suspension-deflection, tire-deflection, "
                   "body-velocity, wheel-velocity, suspension-velocity (quarter car only).")
@click.option("--plant", "plant_files", type=click.Path(dir_okay=False), multiple=True,
              help="Design for any plant instead: a JSON file with the matrices A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw "
                   "as nested lists (missing D matrices are zero). Repeat it for one gain that stabilises every "
                   "plant and minimises the largest norm (all plants need the same nu and ny).")
@click.option("--structure", "structure_file", type=click.Path(dir_okay=False), default=None,
              help="Structured gain: a JSON file with a nested list of K's shape (1 free, 0 fixed at zero), or "
                   "{\"mask\": [[...]], \"fixed\": [[...]]} with the values of the fixed entries (plant units).")
@click.option("--k0", type=FLOATS, default=None,
              help="Initial stabilising gain, row-major nu x ny, comma-separated. Default: 0 if A is stable, "
                   "else a minimiser of the closed-loop spectral abscissa.")
@click.option("--max-iter", type=click.IntRange(0, 10_000), default=None,
              help="Maximum coordinate-descent (LMI) iterations (the paper's method; its gain is one start of the "
                   "nonsmooth stage). Default: 20 up to 6 states, the first LMI only up to 12, and the stage skipped "
                   "above (its SDPs grow fast); a value always runs it.")
@click.option("--no-refine", is_flag=True, help="Skip the nonsmooth refinement on the exact H-infinity norm.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the random starts.")
@click.option("--max-gain-norm", type=Quantity("", 0.0, low_open=True), default=None,
              help="Bound on the Frobenius norm of K (plant units). Where the norm keeps falling as the gain grows "
                   "(the infimum at ||K|| -> inf), the design stops at this bound; a warning says so.")
@click.option("--solver", type=click.Choice(["CLARABEL", "SCS"]), default=None,
              help="SDP solver (default: Clarabel, then SCS).")
@click.option("--balance", type=click.Choice(["auto", "gebal", "system", "both"]), default="auto", show_default=True,
              help="Balanced coordinates of the optimisation: gebal (A alone), system (the system matrix, SLICOT "
                   "TB01ID), auto (gebal unless it inflates the system matrix, then system), both (auto, plus "
                   "every start also run in the other coordinates, the best of those carried on; about 60 % more "
                   "evaluations).")
@click.option("--workers", type=click.IntRange(1, 1024), default=1, show_default=True,
              help="Processes that run the nonsmooth stage's starts in parallel; the answer is the same for any "
                   "number.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object: gamma (the largest over the plants), gammas (one per plant), K, "
                   "full_order_gamma, stable, lmi_gamma, iterations, structure, ... (and measured, paper_K_norm for "
                   "the quarter car).")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Figure 8: |T| from road velocity to body acceleration, suspension and tire deflection, open "
                   "vs closed loop (PNG; quarter car only).")
@click.option("--csv", "csv_out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Write the frequency responses as CSV (frequency_Hz and one column per output and loop).")
def hinf(alpha, beta, measure, plant_files, structure_file, k0, max_iter, no_refine, seed, max_gain_norm, solver, balance,
         workers, as_json, plot, csv_out):
    """H-infinity static output feedback u = K y, by LMI coordinate descent plus nonsmooth refinement.

    The reported gamma is always the exact closed-loop H-infinity norm of the returned K (computed
    with python-control, independently of the LMIs); with several --plant files it is the largest
    over them, and gammas lists each. Units of K follow the plant: for the quarter car, u [N] and y
    in [m] or [m/s], so K is in [N/m] and [N s/m]. full_order_gamma is the full-order optimum
    (hinfsyn), the bound that no controller beats, where the plant is regular (else null).
    """
    from .control import LTIPlant, closed_loop_hinf_norm, load_plant, load_structure, synthesize_sof_hinf

    quarter_car = not plant_files
    extra = {}
    if quarter_car:
        from .vehicle import hinf_plant_matrices

        names = tuple(m.strip() for m in measure.split(",") if m.strip())
        plant = LTIPlant(**hinf_plant_matrices(alpha=alpha, beta=beta, measure=names), name="quarter-car")
    else:
        if plot:
            raise click.UsageError("--plot draws the quarter car's Figure 8; use --csv with --plant")
        if csv_out and len(plant_files) > 1:
            raise click.UsageError("--csv writes one plant's frequency responses; give one --plant with --csv")
        plants = [load_plant(f) for f in plant_files]
        plant = plants[0]
    nu, ny = plant.dims["nu"], plant.dims["ny"]
    structure = None if structure_file is None else load_structure(structure_file, (nu, ny))
    design = synthesize_sof_hinf(plant if quarter_car else plants, K0=None if k0 is None else np.array(k0),
                                 structure=structure, max_iter=max_iter, refine=not no_refine, seed=seed,
                                 solver=solver, max_gain_norm=max_gain_norm, balance=balance, workers=workers)
    if quarter_car:
        extra["measured"] = list(names)
        extra["alpha"], extra["beta"] = alpha, beta
        if len(names) == 2:
            pk = closed_loop_hinf_norm(plant, np.array([PAPER_HINF_K])).norm
            extra["paper_K_norm"] = pk if np.isfinite(pk) else None  # null: the published K is unstable here
    if plot or csv_out:
        from .control import closed_loop_frequency_response

        f = np.geomspace(0.1, 100.0, 400)
        open_loop = closed_loop_frequency_response(plant, np.zeros_like(design.K), f)
        closed = closed_loop_frequency_response(plant, design.K, f)
        if quarter_car:
            labels = ["body_acceleration", "suspension_deflection", "tire_deflection"]
            unweight = np.array([1.0, 1.0 / alpha if alpha else np.nan, 1.0 / beta if beta else np.nan])
        else:
            labels = [f"z{i + 1}" for i in range(open_loop.shape[0])]
            unweight = np.ones(len(labels))
        cols = {"frequency_Hz": f}
        for i, lab in enumerate(labels):
            for j in range(open_loop.shape[1]):
                suffix = "" if open_loop.shape[1] == 1 else f"_w{j + 1}"
                cols[f"open_{lab}{suffix}"] = np.abs(open_loop[i, j]) * unweight[i]
                cols[f"closed_{lab}{suffix}"] = np.abs(closed[i, j]) * unweight[i]
        if csv_out:
            from ._io import atomic_write_text
            from .identification.data import rows_to_csv

            keys = tuple(cols)
            rows = [{k: cols[k][n] for k in keys} for n in range(f.size)]
            atomic_write_text(csv_out, rows_to_csv(rows, header_comment="magnitudes |T(j 2 pi f)| from road velocity "
                                                   "w [m/s]; deflections unweighted", columns=keys))
        if plot:
            from .plotting import plot_frequency_responses

            plot_frequency_responses(cols, labels, plot, title=f"gamma = {design.gamma:.4g}, K = {np.round(design.K.ravel(), 1).tolist()}")
    out = {**design.to_dict(), **extra}
    if as_json:
        _emit_json(out)
        return
    click.echo(f"certified gamma = {design.gamma:.6g} (exact closed-loop H-infinity norm; stable: {design.stable})")
    if len(design.gammas) > 1:
        click.echo("per plant: " + ", ".join(f"{g:.6g}" for g in design.gammas))
    if design.full_order_gamma is not None:
        click.echo(f"full-order optimum (hinfsyn): {design.full_order_gamma:.6g} (no controller does better)")
    click.echo(f"K = {np.array2string(design.K, precision=6)}")
    click.echo(f"LMI coordinate descent: bound {design.lmi_gamma:.6g} after {design.iterations} iterations "
               f"(exact norm of its gain {design.lmi_exact_gamma:.6g}); refinement improved: {design.refined}")
    if extra.get("paper_K_norm") is not None:
        click.echo(f"published K = {list(PAPER_HINF_K)}: exact norm {extra['paper_K_norm']:.6g} (paper reports 8.441)")
    for note in design.notes:
        click.echo(f"note: {note}")


def _road_options(f):
    f = click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the random road's phases.")(f)
    f = click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step [s] (sampling 1/dt).")(f)
    f = click.option("--duration", type=DURATION, default=None,
                     help="Length of the record [s]. Default: 5 for the bump and the random road, the whole profile "
                          "for a file.")(f)
    f = click.option("--speed-kmh", type=SPEED, default=None,
                     help="Vehicle speed [km/h]. Default: 90 (25 m/s) for the bump, 60 for the random road.")(f)
    f = click.option("--gq", type=GQ, default=None,
                     help="Road roughness Gq(n0) [m^3] at n0 = 0.1 1/m (default 64e-6, the paper's value).")(f)
    f = click.option("--class", "road_class", type=click.Choice(list("ABCDEFGH"), case_sensitive=False), default=None,
                     help="ISO 8608 class by its geometric-mean Gq(n0) (A = 16e-6, B = 64e-6, C = 256e-6 m^3, ...).")(f)
    return f


def _build_road(kind, road_class, gq, speed_kmh, duration, dt, seed, detrend=False):
    from .roads import iso8608_gq, road_from_csv
    from .study.build import paper_bump, paper_random_road

    if road_class and gq is not None:
        raise click.UsageError("give either --class or --gq, not both")
    if kind == "bump":
        return paper_bump(speed_kmh, duration, dt)
    if kind == "random":
        g = iso8608_gq(road_class) if road_class else gq
        return paper_random_road(seed, g, speed_kmh, duration, dt)
    if road_class or gq is not None:
        raise click.UsageError("--class and --gq describe a random road; a road file has its own profile")
    return road_from_csv(kind, dt=dt, speed=None if speed_kmh is None else speed_kmh / 3.6, duration=duration,
                         detrend=detrend)


@cli.command()
@click.option("--kind", type=click.Choice(["bump", "random"]), default=None,
              help="bump: Eq. (48), H = 0.04 m, L = 5 m; random: Eq. (49) by the FFT method.")
@_road_options
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="CSV with columns time_s, elevation_m (with --classify: the PSD, frequency_cycles_per_m, psd_m3).")
@click.option("--classify", "classify", type=click.Path(dir_okay=False), default=None, metavar="FILE.csv",
              help="Classify a measured profile (elevation_m against distance_m, or time_s with --speed-kmh) by "
                   "ISO 8608: Welch PSD, Gd(n0) with w = 2 and a free fit of the waviness, the class.")
@click.option("--detrend", type=click.Choice(["linear", "none"]), default="linear", show_default=True,
              help="With --classify: remove each Welch segment's least-squares line (the grade), or its mean only.")
@click.option("--json", "as_json", is_flag=True,
              help="With --classify: print one JSON object (gd_n0_m3, waviness, gd_n0_free_m3, class, "
                   "band_cycles_per_m, ...).")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="With --classify: the PSD against the ISO 8608 classes (PNG).")
@_quiet_option
def road(kind, road_class, gq, speed_kmh, duration, dt, seed, out, classify, detrend, as_json, plot, quiet):
    """Write a road profile (elevation against time) as CSV, or classify a measured one (--classify)."""
    ctx = click.get_current_context()
    if classify is None:
        for name in ("detrend", "as_json", "plot"):
            if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT:
                raise click.UsageError(f"--{name.replace('as_', '')} belongs to --classify")
        if kind is None or out is None:
            raise click.UsageError("give --kind and --out to write a profile, or --classify FILE.csv")
        r = _build_road(kind, road_class, gq, speed_kmh, duration, dt, seed)
        r.to_csv(out)
        if not quiet:
            click.echo(f"wrote {r.time_s.size} samples ({r.description}) to {out}", err=True)
        return
    for name in ("kind", "road_class", "gq", "duration", "dt", "seed"):
        if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT:
            raise click.UsageError(f"--{name.replace('road_', '').replace('_', '-')} describes a profile to write; "
                                   "--classify reads one")
    from pathlib import Path

    from .roads import read_profile_csv
    from .roads.classify import classify_profile

    axis, x, z = read_profile_csv(classify)
    if axis == "time_s":
        if speed_kmh is None:
            raise click.UsageError(f"{classify}: a profile against time_s needs --speed-kmh (the distance is "
                                   "speed x time)")
        x = x * speed_kmh / 3.6
    elif speed_kmh is not None:
        raise click.UsageError(f"{classify}: the profile is against distance_m; --speed-kmh has no meaning here")
    cl = classify_profile(x, z, detrend=detrend, source=Path(classify).name)
    if out:
        cl.to_csv(out)
    if plot:
        cl.plot(plot)
    if as_json:
        _emit_json(cl.to_dict())
    else:
        click.echo(cl.summary())


def _gain(gain: str, seed: int):
    if gain == "paper":
        return PAPER_HINF_K
    if gain in ("design", "decentralised", "lmi"):  # one device: decentralised is the full design
        from .study.build import design_gain

        return tuple(np.ravel(design_gain("quarter", "lmi" if gain == "lmi" else "design", seed=seed).K))
    vals = FLOATS.convert(gain, None, None)
    if len(vals) != 2:
        raise click.BadParameter(f"{gain!r}: give 'paper', 'design', 'decentralised', 'lmi' or two gains K1,K2",
                                 param_hint="--gain")
    return vals


def _seat(ctx, param, value):
    if value is None:
        return None
    vals = FloatList("m", -10.0, 10.0).convert(value, param, ctx)
    if len(vals) != 2:
        raise click.BadParameter(f"{value!r}: give X,Y [m] from the centre of mass (x forward, y left)")
    return vals


def _device_strategies(ctx, param, values):
    out = {}
    for v in values:
        name, sep, strategy = v.partition("=")
        if not sep or not name.strip() or not strategy.strip():
            raise click.BadParameter(f"{v!r}: give DEVICE=STRATEGY, e.g. rear=passive-off")
        if name.strip() in out:
            raise click.BadParameter(f"{v!r}: device {name.strip()!r} is given twice")
        out[name.strip()] = strategy.strip()
    return out


def _vehicle_options(f):
    f = click.option("--right-road", type=click.Path(dir_okay=False), default=None,
                     help="Full car: a profile CSV for the right-hand track (default: see --tracks).")(f)
    return _track_options(f)


def _track_options(f):
    f = click.option("--seat", default=None, callback=_seat, metavar="X,Y",
                     help="Seat point [m] from the centre of mass (x forward, y left): its Wk-weighted vertical "
                          "acceleration and the point vibration total value (half and full car).")(f)
    f = click.option("--tracks", type=click.Choice(["identical", "independent", "correlated"]), default="correlated",
                     show_default=True,
                     help="Full car on a random road: the right track the same as the left, independent, or "
                          "correlated by the isotropic coherence of Dodds & Robson (1973) over the track width.")(f)
    f = click.option("--vehicle", default="quarter", show_default=True,
                     metavar="quarter|half|full|quarter-mr|half-mr|full-mr|FILE.json",
                     help="The vehicle: the paper's quarter car, the built-in half or full car (Project Chrono's "
                          "generic chassis with the paper's corners), the same three with Spencer et al.'s (1997) MR "
                          "damper at every corner in place of the MS rubber (-mr), or a vehicle file "
                          "(docs/data-format.md; a device of type mr-damper for your own damper).")(f)
    return f


def _ms_rubber_device(device_file, why: str):
    """The MS-rubber device of ``--device FILE`` (or the paper's for None); an MR damper is refused (``why``)."""
    from .vehicle.model import load_device

    device = load_device(device_file)
    if device.type_name != "ms-rubber":
        raise click.BadParameter(f"{device_file!r} is an {device.type_name} device; {why}", param_hint="--device")
    return device


def _vehicle_gain(gain, seed, model):
    """The hinf/active gain of a vehicle: the published K at every corner, two numbers for every corner, a
    centralised design for the vehicle plant, or a decentralised one (each device on its own corner's tire
    deflection and body velocity); designs are bounded at 1e5 in plant units (docs V2)."""
    if gain == "paper":
        return PAPER_HINF_K
    if gain in ("design", "decentralised", "lmi"):
        from .study.build import design_gain

        return np.ravel(design_gain(model, gain, seed=seed).K).tolist()
    vals = FLOATS.convert(gain, None, None)
    if len(vals) != 2:
        raise click.BadParameter(f"{gain!r}: give 'paper', 'design', 'decentralised', 'lmi' or two gains K1,K2 for "
                                 "every corner",
                                 param_hint="--gain")
    return vals


def _simulate_vehicle(vehicle, strategy, rd, road_kind, road_class, gq, speed_kmh, seed, params, gain, force_mode,
                      inverse_method, integ, actuator, tracks, right_road, seat, out, plot, as_json, per_device=None,
                      detrend=False):
    from .materials import MSRubber
    from .roads import iso8608_gq, random_road_pair, road_from_csv
    from .vehicle.model import load_vehicle
    from .simulation.vehicle import VehicleSimulation, track_width, vehicle_lqr_gain

    model = load_vehicle(vehicle)
    if road_kind == "bump":
        speed = 25.0 if speed_kmh is None else speed_kmh / 3.6
    elif road_kind == "random":
        speed = (60.0 if speed_kmh is None else speed_kmh) / 3.6
    else:
        if speed_kmh is None and model.wheelbase > 0:
            raise click.UsageError("a vehicle with several axles on a road file needs --speed-kmh (the rear axle "
                                   "meets the road wheelbase / speed later)")
        speed = 25.0 if speed_kmh is None else speed_kmh / 3.6
    right = None
    if right_road is not None:
        if model.type != "full":
            raise click.UsageError("--right-road needs a full car (two tracks)")
        right = road_from_csv(right_road, dt=rd.dt, speed=speed, duration=float(rd.time_s[-1]), detrend=detrend)
    elif model.type == "full" and road_kind == "random":
        g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
        rd, right = random_road_pair(g, speed, float(rd.time_s[-1]), rd.dt, seed, tracks, track_width=track_width(model))
    used = {strategy, *(per_device or {}).values()}
    K = _vehicle_gain(gain, seed, model) if used & {"hinf", "active"} else None
    lqr = vehicle_lqr_gain(model) if "lqr" in used else None
    sim = VehicleSimulation(model, strategy, rd, speed=speed, right_road=right,
                            material=MSRubber(_load_params(params, "maxwell")), gain=K, lqr_gain=lqr,
                            force_mode=force_mode, inverse_method=inverse_method, integrator=integ, actuator=actuator,
                            seat=(0.0, 0.0) if seat is None else seat, device_strategies=per_device or None)
    res = sim.run()
    if out:
        res.to_csv(out)
    if plot:
        from .plotting.simulation import plot_vehicle_responses

        plot_vehicle_responses({strategy: res}, plot, title=f"{strategy}, {model.type} car on {rd.kind}: {rd.description}")
    d = res.to_dict()
    if K is not None:
        d["K"] = np.asarray(K, dtype=float).ravel().tolist()
    if as_json:
        _emit_json(d)
        return
    click.echo(res.summary())


@cli.command()
@click.option("--road", "road_kind", default="bump", show_default=True, metavar="bump|random|FILE.csv",
              help="Road: the bump, a random road, or a CSV profile (time_s or distance_m, elevation_m).")
@click.option("--strategy", type=LawChoice(), default="hinf", show_default=True,
              help="Control strategy: the paper's five (Sec. 4) or continuous skyhook, groundhook, hybrid, LQR.")
@click.option("--tau-b", type=Quantity("s", 0.0, 1e3), default=0.0, show_default=True,
              help="Field actuator time constant [s] (first-order lag; 0 = the paper's instant field).")
@click.option("--slew-rate", type=Quantity("T/s", 0.0, 1e9), default=0.0, show_default=True,
              help="Field slew-rate limit [T/s] (0 = none).")
@_road_options
@click.option("--params", "params", default=None, metavar="FILE.json|NAME",
              help="Material parameters (Maxwell model). Default: wang2021-round3.")
@click.option("--gain", default="paper", show_default=True, metavar="paper|design|decentralised|lmi|K1,K2",
              help="Gain of hinf and active on (tire deflection, body velocity): the published K, our certified "
                   "design (for a half or full car: centralised, every device on every corner's sensors), a "
                   "decentralised design (each device on its own corner's sensors), our LMI gain, or two numbers "
                   "[N/m, N s/m].")
@click.option("--force-mode", type=click.Choice(["linear+u", "u"]), default="linear+u", show_default=True,
              help="hinf: the rubber supplies 8000 N/m * deflection + u, or u alone (docs S3).")
@click.option("--inverse-method", type=click.Choice(["robust", "bisection"]), default="robust", show_default=True,
              help="Inverse model of the hinf strategy.")
@click.option("--tangent", type=click.Choice(["analytic", "fd"]), default="analytic", show_default=True,
              help="Newton tangent of the rubber force: from the material kernel or by finite differences.")
@click.option("--newton-tol", type=Quantity("N", 0.0, 1e6, low_open=True), default=1e-3, show_default=True,
              help="Newton residual tolerance [N].")
@click.option("--newton-max", type=click.IntRange(1, 10_000), default=30, show_default=True,
              help="Newton iterations per step.")
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Time series CSV: time_s, road_m, body_acceleration_m_s2, suspension_deflection_m, "
                   "tire_deflection_m, field_T, rubber_force_N, desired_force_N.")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None, help="Responses against time (PNG).")
@_vehicle_options
@click.option("--device-strategy", "device_strategy", multiple=True, metavar="DEVICE=STRATEGY",
              callback=_device_strategies,
              help="Half or full car: another strategy for one device, by name (front, rear; front_left, "
                   "front_right, rear_left, rear_right), e.g. rear=passive-off; repeatable. The others run "
                   "--strategy.")
@click.option("--detrend", is_flag=True,
              help="A road file (and --right-road): remove the profile's least-squares straight line (its grade) "
                   "before simulating.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: rms (body_acceleration, suspension_deflection, tire_deflection, "
                   "weighted_body_acceleration, dynamic_tire_load), peak, vdv, coil_energy_J, compute_time_s, "
                   "newton_iterations.")
def simulate(road_kind, strategy, tau_b, slew_rate, road_class, gq, speed_kmh, duration, dt, seed, params, gain,
             force_mode, inverse_method, tangent, newton_tol, newton_max, out, plot, vehicle, tracks, right_road, seat,
             device_strategy, detrend, as_json):
    """Simulate a car with MS-rubber suspensions (Newmark-beta with Newton, Sec. 4.1): the paper's quarter
    car by default, or a half or full car (--vehicle), each device under the strategy at its corner."""
    from .control.strategies import make_strategy
    from .materials import MSRubber
    from .simulation import IntegratorOptions, Simulation
    from .vehicle.actuator import FieldActuator

    actuator = FieldActuator(tau_B=tau_b, slew_rate=slew_rate)
    if detrend and road_kind in ("bump", "random"):
        raise click.UsageError(f"--detrend is for a road file; the {road_kind} road has no grade")
    rd = _build_road(road_kind, road_class, gq, speed_kmh, duration, dt, seed, detrend=detrend)
    integ = IntegratorOptions(newton_tol=newton_tol, newton_max=newton_max, tangent=tangent)
    if vehicle != "quarter" or right_road is not None or seat is not None or device_strategy:
        _simulate_vehicle(vehicle, strategy, rd, road_kind, road_class, gq, speed_kmh, seed, params, gain, force_mode,
                          inverse_method, integ, actuator, tracks, right_road, seat, out, plot, as_json, device_strategy,
                          detrend)
        return
    K = _gain(gain, seed) if strategy in ("hinf", "active") else PAPER_HINF_K
    lqr = None
    if strategy == "lqr":
        from .experiments.montecarlo import default_lqr_gain

        lqr = default_lqr_gain()
    strat = make_strategy(strategy, K=K, force_mode=force_mode, lqr_gain=lqr)
    res = Simulation(strat, rd, material=MSRubber(_load_params(params, "maxwell")), inverse_method=inverse_method,
                     integrator=integ, actuator=actuator).run()
    if out:
        res.to_csv(out)
    if plot:
        from .plotting import plot_responses

        plot_responses({strategy: res}, plot, title=f"{strategy} on {rd.kind}: {rd.description}")
    d = res.to_dict()
    if strategy in ("hinf", "active"):
        d["K"] = list(K)
    if as_json:
        _emit_json(d)
        return
    click.echo(res.summary())


@cli.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="reproduce-out", show_default=True,
              help="Folder for report.md, the tables (CSV), the figures (PNG) and the time series.")
@click.option("--gain", type=click.Choice(["paper", "design", "lmi"]), default="paper", show_default=True,
              help="Gain of the hinf and active simulations: the published K (default), our certified design, "
                   "or our LMI gain. With 'paper', the designed gain's results are added to the report.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of every random input.")
@click.option("--spread-seeds", type=click.IntRange(0, 1000), default=10, show_default=True,
              help="Random-road seeds for the seed-to-seed spread in the report.")
@click.option("--force-mode", type=click.Choice(["linear+u", "u"]), default="linear+u", show_default=True,
              help="Force law of the hinf strategy (docs S3); the other one is reported too.")
@click.option("--inverse-method", type=click.Choice(["robust", "bisection"]), default="robust", show_default=True)
@click.option("--mc-realizations", type=click.IntRange(0, 100_000), default=40, show_default=True,
              help="Road realisations of the Monte Carlo ranking of all strategies (0 skips it, else >= 2).")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: the output paths (report, parameters, deviations, claims, tables, hinf), "
                   "deviations_over_25_percent, deviations_explained, claims, claims_hold.")
@_quiet_option
def reproduce(out_dir, gain, seed, spread_seeds, force_mode, inverse_method, mc_realizations, as_json, quiet):
    """Run the whole paper on built-in defaults and write a report beside the paper's numbers.

    Steps: the fit on the shipped synthetic data, the inverse-model check, the H-infinity design, and
    the ten simulations (five strategies on the bump and on the random road). Progress goes to stderr.
    """
    import time as _time

    from .paper import reproduce as run_all, write

    if mc_realizations == 1:
        raise click.BadParameter("1: a Monte Carlo ranking needs at least 2 realisations (or 0 to skip it)",
                                 param_hint="--mc-realizations")
    say = (lambda m: None) if (quiet or as_json) else (lambda m: click.echo(m, err=True))
    t0 = _time.perf_counter()
    rep = run_all(gain=gain, seed=seed, spread_seeds=spread_seeds, force_mode=force_mode,
                  inverse_method=inverse_method, progress=say, mc_realizations=mc_realizations)
    say("writing the report and figures ...")
    out = write(rep, out_dir)
    say(f"wrote {out['outputs']['report']} ({_time.perf_counter() - t0:.1f} s in all)")
    if as_json:
        _emit_json(out)


def _mc_options(f):
    f = click.option("--device-strategy", "device_strategy", multiple=True, metavar="DEVICE=STRATEGY",
                     callback=_device_strategies,
                     help="Half or full car: a fixed strategy for one device, by name (e.g. rear=passive-off), "
                          "while the others run each strategy of the job; repeatable.")(f)
    f = _track_options(f)
    f = _quiet_option(f)
    f = click.option("--scheduler-timeout", type=Quantity("s", 0.0, 3600.0, low_open=True), default=10.0,
                     show_default=True, help="Seconds to wait for the Dask scheduler before giving up.")(f)
    f = click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
                     help="Run on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")(f)
    f = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                     help="Local worker processes (default: all cores).")(f)
    f = click.option("--gain", default="paper", show_default=True, metavar="paper|design|decentralised|lmi|K1,K2",
                     help="Gain of hinf and active (see simulate --gain).")(f)
    f = click.option("--seed", type=SEED, default=0, show_default=True, help="Job seed; road seeds derive from it.")(f)
    f = click.option("--duration", type=DURATION, default=5.0, show_default=True, help="Length of each road [s].")(f)
    f = click.option("--gq", type=GQ, default=None, help="Road roughness Gq(n0) [m^3] (default 64e-6).")(f)
    f = click.option("--class", "road_class", type=click.Choice(list("ABCDEFGH"), case_sensitive=False),
                     default=None, help="ISO 8608 class (geometric mean).")(f)
    f = click.option("--speed-kmh", type=SPEED, default=60.0, show_default=True, help="Vehicle speed [km/h].")(f)
    f = click.option("--realizations", type=click.IntRange(2, MAX_REALIZATIONS), default=200, show_default=True,
                     help="Road realisations (every strategy runs on each).")(f)
    f = click.option("--strategies", default="all", show_default=True,
                     help="Comma-separated strategy names, or 'all': passive-on, passive-off, skyhook, hinf, active, "
                          "skyhook-continuous, groundhook, hybrid, lqr.")(f)
    return f


def _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle="quarter",
               tracks="correlated", seat=None, device_strategies=None):
    from .control.strategies import ALL_STRATEGIES
    from .experiments import MonteCarloConfig
    from .roads import iso8608_gq
    from .vehicle.model import load_vehicle

    if road_class and gq is not None:
        raise click.UsageError("give either --class or --gq, not both")
    names = tuple(ALL_STRATEGIES) if strategies.strip() == "all" else tuple(x.strip() for x in strategies.split(",") if x.strip())
    if not names:
        raise click.BadParameter(f"{strategies!r} names no strategy; give a comma-separated list or 'all'",
                                 param_hint="--strategies")
    g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
    if vehicle == "quarter":
        if seat is not None:
            raise click.UsageError("--seat needs a half or full car (--vehicle)")
        if device_strategies:
            raise click.UsageError("--device-strategy needs a half or full car (--vehicle)")
        return MonteCarloConfig(strategies=tuple(names), realizations=realizations, speed_kmh=speed_kmh, gq=g,
                                duration=duration, seed=seed, K=tuple(_gain(gain, seed)))
    # a vehicle file: the job reads it once and stores its content, an MR damper's parameter file inlined (the
    # job's hash covers both)
    K = _vehicle_gain(gain, seed, load_vehicle(vehicle)) if {"hinf", "active"} & set(names) else PAPER_HINF_K
    return MonteCarloConfig(strategies=tuple(names), realizations=realizations, speed_kmh=speed_kmh, gq=g,
                            duration=duration, seed=seed, K=K, vehicle=vehicle, tracks=tracks,
                            seat=(0.0, 0.0) if seat is None else tuple(seat),
                            device_strategies=dict(device_strategies or {}))


@cli.command()
@_mc_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for realizations.csv, summary.json, boxplots.png; results are written as they "
                   "complete, and the same command with the same --out resumes an interrupted job.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: strategies -> strategy -> metric -> {mean, std, ci95}, paired_differences, "
                   "realizations, compute_time_s.")
def montecarlo(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, workers, scheduler,
               scheduler_timeout, quiet, vehicle, tracks, seat, device_strategy, out_dir, as_json):
    """Monte Carlo over random-road realisations: every strategy on the same roads (paired).

    Reports the mean, standard deviation and 95 % interval of each metric, and for each pair of
    strategies the paired difference with its 95 % interval and whether the ranking is significant.
    """
    import os

    from .experiments import run_montecarlo

    cfg = _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle, tracks, seat,
                     device_strategy)
    res = run_montecarlo(cfg, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                         progress=not (quiet or as_json), scheduler_timeout=scheduler_timeout)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary_text())


@cli.command()
@click.option("--param", "params", multiple=True, required=True, metavar="NAME=START:STOP:NUM",
              help="A swept parameter (repeatable): speed-kmh, gq, alpha, beta (the gain is redesigned), b-upper [T], "
                   "layers, parallel-spring [N/m], tau-b [s] (field actuator lag); or NAME=V1,V2,...")
@_mc_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="sweep-out", show_default=True,
              help="Folder for sweep.csv (one row per run) and sweep_<param>.png; resumable.")
def sweep(params, strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, workers, scheduler,
          scheduler_timeout, quiet, vehicle, tracks, seat, device_strategy, out_dir):
    """A grid over vehicle speed, road roughness, H-infinity weights, field limit, layers, parallel spring."""
    import os

    from .experiments import parse_sweep, run_sweep

    grid = [parse_sweep(p) for p in params]
    cfg = _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle, tracks, seat,
                     device_strategy)
    res = run_sweep(cfg, grid, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                    design_seed=seed, progress=not quiet, scheduler_timeout=scheduler_timeout,
                    redesign="decentralised" if gain == "decentralised" else "design")
    if not quiet:
        click.echo(f"{len(res.rows)} rows in {res.compute_time_s:.1f} s; wrote {out_dir}/sweep.csv", err=True)


def _search_options(f):
    f = _track_options(f)
    f = _quiet_option(f)
    f = click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
                     help="Evaluate on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")(f)
    f = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                     help="Local worker processes (default: all cores).")(f)
    f = click.option("--params", "params", default=None, metavar="FILE.json|NAME",
                     help="Material parameters (Maxwell model). Default: wang2021-round3.")(f)
    f = click.option("--b-upper", type=Quantity("T", 0.0, MAX_FIELD_T, low_open=True),
                     default=wang2021.FIELD_RANGE_T[1], show_default=True,
                     help="Upper bound of the device's field range [T].")(f)
    f = click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step [s].")(f)
    f = click.option("--duration", type=DURATION, default=5.0, show_default=True, help="Length of each road [s].")(f)
    f = click.option("--gq", type=GQ, default=None, help="Road roughness Gq(n0) [m^3] (default 64e-6).")(f)
    f = click.option("--class", "road_class", type=click.Choice(list("ABCDEFGH"), case_sensitive=False),
                     default=None, help="ISO 8608 class (geometric mean).")(f)
    f = click.option("--speed-kmh", type=SPEED, default=60.0, show_default=True, help="Vehicle speed [km/h].")(f)
    f = click.option("--seed", type=SEED, default=0, show_default=True,
                     help="Seed of the roads (those of `montecarlo --seed`) and of the search.")(f)
    f = click.option("--realizations", type=click.IntRange(1, MAX_REALIZATIONS), default=20, show_default=True,
                     help="Road realisations every candidate is evaluated on (the same for all).")(f)
    return f


def _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle, tracks,
                      seat):
    from .experiments.tuning import EvaluationSetup
    from .roads import iso8608_gq

    if road_class and gq is not None:
        raise click.UsageError("give either --class or --gq, not both")
    if vehicle == "quarter" and seat is not None:
        raise click.UsageError("--seat needs a half or full car (--vehicle)")
    g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
    p = {k: v for k, v in _load_params(params, "maxwell").to_dict().items() if k not in ("source", "calibration")}
    return EvaluationSetup(vehicle=vehicle, params=p, realizations=realizations, seed=seed, speed_kmh=speed_kmh, gq=g,
                           duration=duration, dt=dt, tracks=tracks, field_range_T=(wang2021.FIELD_RANGE_T[0], b_upper),
                           seat=(0.0, 0.0) if seat is None else tuple(seat), design_seed=seed)


@cli.command()
@click.option("--strategy", required=True,
              type=LawChoice(),
              help="The strategy whose constants are tuned (python -c 'from msrubber.experiments.tuning import "
                   "TUNABLE' lists them with bounds and units).")
@click.option("--objective", required=True, metavar="METRIC",
              help="Metric whose mean over the roads is minimised: body_acceleration, weighted_body_acceleration, "
                   "suspension_deflection, tire_deflection, dynamic_tire_load, coil_energy_J, vdv, ...")
@click.option("--constraint", "constraints", multiple=True, metavar="METRIC<=VALUE|[FACTOR*]STRATEGY",
              help="A constraint on a metric's mean (repeatable), e.g. suspension_deflection<=passive-off "
                   "(no worse than passive-off on the same roads) or dynamic_tire_load<=0.2.")
@click.option("--evaluations", type=click.IntRange(10, 100_000), default=200, show_default=True,
              help="Budget of candidates (differential evolution).")
@click.option("--validate", type=click.IntRange(0, MAX_REALIZATIONS), default=0, show_default=True,
              help="Fresh roads on which the tuned and the default constants are compared too.")
@_search_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for tune.json and history.csv; its evaluations make a rerun resume.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: strategy, parameters, objective {mean, ci95}, constraints, baseline "
                   "{parameters, objective}, evaluations (and validation with --validate).")
def tune(strategy, objective, constraints, evaluations, validate, realizations, seed, speed_kmh, road_class, gq,
         duration, dt, b_upper, params, workers, scheduler, quiet, vehicle, tracks, seat, out_dir, as_json):
    """Tune a strategy's constants: minimise the Monte Carlo mean of a metric on fixed roads, subject to
    constraints (scipy's differential evolution; the default constants are a start, so the tuned ones are
    never worse on these roads)."""
    import os

    from .experiments.tuning import tune as run_tune

    setup = _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle,
                              tracks, seat)
    res = run_tune(strategy, objective, constraints, setup=setup, evaluations=evaluations, validate=validate,
                   workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                   progress=not (quiet or as_json))
    if out_dir is not None:
        res.write(out_dir)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary())


@cli.command()
@click.option("--strategies", default="passive-on,skyhook-continuous,hinf,active", show_default=True,
              help="Comma-separated strategies, or 'all'.")
@click.option("--objectives", default="weighted_body_acceleration,dynamic_tire_load", show_default=True,
              help="Two or more metrics to minimise (comma-separated): weighted_body_acceleration, dynamic_tire_load, "
                   "suspension_deflection, coil_energy, body_acceleration, tire_deflection, ...")
@click.option("--design", default="", metavar="LIST",
              help="Device design variables searched too (quarter car): layers, layer_area, field_max, "
                   "parallel_stiffness.")
@click.option("--population", type=click.IntRange(4, 10_000), default=20, show_default=True,
              help="NSGA-II population per strategy.")
@click.option("--generations", type=click.IntRange(1, 10_000), default=10, show_default=True,
              help="NSGA-II generations per strategy.")
@_search_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="explore-out",
              show_default=True, help="Folder for front.csv, front.png, explore.json, report.md; resumable.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: objectives, strategies -> {front, hypervolume, evaluations, variables}, "
                   "findings.")
def explore(strategies, objectives, design, population, generations, realizations, seed, speed_kmh, road_class, gq,
            duration, dt, b_upper, params, workers, scheduler, quiet, vehicle, tracks, seat, out_dir, as_json):
    """Pareto fronts of each strategy over its constants (and the device design): NSGA-II (pymoo), every
    point on the same roads; the passive envelope and the ideal active front for comparison."""
    import os

    from .control.strategies import ALL_STRATEGIES
    from .experiments.tuning import explore as run_explore

    names = tuple(ALL_STRATEGIES) if strategies.strip() == "all" else tuple(x.strip() for x in strategies.split(",") if x.strip())
    for n in names:
        if n not in ALL_STRATEGIES:
            raise click.BadParameter(f"unknown strategy {n!r}; choose from {', '.join(ALL_STRATEGIES)}",
                                     param_hint="--strategies")
    setup = _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle,
                              tracks, seat)
    res = run_explore(names, tuple(o for o in objectives.split(",") if o.strip()),
                      tuple(d for d in design.split(",") if d.strip()), setup=setup, population=population,
                      generations=generations, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                      progress=not (quiet or as_json))
    res.write(out_dir)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.report_markdown(), nl=False)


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

    from ._io import ensure_dir
    from .identification.records import import_utfsm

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
    from .identification.records import read_record_csv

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
@click.option("--tesla-per-ampere", type=Quantity("T/A", 0.0, 100.0, low_open=True), default=None,
              help="Converts a current_A column into the field [T]. Without it the MS-rubber field law takes the "
                   "current in place of the field (B_s in A).")
@click.option("--validate", "validate", multiple=True, type=click.Path(dir_okay=False), metavar="FILE.csv",
              help="A record only predicted with the fitted parameters, reported apart (repeatable).")
@click.option("--n-maxwell", type=click.IntRange(0, 6), default=2, show_default=True,
              help="Maxwell elements of the MS-rubber model.")
@click.option("--fix", "fixed", multiple=True, callback=_held, metavar="NAME=VALUE",
              help="Hold a parameter at a value (repeatable). Bouc-Wen holds A=301 and n=2 unless given.")
@click.option("--tau-b", "tau_b", type=Quantity("s", 0.0, 10.0), default=None,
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

    from ._io import atomic_write_text
    from .identification.records import read_record_csv
    from .identification.rig_fit import Frame, fit_records
    from .identification.fit import IdentifiabilityWarning
    from .vehicle.model import load_device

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


@cli.group()
def export():
    """The device in your own tools: `export c` writes the material, its inverse model and the field
    actuator as a dependency-free C99 library (guide: "Using the device in your own vehicle model")."""


_CONSTANT_NAMES = ("c_sky", "c_ground", "hybrid_alpha", "passive_field", "skyhook_field")


def _constants_option(ctx, param, value):
    """``NAME=VALUE`` pairs of the laws' constants (:class:`msrubber.control.laws.LawConstants`)."""
    out = {}
    for item in value:
        name, sep, num = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in _CONSTANT_NAMES:
            raise click.BadParameter(f"{item!r}: give NAME=VALUE with NAME one of {', '.join(_CONSTANT_NAMES)}",
                                     param_hint="--constant")
        try:
            v = float(num)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise click.BadParameter(f"{item!r}: {num!r} is not a finite number", param_hint="--constant")
        out[name] = v
    return out


def _export_law_options(f):
    """The controller of an exported mount: a strategy of the law table with its gain and constants."""
    f = click.option("--predictor", type=click.Choice(["newmark", "rate"]), default="newmark", show_default=True,
                     help="The inverse model's predicted deflection: with Newmark's acceleration (msrubber's "
                          "engine), or without it (a host whose rates do not follow Newmark's relations).")(f)
    f = click.option("--force-mode", type=click.Choice(["linear+u", "u"]), default="linear+u", show_default=True,
                     help="Desired-force laws: the rubber supplies 8000 N/m * deflection + u, or u alone (docs S3).")(f)
    f = click.option("--constant", "constants", multiple=True, callback=_constants_option, metavar="NAME=VALUE",
                     help=f"A constant of the law ({', '.join(_CONSTANT_NAMES)}; [N s/m], [-], [T]); repeatable.")(f)
    f = click.option("--gain", default="paper", show_default=True, metavar="paper|design|lmi|K1,K2",
                     help="hinf: the gain on (tire deflection, body velocity): the published K, our design, our LMI "
                          "gain, or two numbers [N/m, N s/m].")(f)
    f = click.option("--strategy", type=LawChoice(), default="passive-off", show_default=True,
                     help="The controller: any strategy of one device (not active or lqr, which act on a whole "
                          "car).")(f)
    return f


def _export_step_options(f):
    """The exported material's update and the field actuator (export c and export fmu)."""
    f = click.option("--slew-rate", type=Quantity("T/s", 0.0, 1e9), default=0.0, show_default=True,
                     help="Actuator slew limit [T/s] (0: none).")(f)
    f = click.option("--tau-b", "tau_b", type=Quantity("s", 0.0, 10.0), default=0.0, show_default=True,
                     help="Actuator lag [s] (0: none).")(f)
    return click.option("--maxwell-update", type=click.Choice(["exact", "paper"]), default="exact", show_default=True,
                        help="exact: exact for linear strain over a step; paper: Eq. (6) as printed.")(f)


def _mount_law(strategy, gain, constants, force_mode, predictor, opts, seed=0):
    from .control.laws import LawConstants
    from .export.c_library import MountLaw

    K = _gain(gain, seed) if strategy == "hinf" else PAPER_HINF_K
    c = LawConstants(float(opts.B_lower), float(opts.B_upper), tuple(K), **constants)
    law = MountLaw(strategy, c, force_mode, predictor)
    law.arrays(opts)  # an unknown or whole-vehicle strategy is refused now
    return law


@export.command("c")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, required=True,
              help="Folder for msrubber_material.h/.c, msrubber_mount.h/.c, the generated msrubber_params.h and the "
                   "examples example_main.c and mount_main.c.")
@click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step of MSR_DT [s].")
@_export_step_options
@click.option("--device", "device_file", type=click.Path(dir_okay=False), default=None,
              help="The device of MSR_DEVICE_INIT: a JSON object with the device keys (a vehicle file's device), or "
                   "a quarter-car vehicle file. Default: the paper's (Sec. 4.1).")
@click.option("--no-compile", is_flag=True, help="Write the sources only (no compiler needed; no code size).")
@click.option("--json", "as_json", is_flag=True,
              help="Print {folder, files, n_maxwell, n_grid, method, state_bytes, mount_state_bytes, code_bytes, "
                   "worst_case_evaluations_per_step, worst_case_operations_per_step, compiler}.")
@_export_law_options
@_inverse_model_options
def export_c(params, out_dir, dt, maxwell_update, tau_b, slew_rate, device_file, no_compile, as_json, method, b_lower,
             b_upper, tol, n_grid, strategy, gain, constants, force_mode, predictor):
    """Write the C99 library of the material, the inverse model, the actuator and the mount with its
    controller (--strategy), with the parameters in a generated header; compile it with the system C
    compiler (-std=c99 -Wall -Wextra -Werror -O2) and print its sizes."""
    from pathlib import Path

    from .export.c_library import compile_library, find_c_compiler, write_c_library

    material = _load_params(params, "maxwell")
    device = _ms_rubber_device(device_file, "export c writes the MS-rubber device (the MR damper's C code is not "
                                            "written yet)")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    if not no_compile and find_c_compiler() is None:
        raise click.UsageError("no C compiler found (set CC, or install gcc); give --no-compile to write the "
                               "sources only")
    origin = params or "wang2021-round3"
    law = _mount_law(strategy, gain, constants, force_mode, predictor, opts)
    lib = write_c_library(material, Path(out_dir), origin=origin, dt=dt, exact=maxwell_update == "exact",
                          method=method, inverse=opts, tau_b=tau_b, slew=slew_rate, device=device, law=law)
    if not no_compile:
        lib = compile_library(lib)
    if as_json:
        _emit_json(lib.to_dict())
        return
    click.echo(f"wrote {', '.join(Path(f).name for f in lib.files)} in {lib.folder}")
    click.echo(f"state {lib.state_bytes} bytes (the mount with its controller "
               f"{lib.mount_state_bytes if lib.mount_state_bytes is not None else '-'}); code {lib.code_bytes if lib.code_bytes is not None else '-'} bytes"
               f"{' (' + lib.compiler + ')' if lib.compiler else ''}; worst case per step "
               f"{lib.worst_evaluations} material evaluations, about {lib.worst_operations} floating-point operations "
               f"({lib.method} inverse, {lib.n_grid}-point grid)")


@export.command("fmu")
@click.option("--out", "out_file", type=click.Path(dir_okay=False), callback=_out_file, required=True,
              metavar="FILE.fmu", help="The FMU (an FMI 2.0 co-simulation archive; its name ends in .fmu).")
@click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True,
              help="Default communication step [s] (any step works).")
@_export_step_options
@click.option("--device", "device_file", type=click.Path(dir_okay=False), default=None,
              help="The device (its geometry becomes the FMU's parameters): a JSON object with the device keys, "
                   "or a quarter-car vehicle file. Default: the paper's (Sec. 4.1).")
@click.option("--no-compile", is_flag=True, help="A source FMU only (no binary; no compiler needed).")
@click.option("--json", "as_json", is_flag=True,
              help="Print {fmu, guid, binary, compiler, strategy, fmi_version, model_identifier}.")
@_export_law_options
@_inverse_model_options
def export_fmu(params, out_file, dt, maxwell_update, tau_b, slew_rate, device_file, no_compile, as_json, method,
               b_lower, b_upper, tol, n_grid, strategy, gain, constants, force_mode, predictor):
    """Write the mount and its controller as an FMI 2.0 co-simulation FMU, with its C sources inside and the
    Linux x86-64 binary (guide: "Using the device in your own vehicle model"). Inputs: deflection,
    deflection_velocity, body_velocity, wheel_velocity, tire_deflection; outputs: force, field,
    desired_force, rubber_force, saturated."""
    from pathlib import Path

    from .export.c_library import find_c_compiler
    from .export.fmu import write_fmu

    material = _load_params(params, "maxwell")
    device = _ms_rubber_device(device_file, "export fmu writes the MS-rubber device (the MR damper's C code is not "
                                            "written yet)")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    if not str(out_file).endswith(".fmu"):
        raise click.BadParameter(f"{out_file!r}: an FMU's file name ends in .fmu", param_hint="--out")
    if not no_compile and find_c_compiler() is None:
        raise click.UsageError("no C compiler found (set CC, or install gcc); give --no-compile for a source FMU")
    law = _mount_law(strategy, gain, constants, force_mode, predictor, opts)
    fmu = write_fmu(material, Path(out_file), origin=params or "wang2021-round3", dt=dt,
                    exact=maxwell_update == "exact", method=method, inverse=opts, tau_b=tau_b, slew=slew_rate,
                    device=device, law=law, compile=not no_compile)
    if as_json:
        _emit_json(fmu.to_dict())
        return
    click.echo(f"wrote {fmu.path} (FMI 2.0 co-simulation, {strategy}; "
               f"{'sources and ' + fmu.binary if fmu.binary else 'sources only'})")


@cli.group()
def study():
    """Studies: your material, vehicle, control and roads in one TOML file, run with caching.

    `study init` writes a commented template, `study check` validates a file, `study run` runs it
    (fit -> H-infinity design -> every strategy on every road -> report). See the README, "Your own
    study".
    """


@study.command("init")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False), callback=_out_file)
@click.option("--from", "source", type=click.Choice(["template", "paper"]), default="template", show_default=True,
              help="template: every key with its default and unit; paper: the study of Wang et al. (2021).")
@click.option("--overwrite", is_flag=True, help="Replace FILE if it exists.")
def study_init(file, source, overwrite):
    """Write a study file to start from."""
    from pathlib import Path

    from ._io import atomic_write_text
    from .study import paper_study_text, study_template

    if Path(file).exists() and not overwrite:
        raise click.UsageError(f"{file} exists; give --overwrite to replace it")
    atomic_write_text(file, paper_study_text() if source == "paper" else study_template())
    click.echo(f"wrote {file}; check it with `msrubber study check {file}`", err=True)


@study.command("check")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the study with every default filled in (JSON).")
def study_check(file, as_json):
    """Validate a study file without running it (an error names the key and its line)."""
    from .study import load_study

    st = load_study(file)
    if as_json:
        _emit_json(st.to_dict())
        return
    roads = ", ".join(f"{r.name} ({r.kind}" + (f", {r.realizations} realisations" if r.realizations > 1 else "") + ")"
                      for r in st.roads)
    click.echo(f"{file}: ok: study {st.name}, {len(st.strategies)} strategies on {len(st.roads)} roads: {roads}")


@study.command("run")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Output folder (default: <study name>-out). Its .cache makes a rerun cheap and resumes an "
                   "interrupted run.")
@click.option("--workers", type=click.IntRange(1, 1024), default=None,
              help="Local worker processes of the Monte Carlo roads (default: all cores).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run the Monte Carlo roads on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")
@click.option("--force", is_flag=True, help="Ignore the cache: run every stage again.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: parameters, hinf {gamma, K, ...}, results -> road -> strategy -> metric -> "
                   "{mean, ci95, n}, report (its path), stages.")
@_quiet_option
def study_run(file, out_dir, workers, scheduler, force, as_json, quiet):
    """Run a study: fit (if data is given), H-infinity design, every strategy on every road, report.

    Writes report.md, parameters.json, hinf.json, results.csv, stages.json, the study file as run
    and, per road, roads/<name>/ with the time series or realisations and a figure.
    """
    import os

    from .study import load_study
    from .study.pipeline import run_study

    st = load_study(file)
    say = (lambda m: None) if (quiet or as_json) else (lambda m: click.echo(m, err=True))
    res = run_study(st, out_dir, workers=workers or os.cpu_count(), scheduler=scheduler, force=force, progress=say,
                    progress_bars=not (quiet or as_json))
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary())


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class _Warnings:
    """msrubber's warnings of one command, one line each (once per message); others stay silent. They are
    printed when the command succeeds; a failing command prints only its one-line error."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def show(self, message, category, filename, lineno, file=None, line=None):
        from .exceptions import MSRubberWarning

        text = f"msrubber: warning: {_one_line(message)}"
        if issubclass(category, MSRubberWarning) and text not in self.lines:
            self.lines.append(text)

    def flush(self) -> None:
        for text in self.lines:
            click.echo(text, err=True)
        self.lines.clear()


def _interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is anywhere in the chain of causes of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _fail(message: str, code: int = 2):
    click.echo(f"msrubber: error: {_one_line(message)}", err=True)
    sys.exit(code)


def main(argv=None) -> None:
    """Entry point of the ``msrubber`` console script.

    Every command runs in one output transaction (its files appear all or none) and ends with status 0,
    2 (one line ``msrubber: error: ...`` on stderr) or 130 (interrupted). With ``MSRUBBER_DEBUG=1`` an
    unexpected exception shows its traceback instead of one line.
    """
    import os
    import warnings

    from ._io import output_transaction

    debug = os.environ.get("MSRUBBER_DEBUG", "") not in ("", "0")
    shown = _Warnings()
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = shown.show
        try:
            with output_transaction():
                cli.main(args=argv, prog_name="msrubber", standalone_mode=False)
            shown.flush()
        except click.exceptions.Exit as exc:
            shown.flush()
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            _fail("interrupted", 130)
        except click.ClickException as exc:
            _fail(exc.format_message())
        except MSRubberError as exc:
            _fail(str(exc))
        except KeyboardInterrupt:
            _fail("interrupted", 130)
        except MemoryError:
            _fail("out of memory; use a shorter record, fewer realisations or a coarser grid")
        except RecursionError:
            _fail("the input is nested too deeply")
        except Exception as exc:  # noqa: BLE001 - the CLI's promise: one line, never a traceback
            if _interrupted(exc):  # Ctrl-C inside compiled code comes back wrapped (SystemError from numba)
                _fail("interrupted", 130)
            if debug:
                raise
            where = exc.__traceback__
            while where is not None and where.tb_next is not None:
                where = where.tb_next
            loc = f" at {os.path.basename(where.tb_frame.f_code.co_filename)}:{where.tb_lineno}" if where else ""
            _fail(f"internal error ({type(exc).__name__}{loc}: {exc}); please report it (MSRUBBER_DEBUG=1 shows the "
                  "traceback)")


if __name__ == "__main__":  # pragma: no cover
    main()
