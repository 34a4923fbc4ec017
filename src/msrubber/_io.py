"""File helpers shared by every layer.

* **Outputs** are written atomically (a temporary file in the target's folder, renamed into place), with
  the permissions any other tool would give them (``0666 & ~umask``, or the mode of the file they
  replace). Inside :func:`output_transaction` (the CLI runs every command in one) the renames wait until
  the whole command has succeeded, so a command's outputs appear all or none, and the folders it created
  are removed again when it fails. A device or FIFO (``/dev/null``) is written directly, never replaced.
  Every failure to write raises :class:`~msrubber.exceptions.OutputError` naming the path.
* **Inputs** are read by :func:`read_text` and :func:`read_json`, which accept only regular UTF-8 text
  files of bounded size and turn every failure (missing, a folder, binary, UTF-16, malformed JSON, a
  400-digit number, NaN) into one error of the caller's class that names the file.
* :func:`read_csv_columns` validates numeric CSV columns (errors name the file, the line and the column).
"""

from __future__ import annotations

import csv
import json
import math
import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from .exceptions import DataError, MSRubberError, OutputError

__all__ = ["atomic_write_text", "atomic_path", "immediate_outputs", "check_writable", "ensure_dir", "output_transaction", "read_text", "read_json",
           "read_csv_columns", "MAX_INPUT_BYTES"]

#: largest input text file read [bytes]; a larger file is refused before it is read
MAX_INPUT_BYTES = 512 * 1024**2


# ----------------------------------------------------------------------------------- outputs
class _Transaction:
    """Outputs of one command: renamed into place on commit, removed (with new folders) on rollback."""

    def __init__(self) -> None:
        self.pending: list[tuple[Path, Path]] = []
        self.created_dirs: list[Path] = []

    def commit(self) -> None:
        try:
            while self.pending:
                tmp, target = self.pending[0]
                _replace(tmp, target)
                self.pending.pop(0)
        except BaseException:
            self.rollback()
            raise

    def rollback(self) -> None:
        for tmp, _ in self.pending:
            _unlink_quietly(tmp)
        self.pending.clear()
        for d in reversed(self.created_dirs):
            try:
                d.rmdir()  # only if empty: a folder that now holds other files stays
            except OSError:
                pass
        self.created_dirs.clear()


_STACK: list[_Transaction | None] = []  # None: an immediate_outputs() block


@contextmanager
def output_transaction() -> Iterator[_Transaction]:
    """Defer the renames of :func:`atomic_path` until the block succeeds; on any exception (including
    KeyboardInterrupt) remove the temporary files and the folders created inside the block."""
    tx = _Transaction()
    _STACK.append(tx)
    try:
        yield tx
    except BaseException:
        tx.rollback()
        raise
    finally:
        _STACK.remove(tx)
    tx.commit()


@contextmanager
def immediate_outputs() -> Iterator[None]:
    """Inside this block, :func:`atomic_path` renames at once even within a transaction: for caches and
    resumable results, which must survive an interruption of the command that writes them."""
    _STACK.append(None)
    try:
        yield
    finally:
        del _STACK[len(_STACK) - 1 - _STACK[::-1].index(None)]


def _unlink_quietly(p: Path) -> None:
    try:
        p.unlink()
    except OSError:
        pass


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _replace(tmp: Path, target: Path) -> None:
    try:
        os.replace(tmp, target)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise OutputError(f"cannot write {str(target)!r}: {_why(exc)}") from None


def _umask() -> int:
    try:  # Linux: read it without changing it (os.umask would, briefly, for every thread)
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def ensure_dir(path: str | os.PathLike[str]) -> Path:
    """Create ``path`` (and its parents) if needed; inside a transaction, folders it creates are removed
    again if the command fails.

    Raises
    ------
    OutputError
        If a component is a file, or the folder cannot be created.
    """
    d = Path(path)
    missing = []
    p = d
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        raise OutputError(f"cannot create folder {str(d)!r}: {str(p)!r} is not a folder")
    for m in reversed(missing):
        try:
            m.mkdir()
        except FileExistsError:
            if not m.is_dir():
                raise OutputError(f"cannot create folder {str(d)!r}: {str(m)!r} is not a folder") from None
            continue
        except OSError as exc:
            raise OutputError(f"cannot create folder {str(m)!r}: {_why(exc)}") from None
        if _STACK and _STACK[-1] is not None:
            _STACK[-1].created_dirs.append(m)
    return d


@contextmanager
def atomic_path(path: str | os.PathLike[str], *, immediate: bool = False) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; it replaces ``path`` only on success.

    If the body raises, the temporary file is removed and ``path`` is left untouched. Inside
    :func:`output_transaction` the rename waits for the transaction, unless ``immediate`` (used for the
    results of a resumable job, which must survive an interruption).

    Raises
    ------
    OutputError
        If the file cannot be created, written or renamed (the message names the path and the reason).
    """
    target = Path(path)
    if target.name in ("", ".", ".."):
        raise OutputError(f"cannot write {str(target)!r}: not a file name")
    try:
        st = target.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {str(target)!r}: {_why(exc)}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write {str(target)!r}: it is a folder")
    if st is not None and not stat.S_ISREG(st.st_mode):
        # a device or a FIFO (/dev/null, /dev/stdout): write to it, never replace it by a regular file
        try:
            yield target
        except OSError as exc:
            raise OutputError(f"cannot write {str(target)!r}: {_why(exc)}") from None
        return
    ensure_dir(target.parent)
    suffix = target.suffix if len(target.suffix) <= 16 else ""
    try:  # a short temporary name: a long but legal target name must not push it over NAME_MAX
        fd, tmp = tempfile.mkstemp(prefix=".msrubber-", suffix=".part" + suffix, dir=target.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {str(target)!r}: {_why(exc)}") from None
    tmp_path = Path(tmp)
    handed_over = False  # renamed, or queued for the transaction's rename
    # one guard from the creation of the temporary file to its rename: an interrupt (Ctrl-C) may land
    # between any two bytecodes, also after the body and before the rename (seen in CI under load: a
    # '.msrubber-*.part.json' left in a Monte Carlo job's parts folder)
    try:
        try:
            os.fchmod(fd, stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~_umask())
        except OSError:
            pass
        finally:
            os.close(fd)
        try:
            yield tmp_path
        except OSError as exc:
            if isinstance(exc, MSRubberError):
                raise
            raise OutputError(f"cannot write {str(target)!r}: {_why(exc)}") from None
        if _STACK and _STACK[-1] is not None and not immediate:
            _STACK[-1].pending.append((tmp_path, target))
        else:
            _replace(tmp_path, target)
        handed_over = True
    except BaseException:
        if not handed_over:
            _unlink_quietly(tmp_path)  # quiet if the rename had already happened
        raise


def check_writable(path: str | os.PathLike[str], folder: bool = False) -> Path:
    """Fail early, before any work, if ``path`` (a file, or a folder if ``folder``) cannot be written.

    Creates the missing folders (inside a transaction they are removed again if the command fails) and
    a temporary file in the target folder, which it removes at once.

    Raises
    ------
    OutputError
        Naming the path and the reason.
    """
    p = Path(path)
    if folder:
        if p.exists() and not p.is_dir():
            raise OutputError(f"cannot write into {str(p)!r}: it is a file, not a folder")
        d = ensure_dir(p)
    else:
        if p.is_dir():
            raise OutputError(f"cannot write {str(p)!r}: it is a folder")
        if p.exists() and not p.is_file():
            return p  # a device or FIFO: written directly
        d = ensure_dir(p.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".msrubber-", suffix=".part", dir=d)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OutputError(f"cannot write {'into ' if folder else ''}{str(p)!r}: {_why(exc)}") from None
    return p


def atomic_write_text(path: str | os.PathLike[str], text: str, *, immediate: bool = False) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_path`)."""
    with atomic_path(path, immediate=immediate) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)


# ----------------------------------------------------------------------------------- inputs
def read_text(path: str | os.PathLike[str], what: str = "file", error: type[MSRubberError] = DataError) -> str:
    """The text of a regular UTF-8 file (a UTF-8 byte-order mark is allowed).

    Raises
    ------
    error
        If the file is missing or unreadable, not a regular file, larger than :data:`MAX_INPUT_BYTES`,
        binary, UTF-16 or otherwise not UTF-8; the message names the file.
    """
    p = Path(path)
    try:
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            raise error(f"cannot read {what} {str(p)!r}: it is a folder")
        if not stat.S_ISREG(st.st_mode):
            raise error(f"cannot read {what} {str(p)!r}: not a regular file")
        if st.st_size > MAX_INPUT_BYTES:
            raise error(f"cannot read {what} {str(p)!r}: {st.st_size} bytes is more than the limit of "
                        f"{MAX_INPUT_BYTES} bytes")
        data = p.read_bytes()
    except OSError as exc:
        raise error(f"cannot read {what} {str(p)!r}: {_why(exc)}") from None
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise error(f"{p}: the {what} is UTF-16 text; save it as UTF-8")
    if b"\x00" in data:
        raise error(f"{p}: the {what} is not a text file (it holds NUL bytes)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{p}: the {what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
                    "save it as UTF-8") from None


def _json_float(s: str) -> float:
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(f"the number {s} is beyond the range of a double")
    return v


def _json_int(s: str) -> int:
    if len(s.lstrip("-")) > 308:
        raise ValueError(f"an integer of {len(s.lstrip('-'))} digits is beyond the range of a double")
    return int(s)


def _json_constant(s: str):
    raise ValueError(f"{s} is not a number in JSON")


def read_json(path: str | os.PathLike[str], what: str = "JSON file", error: type[MSRubberError] = DataError,
              with_text: bool = False):
    """Parse a JSON file read by :func:`read_text`; numbers are finite doubles (no NaN, no Infinity, no
    400-digit integers). With ``with_text``, ``(data, text)``: the text gives a key's line
    (:func:`msrubber.schema.json_key_lines`).

    Raises
    ------
    error
        For any reason that :func:`read_text` names, or malformed JSON (with its line and column).
    """
    text = read_text(path, what, error)
    try:
        data = json.loads(text, parse_float=_json_float, parse_int=_json_int, parse_constant=_json_constant)
        return (data, text) if with_text else data
    except json.JSONDecodeError as exc:
        raise error(f"{path}: the {what} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except ValueError as exc:
        raise error(f"{path}: the {what} holds a number out of range: {exc}") from None
    except RecursionError:
        raise error(f"{path}: the {what} is nested too deeply") from None


def read_csv_header(path: str | os.PathLike[str], what: str = "data file",
                    error: type[MSRubberError] = DataError) -> list[str]:
    """The column names of a CSV file: its first line that is neither blank nor a ``#`` comment ([] if
    there is none or it is malformed; :func:`read_csv_columns` then says what is wrong).

    Raises
    ------
    error
        For any reason that :func:`read_text` names.
    """
    text = read_text(path, what, error)
    head = next((ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")), "")
    try:
        return [h.strip() for h in next(csv.reader([head]))] if head else []
    except csv.Error:
        return []


def read_csv_columns(path: str | os.PathLike[str], columns: tuple[str, ...], positive: tuple[str, ...] = (),
                     nonnegative: tuple[str, ...] = (), maximum: dict[str, float] | None = None
                     ) -> dict[str, np.ndarray]:
    """Read the named numeric columns of a CSV file (``#`` comments and extra columns allowed).

    ``maximum`` maps a column to the largest value that is physically meaningful in it.

    Raises
    ------
    DataError
        For a file that :func:`read_text` refuses, a missing or duplicated column, a missing,
        non-numeric or non-finite cell, or a value that breaks ``positive``/``nonnegative``/``maximum``;
        the message names the file, the line and the column.
    """
    p = Path(path)
    text = read_text(p, "data file", DataError)
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise DataError(f"{p}: the file is empty (no header and no data)")
    header_line, header = lines[0]
    try:
        names = [h.strip() for h in next(csv.reader([header]))]
    except csv.Error as exc:
        raise DataError(f"{p}, line {header_line}: malformed header ({exc})") from None
    missing = [c for c in columns if c not in names]
    if missing:
        raise DataError(f"{p}, line {header_line}: missing column(s) {', '.join(missing)} (header is {', '.join(names)})")
    for c in columns:
        where = [i + 1 for i, n in enumerate(names) if n == c]
        if len(where) > 1:
            raise DataError(f"{p}, line {header_line}: column {c} appears {len(where)} times (columns "
                            f"{', '.join(map(str, where))}); keep one")
    idx = {c: names.index(c) for c in columns}
    if len(lines) == 1:
        raise DataError(f"{p}: no data rows after the header on line {header_line}")
    maximum = maximum or {}
    cols: dict[str, list[float]] = {c: [] for c in columns}
    for lineno, line in lines[1:]:
        try:
            cells = next(csv.reader([line]))
        except csv.Error as exc:
            raise DataError(f"{p}, line {lineno}: malformed row ({exc})") from None
        for c in columns:
            if idx[c] >= len(cells):
                raise DataError(f"{p}, line {lineno}, column {c}: missing cell")
            raw = cells[idx[c]].strip()
            try:
                v = float(raw)
            except ValueError:
                raise DataError(f"{p}, line {lineno}, column {c}: {raw[:40]!r} is not a number") from None
            if not math.isfinite(v):
                raise DataError(f"{p}, line {lineno}, column {c}: {raw[:40]!r} is not finite")
            if c in positive and v <= 0:
                raise DataError(f"{p}, line {lineno}, column {c}: {v!r} must be > 0")
            if c in nonnegative and v < 0:
                raise DataError(f"{p}, line {lineno}, column {c}: {v!r} must be >= 0")
            if c in maximum and v > maximum[c]:
                raise DataError(f"{p}, line {lineno}, column {c}: {v!r} is beyond the physical limit of "
                                f"{maximum[c]:g}")
            cols[c].append(v)
    return {c: np.array(v) for c, v in cols.items()}
