"""``writers.bag``: the fused grid as a Bathymetric Attributed Grid (BAG), the hydrographic delivery format."""

from __future__ import annotations

import datetime as dt
import logging
from pathlib import Path

import numpy as np
import rasterio
from pyproj import CRS
from pyproj.enums import WktVersion
from rasterio.windows import Window

from sssbathy import __version__
from sssbathy.atomic import atomic_path
from sssbathy.readback import raster_reads_back
from sssbathy.crs import horizontal_crs
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, RunSummary, row_blocks, uncertainty_from_confidence
from sssbathy.stages.base import Writer

log = logging.getLogger(__name__)

BAG_NODATA = 1_000_000.0  # the BAG specification's no-data value for both layers
INSTANTANEOUS_WATER_LEVEL_HEIGHT = 5829  # EPSG: what the elevations are relative to (no tide reduction)


class BagOptions(StageOptions):
    path: OutputPath = option(description="BAG file to write", suffixes=(".bag",))
    abstract: str = option("Bathymetry from sidescan sonar (sssbathy)", description="the metadata's abstract")
    individual_name: str = option("unknown", description="responsible party recorded in the metadata")
    organisation_name: str = option("unknown", description="organisation recorded in the metadata")


class BagWriter(Writer):
    """Write elevation (positive up, metres) and its one-sigma uncertainty through GDAL's BAG driver.

    The BAG's two layers are the fused grid's negated depth and :attr:`FusedGrid.uncertainty_m`,
    with the specification's no-data value 1000000. Its ISO 19115 metadata comes from GDAL's
    template, filled with the abstract, the responsible party, the date and the horizontal CRS;
    the vertical CRS is EPSG:5829 (Instantaneous Water Level height): sssbathy applies no tide
    or datum reduction, so the elevations are relative to the water surface at survey time.
    """

    name = "writers.bag"
    Options = BagOptions
    options: BagOptions

    @classmethod
    def vertical_direction(cls, options: BagOptions) -> str:  # type: ignore[override]
        return "up"

    def outputs(self) -> list[Path]:
        return [self.options.path]

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        if grid is None:
            log.warning("writers.bag: no cell has an estimate; %s not written", self.options.path)
            return []
        o = self.options
        profile = {
            "driver": "BAG", "dtype": "float32", "count": 2, "width": grid.shape[1], "height": grid.shape[0],
            "crs": horizontal_crs(grid.crs), "transform": grid.transform, "nodata": BAG_NODATA,
            "VAR_ABSTRACT": o.abstract, "VAR_INDIVIDUAL_NAME": o.individual_name,
            "VAR_ORGANISATION_NAME": o.organisation_name, "VAR_DATE": dt.date.today().isoformat(),
            "VAR_VERT_WKT": CRS.from_epsg(INSTANTANEOUS_WATER_LEVEL_HEIGHT).to_wkt(WktVersion.WKT1_GDAL),
            "VAR_PROCESS_STEP_DESCRIPTION": f"sssbathy {__version__}: sidescan sonar to depth, fused per cell",
        }
        with atomic_path(o.path, raster_reads_back(grid.shape, 2)) as tmp:
            with rasterio.open(tmp, "w", **profile) as dst:
                for rows in row_blocks(grid.shape):  # a block of rows at a time: no copy of the whole grid
                    elevation, uncertainty = bag_layers(grid, rows)
                    window = Window(0, rows.start, grid.shape[1], rows.stop - rows.start)
                    dst.write(elevation, 1, window=window)
                    dst.write(uncertainty, 2, window=window)
        log.info("wrote %s (%d x %d cells)", o.path, grid.shape[1], grid.shape[0])
        return [o.path]


def bag_layers(grid: FusedGrid, rows: slice) -> tuple[np.ndarray, np.ndarray]:
    """Elevation (negated depth) and uncertainty of ``rows`` of the grid, :data:`BAG_NODATA` where a
    cell has no estimate."""
    depth, uncertainty = grid.depth_m[rows], uncertainty_from_confidence(grid.confidence[rows])
    has = (grid.count[rows] > 0) & np.isfinite(depth) & np.isfinite(uncertainty)
    return (np.where(has, -depth, BAG_NODATA).astype(np.float32),
            np.where(has, uncertainty, BAG_NODATA).astype(np.float32))
