"""
The quarter car on the bump under the five strategies
=====================================================

The paper's Sec. 4.2: the bump of Eq. (48) at 90 km/h, the five strategies with the published gain.
The body acceleration, the suspension and the tire deflection against time (the paper's Fig. 10).
"""

import matplotlib.pyplot as plt

from msrubber.control.strategies import PAPER_STRATEGIES
from msrubber.scenario import ControlSetup, paper_bump, run_strategies
from msrubber import MSRubber, get_parameter_set

results = run_strategies(PAPER_STRATEGIES, paper_bump(), material=MSRubber(get_parameter_set("wang2021-round3")),
                         setup=ControlSetup())
for s, r in results.items():
    print(f"{s:12s} body acceleration RMS {r.rms['body_acceleration']:.4f} m/s2")

fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for s, r in results.items():
    ax[0].plot(r.time_s, r.body_acceleration, lw=1, label=s)
    ax[1].plot(r.time_s, 1e3 * r.suspension_deflection, lw=1)
    ax[2].plot(r.time_s, 1e3 * r.tire_deflection, lw=1)
ax[0].set_ylabel("body acc. [m/s²]")
ax[1].set_ylabel("susp. defl. [mm]")
ax[2].set_ylabel("tire defl. [mm]")
ax[2].set_xlabel("time [s]")
ax[0].legend(ncol=3, fontsize=8)
for a in ax:
    a.set_xlim(0, 2)
    a.grid(True, alpha=0.3)
fig.tight_layout()
