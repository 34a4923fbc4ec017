"""Figure 8 of the paper: frequency responses, open vs closed loop."""

from __future__ import annotations

from .._io import atomic_path
from .modulus import _pyplot
from .simulation import wrap_title


def plot_frequency_responses(cols, labels, path, title=None):
    """One panel per output: ``open_<label>`` and ``closed_<label>`` against ``frequency_Hz`` (log-log)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(labels), figsize=(4.3 * len(labels), 3.6), squeeze=False)
    units = {"body_acceleration": "[(m/s²)/(m/s)]", "suspension_deflection": "[m/(m/s)]", "tire_deflection": "[m/(m/s)]"}
    for ax, lab in zip(axes[0], labels):
        ax.loglog(cols["frequency_Hz"], cols[f"open_{lab}"], "k--", label="open loop (K = 0)")
        ax.loglog(cols["frequency_Hz"], cols[f"closed_{lab}"], "C0", label="closed loop")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|{lab.replace('_', ' ')}| {units.get(lab, '')}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(wrap_title(title, 100))
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
