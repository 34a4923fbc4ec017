"""The mount and its controller as an FMI 2.0 co-simulation FMU (``msrubber export fmu``).

:func:`write_fmu` builds, from the C library (:mod:`msrubber.export.c_library`) and the FMI wrapper
``msrubber_fmi2.c``, a ``.fmu`` archive with

* ``modelDescription.xml``: the variables of :data:`VARIABLES` (their units, descriptions, start values
  and roles) and the capabilities (variable communication step, getting and setting and serialising the
  FMU state);
* ``sources/``: every C file, so that a host on another platform compiles it (a source FMU);
* ``binaries/linux64/msrubber_mount.so``: built with the system C compiler (unless ``compile=False``).

The value references and start values that the C code reads are generated from the same table
(``msrubber_fmu_vars.h``), so the description and the code cannot disagree. Step semantics: see
``msrubber_fmi2.c`` and the guide ("Using the device in your own vehicle model").
"""

from __future__ import annotations

import hashlib
import io
import math
import subprocess
import tempfile
import time
import uuid
import zipfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from xml.sax.saxutils import escape

from .. import __version__
from .._io import atomic_path
from ..exceptions import InputError, OutputError
from ..inverse.solver import InverseOptions
from ..materials.parameters import MSRubberParameters
from ..vehicle.device import EQ30_MODULUS, WANG2021_DEVICE, MSRubberDevice
from .c_library import C_FLAGS, LIBRARY_FILES, MountLaw, _c, find_c_compiler, write_c_library

__all__ = ["Variable", "VARIABLES", "FMU", "write_fmu", "MODEL_IDENTIFIER"]

MODEL_IDENTIFIER = "msrubber_mount"
_FMI_FILES = ("msrubber_fmi2.h", "msrubber_fmi2.c")


@dataclass(frozen=True)
class Variable:
    """One FMU variable: its name, FMI type, role, unit and description; ``start`` names what its start
    value is (a key of :func:`_starts`)."""

    name: str
    type: str  # Real, Integer, Boolean
    role: str  # input, output, fixed, tunable
    unit: str
    description: str


#: the FMU's variables in the order of their value references within each type
VARIABLES = (
    Variable("deflection", "Real", "input", "m", "the device's deflection at the end of the step: body point minus "
             "wheel from the static position (msrubber's suspension deflection)"),
    Variable("deflection_velocity", "Real", "input", "m/s", "the deflection's rate at the end of the step"),
    Variable("body_velocity", "Real", "input", "m/s", "the body's vertical velocity above the device"),
    Variable("wheel_velocity", "Real", "input", "m/s", "the wheel's vertical velocity"),
    Variable("tire_deflection", "Real", "input", "m", "the tire's deflection (wheel minus road)"),
    Variable("force", "Real", "output", "N", "the device's force on the body: the rubber, the parallel spring and "
             "the damper (the sign of msrubber simulate's rubber_force_N: positive resists the deflection)"),
    Variable("field", "Real", "output", "T", "the applied magnetic field"),
    Variable("desired_force", "Real", "output", "N", "the desired rubber force of the law (NaN for a law without "
             "one)"),
    Variable("rubber_force", "Real", "output", "N", "the MS rubber's force alone"),
    Variable("layer_thickness", "Real", "fixed", "m", "thickness of one MS-rubber layer"),
    Variable("layer_area", "Real", "fixed", "m2", "sheared area of one layer"),
    Variable("parallel_stiffness", "Real", "fixed", "N/m", "the linear spring in parallel"),
    Variable("damping", "Real", "fixed", "N.s/m", "the viscous damper in parallel"),
    Variable("B_lower", "Real", "fixed", "T", "the bottom of the field range"),
    Variable("B_upper", "Real", "fixed", "T", "the top of the field range"),
    Variable("tau_b", "Real", "fixed", "s", "the field actuator's first-order lag (0: none)"),
    Variable("slew_rate", "Real", "fixed", "T/s", "the field actuator's slew limit (0: none)"),
    Variable("law_field", "Real", "tunable", "T", "the constant field (law 0) or the on field (law 1)"),
    Variable("gain_suspension_deflection", "Real", "tunable", "N/m", "desired force per suspension deflection"),
    Variable("gain_tire_deflection", "Real", "tunable", "N/m", "desired force per tire deflection"),
    Variable("gain_body_velocity", "Real", "tunable", "N.s/m", "desired force per body velocity"),
    Variable("gain_wheel_velocity", "Real", "tunable", "N.s/m", "desired force per wheel velocity"),
    Variable("k_lin", "Real", "tunable", "N/m", "the rubber's linear stiffness added to the desired force "
             "(force law linear+u, Eq. 30)"),
    Variable("layers", "Integer", "fixed", "", "MS-rubber layers in all (a multiple of stacks)"),
    Variable("stacks", "Integer", "fixed", "", "parallel stacks of layers"),
    Variable("law", "Integer", "fixed", "", "0 constant field, 1 on-off skyhook, 2 desired force through the "
             "inverse model"),
    Variable("linear_plus_u", "Integer", "fixed", "", "1: the desired force is k_lin times the predicted "
             "deflection plus the law's u; 0: u alone"),
    Variable("predictor", "Integer", "fixed", "", "the inverse model's deflection: 0 predicted with Newmark's "
             "acceleration (msrubber's engine), 1 without it (for masters whose rates do not follow Newmark)"),
    Variable("inverse_method", "Integer", "fixed", "", "0 the paper's bisection, 1 the robust method"),
    Variable("saturated", "Boolean", "output", "", "the inverse model could not reach the desired force in the "
             "field range"),
)
_ROLES = ("input", "output", "fixed", "tunable")
_UNITS = {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "N": {"kg": 1, "m": 1, "s": -2}, "T": {"kg": 1, "s": -2, "A": -1},
          "m2": {"m": 2}, "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1}, "s": {"s": 1},
          "T/s": {"kg": 1, "s": -3, "A": -1}}


def _by_type(t: str) -> list:
    return [v for v in VARIABLES if v.type == t]


def _vr(v: Variable) -> int:
    return _by_type(v.type).index(v)


def _starts(device: MSRubberDevice, law: MountLaw, opts: InverseOptions, tau_b: float, slew: float,
            method: str) -> dict:
    code, field, gain = law.arrays(opts)
    return {"deflection": 0.0, "deflection_velocity": 0.0, "body_velocity": 0.0, "wheel_velocity": 0.0,
            "tire_deflection": 0.0, "force": 0.0, "field": 0.0, "desired_force": 0.0, "rubber_force": 0.0,
            "layer_thickness": device.layer_thickness, "layer_area": device.layer_area,
            "parallel_stiffness": device.parallel_stiffness, "damping": device.damping,
            "B_lower": float(opts.B_lower), "B_upper": float(opts.B_upper), "tau_b": tau_b, "slew_rate": slew,
            "law_field": field, "gain_suspension_deflection": gain[0], "gain_tire_deflection": gain[1],
            "gain_body_velocity": gain[2], "gain_wheel_velocity": gain[3],
            "k_lin": device.linear_stiffness(EQ30_MODULUS), "layers": device.layers, "stacks": device.stacks,
            "law": int(code), "linear_plus_u": 1 if law.force_mode == "linear+u" else 0,
            "predictor": ("newmark", "rate").index(law.predictor), "inverse_method": 0 if method == "bisection" else 1,
            "saturated": 0}


def _vars_header(starts: dict, guid: str) -> str:
    lines = [f"/* Generated by msrubber {__version__} (msrubber export fmu) from msrubber.export.fmu.VARIABLES: do not "
             "edit. */", "#ifndef MSRUBBER_FMU_VARS_H", "#define MSRUBBER_FMU_VARS_H", "",
             f'#define MSR_FMU_GUID "{guid}"']
    for i, r in enumerate(_ROLES):
        lines.append(f"#define MSR_ROLE_{r.upper()} {i}")
    for t in ("Real", "Integer", "Boolean"):
        vs = _by_type(t)
        lines.append(f"#define MSR_N_{t.upper()}S {len(vs)}")
        lines += [f"#define MSR_VR_{v.name.upper()} {_vr(v)}" for v in vs]
    lines.append("#define MSR_REAL_ROLES { " + ", ".join(f"MSR_ROLE_{v.role.upper()}" for v in _by_type("Real"))
                 + " }")
    assigns = []
    for v in VARIABLES:
        arr = {"Real": "r", "Integer": "i", "Boolean": "b"}[v.type]
        val = _c(float(starts[v.name])) if v.type == "Real" else str(int(starts[v.name]))
        assigns.append(f"(({arr})[MSR_VR_{v.name.upper()}] = {val})")
    lines.append("#define MSR_FMU_START(r, i, b) do { " + "; ".join(assigns) + "; } while (0)")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _model_description(starts: dict, guid: str, origin: str, strategy: str, sources: list) -> str:
    def base_unit(base: dict) -> str:
        return " ".join(f'{k}="{e}"' for k, e in base.items())

    units = "\n".join(f'    <Unit name="{escape(u)}"><BaseUnit {base_unit(base)}/></Unit>' for u, base in _UNITS.items())
    rows, outputs = [], []
    for index, v in enumerate(VARIABLES, start=1):
        causality = {"input": "input", "output": "output", "fixed": "parameter", "tunable": "parameter"}[v.role]
        variability = {"input": "continuous", "output": "continuous", "fixed": "fixed", "tunable": "tunable"}[v.role]
        if v.type != "Real" and v.role in ("input", "output"):
            variability = "discrete"
        initial = {"input": "", "output": ' initial="calculated"', "fixed": ' initial="exact"',
                   "tunable": ' initial="exact"'}[v.role]
        if v.role == "output":
            outputs.append(index)
        attrs = f' unit="{escape(v.unit)}"' if v.unit else ""
        start = ""
        if v.role != "output":
            val = starts[v.name]
            start = f' start="{_c(float(val)) if v.type == "Real" else int(val)}"'
        rows.append(f'    <ScalarVariable name="{v.name}" valueReference="{_vr(v)}" causality="{causality}" '
                    f'variability="{variability}"{initial} description="{escape(v.description)}">\n'
                    f'      <{v.type}{attrs}{start}/>\n    </ScalarVariable>')
    files = "\n".join(f'        <File name="{f}"/>' for f in sources)
    outs = "\n".join(f'      <Unknown index="{i}"/>' for i in outputs)
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" guid="{guid}"
    description="{escape(f'MS-rubber mount (Wang et al. 2021) with its {strategy} controller; parameters: {origin}')}"
    generationTool="msrubber {__version__}" generationDateAndTime="{stamp}" variableNamingConvention="flat"
    numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="false"
      canInterpolateInputs="false" maxOutputDerivativeOrder="0" providesDirectionalDerivative="false">
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
{units}
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stepSize="{_c(float(starts['_dt']))}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outs}
    </Outputs>
    <InitialUnknowns>
{outs}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


@dataclass(frozen=True)
class FMU:
    """A written FMU: its path, GUID, whether it has a binary, and its sources' sizes."""

    path: Path
    guid: str
    binary: str | None
    compiler: str | None
    strategy: str

    def to_dict(self) -> dict:
        return {"fmu": str(self.path), "guid": self.guid, "binary": self.binary, "compiler": self.compiler,
                "strategy": self.strategy, "fmi_version": "2.0", "model_identifier": MODEL_IDENTIFIER}


def write_fmu(params: MSRubberParameters, path, *, origin: str = "", dt: float = 1e-3, exact: bool = True,
              method: str = "robust", inverse: InverseOptions | None = None, tau_b: float = 0.0, slew: float = 0.0,
              device: MSRubberDevice | None = None, law: MountLaw | None = None, compile: bool = True,
              compiler: str | None = None) -> FMU:
    """Write the FMU of the mount and its controller to ``path`` (a ``.fmu`` file, written atomically).

    The arguments are :func:`~msrubber.export.c_library.write_c_library`'s; ``dt`` [s] is the default
    communication step (any step works: the coefficients follow it). ``compile=False`` writes a source-only
    FMU. Raises :class:`OutputError` without a C compiler or if the build fails.
    """
    law = law or MountLaw()
    device = device or WANG2021_DEVICE
    opts = inverse or InverseOptions()
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt = {dt!r} s must be a finite number > 0")
    cc = (compiler or find_c_compiler()) if compile else None
    if compile and cc is None:
        raise OutputError("no C compiler found (set CC, or install gcc); export a source FMU with --no-compile")
    with tempfile.TemporaryDirectory() as d:
        lib = write_c_library(params, None, origin=origin, dt=dt, exact=exact, method=method,
                              inverse=opts, tau_b=tau_b, slew=slew, device=device, law=law)
        starts = _starts(device, law, opts, tau_b, slew, method)
        src = resources.files("msrubber").joinpath("data/c")
        sources = {name: lib.sources[name] for name in (*LIBRARY_FILES, "msrubber_params.h")}
        sources.update({name: src.joinpath(name).read_text(encoding="utf-8") for name in _FMI_FILES})
        digest = hashlib.sha256("".join(sources[k] for k in sorted(sources)).encode()
                                + repr(sorted(starts.items())).encode()).hexdigest()
        guid = "{" + str(uuid.UUID(digest[:32])) + "}"
        sources["msrubber_fmu_vars.h"] = _vars_header(starts, guid)
        c_files = ["msrubber_fmi2.c", "msrubber_mount.c", "msrubber_material.c"]
        xml = _model_description({**starts, "_dt": dt}, guid, origin or params.source, law.strategy, c_files)
        binary = None
        if compile:
            build = Path(d) / "build"
            build.mkdir()
            for name, text in sources.items():
                (build / name).write_text(text, encoding="utf-8")
            so = build / f"{MODEL_IDENTIFIER}.so"
            r = subprocess.run([cc, *C_FLAGS, "-shared", "-fPIC", "-fvisibility=hidden",
                                *[str(build / f) for f in c_files], "-o", str(so), "-lm"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                first = (r.stderr or r.stdout).strip().splitlines()
                raise OutputError(f"{cc} failed to build the FMU: {first[0] if first else 'no message'}")
            binary = so.read_bytes()
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            for name in sorted(sources):
                z.writestr(f"sources/{name}", sources[name])
            if binary is not None:
                z.writestr(f"binaries/linux64/{MODEL_IDENTIFIER}.so", binary)
    target = Path(path)
    if target.suffix != ".fmu":
        raise InputError(f"--out {str(target)!r}: an FMU's file name ends in .fmu")
    with atomic_path(target) as tmp:
        Path(tmp).write_bytes(buf.getvalue())
    return FMU(target, guid, f"binaries/linux64/{MODEL_IDENTIFIER}.so" if binary is not None else None, cc,
               law.strategy)
