"""
The inverse model on a non-monotone branch
==========================================

The stress of the next step as a function of the field, from one material state. Near a reversal of
the strain the elastic and the friction stresses pull in opposite directions and depend differently on
the field, so the stress rises and falls again over the field range: a needed stress can have two
fields. The paper's bisection assumes a monotone branch; the robust method scans the range, brackets
every root and returns a field whose stress is the one needed.
"""

import matplotlib.pyplot as plt
import numpy as np

from msrubber import MSRubber, get_parameter_set
from msrubber.inverse import InverseOptions, required_field

rubber = MSRubber(get_parameter_set("wang2021-round3"))
dt = 1e-3
t = np.arange(0, 0.12, dt)
strain = 0.02 * np.sin(2 * np.pi * 4 * t)  # a 4 Hz cycle, just past its peak at t = 62.5 ms
state = rubber.initial_state()
for g in strain[1:-1]:
    _, state = rubber.step(state, g, 0.5, dt)
B = np.linspace(0, 0.83, 300)
stress = np.array([rubber.step(state, strain[-1], b, dt)[0] for b in B])
target = stress[-1] + 0.5 * (stress.max() - stress[-1])

fig, ax = plt.subplots(figsize=(7, 3.8))
ax.plot(B, stress, label="stress of the next step")
ax.axhline(target, color="grey", ls="--", label="needed stress")
for method, marker in (("robust", "o"), ("bisection", "x")):
    r = required_field(rubber, state, strain[-1], target, dt, method=method, options=InverseOptions())
    print(f"{method:9s}: B = {r.field:.4f} T, stress {r.stress:.1f} Pa (needed {target:.1f} Pa), "
          f"{r.evaluations} evaluations")
    ax.plot(r.field, r.stress, marker, ms=10, label=f"{method}: B = {r.field:.3f} T")
ax.set(xlabel="field B [T]", ylabel="stress [Pa]")
ax.legend()
ax.grid(True, alpha=0.3)
fig.tight_layout()
