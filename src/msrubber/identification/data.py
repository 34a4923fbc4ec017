"""The rheometer-data CSV schema (docs/data-format.md): reading with validation, and writing.

Columns (header names exact, any order, extra columns allowed; lines starting with ``#`` are
comments)::

    strain_amplitude [-]  field_T [T]  frequency_Hz [Hz]  modulus_Pa [Pa] (|G*|)  loss_factor [-]
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

from .._io import read_csv_columns
from ..limits import MAX_FIELD_T, MAX_FREQUENCY_HZ, MAX_LOSS_FACTOR, MAX_MODULUS_PA, MAX_STRAIN_AMPLITUDE

__all__ = ["MODULUS_COLUMNS", "ModulusData", "read_csv_columns", "read_modulus_csv", "rows_to_csv"]

MODULUS_COLUMNS = ("strain_amplitude", "field_T", "frequency_Hz", "modulus_Pa", "loss_factor")


@dataclass(frozen=True)
class ModulusData:
    """Measured dynamic modulus on a set of conditions (one entry per measurement)."""

    strain_amplitude: np.ndarray
    field: np.ndarray
    frequency: np.ndarray
    magnitude: np.ndarray
    loss_factor: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return int(self.magnitude.shape[0])

    @property
    def complex_modulus(self) -> np.ndarray:
        """G* rebuilt from ``|G*|`` and the loss factor: G' = ``|G*|``/sqrt(1+eta^2), G'' = eta G' [Pa]."""
        storage = self.magnitude / np.sqrt(1.0 + self.loss_factor**2)
        return storage + 1j * self.loss_factor * storage


def _fmt(v: float) -> str:
    return repr(float(v))


def rows_to_csv(rows: Iterable[Mapping[str, float]], header_comment: str | None = None,
                columns: tuple[str, ...] = MODULUS_COLUMNS) -> str:
    """CSV text of ``rows`` with the schema's columns; each line of ``header_comment`` is prefixed with "# "."""
    buf = io.StringIO()
    if header_comment:
        for line in header_comment.splitlines():
            buf.write(f"# {line}\n" if line else "#\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_fmt(r[c]) for c in columns])
    return buf.getvalue()


def read_modulus_csv(path: str | os.PathLike[str]) -> ModulusData:
    """Read and validate a rheometer CSV file (schema in the module docstring).

    Raises
    ------
    DataError
        For a missing file, an empty file, a missing or duplicated column, a non-numeric or non-finite
        cell, a non-positive modulus or frequency or strain amplitude, a negative field or loss factor,
        or a value beyond the physical limits of :mod:`msrubber.limits`. The message names the file, the
        line and the column.
    """
    cols = read_csv_columns(path, MODULUS_COLUMNS, positive=("modulus_Pa", "frequency_Hz", "strain_amplitude"),
                            nonnegative=("field_T", "loss_factor"),
                            maximum={"modulus_Pa": MAX_MODULUS_PA, "loss_factor": MAX_LOSS_FACTOR,
                                     "strain_amplitude": MAX_STRAIN_AMPLITUDE, "field_T": MAX_FIELD_T,
                                     "frequency_Hz": MAX_FREQUENCY_HZ})
    return ModulusData(
        strain_amplitude=cols["strain_amplitude"], field=cols["field_T"], frequency=cols["frequency_Hz"],
        magnitude=cols["modulus_Pa"], loss_factor=cols["loss_factor"], source=str(path),
    )
