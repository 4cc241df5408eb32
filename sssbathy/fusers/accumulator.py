"""A sparse, tiled per-cell accumulator: memory grows with the covered area, not the point count.

Cells are anchored to multiples of the resolution in the output CRS (cell ``(ix, iy)`` covers
``[ix*res, (ix+1)*res) x [iy*res, (iy+1)*res)``), so grids of different runs at the same
resolution line up cell for cell. Cells are held in square tiles allocated on first use, so the
extent of the survey need not be known before the first line is read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from affine import Affine
from pyproj import CRS
from rasterio.features import geometry_mask
from shapely.geometry.base import BaseGeometry

from sssbathy.products import FusedGrid

TILE = 256


@dataclass
class _Tile:
    count: np.ndarray
    sum_w: np.ndarray
    sum_wz: np.ndarray
    sum_inv_var: np.ndarray

    @classmethod
    def empty(cls) -> _Tile:
        return cls(*(np.zeros(TILE * TILE, dtype=np.float64) for _ in range(4)))


class CellAccumulator:
    """Per-cell sums of count, weight, weight x depth and 1/sigma^2."""

    def __init__(self, resolution_m: float) -> None:
        if resolution_m <= 0:
            raise ValueError("resolution must be positive")
        self.resolution_m = float(resolution_m)
        self._tiles: dict[tuple[int, int], _Tile] = {}
        self.points_added = 0

    def add(self, x: np.ndarray, y: np.ndarray, depth: np.ndarray, weight: np.ndarray, inv_var: np.ndarray) -> None:
        """Add points (all 1-D arrays of equal length)."""
        if x.size == 0:
            return
        ix = np.floor(x / self.resolution_m).astype(np.int64)
        iy = np.floor(y / self.resolution_m).astype(np.int64)
        tx, ty = ix // TILE, iy // TILE
        local = (iy - ty * TILE) * TILE + (ix - tx * TILE)
        # One key per tile; sorting groups the points of each tile together.
        key = (tx - tx.min()) * (int(ty.max() - ty.min()) + 1) + (ty - ty.min())
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        starts = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
        ends = np.r_[starts[1:], key_sorted.size]
        for start, end in zip(starts, ends):
            idx = order[start:end]
            tile_key = (int(tx[idx[0]]), int(ty[idx[0]]))
            tile = self._tiles.get(tile_key)
            if tile is None:
                tile = self._tiles[tile_key] = _Tile.empty()
            cells = local[idx]
            n = TILE * TILE
            tile.count += np.bincount(cells, minlength=n)
            tile.sum_w += np.bincount(cells, weights=weight[idx], minlength=n)
            tile.sum_wz += np.bincount(cells, weights=weight[idx] * depth[idx], minlength=n)
            tile.sum_inv_var += np.bincount(cells, weights=inv_var[idx], minlength=n)
        self.points_added += int(x.size)

    @property
    def memory_bytes(self) -> int:
        """Bytes held by the allocated tiles."""
        return len(self._tiles) * 4 * TILE * TILE * 8

    def grid(self, crs: CRS, aoi: BaseGeometry | None = None) -> FusedGrid | None:
        """Assemble the tiles into one north-up grid cropped to the cells with data."""
        if not self._tiles:
            return None
        keys = np.array(list(self._tiles))
        tx0, ty0 = keys.min(axis=0)
        tx1, ty1 = keys.max(axis=0)
        width, height = (tx1 - tx0 + 1) * TILE, (ty1 - ty0 + 1) * TILE
        planes = np.zeros((4, height, width), dtype=np.float64)
        for (tx, ty), tile in self._tiles.items():
            col = (tx - tx0) * TILE
            row = (ty - ty0) * TILE  # row counted from the south here; flipped below
            for plane, values in zip(planes, (tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var)):
                plane[row : row + TILE, col : col + TILE] = values.reshape(TILE, TILE)
        planes = planes[:, ::-1, :]  # north up
        count, sum_w, sum_wz, sum_inv_var = planes
        rows = np.flatnonzero(count.any(axis=1))
        cols = np.flatnonzero(count.any(axis=0))
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        count, sum_w, sum_wz, sum_inv_var = (p[r0:r1, c0:c1] for p in (count, sum_w, sum_wz, sum_inv_var))
        res = self.resolution_m
        top_iy = ty0 * TILE + height - r0  # iy of the cell row above the top row
        transform = Affine(res, 0.0, (tx0 * TILE + c0) * res, 0.0, -res, top_iy * res)
        with np.errstate(invalid="ignore", divide="ignore"):
            has = (count > 0) & (sum_w > 0)
            depth = np.where(has, sum_wz / np.where(has, sum_w, 1.0), np.nan)
            confidence = np.where(count > 0, sum_inv_var / np.maximum(count, 1), np.nan)
        if aoi is not None:
            outside = geometry_mask([aoi], out_shape=depth.shape, transform=transform, invert=False)
            depth[outside] = np.nan
            confidence[outside] = np.nan
            count = np.where(outside, 0, count)
        return FusedGrid(
            depth_m=depth.astype(np.float32),
            confidence=confidence.astype(np.float32),
            count=count.astype(np.float32),
            transform=transform,
            crs=crs,
            resolution_m=res,
        )
