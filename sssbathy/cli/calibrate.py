"""``sssbathy calibrate-nadir FILE...``: the bottom tracker's first-echo angle from lines with an altimeter."""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.sparse.bottom_track import TRACKER_METHODS, TrackerSettings
from sssbathy.sparse.calibration import calibrate_beam_edge
from sssbathy.cli.reader_options import parse_reader_options, reader_options
from sssbathy.formats import read_swath


@click.command("calibrate-nadir")
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path, dir_okay=False))
@reader_options
@click.option("--tracker", type=click.Choice(TRACKER_METHODS), default="path", show_default=True,
              help="Bottom tracker to calibrate (use the one sparse.nadir's 'tracker' option will use).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def command(files: tuple[Path, ...], raw_reader_options: tuple[str, ...], nav_crs: str | None, tracker: str,
            as_json: bool) -> None:
    """Estimate sparse.nadir's beam_edge_depression_deg on FILES (.xtf or .npz with a recorded altitude).

    Do it once per sonar model and mounting; then sparse.nadir tracks the bottom on lines without
    an altimeter. Prints the angle, each line's own value, and the pipeline setting to use.
    """
    options = parse_reader_options(raw_reader_options, nav_crs)
    result = calibrate_beam_edge([read_swath(path, **options) for path in files], TrackerSettings(method=tracker))
    if as_json:
        click.echo(json.dumps({"beam_edge_depression_deg": round(result.edge_deg, 2), "pings": result.pings,
                               "spread_deg": round(result.spread_deg, 2),
                               "lines": [{"file": line.source, "pings": line.pings, "edge_deg": round(line.edge_deg, 2),
                                          "interquartile_deg": [round(v, 2) for v in line.ratio_iqr]} for line in result.lines]},
                              indent=2))
        return
    for line in result.lines:
        click.echo(f"{line.source}: {line.pings} pings, edge {line.edge_deg:.1f} deg "
                   f"(interquartile {line.ratio_iqr[0]:.1f}-{line.ratio_iqr[1]:.1f} deg)")
    click.echo(f"beam edge over {len(result.lines)} line(s), {result.pings} pings: {result.edge_deg:.1f} deg "
               f"(lines differ by up to {result.spread_deg:.1f} deg)")
    click.echo(f"pipeline setting:  sparse_depth: {{type: sparse.nadir, options: {{tracker: {tracker}, "
               f"beam_edge_depression_deg: {result.edge_deg:.1f}}}}}")
