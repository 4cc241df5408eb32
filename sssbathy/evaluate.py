"""Comparing a depth raster with a truth raster (multibeam, or a simulator's terrain).

The truth is resampled onto the estimate's grid with GDAL's ``average`` resampling
(``rasterio.warp.reproject``; any CRS and resolution): each estimate cell gets the mean of the
truth over the cell's area, which is what a fused cell estimates. Cells where either has no data
are left out. Metrics (metres): MAE, RMSE, median and 95th-percentile absolute error, bias
(estimate - truth), coverage (share of truth cells with an estimate, and the area), the error
against distance from the nearest track (when tracks are given) and against the predicted
uncertainty (when a confidence raster is given; uncertainty = 1/sqrt(confidence)).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rasterio
from rasterio.enums import Resampling
from rasterio.warp import reproject

from sssbathy.errors import DataFileError


@dataclass
class Comparison:
    """Estimate and truth on the estimate's grid (NaN where none)."""

    estimate: np.ndarray
    truth: np.ndarray
    confidence: np.ndarray | None
    transform: Any
    crs: Any
    cell_area_m2: float


def _read(path: Path) -> tuple[np.ndarray, Any, Any]:
    try:
        with rasterio.open(path) as src:
            data = src.read(1, masked=True)
            if src.crs is None:
                raise DataFileError(f"{path}: raster has no CRS")
            return np.where(np.ma.getmaskarray(data), np.nan, data.filled(0)).astype(np.float64), src.transform, src.crs
    except rasterio.errors.RasterioIOError as error:
        raise DataFileError(f"{path}: cannot read raster ({error})") from error


def load_comparison(depth: Path, truth: Path, confidence: Path | None = None) -> Comparison:
    """Read ``depth`` and resample ``truth`` onto its grid (cell averages)."""
    estimate, transform, crs = _read(depth)
    truth_values, truth_transform, truth_crs = _read(truth)
    on_grid = np.full(estimate.shape, np.nan)
    reproject(truth_values, on_grid, src_transform=truth_transform, src_crs=truth_crs, dst_transform=transform,
              dst_crs=crs, resampling=Resampling.average, src_nodata=np.nan, dst_nodata=np.nan)
    conf = None
    if confidence is not None:
        conf, conf_transform, _ = _read(confidence)
        if conf.shape != estimate.shape or conf_transform != transform:
            raise DataFileError(f"{confidence}: confidence raster is not on the depth raster's grid")
    return Comparison(estimate, on_grid, conf, transform, crs, abs(transform.a * transform.e))


def metrics(c: Comparison, bins: int = 10) -> dict[str, Any]:
    """Every figure of the comparison (see the module docs)."""
    both = np.isfinite(c.estimate) & np.isfinite(c.truth)
    if not both.any():
        raise DataFileError("the estimate and the truth share no cell")
    err = c.estimate[both] - c.truth[both]
    a = np.abs(err)
    truth_cells = int(np.isfinite(c.truth).sum())
    out: dict[str, Any] = {
        "cells": int(both.sum()),
        "mae_m": float(a.mean()),
        "rmse_m": float(np.sqrt(np.mean(err**2))),
        "median_abs_m": float(np.median(a)),
        "p95_abs_m": float(np.percentile(a, 95)),
        "bias_m": float(err.mean()),
        "coverage_share": float(both.sum() / max(truth_cells, 1)),
        "coverage_area_m2": float(both.sum() * c.cell_area_m2),
        "estimate_area_m2": float(np.isfinite(c.estimate).sum() * c.cell_area_m2),
    }
    if c.confidence is not None:
        conf = c.confidence[both]
        ok = np.isfinite(conf) & (conf > 0)
        sigma = 1.0 / np.sqrt(conf[ok])
        aa = a[ok]
        edges = np.unique(np.quantile(sigma, np.linspace(0, 1, bins + 1)))
        table = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (sigma >= lo) & (sigma <= hi)
            if sel.any():
                table.append({"sigma_lo_m": float(lo), "sigma_hi_m": float(hi), "cells": int(sel.sum()),
                              "mae_m": float(aa[sel].mean()), "rmse_m": float(np.sqrt(np.mean(aa[sel] ** 2)))})
        out["error_by_sigma"] = table
        lo10, hi10 = np.quantile(sigma, [0.1, 0.9])
        low, high = aa[sigma <= lo10], aa[sigma >= hi10]
        if low.size and high.size:
            out["mae_lowest_sigma_decile_m"] = float(low.mean())
            out["mae_highest_sigma_decile_m"] = float(high.mean())
            out["sigma_informativeness_ratio"] = float(high.mean() / max(low.mean(), 1e-12))
    return out


def error_by_track_distance(c: Comparison, track_x: np.ndarray, track_y: np.ndarray, edges_m: np.ndarray) -> list[dict[str, float]]:
    """MAE in bands of distance (m) from the nearest track point."""
    from scipy.spatial import cKDTree

    both = np.isfinite(c.estimate) & np.isfinite(c.truth)
    rows, cols = np.nonzero(both)
    xs, ys = rasterio.transform.xy(c.transform, rows, cols)
    distance, _ = cKDTree(np.c_[track_x, track_y]).query(np.c_[xs, ys])
    err = np.abs(c.estimate[both] - c.truth[both])
    table = []
    for lo, hi in zip(edges_m[:-1], edges_m[1:]):
        sel = (distance >= lo) & (distance < hi)
        if sel.any():
            table.append({"from_m": float(lo), "to_m": float(hi), "cells": int(sel.sum()), "mae_m": float(err[sel].mean())})
    return table


def tracks_from_coverage(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices of the track lines in a coverage GeoJSON written by ``writers.coverage``."""
    import json

    doc = json.loads(Path(path).read_text())
    xs, ys = [], []
    for feature in doc.get("features", []):
        if feature.get("properties", {}).get("kind") == "track":
            coords = np.asarray(feature["geometry"]["coordinates"], dtype=np.float64)
            xs.append(coords[:, 0])
            ys.append(coords[:, 1])
    if not xs:
        raise DataFileError(f"{path}: no track lines (written by writers.coverage)")
    return np.concatenate(xs), np.concatenate(ys)
