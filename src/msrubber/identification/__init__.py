"""Rheometer data (CSV schema and validation) and parameter identification."""

from .data import MODULUS_COLUMNS, ModulusData, read_modulus_csv, rows_to_csv

__all__ = ["MODULUS_COLUMNS", "ModulusData", "read_modulus_csv", "rows_to_csv"]
