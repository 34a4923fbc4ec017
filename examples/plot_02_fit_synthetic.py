"""
Fitting a synthetic data set and reading its intervals
======================================================

Synthetic rheometer data from known parameters (2 % noise, seeded), fitted by the paper's three rounds
(the joint refinement is left out to keep the example short). The fitted parameters come with 95 %
intervals; the figure compares them with the truth.
"""

import matplotlib.pyplot as plt
import numpy as np

from msrubber import get_parameter_set
from msrubber.identification import fit_msrubber_least_squares
from msrubber.identification.synthetic import synthesize_modulus_data

truth = get_parameter_set("wang2021-round3")
data, _ = synthesize_modulus_data(truth, noise=0.02, seed=0)
res = fit_msrubber_least_squares(data, 3, starts=2, seed=0, joint=False)
print({k: round(v, 3) for k, v in res.relative_error_percent.items()})

names = ["mu_e0", "tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2", "delta3"]
t = truth.to_dict()
p = res.parameters.to_dict()
fig, ax = plt.subplots(figsize=(8, 3.6))
for i, n in enumerate(names):
    lo, hi = res.ci95.get(n, (np.nan, np.nan))
    ax.errorbar(i, p[n] / t[n], yerr=[[p[n] / t[n] - lo / t[n]], [hi / t[n] - p[n] / t[n]]] if np.isfinite(lo * hi)
                else None, fmt="o", capsize=4)
ax.axhline(1.0, color="grey", ls="--")
ax.set_xticks(range(len(names)), names)
ax.set_ylabel("fitted / true [-] (95 % interval)")
ax.grid(True, alpha=0.3)
fig.tight_layout()
