"""``sssbathy run PIPELINE``: validate, then run a pipeline and list what it wrote."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from sssbathy.pipeline import load_pipeline, run_pipeline


@click.command("run")
@click.argument("pipeline", type=click.Path(path_type=Path, dir_okay=False, allow_dash=True))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a pipeline value, e.g. --set estimator.options.slope_prior_deg=3 (repeatable).")
@click.option("--out", "out_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Write every output into this folder (under its own file name) instead of where the pipeline says.")
@click.option("--executor", type=click.Choice(["auto", "local", "processes", "dask"]), default=None,
              help="Where the lines run: this process, worker processes, or a dask.distributed cluster "
                   "(default: the pipeline's execution block, else auto: worker processes for a survey of more "
                   "than two lines per core).")
@click.option("--workers", type=click.IntRange(1, 1024), default=None,
              help="Worker processes for processes and a dask LocalCluster (default: one per core).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="A running dask scheduler (tcp://host:8786); implies --executor dask. Without it dask starts a LocalCluster.")
@click.option("--work", "work_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Keep the lines' working copies in this folder (on a cluster: storage every worker sees).")
@click.option("--resume", is_flag=True, default=False,
              help="Take the lines a stopped run of this pipeline finished from its work folder; run only the rest.")
def command(pipeline: Path, overrides: tuple[str, ...], out_dir: Path | None, executor: str | None,
            workers: int | None, scheduler: str | None, work_dir: Path | None, resume: bool) -> None:
    """Run PIPELINE (a YAML file) and write its outputs."""
    spec = load_pipeline(pipeline, list(overrides), out_dir=out_dir)
    chosen = {"executor": "dask" if scheduler and executor is None else executor, "workers": workers,
              "scheduler": scheduler, "work_dir": work_dir.absolute() if work_dir is not None else None,
              "resume": resume or None}
    execution = spec.execution.model_copy(update={k: v for k, v in chosen.items() if v is not None})
    summary = run_pipeline(spec, execution)
    lines = len(summary.lines)
    pings = sum(line["pings"] for line in summary.lines)
    points = sum(line["points"] for line in summary.lines)
    dropped = sum(line["dropped_pings"] for line in summary.lines)
    click.echo(f"{lines} line(s), {pings} pings, {points} points placed"
               + (f" ({dropped} more ping{'s' if dropped != 1 else ''} dropped by the reader, see `sssbathy info`)"
                  if dropped else ""))
    if summary.skipped_lines:
        click.echo(f"{len(summary.skipped_lines)} line(s) outside the area of interest skipped")
    for path, message in summary.failed_lines:
        click.echo(f"skipped for bad data: {message}")
    by_worker: dict[str, list[dict]] = {}
    for line in summary.lines:
        by_worker.setdefault(line.get("worker", ""), []).append(line)
    if len(by_worker) > 1:
        for worker, done in sorted(by_worker.items()):
            seconds = sum(line["seconds"] for line in done)
            worker_pings = sum(line["pings"] for line in done)
            peak = max(line.get("worker_peak_mb", 0.0) for line in done)
            click.echo(f"worker {worker}: {len(done)} line(s), {worker_pings} pings in {seconds:.1f} s"
                       + (f" ({worker_pings / seconds:.0f} ping/s)" if seconds > 0 else "") + f", peak {peak:.0f} MB")
    if summary.grid is not None:
        g = summary.grid
        has = (g.count > 0) & np.isfinite(g.depth_m)
        click.echo(f"grid {g.shape[1]} x {g.shape[0]} cells of {g.resolution_m} m in {g.crs.to_string()}, "
                   f"{int(has.sum())} with a depth" + (f" ({np.nanmin(g.depth_m[has]):.2f} to {np.nanmax(g.depth_m[has]):.2f} m)"
                                                      if has.any() else ""))
    if summary.phase_seconds:
        click.echo("time: " + ", ".join(f"{phase} {seconds:.1f} s" for phase, seconds in summary.phase_seconds.items()))
    if summary.survey_check is not None:
        click.echo(summary.survey_check.describe())
    for path in summary.outputs:
        click.echo(f"wrote {path}")
