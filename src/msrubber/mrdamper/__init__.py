"""The MR damper: the phenomenological Bouc-Wen model of Spencer et al. (1997); knows nothing of cars or
controllers."""

from .parameters import BoucWenParameters, load_bouc_wen, save_bouc_wen, simulate_force

__all__ = ["BoucWenParameters", "load_bouc_wen", "save_bouc_wen", "simulate_force"]
