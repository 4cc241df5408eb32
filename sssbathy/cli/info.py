"""``sssbathy info FILE``: a quick summary of a survey file."""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.survey_info import describe_file


@click.command("info")
@click.argument("file", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--nav-crs", default=None, help="CRS of projected XTF navigation (NavUnits 0).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def command(file: Path, nav_crs: str | None, as_json: bool) -> None:
    """Summarise FILE (.xtf or .npz): pings, channels, samples, range, time span, navigation extent."""
    summary = describe_file(file, nav_crs=nav_crs)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        click.echo(f"{key:<{width}}  {value}")
