"""Figures. The only package that imports matplotlib (lazily, inside each function)."""

from .frequency import plot_frequency_responses
from .inverse import plot_inverse_check
from .modulus import plot_modulus

__all__ = ["plot_modulus", "plot_frequency_responses", "plot_inverse_check"]
