"""
Your own car as a study
=======================

A study file wires the whole chain: here a lighter quarter car with its own device, the paper's
material, three strategies, a bump and a random road. Running it twice shows the cache: the second run
does nothing again.
"""

import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from msrubber.study import parse_study
from msrubber.study.pipeline import run_study

work = Path(tempfile.mkdtemp())
(work / "car.json").write_text(json.dumps({"type": "quarter", "body_mass": 300.0, "wheel_mass": 40.0,
                                           "tire_stiffness": 200000.0,
                                           "device": {"layers": 8, "parallel_stiffness": 2500.0}}))
text = """
[study]
name = "light-car"
[vehicle]
file = "car.json"
[control]
strategies = ["passive-off", "skyhook", "hinf"]
gain = [4000.0, 2000.0]
[[roads]]
name = "bump"
kind = "bump"
duration = 2.0
[[roads]]
name = "rough"
kind = "random"
class = "C"
duration = 2.0
"""
study = parse_study(text, "light-car.toml", base=work)
first = run_study(study, work / "out")
second = run_study(study, work / "out")
print([(s.stage, s.status) for s in first.stages])
print([(s.stage, s.status) for s in second.stages])

fig, ax = plt.subplots(figsize=(7, 3.6))
for i, road in enumerate(("bump", "rough")):
    vals = [first.results[road][s]["body_acceleration"]["mean"] for s in study.strategies]
    ax.bar([j + 0.4 * i for j in range(len(vals))], vals, width=0.4, label=road)
ax.set_xticks([j + 0.2 for j in range(len(study.strategies))], study.strategies)
ax.set_ylabel("RMS body acceleration [m/s²]")
ax.legend()
ax.grid(True, axis="y", alpha=0.3)
fig.tight_layout()
