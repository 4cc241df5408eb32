"""``sssbathy dataset``: training windows from surveys with a terrain model."""

from __future__ import annotations

import glob
from pathlib import Path

import click

from sssbathy.cli.reader_options import parse_reader_options, reader_options
from sssbathy.dataset import SurveyInput, build_dataset, survey_from_folder
from sssbathy.errors import ConfigError
from sssbathy.nn.inputs import DEFAULT_PRIOR, PRIORS
from sssbathy.registry import default_registry
from sssbathy.stages.base import RunContext


@click.command("dataset")
@click.option("--survey", "surveys", multiple=True, type=click.Path(path_type=Path, file_okay=False, exists=True),
              help="A simulated survey folder (lines/ and terrain.tif); repeatable.")
@click.option("--lines", "line_glob", default=None, help="Line files (glob) of a real survey, used with --terrain.")
@click.option("--terrain", type=click.Path(path_type=Path, dir_okay=False, exists=True), default=None,
              help="Terrain GeoTIFF (e.g. multibeam) to drape --lines on.")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path, file_okay=False), help="Dataset folder to write.")
@click.option("--sparse", "sparse_type", default="sparse.altimeter", show_default=True, help="Sparse-depth stage for the sparse channel.")
@click.option("--bins", default=256, show_default=True, help="Range bins per side after downsampling.")
@click.option("--window", default=256, show_default=True, help="Pings per window.")
@click.option("--overlap", default=0.75, show_default=True, help="Along-track overlap of windows.")
@click.option("--split", default="0.7,0.15,0.15", show_default=True, help="Train,val,test shares of the lines.")
@click.option("--seed", default=0, show_default=True, help="Seed of the line split.")
@click.option("--prior", type=click.Choice(PRIORS), default=DEFAULT_PRIOR, show_default=True,
              help="How the sparse depths are interpolated into the prior channel (nadir-anchored: relative to each "
                   "ping's nadir depth; slant-range: the older interpolation).")
@click.option("--without-own-share", default=0.0, show_default=True, type=float,
              help="Share of the lines also cut without their own sparse depth (only other lines' soundings), as if "
                   "their altimeter had failed; the copies go in their line's split.")
@reader_options
def command(surveys, line_glob, terrain, out_dir, sparse_type, bins, window, overlap, split, seed, prior, without_own_share,
            raw_reader_options, nav_crs) -> None:
    """Drape lines on a terrain and cut training windows (see docs/simulator.md, "Training set")."""
    inputs = [survey_from_folder(folder) for folder in surveys]
    if line_glob or terrain:
        if not (line_glob and terrain):
            raise ConfigError("--lines and --terrain go together")
        files = sorted(Path(p) for p in glob.glob(line_glob))
        if not files:
            raise ConfigError(f"--lines {line_glob!r} matches no file")
        inputs.append(SurveyInput(files, terrain, terrain.stem))
    if not inputs:
        raise ConfigError("give --survey DIR or --lines GLOB --terrain TIF")
    try:
        fractions = tuple(float(v) for v in split.split(","))
        assert len(fractions) == 3 and min(fractions) >= 0 and sum(fractions) > 0
    except (ValueError, AssertionError):
        raise ConfigError(f"--split {split!r}: expected three non-negative shares like 0.7,0.15,0.15") from None
    cls = default_registry().get(sparse_type)
    sparse = cls(cls.Options(), RunContext(crs=None))
    meta = build_dataset(inputs, sparse, out_dir, bins=bins, window=window, overlap=overlap, fractions=fractions, seed=seed, prior=prior,  # type: ignore[arg-type]
                         without_own_share=without_own_share,
                         reader_options=parse_reader_options(raw_reader_options, nav_crs))
    click.echo(f"{len(meta['lines'])} lines -> " + ", ".join(f"{k}: {v} windows" for k, v in meta["splits"].items()) + f" in {out_dir}")
