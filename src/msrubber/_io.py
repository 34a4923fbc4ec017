"""File helpers shared by every layer: atomic writes (no output is ever half-written) and a validating
CSV reader (errors name the file, the line and the column)."""

from __future__ import annotations

import csv
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from .exceptions import DataError

__all__ = ["atomic_write_text", "atomic_path", "read_csv_columns"]


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it onto ``path`` only on success.

    If the body raises, the temporary file is removed and ``path`` is left untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part" + target.suffix, dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def read_csv_columns(path: str | os.PathLike[str], columns: tuple[str, ...], positive: tuple[str, ...] = (),
                     nonnegative: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read the named numeric columns of a CSV file (``#`` comments and extra columns allowed).

    Raises
    ------
    DataError
        For a missing or empty file, a missing column, a missing, non-numeric or non-finite cell, or a
        value that breaks ``positive``/``nonnegative``; the message names the file, the line and the column.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise DataError(f"cannot read data file {str(p)!r}: {exc.strerror}") from None
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise DataError(f"{p}: the file is empty (no header and no data)")
    header_line, header = lines[0]
    names = [h.strip() for h in next(csv.reader([header]))]
    missing = [c for c in columns if c not in names]
    if missing:
        raise DataError(f"{p}, line {header_line}: missing column(s) {', '.join(missing)} (header is {', '.join(names)})")
    idx = {c: names.index(c) for c in columns}
    if len(lines) == 1:
        raise DataError(f"{p}: no data rows after the header on line {header_line}")
    cols: dict[str, list[float]] = {c: [] for c in columns}
    for lineno, line in lines[1:]:
        cells = next(csv.reader([line]))
        for c in columns:
            if idx[c] >= len(cells):
                raise DataError(f"{p}, line {lineno}, column {c}: missing cell")
            raw = cells[idx[c]].strip()
            try:
                v = float(raw)
            except ValueError:
                raise DataError(f"{p}, line {lineno}, column {c}: {raw!r} is not a number") from None
            if not math.isfinite(v):
                raise DataError(f"{p}, line {lineno}, column {c}: {raw!r} is not finite")
            if c in positive and v <= 0:
                raise DataError(f"{p}, line {lineno}, column {c}: {v!r} must be > 0")
            if c in nonnegative and v < 0:
                raise DataError(f"{p}, line {lineno}, column {c}: {v!r} must be >= 0")
            cols[c].append(v)
    return {c: np.array(v) for c, v in cols.items()}
