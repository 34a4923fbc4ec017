"""LQR state feedback on the linear quarter car, for comparison with the static H-infinity gain."""

from __future__ import annotations

import numpy as np

from .plant import LTIPlant

__all__ = ["lqr_gain"]


def lqr_gain(plant: LTIPlant, rho: float = 1.0, r_floor: float = 0.0) -> np.ndarray:
    """``K`` of ``u = -K x`` minimising ``int (z^T z + (rho - 1) u^T Dzu^T Dzu u) dt`` (python-control ``lqr``).

    With ``z = Cz x + Dzu u`` (the H-infinity design's performance outputs) the cost is
    ``x^T Q x + 2 x^T N u + u^T R u`` with ``Q = Cz^T Cz``, ``N = Cz^T Dzu``, ``R = rho Dzu^T Dzu``; ``rho = 1``
    weighs the outputs exactly as the H-infinity design does. ``r_floor`` adds ``r_floor * max eig(R) * I``
    to ``R``: a full car's four device forces have a combination (warp) that no body acceleration sees, so
    its ``R`` is singular and needs a floor (:func:`msrubber.simulation.vehicle.vehicle_lqr_gain`).
    """
    import control as ct

    Q = plant.Cz.T @ plant.Cz
    N = plant.Cz.T @ plant.Dzu
    R = rho * plant.Dzu.T @ plant.Dzu
    if r_floor > 0.0:
        R = R + r_floor * float(np.max(np.linalg.eigvalsh(R))) * np.eye(R.shape[0])
    K, _, _ = ct.lqr(plant.A, plant.Bu, Q, R, N)
    return np.asarray(K)
