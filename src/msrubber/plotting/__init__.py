"""Figures. The only package that imports matplotlib (lazily, inside each function)."""

from .modulus import plot_modulus

__all__ = ["plot_modulus"]
