"""Frequency-domain view of Berg's smooth friction element: its first-harmonic describing function.

The time-domain element itself (Eq. 2 with reversal points) lives in :mod:`msrubber.materials.kernels`. Here we use
the closed-form steady-state hysteresis loop of that element under a symmetric strain cycle
``gamma(t) = gamma0 sin(wt)`` and project it onto the first harmonic. The loop depends only on the
strain path, so the describing function depends on the amplitude, not on the frequency.

No library offers this: it is specific to Berg (1998)'s model.
"""

from __future__ import annotations

import numpy as np

__all__ = ["steady_loop_peak", "friction_describing_function", "loop_energy"]

# Gauss-Legendre nodes on [-1, 1]; the integrands are analytic on each half cycle, so the rule converges
# exponentially: 32 nodes agree with a 200001-point trapezoid rule to 1e-9 for gamma0/gamma_half from
# 0.005 to 150 (tested).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)


def steady_loop_peak(gamma0, tau_fmax, gamma_half):
    """Peak friction stress ``T`` [Pa] of the steady symmetric loop of amplitude ``gamma0`` [-].

    On the rising branch from ``(-gamma0, -T)``, Eq. (2) must reach ``+T`` at ``+gamma0``, which gives
    ``(gamma_half/tau_fmax) T^2 + (gamma_half + gamma0) T - gamma0 tau_fmax = 0``.
    """
    g0 = np.asarray(gamma0, dtype=float)
    s = gamma_half + g0
    return 2.0 * g0 * tau_fmax / (s + np.sqrt(s * s + 4.0 * gamma_half * g0))


def _rising_branch(gamma, gamma0, T, tau_fmax, gamma_half):
    x = gamma + gamma0
    return -T + x * (tau_fmax + T) / (gamma_half * (1.0 + T / tau_fmax) + x)


def friction_describing_function(gamma0, tau_fmax, gamma_half):
    """Complex first-harmonic modulus ``tau_f_hat / gamma_hat`` [Pa] of the friction element.

    With ``gamma = gamma0 sin(theta)`` the steady loop gives ``tau_f ~ a1 sin(theta) + b1 cos(theta)``;
    the result is ``(a1 + j b1) / gamma0``. All arguments broadcast.
    """
    g0, tm, gh = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (gamma0, tau_fmax, gamma_half)))
    T = steady_loop_peak(g0, tm, gh)
    theta = 0.5 * np.pi * _GL_X  # rising half cycle, theta in (-pi/2, pi/2)
    w = 0.5 * np.pi * _GL_W
    g = g0[..., None] * np.sin(theta)
    tau = _rising_branch(g, g0[..., None], T[..., None], tm[..., None], gh[..., None])
    # the falling half is the odd image of the rising one, so both halves contribute equally
    a1 = (2.0 / np.pi) * np.sum(w * tau * np.sin(theta), axis=-1)
    b1 = (2.0 / np.pi) * np.sum(w * tau * np.cos(theta), axis=-1)
    return (a1 + 1j * b1) / g0


def loop_energy(gamma0, tau_fmax, gamma_half):
    """Energy dissipated per unit volume in one steady cycle [J m^-3] (area of the friction loop)."""
    G = friction_describing_function(gamma0, tau_fmax, gamma_half)
    return np.pi * np.asarray(gamma0, dtype=float) ** 2 * G.imag
