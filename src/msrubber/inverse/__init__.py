"""Inverse model: the magnetic field that produces a required stress (bisection and robust methods)."""

from .solver import InverseOptions, InverseResult, inverse_along_path, required_field, required_field_batch
from .validation import InverseCheck, inverse_check

__all__ = ["InverseOptions", "InverseResult", "required_field", "required_field_batch", "inverse_along_path",
           "InverseCheck", "inverse_check"]
