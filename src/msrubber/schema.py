"""The configuration schema: one table of the values that a run is configured with, and one validation.

A run's values reach msrubber by four doors: a study file (TOML), a vehicle or device file (JSON), the
command line's options and the Python API's configurations (:class:`~msrubber.experiments.montecarlo.
MonteCarloConfig`, :class:`~msrubber.experiments.tuning.EvaluationSetup`, :class:`~msrubber.scenario.
ControlSetup`). Every door checks a value of :data:`FIELDS` with :func:`check`, so that a value has one
rule (its type, unit and bounds) and one message, whichever door it came through::

    study.toml: roads[1].speed_kmh = -60 (line 27): must be > 0 km/h
    speed_kmh = -60: must be > 0 km/h

The error is a :class:`~msrubber.exceptions.ConfigError`, which carries the ``key`` (a key path such as
``roads[1].speed_kmh``, or a command-line option such as ``--speed-kmh``), its ``line`` (1-based, in a
file; None elsewhere) and the ``origin`` (the file). :func:`json_key_lines` gives the line of every key
path of a JSON text, for the vehicle and device files; the study's TOML has its own finder
(:mod:`msrubber.study.spec`).

The bounds are generous on purpose (:mod:`msrubber.limits`): they catch wrong units and typing errors,
not an engineer's design.
"""

from __future__ import annotations

import difflib
import json
import math
from dataclasses import dataclass

import numpy as np

from .exceptions import ConfigError
from .limits import MAX_FIELD_T, MAX_REALIZATIONS, MAX_SEED, MAX_SPEED_KMH, MIN_DT_S

__all__ = ["Field", "FIELDS", "FORCE_MODES", "INVERSE_METHODS", "TRACKS", "MAX_SEAT_M", "check", "check_number",
           "check_choice", "number_rule", "check_field_range", "check_seat", "show", "located", "json_key_lines",
           "line_of"]

#: the force laws of the linearised device (Eq. 30): "linear+u" (the linear spring plus the control
#: force) or "u" (the control force alone)
FORCE_MODES = ("linear+u", "u")
#: the inverse model's methods: "robust" (a grid scan and Brent) or "bisection" (the paper's Eqs. 12-18)
INVERSE_METHODS = ("robust", "bisection")
#: the full car's right-hand random track: the same as the left, independent, or correlated
TRACKS = ("identical", "independent", "correlated")


@dataclass(frozen=True)
class Field:
    """One configuration value: its unit and bounds, or its choices.

    ``low`` and ``high`` bound a number (``low_open``: the bound itself is refused); ``integer`` asks for
    an integer; ``choices`` makes it a string of these. ``doc`` is what the value is. Every number is
    finite (a result that holds it must be writable as JSON).
    """

    name: str
    doc: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    integer: bool = False
    choices: tuple | None = None

    @property
    def option(self) -> str:
        """The command-line option of the value, e.g. ``--speed-kmh``."""
        return "--" + self.name.lower().replace("_", "-")


def _fields(*fields: Field) -> dict[str, Field]:
    return {f.name: f for f in fields}


#: the shared values of a run, by their name in the study file and the Python API
FIELDS: dict[str, Field] = _fields(
    Field("speed_kmh", "vehicle speed", "km/h", 0.0, MAX_SPEED_KMH, low_open=True),
    Field("gq", "road roughness Gq(n0) at n0 = 0.1 1/m (Eq. 49)", "m^3", 0.0, 1.0, low_open=True),
    Field("duration", "length of a record", "s", 0.0, None, low_open=True),
    Field("dt", "time step", "s", MIN_DT_S, 1.0),
    Field("realizations", "random-road realisations", "", 1, MAX_REALIZATIONS, integer=True),
    Field("seed", "seed of the random inputs", "", 0, MAX_SEED, integer=True),
    Field("B_lower", "lowest field of the device (passive-off's)", "T", 0.0, MAX_FIELD_T),
    Field("B_upper", "highest field of the device (passive-on's)", "T", 0.0, MAX_FIELD_T, low_open=True),
    Field("force_mode", "force law of the linearised device (Eq. 30)", choices=FORCE_MODES),
    Field("inverse_method", "method of the inverse model", choices=INVERSE_METHODS),
    Field("tracks", "the full car's right-hand random track", choices=TRACKS),
    Field("tau_B", "time constant of the field's first-order lag", "s", 0.0, 1e3),
    Field("slew_rate", "largest rate of change of the field (0: no limit)", "T/s", 0.0, 1e9),
    Field("resistance", "coil resistance", "ohm", 0.0, 1e6),
    Field("tesla_per_ampere", "field per coil current", "T/A", 0.0, 1e3, low_open=True),
    Field("alpha", "H-infinity weight on the body acceleration (Eq. 27)", "", 0.0, 1e6),
    Field("beta", "H-infinity weight on the suspension deflection (Eq. 27)", "", 0.0, 1e6),
)


# ------------------------------------------------------------------------------------- messages
def show(value) -> str:
    """A value as a file would spell it (``true``, ``1e-06``, ``"text"``, ``[1, 2]``)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}" if math.isfinite(value) else str(float(value))
    if isinstance(value, (str, list, dict)):
        try:
            return json.dumps(value)
        except (TypeError, ValueError):
            return repr(value)
    if isinstance(value, tuple):
        return show(list(value))
    return repr(value)


def located(key: str, value, why: str, *, origin: str | None = None, line: int | None = None,
            error: type[Exception] = ConfigError) -> ConfigError:
    """The error of ``key = value``: ``origin: key = value (line N): why`` (origin and line where known).

    ``error`` is :class:`~msrubber.exceptions.ConfigError` or another error class of msrubber (a device's
    :class:`~msrubber.exceptions.ParameterError`); ``key``, ``line`` and ``origin`` are set on it either way.
    """
    where = "" if line is None else f" (line {line})"
    head = "" if origin is None else f"{origin}: "
    exc = error(f"{head}{key} = {show(value)}{where}: {why}")
    exc.key, exc.line, exc.origin = key, line, origin  # (also on an error class other than ConfigError)
    return exc


# ------------------------------------------------------------------------------------- validation
def number_rule(value, unit: str, low, high, low_open: bool, integer: bool):
    """``(number, None)`` for a value within its rule, else ``(None, why)``."""
    u = f" {unit}" if unit else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None, f"must be {'an integer' if integer else 'a number'}" + (f" [{unit}]" if unit else "")
    if integer:
        if not isinstance(value, (int, np.integer)):  # 3.0 is not an integer: nothing is coerced
            return None, "must be an integer"
        v = int(value)
    else:
        v = float(value)
        if not math.isfinite(v):
            return None, "must be finite"
    if low is not None and (v <= low if low_open else v < low):
        return None, f"must be {'>' if low_open else '>='} {low:g}{u}"
    if high is not None and v > high:
        return None, f"must be <= {high:g}{u}"
    return v, None


def check_number(key: str, value, *, unit: str = "", low=None, high=None, low_open: bool = False,
                 integer: bool = False, origin: str | None = None, line: int | None = None,
                 error: type[Exception] = ConfigError):
    """``value`` as a float (an int with ``integer``) within its bounds; a bool or a string is not a number.

    Raises
    ------
    ConfigError
        (or ``error``) naming ``key``, the value, the unit and the rule that it breaks.
    """
    v, why = number_rule(value, unit, low, high, low_open, integer)
    if why is not None:
        raise located(key, value, why, origin=origin, line=line, error=error)
    return v


def check_choice(key: str, value, choices, *, origin: str | None = None, line: int | None = None,
                 error: type[Exception] = ConfigError) -> str:
    """``value`` if it is one of ``choices`` (a string); else an error with the closest choice."""
    if not isinstance(value, str):
        raise located(key, value, f"must be a string: one of {', '.join(choices)}", origin=origin, line=line,
                      error=error)
    if value not in choices:
        close = difflib.get_close_matches(value, choices, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise located(key, value, f"choose one of {', '.join(choices)}{hint}", origin=origin, line=line, error=error)
    return value


def check(name: str, value, *, key: str | None = None, origin: str | None = None, line: int | None = None,
          error: type[Exception] = ConfigError, **narrow):
    """``value`` checked against :data:`FIELDS` ``[name]``; ``key`` names it in the error (default ``name``).

    ``narrow`` tightens the field's bounds for one use (``low=2``: a confidence interval needs two
    realisations); it can only tighten them.

    Raises
    ------
    ConfigError
        (or ``error``) naming the key, the value and the rule (and the file and line where given).
    """
    f = FIELDS[name]
    key = name if key is None else key
    if f.choices is not None:
        return check_choice(key, value, f.choices, origin=origin, line=line, error=error)
    low, high = narrow.get("low", f.low), narrow.get("high", f.high)
    if (f.low is not None and (low is None or low < f.low)) or (f.high is not None and (high is None or high > f.high)):
        raise ValueError(f"check({name!r}): narrow may only tighten the bounds [{f.low}, {f.high}]")
    return check_number(key, value, unit=f.unit, low=low, high=high, low_open=f.low_open and low == f.low,
                        integer=f.integer, origin=origin, line=line, error=error)


def check_field_range(key: str, value, *, origin: str | None = None, line: int | None = None,
                      error: type[Exception] = ConfigError) -> tuple[float, float]:
    """A field range ``[lower, upper]`` [T]: each end by :data:`FIELDS` (``B_lower``, ``B_upper``), lower < upper."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise located(key, value, "must be two numbers [lower, upper] [T]", origin=origin, line=line,
                      error=error) from None
    for v, name, end in ((lo, "B_lower", "the lower"), (hi, "B_upper", "the upper")):
        f = FIELDS[name]
        _, why = number_rule(v, "T", f.low, f.high, f.low_open, False)
        if why is not None:
            limit = " (the physical limit, msrubber.limits.MAX_FIELD_T)" if why.startswith("must be <=") else ""
            raise located(key, value, f"{end} bound {why}{limit}", origin=origin, line=line, error=error)
    if not float(lo) < float(hi):
        raise located(key, value, "must be [lower, upper] with upper > lower [T]", origin=origin, line=line,
                      error=error)
    return float(lo), float(hi)


#: the largest distance of a seat point from the centre of mass [m]
MAX_SEAT_M = 10.0


def check_seat(key: str, value, *, origin: str | None = None, line: int | None = None,
               error: type[Exception] = ConfigError) -> tuple[float, float]:
    """A seat point ``(x, y)`` [m] from the centre of mass, each within :data:`MAX_SEAT_M`."""
    try:
        x, y = value
    except (TypeError, ValueError):
        raise located(key, value, "must be two numbers (x, y) [m]", origin=origin, line=line, error=error) from None
    for v in (x, y):
        check_number(key, v, unit="m", origin=origin, line=line, error=error)
        if abs(float(v)) > MAX_SEAT_M:
            raise located(key, value, f"must lie within {MAX_SEAT_M:g} m of the centre of mass [m]", origin=origin,
                          line=line, error=error)
    return float(x), float(y)


# ------------------------------------------------------------------------------------- lines of JSON
def json_key_lines(text: str) -> dict[str, int]:
    """Line (1-based) of every key path of a JSON text, e.g. ``front.device.layers`` -> 12; an array's
    entries are ``name[i]``. The text must be valid JSON (:func:`msrubber._io.read_json` has read it)."""
    lines: dict[str, int] = {}
    decoder = json.JSONDecoder()
    n = len(text)

    def skip(i):
        while i < n and text[i] in " \t\r\n":
            i += 1
        return i

    def line(i):
        return text.count("\n", 0, i) + 1

    def value(i, path):
        i = skip(i)
        ch = text[i] if i < n else ""
        if ch == "{":
            i = skip(i + 1)
            if text[i] == "}":
                return i + 1
            while True:
                i = skip(i)
                key, j = decoder.raw_decode(text, i)  # the key (a JSON string)
                sub = f"{path}.{key}" if path else str(key)
                lines.setdefault(sub, line(i))
                i = skip(j)
                i = value(i + 1, sub)  # past ':'
                i = skip(i)
                if text[i] == "}":
                    return i + 1
                i += 1  # ','
        if ch == "[":
            i = skip(i + 1)
            if text[i] == "]":
                return i + 1
            k = 0
            while True:
                i = skip(i)
                sub = f"{path}[{k}]"
                lines.setdefault(sub, line(i))
                i = skip(value(i, sub))
                if text[i] == "]":
                    return i + 1
                i, k = i + 1, k + 1
        _, j = decoder.raw_decode(text, i)
        return j

    try:
        value(0, "")
    except (ValueError, IndexError):  # not valid JSON: no lines (the reader reports the syntax error)
        return {}
    return lines


def line_of(key: str | None, lines: dict[str, int]) -> int | None:
    """The line of ``key`` in ``lines``, else of its nearest parent (``a.b[2].c`` -> ``a.b[2]`` -> ``a.b``)."""
    while key:
        if key in lines:
            return lines[key]
        cut = max(key.rfind("."), key.rfind("["))
        key = key[:cut] if cut > 0 else ""
    return None
