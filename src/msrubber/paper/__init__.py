"""The paper's tables and figures, and ``msrubber reproduce``: the computation in
:mod:`~msrubber.paper.reproduce`, the report in :mod:`~msrubber.paper.report`, the checks against the
paper in :mod:`~msrubber.paper.checks`."""

from .checks import conclusions
from .report import write
from .reproduce import Reproduction, reproduce, simulate_paper_cases

__all__ = ["Reproduction", "reproduce", "write", "conclusions", "simulate_paper_cases"]
