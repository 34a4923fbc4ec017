"""The packaged copy of docs/interpretations.md (used by the report) must equal the document."""

from pathlib import Path

import pytest
from importlib import resources


def test_packaged_interpretations_match_docs():
    doc = Path(__file__).parents[2] / "docs" / "interpretations.md"
    if not doc.exists():
        pytest.skip("not running from a checkout")
    packaged = (resources.files("msrubber") / "data" / "interpretations.md").read_text(encoding="utf-8")
    assert packaged == doc.read_text(encoding="utf-8"), "copy docs/interpretations.md to src/msrubber/data/"


def test_every_interpretation_states_its_effect():
    text = (resources.files("msrubber") / "data" / "interpretations.md").read_text(encoding="utf-8")
    blocks = [b for b in text.split("\n### ")[1:]]
    assert len(blocks) >= 20
    for b in blocks:
        assert "**Effect" in b, b.splitlines()[0]


def test_the_vehicle_file_example_of_the_data_format_loads():
    import json
    import re

    doc = Path(__file__).parents[2] / "docs" / "data-format.md"
    if not doc.exists():
        pytest.skip("not running from a checkout")
    from msrubber.control import GainStructure
    from msrubber.vehicle.model import vehicle_from_dict

    blocks = [json.loads(b) for b in re.findall(r"```json\n(.*?)```", doc.read_text(encoding="utf-8"), re.S)]
    vehicles = [b for b in blocks if "type" in b]
    structures = [b for b in blocks if "mask" in b]
    assert vehicles and structures and len(vehicles) + len(structures) == len(blocks)
    for b in vehicles:
        car = vehicle_from_dict(b)
        assert car.n_dof == {"quarter": 2, "half": 4, "full": 7}[car.type]
    for b in structures:
        st = GainStructure.from_spec(b)
        assert st.n_free == 3 and st.expand([1.0, 2.0, 3.0])[1, 3] == 1500.0


def test_ci_runs_the_readme_test_command_in_a_fresh_venv():
    """CI checks what a new user gets: .ci/run makes a virtual environment and runs the README's test
    command (the Quick start's second block) in it."""
    import re

    root = Path(__file__).parents[2]
    if not (root / ".ci" / "run").exists():
        pytest.skip("not running from a checkout")
    readme = (root / "README.md").read_text(encoding="utf-8")
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```bash\n(.*?)```", quick, re.S)
    assert len(blocks) == 2 and "msrubber reproduce" in blocks[0]
    install, test = (c.strip() for c in blocks[1].strip().split("&&"))
    ci = (root / ".ci" / "run").read_text(encoding="utf-8")
    assert "-m venv" in ci and "/bin/activate" in ci
    assert install.replace("pip install", "pip install --quiet") in ci
    assert re.search(rf"^{re.escape(test)}$", ci, re.M)


def test_the_vehicle_limits_table_of_the_data_format_is_the_code():
    import re

    from msrubber.limits import VEHICLE_LIMITS

    doc = Path(__file__).parents[2] / "docs" / "data-format.md"
    if not doc.exists():
        pytest.skip("not running from a checkout")
    text = doc.read_text(encoding="utf-8").split("`msrubber.limits.VEHICLE_LIMITS`", 1)[1].split("\n\n", 2)[1]
    rows = [[c.strip() for c in r.strip("|").split("|")] for r in text.splitlines()[2:]]
    kind_of = {"body_mass": "mass", "pitch_inertia": "inertia", "front_distance": "length", "tire_stiffness": "stiffness",
               "damping": "damping", "layer_thickness": "thickness", "layer_area": "area", "layers": "layers"}
    seen = set()
    for values, unit, low, high in rows:
        first = re.findall(r"`(\w+)`", values)[0]
        kind = kind_of[first]
        u, lo, hi = VEHICLE_LIMITS[kind]
        assert (unit, float(low), float(high)) == (u.replace("^2", "²"), float(lo), float(hi)), values
        seen.add(kind)
    assert seen == set(VEHICLE_LIMITS)


def test_no_command_declares_an_option_twice():
    """A shared option decorator and a command's own option with the same name would both show in --help
    and one would silently win."""
    import click

    from msrubber.cli import cli

    def walk(cmd, path):
        if isinstance(cmd, click.Group):
            for name, sub in cmd.commands.items():
                yield from walk(sub, f"{path} {name}")
        else:
            yield path, cmd

    for path, cmd in walk(cli, "msrubber"):
        names = [o for p in cmd.params for o in getattr(p, "opts", [])]
        dup = sorted({n for n in names if names.count(n) > 1})
        assert not dup, f"{path}: {dup}"
