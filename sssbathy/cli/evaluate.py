"""``sssbathy evaluate DEPTH.tif --truth TRUTH.tif``: how good is a depth map?"""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.atomic import atomic_path
from sssbathy.evaluate import load_comparison, metrics
from sssbathy.plots import plot_evaluation


@click.command("evaluate")
@click.argument("depth", type=click.Path(path_type=Path, dir_okay=False, exists=True))
@click.option("--truth", required=True, type=click.Path(path_type=Path, dir_okay=False, exists=True), help="Truth raster (multibeam or simulated terrain), depth positive down.")
@click.option("--confidence", type=click.Path(path_type=Path, dir_okay=False, exists=True), default=None, help="Confidence raster of the estimate.")
@click.option("--coverage", type=click.Path(path_type=Path, dir_okay=False, exists=True), default=None, help="Coverage GeoJSON (writers.coverage) for error vs distance from the track.")
@click.option("--out", "out_dir", type=click.Path(path_type=Path, file_okay=False), default=None, help="Folder for evaluation.png and evaluation.json.")
@click.option("--json", "as_json", is_flag=True, help="Print every figure as JSON.")
def command(depth: Path, truth: Path, confidence: Path | None, coverage: Path | None, out_dir: Path | None, as_json: bool) -> None:
    """Compare DEPTH with --truth: MAE, RMSE, percentiles, bias, coverage, error vs uncertainty."""
    comparison = load_comparison(depth, truth, confidence)
    result = metrics(comparison)
    if coverage is not None:
        from sssbathy.evaluate import error_by_track_distance, tracks_from_coverage

        xs, ys = tracks_from_coverage(coverage)
        import numpy as np

        result["error_by_track_distance"] = error_by_track_distance(comparison, xs, ys, np.arange(0, 80, 5.0))
    result["truth_resampling"] = "GDAL average of the truth over each estimate cell (rasterio.warp.reproject)"
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        with atomic_path(out_dir / "evaluation.json") as tmp:
            tmp.write_text(json.dumps(result, indent=1))
        plot_evaluation(comparison, result, out_dir / "evaluation.png", title=depth.name)
    if as_json:
        click.echo(json.dumps(result, indent=1))
        return
    click.echo(f"cells compared   {result['cells']}  ({100 * result['coverage_share']:.1f}% of truth cells, {result['coverage_area_m2']:.0f} m^2)")
    click.echo(f"MAE              {result['mae_m']:.3f} m")
    click.echo(f"RMSE             {result['rmse_m']:.3f} m")
    click.echo(f"median |error|   {result['median_abs_m']:.3f} m")
    click.echo(f"95% |error|      {result['p95_abs_m']:.3f} m")
    click.echo(f"bias             {result['bias_m']:+.3f} m (estimate - truth)")
    if "sigma_informativeness_ratio" in result:
        click.echo(f"MAE, 10% lowest / highest sigma: {result['mae_lowest_sigma_decile_m']:.3f} / "
                   f"{result['mae_highest_sigma_decile_m']:.3f} m (ratio {result['sigma_informativeness_ratio']:.2f})")
    if out_dir is not None:
        click.echo(f"wrote {out_dir / 'evaluation.png'} and {out_dir / 'evaluation.json'}")
