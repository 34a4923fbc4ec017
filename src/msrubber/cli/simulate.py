"""``msrubber road``, ``simulate`` and ``reproduce``."""

from __future__ import annotations

import click
import numpy as np

from ..control.laws import uses_hinf_gain
from ..parameter_sets import wang2021
from ._base import (
    FORCE_MODE, INVERSE_METHOD, SEED, SLEW_RATE, TAU_B, LawChoice, Quantity, _build_road, _device_strategies,
    _emit_json, _gain, _load_params, _out_dir, _out_file, _quiet_option, _road_options, _vehicle_options, cli,
)


@cli.command()
@click.option("--kind", type=click.Choice(["bump", "random"]), default=None,
              help="bump: Eq. (48), H = 0.04 m, L = 5 m; random: Eq. (49) by the FFT method.")
@_road_options
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="CSV with columns time_s, elevation_m (with --classify: the PSD, frequency_cycles_per_m, psd_m3).")
@click.option("--classify", "classify", type=click.Path(dir_okay=False), default=None, metavar="FILE.csv",
              help="Classify a measured profile (elevation_m against distance_m, or time_s with --speed-kmh) by "
                   "ISO 8608: Welch PSD, Gd(n0) with w = 2 and a free fit of the waviness, the class.")
@click.option("--detrend", type=click.Choice(["linear", "none"]), default="linear", show_default=True,
              help="With --classify: remove each Welch segment's least-squares line (the grade), or its mean only.")
@click.option("--json", "as_json", is_flag=True,
              help="With --classify: print one JSON object (gd_n0_m3, waviness, gd_n0_free_m3, class, "
                   "band_cycles_per_m, ...).")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="With --classify: the PSD against the ISO 8608 classes (PNG).")
@_quiet_option
def road(kind, road_class, gq, speed_kmh, duration, dt, seed, out, classify, detrend, as_json, plot, quiet):
    """Write a road profile (elevation against time) as CSV, or classify a measured one (--classify)."""
    ctx = click.get_current_context()
    if classify is None:
        for name in ("detrend", "as_json", "plot"):
            if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT:
                raise click.UsageError(f"--{name.replace('as_', '')} belongs to --classify")
        if kind is None or out is None:
            raise click.UsageError("give --kind and --out to write a profile, or --classify FILE.csv")
        r = _build_road(kind, road_class, gq, speed_kmh, duration, dt, seed)
        r.to_csv(out)
        if not quiet:
            click.echo(f"wrote {r.time_s.size} samples ({r.description}) to {out}", err=True)
        return
    for name in ("kind", "road_class", "gq", "duration", "dt", "seed"):
        if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT:
            raise click.UsageError(f"--{name.replace('road_', '').replace('_', '-')} describes a profile to write; "
                                   "--classify reads one")
    from pathlib import Path

    from ..roads import read_profile_csv
    from ..roads.classify import classify_profile

    axis, x, z = read_profile_csv(classify)
    if axis == "time_s":
        if speed_kmh is None:
            raise click.UsageError(f"{classify}: a profile against time_s needs --speed-kmh (the distance is "
                                   "speed x time)")
        x = x * speed_kmh / 3.6
    elif speed_kmh is not None:
        raise click.UsageError(f"{classify}: the profile is against distance_m; --speed-kmh has no meaning here")
    cl = classify_profile(x, z, detrend=detrend, source=Path(classify).name)
    if out:
        cl.to_csv(out)
    if plot:
        cl.plot(plot)
    if as_json:
        _emit_json(cl.to_dict())
    else:
        click.echo(cl.summary())


def _vehicle_roads(model, rd, road_kind, road_class, gq, speed_kmh, seed, tracks, right_road, detrend):
    """``(left, right, speed [m/s])`` of a vehicle on the road options: a full car on a random road gets two
    tracks, ``--right-road`` a full car's right track; a vehicle with several axles on a road file needs
    the speed."""
    from ..roads import iso8608_gq, random_road_pair, road_from_csv
    from ..simulation.vehicle import track_width

    if road_kind == "bump":
        speed = 25.0 if speed_kmh is None else speed_kmh / 3.6
    elif road_kind == "random":
        speed = (60.0 if speed_kmh is None else speed_kmh) / 3.6
    else:
        if speed_kmh is None and model.wheelbase > 0:
            raise click.UsageError("a vehicle with several axles on a road file needs --speed-kmh (the rear axle "
                                   "meets the road wheelbase / speed later)")
        speed = 25.0 if speed_kmh is None else speed_kmh / 3.6
    right = None
    if right_road is not None:
        if model.type != "full":
            raise click.UsageError("--right-road needs a full car (two tracks)")
        right = road_from_csv(right_road, dt=rd.dt, speed=speed, duration=float(rd.time_s[-1]), detrend=detrend)
    elif model.type == "full" and road_kind == "random":
        g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
        rd, right = random_road_pair(g, speed, float(rd.time_s[-1]), rd.dt, seed, tracks, track_width=track_width(model))
    return rd, right, speed


@cli.command()
@click.option("--road", "road_kind", default="bump", show_default=True, metavar="bump|random|FILE.csv",
              help="Road: the bump, a random road, or a CSV profile (time_s or distance_m, elevation_m).")
@click.option("--strategy", type=LawChoice(), default="hinf", show_default=True,
              help="Control strategy: the paper's five (Sec. 4) or continuous skyhook, groundhook, hybrid, LQR.")
@click.option("--tau-b", type=TAU_B, default=0.0, show_default=True,
              help="Field actuator time constant [s] (first-order lag; 0 = the paper's instant field).")
@click.option("--slew-rate", type=SLEW_RATE, default=0.0, show_default=True,
              help="Field slew-rate limit [T/s] (0 = none).")
@_road_options
@click.option("--params", "params", default=None, metavar="FILE.json|NAME",
              help="Material parameters (Maxwell model). Default: wang2021-round3.")
@click.option("--gain", default="paper", show_default=True, metavar="paper|design|decentralised|lmi|K1,K2",
              help="Gain of hinf and active on (tire deflection, body velocity): the published K, our certified "
                   "design (for a half or full car: centralised, every device on every corner's sensors), a "
                   "decentralised design (each device on its own corner's sensors), our LMI gain, or two numbers "
                   "[N/m, N s/m].")
@click.option("--force-mode", type=FORCE_MODE, default="linear+u", show_default=True,
              help="hinf: the rubber supplies 8000 N/m * deflection + u, or u alone (docs S3).")
@click.option("--inverse-method", type=INVERSE_METHOD, default="robust", show_default=True,
              help="Inverse model of the hinf strategy.")
@click.option("--tangent", type=click.Choice(["analytic", "fd"]), default="analytic", show_default=True,
              help="Newton tangent of the rubber force: from the material kernel or by finite differences.")
@click.option("--newton-tol", type=Quantity("N", 0.0, 1e6, low_open=True), default=1e-3, show_default=True,
              help="Newton residual tolerance [N].")
@click.option("--newton-max", type=click.IntRange(1, 10_000), default=30, show_default=True,
              help="Newton iterations per step.")
@click.option("--out", type=click.Path(dir_okay=False), callback=_out_file, default=None,
              help="Time series CSV: time_s, road_m, body_acceleration_m_s2, suspension_deflection_m, "
                   "tire_deflection_m, field_T, rubber_force_N, desired_force_N.")
@click.option("--plot", type=click.Path(dir_okay=False), callback=_out_file, default=None, help="Responses against time (PNG).")
@_vehicle_options
@click.option("--device-strategy", "device_strategy", multiple=True, metavar="DEVICE=STRATEGY",
              callback=_device_strategies,
              help="Half or full car: another strategy for one device, by name (front, rear; front_left, "
                   "front_right, rear_left, rear_right), e.g. rear=passive-off; repeatable. The others run "
                   "--strategy.")
@click.option("--detrend", is_flag=True,
              help="A road file (and --right-road): remove the profile's least-squares straight line (its grade) "
                   "before simulating.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: rms (body_acceleration, suspension_deflection, tire_deflection, "
                   "weighted_body_acceleration, dynamic_tire_load), peak, vdv, coil_energy_J, compute_time_s, "
                   "newton_iterations.")
def simulate(road_kind, strategy, tau_b, slew_rate, road_class, gq, speed_kmh, duration, dt, seed, params, gain,
             force_mode, inverse_method, tangent, newton_tol, newton_max, out, plot, vehicle, tracks, right_road, seat,
             device_strategy, detrend, as_json):
    """Simulate a car with MS-rubber suspensions (Newmark-beta with Newton, Sec. 4.1): the paper's quarter
    car by default, or a half or full car (--vehicle), each device under the strategy at its corner."""
    from ..materials import MSRubber
    from ..scenario import ControlSetup, build_simulation, lqr_gain_for
    from ..simulation import IntegratorOptions
    from ..vehicle.actuator import FieldActuator
    from ..vehicle.model import load_vehicle

    actuator = FieldActuator(tau_B=tau_b, slew_rate=slew_rate)
    if detrend and road_kind in ("bump", "random"):
        raise click.UsageError(f"--detrend is for a road file; the {road_kind} road has no grade")
    rd = _build_road(road_kind, road_class, gq, speed_kmh, duration, dt, seed, detrend=detrend)
    integ = IntegratorOptions(newton_tol=newton_tol, newton_max=newton_max, tangent=tangent)
    # the paper's quarter car (its strategy object may measure any state), unless a vehicle option asks for the
    # general form
    paper_car = vehicle == "quarter" and right_road is None and seat is None and not device_strategy
    car = "quarter" if paper_car else load_vehicle(vehicle)
    speed, right = 25.0, None
    if not paper_car:
        rd, right, speed = _vehicle_roads(car, rd, road_kind, road_class, gq, speed_kmh, seed, tracks, right_road,
                                          detrend)
    used = {strategy, *(device_strategy or {}).values()}
    K = _gain(gain, seed, car) if uses_hinf_gain(used) else (wang2021.HINF_K if paper_car else None)
    setup = ControlSetup(K=K, lqr_K=lqr_gain_for(car) if "lqr" in used else None, force_mode=force_mode,
                         inverse_method=inverse_method, actuator=actuator, seat=(0.0, 0.0) if seat is None else seat,
                         device_strategies=device_strategy or None)
    res = build_simulation(strategy, rd, material=MSRubber(_load_params(params, "maxwell")), vehicle=car, setup=setup,
                           speed=speed, right=right, integrator=integ).run()
    if out:
        res.to_csv(out)
    if plot:
        from ..plotting.simulation import plot_responses, plot_vehicle_responses

        if paper_car:
            plot_responses({strategy: res}, plot, title=f"{strategy} on {rd.kind}: {rd.description}")
        else:
            plot_vehicle_responses({strategy: res}, plot,
                                   title=f"{strategy}, {car.type} car on {rd.kind}: {rd.description}")
    d = res.to_dict()
    if uses_hinf_gain(used):
        d["K"] = np.asarray(K, dtype=float).ravel().tolist()
    if as_json:
        _emit_json(d)
        return
    click.echo(res.summary())


@cli.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="reproduce-out", show_default=True,
              help="Folder for report.md, the tables (CSV), the figures (PNG) and the time series.")
@click.option("--gain", type=click.Choice(["paper", "design", "lmi"]), default="paper", show_default=True,
              help="Gain of the hinf and active simulations: the published K (default), our certified design, "
                   "or our LMI gain. With 'paper', the designed gain's results are added to the report.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of every random input.")
@click.option("--spread-seeds", type=click.IntRange(0, 1000), default=10, show_default=True,
              help="Random-road seeds for the seed-to-seed spread in the report.")
@click.option("--force-mode", type=FORCE_MODE, default="linear+u", show_default=True,
              help="Force law of the hinf strategy (docs S3); the other one is reported too.")
@click.option("--inverse-method", type=INVERSE_METHOD, default="robust", show_default=True)
@click.option("--mc-realizations", type=click.IntRange(0, 100_000), default=40, show_default=True,
              help="Road realisations of the Monte Carlo ranking of all strategies (0 skips it, else >= 2).")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: the output paths (report, parameters, deviations, claims, tables, hinf), "
                   "deviations_over_25_percent, deviations_explained, claims, claims_hold.")
@_quiet_option
def reproduce(out_dir, gain, seed, spread_seeds, force_mode, inverse_method, mc_realizations, as_json, quiet):
    """Run the whole paper on built-in defaults and write a report beside the paper's numbers.

    Steps: the fit on the shipped synthetic data, the inverse-model check, the H-infinity design, and
    the ten simulations (five strategies on the bump and on the random road). Progress goes to stderr.
    """
    import time as _time

    from ..paper import reproduce as run_all
    from ..paper import write

    if mc_realizations == 1:
        raise click.BadParameter("1: a Monte Carlo ranking needs at least 2 realisations (or 0 to skip it)",
                                 param_hint="--mc-realizations")
    say = (lambda m: None) if (quiet or as_json) else (lambda m: click.echo(m, err=True))
    t0 = _time.perf_counter()
    rep = run_all(gain=gain, seed=seed, spread_seeds=spread_seeds, force_mode=force_mode,
                  inverse_method=inverse_method, progress=say, mc_realizations=mc_realizations)
    say("writing the report and figures ...")
    out = write(rep, out_dir)
    say(f"wrote {out['outputs']['report']} ({_time.perf_counter() - t0:.1f} s in all)")
    if as_json:
        _emit_json(out)
