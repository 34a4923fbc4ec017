"""Numbers published by Wang et al. (2021), Front. Mater. 8:659780, doi:10.3389/fmats.2021.659780.

Transcribed from the paper's text and tables (SI units); used only for comparison in the report.
"""

from ..parameter_sets import wang2021 as _w

SOURCE = "Wang et al. (2021) Front. Mater. 8:659780, doi:10.3389/fmats.2021.659780"

ROUND1 = {"mu_e0": 3.4587e4, "a": 0.2071, "b": 3.4587e4, "tau_fmax0": 3.2583e2, "gamma_half0": 2.6820e-2}
ROUND2 = {"mu_e0": 6.7583e4, "G1": 1.8256e4, "G2": 3.1283e4, "G3": 6.2925e4, "eta1": 1.8256e-1, "eta2": 1.5884e-2,
          "eta3": 2.3592e-3}
ROUND3 = {"B_s": 0.4263, "delta1": 16.2172, "delta2": 0.6538, "delta3": 2.0776}
RELATIVE_ERROR_PERCENT = {"round2": 2.769, "round3": 8.707}
HINF = {"alpha": _w.HINF_ALPHA, "beta": _w.HINF_BETA, "gamma": _w.HINF_GAMMA, "K": _w.HINF_K}
METRIC_ORDER = ("body_acceleration", "suspension_deflection", "tire_deflection")
#: Table 1, RMS under the bump: body acceleration [m/s^2], suspension deflection [m], tire deflection [m]
TABLE1 = {"passive-on": (5.9816e-1, 8.9908e-3, 1.3001e-3), "passive-off": (1.9965e-1, 9.6832e-3, 1.1542e-3),
          "hinf": (1.5413e-1, 5.5579e-3, 1.0462e-3), "active": (7.3811e-2, 5.4319e-3, 1.1910e-3),
          "skyhook": (1.9108e-1, 5.5873e-3, 9.8991e-4)}
#: Table 2, RMS under the random road
TABLE2 = {"passive-on": (5.1623e-1, 5.9717e-3, 3.9646e-3), "passive-off": (3.1670e-1, 1.3337e-2, 7.2957e-3),
          "hinf": (2.9139e-1, 7.3164e-3, 5.9427e-3), "active": (1.9974e-2, 8.7158e-3, 6.2132e-3),
          "skyhook": (3.5575e-2, 7.3842e-3, 6.0066e-3)}
