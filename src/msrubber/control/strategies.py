"""Control strategies of Wang et al. (2021), Sec. 4, on one interface.

A strategy tells the simulation kernel how to choose the field (semi-active) or the force (active)
at each step. Every strategy has a ``name`` (the CLI name) and ``kernel_spec()``, which returns the
kernel code, the parameter vector and the gain row over the extended state
``[z_s - z_t, z_t - z_g, dz_s/dt, dz_t/dt]``. Strategies take plain numbers and matrices, not a car.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ParameterError
from ..parameter_sets.wang2021 import FIELD_RANGE_T, HINF_K, HINF_MEASURE
from ..schema import check
from ..vehicle.quarter_car import MEASUREMENTS
from .laws import GROUNDHOOK_C, HYBRID_ALPHA, SKYHOOK_C, Law, LawConstants, LawNames, law, paper_law_names

__all__ = ["Strategy", "ConstantField", "SkyhookOnOff", "SemiActiveForce", "ActiveForce", "MEASUREMENT_ROWS",
           "gain_row", "PAPER_STRATEGIES", "paper_strategy", "ALL_STRATEGIES", "make_strategy"]

#: measured outputs by name -> row over the extended state (the quarter car's x of Eq. 26)
MEASUREMENT_ROWS = MEASUREMENTS


def gain_row(K, measure) -> np.ndarray:
    """``K C`` as a row over the extended state, for a single-input gain ``K`` (ny) on ``measure``."""
    K = np.asarray(K, dtype=float).ravel()
    if len(measure) != K.size:
        raise ParameterError(f"gain has {K.size} entries but {len(measure)} measured outputs are named")
    rows = []
    for m in measure:
        if m not in MEASUREMENT_ROWS:
            raise ParameterError(f"unknown measured output {m!r}; choose from {', '.join(MEASUREMENT_ROWS)}")
        rows.append(MEASUREMENT_ROWS[m])
    return K @ np.array(rows)


class Strategy:
    """Base class: ``name`` and ``kernel_spec(B_range)``."""

    name: str = ""
    uses_rubber: bool = True

    def kernel_spec(self, B_lower: float, B_upper: float):  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantField(Strategy):
    """Passive MS rubber at a fixed field: passive-on (B_upper) or passive-off (B_lower, 0 T in the paper)."""

    field_T: float
    name: str = "passive"

    def kernel_spec(self, B_lower, B_upper):
        return 0, np.array([self.field_T, 0, B_lower, B_upper, 0, 0, 0.0]), np.zeros(4)


@dataclass(frozen=True)
class SkyhookOnOff(Strategy):
    """Eq. (31): B = B_on if dz_s/dt (z_s - z_t) > 0, else B_lower."""

    B_on: float | None = None
    name: str = "skyhook"

    def kernel_spec(self, B_lower, B_upper):
        on = B_upper if self.B_on is None else self.B_on
        return 1, np.array([0.0, on, B_lower, B_upper, 0, 0, 0.0]), np.zeros(4)


@dataclass(frozen=True)
class SemiActiveForce(Strategy):
    """H-infinity semi-active (Fig. 9): u = K y, desired rubber force through the inverse model.

    Parameters
    ----------
    K : array_like
        Gain on the measured outputs [N per unit of y].
    measure : tuple of str
        Names of the measured outputs (see :data:`MEASUREMENT_ROWS`).
    force_mode : {"linear+u", "u"}
        What the rubber must supply: the linearised share ``k_lin (z_s - z_t)`` plus u (the design
        model's suspension force beyond the parallel spring; default), or u alone (docs S3).
    k_lin : float
        Linearised rubber stiffness of the design model [N/m] (Eq. 30: 10100 - 2100 = 8000 N/m).
    """

    K: tuple
    measure: tuple = ("tire-deflection", "body-velocity")
    force_mode: str = "linear+u"
    k_lin: float = 8000.0
    name: str = "hinf"

    def __post_init__(self):
        check("force_mode", self.force_mode, error=ParameterError)

    def kernel_spec(self, B_lower, B_upper):
        mode = 1.0 if self.force_mode == "linear+u" else 0.0
        return 2, np.array([0.0, 0.0, B_lower, B_upper, self.k_lin, mode, 0.0]), gain_row(self.K, self.measure)


@dataclass(frozen=True)
class ActiveForce(Strategy):
    """Ideal active suspension: force u = K y on the linear suspension (k_s = 10100 N/m in the paper)."""

    K: tuple
    measure: tuple = ("tire-deflection", "body-velocity")
    suspension_stiffness: float = 10100.0
    name: str = "active"
    uses_rubber: bool = field(default=False, init=False)

    def kernel_spec(self, B_lower, B_upper):
        return 3, np.array([0.0, 0.0, B_lower, B_upper, 0.0, 0.0, 0.0]), gain_row(self.K, self.measure)


#: the five strategies of the paper, by CLI name (the built-in laws of the table; a registered law is in
#: :data:`msrubber.control.laws.LAWS`)
PAPER_STRATEGIES = paper_law_names()
#: every strategy by CLI name: the paper's five, the ones engineers compare against, and any law registered
#: since (a live view of :data:`msrubber.control.laws.LAWS`)
ALL_STRATEGIES = LawNames()
ALL_STATES = ("suspension-deflection", "tire-deflection", "body-velocity", "wheel-velocity")


def paper_strategy(name: str, K=HINF_K, measure=HINF_MEASURE, B_upper: float = FIELD_RANGE_T[1],
                   force_mode: str = "linear+u", k_lin: float = 8000.0, active_stiffness: float = 10100.0,
                   B_lower: float = FIELD_RANGE_T[0], passive_field: float | None = None,
                   skyhook_field: float | None = None) -> Strategy:
    """One of the paper's five strategies by name (``K`` is used by ``hinf`` and ``active``).

    The default K is the published gain of Sec. 3.2 (alpha = 4, beta = 10). ``passive-on`` holds
    ``B_upper`` [T] (or ``passive_field``, a tuned passive mount), ``passive-off`` the device's lowest field
    ``B_lower`` [T] (0 T in the paper; docs S6); ``skyhook`` switches between ``B_lower`` and ``B_upper`` (or
    ``skyhook_field``).
    """
    if name not in PAPER_STRATEGIES:
        raise ParameterError(f"unknown strategy {name!r}; choose from {', '.join(PAPER_STRATEGIES)}")
    return make_strategy(name, K=K, measure=measure, B_upper=B_upper, force_mode=force_mode, k_lin=k_lin,
                         active_stiffness=active_stiffness, B_lower=B_lower, passive_field=passive_field,
                         skyhook_field=skyhook_field)


def make_strategy(name: str, K=HINF_K, measure=HINF_MEASURE, B_upper: float = FIELD_RANGE_T[1],
                  force_mode: str = "linear+u", k_lin: float = 8000.0, active_stiffness: float = 10100.0,
                  c_sky: float = SKYHOOK_C, c_ground: float = GROUNDHOOK_C, hybrid_alpha: float = HYBRID_ALPHA,
                  lqr_gain=None, B_lower: float = FIELD_RANGE_T[0], passive_field: float | None = None,
                  skyhook_field: float | None = None) -> Strategy:
    """Any strategy of the law table (:data:`msrubber.control.laws.LAWS`) by name, for the quarter car.

    The desired-force laws turn their force into a field through the inverse model, like the H-infinity
    one (with the same force law, ``force_mode``):

    * ``skyhook-continuous``: ``u = c_sky dz_s/dt`` (the body feels ``-c_sky dz_s/dt``);
    * ``groundhook``: ``u = -c_ground dz_t/dt`` (the wheel feels ``-c_ground dz_t/dt``);
    * ``hybrid``: ``hybrid_alpha`` times the skyhook force plus ``1 - hybrid_alpha`` times the groundhook one;
    * ``lqr``: ``u = -K_lqr x`` over the full state, ``lqr_gain`` from :func:`msrubber.control.lqr_gain`.

    ``hinf`` and ``active`` use ``K`` on ``measure`` (default: the published gain on tire deflection and
    body velocity).
    """
    spec = law(name)
    c = LawConstants(float(B_lower), float(B_upper), K, c_sky, c_ground, hybrid_alpha, passive_field, skyhook_field,
                     lqr_gain)
    if spec.code is Law.CONSTANT_FIELD:
        return ConstantField(spec.field_of(c), name=name)
    if spec.code is Law.SKYHOOK_ON_OFF:
        return SkyhookOnOff(spec.field_of(c), name=name)
    if spec.full_state:
        if lqr_gain is None:
            raise ParameterError(f"the {name} strategy needs lqr_gain (see msrubber.control.lqr_gain)")
        return SemiActiveForce(tuple(-np.ravel(lqr_gain)), ALL_STATES, force_mode, k_lin, name=name)
    if spec.hinf_gain:  # the law's gain of the H-infinity gain, on any measured outputs of the quarter car
        gain, meas = tuple(np.ravel(spec.gain(c))), tuple(measure)
    else:
        gain, meas = tuple(spec.corner_gain(c)), spec.measure
    if spec.code is Law.ACTIVE:
        return ActiveForce(gain, meas, active_stiffness, name=name)
    return SemiActiveForce(gain, meas, force_mode, k_lin, name=name)
