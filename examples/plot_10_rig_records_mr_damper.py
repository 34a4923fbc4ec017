"""
A measured MR damper: Bouc-Wen and MS rubber fitted to rig records
===================================================================

Thirty records of a magnetorheological damper on a test rig (six sinusoidal excitations at five coil
currents; the project's decimated copies of the UTFSM data set, see tests/data/mr-damper-utfsm). Both
device models are fitted on two excitations at every current and predict the other four; the figure
shows measured and model loops at 0 A and 1 A for a held-out excitation, and the error of every record.
"""

from pathlib import Path
import warnings

import matplotlib.pyplot as plt
import numpy as np

from msrubber.identification import IdentifiabilityWarning
from msrubber.identification.records import import_utfsm
from msrubber.identification.rig_fit import Frame, fit_records

try:
    here = Path(__file__).resolve().parent
except NameError:  # run from a notebook
    here = Path.cwd()
folder = here.parent / "tests" / "data" / "mr-damper-utfsm"
files = sorted(folder.glob("*.txt"))
fitted = [import_utfsm(f) for f in files if f.name.startswith(("5mm3Hz", "25mm0x25Hz"))]
held = [import_utfsm(f) for f in files if not f.name.startswith(("5mm3Hz", "25mm0x25Hz"))]

results = {}
with warnings.catch_warnings():
    warnings.simplefilter("ignore", IdentifiabilityWarning)
    for model in ("bouc-wen", "msrubber"):
        results[model] = fit_records(fitted, model, frame=Frame("force"), validate=held, starts=3, seed=0)
        r = results[model]
        print(f"{model}: fitted {100 * r.relative_rms_error['overall']:.1f} %, held out "
              f"{100 * r.validation_relative_rms_error['overall']:.1f} % (relative RMS force error)")

fig, axes = plt.subplots(1, 3, figsize=(13, 4))
for ax, name in zip(axes[:2], ("10mm1Hz0A.txt", "10mm1Hz1A.txt")):
    inp, _ = results["bouc-wen"].predictions[name]
    sel = slice(inp.x.size // 2, inp.x.size // 2 + int(round(2 / (1.0 * inp.dt))))  # two cycles at 1 Hz
    ax.plot(1e3 * inp.x[sel], inp.measured[sel], "k", lw=1.2, label="measured")
    for model, style in (("bouc-wen", "--"), ("msrubber", ":")):
        ax.plot(1e3 * inp.x[sel], results[model].predictions[name][1][sel], style, lw=1.2, label=model)
    ax.set(title=f"{name} (predicted)", xlabel="displacement [mm]", ylabel="force [N]")
    ax.grid(True, alpha=0.3)
axes[0].legend(fontsize=8)
names = sorted({**results["bouc-wen"].relative_rms_error["records"],
                **results["bouc-wen"].validation_relative_rms_error["records"]})
for k, (model, colour) in enumerate((("bouc-wen", "C3"), ("msrubber", "C0"))):
    r = results[model]
    err = {**r.relative_rms_error["records"], **r.validation_relative_rms_error["records"]}
    axes[2].bar(np.arange(len(names)) + 0.4 * k, [100 * err[n] for n in names], 0.4, color=colour, label=model)
axes[2].axhline(15, color="grey", ls="--", lw=0.8)
axes[2].axhline(25, color="grey", ls=":", lw=0.8)
axes[2].set_xticks(np.arange(len(names)) + 0.2, [n[:-4] for n in names], rotation=90, fontsize=6)
axes[2].set(ylabel="relative RMS force error [%]", title="every record (fitted: 5mm3Hz, 25mm0x25Hz)")
axes[2].legend(fontsize=8)
fig.tight_layout()
plt.show()
