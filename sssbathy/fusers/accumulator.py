"""A sparse, tiled per-cell accumulator: memory grows with the covered area, not the point count.

Cells are anchored to multiples of the resolution in the output CRS (cell ``(ix, iy)`` covers
``[ix*res, (ix+1)*res) x [iy*res, (iy+1)*res)``), so grids of different runs at the same
resolution line up cell for cell. Cells are held in square tiles allocated on first use, so the
extent of the survey need not be known before the first line is read.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from affine import Affine
from pyproj import CRS
from rasterio.features import geometry_mask
from shapely.geometry.base import BaseGeometry

from sssbathy.errors import DataError
from sssbathy.products import FusedGrid

TILE = 256
DENSE_LIMIT = 16_000_000  # cells of one chunk's bounding box summed densely (128 MB of float64 sums)
MAX_GRID_CELLS = 200_000_000  # 2.4 GB of float32 outputs; 5 x 5 km at 0.5 m is 10^8 cells
CHUNK = 1 << 16  # points summed together: a few pings of a line, whose sums stay in cache (benchmarks/speed.py)


@dataclass
class _Tile:
    count: np.ndarray
    sum_w: np.ndarray
    sum_wz: np.ndarray
    sum_inv_var: np.ndarray

    @classmethod
    def empty(cls) -> _Tile:
        return cls(*(np.zeros(TILE * TILE, dtype=np.float64) for _ in range(4)))


class TilesOnDisk:
    """Tiles kept in a folder, one ``.npy`` file each, with one tile in memory at a time.

    The survey's sums when its lines are merged (see :meth:`CellAccumulator.keep_on_disk`): a
    survey's tiles are 32 bytes a covered cell, a line's a few of them. Used like the dict of
    tiles it replaces: :meth:`get` loads a tile, assigning a tile writes it back.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)
        for stale in folder.glob("*.npy"):  # a run stopped before: its merged lines are merged again
            stale.unlink()
        self._keys: dict[tuple[int, int], None] = {}  # in order of first use, as a dict's keys

    def _path(self, key: tuple[int, int]) -> Path:
        return self.folder / f"{key[0]}_{key[1]}.npy"

    def get(self, key: tuple[int, int]) -> _Tile | None:
        """The tile at ``key`` read from its file (None: no such tile)."""
        if key not in self._keys:
            return None
        return _Tile(*np.load(self._path(key)))

    def __setitem__(self, key: tuple[int, int], tile: _Tile) -> None:
        try:
            np.save(self._path(key), np.stack([tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var]))
        except OSError as error:  # a full scratch disk: one line, and where to put the sums instead
            raise DataError(f"{self._path(key)}: could not keep the survey's sums there ({error.strerror or error}); "
                            f"set TMPDIR to a folder on a disk with room (32 bytes a covered cell)") from None
        self._keys[key] = None

    def __contains__(self, key: object) -> bool:
        return key in self._keys

    def __len__(self) -> int:
        return len(self._keys)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        return iter(list(self._keys))

    def count_planes(self) -> Iterator[tuple[tuple[int, int], np.ndarray]]:
        """Each tile's count plane, mapped from its file (the other planes are not read)."""
        for key in list(self._keys):
            yield key, np.load(self._path(key), mmap_mode="r")[0]

    def items(self) -> Iterator[tuple[tuple[int, int], _Tile]]:
        """Each tile in turn, read when it is reached."""
        for key in list(self._keys):
            yield key, _Tile(*np.load(self._path(key)))


def _offsets(values: np.ndarray, inv: float, origin: int) -> np.ndarray:
    """``floor(values * inv) - origin`` for values at or above ``origin / inv``, as int64."""
    scaled = np.multiply(values, inv)
    np.subtract(scaled, origin, out=scaled)
    return scaled.astype(np.int64)


def _cells(values: np.ndarray, inv: float) -> np.ndarray:
    """Cell index ``floor(values * inv)`` as int64 (negative coordinates included)."""
    return np.floor(np.multiply(values, inv)).astype(np.int64)


def _chunk_sums(x: np.ndarray, y: np.ndarray, depth: np.ndarray, weight: np.ndarray, inv_var: np.ndarray | None,
                inv: float) -> tuple[list[np.ndarray], int, int, int, int] | None:
    """Per-cell count, sum w, sum w z and sum 1/sigma^2 over the bounding box of one chunk of points.

    Returns the four ``(height, width)`` planes and the box (corner cell ``x0, y0``), or None when
    the box would exceed ``DENSE_LIMIT`` cells. ``inv_var`` None means it is ``weight``.
    """
    x0, y0 = int(np.floor(x.min() * inv)), int(np.floor(y.min() * inv))
    width = int(np.floor(x.max() * inv)) - x0 + 1
    height = int(np.floor(y.max() * inv)) - y0 + 1
    size = width * height
    if size > DENSE_LIMIT:
        return None
    flat = _offsets(y, inv, y0)
    flat *= width
    flat += _offsets(x, inv, x0)
    sums = [np.bincount(flat, minlength=size).astype(np.float64),
            np.bincount(flat, weights=weight, minlength=size),
            np.bincount(flat, weights=weight * depth, minlength=size)]
    sums.append(sums[1] if inv_var is None else np.bincount(flat, weights=inv_var, minlength=size))
    return [v.reshape(height, width) for v in sums], x0, y0, width, height


def aoi_window(bounds: tuple[float, float, float, float], resolution_m: float) -> tuple[int, int, int, int]:
    """Cells ``(ix0, iy0, ix1, iy1)`` (the ends exclusive) of a grid over ``bounds`` snapped outward to the lattice."""
    minx, miny, maxx, maxy = bounds
    return (int(np.floor(minx / resolution_m)), int(np.floor(miny / resolution_m)),
            int(np.ceil(maxx / resolution_m)), int(np.ceil(maxy / resolution_m)))


def tile_window(bounds: tuple[float, float, float, float], resolution_m: float) -> tuple[int, int, int, int]:
    """Cells ``(ix0, iy0, ix1, iy1)`` (the ends exclusive) of the tiles that points within ``bounds``
    fall in: the most that :meth:`CellAccumulator.grid` assembles, without an AOI, for such points."""
    minx, miny, maxx, maxy = bounds
    tx0, ty0 = int(np.floor(minx / resolution_m)) // TILE, int(np.floor(miny / resolution_m)) // TILE
    tx1, ty1 = int(np.floor(maxx / resolution_m)) // TILE + 1, int(np.floor(maxy / resolution_m)) // TILE + 1
    return tx0 * TILE, ty0 * TILE, tx1 * TILE, ty1 * TILE


def grid_too_large(width: int, height: int, resolution_m: float, max_cells: int) -> str:
    """The message for a grid of ``width x height`` cells over the ``max_cells`` bound."""
    return (f"the grid would be {width} x {height} cells of {resolution_m:g} m ({width * resolution_m / 1000:.1f} x "
            f"{height * resolution_m / 1000:.1f} km), more than grid.max_cells ({max_cells:.3g}): a navigation jump, "
            "positions in the wrong CRS, or a survey that needs grid.aoi to cut it or grid.max_cells to raise it")


class CellAccumulator:
    """Per-cell sums of count, weight, weight x depth and 1/sigma^2."""

    def __init__(self, resolution_m: float) -> None:
        if resolution_m <= 0:
            raise ValueError("resolution must be positive")
        self.resolution_m = float(resolution_m)
        self._tiles: dict[tuple[int, int], _Tile] | TilesOnDisk = {}
        self.points_added = 0

    def keep_on_disk(self, folder: Path) -> None:
        """From now on hold the tiles in ``folder`` (emptied first; :class:`TilesOnDisk`) instead
        of in memory, for an accumulator that only merges others' tiles and assembles the grid:
        the run's reduce then holds one tile at a time, whatever the survey's area. Nothing may
        have been added yet."""
        if self._tiles:
            raise ValueError("keep_on_disk: the accumulator holds tiles already")
        self._tiles = TilesOnDisk(folder)

    def add(self, x: np.ndarray, y: np.ndarray, depth: np.ndarray, weight: np.ndarray, inv_var: np.ndarray) -> None:
        """Add points (all 1-D arrays of equal length).

        Points are summed in chunks of consecutive points. A line's points come ping by ping,
        so a chunk covers a short stretch of the line: its bounding box is small, its per-cell
        sums and temporaries stay in cache, and it is added into the tiles it touches. Chunks
        are summed on two threads (numpy releases the GIL in these loops) but always added in
        chunk order, so the result does not depend on timing.
        """
        same = weight is inv_var
        finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(depth) & np.isfinite(weight)
        if not same:
            finite &= np.isfinite(inv_var)
        if not finite.all():  # a point placed from a corrupt value: no cell to put it in
            x, y, depth, weight = x[finite], y[finite], depth[finite], weight[finite]
            inv_var = weight if same else inv_var[finite]
        n = x.size
        if n == 0:
            return
        inv = 1.0 / self.resolution_m
        chunks = [slice(i, min(i + CHUNK, n)) for i in range(0, n, CHUNK)]

        def part(sl: slice) -> tuple | None:
            return _chunk_sums(x[sl], y[sl], depth[sl], weight[sl], None if same else inv_var[sl], inv)

        with ThreadPoolExecutor(2) if len(chunks) > 1 else nullcontext() as pool:
            results = pool.map(part, chunks) if pool else map(part, chunks)
            for sl, result in zip(chunks, results):
                if result is None:  # a chunk spread too thinly for a dense box: sort it into tiles
                    self._add_sorted(_cells(x[sl], inv), _cells(y[sl], inv), depth[sl], weight[sl], inv_var[sl])
                else:
                    self._add_planes(*result)
        self.points_added += int(n)

    def _add_planes(self, planes: list[np.ndarray], x0: int, y0: int, width: int, height: int) -> None:
        """Add a dense block of per-cell sums (corner cell ``x0, y0``) into the tiles it overlaps."""
        for ty in range(y0 // TILE, (y0 + height - 1) // TILE + 1):
            for tx in range(x0 // TILE, (x0 + width - 1) // TILE + 1):
                gx0, gy0 = max(x0, tx * TILE), max(y0, ty * TILE)
                gx1, gy1 = min(x0 + width, (tx + 1) * TILE), min(y0 + height, (ty + 1) * TILE)
                box = (slice(gy0 - y0, gy1 - y0), slice(gx0 - x0, gx1 - x0))
                if not planes[0][box].any():
                    continue
                tile = self._tiles.get((tx, ty))
                if tile is None:
                    tile = self._tiles[(tx, ty)] = _Tile.empty()
                inner = (slice(gy0 - ty * TILE, gy1 - ty * TILE), slice(gx0 - tx * TILE, gx1 - tx * TILE))
                for target, plane in zip((tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var), planes):
                    target.reshape(TILE, TILE)[inner] += plane[box]
                self._tiles[(tx, ty)] = tile  # written back when the tiles are on disk

    def _add_sorted(self, ix, iy, depth, weight, inv_var) -> None:
        tx, ty = ix // TILE, iy // TILE
        local = (iy - ty * TILE) * TILE + (ix - tx * TILE)
        # One key per tile; sorting groups the points of each tile together.
        key = (tx - tx.min()) * (int(ty.max() - ty.min()) + 1) + (ty - ty.min())
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        starts = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
        ends = np.r_[starts[1:], key_sorted.size]
        n = TILE * TILE
        for start, end in zip(starts, ends):
            idx = order[start:end]
            tile_key = (int(tx[idx[0]]), int(ty[idx[0]]))
            tile = self._tiles.get(tile_key)
            if tile is None:
                tile = self._tiles[tile_key] = _Tile.empty()
            cells = local[idx]
            tile.count += np.bincount(cells, minlength=n)
            tile.sum_w += np.bincount(cells, weights=weight[idx], minlength=n)
            tile.sum_wz += np.bincount(cells, weights=weight[idx] * depth[idx], minlength=n)
            tile.sum_inv_var += np.bincount(cells, weights=inv_var[idx], minlength=n)
            self._tiles[tile_key] = tile  # written back when the tiles are on disk

    def merge(self, other: CellAccumulator) -> None:
        """Add ``other``'s sums (a line's, from wherever it was processed) into these, tile by tile.

        Lines are fused as one accumulator each and merged in line order, so that a survey gives
        the same sums to the last bit whichever process summed each line (floating-point addition
        depends on the order; within a tile each cell is added once per line).
        """
        if other.resolution_m != self.resolution_m:
            raise ValueError(f"cannot merge sums at {other.resolution_m} m into sums at {self.resolution_m} m")
        for key, tile in other._tiles.items():
            mine = self._tiles.get(key)
            if mine is None:
                self._tiles[key] = _Tile(*(values.copy() for values in (tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var)))
                continue
            for target, values in zip((mine.count, mine.sum_w, mine.sum_wz, mine.sum_inv_var),
                                      (tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var)):
                target += values
            self._tiles[key] = mine  # written back when the tiles are on disk
        self.points_added += other.points_added

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The sums as plain arrays (tile keys ``(n, 2)``, tiles ``(n, 4, TILE * TILE)``), e.g. for an npz file."""
        keys = sorted(self._tiles)
        tiles = np.stack([np.stack([t.count, t.sum_w, t.sum_wz, t.sum_inv_var]) for t in map(self._tiles.get, keys)]) \
            if keys else np.zeros((0, 4, TILE * TILE))
        return {"resolution_m": np.array(self.resolution_m), "tile_keys": np.array(keys, dtype=np.int64).reshape(-1, 2),
                "tiles": tiles, "points_added": np.array(self.points_added)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> CellAccumulator:
        """The accumulator :meth:`to_arrays` described (ValueError when the arrays do not fit together)."""
        keys, tiles = np.asarray(arrays["tile_keys"]), np.asarray(arrays["tiles"], dtype=np.float64)
        if keys.ndim != 2 or keys.shape[1] != 2 or tiles.shape != (len(keys), 4, TILE * TILE):
            raise ValueError(f"tile keys {keys.shape} and tiles {tiles.shape} do not fit together")
        accumulator = cls(float(arrays["resolution_m"]))
        for (tx, ty), planes in zip(keys.tolist(), tiles):
            accumulator._tiles[(int(tx), int(ty))] = _Tile(*(plane.copy() for plane in planes))
        accumulator.points_added = int(arrays["points_added"])
        return accumulator

    def _data_window(self) -> tuple[int, int, int, int] | None:
        """Cells ``(ix0, iy0, ix1, iy1)`` (the ends exclusive) of the smallest box holding every cell
        with a count, from the count planes alone (None: no cell has one)."""
        ix0 = iy0 = np.iinfo(np.int64).max
        ix1 = iy1 = np.iinfo(np.int64).min
        for (tx, ty), count in self._count_planes():
            plane = count.reshape(TILE, TILE)
            rows, cols = np.flatnonzero(plane.any(axis=1)), np.flatnonzero(plane.any(axis=0))
            if rows.size:
                iy0, iy1 = min(iy0, ty * TILE + int(rows[0])), max(iy1, ty * TILE + int(rows[-1]) + 1)
                ix0, ix1 = min(ix0, tx * TILE + int(cols[0])), max(ix1, tx * TILE + int(cols[-1]) + 1)
        return None if ix1 < ix0 else (ix0, iy0, ix1, iy1)

    def _count_planes(self) -> Iterator[tuple[tuple[int, int], np.ndarray]]:
        if isinstance(self._tiles, TilesOnDisk):
            yield from self._tiles.count_planes()
        else:
            for key, tile in self._tiles.items():
                yield key, tile.count

    @property
    def memory_bytes(self) -> int:
        """Bytes of memory held by the allocated tiles (none while they are on disk)."""
        return 0 if isinstance(self._tiles, TilesOnDisk) else self.tile_bytes

    @property
    def tile_bytes(self) -> int:
        """Bytes of the allocated tiles, wherever they are held."""
        return len(self._tiles) * 4 * TILE * TILE * 8

    def grid(self, crs: CRS, aoi: BaseGeometry | None = None, max_cells: int = MAX_GRID_CELLS) -> FusedGrid | None:
        """Assemble the tiles into one north-up grid: the cells with data, or, with an ``aoi``, its
        bounds snapped outward to the lattice, so that every run over the same AOI at the same
        resolution has the same transform and shape, whichever cells got data.

        A grid of more than ``max_cells`` cells is refused (DataError) before anything is allocated.
        """
        if not self._tiles:
            return None
        res = self.resolution_m
        if aoi is not None:
            ix0, iy0, ix1, iy1 = aoi_window(aoi.bounds, res)
        else:
            keys = np.array(list(self._tiles))
            ix0, iy0 = (keys.min(axis=0) * TILE).tolist()
            ix1, iy1 = ((keys.max(axis=0) + 1) * TILE).tolist()
        width, height = ix1 - ix0, iy1 - iy0
        if width * height > max_cells:
            raise DataError(grid_too_large(width, height, res, max_cells))
        if aoi is None:  # the cells with data, found first so that the outputs are made at their size
            extent = self._data_window()
            if extent is None:
                return None
            ix0, iy0, ix1, iy1 = extent
            width, height = ix1 - ix0, iy1 - iy0
        # Each tile's cells are finished (mean depth, mean 1/sigma^2) into the float32 outputs
        # directly: no dense float64 sums of the whole grid, so the peak is the outputs (12 bytes a
        # cell) and one tile. Row 0 of the outputs is the northern edge.
        depth = np.full((height, width), np.nan, dtype=np.float32)
        confidence = np.full((height, width), np.nan, dtype=np.float32)
        count = np.zeros((height, width), dtype=np.float32)
        for (tx, ty), tile in self._tiles.items():
            gx0, gy0 = max(ix0, tx * TILE), max(iy0, ty * TILE)
            gx1, gy1 = min(ix1, (tx + 1) * TILE), min(iy1, (ty + 1) * TILE)
            if gx0 >= gx1 or gy0 >= gy1:
                continue
            inner = (slice(gy0 - ty * TILE, gy1 - ty * TILE), slice(gx0 - tx * TILE, gx1 - tx * TILE))
            n, w, wz, inv_var = (values.reshape(TILE, TILE)[inner][::-1] for values in
                                 (tile.count, tile.sum_w, tile.sum_wz, tile.sum_inv_var))
            window = (slice(iy1 - gy1, iy1 - gy0), slice(gx0 - ix0, gx1 - ix0))
            with np.errstate(invalid="ignore", divide="ignore"):
                has = (n > 0) & (w > 0)
                depth[window] = np.where(has, wz / np.where(has, w, 1.0), np.nan)
                confidence[window] = np.where(n > 0, inv_var / np.maximum(n, 1), np.nan)
            count[window] = n
        transform = Affine(res, 0.0, ix0 * res, 0.0, -res, iy1 * res)  # iy1: the cell row above the top row
        if aoi is not None:
            outside = geometry_mask([aoi], out_shape=depth.shape, transform=transform, invert=False)
            depth[outside] = np.nan
            confidence[outside] = np.nan
            count = np.where(outside, 0, count)
        return FusedGrid(
            depth_m=depth,
            confidence=confidence,
            count=count,
            transform=transform,
            crs=crs,
            resolution_m=res,
        )
