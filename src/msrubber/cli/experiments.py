"""``msrubber montecarlo``, ``sweep``, ``tune`` and ``explore``."""

from __future__ import annotations

import click

from ..control.laws import uses_hinf_gain
from ..limits import MAX_REALIZATIONS
from ..parameter_sets import wang2021
from ._base import (
    DURATION, FIELD_UPPER, GQ, SEED, SPEED, TIME_STEP, LawChoice, Quantity, _device_strategies, _emit_json, _gain,
    _load_params, _out_dir, _quiet_option, _track_options, cli,
)


def _mc_options(f):
    f = click.option("--device-strategy", "device_strategy", multiple=True, metavar="DEVICE=STRATEGY",
                     callback=_device_strategies,
                     help="Half or full car: a fixed strategy for one device, by name (e.g. rear=passive-off), "
                          "while the others run each strategy of the job; repeatable.")(f)
    f = _track_options(f)
    f = _quiet_option(f)
    f = click.option("--scheduler-timeout", type=Quantity("s", 0.0, 3600.0, low_open=True), default=10.0,
                     show_default=True, help="Seconds to wait for the Dask scheduler before giving up.")(f)
    f = click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
                     help="Run on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")(f)
    f = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                     help="Local worker processes (default: all cores).")(f)
    f = click.option("--gain", default="paper", show_default=True, metavar="paper|design|decentralised|lmi|K1,K2",
                     help="Gain of hinf and active (see simulate --gain).")(f)
    f = click.option("--seed", type=SEED, default=0, show_default=True, help="Job seed; road seeds derive from it.")(f)
    f = click.option("--duration", type=DURATION, default=5.0, show_default=True, help="Length of each road [s].")(f)
    f = click.option("--gq", type=GQ, default=None, help="Road roughness Gq(n0) [m^3] (default 64e-6).")(f)
    f = click.option("--class", "road_class", type=click.Choice(list("ABCDEFGH"), case_sensitive=False),
                     default=None, help="ISO 8608 class (geometric mean).")(f)
    f = click.option("--speed-kmh", type=SPEED, default=60.0, show_default=True, help="Vehicle speed [km/h].")(f)
    f = click.option("--realizations", type=click.IntRange(2, MAX_REALIZATIONS), default=200, show_default=True,
                     help="Road realisations (every strategy runs on each).")(f)
    f = click.option("--strategies", default="all", show_default=True,
                     help="Comma-separated strategy names, or 'all': passive-on, passive-off, skyhook, hinf, active, "
                          "skyhook-continuous, groundhook, hybrid, lqr.")(f)
    return f


def _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle="quarter",
               tracks="correlated", seat=None, device_strategies=None):
    from ..control.strategies import ALL_STRATEGIES
    from ..experiments import MonteCarloConfig
    from ..roads import iso8608_gq
    from ..vehicle.model import load_vehicle

    if road_class and gq is not None:
        raise click.UsageError("give either --class or --gq, not both")
    names = tuple(ALL_STRATEGIES) if strategies.strip() == "all" else tuple(x.strip() for x in strategies.split(",") if x.strip())
    if not names:
        raise click.BadParameter(f"{strategies!r} names no strategy; give a comma-separated list or 'all'",
                                 param_hint="--strategies")
    g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
    if vehicle == "quarter":
        if seat is not None:
            raise click.UsageError("--seat needs a half or full car (--vehicle)")
        if device_strategies:
            raise click.UsageError("--device-strategy needs a half or full car (--vehicle)")
        return MonteCarloConfig(strategies=tuple(names), realizations=realizations, speed_kmh=speed_kmh, gq=g,
                                duration=duration, seed=seed, K=tuple(_gain(gain, seed)))
    # a vehicle file: the job reads it once and stores its content, an MR damper's parameter file inlined (the
    # job's hash covers both)
    K = _gain(gain, seed, load_vehicle(vehicle)) if uses_hinf_gain(names) else wang2021.HINF_K
    return MonteCarloConfig(strategies=tuple(names), realizations=realizations, speed_kmh=speed_kmh, gq=g,
                            duration=duration, seed=seed, K=K, vehicle=vehicle, tracks=tracks,
                            seat=(0.0, 0.0) if seat is None else tuple(seat),
                            device_strategies=dict(device_strategies or {}))


@cli.command()
@_mc_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for realizations.csv, summary.json, boxplots.png; results are written as they "
                   "complete, and the same command with the same --out resumes an interrupted job.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: strategies -> strategy -> metric -> {mean, std, ci95}, paired_differences, "
                   "realizations, compute_time_s.")
def montecarlo(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, workers, scheduler,
               scheduler_timeout, quiet, vehicle, tracks, seat, device_strategy, out_dir, as_json):
    """Monte Carlo over random-road realisations: every strategy on the same roads (paired).

    Reports the mean, standard deviation and 95 % interval of each metric, and for each pair of
    strategies the paired difference with its 95 % interval and whether the ranking is significant.
    """
    import os

    from ..experiments import run_montecarlo

    cfg = _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle, tracks, seat,
                     device_strategy)
    res = run_montecarlo(cfg, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                         progress=not (quiet or as_json), scheduler_timeout=scheduler_timeout)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary_text())


@cli.command()
@click.option("--param", "params", multiple=True, required=True, metavar="NAME=START:STOP:NUM",
              help="A swept parameter (repeatable): speed-kmh, gq, alpha, beta (the gain is redesigned), b-upper [T], "
                   "layers, parallel-spring [N/m], tau-b [s] (field actuator lag); or NAME=V1,V2,...")
@_mc_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="sweep-out", show_default=True,
              help="Folder for sweep.csv (one row per run) and sweep_<param>.png; resumable.")
def sweep(params, strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, workers, scheduler,
          scheduler_timeout, quiet, vehicle, tracks, seat, device_strategy, out_dir):
    """A grid over vehicle speed, road roughness, H-infinity weights, field limit, layers, parallel spring."""
    import os

    from ..experiments import parse_sweep, run_sweep

    grid = [parse_sweep(p) for p in params]
    cfg = _mc_config(strategies, realizations, speed_kmh, road_class, gq, duration, seed, gain, vehicle, tracks, seat,
                     device_strategy)
    res = run_sweep(cfg, grid, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                    design_seed=seed, progress=not quiet, scheduler_timeout=scheduler_timeout,
                    redesign="decentralised" if gain == "decentralised" else "design")
    if not quiet:
        click.echo(f"{len(res.rows)} rows in {res.compute_time_s:.1f} s; wrote {out_dir}/sweep.csv", err=True)


def _search_options(f):
    f = _track_options(f)
    f = _quiet_option(f)
    f = click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
                     help="Evaluate on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")(f)
    f = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                     help="Local worker processes (default: all cores).")(f)
    f = click.option("--params", "params", default=None, metavar="FILE.json|NAME",
                     help="Material parameters (Maxwell model). Default: wang2021-round3.")(f)
    f = click.option("--b-upper", type=FIELD_UPPER,
                     default=wang2021.FIELD_RANGE_T[1], show_default=True,
                     help="Upper bound of the device's field range [T].")(f)
    f = click.option("--dt", type=TIME_STEP, default=1e-3, show_default=True, help="Time step [s].")(f)
    f = click.option("--duration", type=DURATION, default=5.0, show_default=True, help="Length of each road [s].")(f)
    f = click.option("--gq", type=GQ, default=None, help="Road roughness Gq(n0) [m^3] (default 64e-6).")(f)
    f = click.option("--class", "road_class", type=click.Choice(list("ABCDEFGH"), case_sensitive=False),
                     default=None, help="ISO 8608 class (geometric mean).")(f)
    f = click.option("--speed-kmh", type=SPEED, default=60.0, show_default=True, help="Vehicle speed [km/h].")(f)
    f = click.option("--seed", type=SEED, default=0, show_default=True,
                     help="Seed of the roads (those of `montecarlo --seed`) and of the search.")(f)
    f = click.option("--realizations", type=click.IntRange(1, MAX_REALIZATIONS), default=20, show_default=True,
                     help="Road realisations every candidate is evaluated on (the same for all).")(f)
    return f


def _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle, tracks,
                      seat):
    from ..experiments.tuning import EvaluationSetup
    from ..roads import iso8608_gq

    if road_class and gq is not None:
        raise click.UsageError("give either --class or --gq, not both")
    if vehicle == "quarter" and seat is not None:
        raise click.UsageError("--seat needs a half or full car (--vehicle)")
    g = iso8608_gq(road_class) if road_class else (wang2021.RANDOM_ROAD["gq"] if gq is None else gq)
    p = {k: v for k, v in _load_params(params, "maxwell").to_dict().items() if k not in ("source", "calibration")}
    return EvaluationSetup(vehicle=vehicle, params=p, realizations=realizations, seed=seed, speed_kmh=speed_kmh, gq=g,
                           duration=duration, dt=dt, tracks=tracks, field_range_T=(wang2021.FIELD_RANGE_T[0], b_upper),
                           seat=(0.0, 0.0) if seat is None else tuple(seat), design_seed=seed)


@cli.command()
@click.option("--strategy", required=True,
              type=LawChoice(),
              help="The strategy whose constants are tuned (python -c 'from msrubber.experiments.tuning import "
                   "TUNABLE' lists them with bounds and units).")
@click.option("--objective", required=True, metavar="METRIC",
              help="Metric whose mean over the roads is minimised: body_acceleration, weighted_body_acceleration, "
                   "suspension_deflection, tire_deflection, dynamic_tire_load, coil_energy_J, vdv, ...")
@click.option("--constraint", "constraints", multiple=True, metavar="METRIC<=VALUE|[FACTOR*]STRATEGY",
              help="A constraint on a metric's mean (repeatable), e.g. suspension_deflection<=passive-off "
                   "(no worse than passive-off on the same roads) or dynamic_tire_load<=0.2.")
@click.option("--evaluations", type=click.IntRange(10, 100_000), default=200, show_default=True,
              help="Budget of candidates (differential evolution).")
@click.option("--validate", type=click.IntRange(0, MAX_REALIZATIONS), default=0, show_default=True,
              help="Fresh roads on which the tuned and the default constants are compared too.")
@_search_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Folder for tune.json and history.csv; its evaluations make a rerun resume.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: strategy, parameters, objective {mean, ci95}, constraints, baseline "
                   "{parameters, objective}, evaluations (and validation with --validate).")
def tune(strategy, objective, constraints, evaluations, validate, realizations, seed, speed_kmh, road_class, gq,
         duration, dt, b_upper, params, workers, scheduler, quiet, vehicle, tracks, seat, out_dir, as_json):
    """Tune a strategy's constants: minimise the Monte Carlo mean of a metric on fixed roads, subject to
    constraints (scipy's differential evolution; the default constants are a start, so the tuned ones are
    never worse on these roads)."""
    import os

    from ..experiments.tuning import tune as run_tune

    setup = _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle,
                              tracks, seat)
    res = run_tune(strategy, objective, constraints, setup=setup, evaluations=evaluations, validate=validate,
                   workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                   progress=not (quiet or as_json))
    if out_dir is not None:
        res.write(out_dir)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary())


@cli.command()
@click.option("--strategies", default="passive-on,skyhook-continuous,hinf,active", show_default=True,
              help="Comma-separated strategies, or 'all'.")
@click.option("--objectives", default="weighted_body_acceleration,dynamic_tire_load", show_default=True,
              help="Two or more metrics to minimise (comma-separated): weighted_body_acceleration, dynamic_tire_load, "
                   "suspension_deflection, coil_energy, body_acceleration, tire_deflection, ...")
@click.option("--design", default="", metavar="LIST",
              help="Device design variables searched too (quarter car): layers, layer_area, field_max, "
                   "parallel_stiffness.")
@click.option("--population", type=click.IntRange(4, 10_000), default=20, show_default=True,
              help="NSGA-II population per strategy.")
@click.option("--generations", type=click.IntRange(1, 10_000), default=10, show_default=True,
              help="NSGA-II generations per strategy.")
@_search_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default="explore-out",
              show_default=True, help="Folder for front.csv, front.png, explore.json, report.md; resumable.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: objectives, strategies -> {front, hypervolume, evaluations, variables}, "
                   "findings.")
def explore(strategies, objectives, design, population, generations, realizations, seed, speed_kmh, road_class, gq,
            duration, dt, b_upper, params, workers, scheduler, quiet, vehicle, tracks, seat, out_dir, as_json):
    """Pareto fronts of each strategy over its constants (and the device design): NSGA-II (pymoo), every
    point on the same roads; the passive envelope and the ideal active front for comparison."""
    import os

    from ..control.strategies import ALL_STRATEGIES
    from ..experiments.explore import explore as run_explore

    names = tuple(ALL_STRATEGIES) if strategies.strip() == "all" else tuple(x.strip() for x in strategies.split(",") if x.strip())
    for n in names:
        if n not in ALL_STRATEGIES:
            raise click.BadParameter(f"unknown strategy {n!r}; choose from {', '.join(ALL_STRATEGIES)}",
                                     param_hint="--strategies")
    setup = _evaluation_setup(realizations, seed, speed_kmh, road_class, gq, duration, dt, b_upper, params, vehicle,
                              tracks, seat)
    res = run_explore(names, tuple(o for o in objectives.split(",") if o.strip()),
                      tuple(d for d in design.split(",") if d.strip()), setup=setup, population=population,
                      generations=generations, workers=workers or os.cpu_count(), scheduler=scheduler, out_dir=out_dir,
                      progress=not (quiet or as_json))
    res.write(out_dir)
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.report_markdown(), nl=False)
