"""Study files: one TOML file that describes a whole study (material, vehicle, control, roads).

:func:`load_study` reads a file with the standard library's :mod:`tomllib`, checks every key and
returns a :class:`Study`, whose fields are plain, validated, SI values with every default filled in.
A wrong key or value raises :class:`StudyError` naming the key and its line::

    study.toml: roads[1].speed_kmh = -60 (line 27): must be > 0

The keys, their defaults and units are those of the template (``msrubber study init``;
:func:`study_template`). Paths are relative to the study file.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

from .._io import read_text
from ..control.laws import uses_hinf_gain
from ..control.strategies import ALL_STRATEGIES, MEASUREMENT_ROWS, PAPER_STRATEGIES
from ..exceptions import ConfigError, InputError, MSRubberError
from ..identification import read_modulus_csv
from ..identification.records import read_record_csv
from ..limits import check_record
from ..materials import load_parameters
from ..parameter_sets import DEFAULT_MAXWELL, available_parameter_sets, wang2021
from ..roads import iso8608_gq, road_from_csv
from ..scenario import check_constants
from ..schema import check, check_choice, check_field_range, check_number, check_seat, located
from ..vehicle.device import MR_DAMPER_PARALLEL_STIFFNESS
from ..vehicle.model import BUILTIN_VEHICLES, load_vehicle

__all__ = ["Study", "RoadSpec", "StudyError", "load_study", "parse_study", "study_template", "paper_study_text",
           "ROAD_KINDS", "GAINS"]

ROAD_KINDS = ("bump", "random", "file")
#: the gain of the hinf and active strategies: a design for the study's plant, or a given one
GAINS = ("design", "decentralised", "lmi", "paper")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


class StudyError(ConfigError):
    """A study file's key has a wrong value; ``key`` and ``line`` (1-based, or None) locate it."""


# ------------------------------------------------------------------------------------- line numbers
def _strip_comment(line: str) -> str:
    """``line`` without a trailing ``#`` comment (a ``#`` inside a quoted string is kept)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def _key_lines(text: str) -> dict[str, int]:
    """Line number (1-based) of every key path of a TOML text, e.g. ``roads[1].speed_kmh`` -> 27.

    tomllib reports no positions for valid documents, so this reads the keys' positions from the text:
    table headers, arrays of tables, ``key = value`` and the keys of one-line inline tables. A key it
    cannot place is reported without a line.
    """
    lines: dict[str, int] = {}
    table: list[str] = []
    counts: dict[str, int] = {}
    key_re = re.compile(r"^\s*([A-Za-z0-9_\-\".' ]+?)\s*=")
    for no, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        if line.startswith("[["):
            name = line.strip("[] ").strip()
            counts[name] = counts.get(name, -1) + 1
            table = [f"{name}[{counts[name]}]"]
            lines.setdefault(table[0], no)
            continue
        if line.startswith("["):
            name = line.strip("[] ").strip()
            parts = name.split(".")
            # a sub-table of the last element of an array of tables ([roads.fit] after [[roads]])
            if parts[0] in counts:
                parts[0] = f"{parts[0]}[{counts[parts[0]]}]"
            table = parts
            lines.setdefault(".".join(table), no)
            continue
        m = key_re.match(line)
        if not m:
            continue
        key = ".".join(table + [k.strip().strip("\"'") for k in m.group(1).split(".")])
        lines.setdefault(key, no)
        rest = line[m.end():].strip()
        if rest.startswith("{"):  # an inline table on one line: its keys share the line
            for inner in re.finditer(r"([A-Za-z0-9_\-]+)\s*=", rest):
                lines.setdefault(f"{key}.{inner.group(1)}", no)
    return lines


# ------------------------------------------------------------------------------------- reading
class _Section:
    """A table of the study file at ``path``; takes its keys one by one and refuses the rest."""

    def __init__(self, data, path: str, lines: dict[str, int], origin: str):
        self.path, self.lines, self.origin = path, lines, origin
        if not isinstance(data, dict):
            self.fail(None, data, "must be a table")
        self.data = data
        self.taken: set[str] = set()

    def key(self, name: str | None) -> str:
        if name is None:
            return self.path
        return f"{self.path}.{name}" if self.path else name

    def line_of(self, key: str) -> int | None:
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key.rpartition(".")[0]  # an entry of an array: the array's line
        return None

    def fail(self, name: str | None, value, why: str):
        key = self.key(name)
        raise located(key, value, why, origin=self.origin, line=self.line_of(key), error=StudyError)

    def _where(self, name: str) -> dict:
        key = self.key(name)
        return {"origin": self.origin, "line": self.line_of(key), "error": StudyError}

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default=None):
        self.taken.add(name)
        return self.data.get(name, default)

    def number(self, name, default, *, low=None, high=None, low_open=False, unit="", integer=False):
        if name not in self.data:
            self.taken.add(name)
            return default
        return check_number(self.key(name), self.raw(name), unit=unit, low=low, high=high, low_open=low_open,
                            integer=integer, **self._where(name))

    def field(self, name, default, schema_name: str | None = None, **narrow):
        """The value of key ``name`` by the rule of :data:`msrubber.schema.FIELDS` ``[schema_name or name]``."""
        if name not in self.data:
            self.taken.add(name)
            return default
        return check(schema_name or name, self.raw(name), key=self.key(name), **self._where(name), **narrow)

    def text(self, name, default, choices=None):
        if name not in self.data:
            self.taken.add(name)
            return default
        v = self.raw(name)
        if choices is None:
            if not isinstance(v, str):
                self.fail(name, v, "must be a string")
            return v
        return check_choice(self.key(name), v, choices, **self._where(name))

    def flag(self, name, default):
        if name not in self.data:
            self.taken.add(name)
            return default
        v = self.raw(name)
        if not isinstance(v, bool):
            self.fail(name, v, "must be true or false")
        return v

    def path_value(self, name, base: Path, default=None):
        if name not in self.data:
            self.taken.add(name)
            return default
        v = self.raw(name)
        if not isinstance(v, str) or not v.strip():
            self.fail(name, v, "must be a file path (relative to the study file)")
        p = Path(v).expanduser()
        p = p if p.is_absolute() else base / p
        if p.is_dir():
            self.fail(name, v, f"is a folder, not a file ({p})")
        if not p.is_file():
            self.fail(name, v, f"no such file ({p})")
        return str(p)

    def sub(self, name: str, default=None) -> _Section:
        v = self.raw(name, {} if default is None else default)
        return _Section(v, self.key(name), self.lines, self.origin)

    def done(self) -> None:
        """Refuse the keys that nobody took (a typo must not be silently ignored)."""
        for k in self.data:
            if k not in self.taken:
                close = difflib.get_close_matches(k, sorted(self.taken), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                where = f"[{self.path}]" if self.path else "the top level"
                self.fail(k, self.data[k], f"unknown key in {where}{hint}; known: {', '.join(sorted(self.taken))}")


# ------------------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class RoadSpec:
    """One road of a study. Lengths [m], speed [km/h], durations [s], Gq(n0) [m^3].

    ``kind`` is ``bump`` (Eq. 48: ``height``, ``length``), ``random`` (Eq. 49: ``gq``, over
    ``realizations`` road realisations from ``seed``; ``tracks`` for a full car) or ``file`` (a profile
    CSV ``file``; ``right_file`` for a full car's right-hand track).
    """

    name: str
    kind: str
    speed_kmh: float | None
    duration: float | None
    dt: float
    height: float = wang2021.BUMP["height"]
    length: float = wang2021.BUMP["length"]
    gq: float = wang2021.RANDOM_ROAD["gq"]
    road_class: str | None = None
    realizations: int = 1
    seed: int = 0
    tracks: str = "correlated"
    file: str | None = None
    right_file: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Study:
    """A validated study. Every field is filled in (the defaults of the template); SI units except
    speeds [km/h]. ``origin`` is the study file (or ``"<string>"``), ``text`` its content as read."""

    name: str
    seed: int
    material_params: str | None
    material_data: str | None
    fit: dict
    vehicle: str
    seat: tuple
    tracks: str
    strategies: tuple
    gain: object
    alpha: float
    beta: float
    measure: tuple
    hinf_seed: int
    field_range_T: tuple
    force_mode: str
    inverse_method: str
    actuator: dict
    constants: dict
    dt: float
    roads: tuple
    origin: str = "<string>"
    text: str = ""
    description: str = ""
    lines: dict = field(default_factory=dict, repr=False, compare=False)
    #: rig records to fit the material to (``[material] records``), records only predicted, and the
    #: geometry that converts them (None: the vehicle's device)
    material_records: tuple = ()
    material_validate: tuple = ()
    geometry: dict | None = None
    #: ``[device]``: an MR damper identified from rig records at every corner (``model``, ``records``,
    #: ``validate``, ``command_max`` [A] or None for the records' largest current, ``parallel_stiffness``,
    #: ``damping``, ``max_substep``, ``coil_resistance``, ``fit``), or None
    device: dict | None = None

    @property
    def builtin_quarter(self) -> bool:
        """Whether the vehicle is the paper's quarter car with its MS rubber (the 2-DOF fast path and the
        paper's plant)."""
        return self.vehicle == "quarter" and self.device is None

    def road(self, name: str) -> RoadSpec:
        for r in self.roads:
            if r.name == name:
                return r
        raise InputError(f"no road named {name!r} in {self.origin}; roads: {', '.join(r.name for r in self.roads)}")

    def to_dict(self) -> dict:
        """The study as plain data (every default filled in; paths resolved)."""
        d = asdict(self)
        for k in ("text", "lines", "origin"):
            d.pop(k)
        d["roads"] = [r.to_dict() for r in self.roads]
        return d


def _paths(sec: _Section, name: str, base: Path) -> tuple:
    """A list of file paths (relative to the study file), each an existing file."""
    v = sec.raw(name)
    if not isinstance(v, list) or not v:
        sec.fail(name, v, "must be a list of one or more file paths (relative to the study file)")
    out = []
    for item in v:
        if not isinstance(item, str) or not item.strip():
            sec.fail(name, v, f"{item!r} is not a file path")
        p = Path(item).expanduser()
        p = p if p.is_absolute() else base / p
        if not p.is_file():
            sec.fail(name, v, f"{item!r}: no such file ({p})")
        out.append(str(p))
    return tuple(out)


def _read_records(paths) -> None:
    """Read rig records now, so that ``study check`` finds what ``study run`` would."""

    names = [Path(p).name for p in paths]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"two records are both named {dup[0]}; the results are keyed by file name")
    for p in paths:
        read_record_csv(p)


def _material(sec: _Section, base: Path, seed: int):
    given = [k for k in ("params", "data", "records") if sec.has(k)]
    if len(given) > 1:
        sec.fail(given[1], sec.data[given[1]], "give one of material.params, material.data or material.records, not "
                                               f"both material.{given[0]} and material.{given[1]}")
    data = sec.path_value("data", base)
    records = _paths(sec, "records", base) if sec.has("records") else ()
    validate = _paths(sec, "validate", base) if sec.has("validate") else ()
    if validate and not records:
        sec.fail("validate", sec.data["validate"], "material.validate needs material.records (the records to fit)")
    if records:
        _deep(sec, "records", list(records), lambda v: _read_records([*records, *validate]))
    params = None
    if data is None and not records:
        params = sec.raw("params", DEFAULT_MAXWELL)
        if not isinstance(params, str) or not params.strip():
            sec.fail("params", params, f"must be a parameter-set name ({', '.join(available_parameter_sets())}) "
                                       "or a parameters JSON file")
        if params not in available_parameter_sets():
            p = Path(params).expanduser()
            p = p if p.is_absolute() else base / p
            if p.is_dir():
                sec.fail("params", params, f"is a folder, not a parameter-set name or a file ({p})")
            if not p.is_file():
                sec.fail("params", params, f"neither a parameter-set name ({', '.join(available_parameter_sets())}) "
                                           f"nor a file ({p})")
            params = str(p)
    if not records:
        _deep(sec, "data" if data is not None else "params", data or params, _read_material)
    geometry = None
    if sec.has("geometry"):
        g = sec.sub("geometry")
        if not records:
            g.fail(None, g.data, "material.geometry needs material.records (it converts the records to the material)")
        geometry = {"layers": g.number("layers", 10, low=1, high=10_000, integer=True),
                    "stacks": g.number("stacks", 2, low=1, high=10_000, integer=True),
                    "layer_thickness": g.number("layer_thickness", 0.04, low=0.0, low_open=True, high=1.0, unit="m"),
                    "layer_area": g.number("layer_area", 0.01, low=0.0, low_open=True, high=10.0, unit="m^2")}
        if geometry["layers"] % geometry["stacks"]:
            g.fail("stacks", geometry["stacks"], f"layers = {geometry['layers']} is not a multiple of it")
        g.done()
    fit = sec.sub("fit")
    if data is None and not records and fit.data:
        fit.fail(None, fit.data, "material.fit needs material.data or material.records (what to fit)")
    if records:
        for k in ("weighting", "joint", "staging"):
            if fit.has(k):
                fit.fail(k, fit.data[k], "is an option of the rheometer fit (material.data), not of material.records")
        n = fit.raw("n_maxwell", 2)
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 6:
            fit.fail("n_maxwell", n, "must be an integer in [0, 6] for material.records")
        opts = {"n_maxwell": n, "starts": fit.number("starts", 8, low=1, high=1000, integer=True),
                "seed": fit.field("seed", seed)}
    else:
        n = fit.raw("n_maxwell", 3)
        if n != "auto" and (isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 5):
            fit.fail("n_maxwell", n, "must be an integer in [1, 5] or \"auto\"")
        opts = {"n_maxwell": n,
                "starts": fit.number("starts", 8, low=1, high=1000, integer=True),
                "seed": fit.field("seed", seed),
                "weighting": fit.text("weighting", "absolute", ("absolute", "relative")),
                "joint": fit.flag("joint", True),
                "staging": fit.text("staging", "refit", ("refit", "paper"))}
    fit.done()
    sec.done()
    return params, data, opts, records, validate, geometry


def _device_section(sec: _Section, base: Path, seed: int, material_records: tuple) -> dict | None:
    """``[device]``: the vehicle's devices replaced by an MR damper identified from rig records (None without
    the section)."""
    if not sec.data:
        sec.done()
        return None
    model = sec.text("model", "bouc-wen", ("bouc-wen",))
    if not sec.has("records"):
        sec.fail("records", None, "[device] needs records = [\"a.csv\", ...], the rig records of the damper")
    if material_records:
        sec.fail("records", sec.data["records"], "give [material] records (an MS-rubber device) or [device] records "
                                                 "(an MR damper at every corner), not both")
    records = _paths(sec, "records", base)
    validate = _paths(sec, "validate", base) if sec.has("validate") else ()
    _deep(sec, "records", list(records), lambda v: _read_records([*records, *validate]))
    out = {"model": model, "records": records, "validate": validate,
           "command_max": sec.number("command_max", None, low=0.0, low_open=True, high=1e3, unit="A")
           if sec.has("command_max") else None,
           "parallel_stiffness": sec.number("parallel_stiffness", MR_DAMPER_PARALLEL_STIFFNESS, low=0.0, high=1e9,
                                            unit="N/m"),
           "damping": sec.number("damping", 0.0, low=0.0, high=1e9, unit="N s/m"),
           "max_substep": sec.number("max_substep", 1e-3, low=0.0, low_open=True, high=0.1, unit="s"),
           "coil_resistance": sec.number("coil_resistance", 4.0, low=0.0, low_open=True, high=1e6, unit="ohm")}
    fit = sec.sub("fit")
    out["fit"] = {"starts": fit.number("starts", 8, low=1, high=1000, integer=True),
                  "seed": fit.field("seed", seed)}
    fit.done()
    sec.done()
    return out


def _pair(sec: _Section, name: str, default, check_pair):
    """The two-number value of key ``name`` checked by ``check_pair`` (:mod:`msrubber.schema`)."""
    if name not in sec.data:
        sec.taken.add(name)
        return tuple(default)
    return check_pair(sec.key(name), sec.raw(name), **sec._where(name))


def _control(sec: _Section, builtin_quarter: bool, seed: int):
    strategies = sec.raw("strategies", list(PAPER_STRATEGIES))
    if not (isinstance(strategies, list) and strategies and all(isinstance(s, str) for s in strategies)):
        sec.fail("strategies", strategies, f"must be a list of strategy names: {', '.join(ALL_STRATEGIES)}")
    for s in strategies:
        if s not in ALL_STRATEGIES:
            close = difflib.get_close_matches(s, ALL_STRATEGIES, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            sec.fail("strategies", strategies, f"unknown strategy {s!r}{hint}; choose from {', '.join(ALL_STRATEGIES)}")
    dup = [s for s in strategies if strategies.count(s) > 1]
    if dup:
        sec.fail("strategies", strategies, f"strategy {dup[0]!r} is named twice")
    gain = sec.raw("gain", "design")
    if isinstance(gain, str):
        if gain not in GAINS:
            sec.fail("gain", gain, f"choose one of {', '.join(GAINS)}, or give the gain as numbers")
    elif isinstance(gain, list) and gain and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                 and math.isfinite(x) for x in (gain if not isinstance(gain[0], list)
                                                                                else sum(gain, []))):
        gain = [list(map(float, row)) for row in gain] if isinstance(gain[0], list) else [float(x) for x in gain]
    else:
        sec.fail("gain", gain, f"choose one of {', '.join(GAINS)}, or give finite numbers (K1, K2) [N/m, N s/m] "
                               "or a full gain (a list of rows)")
    hinf = sec.sub("hinf")
    alpha = hinf.field("alpha", wang2021.HINF_ALPHA)
    beta = hinf.field("beta", wang2021.HINF_BETA)
    measure = hinf.raw("measure", list(wang2021.HINF_MEASURE))
    if not (isinstance(measure, list) and measure and all(isinstance(m, str) and m in MEASUREMENT_ROWS for m in measure)
            and len(set(measure)) == len(measure)):
        hinf.fail("measure", measure, f"must be a list of distinct measured outputs: {', '.join(MEASUREMENT_ROWS)}")
    if tuple(measure) != wang2021.HINF_MEASURE and not builtin_quarter:
        hinf.fail("measure", measure, "a vehicle's plant measures (tire deflection, body velocity) at every corner; "
                                      "other measurements need the built-in quarter car")
    hinf_seed = hinf.field("seed", seed)
    hinf.done()
    if isinstance(gain, list):
        flat = sum(gain, []) if isinstance(gain[0], list) else gain
        if builtin_quarter and len(flat) != len(measure):
            sec.fail("gain", gain, f"the quarter car's gain has one entry per measured output ({len(measure)})")
    if gain == "paper" and tuple(measure) != wang2021.HINF_MEASURE:
        sec.fail("gain", gain, "the published gain belongs to the measurements (tire-deflection, body-velocity)")
    field_range = _pair(sec, "field_range_T", wang2021.FIELD_RANGE_T, check_field_range)
    force_mode = sec.field("force_mode", "linear+u")
    inverse = sec.field("inverse_method", "robust")
    consts = sec.sub("constants")
    constants = {}
    for s in list(consts.data):
        if uses_hinf_gain(s):
            consts.fail(s, consts.raw(s), "the H-infinity gain's weights are control.hinf's alpha and beta")
        try:
            constants.update(check_constants({s: consts.raw(s)}, strategies, field_range))
        except InputError as exc:
            consts.fail(s, consts.data[s], str(exc))
    sec.done()
    return (tuple(strategies), gain, alpha, beta, tuple(measure), hinf_seed, field_range, force_mode, inverse,
            constants)


def _road(sec: _Section, base: Path, seed: int, dt: float, vehicle_type: str, tracks: str) -> RoadSpec:
    name = sec.raw("name")
    if name is None:
        sec.fail(None, sec.data, "a road needs a name")
    if not isinstance(name, str) or not _NAME.match(name):
        sec.fail("name", name, "must be a name of letters, digits, '_', '.' or '-' (it names output files)")
    if "kind" not in sec.data:
        sec.fail(None, sec.data, f"a road needs a kind: {', '.join(ROAD_KINDS)}")
    kind = sec.text("kind", None, ROAD_KINDS)
    default = wang2021.BUMP if kind == "bump" else wang2021.RANDOM_ROAD if kind == "random" else {}
    speed = sec.field("speed_kmh", default.get("speed_kmh"))
    duration = sec.field("duration", default.get("duration"))
    step = sec.field("dt", dt)
    kw = {}
    if kind == "bump":
        kw["height"] = sec.number("height", wang2021.BUMP["height"], low=0.0, low_open=True, high=1.0, unit="m")
        kw["length"] = sec.number("length", wang2021.BUMP["length"], low=0.0, low_open=True, high=1e3, unit="m")
    elif kind == "random":
        if sec.has("class") and sec.has("gq"):
            sec.fail("gq", sec.data["gq"], "give either class or gq, not both")
        if sec.has("class"):
            c = sec.text("class", None, tuple("ABCDEFGH"))
            kw["road_class"], kw["gq"] = c, iso8608_gq(c)
        else:
            kw["gq"] = sec.field("gq", wang2021.RANDOM_ROAD["gq"])
        kw["realizations"] = sec.field("realizations", 1)
        kw["seed"] = sec.field("seed", seed)
        kw["tracks"] = sec.field("tracks", tracks)
    else:
        if "file" not in sec.data:
            sec.fail(None, sec.data, "a road of kind \"file\" needs file = \"profile.csv\" (docs/data-format.md)")
        kw["file"] = sec.path_value("file", base)
        kw["right_file"] = sec.path_value("right_file", base)
        if kw["right_file"] is not None and vehicle_type != "full":
            sec.fail("right_file", sec.data["right_file"], "a right-hand track needs a full car")
        v = None if speed is None else speed / 3.6
        for key in ("file", "right_file"):
            if kw[key] is not None:
                _deep(sec, key, kw[key], lambda f: road_from_csv(f, dt=step, speed=v, duration=duration))
        if speed is None and vehicle_type in ("half", "full"):
            sec.fail(None, sec.data, "a road file under a half or full car needs speed_kmh (the rear axle meets "
                                     "the road wheelbase / speed later)")
    if duration is not None and kind != "file":
        where = sec.key("duration")
        try:
            check_record(duration, step)
        except InputError as exc:
            raise located(where, duration, str(exc), **sec._where("duration")) from None
    sec.done()
    return RoadSpec(name=name, kind=kind, speed_kmh=speed, duration=duration, dt=step, **kw)


def _read_material(spec: str) -> None:
    """Read a material file now, so that ``study check`` finds what ``study run`` would."""
    if spec in available_parameter_sets():
        return
    if spec.lower().endswith(".json"):
        load_parameters(spec)
    else:
        read_modulus_csv(spec)


def _deep(sec: _Section, name: str, value: str, read) -> None:
    """Run ``read(value)``; its error (a malformed file) is reported on the key that names the file."""
    try:
        read(value)
    except InputError as exc:
        sec.fail(name, sec.data.get(name, value), str(exc))
    except Exception as exc:  # noqa: BLE001 - a reader's own error types (DataError, ParameterError)

        if not isinstance(exc, MSRubberError):
            raise
        sec.fail(name, sec.data.get(name, value), str(exc))


def _vehicle_type(spec: str) -> str:
    if spec in ("quarter", "half", "full"):
        return spec
    return load_vehicle(spec).type


def parse_study(text: str, origin: str = "<string>", base: str | Path = ".") -> Study:
    """A :class:`Study` from TOML text; paths are relative to ``base``.

    Raises
    ------
    StudyError
        For TOML that does not parse, an unknown key, or a value out of its range (naming the key and
        its line).
    """
    base = Path(base)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise StudyError(f"{origin}: not valid TOML: {exc}", line=int(m.group(1)) if m else None) from None
    lines = _key_lines(text)
    top = _Section(data, "", lines, origin)
    st = top.sub("study")
    name = st.text("name", Path(origin).stem if origin != "<string>" else "study")
    if not _NAME.match(name):
        st.fail("name", name, "must be a name of letters, digits, '_', '.' or '-' (it names the output folder)")
    seed = st.field("seed", 0)
    description = st.text("description", "")
    st.done()

    params, mdata, fit, records, validate, geometry = _material(top.sub("material"), base, seed)

    veh = top.sub("vehicle")
    if veh.has("type") and veh.has("file"):
        veh.fail("file", veh.data["file"], "give either vehicle.type or vehicle.file, not both")
    vfile = veh.path_value("file", base)
    vehicle = vfile if vfile is not None else veh.text("type", "quarter", BUILTIN_VEHICLES)
    holder = []
    _deep(veh, "file" if vfile is not None else "type", vehicle, lambda v: holder.append(_vehicle_type(v)))
    vtype = holder[0]
    seat = _pair(veh, "seat", (0.0, 0.0), check_seat)
    if seat != (0.0, 0.0) and vtype == "quarter":
        veh.fail("seat", list(seat), "a seat point needs a half or full car")
    tracks = veh.field("tracks", "correlated")
    veh.done()

    device = _device_section(top.sub("device"), base, seed, records)
    control = _control(top.sub("control"), vehicle == "quarter" and device is None, seed)

    act = top.sub("actuator")
    actuator = {"tau_B": act.field("tau_b", 0.0, "tau_B"), "slew_rate": act.field("slew_rate", 0.0),
                "resistance": act.field("resistance", 4.0), "tesla_per_ampere": act.field("tesla_per_ampere", 0.25)}
    act.done()

    sim = top.sub("simulation")
    dt = sim.field("dt", wang2021.TIME_STEP)
    sim.done()

    raw_roads = top.raw("roads", None)
    if raw_roads is None:
        top.fail("roads", [], "a study needs at least one [[roads]] table")
    if not isinstance(raw_roads, list) or not raw_roads:
        top.fail("roads", raw_roads, "must be one or more [[roads]] tables")
    roads = []
    for i, r in enumerate(raw_roads):
        spec = _road(_Section(r, f"roads[{i}]", lines, origin), base, seed, dt, vtype, tracks)
        if any(spec.name == o.name for o in roads):
            _Section(r, f"roads[{i}]", lines, origin).fail("name", spec.name, "another road has this name")
        roads.append(spec)
    top.done()
    return Study(name=name, seed=seed, material_params=params, material_data=mdata, fit=fit, vehicle=vehicle,
                 seat=seat, tracks=tracks, strategies=control[0], gain=control[1], alpha=control[2], beta=control[3],
                 measure=control[4], hinf_seed=control[5], field_range_T=control[6], force_mode=control[7],
                 inverse_method=control[8], constants=control[9], actuator=actuator, dt=dt, roads=tuple(roads),
                 origin=origin, text=text,
                 description=description, lines=lines, material_records=records, material_validate=validate,
                 geometry=geometry, device=device)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (see :func:`parse_study`)."""
    p = Path(path)
    text = read_text(p, "study file", StudyError)
    return parse_study(text, origin=str(path), base=p.parent)


def study_template() -> str:
    """The commented template of ``msrubber study init``: every key with its default and unit."""
    return resources.files("msrubber").joinpath("data/studies/template.toml").read_text(encoding="utf-8")


def paper_study_text() -> str:
    """The paper's study (``msrubber study init --from paper``), shipped as package data."""
    return resources.files("msrubber").joinpath("data/studies/paper.toml").read_text(encoding="utf-8")
