"""Control design on plain matrices: H-infinity static output feedback (cvxpy is imported lazily)."""

from .hinf import HinfDesign, full_order_hinf_gamma, stabilizing_gain, synthesize_sof_hinf
from .lqr import lqr_gain
from .structure import GainStructure, load_structure
from .plant import (
    ClosedLoopNorm, LTIPlant, closed_loop_frequency_response, closed_loop_hinf_norm, closed_loop_matrices, load_plant,
)

__all__ = ["lqr_gain", "HinfDesign", "synthesize_sof_hinf", "stabilizing_gain", "full_order_hinf_gamma", "GainStructure",
           "load_structure", "LTIPlant", "ClosedLoopNorm",
           "closed_loop_hinf_norm", "closed_loop_matrices", "closed_loop_frequency_response", "load_plant"]
