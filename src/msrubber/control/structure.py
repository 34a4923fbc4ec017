"""Structured static gains: which entries of ``K`` are free, and the values of the fixed ones.

A decentralised controller (each device uses only its own measurements) is a gain whose off-diagonal
blocks are fixed at zero; a gain with one entry held at a chosen value (a known passive damping, say)
is another structured gain. The synthesis (:func:`~msrubber.control.synthesize_sof_hinf`) optimises
only the free entries.

File format (``--structure FILE.json``), either

* a nested list of K's shape (nu x ny), ``1`` for a free entry and ``0`` for an entry fixed at zero, or
* an object ``{"mask": [[...]], "fixed": [[...]]}``: the mask as above and, in ``fixed``, the values of
  the fixed entries in the plant's units (``fixed`` must be 0 where the mask is 1, so that no value is
  silently ignored; ``fixed`` may be left out: all fixed entries are then 0).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .._io import read_json
from ..exceptions import DimensionError, InputError

__all__ = ["GainStructure", "load_structure"]


@dataclass(frozen=True, eq=False)
class GainStructure:
    """Free and fixed entries of a static gain ``K`` (nu x ny).

    Attributes
    ----------
    mask : numpy.ndarray of bool
        True where the entry is free, shape (nu, ny).
    fixed : numpy.ndarray
        Values of the fixed entries (0 where free), in the plant's units, shape (nu, ny).
    """

    mask: np.ndarray
    fixed: np.ndarray

    def __post_init__(self) -> None:
        mask = np.array(self.mask, dtype=bool)
        fixed = np.array(self.fixed, dtype=float)
        if mask.ndim != 2 or fixed.shape != mask.shape:
            raise DimensionError(f"structure mask {mask.shape} and fixed values {fixed.shape} must be 2-D of the same shape")
        if not np.all(np.isfinite(fixed)):
            raise InputError("structure: a fixed value is not finite")
        bad = np.argwhere(mask & (fixed != 0.0))
        if bad.size:
            i, j = (int(v) for v in bad[0])
            raise InputError(f"structure: fixed[{i}][{j}] = {float(fixed[i, j]):g} but the entry is free (mask 1); "
                             "give 0 there or fix the entry")
        mask.flags.writeable = False
        fixed.flags.writeable = False
        object.__setattr__(self, "mask", mask)
        object.__setattr__(self, "fixed", fixed)

    def __eq__(self, other) -> bool:
        if not isinstance(other, GainStructure):
            return NotImplemented
        return bool(np.array_equal(self.mask, other.mask) and np.array_equal(self.fixed, other.fixed))

    __hash__ = None  # type: ignore[assignment]  # arrays: equal by value, not hashable

    @classmethod
    def full(cls, nu: int, ny: int) -> "GainStructure":
        """Every entry free (the unstructured gain)."""
        return cls(np.ones((nu, ny), dtype=bool), np.zeros((nu, ny)))

    @classmethod
    def block_diagonal(cls, blocks) -> "GainStructure":
        """Decentralised gain: ``blocks`` is a list of (inputs, outputs) block sizes along the diagonal."""
        nu = sum(int(b[0]) for b in blocks)
        ny = sum(int(b[1]) for b in blocks)
        mask = np.zeros((nu, ny), dtype=bool)
        i = j = 0
        for bu, by in blocks:
            mask[i:i + int(bu), j:j + int(by)] = True
            i, j = i + int(bu), j + int(by)
        return cls(mask, np.zeros((nu, ny)))

    @property
    def shape(self) -> tuple[int, int]:
        return self.mask.shape  # type: ignore[return-value]

    @property
    def n_free(self) -> int:
        """Number of free entries."""
        return int(self.mask.sum())

    @property
    def is_full(self) -> bool:
        return bool(self.mask.all())

    def expand(self, x) -> np.ndarray:
        """The gain with free entries ``x`` (row-major order) and the fixed values elsewhere."""
        K = self.fixed.copy()
        K[self.mask] = np.asarray(x, dtype=float)
        return K

    def free(self, K) -> np.ndarray:
        """The free entries of ``K`` (row-major order)."""
        return np.asarray(K, dtype=float)[self.mask].copy()

    def violation(self, K) -> float:
        """Largest deviation of ``K`` from the fixed values (0 if ``K`` respects the structure)."""
        K = np.asarray(K, dtype=float)
        if K.shape != self.shape:
            return math.inf
        return float(np.max(np.abs(K - self.fixed)[~self.mask], initial=0.0))

    def to_dict(self) -> dict[str, list]:
        return {"mask": self.mask.astype(int).tolist(), "fixed": self.fixed.tolist()}

    @classmethod
    def from_spec(cls, spec: Any, shape: tuple[int, int] | None = None, where: str = "structure") -> "GainStructure":
        """Build from the file format (module docstring); ``shape`` (nu, ny) is checked if given."""
        if isinstance(spec, Mapping):
            unknown = [k for k in spec if k not in ("mask", "fixed", "note", "source")]
            if unknown:
                raise InputError(f"{where}: unknown key {unknown[0]!r}; expected 'mask' and 'fixed'")
            if "mask" not in spec:
                raise InputError(f"{where}: the object needs a 'mask'")
            mask = _matrix(spec["mask"], f"{where}.mask")
            fixed = _matrix(spec["fixed"], f"{where}.fixed") if "fixed" in spec else np.zeros_like(mask)
        else:
            mask = _matrix(spec, where)
            fixed = np.zeros_like(mask)
        if not np.all((mask == 0) | (mask == 1)):
            i, j = (int(v) for v in np.argwhere((mask != 0) & (mask != 1))[0])
            raise InputError(f"{where}: mask[{i}][{j}] = {float(mask[i, j]):g}; use 1 for a free entry and 0 for a fixed one")
        if fixed.shape != mask.shape:
            raise DimensionError(f"{where}: fixed has shape {fixed.shape}, the mask {mask.shape}")
        if shape is not None and mask.shape != tuple(shape):
            raise DimensionError(f"{where}: shape {mask.shape} does not match the gain K (nu, ny) = {tuple(shape)}")
        return cls(mask.astype(bool), fixed)


def _matrix(value, where: str) -> np.ndarray:
    if isinstance(value, (str, bytes, bool, Mapping)) or value is None:
        raise InputError(f"{where}: expected a nested list of numbers, got {type(value).__name__}")
    if isinstance(value, list) and value and not any(isinstance(v, list) for v in value):
        value = [value]  # one row: a single-input gain
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise InputError(f"{where}: expected a nested list of rows (K's shape nu x ny)")
    widths = {len(r) for r in value}
    if len(widths) != 1 or 0 in widths:
        raise InputError(f"{where}: rows of different or zero lengths ({sorted(widths)})")
    for i, row in enumerate(value):
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise InputError(f"{where}[{i}][{j}] = {v!r} is not a finite number")
    return np.array(value, dtype=float)


def load_structure(path: str | os.PathLike[str], shape: tuple[int, int] | None = None) -> GainStructure:
    """Read a structure file (module docstring); ``shape`` (nu, ny) is checked if given."""

    p = Path(path)
    data = read_json(p, "structure file", InputError)
    try:
        return GainStructure.from_spec(data, shape, where=str(p))
    except DimensionError as exc:
        raise DimensionError(str(exc)) from None
