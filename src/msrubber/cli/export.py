"""``msrubber export c`` and ``export fmu``: the device and its controller in the user's own tools."""

from __future__ import annotations

import math

import click

from ..parameter_sets import wang2021
from ._base import (
    FORCE_MODE, SLEW_RATE, TAU_B, TIME_STEP, LawChoice, _emit_json, _gain, _inverse_model_options, _inverse_options,
    _load_params, _ms_rubber_device, _out_dir, _out_file, cli,
)


@cli.group()
def export():
    """The device in your own tools: `export c` writes the material, its inverse model, the field actuator
    and the mount with its controller as a dependency-free C99 library; `export fmu` writes the mount and
    its controller as an FMI 2.0 co-simulation FMU (guide: "Using the device in your own vehicle model")."""


_CONSTANT_NAMES = ("c_sky", "c_ground", "hybrid_alpha", "passive_field", "skyhook_field")


def _constants_option(ctx, param, value):
    """``NAME=VALUE`` pairs of the laws' constants (:class:`msrubber.control.laws.LawConstants`)."""
    out = {}
    for item in value:
        name, sep, num = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in _CONSTANT_NAMES:
            raise click.BadParameter(f"{item!r}: give NAME=VALUE with NAME one of {', '.join(_CONSTANT_NAMES)}",
                                     param_hint="--constant")
        try:
            v = float(num)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise click.BadParameter(f"{item!r}: {num!r} is not a finite number", param_hint="--constant")
        out[name] = v
    return out


def _export_law_options(f):
    """The controller of an exported mount: a strategy of the law table with its gain and constants."""
    f = click.option("--predictor", type=click.Choice(["newmark", "rate"]), default="newmark", show_default=True,
                     help="The inverse model's predicted deflection: with Newmark's acceleration (msrubber's "
                          "engine), or without it (a host whose rates do not follow Newmark's relations).")(f)
    f = click.option("--force-mode", type=FORCE_MODE, default="linear+u", show_default=True,
                     help="Desired-force laws: the rubber supplies 8000 N/m * deflection + u, or u alone (docs S3).")(f)
    f = click.option("--constant", "constants", multiple=True, callback=_constants_option, metavar="NAME=VALUE",
                     help=f"A constant of the law ({', '.join(_CONSTANT_NAMES)}; [N s/m], [-], [T]); repeatable.")(f)
    f = click.option("--gain", default="paper", show_default=True, metavar="paper|design|lmi|K1,K2",
                     help="hinf: the gain on (tire deflection, body velocity): the published K, our design, our LMI "
                          "gain, or two numbers [N/m, N s/m].")(f)
    f = click.option("--strategy", type=LawChoice(), default="passive-off", show_default=True,
                     help="The controller: any strategy of one device (not active or lqr, which act on a whole "
                          "car).")(f)
    return f


def _export_step_options(f):
    """The exported material's update and the field actuator (export c and export fmu)."""
    f = click.option("--slew-rate", type=SLEW_RATE, default=0.0, show_default=True,
                     help="Actuator slew limit [T/s] (0: none).")(f)
    f = click.option("--tau-b", "tau_b", type=TAU_B, default=0.0, show_default=True,
                     help="Actuator lag [s] (0: none).")(f)
    return click.option("--maxwell-update", type=click.Choice(["exact", "paper"]), default="exact", show_default=True,
                        help="exact: exact for linear strain over a step; paper: Eq. (6) as printed.")(f)


def _mount_law(strategy, gain, constants, force_mode, predictor, opts, seed=0):
    from ..control.laws import LawConstants
    from ..export.c_library import MountLaw

    K = _gain(gain, seed) if strategy == "hinf" else wang2021.HINF_K
    c = LawConstants(float(opts.B_lower), float(opts.B_upper), tuple(K), **constants)
    law = MountLaw(strategy, c, force_mode, predictor)
    law.arrays(opts)  # an unknown or whole-vehicle strategy is refused now
    return law


@export.command("c")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, required=True,
              help="Folder for msrubber_material.h/.c, msrubber_mount.h/.c, the generated msrubber_params.h and the "
                   "examples example_main.c and mount_main.c.")
@click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step of MSR_DT [s].")
@_export_step_options
@click.option("--device", "device_file", type=click.Path(dir_okay=False), default=None,
              help="The device of MSR_DEVICE_INIT: a JSON object with the device keys (a vehicle file's device), or "
                   "a quarter-car vehicle file. Default: the paper's (Sec. 4.1).")
@click.option("--no-compile", is_flag=True, help="Write the sources only (no compiler needed; no code size).")
@click.option("--json", "as_json", is_flag=True,
              help="Print {folder, files, n_maxwell, n_grid, method, state_bytes, mount_state_bytes, code_bytes, "
                   "worst_case_evaluations_per_step, worst_case_operations_per_step, compiler}.")
@_export_law_options
@_inverse_model_options
def export_c(params, out_dir, dt, maxwell_update, tau_b, slew_rate, device_file, no_compile, as_json, method, b_lower,
             b_upper, tol, n_grid, strategy, gain, constants, force_mode, predictor):
    """Write the C99 library of the material, the inverse model, the actuator and the mount with its
    controller (--strategy), with the parameters in a generated header; compile it with the system C
    compiler (-std=c99 -Wall -Wextra -Werror -O2) and print its sizes."""
    from pathlib import Path

    from ..export.c_library import compile_library, find_c_compiler, write_c_library

    material = _load_params(params, "maxwell")
    device = _ms_rubber_device(device_file, "export c writes the MS-rubber device (the MR damper's C code is not "
                                            "written yet)")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    if not no_compile and find_c_compiler() is None:
        raise click.UsageError("no C compiler found (set CC, or install gcc); give --no-compile to write the "
                               "sources only")
    origin = params or "wang2021-round3"
    law = _mount_law(strategy, gain, constants, force_mode, predictor, opts)
    lib = write_c_library(material, Path(out_dir), origin=origin, dt=dt, exact=maxwell_update == "exact",
                          method=method, inverse=opts, tau_b=tau_b, slew=slew_rate, device=device, law=law)
    if not no_compile:
        lib = compile_library(lib)
    if as_json:
        _emit_json(lib.to_dict())
        return
    click.echo(f"wrote {', '.join(Path(f).name for f in lib.files)} in {lib.folder}")
    mount = lib.mount_state_bytes if lib.mount_state_bytes is not None else "-"
    code = lib.code_bytes if lib.code_bytes is not None else "-"
    click.echo(f"state {lib.state_bytes} bytes (the mount with its controller {mount}); code {code} bytes"
               f"{' (' + lib.compiler + ')' if lib.compiler else ''}; worst case per step "
               f"{lib.worst_evaluations} material evaluations, about {lib.worst_operations} floating-point operations "
               f"({lib.method} inverse, {lib.n_grid}-point grid)")


@export.command("fmu")
@click.option("--out", "out_file", type=click.Path(dir_okay=False), callback=_out_file, required=True,
              metavar="FILE.fmu", help="The FMU (an FMI 2.0 co-simulation archive; its name ends in .fmu).")
@click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True,
              help="Default communication step [s] (any step works).")
@_export_step_options
@click.option("--device", "device_file", type=click.Path(dir_okay=False), default=None,
              help="The device (its geometry becomes the FMU's parameters): a JSON object with the device keys, "
                   "or a quarter-car vehicle file. Default: the paper's (Sec. 4.1).")
@click.option("--no-compile", is_flag=True, help="A source FMU only (no binary; no compiler needed).")
@click.option("--json", "as_json", is_flag=True,
              help="Print {fmu, guid, binary, compiler, strategy, fmi_version, model_identifier}.")
@_export_law_options
@_inverse_model_options
def export_fmu(params, out_file, dt, maxwell_update, tau_b, slew_rate, device_file, no_compile, as_json, method,
               b_lower, b_upper, tol, n_grid, strategy, gain, constants, force_mode, predictor):
    """Write the mount and its controller as an FMI 2.0 co-simulation FMU, with its C sources inside and the
    Linux x86-64 binary (guide: "Using the device in your own vehicle model"). Inputs: deflection,
    deflection_velocity, body_velocity, wheel_velocity, tire_deflection; outputs: force, field,
    desired_force, rubber_force, saturated."""
    from pathlib import Path

    from ..export.c_library import find_c_compiler
    from ..export.fmu import write_fmu

    material = _load_params(params, "maxwell")
    device = _ms_rubber_device(device_file, "export fmu writes the MS-rubber device (the MR damper's C code is not "
                                            "written yet)")
    opts = _inverse_options(b_lower, b_upper, tol, n_grid)
    if not str(out_file).endswith(".fmu"):
        raise click.BadParameter(f"{out_file!r}: an FMU's file name ends in .fmu", param_hint="--out")
    if not no_compile and find_c_compiler() is None:
        raise click.UsageError("no C compiler found (set CC, or install gcc); give --no-compile for a source FMU")
    law = _mount_law(strategy, gain, constants, force_mode, predictor, opts)
    fmu = write_fmu(material, Path(out_file), origin=params or "wang2021-round3", dt=dt,
                    exact=maxwell_update == "exact", method=method, inverse=opts, tau_b=tau_b, slew=slew_rate,
                    device=device, law=law, compile=not no_compile)
    if as_json:
        _emit_json(fmu.to_dict())
        return
    click.echo(f"wrote {fmu.path} (FMI 2.0 co-simulation, {strategy}; "
               f"{'sources and ' + fmu.binary if fmu.binary else 'sources only'})")
