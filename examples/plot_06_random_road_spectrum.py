"""
A random road and its spectrum against ISO 8608
===============================================

A random road of Eq. (49) (Gq(n0) = 64e-6 m³ at n0 = 0.1 cycles/m, 60 km/h), made by the FFT method
with seeded phases, and its Welch estimate against the formula G_q(f) = G_q(n0) v (n0 / f)²: the road
follows the spectrum inside ISO 8608's band.
"""

import matplotlib.pyplot as plt
from scipy import signal

from msrubber.roads import random_road, road_psd

v = 60 / 3.6
road = random_road(64e-6, v, duration=200.0, dt=1e-3, seed=0)
f, P = signal.welch(road.elevation_m, fs=1 / road.dt, nperseg=2**15)
band = (f > 0.011 * v) & (f < 2.83 * v)
fig, ax = plt.subplots(figsize=(7, 3.8))
ax.loglog(f[band], P[band], lw=1, label="Welch estimate of the road")
ax.loglog(f[band], road_psd(f[band], 64e-6, v), "k--", label="Eq. (49): Gq(n0) v (n0/f)^2")
ax.set(xlabel="frequency [Hz]", ylabel="one-sided PSD [m²/Hz]")
ax.legend()
ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()
