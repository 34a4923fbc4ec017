"""
The actuator-lag study
======================

The paper assumes the field follows the controller at once. A real electromagnet lags: a first-order
field with time constant tau_B. How much of the H-infinity and skyhook benefit over passive-off survives
the lag, on the paper's random road?
"""

import matplotlib.pyplot as plt
from dataclasses import replace

from msrubber import MSRubber, get_parameter_set
from msrubber.scenario import ControlSetup, paper_random_road, run_strategies
from msrubber.vehicle.actuator import FieldActuator

material = MSRubber(get_parameter_set("wang2021-round3"))
road = paper_random_road(seed=0)
base = run_strategies(("passive-off",), road, material=material)["passive-off"].rms["body_acceleration"]
taus = [0.0, 0.005, 0.01, 0.02, 0.04]
fig, ax = plt.subplots(figsize=(7, 3.8))
for s in ("hinf", "skyhook"):
    acc = [run_strategies((s,), road, material=material,
                          setup=replace(ControlSetup(), actuator=FieldActuator(tau_B=t)))[s].rms["body_acceleration"]
           for t in taus]
    ax.plot([1e3 * t for t in taus], acc, marker="o", label=s)
ax.axhline(base, color="grey", ls="--", label="passive-off")
ax.set(xlabel="field time constant tau_B [ms]", ylabel="RMS body acceleration [m/s²]")
ax.legend()
ax.grid(True, alpha=0.3)
fig.tight_layout()
