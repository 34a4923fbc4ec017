"""Cited parameter sets, by name.

>>> from msrubber.parameter_sets import get_parameter_set, available_parameter_sets
>>> "wang2021-round3" in available_parameter_sets()
True
"""

from __future__ import annotations

from ..exceptions import ParameterError
from ..materials.parameters import MSRubberParameters
from ..mrdamper.parameters import BoucWenParameters
from . import spencer1997, utfsm2022, wang2021

__all__ = ["get_parameter_set", "available_parameter_sets", "DEFAULT_MAXWELL", "DEFAULT_FRACTIONAL",
           "get_damper_parameter_set", "available_damper_parameter_sets"]

_REGISTRY: dict[str, MSRubberParameters] = {
    "wang2021-round1": wang2021.round1,
    "wang2021-round2": wang2021.round2,
    "wang2021-round3": wang2021.round3,
}

#: the full field-dependent Maxwell model of the paper
DEFAULT_MAXWELL = "wang2021-round3"
#: the paper's only fractional set (zero field, no field dependence)
DEFAULT_FRACTIONAL = "wang2021-round1"


def available_parameter_sets() -> list[str]:
    """Names of the built-in parameter sets."""
    return sorted(_REGISTRY)


def get_parameter_set(name: str) -> MSRubberParameters:
    """A built-in parameter set by name (see :func:`available_parameter_sets`)."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ParameterError(f"unknown parameter set {name!r}; available: {', '.join(available_parameter_sets())}") from None


#: MR dampers (Bouc-Wen parameters) by name, with the command range [A or V] of their identification
_DAMPERS: dict[str, tuple[BoucWenParameters, float]] = {
    "spencer1997": (spencer1997.damper, spencer1997.COMMAND_MAX_V),
    "utfsm2022": (utfsm2022.damper, utfsm2022.COMMAND_MAX_A),
}


def available_damper_parameter_sets() -> list[str]:
    """Names of the built-in MR-damper parameter sets."""
    return sorted(_DAMPERS)


def get_damper_parameter_set(name: str) -> tuple[BoucWenParameters, float]:
    """A built-in MR damper by name: its Bouc-Wen parameters and the upper end of its command range."""
    try:
        return _DAMPERS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown MR-damper parameter set {name!r}; available: "
                             f"{', '.join(available_damper_parameter_sets())}") from None
