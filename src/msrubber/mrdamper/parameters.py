"""Parameters of the Bouc-Wen MR-damper model of Spencer et al. (1997) [SI units].

The JSON form (keys as in :data:`~msrubber.mrdamper.kernels.PARAM_NAMES`)::

    alpha_a [N/m], alpha_b [N/(m u)], c0a [N s/m], c0b [N s/(m u)], c1a [N s/m], c1b [N s/(m u)],
    k0 [N/m], k1 [N/m], f0 [N], gamma [1/m^n], beta [1/m^n], A [-], n [-]

where ``u`` is the unit of the command: ampere for a coil current, volt for Spencer's voltage. ``f0``
is Spencer's ``-k1 x0`` (the accumulator's preload). Spencer's ``eta`` is not a parameter of the
device here: it is the field actuator's lag ``tau_b = 1/eta``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .._io import atomic_write_text, read_json
from ..exceptions import ParameterError
from .kernels import PARAM_NAMES, simulate_path, substeps_for

__all__ = ["BoucWenParameters", "load_bouc_wen", "save_bouc_wen", "simulate_force", "UNITS"]

#: the unit of each parameter ("u": the command's unit)
UNITS = {"alpha_a": "N/m", "alpha_b": "N/(m u)", "c0a": "N s/m", "c0b": "N s/(m u)", "c1a": "N s/m",
         "c1b": "N s/(m u)", "k0": "N/m", "k1": "N/m", "f0": "N", "gamma": "1/m^n", "beta": "1/m^n", "A": "-",
         "n": "-"}
_META = ("source", "command_unit", "model", "units")
#: parameters that may be negative (the others must be >= 0; A, n and beta > 0)
_SIGNED = ("f0", "gamma", "alpha_b", "c0b", "c1b")


@dataclass(frozen=True)
class BoucWenParameters:
    """The 13 parameters of Spencer's phenomenological model (see :mod:`msrubber.mrdamper.kernels`).

    Conditions checked: every value finite; ``A``, ``beta``, ``c0a + c1a`` and ``n >= 1`` positive;
    ``-beta < gamma <= beta`` (the loop is then dissipative, and z saturates at ``(A/(beta + gamma))^(1/n)``
    under loading, a finite yield force); ``alpha_a, c0a, c1a, k0,
    k1 >= 0``. The current-dependent ``alpha, c0, c1`` must stay >= 0 over the command range, which the
    device checks, since it knows the range.
    """

    alpha_a: float
    alpha_b: float
    c0a: float
    c0b: float
    c1a: float
    c1b: float
    k0: float
    k1: float
    f0: float
    gamma: float
    beta: float
    A: float
    n: float
    command_unit: str = "A"
    source: str = ""

    def __post_init__(self):
        for k in PARAM_NAMES:
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ParameterError(f"Bouc-Wen parameter {k} = {v!r} is not a number")
            if not math.isfinite(float(v)):
                raise ParameterError(f"Bouc-Wen parameter {k} = {v!r} is not finite")
            object.__setattr__(self, k, float(v))
            if k not in _SIGNED and v < 0:
                raise ParameterError(f"Bouc-Wen parameter {k} = {v!r} must be >= 0")
        for k in ("A", "beta"):
            if getattr(self, k) <= 0:
                raise ParameterError(f"Bouc-Wen parameter {k} = {getattr(self, k)!r} must be > 0")
        if self.n < 1.0:
            raise ParameterError(f"Bouc-Wen parameter n = {self.n!r} must be >= 1")
        if not -self.beta < self.gamma <= self.beta:
            raise ParameterError(f"Bouc-Wen parameter gamma = {self.gamma!r} must satisfy -beta < gamma <= beta = "
                                 f"{self.beta!r} (a bounded, dissipative loop with a finite yield force)")
        if self.c0a + self.c1a <= 0:
            raise ParameterError("Bouc-Wen parameters c0a + c1a must be > 0")
        if self.command_unit not in ("A", "V"):
            raise ParameterError(f"Bouc-Wen command_unit {self.command_unit!r} must be 'A' or 'V'")

    def check_command_range(self, u_max: float) -> None:
        """Refuse a command range [0, ``u_max``] over which alpha, c0 or c1 turns negative."""
        for k in ("alpha", "c0", "c1"):
            a, b = (("alpha_a", "alpha_b") if k == "alpha" else (f"{k}a", f"{k}b"))
            v = getattr(self, a) + getattr(self, b) * u_max
            if v < 0:
                raise ParameterError(f"Bouc-Wen {k}(u) = {a} + {b} u is {v:.6g} < 0 at u = {u_max:g} "
                                     f"{self.command_unit}")

    def as_array(self) -> np.ndarray:
        """The flat float64[13] of the kernels."""
        return np.array([getattr(self, k) for k in PARAM_NAMES], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"model": "bouc-wen", "command_unit": self.command_unit}
        out.update({k: getattr(self, k) for k in PARAM_NAMES})
        if self.source:
            out["source"] = self.source
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, origin: str = "parameters") -> "BoucWenParameters":
        """Build from a mapping with the keys of :data:`PARAM_NAMES` (and optionally ``command_unit``,
        ``source``); the message of any error names the key and ``origin``."""
        if not isinstance(data, Mapping):
            raise ParameterError(f"{origin}: expected a JSON object of Bouc-Wen parameters, got {type(data).__name__}")
        unknown = [k for k in data if k not in PARAM_NAMES and k not in _META]
        if unknown:
            raise ParameterError(f"{origin}: unknown Bouc-Wen parameter key {unknown[0]!r}")
        missing = [k for k in PARAM_NAMES if k not in data]
        if missing:
            raise ParameterError(f"{origin}: missing Bouc-Wen parameter key(s): {', '.join(missing)}")
        if data.get("model", "bouc-wen") != "bouc-wen":
            raise ParameterError(f"{origin}: model is {data.get('model')!r}, not 'bouc-wen'")
        try:
            return cls(**{k: data[k] for k in PARAM_NAMES}, command_unit=str(data.get("command_unit", "A")),
                       source=str(data.get("source", "")))
        except ParameterError as exc:
            raise ParameterError(f"{origin}: {exc}") from None


def load_bouc_wen(path) -> BoucWenParameters:
    """Read a Bouc-Wen parameter file (or the output of ``msrubber fit-records --model bouc-wen``, which
    nests them under ``parameters``)."""
    p = Path(path)
    data = read_json(p, "parameters file", ParameterError)
    if isinstance(data, Mapping) and isinstance(data.get("parameters"), Mapping):
        data = {**data["parameters"], **{k: data[k] for k in ("command_unit", "source") if k in data}}
    return BoucWenParameters.from_dict(data, origin=str(p))


def save_bouc_wen(params: BoucWenParameters, path) -> None:
    """Write a parameter file atomically."""
    atomic_write_text(path, json.dumps(params.to_dict(), indent=2) + "\n")


def simulate_force(params: "BoucWenParameters | np.ndarray", deflection, velocity, command, dt: float,
                   max_substep: float = 1e-3) -> tuple[np.ndarray, int]:
    """The damper's force [N] along a deflection history ``deflection[k]`` [m] with rate ``velocity[k]``
    [m/s] and effective command ``command[k]`` [A or V] at ``t = k dt``, from rest at the first sample
    (z = 0, the internal displacement y at the first deflection); substeps of at most ``max_substep`` [s]
    (docs/interpretations.md D2). Returns ``(force, failures)``: ``failures`` counts the steps whose
    substeps did not converge even when split.
    """
    p = params.as_array() if isinstance(params, BoucWenParameters) else np.asarray(params, dtype=float)
    x = np.ascontiguousarray(deflection, dtype=float)
    xd = np.ascontiguousarray(velocity, dtype=float)
    u = np.ascontiguousarray(command, dtype=float)
    if not (x.shape == xd.shape == u.shape and x.ndim == 1 and x.size >= 1):
        raise ParameterError("deflection, velocity and command must be 1-D arrays of one length")
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(max_substep) and max_substep > 0):
        raise ParameterError(f"dt = {dt!r} and max_substep = {max_substep!r} must be > 0 s")
    c0, c1 = p[2] + p[3] * u[0], p[4] + p[5] * u[0]
    out = np.empty(x.size)
    out[0] = c1 * c0 * xd[0] / (c0 + c1) + p[7] * x[0] + p[8]
    state0 = np.array([x[0], xd[0], 0.0, x[0]])
    out[1:], _, bad = simulate_path(x[1:], xd[1:], u[1:], dt, substeps_for(dt, max_substep), p, state0)
    return out, int(bad)
