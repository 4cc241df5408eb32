"""``sssbathy validate PIPELINE``: every check ``run`` makes, without reading survey data."""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.errors import ConfigError
from sssbathy.pipeline import load_pipeline


@click.command("validate")
@click.argument("pipeline", type=click.Path(path_type=Path, dir_okay=False, allow_dash=True))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a pipeline value (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def command(pipeline: Path, overrides: tuple[str, ...], as_json: bool) -> None:
    """Check PIPELINE: stage types, options, files and CRS; exit 2 listing all problems."""
    try:
        spec = load_pipeline(pipeline, list(overrides))
    except ConfigError as error:
        if not as_json:
            raise
        click.echo(json.dumps({"valid": False, "problems": error.problems}, indent=2))
        raise click.exceptions.Exit(2) from None
    stages = [{"slot": s.slot, "type": s.cls.name, "options": s.options.model_dump(mode="json")} for s in spec.stages()]
    if as_json:
        click.echo(json.dumps({"valid": True, "problems": [], "inputs": [str(p) for p in spec.inputs], "stages": stages}, indent=2))
        return
    click.echo(f"{pipeline}: valid; {len(spec.inputs)} input file(s)")
    for stage in stages:
        click.echo(f"  {stage['slot']:<13} {stage['type']}")
