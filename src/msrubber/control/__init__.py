"""Control design on plain matrices: H-infinity static output feedback (cvxpy is imported lazily)."""

from .hinf import HinfDesign, stabilizing_gain, synthesize_sof_hinf
from .lqr import lqr_gain
from .plant import (
    ClosedLoopNorm, LTIPlant, closed_loop_frequency_response, closed_loop_hinf_norm, closed_loop_matrices, load_plant,
)

__all__ = ["lqr_gain", "HinfDesign", "synthesize_sof_hinf", "stabilizing_gain", "LTIPlant", "ClosedLoopNorm",
           "closed_loop_hinf_norm", "closed_loop_matrices", "closed_loop_frequency_response", "load_plant"]
