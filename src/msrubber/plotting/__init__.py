"""Figures. The only package that imports matplotlib (lazily, inside each function)."""

from .frequency import plot_frequency_responses
from .inverse import plot_inverse_check
from .modulus import plot_modulus
from .records import plot_record_loops
from .roads import plot_road_classification
from .simulation import plot_fields, plot_force_deflection, plot_responses, plot_series

__all__ = ["plot_series", "plot_modulus", "plot_frequency_responses", "plot_inverse_check", "plot_responses", "plot_force_deflection",
           "plot_fields", "plot_road_classification", "plot_record_loops"]
