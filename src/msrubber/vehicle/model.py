"""Any vehicle as data: a linear mechanical part plus MS-rubber devices between named points.

A :class:`VehicleModel` is the lowered form of a vehicle spec (quarter, half or full car, or a file):

* ``M, C, K`` (n x n) over the degrees of freedom ``q`` (absolute vertical displacements and small
  rotations from static equilibrium; gravity is left out, as in the paper);
* ``L`` (m x n): the deflection of device i is ``delta_i = L[i] q`` (body point minus wheel), and its
  force ``F_i`` enters the equations as ``L^T F``: like a spring, a positive ``F = k delta`` resists the
  deflection;
* ``T`` (p x n) and ``k_tire`` (p): tire deflection ``T q - z_g`` of each tire, tire force
  ``k_tire (T q - z_g)``;
* ``body_rows`` (m x n): the body point above each device, for the skyhook velocity at that corner;
* each tire's position along the car ``tire_x`` [m] (the rear axle meets the road ``wheelbase / v``
  later) and its track (``tire_track`` 0 = left, 1 = right);
* the static load on each tire [N], for the dynamic tire load.

Equations of motion::

    M q'' + C q' + K q + L^T F(L q, B) = T^T diag(k_tire) z_g(t)

Coordinates: ``z(x, y) = z_c + x theta + y phi`` on the body, x forward from the centre of mass, y to
the left; ``theta`` is the pitch slope (nose up positive) [rad] and ``phi`` the roll slope (left side
up positive) [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from .._io import read_json
from ..exceptions import ParameterError
from ..limits import check_vehicle_value
from ..mrdamper.parameters import BoucWenParameters, load_bouc_wen
from ..parameter_sets import available_damper_parameter_sets, get_damper_parameter_set
from ..schema import json_key_lines, line_of
from .device import DEVICE_TYPES, EQ30_MODULUS, WANG2021_DEVICE, MRDamperDevice, MSRubberDevice
from .quarter_car import WANG2021_QUARTER_CAR

__all__ = ["VehicleModel", "quarter_vehicle", "half_vehicle", "full_vehicle", "vehicle_from_dict", "load_vehicle",
           "builtin_vehicle", "BUILTIN_VEHICLES", "GRAVITY", "CHRONO_GENERIC_CHASSIS", "load_device",
           "inline_device_files", "builtin_vehicle_spec", "spencer_damper", "with_devices", "vehicle_job_value"]

GRAVITY = 9.80665
_DEVICE_KEYS = ("layers", "stacks", "layer_thickness", "layer_area", "parallel_stiffness", "damping")
_MR_DAMPER_KEYS = ("type", "parameters", "command_max", "parallel_stiffness", "damping", "max_substep",
                   "coil_resistance")

#: Project Chrono's generic vehicle (projectchrono/chrono, data/vehicle/generic/chassis/Chassis.json and
#: vehicle/Vehicle_DoubleWishbones.json): sprung mass [kg], roll and pitch inertia [kg m^2], axles at
#: x = +-1.25 m from the reference with the centre of mass 0.056 m ahead of it, spindles at y = +-1.10 m
CHRONO_GENERIC_CHASSIS = {"mass": 2086.52, "roll_inertia": 1078.52, "pitch_inertia": 2955.66,
                          "front_distance": 1.25 - 0.056, "rear_distance": 1.25 + 0.056, "track": 2.20,
                          "source": "Project Chrono generic vehicle (projectchrono/chrono, data/vehicle/generic/chassis/"
                                    "Chassis.json, vehicle/Vehicle_DoubleWishbones.json, suspension/DoubleWishbone.json)"}


@dataclass(frozen=True)
class VehicleModel:
    """The lowered vehicle (see the module docstring). Arrays are float64 and read-only."""

    type: str
    dof_names: tuple
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    L: np.ndarray
    body_rows: np.ndarray
    T: np.ndarray
    k_tire: np.ndarray
    tire_x: np.ndarray
    tire_track: np.ndarray
    static_load: np.ndarray
    device_names: tuple
    devices: tuple
    corner_names: tuple
    body_dofs: dict = field(default_factory=dict)
    source: str = ""

    def __post_init__(self):
        for k in ("M", "C", "K", "L", "body_rows", "T", "k_tire", "tire_x", "tire_track", "static_load"):
            a = np.array(getattr(self, k), dtype=float)
            a.flags.writeable = False
            object.__setattr__(self, k, a)
        n = self.M.shape[0]
        if self.M.shape != (n, n) or self.C.shape != (n, n) or self.K.shape != (n, n):
            raise ParameterError("M, C and K must be square and of one size")
        if self.L.shape[1] != n or self.T.shape[1] != n or self.body_rows.shape != self.L.shape:
            raise ParameterError("L, T and the body rows must have one column per degree of freedom")
        if np.any(np.linalg.eigvalsh(self.M) <= 0):
            raise ParameterError("the mass matrix must be positive definite")

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def n_devices(self) -> int:
        return self.L.shape[0]

    @property
    def n_tires(self) -> int:
        return self.T.shape[0]

    @property
    def wheelbase(self) -> float:
        return float(np.max(self.tire_x) - np.min(self.tire_x))


#: the kind of limit (msrubber.limits.VEHICLE_LIMITS) of each vehicle and device value
_KIND = {"body_mass": "mass", "wheel_mass": "mass", "pitch_inertia": "inertia", "roll_inertia": "inertia",
         "front_distance": "length", "rear_distance": "length", "front_track": "length", "rear_track": "length",
         "tire_stiffness": "stiffness", "layers": "layers", "stacks": "layers", "layer_thickness": "thickness",
         "layer_area": "area", "parallel_stiffness": "stiffness", "damping": "damping"}


def _positive(name, v, allow_zero=False, key=None):
    """A vehicle value within its physical limits (the kind from the last part of its name)."""
    return check_vehicle_value(name if "." in name else f"vehicle parameter {name}", v, _KIND[name.rsplit(".", 1)[-1]],
                               allow_zero=allow_zero, error=ParameterError, key=name if key is None else key)


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _keyed(message: str, key: str | None) -> ParameterError:
    """A vehicle file's error on the value at key path ``key`` (its reader adds the line)."""
    exc = ParameterError(message)
    exc.key = key
    return exc


def _rekeyed(exc: ParameterError, message: str, key: str | None) -> ParameterError:
    """``exc`` re-worded as ``message``; its key, else ``key``."""
    return _keyed(message, getattr(exc, "key", None) or key)


def _with_line(exc: ParameterError, origin: str, text: str) -> ParameterError:
    """``exc`` of the JSON file ``origin`` (its ``text``) with the line of its key (or of the key's nearest
    parent) appended, and ``key``, ``line`` and ``origin`` set; unchanged if it names no key of the file."""
    key = getattr(exc, "key", None)
    line = line_of(key, json_key_lines(text))
    if line is None:
        return exc
    out = _keyed(f"{exc} (line {line})", key)
    out.line, out.origin = line, origin
    return out


def _device(spec, where: str, key: str):
    """A device from a vehicle file's ``device`` object: ``type`` ``ms-rubber`` (the default; the keys of
    :data:`_DEVICE_KEYS`) or ``mr-damper`` (:data:`_MR_DAMPER_KEYS`). ``where`` names it in messages,
    ``key`` is its key path in the file (``front.device``; ``""`` for a device file's top level)."""
    if spec is None:
        return WANG2021_DEVICE
    if isinstance(spec, (MSRubberDevice, MRDamperDevice)):
        return spec
    if not isinstance(spec, Mapping):
        raise _keyed(f"{where}.device must be an object with the keys {', '.join(_DEVICE_KEYS)} (or type "
                     "'mr-damper' and its keys)", key or None)
    kind = spec.get("type", "ms-rubber")
    if kind not in DEVICE_TYPES:
        raise _keyed(f"{where}.device.type = {kind!r}; choose {' or '.join(DEVICE_TYPES)}", _join(key, "type"))
    if kind == "mr-damper":
        return _mr_damper(spec, where, key)
    spec = {k: v for k, v in spec.items() if k != "type"}
    unknown = [k for k in spec if k not in _DEVICE_KEYS]
    if unknown:
        raise _keyed(f"{where}.device: unknown key {unknown[0]!r}; expected {', '.join(_DEVICE_KEYS)}",
                     _join(key, unknown[0]))
    kw = {k: _positive(f"{where}.device.{k}", v, allow_zero=k in ("parallel_stiffness", "damping"), key=_join(key, k))
          for k, v in spec.items()}
    try:
        return MSRubberDevice(**kw)
    except ParameterError as exc:
        raise _rekeyed(exc, f"{where}.device: {exc}", key or None) from None


def _mr_damper(spec: Mapping, where: str, key: str) -> MRDamperDevice:
    """An MR damper from its ``device`` object (see :data:`_MR_DAMPER_KEYS`)."""
    unknown = [k for k in spec if k not in _MR_DAMPER_KEYS]
    if unknown:
        raise _keyed(f"{where}.device: unknown key {unknown[0]!r} for an mr-damper; expected "
                     f"{', '.join(_MR_DAMPER_KEYS[1:])}", _join(key, unknown[0]))
    if "parameters" not in spec:
        raise ParameterError(f"{where}.device: an mr-damper needs 'parameters' (a built-in set: "
                             f"{', '.join(available_damper_parameter_sets())}; a parameter file; or an object)")
    par = spec["parameters"]
    command_max = spec.get("command_max")
    try:
        if isinstance(par, Mapping):
            params = BoucWenParameters.from_dict(par, origin=f"{where}.device.parameters")
        elif isinstance(par, str) and par in available_damper_parameter_sets():
            params, default_max = get_damper_parameter_set(par)
            command_max = default_max if command_max is None else command_max
        elif isinstance(par, (str, Path)):
            params = load_bouc_wen(par)
        else:
            raise ParameterError(f"{where}.device.parameters = {par!r}: give a set's name, a file or an object")
        if command_max is None:
            raise ParameterError(f"{where}.device: give command_max, the top of the damper's command range "
                                 f"[{params.command_unit}]")
        kw = {k: spec[k] for k in ("parallel_stiffness", "damping", "max_substep", "coil_resistance") if k in spec}
        for k in ("parallel_stiffness", "damping"):
            if k in kw:
                kw[k] = _positive(f"{where}.device.{k}", kw[k], allow_zero=True, key=_join(key, k))
        return MRDamperDevice(params, command_max, **kw)
    except ParameterError as exc:
        msg = str(exc)
        raise _rekeyed(exc, msg if msg.startswith(where) else f"{where}.device: {msg}", key or None) from None


def load_device(spec):
    """A device (:class:`MSRubberDevice` or :class:`MRDamperDevice`) from a mapping with the device keys,
    or from a JSON file that holds such an object (or a quarter-car vehicle file, whose ``device`` it
    takes; an MR damper's parameter file is found relative to the file)."""
    if isinstance(spec, (MSRubberDevice, MRDamperDevice, Mapping)) or spec is None:
        return _device(spec, "device", "")
    data, text = read_json(spec, "device file", ParameterError, with_text=True)
    key = ""
    if isinstance(data, Mapping) and "device" in data:
        data, key = data["device"], "device"
    try:
        return _device(inline_device_files({"device": data}, Path(spec).parent, str(spec))["device"], str(spec), key)
    except ParameterError as exc:
        raise _with_line(exc, str(spec), text) from None


def _assemble(type_, dof_names, masses, body_dofs, corners, source):
    """Build the model from corners: each ``(name, body_row, wheel_dof, wheel_mass, tire_stiffness, device,
    x, track, static_load)``."""
    n = len(dof_names)
    M = np.diag(masses).astype(float)
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    L, B, T, kt, tx, tt, load, devices, names = [], [], [], [], [], [], [], [], []
    for name, body_row, wheel, m_t, k_t, dev, x, track, static in corners:
        ell = np.array(body_row, dtype=float)
        ell[wheel] -= 1.0  # deflection = body point - wheel
        K += dev.parallel_stiffness * np.outer(ell, ell)
        C += dev.damping * np.outer(ell, ell)
        t = np.zeros(n)
        t[wheel] = 1.0
        K += k_t * np.outer(t, t)
        L.append(ell)
        B.append(np.array(body_row, dtype=float))
        T.append(t)
        kt.append(k_t)
        tx.append(x)
        tt.append(track)
        load.append(static)
        devices.append(dev)
        names.append(name)
    return VehicleModel(type_, tuple(dof_names), M, C, K, np.array(L), np.array(B), np.array(T), np.array(kt),
                        np.array(tx), np.array(tt), np.array(load), tuple(names), tuple(devices), tuple(names),
                        body_dofs, source)


def quarter_vehicle(body_mass=WANG2021_QUARTER_CAR.m_s, wheel_mass=WANG2021_QUARTER_CAR.m_t,
                    tire_stiffness=WANG2021_QUARTER_CAR.k_t, device=None, source="") -> VehicleModel:
    """The quarter car of Sec. 3.2 in the general form: q = [z_s, z_t] [m]."""
    ms, mt, kt = (_positive(k, v) for k, v in (("body_mass", body_mass), ("wheel_mass", wheel_mass),
                                               ("tire_stiffness", tire_stiffness)))
    dev = _device(device, "vehicle", "device")
    return _assemble("quarter", ("z_s", "z_t"), [ms, mt], {"heave": 0},
                     [("corner", [1.0, 0.0], 1, mt, kt, dev, 0.0, 0, (ms + mt) * GRAVITY)],
                     source or WANG2021_QUARTER_CAR.source)


def _axle(spec, where):
    if not isinstance(spec, Mapping):
        raise _keyed(f"{where} must be an object with wheel_mass, tire_stiffness and device", where)
    unknown = [k for k in spec if k not in ("wheel_mass", "tire_stiffness", "device")]
    if unknown:
        raise _keyed(f"{where}: unknown key {unknown[0]!r}; expected wheel_mass, tire_stiffness, device",
                     f"{where}.{unknown[0]}")
    return (_positive(f"{where}.wheel_mass", spec.get("wheel_mass", WANG2021_QUARTER_CAR.m_t)),
            _positive(f"{where}.tire_stiffness", spec.get("tire_stiffness", WANG2021_QUARTER_CAR.k_t)),
            _device(spec.get("device"), where, f"{where}.device"))


def half_vehicle(body_mass, pitch_inertia, front_distance, rear_distance, front=None, rear=None,
                 source="") -> VehicleModel:
    """Heave, pitch and two wheels: q = [z_c, theta, z_f, z_r] [m, rad, m, m]; one device per axle."""
    m, Iy, a, b = (_positive(k, v) for k, v in (("body_mass", body_mass), ("pitch_inertia", pitch_inertia),
                                                 ("front_distance", front_distance), ("rear_distance", rear_distance)))
    (mf, kf, df), (mr, kr, dr) = _axle(front or {}, "front"), _axle(rear or {}, "rear")
    # static loads: the body's weight shared by the lever rule, plus each wheel's own
    Wf, Wr = m * GRAVITY * b / (a + b), m * GRAVITY * a / (a + b)
    return _assemble("half", ("z_c", "theta", "z_f", "z_r"), [m, Iy, mf, mr], {"heave": 0, "pitch": 1},
                     [("front", [1.0, a, 0, 0], 2, mf, kf, df, a, 0, Wf + mf * GRAVITY),
                      ("rear", [1.0, -b, 0, 0], 3, mr, kr, dr, -b, 0, Wr + mr * GRAVITY)], source)


FULL_CORNERS = ("front_left", "front_right", "rear_left", "rear_right")


def full_vehicle(body_mass, pitch_inertia, roll_inertia, front_distance, rear_distance, front_track, rear_track,
                 front_left=None, front_right=None, rear_left=None, rear_right=None, source="") -> VehicleModel:
    """Heave, pitch, roll and four wheels: q = [z_c, theta, phi, z_fl, z_fr, z_rl, z_rr]."""
    m, Iy, Ix, a, b, tf, tr = (_positive(k, v) for k, v in (
        ("body_mass", body_mass), ("pitch_inertia", pitch_inertia), ("roll_inertia", roll_inertia),
        ("front_distance", front_distance), ("rear_distance", rear_distance), ("front_track", front_track),
        ("rear_track", rear_track)))
    specs = {"front_left": front_left, "front_right": front_right, "rear_left": rear_left, "rear_right": rear_right}
    axles = {k: _axle(v or {}, k) for k, v in specs.items()}
    geo = {"front_left": (a, tf / 2), "front_right": (a, -tf / 2), "rear_left": (-b, tr / 2), "rear_right": (-b, -tr / 2)}
    share = {"front_left": b / (a + b) / 2, "front_right": b / (a + b) / 2, "rear_left": a / (a + b) / 2,
             "rear_right": a / (a + b) / 2}
    corners = []
    for i, name in enumerate(FULL_CORNERS):
        mt, kt, dev = axles[name]
        x, y = geo[name]
        corners.append((name, [1.0, x, y, 0, 0, 0, 0], 3 + i, mt, kt, dev, x, 0 if y > 0 else 1,
                        m * GRAVITY * share[name] + mt * GRAVITY))
    return _assemble("full", ("z_c", "theta", "phi", "z_fl", "z_fr", "z_rl", "z_rr"), [m, Iy, Ix] +
                     [axles[k][0] for k in FULL_CORNERS], {"heave": 0, "pitch": 1, "roll": 2}, corners, source)


_BUILTIN_SOURCE = ("body mass, inertias and geometry: " + CHRONO_GENERIC_CHASSIS["source"] + "; each corner: the wheel "
                   "mass (62 kg), tire stiffness (252 kN/m) and MS-rubber device of Wang et al. (2021), Sec. 3.2 and 4.1")


def spencer_damper() -> MRDamperDevice:
    """Spencer et al.'s (1997) MR damper over its command range (0-2.25 V), beside the coil spring that gives
    the paper's corner its static stiffness (:data:`~msrubber.vehicle.device.MR_DAMPER_PARALLEL_STIFFNESS`)."""
    params, command_max = get_damper_parameter_set("spencer1997")
    return MRDamperDevice(params, command_max)


def builtin_vehicle_spec(name: str) -> dict:
    """A built-in vehicle as a vehicle file's mapping (JSON values only; :func:`builtin_vehicle` builds it):
    ``quarter`` (the paper's), ``half`` or ``full`` (Project Chrono's generic chassis with the paper's
    corners at each wheel); with ``-mr`` (``quarter-mr``, ...), the same car with Spencer et al.'s (1997) MR
    damper (:func:`spencer_damper`) at every corner in place of the MS-rubber device."""
    ch = CHRONO_GENERIC_CHASSIS
    base, mr = (name[:-3], True) if isinstance(name, str) and name.endswith("-mr") else (name, False)
    note = "; Spencer et al. (1997)'s MR damper at every corner" if mr else ""
    corner = {"device": {"type": "mr-damper", "parameters": "spencer1997"}} if mr else {}
    if base == "quarter":
        return {"type": "quarter", **corner, "source": WANG2021_QUARTER_CAR.source + note}
    if base == "half":
        # the half car carries half the body (one side) and half the pitch inertia
        return {"type": "half", "body_mass": ch["mass"] / 2, "pitch_inertia": ch["pitch_inertia"] / 2,
                "front_distance": ch["front_distance"], "rear_distance": ch["rear_distance"],
                "front": dict(corner), "rear": dict(corner),
                "source": _BUILTIN_SOURCE + "; one side of the car (half the mass and pitch inertia)" + note}
    if base == "full":
        return {"type": "full", "body_mass": ch["mass"], "pitch_inertia": ch["pitch_inertia"],
                "roll_inertia": ch["roll_inertia"], "front_distance": ch["front_distance"],
                "rear_distance": ch["rear_distance"], "front_track": ch["track"], "rear_track": ch["track"],
                **{c: dict(corner) for c in FULL_CORNERS}, "source": _BUILTIN_SOURCE + note}
    raise ParameterError(f"unknown vehicle {name!r}; choose {', '.join(BUILTIN_VEHICLES)} or a vehicle file (JSON)")


def with_devices(spec: Mapping, device: Mapping) -> dict:
    """A vehicle file's mapping with ``device`` (a device object of the file format) at every corner."""
    if not isinstance(spec, Mapping) or spec.get("type") not in _KEYS:
        raise ParameterError(f"expected a vehicle's mapping with a type (quarter, half or full), got {spec!r}")
    out = dict(spec)
    if out["type"] == "quarter":
        out["device"] = dict(device)
        return out
    for corner in (("front", "rear") if out["type"] == "half" else FULL_CORNERS):
        out[corner] = {**(out.get(corner) or {}), "device": dict(device)}
    return out


def builtin_vehicle(name: str) -> VehicleModel:
    """A built-in vehicle by name (:func:`builtin_vehicle_spec`)."""
    return vehicle_from_dict(builtin_vehicle_spec(name), origin=name)


BUILTIN_VEHICLES = ("quarter", "half", "full", "quarter-mr", "half-mr", "full-mr")

_KEYS = {
    "quarter": ("type", "body_mass", "wheel_mass", "tire_stiffness", "device", "source", "name"),
    "half": ("type", "body_mass", "pitch_inertia", "front_distance", "rear_distance", "front", "rear", "source", "name"),
    "full": ("type", "body_mass", "pitch_inertia", "roll_inertia", "front_distance", "rear_distance", "front_track",
             "rear_track", *FULL_CORNERS, "source", "name"),
}


def vehicle_from_dict(data: Mapping, origin: str = "vehicle") -> VehicleModel:
    """A vehicle from its file's mapping (keys in the README and docs/data-format.md).

    Raises
    ------
    ParameterError
        Naming the key and the file for an unknown type or key, a missing key, or a bad value.
    """
    if not isinstance(data, Mapping):
        raise ParameterError(f"{origin}: expected a JSON object with a 'type'")
    t = data.get("type")
    if not isinstance(t, str) or t not in _KEYS:
        raise _keyed(f"{origin}: type = {t!r}; choose quarter, half or full", "type")
    unknown = [k for k in data if k not in _KEYS[t]]
    if unknown:
        raise _keyed(f"{origin}: unknown key {unknown[0]!r} for a {t} car; expected {', '.join(_KEYS[t][1:-2])}",
                     unknown[0])
    for k in ("name", "source"):
        if k in data and not isinstance(data[k], str):
            raise _keyed(f"{origin}: {k} = {data[k]!r} must be a string", k)
    kw = {k: v for k, v in data.items() if k not in ("type", "name")}
    required = {"quarter": (), "half": ("body_mass", "pitch_inertia", "front_distance", "rear_distance"),
                "full": ("body_mass", "pitch_inertia", "roll_inertia", "front_distance", "rear_distance",
                         "front_track", "rear_track")}[t]
    missing = [k for k in required if k not in data]
    if missing:
        raise ParameterError(f"{origin}: a {t} car needs {missing[0]!r}")
    try:
        builder = {"quarter": quarter_vehicle, "half": half_vehicle, "full": full_vehicle}[t]
        kw.setdefault("source", str(origin))
        return builder(**kw)
    except ParameterError as exc:
        raise _rekeyed(exc, f"{origin}: {exc}", None) from None


def load_vehicle(spec) -> VehicleModel:
    """``quarter``, ``half``, ``full``, the path of a vehicle JSON file, or such a file's mapping."""
    if isinstance(spec, VehicleModel):
        return spec
    if isinstance(spec, Mapping):
        return vehicle_from_dict(spec, origin=str(spec.get("name") or "vehicle"))
    if spec in BUILTIN_VEHICLES:
        return builtin_vehicle(spec)
    data, text = read_json(spec, "vehicle file", ParameterError, with_text=True)
    try:
        return vehicle_from_dict(inline_device_files(data, Path(spec).parent, str(spec)), origin=str(spec))
    except ParameterError as exc:
        raise _with_line(exc, str(spec), text) from None


def vehicle_job_value(spec):
    """A vehicle as a job's value (JSON, hashed by content): a built-in name stays a name; a vehicle file
    becomes its mapping with its MR dampers' parameter files inline (after a check of the file, whose
    errors name their line); a mapping is returned as it is."""
    if isinstance(spec, str) and spec in BUILTIN_VEHICLES:
        return spec
    if isinstance(spec, (str, Path)):
        load_vehicle(spec)  # checked as a file, so that an error names the key's line
        return inline_device_files(read_json(spec, "vehicle file", ParameterError), Path(spec).parent, str(spec))
    return spec


def inline_device_files(data, base, origin: str = "vehicle", _where: str = "") -> object:
    """``data`` (a vehicle file's mapping) with each MR damper's parameter file (``device.parameters``, a
    path that is not a built-in set's name; a relative one is taken from ``base``, the folder of the file
    that names it) replaced by its content, so that the mapping stands alone (a Monte Carlo job's hash
    covers the damper). An unreadable file is a :class:`ParameterError` naming ``origin`` and the key."""
    if not isinstance(data, Mapping):
        return data
    out = dict(data)
    for key, value in data.items():
        where = f"{_where}{key}"
        if key == "device" and isinstance(value, Mapping) and isinstance(value.get("parameters"), str):
            name = value["parameters"]
            if name not in available_damper_parameter_sets():
                path = Path(name) if Path(name).is_absolute() else Path(base) / name
                try:
                    out[key] = {**value, "parameters": load_bouc_wen(path).to_dict()}
                except ParameterError as exc:
                    raise _keyed(f"{origin}: {where}.parameters: {exc}", f"{where}.parameters") from None
        elif isinstance(value, Mapping):
            out[key] = inline_device_files(value, base, origin, f"{where}.")
    return out


#: bound on the norm of a designed vehicle gain [plant units]: the vehicle plant's infimum is approached
#: only as the gain grows without bound (docs/interpretations.md V2)
VEHICLE_MAX_GAIN_NORM = 1e5


def vehicle_hinf_plant(model: VehicleModel, alpha: float = 4.0, beta: float = 10.0, k_lin=None,
                       road_corner: float = 0.2) -> dict:
    """The generalised plant of a vehicle for static-output-feedback H-infinity design.

    State ``x = [q, q', z_g]``: the road elevation under each tire is a state, ``z_g' = -w_c z_g + w``,
    driven by a road-velocity-like disturbance ``w`` per tire [m/s] (the paper's ``w = z_g'`` of Eq. 26,
    with a corner ``w_c = 2 pi road_corner`` [rad/s] below the ISO 8608 band, so that the road states are
    stable; with several tires the elevations must be states: a difference of elevations causes static
    pitch and roll, docs/interpretations.md V2). Control ``u``: the device forces [N], entering as
    ``-L^T u`` like the rubber's. Performance ``z``: the body's heave (and pitch, roll) accelerations,
    ``alpha`` times each suspension deflection and ``beta`` times each tire deflection. Measurements ``y``:
    (tire deflection, body velocity) at every corner, the sensors of
    :func:`msrubber.simulation.vehicle.vehicle_sensors`. The rubber's linearised stiffness ``k_lin``
    [N/m] per device (Eq. 30) is part of the design model's suspension, as in the quarter car's.
    """
    n, m, p = model.n_dof, model.n_devices, model.n_tires
    if k_lin is None:  # Eq. (30) for each corner's own device
        k_lin = [d.linear_stiffness(EQ30_MODULUS) for d in model.devices]
    k_lin = np.asarray(k_lin, dtype=float)
    K = model.K + sum(k * np.outer(ell, ell) for k, ell in zip(k_lin, model.L))
    Minv = np.linalg.inv(model.M)
    wc = 2 * np.pi * road_corner
    Kt = model.T.T @ np.diag(model.k_tire)
    A = np.block([[np.zeros((n, n)), np.eye(n), np.zeros((n, p))],
                  [-Minv @ K, -Minv @ model.C, Minv @ Kt],
                  [np.zeros((p, 2 * n)), -wc * np.eye(p)]])
    Bw = np.vstack([np.zeros((2 * n, p)), np.eye(p)])
    Bu = np.vstack([np.zeros((n, m)), -Minv @ model.L.T, np.zeros((p, m))])
    body = sorted(model.body_dofs.values())
    acc_rows = A[n:2 * n][body]
    Cz = np.vstack([acc_rows, alpha * np.hstack([model.L, np.zeros((m, n + p))]),
                    beta * np.hstack([model.T, np.zeros((p, n)), -np.eye(p)])])
    Dzu = np.vstack([Bu[n:2 * n][body], np.zeros((m + p, m))])
    rows = []
    for i in range(m):
        e = np.zeros(p)
        e[i] = -1.0
        rows += [np.hstack([model.T[i], np.zeros(n), e]), np.hstack([np.zeros(n), model.body_rows[i], np.zeros(p)])]
    return {"A": A, "Bw": Bw, "Bu": Bu, "Cz": Cz, "Dzw": np.zeros((Cz.shape[0], p)), "Dzu": Dzu, "Cy": np.array(rows),
            "Dyw": np.zeros((2 * m, p))}
