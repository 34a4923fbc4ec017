"""
H-infinity static output feedback on a COMPleib plant
=====================================================

COMPleib's AC4 (Leibfritz 2004; 4 states, 1 input, 2 outputs), designed by the paper's LMIs followed by
the nonsmooth refinement. The best known static-output-feedback value is 0.9355; the figure shows the
largest singular value of the closed loop against frequency, open and closed loop.
"""

import matplotlib.pyplot as plt
import numpy as np

from msrubber.control import LTIPlant, closed_loop_frequency_response, synthesize_sof_hinf

# AC4 from COMPleib v1.1 (F. Leibfritz 2004), as evaluated from COMPleib.m
plant = LTIPlant(
    A=np.array([[-0.876, 1.0, -0.1209, 0.0], [8.9117, 0.0, -130.75, 0.0], [0.0, 0.0, -150.0, 0.0],
                [-1.0, 0.0, 0.0, -0.05]]),
    Bw=np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 1.0]]), Bu=np.array([[0.0], [0.0], [150.0], [0.0]]),
    Cz=np.array([[-0.25, 0.0, 0.0, 3.487], [0.0, 0.0, -3.0, 0.0]]), Dzw=np.array([[0.0, 0.25], [0.0, 0.0]]),
    Dzu=np.array([[0.0], [3.0]]), Cy=np.array([[-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0]]),
    Dyw=np.array([[0.0, 1.0], [0.01, 0.0]]), name="AC4")
design = synthesize_sof_hinf(plant, seed=0)
print(f"gamma = {design.gamma:.5g}, K = {design.K}")
f = np.geomspace(1e-3, 10, 300)
open_ = closed_loop_frequency_response(plant, np.zeros_like(design.K), f)
closed = closed_loop_frequency_response(plant, design.K, f)
fig, ax = plt.subplots(figsize=(7, 3.8))
def sigma_max(T):
    return np.array([np.linalg.svd(T[:, :, k], compute_uv=False)[0] for k in range(T.shape[2])])


ax.loglog(f, sigma_max(open_), label="open loop (K = 0)")
ax.loglog(f, sigma_max(closed), label=f"closed loop (gamma = {design.gamma:.4g})")
ax.set(xlabel="frequency [Hz]", ylabel="|T(j 2 pi f)|")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()
