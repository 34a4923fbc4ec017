"""Every metric of a run, for every vehicle, in one compiled pass (:func:`run_metrics`).

The definitions (one each; docs/guide/vehicles.md lists them):

* ``body_acceleration``: RMS of the vertical acceleration at the centre of mass [m/s^2] over the whole
  record (Tables 1-2), and its peak;
* ``weighted_body_acceleration``: RMS of its ISO 2631-1 Wk-weighted version;
* ``weighted_seat_acceleration``: the same at the seat point ``(x, y)`` from the centre of mass
  (``a + x theta'' + y phi''``); on a quarter car the seat is the body;
* ``vdv``: the vibration dose value ``(sum a_w^4 dt)^(1/4)`` [m/s^1.75] of the Wk-weighted *seat*
  acceleration (the body's on a quarter car);
* ``pitch_acceleration``, ``roll_acceleration`` [rad/s^2] (where the body has them): RMS, We-weighted RMS,
  peak; ``vibration_total_value``: the point vibration total value of ISO 2631-1 (8.2) over the weighted
  seat, pitch and roll accelerations, with the axis factors of :data:`msrubber.vehicle.comfort.AXIS_FACTORS`;
* per corner: RMS and peak of the suspension deflection ``L_i q`` [m], the tire deflection ``T_i q - z_g``
  [m] and the dynamic tire load ``k_t (T_i q - z_g) / W_i`` [-] (``W_i`` the corner's static load);
  over the corners: the RMS over every corner (the root mean square of the corners' RMS values) and the
  largest peak, under the quarter car's names;
* ``coil_energy_J``: ``sum_i sum_k R (B_ik / (T/A))^2 dt`` over steps 1..n-1 (0 for the active law); an MR
  damper's coil ``R_i (u_ik a_i)^2`` with its own resistance and current per command ``a_i``.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import njit
from ..vehicle.comfort import AXIS_FACTORS, _upsample_sosfilt

__all__ = ["run_metrics", "METRIC_LAYOUT", "CORNER_LAYOUT", "CORNER_SIGNALS", "METRIC_PARAMETERS", "N_METRICS", "N_CORNER",
           "metric_parameters", "metrics_dict"]

#: the flat metrics of :func:`run_metrics`, in order [SI units]
METRIC_LAYOUT = ("body_acceleration", "peak_body_acceleration", "weighted_body_acceleration",
                 "weighted_seat_acceleration", "vdv", "pitch_acceleration", "weighted_pitch_acceleration",
                 "peak_pitch_acceleration", "roll_acceleration", "weighted_roll_acceleration", "peak_roll_acceleration",
                 "vibration_total_value", "suspension_deflection", "peak_suspension_deflection", "tire_deflection",
                 "peak_tire_deflection", "dynamic_tire_load", "peak_dynamic_tire_load", "coil_energy_J")
#: each corner's metrics (a row of the second array of :func:`run_metrics`)
CORNER_LAYOUT = ("suspension_deflection", "tire_deflection", "dynamic_tire_load", "peak_suspension_deflection",
                 "peak_tire_deflection", "peak_dynamic_tire_load")
#: the signals of each corner (the RMS values are the first three of :data:`CORNER_LAYOUT`, the peaks the rest)
CORNER_SIGNALS = CORNER_LAYOUT[:3]
#: the ``mp`` vector of :func:`run_metrics`
METRIC_PARAMETERS = ("heave", "pitch", "roll", "seat_x", "seat_y", "coil_resistance", "tesla_per_ampere",
                     "field_counts")
N_METRICS = len(METRIC_LAYOUT)
N_CORNER = len(CORNER_LAYOUT)
_F_VERTICAL, _F_PITCH, _F_ROLL = AXIS_FACTORS["vertical"], AXIS_FACTORS["pitch"], AXIS_FACTORS["roll"]


def metric_parameters(body_dofs: dict, seat, actuator, counts: bool, devices=()) -> np.ndarray:
    """The ``mp`` vector of :func:`run_metrics`: the body's heave, pitch and roll columns (-1 where the
    body has none), the seat point [m], the coil's resistance [ohm] and field per current [T/A], and
    whether the coil counts (not for the active law); then, for each of ``devices`` whose coil is its
    own (an MR damper), a pair of its device index and ``(R [ohm], current per command [A/A or A/V])``
    (:meth:`msrubber.vehicle.device.MRDamperDevice.coil`)."""
    own = [(i, *d.coil()) for i, d in enumerate(devices) if hasattr(d, "coil")]
    return np.array([body_dofs["heave"], body_dofs.get("pitch", -1), body_dofs.get("roll", -1), float(seat[0]),
                     float(seat[1]), actuator.resistance, actuator.tesla_per_ampere, 1.0 if counts else 0.0]
                    + [float(v) for row in own for v in row], dtype=float)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _rms_peak(x):
    s = 0.0
    p = 0.0
    for k in range(x.shape[0]):
        s += x[k] * x[k]
        p = max(p, abs(x[k]))
    return math.sqrt(s / x.shape[0]), p


@njit(cache=True, nogil=True, error_model="numpy")
def run_metrics(Q, A, B, zg, dt, L, T, kt, static_load, mp, wk, we):
    """Every metric of a run: ``(flat, corners)`` in the order of :data:`METRIC_LAYOUT` and (one row per
    device) :data:`CORNER_LAYOUT`.

    ``Q``, ``A``: displacements and accelerations (steps x degrees of freedom) [m, rad; m/s^2, rad/s^2];
    ``B``: each device's applied field [T]; ``zg``: the road under each tire [m]; ``L``, ``T``, ``kt``,
    ``static_load`` [N]: the vehicle's; ``mp``: :func:`metric_parameters`; ``wk``, ``we``: the Wk and We
    filters ``(fir, m, sos)`` of the sampling rate (:func:`msrubber.vehicle.comfort._wk_design`). Rotations
    that the body does not have are NaN.
    """
    nsteps = Q.shape[0]
    n = Q.shape[1]
    m = L.shape[0]
    heave, pitch, roll = int(mp[0]), int(mp[1]), int(mp[2])
    x, yy, R, tpa, counts = mp[3], mp[4], mp[5], mp[6], mp[7]
    out = np.full(N_METRICS, np.nan)
    body = np.ascontiguousarray(A[:, heave])
    out[0], out[1] = _rms_peak(body)
    aw = _upsample_sosfilt(body, wk[0], wk[1], wk[2])
    out[2], _ = _rms_peak(aw)
    seat = body.copy()
    if pitch >= 0:
        for k in range(nsteps):
            seat[k] += x * A[k, pitch]
    if roll >= 0:
        for k in range(nsteps):
            seat[k] += yy * A[k, roll]
    sw = aw if (pitch < 0 and roll < 0) else _upsample_sosfilt(seat, wk[0], wk[1], wk[2])
    s4 = 0.0
    for k in range(nsteps):
        w2 = sw[k] * sw[k]
        s4 += w2 * w2
    out[3], _ = _rms_peak(sw)
    out[4] = (s4 * dt) ** 0.25
    total = _F_VERTICAL ** 2 * out[3] ** 2
    for j, col, f in ((0, pitch, _F_PITCH), (1, roll, _F_ROLL)):
        if col >= 0:
            rot = np.ascontiguousarray(A[:, col])
            out[5 + 3 * j], out[7 + 3 * j] = _rms_peak(rot)
            out[6 + 3 * j], _ = _rms_peak(_upsample_sosfilt(rot, we[0], we[1], we[2]))
            total += f ** 2 * out[6 + 3 * j] ** 2
    out[11] = math.sqrt(total)
    corners = np.empty((m, N_CORNER))
    sd = np.empty(nsteps)
    td = np.empty(nsteps)
    ld = np.empty(nsteps)
    for i in range(m):  # device i sits on tire i (msrubber.vehicle.model)
        for k in range(nsteps):
            s = 0.0
            t = 0.0
            for d in range(n):
                s += L[i, d] * Q[k, d]
                t += T[i, d] * Q[k, d]
            sd[k] = s
            td[k] = t - zg[k, i]
            ld[k] = kt[i] * td[k] / static_load[i]
        corners[i, 0], corners[i, 3] = _rms_peak(sd)
        corners[i, 1], corners[i, 4] = _rms_peak(td)
        corners[i, 2], corners[i, 5] = _rms_peak(ld)
    for j in range(3):
        s = 0.0
        p = 0.0
        for i in range(m):
            s += corners[i, j] ** 2
            p = max(p, corners[i, 3 + j])
        out[12 + 2 * j] = math.sqrt(s / m)
        out[13 + 2 * j] = p
    energy = 0.0
    if counts != 0.0:
        for i in range(m):
            Ri = R
            per = 0.0  # current per command of a device with a coil of its own; 0: the field actuator's coil
            for j in range(8, mp.shape[0], 3):
                if int(mp[j]) == i:
                    Ri = mp[j + 1]
                    per = mp[j + 2]
            e = 0.0
            for k in range(1, nsteps):
                c = B[k, i] * per if per > 0.0 else B[k, i] / tpa
                e += Ri * c * c
            energy += e * dt
    out[18] = energy
    return out, corners


def metrics_dict(model, flat, corners) -> dict:
    """The metrics of :func:`run_metrics` by name: the flat ones (without the rotations that ``model``'s
    body does not have) and ``corners``: corner name -> ``{"rms": {...}, "peak": {...}}`` of
    :data:`CORNER_SIGNALS`."""
    out = {}
    for name, v in zip(METRIC_LAYOUT, np.asarray(flat).tolist()):
        rotation = name.replace("weighted_", "").replace("peak_", "").replace("_acceleration", "")
        if rotation in ("pitch", "roll") and rotation not in model.body_dofs:
            continue
        out[name] = v
    rows = np.asarray(corners).tolist()
    out["corners"] = {c: {"rms": dict(zip(CORNER_SIGNALS, row[:3])), "peak": dict(zip(CORNER_SIGNALS, row[3:]))}
                      for c, row in zip(model.corner_names, rows)}
    return out
