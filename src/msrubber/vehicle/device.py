"""The MS-rubber suspension device of Wang et al. (2021), Section 4.1 and Eq. (30)."""

from __future__ import annotations

from dataclasses import dataclass

from ..exceptions import ParameterError
from ..limits import check_vehicle_value

__all__ = ["MSRubberDevice", "WANG2021_DEVICE"]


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

    def linear_stiffness(self, shear_modulus: float) -> float:
        """Eq. (30): rubber stiffness for a shear modulus [Pa], without the parallel spring [N/m]."""
        return self.force_per_stress * shear_modulus * self.strain_per_deflection


#: Eq. (30): the shear modulus of the design model's linearised rubber [Pa] (8000 N/m for the paper's device)
EQ30_MODULUS = 8.0e4

#: Sec. 4.1: 10 layers of 0.04 m x (0.10 m)^2 in two stacks of five, 2100 N/m in parallel, c_s = 200 N s/m
WANG2021_DEVICE = MSRubberDevice()
