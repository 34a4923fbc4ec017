"""Material parameters of the MS-rubber constitutive model [SI units].

The JSON form uses the keys of Wang et al. (2021), Section 2.2::

    mu_e0 [Pa], G1..GN [Pa], eta1..etaN [s], tau_fmax0 [Pa], gamma_half0 [-],
    B_s [T], delta1, delta2, delta3 [-], a [-], b [Pa s^a]

``G``/``eta`` describe N parallel Maxwell elements (any N >= 0); ``a``/``b`` the fractional element.
A parameter set may hold either viscoelastic branch, or both; the model chooses one.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .._io import atomic_write_text, read_json
from ..exceptions import ParameterError

__all__ = ["MSRubberParameters", "load_parameters", "save_parameters"]

_SCALAR_KEYS = ("mu_e0", "tau_fmax0", "gamma_half0", "B_s", "delta1", "delta2", "delta3")
_MAXWELL_RE = re.compile(r"^(G|eta)([1-9][0-9]*)$")
_OPTIONAL_KEYS = ("a", "b")
#: keys that a parameters JSON file may carry as metadata; they are ignored by the model.
_META_KEYS = ("source", "name", "note", "relative_error_percent", "units")
#: the conditions of a calibration range, with their units
CALIBRATION_KEYS = {"strain_amplitude": "-", "field_T": "T", "frequency_Hz": "Hz"}


@dataclass(frozen=True)
class MSRubberParameters:
    """Parameters of the 1-D MS-rubber model (elastic + viscoelastic + smooth friction).

    Parameters
    ----------
    mu_e0 : float
        Elastic shear modulus at zero field [Pa].
    tau_fmax0 : float
        Maximum friction stress at zero field [Pa].
    gamma_half0 : float
        Strain at which half of the maximum friction stress is reached, at zero field [-].
    B_s : float
        Saturation flux density of the tanh^2 field dependence, Eqs. (8)-(10) [T].
    delta1, delta2, delta3 : float
        Magnetic enhancement of tau_fmax, gamma_1/2 and mu_e, Eqs. (8)-(10) [-]. Each must exceed -1.
    G : tuple of float
        Moduli of the parallel Maxwell elements [Pa]. May be empty.
    eta : tuple of float
        Relaxation times of the Maxwell elements [s], same length as ``G``.
    a : float or None
        Order of the fractional derivative element, 0 < a < 1 [-].
    b : float or None
        Coefficient of the fractional derivative element [Pa s^a].
    source : str
        Citation or provenance of the values.
    calibration : dict, optional
        The range of the data that the values were identified on: ``{"strain_amplitude": [lo, hi],
        "field_T": [lo, hi], "frequency_Hz": [lo, hi]}`` (any subset). Outside it the model is
        extrapolated, and the model warns (:class:`~msrubber.exceptions.ExtrapolationWarning`).

    Raises
    ------
    ParameterError
        If a value is non-finite or out of its physical range.
    """

    mu_e0: float
    tau_fmax0: float
    gamma_half0: float
    B_s: float
    delta1: float
    delta2: float
    delta3: float
    G: tuple[float, ...] = ()
    eta: tuple[float, ...] = ()
    a: float | None = None
    b: float | None = None
    source: str = field(default="", compare=False)
    calibration: Mapping[str, tuple[float, float]] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.calibration is not None:
            object.__setattr__(self, "calibration", _check_calibration(self.calibration))
        object.__setattr__(self, "G", tuple(float(g) for g in self.G))
        object.__setattr__(self, "eta", tuple(float(e) for e in self.eta))
        for key in _SCALAR_KEYS:
            value = getattr(self, key)
            _check_finite(key, value)
            object.__setattr__(self, key, float(value))
        _check_positive("mu_e0", self.mu_e0, allow_zero=True)
        _check_positive("tau_fmax0", self.tau_fmax0)
        _check_positive("gamma_half0", self.gamma_half0)
        _check_positive("B_s", self.B_s)
        for key in ("delta1", "delta2", "delta3"):
            if getattr(self, key) <= -1.0:
                raise ParameterError(f"{key} = {getattr(self, key)!r} must be > -1 (1 + delta*tanh^2 must stay positive)")
        if len(self.G) != len(self.eta):
            raise ParameterError(f"G has {len(self.G)} values but eta has {len(self.eta)}; they must pair up")
        for i, (g, e) in enumerate(zip(self.G, self.eta), start=1):
            _check_finite(f"G{i}", g)
            _check_finite(f"eta{i}", e)
            _check_positive(f"G{i}", g)
            _check_positive(f"eta{i}", e)
        if (self.a is None) != (self.b is None):
            raise ParameterError("the fractional element needs both 'a' and 'b' (only one was given)")
        if self.a is not None:
            _check_finite("a", self.a)
            _check_finite("b", self.b)
            object.__setattr__(self, "a", float(self.a))
            object.__setattr__(self, "b", float(self.b))
            if not 0.0 < self.a < 1.0:
                raise ParameterError(f"a = {self.a!r} must lie in (0, 1)")
            _check_positive("b", self.b)

    # ------------------------------------------------------------------ properties
    @property
    def n_maxwell(self) -> int:
        """Number of Maxwell elements."""
        return len(self.G)

    @property
    def has_maxwell(self) -> bool:
        return len(self.G) > 0

    @property
    def has_fractional(self) -> bool:
        return self.a is not None

    def scalar_vector(self) -> np.ndarray:
        """``[mu_e0, tau_fmax0, gamma_half0, B_s, delta1, delta2, delta3]`` as float64 (kernel layout)."""
        return np.array([getattr(self, k) for k in _SCALAR_KEYS], dtype=np.float64)

    def with_values(self, **changes: Any) -> "MSRubberParameters":
        """A copy with some values replaced (validated again)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, float | str]:
        """The JSON mapping with the paper's keys (``G1..GN``, ``eta1..etaN``, ``a``, ``b``)."""
        out: dict[str, float | str] = {k: getattr(self, k) for k in ("mu_e0",)}
        for i, g in enumerate(self.G, start=1):
            out[f"G{i}"] = g
        for i, e in enumerate(self.eta, start=1):
            out[f"eta{i}"] = e
        for k in _SCALAR_KEYS[1:]:
            out[k] = getattr(self, k)
        if self.a is not None:
            out["a"] = self.a
            out["b"] = float(self.b)  # type: ignore[arg-type]
        if self.source:
            out["source"] = self.source
        if self.calibration:
            out["calibration"] = {k: list(v) for k, v in self.calibration.items()}
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, origin: str = "parameters") -> "MSRubberParameters":
        """Build from a mapping with the paper's keys.

        Raises
        ------
        ParameterError
            On a missing key, an unknown key, a non-numeric or non-finite value; the message names
            the key and ``origin``.
        """
        if not isinstance(data, Mapping):
            raise ParameterError(f"{origin}: expected a JSON object of parameters, got {type(data).__name__}")
        missing = [k for k in _SCALAR_KEYS if k not in data]
        if missing:
            raise ParameterError(f"{origin}: missing parameter key(s): {', '.join(missing)}")
        G: dict[int, float] = {}
        eta: dict[int, float] = {}
        scalars: dict[str, float] = {}
        for key, value in data.items():
            if key in _META_KEYS or key == "calibration":
                continue
            m = _MAXWELL_RE.match(key)
            if key not in _SCALAR_KEYS and key not in _OPTIONAL_KEYS and m is None:
                raise ParameterError(f"{origin}: unknown parameter key {key!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{origin}: parameter {key} = {value!r} is not a number")
            try:
                finite = math.isfinite(float(value))
            except OverflowError:
                finite = False
            if not finite:
                raise ParameterError(f"{origin}: parameter {key} = {str(value)[:40]} is not finite (beyond the range of a double)")
            if m is not None:
                (G if m.group(1) == "G" else eta)[int(m.group(2))] = float(value)
            else:
                scalars[key] = float(value)
        n = max([0, *G.keys(), *eta.keys()])
        for i in range(1, n + 1):
            for name, dct in (("G", G), ("eta", eta)):
                if i not in dct:
                    raise ParameterError(f"{origin}: missing parameter key {name}{i} (Maxwell elements must be numbered 1..{n})")
        try:
            return cls(
                **{k: scalars[k] for k in _SCALAR_KEYS},
                G=tuple(G[i] for i in range(1, n + 1)),
                eta=tuple(eta[i] for i in range(1, n + 1)),
                a=scalars.get("a"),
                b=scalars.get("b"),
                source=str(data.get("source", "")),
                calibration=data.get("calibration"),
            )
        except ParameterError as exc:
            raise ParameterError(f"{origin}: {exc}") from None


def load_parameters(path: str | os.PathLike[str]) -> MSRubberParameters:
    """Read a parameters JSON file.

    Raises
    ------
    ParameterError
        If the file is missing, is not JSON, or its contents are invalid.
    """

    p = Path(path)
    data = read_json(p, "parameters file", ParameterError)
    if isinstance(data, Mapping) and data.get("model") == "bouc-wen":
        raise ParameterError(f"{p}: holds Bouc-Wen MR-damper parameters, not MS-rubber ones")
    if isinstance(data, Mapping) and data.get("units") == "force":
        raise ParameterError(f"{p}: the parameters were fitted in force units (N, m), not as a material (Pa); fit "
                             "the records again with the device's geometry (msrubber fit-records --device FILE)")
    if isinstance(data, Mapping) and "parameters" in data and isinstance(data["parameters"], Mapping):
        # the output of ``msrubber fit --json`` and ``fit-records`` nests them; accept that too
        data = data["parameters"]
    return MSRubberParameters.from_dict(data, origin=str(p))


def save_parameters(params: MSRubberParameters, path: str | os.PathLike[str]) -> None:
    """Write a parameters JSON file atomically (never half-written)."""

    atomic_write_text(path, json.dumps(params.to_dict(), indent=2) + "\n")


def _check_calibration(cal) -> dict[str, tuple[float, float]]:
    if not isinstance(cal, Mapping):
        raise ParameterError(f"calibration must be an object with keys {', '.join(CALIBRATION_KEYS)}, got "
                             f"{type(cal).__name__}")
    out = {}
    for key, value in cal.items():
        if key not in CALIBRATION_KEYS:
            raise ParameterError(f"unknown calibration key {key!r}; expected {', '.join(CALIBRATION_KEYS)}")
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"calibration {key} = {value!r} must be a pair [low, high]") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
            raise ParameterError(f"calibration {key} = {value!r} must be a pair 0 <= low <= high")
        out[key] = (lo, hi)
    return out


def _check_finite(key: str, value: Any) -> None:
    try:
        ok = math.isfinite(float(value))
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"parameter {key} = {value!r} is not a number") from None
    if not ok:
        raise ParameterError(f"parameter {key} = {value!r} is not finite")


def _check_positive(key: str, value: float, allow_zero: bool = False) -> None:
    if value < 0.0 or (value == 0.0 and not allow_zero):
        raise ParameterError(f"parameter {key} = {value!r} must be {'>= 0' if allow_zero else '> 0'}")
