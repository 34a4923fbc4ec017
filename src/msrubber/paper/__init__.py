"""The paper's tables and figures, and ``msrubber reproduce``."""

from .reproduce import Reproduction, conclusions, reproduce, simulate_paper_cases, write

__all__ = ["Reproduction", "reproduce", "write", "conclusions", "simulate_paper_cases"]
