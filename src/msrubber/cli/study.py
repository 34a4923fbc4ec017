"""``msrubber study``: study files."""

from __future__ import annotations

import click

from ._base import cli, _emit_json, _out_dir, _out_file, _quiet_option


@cli.group()
def study():
    """Studies: your material, vehicle, control and roads in one TOML file, run with caching.

    `study init` writes a commented template, `study check` validates a file, `study run` runs it
    (fit -> H-infinity design -> every strategy on every road -> report). See the README, "Your own
    study".
    """


@study.command("init")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False), callback=_out_file)
@click.option("--from", "source", type=click.Choice(["template", "paper"]), default="template", show_default=True,
              help="template: every key with its default and unit; paper: the study of Wang et al. (2021).")
@click.option("--overwrite", is_flag=True, help="Replace FILE if it exists.")
def study_init(file, source, overwrite):
    """Write a study file to start from."""
    from pathlib import Path

    from .._io import atomic_write_text
    from ..study import paper_study_text, study_template

    if Path(file).exists() and not overwrite:
        raise click.UsageError(f"{file} exists; give --overwrite to replace it")
    atomic_write_text(file, paper_study_text() if source == "paper" else study_template())
    click.echo(f"wrote {file}; check it with `msrubber study check {file}`", err=True)


@study.command("check")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the study with every default filled in (JSON).")
def study_check(file, as_json):
    """Validate a study file without running it (an error names the key and its line)."""
    from ..study import load_study

    st = load_study(file)
    if as_json:
        _emit_json(st.to_dict())
        return
    roads = ", ".join(f"{r.name} ({r.kind}" + (f", {r.realizations} realisations" if r.realizations > 1 else "") + ")"
                      for r in st.roads)
    click.echo(f"{file}: ok: study {st.name}, {len(st.strategies)} strategies on {len(st.roads)} roads: {roads}")


@study.command("run")
@click.argument("file", metavar="FILE.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), callback=_out_dir, default=None,
              help="Output folder (default: <study name>-out). Its .cache makes a rerun cheap and resumes an "
                   "interrupted run.")
@click.option("--workers", type=click.IntRange(1, 1024), default=None,
              help="Local worker processes of the Monte Carlo roads (default: all cores).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run the Monte Carlo roads on a Dask distributed cluster (or set MSRUBBER_DASK_SCHEDULER).")
@click.option("--force", is_flag=True, help="Ignore the cache: run every stage again.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object: parameters, hinf {gamma, K, ...}, results -> road -> strategy -> metric -> "
                   "{mean, ci95, n}, report (its path), stages.")
@_quiet_option
def study_run(file, out_dir, workers, scheduler, force, as_json, quiet):
    """Run a study: fit (if data is given), H-infinity design, every strategy on every road, report.

    Writes report.md, parameters.json, hinf.json, results.csv, stages.json, the study file as run
    and, per road, roads/<name>/ with the time series or realisations and a figure.
    """
    import os

    from ..study import load_study
    from ..study.pipeline import run_study

    st = load_study(file)
    say = (lambda m: None) if (quiet or as_json) else (lambda m: click.echo(m, err=True))
    res = run_study(st, out_dir, workers=workers or os.cpu_count(), scheduler=scheduler, force=force, progress=say,
                    progress_bars=not (quiet or as_json))
    if as_json:
        _emit_json(res.to_dict())
        return
    click.echo(res.summary())
