"""Quarter-car parameters and matrices, and the MS-rubber device."""

from .device import WANG2021_DEVICE, MSRubberDevice
from .quarter_car import MEASUREMENTS, WANG2021_QUARTER_CAR, QuarterCarParameters, hinf_plant_matrices

__all__ = ["MEASUREMENTS", "QuarterCarParameters", "WANG2021_QUARTER_CAR", "hinf_plant_matrices", "MSRubberDevice",
           "WANG2021_DEVICE"]
