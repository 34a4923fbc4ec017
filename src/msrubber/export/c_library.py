"""The MS-rubber material, its inverse model and the field actuator as a dependency-free C99 library.

:func:`write_c_library` writes into a folder:

* ``msrubber_material.h`` and ``msrubber_material.c``: the library (shipped with the package, in
  ``msrubber/data/c``), written by hand after the compiled kernels of :mod:`msrubber.materials.kernels` and
  :mod:`msrubber.inverse.kernels`; fixed-size state in structs, no heap, no globals, ``double`` only;
* ``msrubber_params.h``: generated: the sizes (Maxwell elements, the robust method's grid), the solvers'
  constants taken from :mod:`msrubber.inverse.kernels` (the one definition), and the parameters as
  initialisers (``MSR_MATERIAL_INIT``, the time step, the field range, the actuator), with their
  provenance (the parameter set, its source, a digest of its values, the package version);
* ``example_main.c``: a 45-line program that steps the material and the inverse model along a strain
  file, the C API's example.

:func:`compile_library` compiles it with the system C compiler (``$CC``, else ``cc`` or ``gcc``) with
``-std=c99 -Wall -Wextra -Werror -O2 -ffp-contract=off`` (no fused multiply-add, so that each operation is
the Python kernels' own) and measures the code. A differential test holds the library to the Python
kernels (tests/unit/test_export_c.py).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import struct
import subprocess
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .. import __version__
from .._io import atomic_write_text, ensure_dir
from ..control.laws import LAWS, SENSORS, Law, LawConstants, corner_law
from ..exceptions import InputError, OutputError
from ..inverse import kernels as ik
from ..inverse.solver import InverseOptions
from ..materials.parameters import MSRubberParameters
from ..parameter_sets import wang2021
from ..schema import check
from ..simulation.mount import PREDICTORS
from ..vehicle.device import EQ30_MODULUS, WANG2021_DEVICE, MSRubberDevice

__all__ = ["CLibrary", "write_c_library", "compile_library", "find_c_compiler", "C_FLAGS", "LIBRARY_FILES",
           "C_SOURCES", "MountLaw", "exportable_laws"]

#: the library's own sources (package data)
LIBRARY_FILES = ("msrubber_material.h", "msrubber_material.c", "msrubber_mount.h", "msrubber_mount.c")
#: the sources that compile into objects
C_SOURCES = ("msrubber_material.c", "msrubber_mount.c")
#: the flags of every compilation (the issue's warnings as errors, and no contraction into FMA)
C_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off")
#: the friction and field law of one material evaluation, in floating-point operations (counted in
#: msrubber_material.c: field law 1 tanh + 9, friction update and Eq. (2) about 25, elastic 2)
_OPS_PER_EVALUATION = 37


def find_c_compiler() -> str | None:
    """``$CC`` if set, else ``cc`` or ``gcc`` on the PATH; None if there is none."""
    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc) or (cc if Path(cc).is_file() else None)
    return shutil.which("cc") or shutil.which("gcc")


@dataclass(frozen=True)
class CLibrary:
    """A written library: its folder and files, and its sizes.

    ``state_bytes``: ``sizeof(msr_state)``; ``worst_evaluations``: material evaluations of one inverse
    solve at most (the bound of the method's loops); ``worst_operations``: the floating-point operations
    that those evaluations and a step take, by the count of ``_OPS_PER_EVALUATION``; ``code_bytes``: the
    machine code of the compiled object (``.text``), None before :func:`compile_library`.
    """

    folder: Path
    files: tuple
    sources: dict  # file name -> text (compiled from a temporary copy: inside a command's transaction the
    #                files appear only when the command succeeds)
    n_maxwell: int
    n_grid: int
    method: str
    state_bytes: int
    worst_evaluations: int
    worst_operations: int
    code_bytes: int | None = None
    compiler: str | None = None
    mount_state_bytes: int | None = None  #: ``sizeof(msr_mount)``, the mount with its controller (compiled)

    def to_dict(self) -> dict:
        return {"folder": str(self.folder), "files": [str(f) for f in self.files], "n_maxwell": self.n_maxwell,
                "n_grid": self.n_grid, "method": self.method, "state_bytes": self.state_bytes,
                "mount_state_bytes": self.mount_state_bytes,
                "code_bytes": self.code_bytes, "worst_case_evaluations_per_step": self.worst_evaluations,
                "worst_case_operations_per_step": self.worst_operations, "compiler": self.compiler}


def _c(v: float) -> str:
    """A double as a C literal that reads back to the same double."""
    if not math.isfinite(v):
        raise InputError(f"{v!r} is not a finite number; the C library takes finite parameters only")
    r = repr(float(v))
    return r if any(ch in r for ch in ".en") else r + ".0"


def _worst_evaluations(method: str, n_grid: int, B_lo: float, B_hi: float, tol: float) -> int:
    """The bound of the solvers' loops: bisection 2 + log2((B_hi - B_lo)/tol); robust: the local cell (2),
    the grid, the golden-section search to tol (2 + its shrink steps from two grid cells) and Brent's cap."""
    span = max(B_hi - B_lo, tol)
    if method == "bisection":
        return 2 + max(0, math.ceil(math.log2(span / tol)))
    h = span / (max(n_grid, 2) - 1)
    golden = 2 + max(0, math.ceil(math.log(tol / (2.0 * h)) / math.log(ik.INVPHI)))
    return 2 + max(n_grid, 2) + golden + ik.BRENT_ITER


@dataclass(frozen=True)
class MountLaw:
    """The law of the exported mount: a strategy of the law table by name and the numbers it reads."""

    strategy: str = "passive-off"
    constants: LawConstants | None = None  #: default: the field range of the export and the published K
    force_mode: str = "linear+u"
    predictor: str = "newmark"  #: :data:`msrubber.simulation.mount.PREDICTORS`

    def arrays(self, opts: InverseOptions) -> tuple:
        """``(code, field [T], gain over SENSORS)`` (:func:`msrubber.control.laws.corner_law`)."""

        c = self.constants or LawConstants(float(opts.B_lower), float(opts.B_upper), wang2021.HINF_K)
        if c.gain is None:
            c = LawConstants(c.B_lower, c.B_upper, wang2021.HINF_K, c.c_sky, c.c_ground, c.hybrid_alpha,
                             c.passive_field, c.skyhook_field, c.lqr_gain)
        check("force_mode", self.force_mode)
        if self.predictor not in PREDICTORS:
            raise InputError(f"predictor = {self.predictor!r}; choose {' or '.join(PREDICTORS)}")
        try:
            return corner_law(self.strategy, c)
        except Exception as exc:  # noqa: BLE001 - the law table's own errors, named for the export
            raise InputError(f"strategy {self.strategy!r}: {exc}") from None


def exportable_laws() -> tuple:
    """The strategies that one device can run by itself (every law of the table but the whole-vehicle ones)."""

    return tuple(k for k, v in LAWS.items() if not (v.whole_vehicle or v.full_state))


def _law_block(law: MountLaw, opts: InverseOptions, device: MSRubberDevice) -> str:
    code, field, gain = law.arrays(opts)
    sensors = "\n".join(f"#define MSR_SENSOR_{n.upper().replace('-', '_')} {i}" for i, n in enumerate(SENSORS))
    codes = "\n".join(f"#define MSR_LAW_{c.name} {int(c)}" for c in Law)
    return f"""/* the measured outputs of a corner (msrubber.control.laws.SENSORS) */
#define MSR_N_SENSORS {len(SENSORS)}
{sensors}

/* the law codes (msrubber.control.laws.Law) */
{codes}

/* the law: msr_law law = MSR_LAW_INIT; the strategy {law.strategy!r} (code, constant or on field [T], gain on
 * the measured outputs [N per unit], the rubber's Eq. (30) stiffness [N/m], 1 for the force law linear+u),
 * and the inverse model's deflection predictor (0 Newmark's, 1 without the acceleration) */
#define MSR_STRATEGY "{law.strategy}"
#define MSR_LAW_INIT {{ {int(code)}, {_c(field)}, {{ {", ".join(_c(g) for g in gain)} }}, \
    {_c(device.linear_stiffness(EQ30_MODULUS))}, {1 if law.force_mode == "linear+u" else 0} }}
#define MSR_PREDICTOR {PREDICTORS.index(law.predictor)}
"""


def _params_header(params: MSRubberParameters, origin: str, *, dt: float, exact: bool, method: str,
                   opts: InverseOptions, tau_b: float, slew: float, device: MSRubberDevice,
                   law: MountLaw | None = None) -> str:
    n = len(params.G)
    values = params.to_dict()
    values.pop("calibration", None)
    digest = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:16]
    p = [params.mu_e0, params.tau_fmax0, params.gamma_half0, params.B_s, params.delta1, params.delta2, params.delta3]
    G = list(params.G) or [0.0]
    eta = list(params.eta) or [1.0]
    source = re.sub(r"[^\x20-\x7e]", "?", params.source or "no source given").replace("*/", "* /")
    origin = re.sub(r"[^\x20-\x7e]", "?", origin).replace("*/", "* /")
    device_note = (f": {device.layers} layers in {device.stacks} stacks of {device.layer_thickness:g} m x "
                   f"{device.layer_area:g} m^2")
    return f"""/*
 * Generated by msrubber {__version__} (msrubber export c): do not edit; export again instead.
 * Parameters: {origin}
 * Their source: {source}
 * Digest of the parameter values (SHA-256 of their JSON, first 16 hex digits): {digest}
 * Units: Pa, T, s; strain [-].
 */
#ifndef MSRUBBER_PARAMS_H
#define MSRUBBER_PARAMS_H

/* sizes */
#define MSR_N_MAXWELL {n}
#define MSR_N_GRID {max(opts.n_grid, 2)}

/* the solvers' constants (msrubber.inverse.kernels) */
#define MSR_INVPHI {_c(ik.INVPHI)}
#define MSR_ROOT_RTOL {_c(ik.ROOT_RTOL)}
#define MSR_REACH_RTOL {_c(ik.REACH_RTOL)}
#define MSR_KINK_RTOL {_c(ik.KINK_RTOL)}
#define MSR_GOLDEN_RTOL {_c(ik.GOLDEN_RTOL)}
#define MSR_GOLDEN_BOUND_RTOL {_c(ik.GOLDEN_BOUND_RTOL)}
#define MSR_BRENT_EPS {_c(ik.BRENT_EPS)}
#define MSR_BRENT_ITER {int(ik.BRENT_ITER)}

/* the material: msr_material m = MSR_MATERIAL_INIT; */
#define MSR_MATERIAL_INIT {{ {{ {", ".join(_c(v) for v in p)} }}, {{ {", ".join(_c(v) for v in G)} }}, \\
    {{ {", ".join(_c(v) for v in eta)} }} }}

/* the device: msr_device d = MSR_DEVICE_INIT; (strain per deflection [1/m], force per stress [m^2],
 * parallel stiffness [N/m], damping [N s/m]){device_note} */
#define MSR_DEVICE_INIT {{ {_c(device.strain_per_deflection)}, {_c(device.force_per_stress)}, {_c(device.parallel_stiffness)}, {_c(device.damping)} }}

/* the run: time step [s], Maxwell update (1 exact, 0 the paper's Eq. (6)), inverse method (0 bisection,
 * 1 robust), field range [T] and tolerance [T], actuator lag [s] and slew limit [T/s] (0: none) */
#define MSR_DT {_c(dt)}
#define MSR_EXACT {1 if exact else 0}
#define MSR_METHOD {0 if method == "bisection" else 1}
#define MSR_B_LOWER {_c(opts.B_lower)}
#define MSR_B_UPPER {_c(opts.B_upper)}
#define MSR_TOL {_c(opts.tol)}
#define MSR_TAU_B {_c(tau_b)}
#define MSR_SLEW {_c(slew)}

{_law_block(law or MountLaw(), opts, device)}
#endif
"""


_EXAMPLE = """/* Steps the material and the inverse model along a strain file: one line per sample, "strain
 * target_stress" (Pa). Prints the field that the inverse model chose, the applied field after the
 * actuator and the stress. Build: cc -std=c99 -O2 -ffp-contract=off example_main.c msrubber_material.c -lm */
#include <stdio.h>

#include "msrubber_material.h"

int main(int argc, char **argv)
{
    msr_material m = MSR_MATERIAL_INIT;
    msr_coeffs c;
    msr_state s, next;
    msr_actuator act;
    msr_grid_table table;
    double gamma, target, B_prev = -1.0;
    FILE *f = argc > 1 ? fopen(argv[1], "r") : stdin;
    if (f == NULL) {
        fprintf(stderr, "cannot open %s\\n", argv[1]);
        return 2;
    }
    msr_maxwell_coefficients(&m, MSR_DT, MSR_EXACT, &c);
    msr_grid_table_init(&table, &m, MSR_B_LOWER, MSR_B_UPPER);
    msr_state_init(&s, 0.0);
    msr_actuator_init(&act, MSR_TAU_B, MSR_SLEW, MSR_DT, MSR_B_LOWER);
    while (fscanf(f, "%lf %lf", &gamma, &target) == 2) {
        msr_inverse_result r = msr_inverse(MSR_METHOD, &m, &c, &table, &s, gamma, target, MSR_B_LOWER,
                                           MSR_B_UPPER, MSR_TOL, B_prev);
        double B = msr_actuator_step(&act, r.field);
        double stress = msr_step(&m, &c, &s, gamma, B, &next, NULL);
        printf("%.17g %.17g %.17g %d\\n", r.field, B, stress, r.saturated);
        s = next;
        B_prev = B;
    }
    if (f != stdin) {
        fclose(f);
    }
    return 0;
}
"""


_MOUNT_EXAMPLE = """/* Steps the mount and its controller along a deflection file: one line per sample, "deflection rate
 * suspension_deflection tire_deflection body_velocity wheel_velocity" (m, m/s), the first line the start
 * at rest. Prints "force rubber_force field desired_force saturated" per step (N, N, T, N).
 * Build: cc -std=c99 -O2 -ffp-contract=off mount_main.c msrubber_mount.c msrubber_material.c -lm */
#include <stdio.h>

#include "msrubber_mount.h"

int main(int argc, char **argv)
{
    msr_material m = MSR_MATERIAL_INIT;
    msr_device d = MSR_DEVICE_INIT;
    msr_law law = MSR_LAW_INIT;
    msr_mount mount, next;
    double x, v, y[MSR_N_SENSORS];
    FILE *f = argc > 1 ? fopen(argv[1], "r") : stdin;
    if (f == NULL || fscanf(f, "%lf %lf %lf %lf %lf %lf", &x, &v, &y[0], &y[1], &y[2], &y[3]) != 6) {
        fprintf(stderr, "cannot read the first sample of %s\\n", argc > 1 ? argv[1] : "stdin");
        return 2;
    }
    msr_mount_init(&mount, &m, &d, &law, MSR_DT, MSR_EXACT, MSR_METHOD, MSR_B_LOWER, MSR_B_UPPER, MSR_TOL,
                   MSR_TAU_B, MSR_SLEW, MSR_PREDICTOR, x, v, y);
    while (fscanf(f, "%lf %lf %lf %lf %lf %lf", &x, &v, &y[0], &y[1], &y[2], &y[3]) == 6) {
        msr_mount_output o = msr_mount_step(&mount, MSR_DT, x, v, y, &next);
        printf("%.17g %.17g %.17g %.17g %d\\n", o.force, o.rubber_force, o.field, o.desired_force, o.saturated);
        mount = next;
    }
    return 0;
}
"""


def write_c_library(params: MSRubberParameters, folder, *, origin: str = "", dt: float = 1e-3, exact: bool = True,
                    method: str = "robust", inverse: InverseOptions | None = None, tau_b: float = 0.0,
                    slew: float = 0.0, device: MSRubberDevice | None = None, law: MountLaw | None = None) -> CLibrary:
    """Write the C library for ``params`` into ``folder`` (see the module docstring; None: the sources in
    memory only, :attr:`CLibrary.sources`).

    Parameters
    ----------
    params : MSRubberParameters
        A Maxwell parameter set (the fractional element has no C code).
    origin : str
        Where the parameters came from (a file or a set name), for the header's provenance.
    dt : float
        Time step of the generated ``MSR_DT`` [s].
    exact : bool
        The Maxwell update (``True``: exact for linear strain; ``False``: the paper's Eq. (6)).
    method : {"robust", "bisection"}
        The inverse model of ``MSR_METHOD``.
    inverse : InverseOptions
        Field range, tolerance and grid.
    tau_b, slew : float
        The actuator's lag [s] and slew limit [T/s] (0: none).
    device : MSRubberDevice
        The device of ``MSR_DEVICE_INIT`` (default: the paper's, Sec. 4.1).
    law : MountLaw
        The controller of ``MSR_LAW_INIT`` (default: passive-off), generated from the law table.
    """
    if not isinstance(params, MSRubberParameters):
        raise InputError(f"params must be MSRubberParameters, got {type(params).__name__}")
    if not params.G:
        raise InputError("the C library needs a Maxwell parameter set (G1.., eta1..); a fractional set has no C code")
    check("inverse_method", method, key="method")
    for name, v, low in (("dt", dt, 0.0), ("tau_b", tau_b, None), ("slew", slew, None)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if low is not None else v >= 0)):
            raise InputError(f"{name} = {v!r} must be a finite number {'> 0' if low is not None else '>= 0'}")
    opts = inverse or InverseOptions()
    if folder is None:  # the sources only (msrubber.export.fmu puts them into the FMU)
        out = None
    else:
        out = ensure_dir(folder)
    src = resources.files("msrubber").joinpath("data/c")
    sources = {name: src.joinpath(name).read_text(encoding="utf-8") for name in LIBRARY_FILES}
    sources["msrubber_params.h"] = _params_header(params, origin or params.source, dt=dt, exact=exact, method=method,
                                                  opts=opts, tau_b=tau_b, slew=slew, device=device or WANG2021_DEVICE,
                                                  law=law)
    sources["example_main.c"] = _EXAMPLE
    sources["mount_main.c"] = _MOUNT_EXAMPLE
    if out is not None:
        for name, text in sources.items():
            atomic_write_text(out / name, text)
    files = [out / name for name in sources] if out is not None else list(sources)
    worst = _worst_evaluations(method, opts.n_grid, opts.B_lower, opts.B_upper, opts.tol)
    n = len(params.G)
    return CLibrary(out, tuple(files), sources, n, max(opts.n_grid, 2), method, state_bytes=8 * (5 + n),
                    worst_evaluations=worst, worst_operations=worst * _OPS_PER_EVALUATION + 2 * _OPS_PER_EVALUATION
                    + 4 * n)


def _text_bytes(obj: Path) -> int:
    """The size of the ``.text`` sections of an ELF object (a minimal reader of the section headers),
    else the object file's size."""
    data = obj.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2:  # not a 64-bit ELF object
        return len(data)

    little = data[5] == 1
    e = "<" if little else ">"
    shoff, = struct.unpack_from(e + "Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from(e + "HHH", data, 0x3A)
    def section(i):
        return struct.unpack_from(e + "IIQQQQIIQQ", data, shoff + i * shentsize)
    names_off = section(shstrndx)[4]
    total = 0
    for i in range(shnum):
        name_idx, _, _, _, _, size, *_ = section(i)
        end = data.index(b"\0", names_off + name_idx)
        if data[names_off + name_idx:end].startswith(b".text"):
            total += size
    return total


def compile_library(lib: CLibrary, compiler: str | None = None, extra_flags: tuple = ()) -> CLibrary:
    """Compile the library's ``msrubber_material.c`` into an object with :data:`C_FLAGS` (a check that it
    builds cleanly) and measure its machine code.

    Raises
    ------
    OutputError
        If no C compiler is found, or the compilation fails (its first line of output).
    """
    cc = compiler or find_c_compiler()
    if cc is None:
        raise OutputError("no C compiler found (set CC, or install gcc); the sources are not compiled")
    with tempfile.TemporaryDirectory() as d:
        for name, text in lib.sources.items():
            (Path(d) / name).write_text(text, encoding="utf-8")
        size = 0
        for name in C_SOURCES:
            obj = Path(d) / name.replace(".c", ".o")
            r = subprocess.run([cc, *C_FLAGS, *extra_flags, "-c", str(Path(d) / name), "-o", str(obj)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                first = (r.stderr or r.stdout).strip().splitlines()
                raise OutputError(f"{cc} failed to compile {name}: {first[0] if first else 'no message'}")
            size += _text_bytes(obj)
        # the mount's state: the size of its struct, by the compiler itself
        (Path(d) / "sizes.c").write_text('#include <stdio.h>\n#include "msrubber_mount.h"\nint main(void)\n{\n'
                                         '    printf("%lu\\n", (unsigned long)sizeof(msr_mount));\n    return 0;\n}\n')
        exe = Path(d) / "sizes"
        r = subprocess.run([cc, *C_FLAGS, str(Path(d) / "sizes.c"), "-o", str(exe)], capture_output=True, text=True)
        mount_bytes = None
        if r.returncode == 0:
            run = subprocess.run([str(exe)], capture_output=True, text=True)
            mount_bytes = int(run.stdout.strip()) if run.returncode == 0 and run.stdout.strip().isdigit() else None
    return CLibrary(lib.folder, lib.files, lib.sources, lib.n_maxwell, lib.n_grid, lib.method, lib.state_bytes,
                    lib.worst_evaluations, lib.worst_operations, code_bytes=size, compiler=cc,
                    mount_state_bytes=mount_bytes)
