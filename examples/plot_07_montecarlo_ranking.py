"""
A Monte Carlo ranking of the strategies
=======================================

One random road is one sample. Every strategy runs on the same 12 road realisations (paired), so
the ranking can be tested: the figure shows the spread of the RMS body acceleration, and the output
which neighbours in the ranking differ significantly.
"""

import matplotlib.pyplot as plt

from msrubber.experiments import MonteCarloConfig, run_montecarlo

mc = run_montecarlo(MonteCarloConfig(strategies=("passive-on", "passive-off", "skyhook", "hinf", "active"),
                                     realizations=12, duration=3.0, seed=0), workers=1, progress=False)
print(mc.summary_text())
data = [[r["metrics"][s]["body_acceleration"] for r in mc.per_realisation] for s in mc.config.strategies]
fig, ax = plt.subplots(figsize=(7, 3.8))
ax.boxplot(data)
ax.set_xticks(range(1, len(data) + 1), mc.config.strategies)
ax.set_ylabel("RMS body acceleration [m/s²]")
ax.grid(True, alpha=0.3)
fig.tight_layout()
