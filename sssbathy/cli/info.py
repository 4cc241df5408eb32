"""``sssbathy info FILE``: a quick summary of a survey file."""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.cli.reader_options import parse_reader_options, reader_options
from sssbathy.survey_info import as_text, describe_file


@click.command("info")
@click.argument("file", type=click.Path(path_type=Path, dir_okay=False))
@reader_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON: numbers, units in the key names.")
def command(file: Path, raw_reader_options: tuple[str, ...], nav_crs: str | None, as_json: bool) -> None:
    """Summarise FILE (.xtf or .npz): pings, channels, samples, range, time span, navigation extent."""
    summary = describe_file(file, **parse_reader_options(raw_reader_options, nav_crs))
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    for line in as_text(summary):
        click.echo(line)
