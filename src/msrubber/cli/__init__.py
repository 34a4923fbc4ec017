"""The ``msrubber`` command line: thin wrappers over the public API, one module per command group.

Each module parses its commands' options, builds what the API needs and prints the result:
:mod:`~msrubber.cli.material` (``modulus``, ``synth-data``, ``fit``, ``inverse-check``, ``inverse``),
:mod:`~msrubber.cli.hinf`, :mod:`~msrubber.cli.simulate` (``road``, ``simulate``, ``reproduce``),
:mod:`~msrubber.cli.experiments` (``montecarlo``, ``sweep``, ``tune``, ``explore``),
:mod:`~msrubber.cli.records` (``records``, ``fit-records``), :mod:`~msrubber.cli.export` and
:mod:`~msrubber.cli.study`; :mod:`~msrubber.cli._base` holds the group, the option types with units and
the options that several groups share, :mod:`~msrubber.cli._main` the entry point.

Errors print one line on stderr (``msrubber: error: ...``) and exit with status 2, with no
traceback and no output file left behind.
"""

from __future__ import annotations

from . import _base, experiments, export, hinf, material, records, simulate, study
from ._base import FloatList, LawChoice, Quantity, cli
from ._main import main

__all__ = ["cli", "main", "LawChoice", "Quantity", "FloatList", "COMMAND_MODULES"]

#: the modules whose commands register on :data:`cli` when they are imported
COMMAND_MODULES = (material, hinf, simulate, experiments, records, export, study)
_jsonable = _base._jsonable  # the conversion behind every --json (its tests import it from here)
