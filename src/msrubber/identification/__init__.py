"""Rheometer data (CSV schema and validation), synthetic data, and parameter identification."""

from importlib import resources

from .data import MODULUS_COLUMNS, ModulusData, read_csv_columns, read_modulus_csv, rows_to_csv
from .fit import FitResult, IdentifiabilityWarning, RoundResult, fit_msrubber_least_squares, relative_error_percent
from .synthetic import PAPER_GRID, synthesize_modulus_data

__all__ = ["MODULUS_COLUMNS", "ModulusData", "read_csv_columns", "read_modulus_csv", "rows_to_csv", "FitResult",
           "RoundResult", "IdentifiabilityWarning", "fit_msrubber_least_squares", "relative_error_percent",
           "PAPER_GRID", "synthesize_modulus_data", "SHIPPED_DATA", "shipped_data_path"]

#: name of the shipped synthetic data set (usable wherever a data file is expected)
SHIPPED_DATA = "wang2021-synthetic"


def shipped_data_path():
    """Path of the shipped synthetic data set (round-2 + round-3 parameters, 198 points, 2 % noise, seed 0)."""
    return resources.files("msrubber") / "data" / "wang2021_synthetic.csv"
