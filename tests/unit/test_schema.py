"""The one configuration schema (msrubber.schema): a shared value has one rule and one message at every
door (study file, Python configurations, command line), and a vehicle file's error names its line."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msrubber.exceptions import ConfigError, InputError, ParameterError
from msrubber.experiments.montecarlo import MonteCarloConfig
from msrubber.experiments.tuning import EvaluationSetup
from msrubber.scenario import ControlSetup
from msrubber.schema import FIELDS, check, check_field_range, check_seat, json_key_lines, line_of
from msrubber.study import StudyError, parse_study
from msrubber.vehicle.actuator import FieldActuator
from msrubber.vehicle.model import load_device, load_vehicle
from tests.fuzz._cli import invoke

# ------------------------------------------------------------------------------------- the rules


@pytest.mark.parametrize("name", [n for n, f in FIELDS.items() if f.choices is None])
def test_every_number_field_keeps_its_bounds(name):
    f = FIELDS[name]
    inside = f.low if not f.low_open else (f.low + (1 if f.integer else 1e-9 * max(1.0, abs(f.low))))
    assert check(name, inside) == inside
    if f.high is not None:
        assert check(name, f.high) == f.high
        with pytest.raises(ConfigError, match=rf"^{name} = .*: must be <= "):
            check(name, f.high + 1 if f.integer else f.high * 1.5 + 1)
    with pytest.raises(ConfigError, match=rf"must be {'>' if f.low_open else '>='} "):
        check(name, f.low) if f.low_open else check(name, f.low - 1)
    for bad in ("1", True, None, [1.0]):
        with pytest.raises(ConfigError, match="must be an? (number|integer)"):
            check(name, bad)
    with pytest.raises(ConfigError):
        check(name, math.nan)
    if f.integer:  # nothing is coerced: 3.0 is not an integer
        for bad in (inside + 0.5, float(inside)):
            with pytest.raises(ConfigError, match="must be an integer"):
                check(name, bad)


def test_no_value_is_infinite():
    """Not even a slew rate (0 is "no limit"): a result that holds the value must be writable as JSON."""
    for name in ("slew_rate", "speed_kmh", "duration", "tau_B"):
        with pytest.raises(ConfigError, match="must be finite"):
            check(name, math.inf)
    with pytest.raises(ParameterError, match="must be finite"):
        FieldActuator(slew_rate=math.inf)


def test_a_narrowed_bound_only_tightens():
    with pytest.raises(ConfigError, match=r"realizations = 1: must be >= 2"):
        check("realizations", 1, low=2)
    with pytest.raises(ValueError, match="only tighten"):
        check("speed_kmh", 2000.0, high=5000.0)


def test_choices_suggest_the_closest():
    assert check("tracks", "identical") == "identical"
    with pytest.raises(ConfigError, match=r"tracks = \"corelated\": choose one of .*did you mean 'correlated'"):
        check("tracks", "corelated")
    with pytest.raises(ConfigError, match="must be a string"):
        check("force_mode", 1)


def test_pairs():
    assert check_field_range("f", (0.0, 0.83)) == (0.0, 0.83)
    for bad, words in (((0.5, 0.2), "upper > lower"), ((-0.1, 0.5), "the lower bound must be >= 0 T"),
                       ((0.0, 9.0), "physical limit"), ((0.0, "a"), "must be a number"), ((0.1,), "two numbers")):
        with pytest.raises(ConfigError, match=words):
            check_field_range("f", bad)
    assert check_seat("seat", [0.5, -0.3]) == (0.5, -0.3)
    for bad in ((11.0, 0.0), (0.0, math.nan), (1.0, 2.0, 3.0)):
        with pytest.raises(ConfigError):
            check_seat("seat", bad)


def test_the_error_carries_key_line_and_origin():
    with pytest.raises(ConfigError) as info:
        check("speed_kmh", -60, key="roads[1].speed_kmh", origin="s.toml", line=27)
    e = info.value
    assert str(e) == "s.toml: roads[1].speed_kmh = -60 (line 27): must be > 0 km/h"
    assert (e.key, e.line, e.origin) == ("roads[1].speed_kmh", 27, "s.toml")
    assert isinstance(e, InputError)


# ------------------------------------------------------------------------------------- one rule at every door
STUDY = """[vehicle]
type = "quarter"

[actuator]
{actuator}

[[roads]]
name = "r"
kind = "random"
{road}
"""

#: (schema field, a value that breaks it, the study's key and text, the Python configuration's keyword)
DOORS = [
    ("speed_kmh", 2000.0, ("roads[0].speed_kmh", "", "speed_kmh = 2000.0"), "speed_kmh"),
    ("gq", 2.0, ("roads[0].gq", "", "gq = 2.0"), "gq"),
    ("dt", 1e-9, ("roads[0].dt", "", "dt = 1e-9"), "dt"),
    ("duration", -1.0, ("roads[0].duration", "", "duration = -1.0"), "duration"),
    ("seed", -3, ("roads[0].seed", "", "seed = -3"), "seed"),
    ("tracks", "mirror", ("roads[0].tracks", "", 'tracks = "mirror"'), "tracks"),
    ("tau_B", 5e3, ("actuator.tau_b", "tau_b = 5e3", ""), None),
    ("tesla_per_ampere", 0.0, ("actuator.tesla_per_ampere", "tesla_per_ampere = 0.0", ""), None),
]


def _why(exc: Exception) -> str:
    return str(exc).rpartition(": ")[2]


@pytest.mark.parametrize("name,value,study,kw", DOORS, ids=[d[0] for d in DOORS])
def test_one_rule_and_one_message_at_every_door(name, value, study, kw):
    with pytest.raises(ConfigError) as ref:
        check(name, value)
    why = _why(ref.value)
    key, actuator, road = study
    text = STUDY.format(actuator=actuator, road=road)
    with pytest.raises(StudyError) as info:
        parse_study(text, origin="s.toml")
    line = next(i for i, t in enumerate(text.splitlines(), start=1) if t and (t in (actuator, road)))
    assert (info.value.key, info.value.line) == (key, line)
    assert str(info.value).startswith(f"s.toml: {key} = ") and str(info.value).endswith(f"(line {line}): {why}")
    configs = [MonteCarloConfig, EvaluationSetup]
    for make in configs:
        if kw is None:
            continue
        with pytest.raises(ConfigError) as info:
            make(**{kw: value})
        assert info.value.key == kw and _why(info.value) == why, (make, str(info.value))
    if kw is None:
        with pytest.raises(ParameterError, match=why.replace("(", r"\(")):
            FieldActuator(**{name: value})
        with pytest.raises(ConfigError, match=why):
            EvaluationSetup(actuator={name: value})


@pytest.mark.parametrize("option,value,name", [("--speed-kmh", "2000", "speed_kmh"), ("--gq", "2", "gq"),
                                               ("--dt", "1e-9", "dt"), ("--tau-b", "5e3", "tau_B")])
def test_the_command_line_has_the_same_rule(tmp_path, option, value, name):
    with pytest.raises(ConfigError) as ref:
        check(name, float(value))
    code, out, err = invoke(["simulate", "--road", "random", option, value, "--json"], tmp_path)
    assert code == 2 and out == ""
    assert option in err and _why(ref.value) in err, err


def test_the_control_setup_checks_its_shared_values():
    with pytest.raises(ConfigError, match="field_range_T"):
        ControlSetup(field_range_T=(0.5, 0.1))
    with pytest.raises(ConfigError, match="inverse_method"):
        ControlSetup(inverse_method="newton")


# ------------------------------------------------------------------------------------- lines of JSON
_json = st.recursive(st.one_of(st.integers(-5, 5), st.floats(allow_nan=False, allow_infinity=False), st.booleans(),
                               st.none(), st.text("ab", max_size=3)),
                     lambda inner: st.one_of(st.lists(inner, max_size=3),
                                             st.dictionaries(st.text("xyz_", min_size=1, max_size=4), inner,
                                                             max_size=3)), max_leaves=12)


def _paths(value, path=""):
    if isinstance(value, dict):
        for k, v in value.items():
            sub = f"{path}.{k}" if path else k
            yield sub, k
            yield from _paths(v, sub)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, f"{path}[{i}]")


@settings(max_examples=150, deadline=None)
@given(data=st.dictionaries(st.text("abc", min_size=1, max_size=3), _json, max_size=4),
       indent=st.sampled_from([1, 2, 4]))
def test_json_key_lines_point_at_the_key(data, indent):
    """Every key path's line is the line that holds the key (indented JSON: one key per line; found here
    from the text's lines, independently of the scanner)."""
    text = json.dumps(data, indent=indent)
    lines = json_key_lines(text)
    rows = text.splitlines()
    for path, leaf in _paths(data):
        assert path in lines, path
        assert rows[lines[path] - 1].lstrip().startswith(json.dumps(leaf) + ":"), (path, lines[path], text)
    assert json_key_lines("{not json") == {}


def test_json_key_lines_of_arrays_and_empty_containers():
    text = '{"a": [1, {"b": 2},\n  {"c": [], "d": {}}],\n "e": "x"}'
    assert json_key_lines(text) == {"a": 1, "a[0]": 1, "a[1]": 1, "a[1].b": 1, "a[2]": 2, "a[2].c": 2, "a[2].d": 2,
                                    "e": 3}


def test_line_of_falls_back_to_the_parent():
    lines = {"a": 1, "a.b": 2, "a.b[1]": 5}
    assert line_of("a.b[1].c", lines) == 5
    assert line_of("a.x", lines) == 1
    assert line_of("z", lines) is None and line_of(None, lines) is None


# ------------------------------------------------------------------------------------- vehicle files
HALF = {"type": "half", "body_mass": 1200.0, "pitch_inertia": 1800.0, "front_distance": 1.2, "rear_distance": 1.5,
        "front": {"wheel_mass": 40.0, "device": {"layers": 10}}, "rear": {"wheel_mass": 40.0}}


def _line_with(text: str, needle: str) -> int:
    return next(i for i, t in enumerate(text.splitlines(), start=1) if needle in t)


@pytest.mark.parametrize("change,key,needle", [
    (lambda d: d["front"]["device"].update(layers=0), "front.device.layers", '"layers"'),
    (lambda d: d["front"]["device"].update(colour=1), "front.device.colour", '"colour"'),
    (lambda d: d["rear"].update(wheel_mass=0.0), "rear.wheel_mass", '"wheel_mass": 0.0'),
    (lambda d: d.update(body_mass=-1.0), "body_mass", '"body_mass"'),
    (lambda d: d.update(type="bike"), "type", '"type"'),
])
def test_a_vehicle_file_error_names_the_key_and_its_line(tmp_path, change, key, needle):
    data = json.loads(json.dumps(HALF))
    change(data)
    text = json.dumps(data, indent=2)
    path = tmp_path / "car.json"
    path.write_text(text)
    line = _line_with(text, needle)
    with pytest.raises(ParameterError) as info:
        load_vehicle(str(path))
    assert (info.value.key, info.value.line) == (key, line)
    assert str(info.value).startswith(f"{path}: ") and str(info.value).endswith(f"(line {line})")
    # the same through a Monte Carlo job and the command line
    with pytest.raises(ParameterError, match=rf"\(line {line}\)$"):
        MonteCarloConfig(vehicle=str(path), strategies=("passive-on",))
    code, out, err = invoke(["simulate", "--vehicle", str(path), "--road", "bump", "--json"], tmp_path)
    assert code == 2 and out == "" and f"(line {line})" in err and len(err.splitlines()) == 1, err


def test_a_device_file_error_names_its_line(tmp_path):
    text = json.dumps({"layers": 10, "layer_area": 50.0}, indent=2)
    (tmp_path / "d.json").write_text(text)
    with pytest.raises(ParameterError) as info:
        load_device(str(tmp_path / "d.json"))
    assert (info.value.key, info.value.line) == ("layer_area", 3)
    text = json.dumps({"type": "quarter", "device": {"stacks": 0}}, indent=2)
    (tmp_path / "q.json").write_text(text)
    with pytest.raises(ParameterError) as info:
        load_device(str(tmp_path / "q.json"))
    assert (info.value.key, info.value.line) == ("device.stacks", 4)
