"""Generalised LTI plants for static-output-feedback design, and exact closed-loop H-infinity norms.

Plant::

    dx/dt = A x + Bw w + Bu u
    z     = Cz x + Dzw w + Dzu u
    y     = Cy x + Dyw w

Static output feedback ``u = K y`` gives the closed loop::

    Acl = A + Bu K Cy,   Bcl = Bw + Bu K Dyw,   Ccl = Cz + Dzu K Cy,   Dcl = Dzw + Dzu K Dyw
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .._io import read_json
from ..exceptions import DimensionError, InputError, SolverError
from .norms import hinf_norm

__all__ = ["LTIPlant", "ClosedLoopNorm", "closed_loop_matrices", "closed_loop_hinf_norm", "closed_loop_frequency_response",
           "load_plant"]

_NAMES = ("A", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw")


@dataclass(frozen=True)
class LTIPlant:
    """A generalised plant ``(A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw)`` (all float64, read-only).

    Missing ``Dzw``, ``Dzu``, ``Dyw`` default to zero blocks of the right size.

    Raises
    ------
    DimensionError
        If the blocks do not fit together.
    InputError
        If an entry is not finite.
    """

    A: np.ndarray
    Bw: np.ndarray
    Bu: np.ndarray
    Cz: np.ndarray
    Cy: np.ndarray
    Dzw: np.ndarray | None = None
    Dzu: np.ndarray | None = None
    Dyw: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        mats = {}
        for key in ("A", "Bw", "Bu", "Cz", "Cy"):
            mats[key] = _as_matrix(key, getattr(self, key))
        n = mats["A"].shape[0]
        if mats["A"].shape != (n, n):
            raise DimensionError(f"A must be square, got shape {mats['A'].shape}")
        for key in ("Bw", "Bu"):
            if mats[key].shape[0] != n:
                raise DimensionError(f"{key} must have {n} rows (the size of A), got shape {mats[key].shape}")
        for key in ("Cz", "Cy"):
            if mats[key].shape[1] != n:
                raise DimensionError(f"{key} must have {n} columns (the size of A), got shape {mats[key].shape}")
        nw, nu, nz, ny = mats["Bw"].shape[1], mats["Bu"].shape[1], mats["Cz"].shape[0], mats["Cy"].shape[0]
        for key, shape in (("Dzw", (nz, nw)), ("Dzu", (nz, nu)), ("Dyw", (ny, nw))):
            v = getattr(self, key)
            m = np.zeros(shape) if v is None else _as_matrix(key, v, shape)
            if m.shape != shape:
                raise DimensionError(f"{key} must have shape {shape}, got {m.shape}")
            mats[key] = m
        if nu == 0 or ny == 0:
            raise DimensionError(f"the plant needs at least one control input and one measurement (nu={nu}, ny={ny})")
        for key, m in mats.items():
            m.flags.writeable = False
            object.__setattr__(self, key, m)

    @property
    def dims(self) -> dict[str, int]:
        """``nx, nw, nu, nz, ny``."""
        return {"nx": self.A.shape[0], "nw": self.Bw.shape[1], "nu": self.Bu.shape[1], "nz": self.Cz.shape[0],
                "ny": self.Cy.shape[0]}

    def matrices(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in _NAMES}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], name: str = "") -> "LTIPlant":
        unknown = [k for k in data if k not in _NAMES and k not in ("name", "source", "note")]
        if unknown:
            raise InputError(f"unknown plant matrix {unknown[0]!r}; expected {', '.join(_NAMES)}")
        missing = [k for k in ("A", "Bw", "Bu", "Cz", "Cy") if k not in data]
        if missing:
            raise InputError(f"plant is missing matrix {missing[0]!r}")
        return cls(**{k: data.get(k) for k in _NAMES}, name=str(data.get("name", name)))

    def to_dict(self) -> dict[str, list]:
        return {k: getattr(self, k).tolist() for k in _NAMES}


def load_plant(path: str | os.PathLike[str]) -> LTIPlant:
    """Read a plant JSON file with the matrices ``A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw`` as nested lists."""

    p = Path(path)
    data = read_json(p, "plant file", InputError)
    if not isinstance(data, Mapping):
        raise InputError(f"{p}: expected a JSON object of matrices")
    try:
        return LTIPlant.from_dict(data, name=p.stem)
    except (InputError, DimensionError) as exc:
        raise type(exc)(f"{p}: {exc}") from None


def _as_matrix(key: str, value, shape=None) -> np.ndarray:
    if isinstance(value, (str, bytes, Mapping)) or _has_bool(value):
        raise InputError(f"matrix {key} is not numeric (a nested list of numbers is expected)")
    try:
        m = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"matrix {key} is not numeric (a nested list of numbers of equal lengths is expected)") from None
    if m.size > MAX_PLANT_ENTRIES:
        raise InputError(f"matrix {key} has {m.size} entries, more than the limit of {MAX_PLANT_ENTRIES}")
    if m.ndim == 1 and shape is not None and m.size == shape[0] * shape[1]:
        m = m.reshape(shape)
    elif m.ndim == 1:
        m = m.reshape(1, -1) if key.startswith(("C", "D")) else m.reshape(-1, 1)
    if m.ndim != 2:
        raise DimensionError(f"matrix {key} must be 2-D, got {m.ndim}-D")
    if not np.all(np.isfinite(m)):
        raise InputError(f"matrix {key} has a non-finite entry")
    return m


#: largest matrix of a plant file [entries] (a 300-state A); the LMI design is practical up to about 100 states
MAX_PLANT_ENTRIES = 90_000


def _has_bool(value) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False


def closed_loop_matrices(plant: LTIPlant, K: np.ndarray):
    """``(Acl, Bcl, Ccl, Dcl)`` of ``u = K y``; ``K`` has shape (nu, ny)."""
    K = _check_gain(plant, K)
    return (plant.A + plant.Bu @ K @ plant.Cy, plant.Bw + plant.Bu @ K @ plant.Dyw,
            plant.Cz + plant.Dzu @ K @ plant.Cy, plant.Dzw + plant.Dzu @ K @ plant.Dyw)


def _check_gain(plant: LTIPlant, K) -> np.ndarray:
    d = plant.dims
    K = np.array(K, dtype=float)
    if K.ndim == 1 and K.size == d["nu"] * d["ny"]:
        K = K.reshape(d["nu"], d["ny"])
    if K.shape != (d["nu"], d["ny"]):
        raise DimensionError(f"gain K must have shape (nu, ny) = ({d['nu']}, {d['ny']}), got {K.shape}")
    if not np.all(np.isfinite(K)):
        raise InputError("gain K has a non-finite entry")
    return K


@dataclass(frozen=True)
class ClosedLoopNorm:
    """Exact closed-loop H-infinity norm of a static gain.

    Attributes
    ----------
    norm : float
        ``||T_zw||_inf`` (``inf`` if unstable).
    stable : bool
        All closed-loop eigenvalues in the open left half-plane.
    spectral_abscissa : float
        Largest real part of the closed-loop eigenvalues [1/s].
    peak_frequency : float
        Frequency of the peak gain [rad/s] (from SLICOT AB13DD; nan if unstable).
    """

    norm: float
    stable: bool
    spectral_abscissa: float
    peak_frequency: float


def closed_loop_hinf_norm(plant: LTIPlant, K, method: str = "auto", check: str = "thorough") -> ClosedLoopNorm:
    """Exact H-infinity norm of the closed loop ``u = K y``, independent of any LMI.

    ``method``: ``"auto"`` (SLICOT AB13DD, with the Bruinsma-Steinbuch iteration of
    :mod:`msrubber.control.norms` as a fallback when AB13DD fails or its answer is refuted), ``"slycot"``
    or ``"bbbs"`` (one algorithm only), or ``"control"`` (the larger of python-control's
    ``norm(sys, 'inf')`` and ``"auto"``: both return a value that the response reaches, and either can
    miss the peak on an ill-conditioned loop). ``check``: how an AB13DD answer is checked
    (:func:`msrubber.control.norms.hinf_norm`; ``"fast"`` in the optimiser's inner loop).

    Raises
    ------
    SolverError
        If every norm algorithm fails for this closed loop.
    """

    Acl, Bcl, Ccl, Dcl = closed_loop_matrices(plant, K)
    try:
        ev = np.linalg.eigvals(Acl)
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"closed-loop eigenvalues failed: {exc}") from None
    alpha = float(np.max(ev.real))
    if not alpha < 0.0:
        return ClosedLoopNorm(float("inf"), False, alpha, float("nan"))
    if method == "control":
        import control as ct

        res = hinf_norm(Acl, Bcl, Ccl, Dcl, method="auto", check=check)
        try:
            value = float(ct.norm(ct.ss(Acl, Bcl, Ccl, Dcl), "inf", tol=1e-10, print_warning=False))
        except Exception:  # noqa: BLE001 - slycot raises several classes; the auto chain has answered
            value = res.norm
        # both are values that the response reaches (level-set algorithms return a peak they found), so
        # the larger is the better answer: python-control's AB13DD call can miss the peak (COMPleib DIS5:
        # 1002.5 where the response reaches 1035.5, which the checked chain of hinf_norm finds)
        value = max(value, res.norm) if math.isfinite(value) else res.norm
        return ClosedLoopNorm(value, True, alpha, res.peak_frequency)
    if method not in ("auto", "slycot", "bbbs"):
        raise InputError(f"method = {method!r}; choose 'auto', 'slycot', 'bbbs' or 'control'")
    res = hinf_norm(Acl, Bcl, Ccl, Dcl, method=method, check=check)
    return ClosedLoopNorm(res.norm, True, alpha, res.peak_frequency)


def closed_loop_frequency_response(plant: LTIPlant, K, frequency_Hz) -> np.ndarray:
    """Complex ``T_zw(j 2 pi f)`` of the closed loop ``u = K y`` (python-control), shape (nz, nw, nf).

    ``K = 0`` gives the open loop.
    """
    import control as ct

    Acl, Bcl, Ccl, Dcl = closed_loop_matrices(plant, K)
    w = 2 * np.pi * np.asarray(frequency_Hz, dtype=float)
    resp = ct.ss(Acl, Bcl, Ccl, Dcl).frequency_response(w)
    return np.asarray(resp.complex).reshape(Ccl.shape[0], Bcl.shape[1], w.size)
