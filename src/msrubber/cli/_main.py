"""The console script's entry point: one output transaction per command, one-line errors, exit codes."""

from __future__ import annotations

import sys

import click

from ..exceptions import MSRubberError
from ._base import cli


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class _Warnings:
    """msrubber's warnings of one command, one line each (once per message); others stay silent. They are
    printed when the command succeeds; a failing command prints only its one-line error."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def show(self, message, category, filename, lineno, file=None, line=None):
        from ..exceptions import MSRubberWarning

        text = f"msrubber: warning: {_one_line(message)}"
        if issubclass(category, MSRubberWarning) and text not in self.lines:
            self.lines.append(text)

    def flush(self) -> None:
        for text in self.lines:
            click.echo(text, err=True)
        self.lines.clear()


def _interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is anywhere in the chain of causes of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _fail(message: str, code: int = 2):
    click.echo(f"msrubber: error: {_one_line(message)}", err=True)
    sys.exit(code)


def main(argv=None) -> None:
    """Entry point of the ``msrubber`` console script.

    Every command runs in one output transaction (its files appear all or none) and ends with status 0,
    2 (one line ``msrubber: error: ...`` on stderr) or 130 (interrupted). With ``MSRUBBER_DEBUG=1`` an
    unexpected exception shows its traceback instead of one line.
    """
    import os
    import warnings

    from .._io import output_transaction

    debug = os.environ.get("MSRUBBER_DEBUG", "") not in ("", "0")
    shown = _Warnings()
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = shown.show
        try:
            with output_transaction():
                cli.main(args=argv, prog_name="msrubber", standalone_mode=False)
            shown.flush()
        except click.exceptions.Exit as exc:
            shown.flush()
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            _fail("interrupted", 130)
        except click.ClickException as exc:
            _fail(exc.format_message())
        except MSRubberError as exc:
            _fail(str(exc))
        except KeyboardInterrupt:
            _fail("interrupted", 130)
        except MemoryError:
            _fail("out of memory; use a shorter record, fewer realisations or a coarser grid")
        except RecursionError:
            _fail("the input is nested too deeply")
        except Exception as exc:  # noqa: BLE001 - the CLI's promise: one line, never a traceback
            if _interrupted(exc):  # Ctrl-C inside compiled code comes back wrapped (SystemError from numba)
                _fail("interrupted", 130)
            if debug:
                raise
            where = exc.__traceback__
            while where is not None and where.tb_next is not None:
                where = where.tb_next
            loc = f" at {os.path.basename(where.tb_frame.f_code.co_filename)}:{where.tb_lineno}" if where else ""
            _fail(f"internal error ({type(exc).__name__}{loc}: {exc}); please report it (MSRUBBER_DEBUG=1 shows the "
                  "traceback)")


if __name__ == "__main__":  # pragma: no cover
    main()
