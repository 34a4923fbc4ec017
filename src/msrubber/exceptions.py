"""Exception hierarchy of msrubber.

Every error that the library raises on purpose derives from :class:`MSRubberError`, so that the
command line can print one line and exit with status 2 for all of them, and so that users can
catch the specific class that concerns them.
"""

from __future__ import annotations

__all__ = [
    "MSRubberError",
    "ParameterError",
    "InputError",
    "ConfigError",
    "DataError",
    "ConvergenceError",
    "InfeasibleError",
    "SolverError",
    "DimensionError",
    "OutputError",
    "NumericalError",
    "LimitError",
    "MSRubberWarning",
    "ExtrapolationWarning",
    "GainBoundWarning",
]


class MSRubberError(Exception):
    """Base class of every error raised on purpose by msrubber."""


class ParameterError(MSRubberError, ValueError):
    """A material, vehicle or controller parameter is missing, unknown, non-finite or out of range."""


class InputError(MSRubberError, ValueError):
    """A call argument (strain amplitude, field, frequency, time step, ...) is invalid."""


class ConfigError(InputError):
    """A configuration value (of a study or vehicle file, a command-line option or an API configuration)
    breaks its rule in :mod:`msrubber.schema`. ``key`` names it (a key path or an option), ``line`` is its
    line in ``origin`` (1-based; None where there is no file)."""

    def __init__(self, message: str, key: str | None = None, line: int | None = None, origin: str | None = None):
        super().__init__(message)
        self.key, self.line, self.origin = key, line, origin


class DataError(MSRubberError, ValueError):
    """A data file is malformed: missing column, non-numeric cell, NaN, empty file, ..."""


class ConvergenceError(MSRubberError, RuntimeError):
    """An iterative method (Newton, bisection, coordinate descent) did not converge."""


class InfeasibleError(MSRubberError, RuntimeError):
    """An optimisation problem has no solution, e.g. no static output feedback stabilises a plant."""


class SolverError(MSRubberError, RuntimeError):
    """An external numerical solver (SDP, least squares) failed."""


class DimensionError(MSRubberError, ValueError):
    """Matrices or vectors have inconsistent shapes."""


class OutputError(MSRubberError, OSError):
    """An output file or folder cannot be written (permissions, a full disk, a parent that is a file, ...)."""


class NumericalError(MSRubberError, ArithmeticError):
    """A computation gave a non-finite result (overflow, a model driven beyond its range)."""


class LimitError(InputError):
    """A job whose size or memory is beyond the documented limits of :mod:`msrubber.limits`."""


class MSRubberWarning(UserWarning):
    """Base class of the warnings of msrubber (the CLI prints each as one line on stderr)."""


class ExtrapolationWarning(MSRubberWarning):
    """A model is used outside the range of the data or the physics it was built on."""


class GainBoundWarning(MSRubberWarning):
    """An H-infinity design whose infimum is only approached as the gain grows without bound."""
