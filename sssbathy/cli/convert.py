"""``sssbathy convert IN OUT.npz``: any readable survey file to the sssbathy npz format."""

from __future__ import annotations

from pathlib import Path

import click

from sssbathy.formats.npz import save_swath
from sssbathy.cli.reader_options import parse_reader_options, reader_options
from sssbathy.formats import read_swath


@click.command("convert")
@click.argument("source", type=click.Path(path_type=Path, dir_okay=False))
@click.argument("target", type=click.Path(path_type=Path, dir_okay=False))
@reader_options
def command(source: Path, target: Path, raw_reader_options: tuple[str, ...], nav_crs: str | None) -> None:
    """Convert SOURCE (.xtf) to TARGET (.npz), losslessly for every canonical field."""
    if target.suffix.lower() != ".npz":
        raise click.BadParameter("TARGET must end in .npz", param_hint="TARGET")
    swath = read_swath(source, **parse_reader_options(raw_reader_options, nav_crs))
    save_swath(swath, target)
    click.echo(f"wrote {target}: {swath.n_pings} pings x {swath.n_samples} samples per side")
