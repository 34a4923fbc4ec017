"""
Dynamic modulus against strain, frequency and field
===================================================

The paper's round-3 parameters (Sec. 2.2): ``|G*|`` and the loss factor of MS rubber over the strain
amplitude, the frequency and the magnetic field. The friction makes the modulus fall with strain (the
Payne effect); the field stiffens the rubber through tanh²(B/B_s).
"""

import matplotlib.pyplot as plt
import numpy as np

from msrubber import MSRubber, get_parameter_set

rubber = MSRubber(get_parameter_set("wang2021-round3"))
fields = [0.0, 0.34, 0.83]  # [T]
fig, ax = plt.subplots(1, 3, figsize=(12, 3.6))
strains = np.geomspace(0.01, 0.05, 9)  # the range the parameters were identified on
freqs = np.array([1.0, 5, 10, 20, 40, 80])
for B in fields:
    G = [rubber.dynamic_modulus(g, B, 10.0).magnitude for g in strains]
    ax[0].semilogx(strains, np.array(G) / 1e3, marker="o", label=f"{B:g} T")
    Gf = rubber.dynamic_modulus(0.05, B, freqs)
    ax[1].plot(freqs, np.atleast_1d(Gf.magnitude) / 1e3, marker="o", label=f"{B:g} T")
    ax[2].plot(freqs, np.atleast_1d(Gf.loss_factor), marker="o", label=f"{B:g} T")
ax[0].set(xlabel="strain amplitude [-]", ylabel="|G*| [kPa] at 10 Hz")
ax[1].set(xlabel="frequency [Hz]", ylabel="|G*| [kPa] at 5 % strain")
ax[2].set(xlabel="frequency [Hz]", ylabel="loss factor [-] at 5 % strain")
for a in ax:
    a.grid(True, alpha=0.3)
    a.legend()
fig.tight_layout()
