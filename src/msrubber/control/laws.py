"""The control laws: one table of names, kernel codes, measured outputs, constants and gains.

Every front end (the CLI's choices, :func:`msrubber.control.strategies.make_strategy`, the vehicle
simulation, Monte Carlo, tuning, studies) reads the laws from :data:`LAWS`; the engine
(:mod:`msrubber.simulation.engine`) knows only the four :class:`Law` codes. A new strategy is one
:class:`LawSpec` given to :func:`register_law` (docs/guide/architecture.md shows one).

A law is per corner: every device runs it on its own corner's measured outputs (the names of
:data:`SENSORS`), with a per-corner gain computed from the run's :class:`LawConstants`. Laws marked
``whole_vehicle`` (``active``, ``lqr``) act on the whole car and cannot be mixed with others.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np

from ..exceptions import InputError, ParameterError
from ..parameter_sets import wang2021

__all__ = ["Law", "LawSpec", "LawConstants", "Tunable", "LAWS", "register_law", "unregister_law", "law", "law_names",
           "corner_law", "paper_law_names", "uses_hinf_gain", "resolve_device_strategies", "SENSORS", "LawNames",
           "SKYHOOK_C", "GROUNDHOOK_C", "HYBRID_ALPHA"]

#: defaults of the classical semi-active laws [N s/m] (illustrative choices, in the range of the H-infinity
#: gain's body-velocity term, 2952 N s/m) and of the hybrid law's share [-]
SKYHOOK_C = 3000.0
GROUNDHOOK_C = 1500.0
HYBRID_ALPHA = 0.5


class Law(enum.IntEnum):
    """What the engine does for a device at each step (its ``codes[i]``)."""

    CONSTANT_FIELD = 0  #: a fixed field
    SKYHOOK_ON_OFF = 1  #: the on field when the body velocity and the deflection have one sign, else the lowest
    SEMI_ACTIVE_FORCE = 2  #: a desired force u = G y through the inverse model
    ACTIVE = 3  #: the ideal actuator F = G y (a linear system, solved exactly; every device or none)


#: the measured outputs of a corner, by name: over the corner's device (deflection and its body point) and
#: its wheel (``msrubber.simulation.vehicle.vehicle_sensors`` builds their rows)
SENSORS = ("suspension-deflection", "tire-deflection", "body-velocity", "wheel-velocity")


@dataclass(frozen=True)
class LawConstants:
    """The numbers that the laws read [SI units]: the field range and the tunable constants.

    ``gain`` is the H-infinity gain on (tire deflection, body velocity) of one corner [N/m, N s/m], or
    None for the published one (the caller substitutes it); ``lqr_gain`` the full state feedback.
    """

    B_lower: float
    B_upper: float
    gain: object = None
    c_sky: float = SKYHOOK_C
    c_ground: float = GROUNDHOOK_C
    hybrid_alpha: float = HYBRID_ALPHA
    passive_field: float | None = None
    skyhook_field: float | None = None
    lqr_gain: object = None


@dataclass(frozen=True)
class Tunable:
    """A free constant: ``name``, ``unit``, bounds ``[low, high]``, ``default``; searched on a log scale if
    ``log``, over integers if ``integer``."""

    name: str
    unit: str
    low: float
    high: float
    default: float
    description: str = ""
    log: bool = False
    integer: bool = False

    def to_dict(self) -> dict:
        return {"name": self.name, "unit": self.unit, "low": self.low, "high": self.high, "default": self.default,
                "log": self.log, "integer": self.integer, "description": self.description}

    # the optimisers work on u = value or log10(value)
    def lower(self) -> float:
        return math.log10(self.low) if self.log else self.low

    def upper(self) -> float:
        return math.log10(self.high) if self.log else self.high

    def to_value(self, u: float) -> float:
        v = 10.0 ** u if self.log else float(u)
        v = min(max(v, self.low), self.high)
        return float(round(v)) if self.integer else v

    def to_search(self, v: float) -> float:
        return math.log10(v) if self.log else float(v)


@dataclass(frozen=True)
class LawSpec:
    """One control law.

    Attributes
    ----------
    name : str
        The CLI name (``--strategy``).
    code : Law
        What the engine does.
    description : str
        One line for ``--help`` and the docs.
    measure : tuple of str
        Measured outputs of each corner (:data:`SENSORS`), for the desired-force and active laws.
    gain : callable, optional
        ``gain(constants) -> sequence`` of one gain per measured output [N per unit]: the desired force
        ``u = gain . y`` of each corner.
    field : callable, optional
        ``field(constants) -> float`` [T]: the constant field, or the on field of the on-off law.
    constants : tuple of str
        The :class:`LawConstants` fields that the law reads (tuning and studies offer them).
    whole_vehicle : bool
        The law acts on the whole car (every device or none).
    full_state : bool
        The gain is a state feedback over every displacement and velocity (``lqr_gain``), not a gain per
        corner on :attr:`measure`.
    paper : bool
        One of the five strategies of Wang et al. (2021), Sec. 4.
    hinf_gain : bool
        The law's gain is the H-infinity gain (``LawConstants.gain``): the front ends give it the published
        or a designed gain (``--gain``), and tuning's weights alpha and beta redesign it.
    tunables : callable, optional
        ``tunables(B_lower, B_upper) -> tuple of Tunable``: the constants that ``msrubber tune`` and
        ``explore`` search, with their bounds, for a field range [T] (none by default).
    """

    name: str
    code: Law
    description: str
    measure: tuple = ()
    gain: Callable | None = None
    field: Callable | None = None
    constants: tuple = ()
    whole_vehicle: bool = False
    full_state: bool = False
    paper: bool = False
    tunables: Callable | None = None
    hinf_gain: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or self.name != self.name.strip().lower() or " " in self.name:
            raise ParameterError(f"law name {self.name!r} must be a lower-case word (hyphens allowed)")
        object.__setattr__(self, "code", Law(self.code))
        unknown = [s for s in self.measure if s not in SENSORS]
        if unknown:
            raise ParameterError(f"law {self.name!r}: unknown measured output {unknown[0]!r}; choose from "
                                 f"{', '.join(SENSORS)}")
        if self.code in (Law.CONSTANT_FIELD, Law.SKYHOOK_ON_OFF) and self.field is None:
            raise ParameterError(f"law {self.name!r}: a {self.code.name.lower()} law needs field(constants)")
        if self.code is Law.SEMI_ACTIVE_FORCE and not self.full_state and (self.gain is None or not self.measure):
            raise ParameterError(f"law {self.name!r}: a desired-force law needs measure and gain(constants)")

    def corner_gain(self, constants: LawConstants) -> np.ndarray:
        """The gain of one corner on :attr:`measure` (checked: finite, one per output)."""
        g = np.asarray(self.gain(constants), dtype=float).ravel()
        if g.size != len(self.measure) or not np.all(np.isfinite(g)):
            raise ParameterError(f"law {self.name!r}: its gain {g.tolist()} must be {len(self.measure)} finite numbers")
        return g

    def tunables_for(self, field_range_T) -> tuple:
        """The law's :class:`Tunable` constants for a field range ``(B_lower, B_upper)`` [T]."""
        if self.tunables is None:
            return ()
        return tuple(self.tunables(float(field_range_T[0]), float(field_range_T[1])))

    def field_of(self, constants: LawConstants) -> float:
        B = float(self.field(constants))
        if not math.isfinite(B):
            raise ParameterError(f"law {self.name!r}: field {B!r} T is not finite")
        return B


#: every law, by name, in the order of the CLI's choices
LAWS: dict[str, LawSpec] = {}


def register_law(spec: LawSpec, replace: bool = False) -> LawSpec:
    """Add a law to :data:`LAWS` (every front end offers it from then on)."""
    if not isinstance(spec, LawSpec):
        raise ParameterError(f"register_law needs a LawSpec, got {type(spec).__name__}")
    if spec.name in LAWS and not replace:
        raise ParameterError(f"a law named {spec.name!r} exists; pass replace=True to replace it")
    LAWS[spec.name] = spec
    return spec


def uses_hinf_gain(names) -> bool:
    """Whether any of the laws ``names`` runs on the H-infinity gain (:attr:`LawSpec.hinf_gain`)."""
    return any(n in LAWS and LAWS[n].hinf_gain for n in ([names] if isinstance(names, str) else names))


def resolve_device_strategies(device_names: Sequence[str], strategy: str, per_device=None,
                              vehicle: str = "vehicle") -> tuple:
    """The strategy of every device of a vehicle, in device order: ``strategy`` unless ``per_device`` (a
    mapping of device name to strategy) names the device. A law that acts on the whole vehicle
    (:attr:`LawSpec.whole_vehicle`: active, lqr) must be every device's or none's.

    Raises
    ------
    InputError
        For a device name that ``vehicle`` does not have, an unknown strategy, or a whole-vehicle law mixed
        with others.
    """
    per = dict(per_device or {})
    unknown = [k for k in per if k not in device_names]
    if unknown:
        raise InputError(f"device_strategies names device {unknown[0]!r}; this {vehicle} car has "
                         f"{', '.join(device_names)}")
    out = tuple(per.get(name, strategy) for name in device_names)
    for name, st in zip(device_names, out):
        if st not in LAWS:
            raise InputError(f"unknown strategy {st!r} for device {name!r}; choose from {', '.join(LAWS)}")
    whole = [st for st in dict.fromkeys(out) if LAWS[st].whole_vehicle]
    if whole and len(set(out)) > 1:
        raise InputError(f"the {whole[0]} strategy acts on the whole vehicle: give it to every device or none "
                         f"(got {dict(zip(device_names, out))})")
    return out


def unregister_law(name: str) -> None:
    """Remove a law that :func:`register_law` added (the built-in ones cannot be removed)."""
    if name in _BUILTIN:
        raise ParameterError(f"{name!r} is a built-in law")
    LAWS.pop(name, None)


def law(name: str) -> LawSpec:
    """The law named ``name``, with a clear error for an unknown one."""
    try:
        return LAWS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown strategy {name!r}; choose from {', '.join(LAWS)}") from None


class LawNames(Sequence):
    """The names of :data:`LAWS` as a live sequence (for ``click.Choice``: a law registered after the CLI
    was imported is offered too). ``paper=True``: the paper's five only."""

    def __init__(self, paper: bool = False):
        self.paper = paper

    def _names(self) -> list:
        return [k for k, v in LAWS.items() if v.paper or not self.paper]

    def __getitem__(self, i):
        return self._names()[i]

    def __len__(self) -> int:
        return len(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __contains__(self, name) -> bool:
        return name in self._names()

    def __repr__(self) -> str:
        return repr(tuple(self._names()))


def corner_law(name: str, constants: LawConstants) -> tuple:
    """One corner's law as arrays: ``(code, field [T], gain)``, the gain over all of :data:`SENSORS` (0 for
    the outputs that the law does not measure; what the exported mount reads). ``field`` is the constant or
    on field (0 for a desired-force law). The ideal actuator and the full-state laws act on a whole car
    and have no corner form."""
    spec = law(name)
    if spec.whole_vehicle or spec.full_state:
        raise ParameterError(f"the {name} strategy acts on the whole vehicle; a single device cannot run it")
    gain = np.zeros(len(SENSORS))
    if spec.code in (Law.CONSTANT_FIELD, Law.SKYHOOK_ON_OFF):
        return spec.code, spec.field_of(constants), gain
    g = spec.corner_gain(constants)
    for s, v in zip(spec.measure, g):
        gain[SENSORS.index(s)] = v
    return spec.code, 0.0, gain


def law_names() -> tuple:
    """Every law's name, in table order."""
    return tuple(LAWS)


def paper_law_names() -> tuple:
    """The paper's five strategies, in the order of its tables."""
    return tuple(k for k, v in LAWS.items() if v.paper)


def _upper_or(value):
    return lambda c: c.B_upper if getattr(c, value) is None else float(getattr(c, value))


def _hinf_gain(c: LawConstants):
    if c.gain is None:
        raise ParameterError("the laws on the H-infinity gain need one (the caller gives the published one)")
    return c.gain


def _hybrid_gain(c: LawConstants):
    a = float(c.hybrid_alpha)
    if not 0 <= a <= 1:
        raise ParameterError(f"hybrid_alpha = {a!r} must lie in [0, 1]")
    return (a * c.c_sky, -(1 - a) * c.c_ground)


_C = "damping constant [N s/m] of the desired force"
_WEIGHTS = (Tunable("alpha", "-", 0.1, 100.0, wang2021.HINF_ALPHA, "weight of the suspension deflection in z",
                    log=True),
            Tunable("beta", "-", 0.1, 100.0, wang2021.HINF_BETA, "weight of the tire deflection in z", log=True))
_SKY = Tunable("c_sky", "N s/m", 0.0, 20000.0, SKYHOOK_C, "skyhook " + _C)
_GROUND = Tunable("c_ground", "N s/m", 0.0, 20000.0, GROUNDHOOK_C, "groundhook " + _C)


def _weights(lo, hi):
    return _WEIGHTS


_TD_BV = ("tire-deflection", "body-velocity")
for _spec in (
    LawSpec("passive-on", Law.CONSTANT_FIELD, "the field held at the top of its range (or passive_field)",
            field=_upper_or("passive_field"), constants=("passive_field",), paper=True,
            tunables=lambda lo, hi: (Tunable("field_T", "T", lo, hi, hi, "the constant field of the passive mount"),)),
    LawSpec("passive-off", Law.CONSTANT_FIELD, "the field held at the bottom of its range (0 T in the paper)",
            field=lambda c: float(c.B_lower), paper=True),
    LawSpec("skyhook", Law.SKYHOOK_ON_OFF, "on-off skyhook, Eq. (31): the on field when dz_s/dt (z_s - z_t) > 0",
            field=_upper_or("skyhook_field"), constants=("skyhook_field",), paper=True,
            tunables=lambda lo, hi: (Tunable("field_on_T", "T", lo, hi, hi, "the 'on' field of the on-off skyhook"),)),
    LawSpec("hinf", Law.SEMI_ACTIVE_FORCE, "H-infinity static output feedback through the inverse model (Fig. 9)",
            measure=_TD_BV, gain=_hinf_gain, paper=True, tunables=_weights, hinf_gain=True),
    LawSpec("active", Law.ACTIVE, "the ideal active suspension u = K y on the linearised rubber (Eq. 30)",
            measure=_TD_BV, gain=_hinf_gain, whole_vehicle=True, paper=True, tunables=_weights, hinf_gain=True),
    LawSpec("skyhook-continuous", Law.SEMI_ACTIVE_FORCE, "continuous skyhook u = c_sky dz_s/dt",
            measure=("body-velocity",), gain=lambda c: (c.c_sky,), constants=("c_sky",),
            tunables=lambda lo, hi: (_SKY,)),
    LawSpec("groundhook", Law.SEMI_ACTIVE_FORCE, "groundhook u = -c_ground dz_t/dt",
            measure=("wheel-velocity",), gain=lambda c: (-c.c_ground,), constants=("c_ground",),
            tunables=lambda lo, hi: (_GROUND,)),
    LawSpec("hybrid", Law.SEMI_ACTIVE_FORCE, "alpha times skyhook plus 1 - alpha times groundhook",
            measure=("body-velocity", "wheel-velocity"), gain=_hybrid_gain,
            constants=("c_sky", "c_ground", "hybrid_alpha"),
            tunables=lambda lo, hi: (_SKY, _GROUND, Tunable("hybrid_alpha", "-", 0.0, 1.0, HYBRID_ALPHA,
                                                            "share of the skyhook force"))),
    LawSpec("lqr", Law.SEMI_ACTIVE_FORCE, "LQR state feedback u = -K [q, q'] through the inverse model",
            whole_vehicle=True, full_state=True,
            tunables=lambda lo, hi: _WEIGHTS + (Tunable("rho", "-", 0.01, 100.0, 1.0, "weight of the control force",
                                                        log=True),)),
):
    LAWS[_spec.name] = _spec
_BUILTIN = frozenset(LAWS)
