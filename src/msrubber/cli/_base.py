"""The command line's shared pieces: the ``msrubber`` group, option types with units, and the options and
conversions that several command groups use."""

from __future__ import annotations

import json

import click
import numpy as np

from ..control.laws import LawNames
from ..parameter_sets import wang2021
from ..schema import FIELDS, FORCE_MODES, INVERSE_METHODS, TRACKS, number_rule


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


class Quantity(click.ParamType):
    """A finite float with its unit and physical bounds (NaN, inf and out-of-range values are refused), by
    the one rule of :func:`msrubber.schema.number_rule`; :meth:`of` takes a shared value's bounds from
    :data:`msrubber.schema.FIELDS`."""

    name = "FLOAT"

    def __init__(self, unit: str, low=None, high=None, low_open=False, high_open=False):
        self.unit, self.low, self.high, self.low_open, self.high_open = unit, low, high, low_open, high_open

    @classmethod
    def of(cls, name: str) -> Quantity:
        """The option type of the shared value ``name`` (a key of :data:`msrubber.schema.FIELDS`)."""
        f = FIELDS[name]
        return cls(f.unit, f.low, f.high, low_open=f.low_open)

    def check(self, v: float, raw, param, ctx) -> float:
        _, why = number_rule(v, self.unit, self.low, self.high, self.low_open, False)
        if why is None and self.high_open and self.high is not None and v == self.high:
            why = f"must be < {self.high:g}" + (f" {self.unit}" if self.unit else "")
        if why is not None:
            self.fail(f"{v!r} {why}" if why != "must be finite" else f"{raw!r} is not a finite number", param, ctx)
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
# the shared values: the one schema's bounds (msrubber.schema.FIELDS)
SEED = click.IntRange(FIELDS["seed"].low, FIELDS["seed"].high)
TIME_STEP = Quantity.of("dt")
DURATION = Quantity.of("duration")
SPEED = Quantity.of("speed_kmh")
GQ = Quantity.of("gq")
FIELD = Quantity.of("B_lower")
FIELD_UPPER = Quantity.of("B_upper")
TAU_B = Quantity.of("tau_B")
SLEW_RATE = Quantity.of("slew_rate")
TESLA_PER_AMPERE = Quantity.of("tesla_per_ampere")
WEIGHT = {"alpha": Quantity.of("alpha"), "beta": Quantity.of("beta")}
FORCE_MODE = click.Choice(FORCE_MODES)
INVERSE_METHOD = click.Choice(INVERSE_METHODS)


def _out_file(ctx, param, value):
    """Refuse, before any work, an output file that cannot be written."""
    if value is not None:
        from .._io import check_writable

        check_writable(value)
    return value


def _out_dir(ctx, param, value):
    """Refuse, before any work, an output folder that cannot be written."""
    if value is not None:
        from .._io import check_writable

        check_writable(value, folder=True)
    return value


def _quiet_option(f):
    return click.option("-q", "--quiet", is_flag=True, help="No progress messages or bars on stderr.")(f)


def _load_params(params: str | None, model: str):
    from ..scenario import resolve_parameters

    return resolve_parameters(params, model)


def _jsonable(obj, path="result"):
    """``obj`` with numpy scalars and arrays as Python values; refuses a non-finite number (naming it)."""
    from ..exceptions import NumericalError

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


def _positive_int(value: str, name: str) -> int:
    try:
        v = int(value)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not an integer or 'auto'", param_hint=name) from None
    if v < 1:
        raise click.BadParameter(f"{v} must be >= 1", param_hint=name)
    return v


def _inverse_options(b_lower, b_upper, tol, n_grid):
    from ..inverse import InverseOptions

    return InverseOptions(B_lower=b_lower, B_upper=b_upper, tol=tol, n_grid=n_grid)


def _inverse_model_options(f):
    f = click.option("--n-grid", type=click.IntRange(2, 10_000), default=9, show_default=True,
                     help="Robust method: fields scanned for sign changes.")(f)
    f = click.option("--tol", type=Quantity("T", 0.0, 1.0, low_open=True), default=1e-6, show_default=True,
                     help="Tolerance on the field [T].")(f)
    f = click.option("--b-upper", type=FIELD_UPPER, default=wang2021.FIELD_RANGE_T[1], show_default=True,
                     help="Upper field bound [T].")(f)
    f = click.option("--b-lower", type=FIELD, default=0.0, show_default=True, help="Lower field bound [T], >= 0.")(f)
    f = click.option("--params", "params", default=None, metavar="FILE.json|NAME",
                     help="Material parameters (Maxwell model): a JSON file or a built-in set name. "
                          "Default: wang2021-round3.")(f)
    f = click.option("--method", type=INVERSE_METHOD, default="robust", show_default=True,
                     help="bisection: the paper's Eqs. (12)-(18); robust: grid scan + Brent, root nearest the "
                          "previous field.")(f)
    return f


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
    from ..roads import iso8608_gq, road_from_csv
    from ..scenario import paper_bump, paper_random_road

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


def _gain(gain: str, seed: int, vehicle="quarter"):
    """The hinf/active gain of ``--gain``: the published K (at every corner), two numbers (at every corner), or
    a design (:func:`msrubber.scenario.design_gain`): for the paper's quarter car (``"quarter"``; with one
    device, decentralised is the full design) or a vehicle model, centralised or decentralised (each device
    on its own corner's tire deflection and body velocity), bounded at 1e5 in plant units (docs V2)."""
    from ..scenario import design_gain, is_paper_car

    quarter = is_paper_car(vehicle)
    if gain == "paper":
        return wang2021.HINF_K
    if gain in ("design", "decentralised", "lmi"):
        option = ("lmi" if gain == "lmi" else "design") if quarter else gain
        K = np.ravel(design_gain(vehicle, option, seed=seed).K)
        return tuple(K) if quarter else K.tolist()
    vals = FLOATS.convert(gain, None, None)
    if len(vals) != 2:
        raise click.BadParameter(f"{gain!r}: give 'paper', 'design', 'decentralised', 'lmi' or two gains K1,K2"
                                 + ("" if quarter else " for every corner"), param_hint="--gain")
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
    f = click.option("--tracks", type=click.Choice(TRACKS), default="correlated",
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
    from ..vehicle.model import load_device

    device = load_device(device_file)
    if device.type_name != "ms-rubber":
        raise click.BadParameter(f"{device_file!r} is an {device.type_name} device; {why}", param_hint="--device")
    return device
