"""Fused error by distance to the edge of the surveyed area, from the rasters benchmarks/ablation.py left in --work.

    python -m benchmarks.edge_strips --work /tmp/ablation3 [--rows 'fcn 100%;sparse interpolation;flat seabed']

For each survey (D1, D2, D3) and row, the MAE of the fused map against the simulated terrain in
bands of distance (m) from the edge of the surveyed area (the simulator's width x height, without
its apron); negative distances are outside it, in the apron, covered only by the outer lines' far
range. Tells apart how well a method does inside a survey, where lines overlap, from its outer
strips, where one line's far range is all there is.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import rasterio
from rasterio.transform import xy

from benchmarks.ablation import slug

from sssbathy.evaluate import load_comparison  # noqa: E402

BANDS = ((-np.inf, 0.0), (0.0, 15.0), (15.0, 30.0), (30.0, np.inf))


def edge_distance(survey: Path, transform, shape: tuple[int, int]) -> np.ndarray:
    """Distance (m) of each cell centre from the surveyed area's edge, positive inside."""
    settings = json.loads((survey / "manifest.json").read_text())["settings"]
    apron = float(settings.get("apron_m", 0.0))
    with rasterio.open(survey / "terrain.tif") as terrain:
        b = terrain.bounds
    west, south, east, north = b.left + apron, b.bottom + apron, b.right - apron, b.top - apron
    rows, cols = np.indices(shape)
    xs, ys = (np.asarray(v).reshape(shape) for v in xy(transform, rows.ravel(), cols.ravel()))
    return np.minimum.reduce([xs - west, east - xs, ys - south, north - ys])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="the --work folder of benchmarks/ablation.py")
    parser.add_argument("--rows", default="fcn 100%;sparse interpolation;flat seabed")
    args = parser.parse_args()
    rows = args.rows.split(";")
    header = "| survey | row | all cells | " + " | ".join(
        ("outside" if lo == -np.inf else f"{lo:g}-{hi:g} m inside") for lo, hi in BANDS) + " |"
    print("MAE (m) of the fused map by distance to the surveyed area's edge; (share of cells)")
    print(header)
    print("|" + " --- |" * (len(BANDS) + 3))
    for survey in sorted(p for p in args.work.iterdir() if (p / "manifest.json").is_file()):
        for row in rows:
            depth = survey / "runs" / f"{slug(row)}.tif"
            if not depth.is_file():
                sys.exit(f"{depth}: missing; run benchmarks/ablation.py --work {args.work} first")
            c = load_comparison(depth, survey / "terrain.tif")
            both = np.isfinite(c.estimate) & np.isfinite(c.truth)
            err = np.abs(c.estimate - c.truth)
            edge = edge_distance(survey, c.transform, c.estimate.shape)
            cells = [f"{err[both].mean():.3f}"]
            for lo, hi in BANDS:
                sel = both & (edge >= lo) & (edge < hi)
                cells.append(f"{err[sel].mean():.3f} ({sel.sum() / both.sum():.0%})" if sel.any() else "-")
            print(f"| {survey.name} | {row} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
