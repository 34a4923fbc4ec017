"""The mutation list (tools/mutation_check.py) stays aimed: every snippet occurs exactly once in its file,
and every test it names exists, so that a refactor cannot silently turn a mutation into an invalid one."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("mutation_check", ROOT / "tools" / "mutation_check.py")
mutation_check = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("mutation_check", mutation_check)  # (its dataclasses look their module up)
_spec.loader.exec_module(mutation_check)
MUTATIONS = mutation_check.MUTATIONS


def test_names_are_unique():
    names = [m.name for m in MUTATIONS]
    assert len(names) == len(set(names))


@pytest.mark.parametrize("m", MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_every_snippet_occurs_once_and_its_tests_exist(m):
    text = (ROOT / "src" / "msrubber" / m.path).read_text(encoding="utf-8")
    assert text.count(m.old) == 1, f"{m.name}: the snippet occurs {text.count(m.old)} times in {m.path}"
    assert m.old != m.new
    for t in m.tests:
        if t.startswith("-"):
            continue
        path, _, node = t.partition("::")
        f = ROOT / path
        assert f.exists(), f"{m.name}: no test file {path}"
        if node:
            name = node.split("::")[-1].split("[")[0]
            assert f"def {name}(" in f.read_text(encoding="utf-8"), f"{m.name}: no test {node} in {path}"
