"""``writers.geotiff``: float32 depth, confidence and count rasters that GDAL and QGIS read."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import rasterio
from rasterio.enums import ColorInterp

from sssbathy import __version__
from sssbathy.atomic import atomic_path
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, RunSummary
from sssbathy.stages.base import Writer

log = logging.getLogger(__name__)

NODATA = -9999.0
TIFF_SUFFIXES = (".tif", ".tiff")

PROFILE = {
    "driver": "GTiff",
    "dtype": "float32",
    "count": 1,
    "nodata": NODATA,
    "tiled": True,
    "blockxsize": 256,
    "blockysize": 256,
    "compress": "deflate",
    "predictor": 3,  # floating-point predictor: much better compression of smooth depths
    "zlevel": 6,
}

BANDS = {
    "depth": ("depth below the water surface, positive down", "m"),
    "confidence": ("mean of 1/sigma^2 of the estimates in the cell", "m^-2"),
    "count": ("number of estimates fused in the cell", "1"),
}


class GeoTiffOptions(StageOptions):
    depth_path: OutputPath = option(description="depth raster to write", suffixes=TIFF_SUFFIXES)
    confidence_path: OutputPath | None = option(None, description="confidence raster to write (none: skip)", suffixes=TIFF_SUFFIXES)
    count_path: OutputPath | None = option(None, description="estimate-count raster to write (none: skip)", suffixes=TIFF_SUFFIXES)


class GeoTiffWriter(Writer):
    """Write the fused grid as tiled, deflate-compressed float32 GeoTIFFs with CRS and nodata.

    Cells without an estimate are nodata (-9999), never 0. Each file carries a band description,
    a unit and the run's settings (as JSON) in its metadata tags.
    """

    name = "writers.geotiff"
    Options = GeoTiffOptions
    options: GeoTiffOptions

    def outputs(self) -> list[Path]:
        o = self.options
        return [p for p in (o.depth_path, o.confidence_path, o.count_path) if p is not None]

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        if grid is None:
            log.warning("writers.geotiff: no cell has an estimate; no raster written")
            return []
        written = []
        o = self.options
        for kind, path, values in (
            ("depth", o.depth_path, grid.depth_m),
            ("confidence", o.confidence_path, grid.confidence),
            ("count", o.count_path, grid.count),
        ):
            if path is None:
                continue
            data = np.where(np.isfinite(values) & (grid.count > 0), values, NODATA).astype(np.float32)
            write_raster(path, data, grid, kind, self.context.settings)
            written.append(path)
        return written


def write_raster(path: Path, data: np.ndarray, grid: FusedGrid, kind: str, settings: dict) -> None:
    """Write one band of ``grid`` atomically (temporary name, then rename)."""
    description, unit = BANDS[kind]
    profile = dict(PROFILE, height=data.shape[0], width=data.shape[1], crs=grid.crs, transform=grid.transform)
    if data.shape[0] < 256 or data.shape[1] < 256:
        # GDAL needs blocks no larger than a small raster would allow; strips are fine there.
        profile.update(tiled=False)
        profile.pop("blockxsize")
        profile.pop("blockysize")
    with atomic_path(path) as tmp:
        with rasterio.open(tmp, "w", **profile) as dst:
            dst.write(data, 1)
            dst.set_band_description(1, description)
            dst.set_band_unit(1, unit)
            dst.colorinterp = [ColorInterp.gray]
            dst.update_tags(
                SSSBATHY_VERSION=__version__,
                SSSBATHY_PRODUCT=kind,
                SSSBATHY_RESOLUTION_M=str(grid.resolution_m),
                SSSBATHY_SETTINGS=json.dumps(settings, default=str, sort_keys=True),
                **grid.notes,
            )
            dst.update_tags(1, UNIT=unit, POSITIVE="down" if kind == "depth" else "")
