"""The 1-D constitutive model of magneto-sensitive rubber; knows nothing of cars or controllers."""

from .fractional import FractionalHistory, PronySeries, fractional_modulus, gl_derivative, prony_approximation
from .friction import friction_describing_function, loop_energy, steady_loop_peak
from .model import DynamicModulus, MaterialState, MSRubber, field_dependent_parameters
from .parameters import MSRubberParameters, load_parameters, save_parameters

__all__ = [
    "MSRubber", "MaterialState", "DynamicModulus", "MSRubberParameters", "load_parameters", "save_parameters",
    "field_dependent_parameters", "friction_describing_function", "loop_energy", "steady_loop_peak",
    "fractional_modulus", "gl_derivative", "FractionalHistory", "PronySeries", "prony_approximation",
]
