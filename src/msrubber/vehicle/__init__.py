"""Quarter-car parameters and matrices."""

from .quarter_car import MEASUREMENTS, QuarterCarParameters, WANG2021_QUARTER_CAR, hinf_plant_matrices

__all__ = ["MEASUREMENTS", "QuarterCarParameters", "WANG2021_QUARTER_CAR", "hinf_plant_matrices"]
