"""``sssbathy init PATH... -o pipeline.yaml``: a commented pipeline for a folder (or list, or glob) of survey lines."""

from __future__ import annotations

from pathlib import Path

import click

from sssbathy.errors import ConfigError, DataError
from sssbathy.file_checks import exists
from sssbathy.init_pipeline import inspect, pipeline_text


@click.command("init")
@click.argument("paths", nargs=-1, required=True)
@click.option("-o", "--output", type=click.Path(path_type=Path, dir_okay=False), default=Path("pipeline.yaml"),
              show_default=True, help="Pipeline file to write.")
@click.option("--out-dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Folder the pipeline's writers write into (default: out/ beside the pipeline).")
@click.option("--force", is_flag=True, help="Replace OUTPUT if it exists.")
def command(paths: tuple[str, ...], output: Path, out_dir: Path | None, force: bool) -> None:
    """Write a pipeline for PATHS (survey files, folders or glob patterns), from what the files record."""
    if exists(output) and not force:
        raise ConfigError(f"{output}: already exists (use --force to replace it)")
    inspection = inspect(list(paths), Path.cwd())
    for path, reason in inspection.skipped:
        click.echo(f"skipped {path}: {reason}", err=True)
    if not inspection.lines:
        raise DataError(f"no survey line sssbathy can read in {', '.join(paths)}")
    text = pipeline_text(inspection, output, out_dir or output.absolute().parent / "out")
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(text)
    click.echo(f"wrote {output} for {len(inspection.lines)} line(s); check it with `sssbathy validate {output}`")
