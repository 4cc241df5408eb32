"""sssbathy plugin providing ``writers.xyz``: the fused grid as ASCII ``easting northing depth``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rasterio.transform import xy

from sssbathy.atomic import atomic_path
from sssbathy.hookspecs import hookimpl
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, RunSummary
from sssbathy.stages.base import Writer


class XyzOptions(StageOptions):
    path: OutputPath = option(description="XYZ text file to write")
    decimals: int = option(2, description="decimals of the depth column", unit="-", ge=0, le=6)
    delimiter: str = option(" ", description="column separator", unit="-")


class XyzWriter(Writer):
    """Write the fused depth grid as ASCII XYZ (cell centres, one line per cell with an estimate)."""

    name = "writers.xyz"
    Options = XyzOptions
    options: XyzOptions

    def outputs(self) -> list[Path]:
        return [self.options.path]

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        if grid is None:
            return []
        rows, cols = np.nonzero(np.isfinite(grid.depth_m) & (grid.count > 0))
        east, north = (np.asarray(v) for v in xy(grid.transform, rows, cols))
        table = np.c_[east, north, grid.depth_m[rows, cols]]
        d = self.options.decimals
        with atomic_path(self.options.path) as tmp:
            np.savetxt(tmp, table, fmt=["%.2f", "%.2f", f"%.{d}f"], delimiter=self.options.delimiter)
        return [self.options.path]


@hookimpl
def sssbathy_register_stages() -> list[type]:
    """The plugin's stages."""
    return [XyzWriter]
