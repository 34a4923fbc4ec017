"""The outputs that users read, against those recorded before the one-engine redesign (issue #27, goal
5; ``tests/data/reference_outputs.json``, written by ``tools/reference_outputs.py --record``).

A regression guard, not a check of correctness (the physics tests are that). On the fingerprint that
recorded them (Python, numpy, scipy, numba, the BLAS kernels) the outputs must be equal to 1e-12
relative; elsewhere to 1e-6, since a different rounding of a matrix inverse can move where Newton stops
within its 1e-3 N tolerance. A change meant to change numbers records them again and says why.
"""

from __future__ import annotations

import json

import pytest

from _reference import OUT, RUNS, differences, fingerprint, run_cli, tolerance

REF = json.loads(OUT.read_text())
SAME = REF["fingerprint"] == fingerprint()


@pytest.mark.parametrize("name, args", RUNS, ids=[n for n, _ in RUNS])
def test_outputs_equal_the_recorded_ones(name, args, monkeypatch):
    """Within :func:`_reference.tolerance` of the run (its docstring says why each is what it is)."""
    monkeypatch.delenv("MSRUBBER_DEBUG", raising=False)
    rel, ignored, loose = tolerance(name, SAME)
    assert differences(REF["outputs"][name], run_cli(args), rel=rel, ignored=ignored, loose=loose) == []
