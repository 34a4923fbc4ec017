"""Physical limits and limits on work, in one place.

Values beyond a *physical* limit are refused with :class:`~msrubber.exceptions.InputError`: they have no
meaning for an MS-rubber device on a road vehicle, whatever the model. A job whose size is beyond a
*work* limit is refused with :class:`~msrubber.exceptions.LimitError` before any work starts (the
message gives the limit). Within the physical limits but outside the range that a model was calibrated
on, the model is *extrapolated*, and an :class:`~msrubber.exceptions.ExtrapolationWarning` says so.

Each limit is generous on purpose: it exists to catch wrong units and typing errors (1e300 km/h, a
field of 5 T, a modulus in the wrong unit), not to second-guess an engineer.
"""

from __future__ import annotations

import math
import operator

import numpy as np

from .exceptions import InputError, LimitError

__all__ = ["MAX_STRAIN_AMPLITUDE", "MAX_FIELD_T", "MAX_FREQUENCY_HZ", "MAX_SPEED_KMH", "MAX_MODULUS_PA",
           "MAX_LOSS_FACTOR", "MIN_DT_S", "MAX_RECORD_STEPS", "MAX_REALIZATIONS", "MAX_JOB_STEPS",
           "MAX_SWEEP_POINTS", "MAX_GRID_POINTS", "MAX_SEED", "VEHICLE_LIMITS", "check_quantity", "check_record",
           "check_job", "check_seed", "check_vehicle_value"]

#: shear strain amplitude [-]: far beyond the break of any filled elastomer (a few hundred per cent)
MAX_STRAIN_AMPLITUDE = 10.0
#: flux density [T]: iron, the usual MS-rubber filler, saturates at about 2.15 T; 3 T is beyond what any
#: electromagnet-driven MS-rubber device reaches (the paper's device: 0.83 T)
MAX_FIELD_T = 3.0
#: excitation frequency [Hz]: far beyond rheometers (<= 1 kHz) and vehicle dynamics (<= 100 Hz)
MAX_FREQUENCY_HZ = 1.0e5
#: vehicle speed [km/h]: beyond the land speed record of a wheel-driven car (about 750 km/h)
MAX_SPEED_KMH = 1000.0
#: dynamic shear modulus in data [Pa]: the shear modulus of steel is 8e10 Pa; rubbers are 1e5-1e8
MAX_MODULUS_PA = 1.0e10
#: loss factor in data [-]: the most dissipative elastomers reach about 2
MAX_LOSS_FACTOR = 100.0
#: smallest time step [s]
MIN_DT_S = 1.0e-7
#: samples in one time record (5.5 h at 1 kHz; about 1.3 GB of time series)
MAX_RECORD_STEPS = 20_000_000
#: road realisations of one Monte Carlo job
MAX_REALIZATIONS = 1_000_000
#: time steps simulated by one job in all (about 3 days on two cores at 1 us per step)
MAX_JOB_STEPS = 500_000_000_000
#: grid points of one sweep
MAX_SWEEP_POINTS = 100_000
#: conditions of one dynamic-modulus table
MAX_GRID_POINTS = 2_000_000
#: largest seed (numpy's SeedSequence takes any non-negative integer; 2**64 - 1 keeps files portable)
MAX_SEED = 2**64 - 1

#: vehicle and device values (vehicle files, study files, the API's builders): kind -> (unit, lowest,
#: highest). Generous on purpose, to catch wrong units (g for kg, mm for m, N/mm for N/m) and typing errors,
#: not to second-guess a design. ``lowest`` is the bound of a value that must be positive; stiffness and
#: damping in parallel may be 0.
VEHICLE_LIMITS = {
    # the heaviest haul truck, loaded, is about 8e5 kg; a scale model's wheel is a few grams
    "mass": ("kg", 1e-3, 1e6),
    # a 1e6 kg body with a radius of gyration of 10 m
    "inertia": ("kg m^2", 1e-6, 1e8),
    # axle distances and tracks: road trains stay within 50 m
    "length": ("m", 1e-3, 50.0),
    # tires and springs: 1e9 N/m is a steel rail contact; vehicle tires are 1e5-1e7 N/m
    "stiffness": ("N/m", 1e-3, 1e9),
    # suspension dampers are 1e2-1e5 N s/m
    "damping": ("N s/m", 0.0, 1e7),
    # MS-rubber layers: 10 um films to 1 m blocks
    "thickness": ("m", 1e-5, 1.0),
    # sheared area of one layer
    "area": ("m^2", 1e-8, 10.0),
    # layers (and stacks) of one device
    "layers": ("-", 1, 1000),
}


def _finite_float(name: str, value, unit: str, error) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} = {value!r} is not a number [{unit}]") from None
    if not math.isfinite(v):
        raise error(f"{name} = {value!r} is not finite [{unit}]")
    return v


def check_vehicle_value(name: str, value, kind: str, *, allow_zero: bool = False, error=InputError,
                        key: str | None = None) -> float | int:
    """A vehicle or device value of ``kind`` (a key of :data:`VEHICLE_LIMITS`) as a number within its
    limits; ``allow_zero`` admits 0 below the lowest positive value (a parallel spring or damper that is
    absent). ``layers`` must be an integer. A JSON boolean or string is not a number. The error carries
    ``key`` (default ``name``), the value's key path in its file, so that a file's reader can add the line.

    Raises
    ------
    InputError
        (or ``error``) naming the value, its unit and the limit that it breaks.
    """
    unit, low, high = VEHICLE_LIMITS[kind]

    def error(message, _error=error):
        exc = _error(message)
        exc.key = name if key is None else key
        return exc

    if isinstance(value, bool) or isinstance(value, (str, bytes)) or value is None:
        raise error(f"{name} = {value!r} is not a number [{unit}]")
    if kind == "layers":
        if not isinstance(value, (int, np.integer)):
            raise error(f"{name} = {value!r} must be a positive integer")
        v = int(value)
    else:
        v = _finite_float(name, value, unit, error)
    if allow_zero and v == 0:
        return v
    u = "" if unit == "-" else f" {unit}"
    shown = str(v) if kind == "layers" else f"{v:g}"
    if v < low:
        raise error(f"{name} = {shown}{u} is below the limit of {low:g}{u}{' (or 0)' if allow_zero else ''} "
                    f"(msrubber.limits.VEHICLE_LIMITS[{kind!r}])")
    if v > high:
        raise error(f"{name} = {shown}{u} is above the limit of {high:g}{u} (msrubber.limits.VEHICLE_LIMITS[{kind!r}])")
    return v


def check_quantity(name: str, value, unit: str, *, low: float | None = None, high: float | None = None,
                   low_open: bool = False, high_open: bool = False) -> float:
    """``value`` as a finite float within ``[low, high]`` (open where asked).

    Raises
    ------
    InputError
        Naming the quantity, the value, the unit and the bound that it breaks.
    """
    v = _finite_float(name, value, unit, InputError)
    if low is not None and (v < low or (low_open and v == low)):
        raise InputError(f"{name} = {v!r} {unit} must be {'>' if low_open else '>='} {low:g} {unit}")
    if high is not None and (v > high or (high_open and v == high)):
        raise InputError(f"{name} = {v!r} {unit} must be {'<' if high_open else '<='} {high:g} {unit}")
    return v


def check_seed(seed) -> int:
    """A seed as an integer in ``[0, MAX_SEED]``.

    Raises
    ------
    InputError
        For a seed that is not an integer, or is negative or too large.
    """

    try:
        if isinstance(seed, bool):
            raise TypeError
        s = operator.index(seed)
    except TypeError:
        raise InputError(f"seed = {seed!r} must be an integer in [0, {MAX_SEED}]") from None
    if not 0 <= s <= MAX_SEED:
        raise InputError(f"seed = {s} must be an integer in [0, {MAX_SEED}]")
    return s


def check_record(duration: float, dt: float) -> int:
    """Number of steps of a record of ``duration`` [s] at step ``dt`` [s], within :data:`MAX_RECORD_STEPS`.

    Raises
    ------
    InputError
        For a non-finite or non-positive duration or step, or a step below :data:`MIN_DT_S`.
    LimitError
        For a record longer than :data:`MAX_RECORD_STEPS` steps.
    """
    check_quantity("duration", duration, "s", low=0.0, low_open=True)
    check_quantity("dt", dt, "s", low=MIN_DT_S)
    n = duration / dt
    if n > MAX_RECORD_STEPS:
        raise LimitError(f"a record of {duration:g} s at dt = {dt:g} s has {n:.4g} steps, more than the limit of "
                         f"{MAX_RECORD_STEPS} (msrubber.limits.MAX_RECORD_STEPS); shorten it or split it")
    return int(round(n))


def check_job(runs: int, steps_per_run: int, realizations: int | None = None) -> None:
    """Refuse a job of ``runs`` simulations of ``steps_per_run`` steps beyond :data:`MAX_JOB_STEPS`."""
    if realizations is not None and realizations > MAX_REALIZATIONS:
        raise LimitError(f"{realizations} realisations is more than the limit of {MAX_REALIZATIONS} "
                         "(msrubber.limits.MAX_REALIZATIONS)")
    total = float(runs) * float(steps_per_run)
    if total > MAX_JOB_STEPS:
        raise LimitError(f"the job would simulate {total:.3g} time steps ({runs} runs of {steps_per_run} steps), more "
                         f"than the limit of {MAX_JOB_STEPS:.3g} (msrubber.limits.MAX_JOB_STEPS); use fewer "
                         "realisations, grid points or a shorter road")
