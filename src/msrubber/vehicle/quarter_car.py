"""The quarter car of Wang et al. (2021), Section 3.2, Eqs. (19)-(27).

State ``x = [z_s - z_t, z_t - z_g, dz_s/dt, dz_t/dt]`` [m, m, m/s, m/s], disturbance ``w = dz_g/dt``
[m/s], control force ``u`` [N] (positive u pulls body and wheel together: it enters the body with
``-1/m_s`` and the wheel with ``+1/m_t``), performance outputs
``z = [d2z_s/dt2, alpha (z_s - z_t), beta (z_t - z_g)]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError

__all__ = ["QuarterCarParameters", "WANG2021_QUARTER_CAR", "MEASUREMENTS", "hinf_plant_matrices"]


@dataclass(frozen=True)
class QuarterCarParameters:
    """Quarter-car parameters.

    Parameters
    ----------
    m_s : float
        Sprung (body) mass [kg].
    m_t : float
        Unsprung (wheel) mass [kg].
    k_s : float
        Suspension stiffness [N/m].
    c_s : float
        Suspension damping [N s/m].
    k_t : float
        Tire stiffness [N/m].
    source : str
        Provenance.
    """

    m_s: float
    m_t: float
    k_s: float
    c_s: float
    k_t: float
    source: str = ""

    def __post_init__(self):
        for key in ("m_s", "m_t", "k_s", "c_s", "k_t"):
            v = float(getattr(self, key))
            if not np.isfinite(v):
                raise ParameterError(f"quarter-car parameter {key} = {v!r} is not finite")
            if v < 0 or (v == 0 and key in ("m_s", "m_t", "k_t")):
                raise ParameterError(f"quarter-car parameter {key} = {v!r} must be {'> 0' if key in ('m_s', 'm_t', 'k_t') else '>= 0'}")
            object.__setattr__(self, key, v)


#: Wang et al. (2021), Sec. 3.2: m_s = 504.5 kg, m_t = 62 kg, k_s = 10100 N/m, c_s = 200 N s/m, k_t = 252000 N/m
WANG2021_QUARTER_CAR = QuarterCarParameters(504.5, 62.0, 10100.0, 200.0, 252000.0,
                                            source="Wang et al. (2021) Front. Mater. 8:659780, Sec. 3.2")

#: measurable outputs, by CLI name -> row of C over the state x
MEASUREMENTS = {
    "suspension-deflection": (1.0, 0.0, 0.0, 0.0),
    "tire-deflection": (0.0, 1.0, 0.0, 0.0),
    "body-velocity": (0.0, 0.0, 1.0, 0.0),
    "wheel-velocity": (0.0, 0.0, 0.0, 1.0),
    "suspension-velocity": (0.0, 0.0, 1.0, -1.0),
}


def hinf_plant_matrices(car: QuarterCarParameters = WANG2021_QUARTER_CAR, alpha: float = 4.0, beta: float = 10.0,
                        measure=("tire-deflection", "body-velocity")) -> dict[str, np.ndarray]:
    """Matrices ``A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw`` of Eqs. (19)-(27) for the given measured outputs.

    ``alpha`` and ``beta`` weight the suspension and tire deflections in z [-]. The default measurement
    is the text's (tire deflection, body velocity), to which the published gain belongs; Eq. (23) selects
    (suspension deflection, body velocity) instead (docs/interpretations.md, H1).
    """
    for name, v in (("alpha", alpha), ("beta", beta)):
        if not np.isfinite(v) or v < 0:
            raise ParameterError(f"weight {name} = {v!r} must be finite and >= 0")
    unknown = [m for m in measure if m not in MEASUREMENTS]
    if unknown or not measure:
        raise ParameterError(f"unknown measured output {unknown[0] if unknown else '(none)'!r}; choose from {', '.join(MEASUREMENTS)}")
    ms, mt, ks, cs, kt = car.m_s, car.m_t, car.k_s, car.c_s, car.k_t
    A = np.array([[0, 0, 1, -1],
                  [0, 0, 0, 1],
                  [-ks / ms, 0, -cs / ms, cs / ms],
                  [ks / mt, -kt / mt, cs / mt, -cs / mt]], dtype=float)
    Bu = np.array([[0.0], [0.0], [-1.0 / ms], [1.0 / mt]])
    Bw = np.array([[0.0], [-1.0], [0.0], [0.0]])
    Cz = np.array([[-ks / ms, 0, -cs / ms, cs / ms], [alpha, 0, 0, 0], [0, beta, 0, 0]], dtype=float)
    Dzu = np.array([[-1.0 / ms], [0.0], [0.0]])
    Cy = np.array([MEASUREMENTS[m] for m in measure], dtype=float)
    return {"A": A, "Bw": Bw, "Bu": Bu, "Cz": Cz, "Dzw": np.zeros((3, 1)), "Dzu": Dzu, "Cy": Cy,
            "Dyw": np.zeros((len(measure), 1))}
