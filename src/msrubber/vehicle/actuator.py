"""The electromagnet that sets the field: first-order lag, slew-rate limit, and coil power."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError
from ..schema import check

__all__ = ["FieldActuator", "IDEAL_ACTUATOR"]


@dataclass(frozen=True)
class FieldActuator:
    """Field actuator model.

    The applied field follows the commanded one as ``tau_B dB/dt = B_cmd - B``, then its rate is
    limited to ``slew_rate``. The coil current is taken proportional to the field below saturation,
    ``i = B / tesla_per_ampere``, and the coil power is ``P = R i^2``.

    Parameters
    ----------
    tau_B : float
        Time constant [s]; 0 (default) is the paper's instantaneous field.
    slew_rate : float
        Largest rate of change [T/s], finite; 0 means no limit.
    resistance : float
        Coil resistance R [ohm]. Illustrative default (not from the paper): 4 ohm.
    tesla_per_ampere : float
        Field per coil current [T/A]. Illustrative default: 0.25 T/A (3.3 A, 44 W at 0.83 T).
    """

    tau_B: float = 0.0
    slew_rate: float = 0.0
    resistance: float = 4.0
    tesla_per_ampere: float = 0.25

    def __post_init__(self):
        for key in ("tau_B", "slew_rate", "resistance", "tesla_per_ampere"):  # msrubber.schema.FIELDS
            check(key, getattr(self, key), key=f"actuator {key}", error=ParameterError)

    @property
    def kernel_slew(self) -> float:
        return float(self.slew_rate)

    def power(self, field_T) -> np.ndarray:
        """Coil power [W] for the applied field [T]."""
        i = np.asarray(field_T, dtype=float) / self.tesla_per_ampere
        return self.resistance * i**2

    def energy(self, field_T, dt: float) -> float:
        """Coil energy [J] over a record of step ``dt`` [s] (rectangle rule, field held over each step)."""
        return float(np.sum(self.power(np.asarray(field_T)[1:])) * dt)


#: the paper's actuator: the field follows the command at once
IDEAL_ACTUATOR = FieldActuator()
