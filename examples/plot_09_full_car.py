"""
A full car on a random road with two correlated tracks
======================================================

The built-in full car (Project Chrono's generic chassis with the paper's device at each corner) on a
random road whose right track is coherent with the left (Dodds & Robson 1973): heave, pitch and roll,
under passive-off and the on-off skyhook at every corner.
"""

import matplotlib.pyplot as plt

from msrubber.roads import random_road_pair
from msrubber.vehicle.model import builtin_vehicle
from msrubber.simulation.vehicle import VehicleSimulation, track_width

car = builtin_vehicle("full")
v = 60 / 3.6
left, right = random_road_pair(64e-6, v, 4.0, 1e-3, 0, "correlated", track_width=track_width(car))
fig, ax = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
for s in ("passive-off", "skyhook"):
    r = VehicleSimulation(car, s, left, speed=v, right_road=right).run()
    print(r.summary().splitlines()[0])
    ax[0].plot(r.time_s, r.body_acceleration, lw=1, label=s)
    ax[1].plot(r.time_s, r.pitch_acceleration, lw=1)
    ax[2].plot(r.time_s, r.roll_acceleration, lw=1)
ax[0].set_ylabel("heave acc. [m/s²]")
ax[1].set_ylabel("pitch acc. [rad/s²]")
ax[2].set_ylabel("roll acc. [rad/s²]")
ax[2].set_xlabel("time [s]")
ax[0].legend()
for a in ax:
    a.grid(True, alpha=0.3)
fig.tight_layout()
