"""
A Pareto front of comfort and road holding
==========================================

What can MS rubber buy? NSGA-II over the constants of the passive mount (its field), the continuous
skyhook (its damping constant) and the ideal active suspension (its H-infinity weights), every point on
the same 3 random roads: Wk-weighted body acceleration against dynamic tire load. A small search, to
keep the example short; ``msrubber explore`` runs larger ones.
"""

import matplotlib.pyplot as plt

from msrubber.experiments.explore import explore
from msrubber.experiments.tuning import EvaluationSetup

res = explore(("passive-on", "skyhook-continuous", "active"), ("weighted_body_acceleration", "dynamic_tire_load"),
              setup=EvaluationSetup(realizations=3, duration=3.0, seed=0), population=8, generations=3)
print(res.findings())
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for s, pts in res.fronts.items():
    pts = sorted(pts, key=lambda p: p["weighted_body_acceleration"]["mean"])
    ax.plot([p["weighted_body_acceleration"]["mean"] for p in pts], [p["dynamic_tire_load"]["mean"] for p in pts],
            marker="o", ms=3.5, label=f"{s} (hypervolume {res.hypervolume[s]:.3f})")
ax.set(xlabel="Wk-weighted body acceleration a_w [m/s²]", ylabel="dynamic tire load / static [-]")
ax.legend(fontsize=8)
ax.grid(True, alpha=0.3)
fig.tight_layout()
