"""Material parameters identified by Wang et al. (2021), Section 2.2.

Source: Wang B, Hu T, Shen L, Li J, Xu Z, Kari L, Gong X (2021) Magneto-Sensitive Rubber in a Vehicle
Application Context - Exploring the Potential. Front. Mater. 8:659780. doi:10.3389/fmats.2021.659780

* Round 1: fractional element + friction + elastic spring, fitted at zero field (33 points).
  Note: the paper prints b = 3.4587e4, the same digits as mu_e0; it may be a transcription slip in
  the paper, but the value gives a plausible modulus and is used as printed (docs/interpretations.md).
* Round 2: three Maxwell elements + elastic spring at zero field, with tau_fmax0 and gamma_half0
  fixed from round 1 (relative error 2.769 %).
* Round 3: B_s, delta1..3 fitted on all data with round 2 fixed (relative error 8.707 %).

Rounds 1 and 2 carry no field dependence (delta = 0); B_s is set to the round-3 value, where it has no
effect, so that every set has all keys.
"""

from ..materials.parameters import MSRubberParameters

SOURCE = "Wang et al. (2021) Front. Mater. 8:659780, doi:10.3389/fmats.2021.659780, Sec. 2.2"

_B_S = 0.4263  # T, round 3

#: the rheometer grid of Sec. 2.1 that the parameters were identified on (rounds 1 and 2: zero field)
_GRID = {"strain_amplitude": (0.01, 0.05), "field_T": (0.0, 0.83), "frequency_Hz": (1.0, 80.0)}
_ZERO_FIELD = {**_GRID, "field_T": (0.0, 0.0)}

round1 = MSRubberParameters(
    mu_e0=3.4587e4, a=0.2071, b=3.4587e4, tau_fmax0=3.2583e2, gamma_half0=2.6820e-2,
    B_s=_B_S, delta1=0.0, delta2=0.0, delta3=0.0,
    source=SOURCE + ", round 1 (fractional, zero field)", calibration=_ZERO_FIELD,
)

round2 = MSRubberParameters(
    mu_e0=6.7583e4,
    G=(1.8256e4, 3.1283e4, 6.2925e4),
    eta=(1.8256e-1, 1.5884e-2, 2.3592e-3),
    tau_fmax0=3.2583e2, gamma_half0=2.6820e-2,
    B_s=_B_S, delta1=0.0, delta2=0.0, delta3=0.0,
    source=SOURCE + ", round 2 (three Maxwell elements, zero field)", calibration=_ZERO_FIELD,
)

round3 = round2.with_values(
    B_s=0.4263, delta1=16.2172, delta2=0.6538, delta3=2.0776,
    source=SOURCE + ", rounds 2 + 3 (three Maxwell elements with field dependence)", calibration=_GRID,
)

#: relative errors quoted by the paper [%] (definition not given in the paper)
RELATIVE_ERROR_PERCENT = {"round2": 2.769, "round3": 8.707}

# --------------------------------------------------------------------- the paper's vehicle study
# One place for the scenario of Secs. 3-4 (the quarter car itself is
# msrubber.vehicle.quarter_car.WANG2021_QUARTER_CAR, its device msrubber.vehicle.device).

#: H-infinity weights of Sec. 3.2 on the suspension and tire deflections in z [-]
HINF_ALPHA = 4.0
HINF_BETA = 10.0
#: the measured outputs of the published gain (Sec. 3.2's text; docs/interpretations.md H1)
HINF_MEASURE = ("tire-deflection", "body-velocity")
#: the published static gain K [N/m, N s/m] and its bound gamma (Sec. 3.2)
HINF_K = (8945.9, 2952.2)
HINF_GAMMA = 8.441
#: the field range [T] of the rheometer data (Sec. 2.1) and of the inverse model (Sec. 3.1)
FIELD_RANGE_T = (0.0, 0.83)
#: the bump of Eq. (48): height [m], length [m], at 90 km/h (25 m/s) for 5 s (Sec. 4.2)
BUMP = {"height": 0.04, "length": 5.0, "speed_kmh": 90.0, "duration": 5.0}
#: the random road of Eq. (49): Gq(n0) [m^3] at n0 = 0.1 1/m, 60 km/h, 5 s (Sec. 4.3)
RANDOM_ROAD = {"gq": 64e-6, "speed_kmh": 60.0, "duration": 5.0}
#: the time step of the simulations [s] (Sec. 4.1)
TIME_STEP = 1e-3
