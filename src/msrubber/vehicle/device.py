"""The suspension devices: the MS-rubber mount of Wang et al. (2021), Section 4.1 and Eq. (30), and the MR
damper of Spencer et al. (1997) (the Bouc-Wen model of :mod:`msrubber.mrdamper`).

A device is data: its kind (:class:`DeviceKind`, what the engine does with it), the spring and damper in
parallel with it, how its force follows from its deflection, and its command range. The engine
(:mod:`msrubber.simulation.engine`) integrates either kind in any vehicle.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from ..exceptions import ParameterError
from ..limits import check_vehicle_value
from ..mrdamper.kernels import substeps_for
from ..mrdamper.parameters import BoucWenParameters

__all__ = ["MSRubberDevice", "WANG2021_DEVICE", "MRDamperDevice", "DeviceKind", "DEVICE_TYPES",
           "MR_DAMPER_PARALLEL_STIFFNESS"]


class DeviceKind(enum.IntEnum):
    """What the engine steps for a device (its ``kinds[i]``)."""

    MS_RUBBER = 0  #: the MS-rubber material step (elastic + Maxwell + Berg friction, the field law)
    MR_DAMPER = 1  #: the Bouc-Wen MR damper of Spencer et al. (1997)


@dataclass(frozen=True)
class MSRubberDevice:
    """Shear-mode sandwich of MS-rubber layers, in parallel with a linear spring and a damper.

    ``stacks`` parallel stacks of ``layers / stacks`` layers each; in a stack the layers are in series,
    so the shear strain is ``deflection / (layers/stacks * layer_thickness)``, and the force is
    ``stacks * layer_area * stress``.

    Parameters
    ----------
    layers : int
        Total number of MS-rubber layers [-].
    stacks : int
        Parallel stacks [-]; ``layers`` must be a multiple of it.
    layer_thickness : float
        Thickness of one layer [m].
    layer_area : float
        Sheared area of one layer [m^2].
    parallel_stiffness : float
        Linear spring in parallel [N/m].
    damping : float
        Viscous damper c_s in parallel [N s/m].
    """

    layers: int = 10
    stacks: int = 2
    layer_thickness: float = 0.04
    layer_area: float = 0.01
    parallel_stiffness: float = 2100.0
    damping: float = 200.0
    source: str = "Wang et al. (2021) Front. Mater. 8:659780, Sec. 4.1, Eq. (30)"

    def __post_init__(self):
        for key, kind in (("layers", "layers"), ("stacks", "layers"), ("layer_thickness", "thickness"),
                          ("layer_area", "area"), ("parallel_stiffness", "stiffness"), ("damping", "damping")):
            check_vehicle_value(f"device {key}", getattr(self, key), kind,
                                allow_zero=key in ("parallel_stiffness", "damping"), error=ParameterError)
        if self.layers % self.stacks:
            raise ParameterError(f"layers = {self.layers} is not a multiple of stacks = {self.stacks}")

    @property
    def strain_per_deflection(self) -> float:
        """Shear strain per metre of suspension deflection [1/m]."""
        return 1.0 / (self.layers // self.stacks * self.layer_thickness)

    @property
    def force_per_stress(self) -> float:
        """Device force per unit shear stress [m^2]."""
        return self.stacks * self.layer_area

    kind = DeviceKind.MS_RUBBER
    #: the name of the kind in a vehicle file's ``device.type``
    type_name = "ms-rubber"
    #: the unit of the command (the applied field)
    command_unit = "T"

    def linear_stiffness(self, shear_modulus: float) -> float:
        """Eq. (30): rubber stiffness for a shear modulus [Pa], without the parallel spring [N/m]."""
        return self.force_per_stress * shear_modulus * self.strain_per_deflection

    def to_dict(self) -> dict:
        """The device's keys in a vehicle file."""
        return {k: getattr(self, k) for k in ("layers", "stacks", "layer_thickness", "layer_area",
                                              "parallel_stiffness", "damping")}


#: Eq. (30): the shear modulus of the design model's linearised rubber [Pa] (8000 N/m for the paper's device)
EQ30_MODULUS = 8.0e4

#: Sec. 4.1: 10 layers of 0.04 m x (0.10 m)^2 in two stacks of five, 2100 N/m in parallel, c_s = 200 N s/m
WANG2021_DEVICE = MSRubberDevice()


#: the coil spring beside the MR damper by default [N/m]: the paper's corner's static stiffness, the
#: parallel spring (2100 N/m) plus the rubber's Eq. (30) stiffness (8000 N/m), so that a car with either
#: device has the same static stiffness and natural frequencies (docs/interpretations.md D4)
MR_DAMPER_PARALLEL_STIFFNESS = 2100.0 + 8000.0


@dataclass(frozen=True)
class MRDamperDevice:
    """A magnetorheological damper (the Bouc-Wen model of Spencer et al. 1997) with a spring in parallel.

    The damper's force on the body is Spencer's ``F = c1 y' + k1 x + f0`` without the preload ``f0``
    (a constant force, balanced in the static equilibrium like gravity, which the vehicle model leaves
    out; docs/interpretations.md D4), with ``x`` the suspension deflection from the static position and
    the deflection rate ``x'`` from Newmark's velocities. Its command is the coil current or voltage
    ``u`` in ``[0, command_max]`` (the unit of the parameters' ``command_unit``), after the field
    actuator's lag (Spencer's ``eta = 1 / tau_B``) and slew limit.

    Parameters
    ----------
    parameters : BoucWenParameters
        The damper (:mod:`msrubber.mrdamper`), e.g. :data:`msrubber.parameter_sets.spencer1997.damper`
        or the result of ``msrubber fit-records --model bouc-wen``.
    command_max : float
        Upper end of the command range [A or V]; the lower end is 0.
    parallel_stiffness : float
        Coil spring in parallel [N/m] (default :data:`MR_DAMPER_PARALLEL_STIFFNESS`).
    damping : float
        Viscous damper in parallel [N s/m] (default 0: the MR damper is the car's damper).
    max_substep : float
        Longest substep of the Bouc-Wen integration [s] (the step is split into equal substeps no longer
        than this; :func:`msrubber.mrdamper.kernels.step_into`).
    coil_resistance : float
        Resistance of the damper's coil [ohm], for the coil energy (``R i^2`` for a current command,
        ``u^2 / R`` for a voltage).
    """

    parameters: BoucWenParameters
    command_max: float
    parallel_stiffness: float = MR_DAMPER_PARALLEL_STIFFNESS
    damping: float = 0.0
    max_substep: float = 1.0e-3
    coil_resistance: float = 4.0
    source: str = ""

    kind = DeviceKind.MR_DAMPER
    type_name = "mr-damper"
    #: a force per unit "stress" and a strain per deflection of one: the damper's stress is its force
    force_per_stress = 1.0
    strain_per_deflection = 1.0

    def __post_init__(self):
        if not isinstance(self.parameters, BoucWenParameters):
            raise ParameterError(f"device parameters must be Bouc-Wen parameters, got {type(self.parameters).__name__}")
        for key in ("command_max", "max_substep", "coil_resistance"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ParameterError(f"device {key} = {v!r} must be a finite number > 0")
            object.__setattr__(self, key, float(v))
        if self.max_substep > 0.1:
            raise ParameterError(f"device max_substep = {self.max_substep!r} s must be at most 0.1 s")
        for key, kind in (("parallel_stiffness", "stiffness"), ("damping", "damping")):
            check_vehicle_value(f"device {key}", getattr(self, key), kind, allow_zero=True, error=ParameterError)
        self.parameters.check_command_range(self.command_max)
        if not self.source:
            object.__setattr__(self, "source", self.parameters.source)

    @property
    def command_unit(self) -> str:
        """``A`` or ``V``."""
        return self.parameters.command_unit

    def linear_stiffness(self, shear_modulus: float | None = None) -> float:
        """The damper's own linear stiffness ``k1`` [N/m] (the accumulator), without the parallel spring:
        the stiffness of the design model's device and the ``linear+u`` share (``shear_modulus``, an MS
        rubber's Eq. (30) modulus, does not apply)."""
        return self.parameters.k1

    def substeps(self, dt: float) -> int:
        """Bouc-Wen substeps of a time step ``dt`` [s]."""
        return substeps_for(dt, self.max_substep)

    def coil(self) -> tuple[float, float]:
        """The coil's resistance [ohm] and current per command [A/A, or A/V: ``i = u / R``], so that the
        coil power is ``R (a u)^2``."""
        return self.coil_resistance, (1.0 if self.command_unit == "A" else 1.0 / self.coil_resistance)

    def to_dict(self) -> dict:
        """The device's keys in a vehicle file (the parameters inline)."""
        return {"type": self.type_name, "parameters": self.parameters.to_dict(), "command_max": self.command_max,
                "parallel_stiffness": self.parallel_stiffness, "damping": self.damping,
                "max_substep": self.max_substep, "coil_resistance": self.coil_resistance}


#: the device types of a vehicle file's ``device.type``
DEVICE_TYPES = ("ms-rubber", "mr-damper")
