"""``sssbathy drape``: per-pixel seabed of survey lines from a terrain GeoTIFF."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from sssbathy.atomic import atomic_path
from sssbathy.drape import SEABED, SHADOW, WATER_COLUMN, drape_line
from sssbathy.raster import Raster
from sssbathy.cli.reader_options import parse_reader_options, reader_options
from sssbathy.formats import read_swath


@click.command("drape")
@click.argument("lines", nargs=-1, required=True, type=click.Path(path_type=Path, dir_okay=False, exists=True))
@click.option("--terrain", required=True, type=click.Path(path_type=Path, dir_okay=False, exists=True), help="Terrain GeoTIFF, depth positive down.")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path, file_okay=False), help="Folder for the per-line results.")
@reader_options
def command(lines: tuple[Path, ...], terrain: Path, out_dir: Path, raw_reader_options: tuple[str, ...],
            nav_crs: str | None) -> None:
    """Drape LINES (.xtf/.npz) on a terrain: per pixel depth, position and a validity code (npz per line)."""
    raster = Raster.open(terrain)
    out_dir.mkdir(parents=True, exist_ok=True)
    options = parse_reader_options(raw_reader_options, nav_crs)
    for path in lines:
        swath = read_swath(path, **options).to_crs(raster.crs)
        draped = drape_line(swath, raster)
        target = out_dir / f"{path.stem}.drape.npz"
        arrays = {}
        for side in ("port", "starboard"):
            arrays[f"{side}_depth_m"] = draped.depth_m[side].astype(np.float32)
            arrays[f"{side}_x"] = draped.x[side]
            arrays[f"{side}_y"] = draped.y[side]
            arrays[f"{side}_code"] = draped.code[side]
        with atomic_path(target) as tmp, open(tmp, "wb") as handle:
            np.savez_compressed(handle, crs=np.array(raster.crs.to_wkt()), **arrays)
        codes = np.concatenate([draped.code["port"].ravel(), draped.code["starboard"].ravel()])
        share = lambda c: 100.0 * float(np.mean(codes == c))  # noqa: E731
        click.echo(f"{target}: seabed {share(SEABED):.1f}%, water column {share(WATER_COLUMN):.1f}%, shadow {share(SHADOW):.1f}%")
