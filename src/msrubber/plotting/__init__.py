"""Figures. The only package that imports matplotlib (lazily, inside each function)."""

from .frequency import plot_frequency_responses
from .modulus import plot_modulus

__all__ = ["plot_modulus", "plot_frequency_responses"]
