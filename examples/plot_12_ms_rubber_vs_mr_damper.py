"""
MS rubber against an MR damper in the same car
==============================================

The paper's question, "what can MS rubber do?", asked against the device an engineer would otherwise
buy: the paper's quarter car with its MS-rubber mount (``quarter``), and the same car with the MR damper
of Spencer et al. (1997) in its place (``quarter-mr``: the Bouc-Wen model over 0-2.25 V, beside a coil
spring that gives the corner the same static stiffness; docs/interpretations.md D4). Both run the same
laws on the same random road (the paper's, Gd(n0) = 64e-6 m³, ISO 8608 class B, at 60 km/h, seed 0) in one
engine.
"""

import matplotlib.pyplot as plt
import numpy as np

from msrubber.roads import random_road
from msrubber.simulation.vehicle import VehicleSimulation

road = random_road(duration=8.0, seed=0)
strategies = ("passive-off", "passive-on", "skyhook", "hinf", "groundhook")
cars = {"MS rubber (quarter)": "quarter", "MR damper (quarter-mr)": "quarter-mr"}
metrics = {"weighted_body_acceleration": "Wk-weighted body acc. RMS [m/s²]",
           "dynamic_tire_load": "dynamic tire load RMS [-]", "suspension_deflection": "suspension deflection RMS [m]"}
values = {c: {s: VehicleSimulation(v, s, road, speed=60 / 3.6).run().to_dict()["rms"] for s in strategies}
          for c, v in cars.items()}
for c in cars:
    print(c, {s: round(values[c][s]["weighted_body_acceleration"], 4) for s in strategies})

fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
x = np.arange(len(strategies))
for ax, (key, label) in zip(axes, metrics.items()):
    for j, c in enumerate(cars):
        ax.bar(x + (j - 0.5) * 0.38, [values[c][s][key] for s in strategies], 0.38, label=c)
    ax.set_xticks(x, strategies, rotation=35, ha="right")
    ax.set_title(label, fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
axes[0].legend(fontsize=8)
fig.tight_layout()
