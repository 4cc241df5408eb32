"""Reading a single-band GeoTIFF (terrain, truth) and sampling it bilinearly at map positions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio
from affine import Affine
from pyproj import CRS
from rasterio.errors import RasterioIOError

from sssbathy.errors import DataFileError


class Raster:
    """A north-up single-band raster in memory, NaN where nodata."""

    def __init__(self, values: np.ndarray, transform: Affine, crs: CRS, path: Path | None = None) -> None:
        if transform.b != 0 or transform.d != 0 or transform.e >= 0:
            raise DataFileError(f"{path}: only north-up rasters without rotation are supported")
        self.values = values.astype(np.float32)
        self.transform = transform
        self.crs = crs
        self.path = path

    @classmethod
    def open(cls, path: Path, band: int = 1) -> Raster:
        """Read ``band`` of the raster at ``path``; DataFileError naming the file on failure."""
        try:
            with rasterio.open(path) as src:
                if src.crs is None:
                    raise DataFileError(f"{path}: raster has no CRS")
                data = src.read(band, masked=True)
                values = np.where(np.ma.getmaskarray(data), np.nan, data.filled(0)).astype(np.float32)
                return cls(values, src.transform, CRS.from_user_input(src.crs), path)
        except RasterioIOError as error:
            raise DataFileError(f"{path}: cannot read raster ({error})") from error

    @property
    def cell_m(self) -> float:
        return float(self.transform.a)

    def sample(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear value at (x, y) (cell centres as nodes); NaN outside or next to nodata."""
        t = self.transform
        col = (np.asarray(x) - t.c) / t.a - 0.5
        row = (np.asarray(y) - t.f) / t.e - 0.5
        rows, cols = self.values.shape
        inside = (col >= 0) & (row >= 0) & (col <= cols - 1) & (row <= rows - 1)
        c0 = np.clip(np.floor(col), 0, cols - 2).astype(np.int64)
        r0 = np.clip(np.floor(row), 0, rows - 2).astype(np.int64)
        fc = np.clip(col - c0, 0.0, 1.0)
        fr = np.clip(row - r0, 0.0, 1.0)
        v = self.values
        out = (v[r0, c0] * (1 - fc) + v[r0, c0 + 1] * fc) * (1 - fr) + (v[r0 + 1, c0] * (1 - fc) + v[r0 + 1, c0 + 1] * fc) * fr
        return np.where(inside, out, np.nan)
