"""Compiled (numba) kernels of the MS-rubber model: the one definition of the model's equations.

Every time-domain feature of msrubber (dynamic modulus by simulation, inverse model, vehicle
simulation) calls these functions; no other module writes the equations again.

Flat layouts
------------
``p`` (scalar parameters, float64[7])::

    [mu_e0, tau_fmax0, gamma_half0, B_s, delta1, delta2, delta3]

``state`` (float64[5 + N], N Maxwell elements)::

    [0] gamma_prev   strain at the last committed step [-]
    [1] direction    sign of the last non-zero strain increment (-1, 0, +1) [-]
    [2] gamma_s      strain at the last reversal point [-]
    [3] tau_fs       friction stress at the last reversal point [Pa]
    [4] tau_f_prev   friction stress at the last committed step [Pa]
    [5:5+N]          stresses of the Maxwell elements [Pa]

A kernel never writes to its input ``state``; it writes the new state into ``out``.
"""

from __future__ import annotations

import math

import numpy as np
from .._numba import njit

__all__ = [
    "N_FRICTION_STATE",
    "field_dependent",
    "friction_stress",
    "maxwell_coefficients",
    "step_into",
    "step_batch",
    "simulate_path",
    "simulate_states",
    "friction_elastic_step_into",
    "friction_elastic_stress",
    "step_params_into",
    "friction_elastic_params_into",
    "gl_weights",
    "gl_history_sum",
]

#: number of leading state entries used by the friction element and the strain memory
N_FRICTION_STATE = 5


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def field_dependent(p, B):
    """Field-dependent (mu_e [Pa], tau_fmax [Pa], gamma_half [-]) by Eqs. (8)-(10)."""
    t = math.tanh(B / p[3])
    t2 = t * t
    mu_e = (1.0 + p[6] * t2) * p[0]
    tau_fmax = (1.0 + p[4] * t2) * p[1]
    gamma_half = (1.0 + p[5] * t2) * p[2]
    return mu_e, tau_fmax, gamma_half


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def friction_stress(gamma, s, gamma_s, tau_fs, tau_fmax, gamma_half):
    """Berg's smooth friction stress, Eq. (2), and its tangent d tau_f / d gamma.

    ``s`` is the direction of straining (+1, -1, or 0 before any motion). The caller guarantees
    ``|tau_fs| <= tau_fmax`` (see :func:`friction_update`) and ``s*(gamma-gamma_s) >= 0``; under these
    conditions the denominator is positive and the result lies between ``tau_fs`` and ``s*tau_fmax``.
    """
    x = gamma - gamma_s
    se = s if s != 0.0 else 1.0
    num = tau_fmax - se * tau_fs
    c = gamma_half * (1.0 - se * tau_fs / tau_fmax)
    den = c + se * x
    if c <= 0.0:
        # s*tau_fs == tau_fmax: the element already sits at its limit in the direction of motion
        return tau_fs, 0.0
    # num / c == tau_fmax / gamma_half identically: every branch starts with the virgin slope
    slope0 = tau_fmax / gamma_half
    if s == 0.0 or x == 0.0:
        return tau_fs, slope0
    r = c / den  # in (0, 1] since s*x >= 0
    return tau_fs + x * num / den, slope0 * r * r


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def friction_update(state, gamma, tau_fmax, gamma_half):
    """Reversal-point bookkeeping plus Eq. (2).

    Returns ``(tau_f, dtau_f/dgamma, direction, gamma_s, tau_fs)`` for the step to ``gamma``.

    Notes
    -----
    * The direction is the sign of ``gamma - gamma_prev``; a zero increment keeps the old direction.
    * Field-drop rule (docs/interpretations.md M4): if the stored ``|tau_fs| > tau_fmax(B)`` the element
      slips, and the reversal stress is reduced to ``sign(tau_fs) * tau_fmax(B)``. This keeps Eq. (2)
      finite and ``|tau_f| <= tau_fmax(B)``.
    * When the direction differs from the stored one (including the first motion), the reversal point
      becomes the last committed strain, with the friction stress of the old branch there *at the
      present field*: ``gamma_s = gamma_prev``, ``tau_fs = tau_f(gamma_prev; old branch, B)``. At a constant
      field this is the committed ``tau_f_prev``; when the field has changed it keeps tau_f continuous
      in gamma (docs M4).
    """
    g_prev = state[0]
    s_prev = state[1]
    dg = gamma - g_prev
    if dg > 0.0:
        s = 1.0
    elif dg < 0.0:
        s = -1.0
    else:
        s = s_prev
    gamma_s = state[2]
    tau_fs = state[3]
    if tau_fs > tau_fmax:
        tau_fs = tau_fmax
    elif tau_fs < -tau_fmax:
        tau_fs = -tau_fmax
    if s != s_prev:
        # reversal at the last committed point: its friction stress on the old branch, at the present
        # field (equal to the committed tau_f_prev when the field has not changed). This keeps tau_f
        # continuous in gamma for a given field, so the step's equations always have a solution.
        tau_rev, _ = friction_stress(g_prev, s_prev, gamma_s, tau_fs, tau_fmax, gamma_half)
        gamma_s = g_prev
        tau_fs = tau_rev
    tau_f, dtau = friction_stress(gamma, s, gamma_s, tau_fs, tau_fmax, gamma_half)
    return tau_f, dtau, s, gamma_s, tau_fs


@njit(cache=True, nogil=True, error_model="numpy")
def maxwell_coefficients(G, eta, dt, exact):
    """Per-element (decay, increment gain) of the recursive Maxwell update.

    ``exact=True``: ``tau_n = e^{-dt/eta} tau_{n-1} + G eta/dt (1 - e^{-dt/eta}) (gamma_n - gamma_{n-1})``,
    exact for strain that is linear over the step.
    ``exact=False``: the paper's Eq. (6), gain ``G e^{-dt/(2 eta)}`` (midpoint rule; both are
    second-order accurate). See docs/interpretations.md, "Eq. (6)".
    """
    n = G.shape[0]
    decay = np.empty(n)
    gain = np.empty(n)
    for i in range(n):
        r = dt / eta[i]
        decay[i] = math.exp(-r)
        if exact:
            gain[i] = G[i] * (-math.expm1(-r)) / r
        else:
            gain[i] = G[i] * math.exp(-0.5 * r)
    return decay, gain


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def friction_elastic_params_into(state, gamma, mu_e, tau_fmax, gamma_half, out):
    """:func:`friction_elastic_step_into` for given field-dependent parameters (those of
    :func:`field_dependent` at the step's field): for a loop that holds the field over several trial
    steps (Newton), which then computes them once."""
    tau_f, dtau, s, gamma_s, tau_fs = friction_update(state, gamma, tau_fmax, gamma_half)
    out[0] = gamma
    out[1] = s
    out[2] = gamma_s
    out[3] = tau_fs
    out[4] = tau_f
    return mu_e * gamma + tau_f, mu_e + dtau


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def friction_elastic_step_into(state, gamma, B, p, out):
    """Elastic + friction part of one step; writes the first 5 state entries of ``out``.

    Returns ``(stress, tangent)`` of the elastic spring plus the friction element [Pa], [Pa].
    """
    mu_e, tau_fmax, gamma_half = field_dependent(p, B)
    return friction_elastic_params_into(state, gamma, mu_e, tau_fmax, gamma_half, out)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def friction_elastic_stress(state, gamma, mu_e, tau_fmax, gamma_half):
    """The stress of :func:`friction_elastic_step_into` [Pa] for given field-dependent parameters (those of
    :func:`field_dependent` at some B), with no state written: the inverse model's trial evaluation when
    the parameters of that field are already known (the same numbers, without the tanh)."""
    tau_f, _, _, _, _ = friction_update(state, gamma, tau_fmax, gamma_half)
    return mu_e * gamma + tau_f


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def maxwell_element(tau_prev, dg, decay, gain):
    """Eq. (6) (see docs/interpretations.md M2): one Maxwell element's stress after a strain step [Pa]."""
    return decay * tau_prev + gain * dg


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def maxwell_stress(state, gamma, decay, gain):
    """Total stress of the Maxwell elements after a step to ``gamma`` (independent of the field) [Pa]."""
    dg = gamma - state[0]
    acc = 0.0
    for i in range(decay.shape[0]):
        acc += maxwell_element(state[5 + i], dg, decay[i], gain[i])
    return acc


@njit(cache=True, nogil=True, borrowed=True, inline="always", error_model="numpy")
def step_params_into(state, gamma, mu_e, tau_fmax, gamma_half, decay, gain, out):
    """:func:`step_coeffs_into` for given field-dependent parameters (:func:`field_dependent` at the step's
    field), inlined where it is called: the engine computes them once per device and step and
    then runs its Newton iterations on them."""
    stress, tangent = friction_elastic_params_into(state, gamma, mu_e, tau_fmax, gamma_half, out)
    dg = gamma - state[0]
    n = decay.shape[0]
    for i in range(n):
        t = maxwell_element(state[5 + i], dg, decay[i], gain[i])
        out[5 + i] = t
        stress += t
        tangent += gain[i]
    return stress, tangent


@njit(cache=True, nogil=True, borrowed=True, error_model="numpy")
def step_coeffs_into(state, gamma, B, p, decay, gain, out):
    """One step of the Maxwell model with precomputed coefficients (see :func:`step_into`)."""
    mu_e, tau_fmax, gamma_half = field_dependent(p, B)
    return step_params_into(state, gamma, mu_e, tau_fmax, gamma_half, decay, gain, out)


@njit(cache=True, nogil=True, error_model="numpy")
def step_into(state, gamma, B, dt, p, G, eta, exact, out):
    """One step of the full model with N Maxwell elements.

    Parameters
    ----------
    state : float64[5+N]
        Committed state (not modified).
    gamma : float
        Strain at the end of the step [-].
    B : float
        Flux density over the step [T].
    dt : float
        Time step [s].
    p, G, eta : float64 arrays
        Scalar parameters, Maxwell moduli [Pa], relaxation times [s].
    exact : bool
        Maxwell update rule (see :func:`maxwell_coefficients`).
    out : float64[5+N]
        Receives the new state.

    Returns
    -------
    (stress [Pa], tangent d stress / d gamma [Pa])
    """
    decay, gain = maxwell_coefficients(G, eta, dt, exact)
    return step_coeffs_into(state, gamma, B, p, decay, gain, out)


@njit(cache=True, nogil=True, error_model="numpy")
def step_batch(states, gammas, Bs, dt, p, G, eta, exact, out_states, out_stress, out_tangent):
    """:func:`step_into` over many independent states (rows of ``states``)."""
    decay, gain = maxwell_coefficients(G, eta, dt, exact)
    for k in range(states.shape[0]):
        s, t = step_coeffs_into(states[k], gammas[k], Bs[k], p, decay, gain, out_states[k])
        out_stress[k] = s
        out_tangent[k] = t


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_path(gammas, Bs, dt, p, G, eta, exact, state0):
    """Stress along a strain path ``gammas[k]`` at ``t = (k+1) dt`` with fields ``Bs[k]``.

    Returns ``(stress[n], final_state)``; ``state0`` is not modified.
    """
    n = gammas.shape[0]
    decay, gain = maxwell_coefficients(G, eta, dt, exact)
    a = state0.copy()
    b = np.empty_like(state0)
    stress = np.empty(n)
    for k in range(n):
        s, _ = step_coeffs_into(a, gammas[k], Bs[k], p, decay, gain, b)
        stress[k] = s
        a, b = b, a
    return stress, a


# ---------------------------------------------------------------------------------- fractional
@njit(cache=True, nogil=True, error_model="numpy")
def gl_weights(a, n):
    """Grünwald-Letnikov weights ``w_j = (-1)^j binom(a, j)``, j = 0..n-1 (``w_0 = 1``)."""
    w = np.empty(n)
    if n == 0:
        return w
    w[0] = 1.0
    for j in range(1, n):
        w[j] = w[j - 1] * (j - 1.0 - a) / j
    return w


@njit(cache=True, nogil=True, error_model="numpy")
def gl_history_sum(history, n, w, memory):
    """``sum_{j=1}^{min(n, memory)} w_j history[n-j]`` (the part of Eq. (5) fixed by the past).

    ``history[0..n-1]`` holds the strain at t_0 .. t_{n-1}; ``memory <= 0`` means the whole history.
    """
    m = n if (memory <= 0 or memory > n) else memory
    acc = 0.0
    for j in range(1, m + 1):
        acc += w[j] * history[n - j]
    return acc


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_fractional_path(gammas, Bs, dt, p, a, b, memory, state0):
    """Elastic + fractional (Grünwald-Letnikov) + friction along a strain path from rest.

    ``gammas[k]`` is the strain at ``t = (k+1) dt``; the strain at t = 0 is ``state0[0]``, with no
    earlier history. Cost O(n * min(n, memory)). Returns ``(stress[n], final_state)``.
    """
    n = gammas.shape[0]
    w = gl_weights(a, n + 1)
    hist = np.empty(n + 1)
    hist[0] = state0[0]
    scale = b * dt ** (-a)
    cur = state0.copy()
    nxt = np.empty_like(state0)
    stress = np.empty(n)
    for k in range(n):
        s_fe, _ = friction_elastic_step_into(cur, gammas[k], Bs[k], p, nxt)
        ve = scale * (gammas[k] + gl_history_sum(hist, k + 1, w, memory))
        hist[k + 1] = gammas[k]
        stress[k] = s_fe + ve
        cur, nxt = nxt, cur
    return stress, cur


@njit(cache=True, nogil=True, error_model="numpy")
def simulate_states(gammas, Bs, dt, p, G, eta, exact, state0):
    """Like :func:`simulate_path`, but also returns every committed state: ``states[k]`` is the state
    *before* step k (``states[0] = state0``, ``states[n]`` the final one)."""
    n = gammas.shape[0]
    decay, gain = maxwell_coefficients(G, eta, dt, exact)
    states = np.empty((n + 1, state0.shape[0]))
    states[0] = state0
    stress = np.empty(n)
    for k in range(n):
        s, _ = step_coeffs_into(states[k], gammas[k], Bs[k], p, decay, gain, states[k + 1])
        stress[k] = s
    return stress, states
