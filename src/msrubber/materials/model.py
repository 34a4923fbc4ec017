"""The 1-D MS-rubber model: ``tau = mu_e(B) gamma + tau_ve + tau_f(B)`` (Wang et al. 2021, Sec. 2.2).

:class:`MSRubber` is a thin, readable layer over the compiled kernels in :mod:`msrubber.materials.kernels`, which are
the single definition of the equations.

References
----------
Wang B. et al. (2021) Magneto-Sensitive Rubber in a Vehicle Application Context - Exploring the
Potential. Front. Mater. 8:659780. doi:10.3389/fmats.2021.659780
Berg M. (1998) A non-linear rubber spring model for rail vehicle dynamics analysis. Vehicle System
Dynamics 30:197-212. doi:10.1080/00423119808969447
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..exceptions import ExtrapolationWarning, InputError, LimitError, ParameterError
from ..limits import MAX_FIELD_T, MAX_FREQUENCY_HZ, MAX_GRID_POINTS, MAX_RECORD_STEPS, MAX_STRAIN_AMPLITUDE
from . import kernels
from .fractional import FractionalHistory, fractional_modulus
from .friction import friction_describing_function
from .parameters import CALIBRATION_KEYS, MSRubberParameters

__all__ = ["MSRubber", "MaterialState", "DynamicModulus", "field_dependent_parameters", "warn_if_extrapolated"]

Viscoelastic = Literal["maxwell", "fractional"]


def _finite(name: str, value, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number [{unit}]") from None
    if not math.isfinite(v):
        raise InputError(f"{name} = {value!r} is not finite [{unit}]")
    return v


def _check_field(value) -> float:
    v = _finite("field", value, "T")
    if v < 0.0:
        raise InputError(f"field = {v!r} T is negative; the flux density magnitude must be >= 0 [T]")
    return v


def _check_dt(dt) -> float:
    v = _finite("dt", dt, "s")
    if v <= 0.0:
        raise InputError(f"dt = {v!r} s must be > 0 [s]")
    return v


@dataclass(frozen=True)
class MaterialState:
    """Committed state of one MS-rubber element (immutable).

    Attributes
    ----------
    vector : numpy.ndarray
        Read-only kernel state (layout in :mod:`msrubber.materials.kernels`).
    history : FractionalHistory or None
        Strain history of the Grünwald-Letnikov element (fractional model only).
    """

    vector: np.ndarray
    history: FractionalHistory | None = None

    @property
    def strain(self) -> float:
        """Strain at the last committed step [-]."""
        return float(self.vector[0])

    @property
    def direction(self) -> float:
        """Direction of the last strain increment (-1, 0, +1) [-]."""
        return float(self.vector[1])

    @property
    def reversal_strain(self) -> float:
        """Strain at the last reversal point gamma_s [-]."""
        return float(self.vector[2])

    @property
    def reversal_stress(self) -> float:
        """Friction stress at the last reversal point tau_fs [Pa]."""
        return float(self.vector[3])

    @property
    def friction_stress(self) -> float:
        """Friction stress at the last committed step [Pa]."""
        return float(self.vector[4])

    @property
    def maxwell_stresses(self) -> np.ndarray:
        """Stresses of the Maxwell elements [Pa]."""
        return self.vector[kernels.N_FRICTION_STATE :]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def field_dependent_parameters(params: MSRubberParameters, field):
    """``(mu_e [Pa], tau_fmax [Pa], gamma_half [-])`` at flux density ``field`` [T], Eqs. (8)-(10).

    Vectorised over ``field``.
    """
    B = np.asarray(field, dtype=float)
    t2 = np.tanh(B / params.B_s) ** 2
    return (
        (1.0 + params.delta3 * t2) * params.mu_e0,
        (1.0 + params.delta1 * t2) * params.tau_fmax0,
        (1.0 + params.delta2 * t2) * params.gamma_half0,
    )


@dataclass(frozen=True)
class DynamicModulus:
    """Complex shear modulus G* [Pa] on a grid, with magnitude and loss factor.

    Attributes
    ----------
    strain_amplitude, field, frequency : numpy.ndarray
        Conditions [-], [T], [Hz] (broadcast to a common shape).
    complex_modulus : numpy.ndarray
        G* = G' + j G'' [Pa].
    method : str
        ``"frequency"`` (Eq. 3) or ``"time"`` (simulation to steady state).
    """

    strain_amplitude: np.ndarray
    field: np.ndarray
    frequency: np.ndarray
    complex_modulus: np.ndarray
    method: str

    @property
    def magnitude(self) -> np.ndarray:
        """``|G*|`` [Pa]."""
        return np.abs(self.complex_modulus)

    @property
    def loss_factor(self) -> np.ndarray:
        """G''/G' [-]."""
        return self.complex_modulus.imag / self.complex_modulus.real

    def to_rows(self) -> list[dict[str, float]]:
        """One dict per grid point with the CSV column names of ``docs/data-format.md``."""
        rows = []
        for g, B, f, m, eta in zip(
            self.strain_amplitude.ravel(), self.field.ravel(), self.frequency.ravel(),
            self.magnitude.ravel(), self.loss_factor.ravel(),
        ):
            rows.append({"strain_amplitude": float(g), "field_T": float(B), "frequency_Hz": float(f),
                         "modulus_Pa": float(m), "loss_factor": float(eta)})
        return rows


class MSRubber:
    """The MS-rubber constitutive model with explicit state.

    Parameters
    ----------
    parameters : MSRubberParameters
        Material parameters [SI].
    viscoelastic : {"maxwell", "fractional"}
        Which viscoelastic branch to use. ``"maxwell"`` needs ``G``/``eta`` (N >= 1 elements),
        ``"fractional"`` needs ``a``/``b``.
    maxwell_update : {"exact", "paper"}
        ``"exact"``: exact update for strain linear over a step (default); ``"paper"``: Eq. (6) as
        printed (midpoint gain ``G exp(-dt/2eta)``). See docs/interpretations.md.
    memory : int, optional
        Short-memory length of the Grünwald-Letnikov sum (fractional only); ``None`` = full history.

    Examples
    --------
    >>> from msrubber.parameter_sets import get_parameter_set
    >>> model = MSRubber(get_parameter_set("wang2021-round3"))
    >>> state = model.initial_state()
    >>> stress, state = model.step(state, 0.01, 0.5, 1e-3)
    >>> stress > 0
    True
    """

    def __init__(
        self,
        parameters: MSRubberParameters,
        viscoelastic: Viscoelastic = "maxwell",
        maxwell_update: Literal["exact", "paper"] = "exact",
        memory: int | None = None,
    ) -> None:
        if not isinstance(parameters, MSRubberParameters):
            raise ParameterError(f"parameters must be MSRubberParameters, got {type(parameters).__name__}")
        if viscoelastic not in ("maxwell", "fractional"):
            raise ParameterError(f"viscoelastic = {viscoelastic!r}; choose 'maxwell' or 'fractional'")
        if maxwell_update not in ("exact", "paper"):
            raise ParameterError(f"maxwell_update = {maxwell_update!r}; choose 'exact' or 'paper'")
        if viscoelastic == "maxwell" and not parameters.has_maxwell:
            raise ParameterError("the Maxwell model needs parameters G1..GN and eta1..etaN (missing key G1)")
        if viscoelastic == "fractional" and not parameters.has_fractional:
            raise ParameterError("the fractional model needs parameters 'a' and 'b' (missing key a)")
        if memory is not None and int(memory) < 1:
            raise ParameterError(f"memory = {memory!r} must be a positive number of steps")
        self.parameters = parameters
        self.viscoelastic = viscoelastic
        self.maxwell_update = maxwell_update
        self.memory = None if memory is None else int(memory)
        self._p = parameters.scalar_vector()
        self._G = np.array(parameters.G, dtype=float)
        self._eta = np.array(parameters.eta, dtype=float)
        self._exact = maxwell_update == "exact"
        self._w = np.ones(1)

    # ------------------------------------------------------------------ kernel access
    @property
    def kernel_arguments(self):
        """``(p, G, eta, exact)`` for the compiled kernels (Maxwell model)."""
        return self._p, self._G, self._eta, self._exact

    @property
    def state_size(self) -> int:
        return kernels.N_FRICTION_STATE + (self._G.shape[0] if self.viscoelastic == "maxwell" else 0)

    def initial_state(self, strain: float = 0.0) -> MaterialState:
        """Virgin state at rest at ``strain`` [-] (no stress in any branch)."""
        v = np.zeros(self.state_size)
        v[0] = _finite("strain", strain, "-")
        hist = FractionalHistory(v[0]) if self.viscoelastic == "fractional" else None
        return MaterialState(_frozen(v), hist)

    # ------------------------------------------------------------------ stepping
    def _gl_weights(self, n: int) -> np.ndarray:
        if self._w.shape[0] < n:
            self._w = kernels.gl_weights(self.parameters.a, max(n, 2 * self._w.shape[0]))
        return self._w

    def stress_and_tangent(self, state: MaterialState, strain: float, field: float, dt: float):
        """Trial evaluation: ``(stress [Pa], d stress/d strain [Pa], new_state)``; ``state`` unchanged."""
        gamma = _finite("strain", strain, "-")
        B = _check_field(field)
        h = _check_dt(dt)
        out = np.empty_like(state.vector)
        if self.viscoelastic == "maxwell":
            stress, tangent = kernels.step_into(state.vector, gamma, B, h, self._p, self._G, self._eta, self._exact, out)
            return float(stress), float(tangent), MaterialState(_frozen(out))
        hist = state.history
        if hist is None:
            raise InputError("a fractional-model state needs its strain history (use initial_state())")
        if hist.dt is not None and abs(h - hist.dt) > 1e-12 * hist.dt:
            raise InputError(f"the fractional element needs a constant time step: history uses dt = {hist.dt!r} s, got {h!r} s")
        s_fe, t_fe = kernels.friction_elastic_step_into(state.vector, gamma, B, self._p, out)
        n = len(hist)
        w = self._gl_weights(n + 1)
        scale = self.parameters.b * h ** (-self.parameters.a)
        ve = scale * (gamma + hist.history_sum(w, 0 if self.memory is None else self.memory))
        return float(s_fe + ve), float(t_fe + scale), MaterialState(_frozen(out), hist.append(gamma, h))

    def step(self, state: MaterialState, strain: float, field: float, dt: float) -> tuple[float, MaterialState]:
        """One time step: ``(stress [Pa], new_state)``.

        Parameters
        ----------
        state : MaterialState
            Committed state; never modified, so a trial step is free of side effects.
        strain : float
            Shear strain at the end of the step [-].
        field : float
            Magnetic flux density during the step [T], >= 0.
        dt : float
            Time step [s], > 0.

        Raises
        ------
        InputError
            On a non-finite strain, a negative or non-finite field, or dt <= 0.
        """
        stress, _, new = self.stress_and_tangent(state, strain, field, dt)
        return stress, new

    def step_batch(self, states: np.ndarray, strains, fields, dt: float):
        """:meth:`step` for many independent Maxwell-model states (rows of a float64 array).

        Returns ``(stress [Pa], tangent [Pa], new_states)``; ``states`` is not modified.
        """
        if self.viscoelastic != "maxwell":
            raise InputError("step_batch supports the Maxwell model (the fractional state is a history)")
        S = np.ascontiguousarray(states, dtype=float)
        if S.ndim != 2 or S.shape[1] != self.state_size:
            raise InputError(f"states must have shape (n, {self.state_size}), got {S.shape}")
        n = S.shape[0]
        g = _broadcast_checked("strain", strains, n, "-")
        B = _broadcast_checked("field", fields, n, "T")
        if np.any(B < 0):
            raise InputError(f"field = {float(B[np.argmax(B < 0)])!r} T is negative [T]")
        h = _check_dt(dt)
        out = np.empty_like(S)
        stress = np.empty(n)
        tangent = np.empty(n)
        kernels.step_batch(S, g, B, h, self._p, self._G, self._eta, self._exact, out, stress, tangent)
        return stress, tangent, out

    def simulate(self, strain, field, dt: float, state: MaterialState | None = None):
        """Stress along a strain path.

        Parameters
        ----------
        strain : array_like
            Strain at ``t = dt, 2 dt, ...`` [-]; the path starts from ``state`` (rest by default).
        field : float or array_like
            Flux density at each step [T].
        dt : float
            Time step [s].

        Returns
        -------
        (stress [Pa] ndarray, final MaterialState)
        """
        g = np.ascontiguousarray(strain, dtype=float).ravel()
        n = g.shape[0]
        B = _broadcast_checked("field", field, n, "T")
        if not np.all(np.isfinite(g)):
            raise InputError(f"strain has a non-finite value at index {int(np.argmax(~np.isfinite(g)))}")
        if np.any(B < 0):
            raise InputError(f"field = {float(B[np.argmax(B < 0)])!r} T is negative [T]")
        h = _check_dt(dt)
        st = self.initial_state() if state is None else state
        if self.viscoelastic == "maxwell":
            stress, final = kernels.simulate_path(g, B, h, self._p, self._G, self._eta, self._exact, np.array(st.vector))
            return stress, MaterialState(_frozen(final))
        if st.history is not None and len(st.history) > 1:
            # continuing a history: step by step (same kernel, same equations)
            out = np.empty(n)
            for k in range(n):
                out[k], st = self.step(st, g[k], B[k], h)
            return out, st
        mem = 0 if self.memory is None else self.memory
        stress, final = kernels.simulate_fractional_path(
            g, B, h, self._p, self.parameters.a, self.parameters.b, mem, np.array(st.vector)
        )
        hist = FractionalHistory(st.strain)
        # rebuild the history object so that the final state can be stepped further
        for v in g:
            hist = hist.append(float(v), h)
        return stress, MaterialState(_frozen(final), hist)

    # ------------------------------------------------------------------ dynamic modulus
    def viscoelastic_modulus(self, frequency) -> np.ndarray:
        """Complex modulus of the viscoelastic branch [Pa] at ``frequency`` [Hz]."""
        w = 2 * np.pi * np.asarray(frequency, dtype=float)
        if self.viscoelastic == "fractional":
            return fractional_modulus(w, self.parameters.a, self.parameters.b)
        jwt = 1j * w[..., None] * self._eta
        return np.sum(self._G * jwt / (1.0 + jwt), axis=-1)

    def dynamic_modulus(self, strain_amplitude, field, frequency, method: Literal["frequency", "time"] = "frequency",
                        steps_per_cycle: int | None = None, cycles: int | None = None) -> DynamicModulus:
        """Complex shear modulus G* under ``gamma = gamma0 sin(2 pi f t)`` at constant field.

        Parameters
        ----------
        strain_amplitude : float or array_like
            gamma0 [-], > 0.
        field : float or array_like
            B [T], >= 0.
        frequency : float or array_like
            f [Hz], > 0. The three arguments broadcast.
        method : {"frequency", "time"}
            ``"frequency"``: Eq. (3), ``mu_e + viscoelastic(w) + friction describing function``.
            ``"time"``: simulation with the compiled kernel until the transient has died out, then
            the first harmonic of the stress over the last cycle divided by gamma0.
        steps_per_cycle : int, optional
            Time steps per period for ``"time"`` (a multiple of 4, so that reversals fall on steps);
            400 for Maxwell, 800 for the fractional element (Grünwald-Letnikov is first order: its
            phase error is about a*pi/steps_per_cycle, 0.25 % of the loss factor at 800).
        cycles : int, optional
            Number of simulated periods for ``"time"``; by default enough for 14 relaxation times of
            the slowest Maxwell element (e^-14 ~ 1e-6), and at least 6; 12 for the fractional element
            (its transient decays as a power of time; 1e-4 of ``|G*|`` after 12 periods).

        Raises
        ------
        InputError
            On a non-positive strain amplitude or frequency, a negative field, or a non-finite value.
        """
        g0, B, f = _check_grid(strain_amplitude, field, frequency)
        warn_if_extrapolated(self.parameters, strain_amplitude=g0, field_T=B, frequency_Hz=f)
        if method == "frequency":
            # the friction term depends on (amplitude, field) only: evaluate it once per distinct pair
            keys, inv = np.unique((g0 + 1j * B).ravel(), return_inverse=True)
            mu_e, tau_fmax, gamma_half = field_dependent_parameters(self.parameters, keys.imag)
            fric = (mu_e + friction_describing_function(keys.real, tau_fmax, gamma_half))[inv.ravel()].reshape(g0.shape)
            G = fric + self.viscoelastic_modulus(f)
        elif method == "time":
            if steps_per_cycle is None:
                steps_per_cycle = 400 if self.viscoelastic == "maxwell" else 800
            if steps_per_cycle < 8 or steps_per_cycle % 4:
                raise InputError(f"steps_per_cycle = {steps_per_cycle!r} must be a multiple of 4, >= 8")
            G = np.empty(g0.shape, dtype=complex)
            for idx in np.ndindex(g0.shape):
                G[idx] = self._modulus_by_simulation(g0[idx], B[idx], f[idx], steps_per_cycle, cycles)
        else:
            raise InputError(f"method = {method!r}; choose 'frequency' or 'time'")
        return DynamicModulus(g0, B, f, G, method)

    def _modulus_by_simulation(self, g0: float, B: float, f: float, N: int, cycles: int | None) -> complex:
        if cycles is None:
            if self.viscoelastic == "maxwell":
                cycles = max(6, int(math.ceil(14.0 * float(np.max(self._eta)) * f)) + 1)
            else:
                cycles = 12
        if cycles * N > MAX_RECORD_STEPS:
            raise LimitError(f"the time-domain modulus at {f:g} Hz needs {cycles} cycles of {N} steps, more than the "
                             f"limit of {MAX_RECORD_STEPS} steps (msrubber.limits.MAX_RECORD_STEPS); use "
                             "method='frequency'")
        h = 1.0 / (f * N)
        k = np.arange(1, cycles * N + 1)
        theta = 2 * np.pi * k / N
        stress, _ = self.simulate(g0 * np.sin(theta), B, h)
        last = stress[-N:]
        th = theta[-N:]
        a1 = 2.0 / N * np.sum(last * np.sin(th))
        b1 = 2.0 / N * np.sum(last * np.cos(th))
        return complex(a1, b1) / g0


def _broadcast_checked(name: str, value, n: int, unit: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = np.ascontiguousarray(arr).ravel()
    if arr.shape[0] != n:
        raise InputError(f"{name} has {arr.shape[0]} values, expected {n}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} has a non-finite value at index {int(np.argmax(~np.isfinite(arr)))} [{unit}]")
    return arr


def _check_grid(strain_amplitude, field, frequency):
    arrays = []
    for name, value, unit in (("strain amplitude", strain_amplitude, "-"), ("field", field, "T"), ("frequency", frequency, "Hz")):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name} = {value!r} is not a number [{unit}]") from None
        if not np.all(np.isfinite(arr)):
            bad = arr.ravel()[np.argmax(~np.isfinite(arr.ravel()))]
            raise InputError(f"{name} = {float(bad)!r} is not finite [{unit}]")
        arrays.append(arr)
    g0, B, f = arrays
    if np.any(g0 <= 0):
        raise InputError(f"strain amplitude = {float(g0.ravel()[np.argmax(g0.ravel() <= 0)])!r} must be > 0 [-]")
    if np.any(B < 0):
        raise InputError(f"field = {float(B.ravel()[np.argmax(B.ravel() < 0)])!r} T must be >= 0 [T]")
    if np.any(f <= 0):
        raise InputError(f"frequency = {float(f.ravel()[np.argmax(f.ravel() <= 0)])!r} Hz must be > 0 [Hz]")
    for name, arr, high, unit in (("strain amplitude", g0, MAX_STRAIN_AMPLITUDE, "-"), ("field", B, MAX_FIELD_T, "T"),
                                  ("frequency", f, MAX_FREQUENCY_HZ, "Hz")):
        if np.any(arr > high):
            raise InputError(f"{name} = {float(arr.ravel()[np.argmax(arr.ravel() > high)])!r} {unit} is beyond the "
                             f"physical limit of {high:g} {unit} (msrubber.limits)")
    try:
        out = tuple(np.array(a) for a in np.broadcast_arrays(g0, B, f))
    except ValueError:
        raise InputError(f"strain amplitude, field and frequency do not broadcast (shapes {g0.shape}, {B.shape}, "
                         f"{f.shape})") from None
    if out[0].size > MAX_GRID_POINTS:
        raise LimitError(f"{out[0].size} conditions is more than the limit of {MAX_GRID_POINTS} "
                         "(msrubber.limits.MAX_GRID_POINTS)")
    return out


def warn_if_extrapolated(params: MSRubberParameters, **conditions) -> None:
    """Warn (:class:`ExtrapolationWarning`) when a condition lies outside the parameters' calibration range.

    ``conditions`` maps a calibration key (``strain_amplitude``, ``field_T``, ``frequency_Hz``) to values.
    """
    cal = params.calibration or {}
    for key, values in conditions.items():
        if key not in cal:
            continue
        lo, hi = cal[key]
        v = np.asarray(values, dtype=float)
        if v.size == 0:
            continue
        vmin, vmax = float(np.min(v)), float(np.max(v))
        # 1e-9 relative slack: a value printed with fewer digits than it was stored with is not outside
        if vmin < lo * (1 - 1e-9) - 1e-300 or vmax > hi * (1 + 1e-9) + 1e-12:
            unit = "" if CALIBRATION_KEYS[key] == "-" else f" {CALIBRATION_KEYS[key]}"
            span = f"{vmin:g}{unit}" if vmin == vmax else f"{vmin:g} to {vmax:g}{unit}"
            warnings.warn(f"{key} = {span} is outside the calibration range [{lo:g}, {hi:g}]{unit} of these "
                          "parameters: the model is extrapolated", ExtrapolationWarning, stacklevel=3)
