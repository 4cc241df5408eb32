"""``writers.geotiff``: depth, uncertainty, confidence and count rasters (Cloud Optimized GeoTIFF) that GDAL and QGIS read."""

from __future__ import annotations

import json
import logging
import tempfile
from pathlib import Path
from typing import Literal

import numpy as np
import rasterio
import rasterio.shutil
from rasterio.enums import ColorInterp
from rasterio.windows import Window

from sssbathy import __version__
from sssbathy.atomic import atomic_path
from sssbathy.readback import raster_reads_back
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, RunSummary, row_blocks, uncertainty_from_confidence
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
    "depth": ("depth below the water surface at survey time, positive down", "m"),
    "elevation": ("elevation relative to the water surface at survey time, positive up", "m"),
    "uncertainty": ("one-sigma uncertainty of the depth: 1 / sqrt(mean of 1/sigma^2 of the estimates in the cell)", "m"),
    "confidence": ("mean of 1/sigma^2 of the estimates in the cell", "m^-2"),
    "count": ("number of estimates fused in the cell", "1"),
}
COUNT_DTYPE = "uint32"  # nodata 0: a cell with no estimate has a count of 0

VERTICAL_REFERENCE = ("the water surface at survey time (sensor depth + slant-range geometry); no tide, sound-speed "
                      "profile or datum reduction is applied")


class GeoTiffOptions(StageOptions):
    depth_path: OutputPath = option(description="depth raster to write (elevation with elevation_up)", suffixes=TIFF_SUFFIXES)
    uncertainty_path: OutputPath | None = option(
        None, description="one-sigma depth uncertainty raster, metres (none: skip)", suffixes=TIFF_SUFFIXES)
    confidence_path: OutputPath | None = option(
        None, description="confidence raster, mean 1/sigma^2 in m^-2 (none: skip)", suffixes=TIFF_SUFFIXES)
    count_path: OutputPath | None = option(None, description="estimate-count raster to write (none: skip)", suffixes=TIFF_SUFFIXES)
    layout: Literal["cog", "tiled"] = option(
        "cog", description="'cog': Cloud Optimized GeoTIFF with overviews (GDAL's COG driver); 'tiled': plain tiled GeoTIFF")
    elevation_up: bool = option(
        False, description="write elevation (negative depth, positive up) instead of depth positive down")


class GeoTiffWriter(Writer):
    """Write the fused grid as GeoTIFFs (Cloud Optimized, with overviews, by default) that GDAL and QGIS read.

    Depth (or elevation) and uncertainty are float32 in metres with nodata -9999, never 0; the
    count is an unsigned integer with nodata 0. Each file carries a band description, a unit, the
    vertical reference (the water surface at survey time: no tide or datum reduction), the run's
    settings (as JSON) and, for a learned estimator, the survey check's figures in its tags.
    """

    name = "writers.geotiff"
    Options = GeoTiffOptions
    options: GeoTiffOptions

    @classmethod
    def vertical_direction(cls, options: GeoTiffOptions) -> str:  # type: ignore[override]
        return "up" if options.elevation_up else "down"

    def outputs(self) -> list[Path]:
        o = self.options
        return [p for p in (o.depth_path, o.uncertainty_path, o.confidence_path, o.count_path) if p is not None]

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        if grid is None:
            log.warning("writers.geotiff: no cell has an estimate; no raster written")
            return []
        o = self.options
        depth_kind = "elevation" if o.elevation_up else "depth"
        written = []
        for kind, path in ((depth_kind, o.depth_path), ("uncertainty", o.uncertainty_path),
                           ("confidence", o.confidence_path), ("count", o.count_path)):
            if path is None:
                continue
            write_raster(path, RasterBand(grid, kind), grid, kind, self.context.settings, cog=o.layout == "cog")
            written.append(path)
        return written


class RasterBand:
    """One band of the grid as written (nodata where the cell has no estimate), made block by block
    of rows, so that writing it needs no copy of the whole grid."""

    def __init__(self, grid: FusedGrid, kind: str) -> None:
        self.grid, self.kind = grid, kind
        self.shape = grid.shape
        self.dtype = np.dtype(COUNT_DTYPE if kind == "count" else np.float32)

    def rows(self, rows: slice) -> np.ndarray:
        """The band's values in ``rows``."""
        g = self.grid
        count, depth = g.count[rows], g.depth_m[rows]
        has = (count > 0) & np.isfinite(depth)
        if self.kind == "count":
            return np.where(has, np.rint(count), 0).astype(COUNT_DTYPE)
        values = {"depth": lambda: depth, "elevation": lambda: -depth, "confidence": lambda: g.confidence[rows],
                  "uncertainty": lambda: uncertainty_from_confidence(g.confidence[rows])}[self.kind]()
        return np.where(has & np.isfinite(values), values, NODATA).astype(np.float32)


class _WholeArray:
    """An array given whole, read by rows like a :class:`RasterBand`."""

    def __init__(self, data: np.ndarray) -> None:
        self.data, self.shape, self.dtype = data, data.shape, data.dtype

    def rows(self, rows: slice) -> np.ndarray:
        return self.data[rows]


def write_raster(path: Path, data: np.ndarray | RasterBand, grid: FusedGrid, kind: str, settings: dict,
                 cog: bool = False) -> None:
    """Write one band of ``grid`` atomically (temporary name, then rename); ``cog``: Cloud Optimized with overviews.

    ``data`` is the band as an array, or a :class:`RasterBand` made and written a block of rows
    at a time. A COG is made by GDAL's COG driver from a tiled GeoTIFF written that way in a
    temporary folder (``TMPDIR``), so neither layout holds a second copy of the grid.
    """
    band = _WholeArray(data) if isinstance(data, np.ndarray) else data
    integer = np.issubdtype(band.dtype, np.integer)
    nodata = 0 if integer else NODATA
    shape = band.shape
    profile = dict(PROFILE, dtype=str(band.dtype), nodata=nodata, predictor=2 if integer else 3)
    if shape[0] < 256 or shape[1] < 256:
        # GDAL needs blocks no larger than a small raster would allow; strips are fine there.
        profile.update(tiled=False)
        profile.pop("blockxsize")
        profile.pop("blockysize")
    profile.update(height=shape[0], width=shape[1], crs=grid.crs, transform=grid.transform)
    with atomic_path(path, raster_reads_back(shape, 1)) as tmp:
        if not cog:
            _write_tiff(tmp, band, profile, grid, kind, settings)
            return
        with tempfile.TemporaryDirectory(prefix="sssbathy-cog-") as scratch:
            source = Path(scratch) / "source.tif"  # read once by the COG driver: not worth compressing
            uncompressed = {key: value for key, value in profile.items() if key not in ("predictor", "zlevel")}
            _write_tiff(source, band, dict(uncompressed, compress="none"), grid, kind, settings)
            rasterio.shutil.copy(source, tmp, driver="COG", compress="deflate", predictor=2 if integer else 3, level=6,
                                 blocksize=256, overviews="auto",
                                 overview_resampling="nearest" if kind == "count" else "average")


def _write_tiff(target: Path, band: RasterBand | _WholeArray, profile: dict, grid: FusedGrid, kind: str,
                settings: dict) -> None:
    """The band into a GeoTIFF of ``profile`` a block of rows at a time, with its description, unit and tags."""
    description, unit = BANDS[kind]
    width = band.shape[1]
    with rasterio.open(target, "w", **profile) as dst:
        for rows in row_blocks(band.shape):
            dst.write(band.rows(rows), 1, window=Window(0, rows.start, width, rows.stop - rows.start))
        dst.set_band_description(1, description)
        dst.set_band_unit(1, unit)
        dst.colorinterp = [ColorInterp.gray]
        dst.update_tags(
            SSSBATHY_VERSION=__version__,
            SSSBATHY_PRODUCT=kind,
            SSSBATHY_RESOLUTION_M=str(grid.resolution_m),
            SSSBATHY_VERTICAL_REFERENCE=VERTICAL_REFERENCE,
            SSSBATHY_SETTINGS=json.dumps(settings, default=str, sort_keys=True),
            **grid.notes,
        )
        positive = {"depth": "down", "elevation": "up", "uncertainty": "", "confidence": "", "count": ""}[kind]
        dst.update_tags(1, UNIT=unit, POSITIVE=positive)
