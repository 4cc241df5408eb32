"""``sssbathy convert IN OUT.npz``: any readable survey file to the sssbathy npz format."""

from __future__ import annotations

from pathlib import Path

import click

from sssbathy.formats.npz import save_swath
from sssbathy.survey_info import read_any


@click.command("convert")
@click.argument("source", type=click.Path(path_type=Path, dir_okay=False))
@click.argument("target", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--nav-crs", default=None, help="CRS of projected XTF navigation (NavUnits 0).")
def command(source: Path, target: Path, nav_crs: str | None) -> None:
    """Convert SOURCE (.xtf) to TARGET (.npz), losslessly for every canonical field."""
    if target.suffix.lower() != ".npz":
        raise click.BadParameter("TARGET must end in .npz", param_hint="TARGET")
    swath = read_any(source, nav_crs=nav_crs)
    save_swath(swath, target)
    click.echo(f"wrote {target}: {swath.n_pings} pings x {swath.n_samples} samples per side")
