"""``writers.pointcloud``: the placed seabed points as an open3d point cloud (PLY by default)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from sssbathy.atomic import atomic_path
from sssbathy.errors import DataError
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer

log = logging.getLogger(__name__)

SUFFIXES = (".ply", ".pcd", ".xyzn", ".xyzrgb", ".pts")


class PointCloudOptions(StageOptions):
    path: OutputPath = option(description="point cloud file; format from the suffix (.ply, .pcd, ...)", suffixes=SUFFIXES)
    max_points: int = option(
        2_000_000,
        description="keep at most this many points per line (evenly decimated), to bound memory",
        unit="points",
        gt=0,
    )
    z_positive_up: bool = option(
        False, description="store z as elevation (negative depth) instead of depth positive down"
    )


class PointCloudWriter(Writer):
    """Write placed points (easting, northing, depth) with per-point sigma and a confidence colour.

    Each point carries a ``sigma`` scalar field (metres) and ``line`` (index of the survey line);
    colours map confidence 1/sigma^2 from low (dark blue) to high (yellow).
    """

    name = "writers.pointcloud"
    Options = PointCloudOptions
    options: PointCloudOptions

    def __init__(self, options: PointCloudOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._parts: list[np.ndarray] = []

    @classmethod
    def vertical_direction(cls, options: PointCloudOptions) -> str:  # type: ignore[override]
        return "up" if options.z_positive_up else "down"

    def outputs(self) -> list[Path]:
        return [self.options.path]

    def write_line(self, product: LineProduct) -> None:
        p = product.points
        step = max(1, int(np.ceil(p.count / self.options.max_points)))
        rows = np.c_[p.x[::step], p.y[::step], p.depth_m[::step], p.sigma_m[::step]]
        self._parts.append(np.c_[rows, np.full(len(rows), product.index, dtype=np.float64)])

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        import open3d as o3d  # imported here: open3d is slow to import and only this writer needs it

        path = self.options.path
        if path.suffix.lower() not in SUFFIXES:
            raise DataError(f"writers.pointcloud: {path}: unsupported point cloud suffix (use one of {', '.join(SUFFIXES)})")
        data = np.concatenate(self._parts) if self._parts else np.zeros((0, 5))
        if grid is not None and grid.depth_shift_m is not None:
            data = follow_grid(data, grid)
        if len(data) == 0:
            log.warning("writers.pointcloud: no points placed; %s not written", path)
            return []
        z = -data[:, 2] if self.options.z_positive_up else data[:, 2]
        cloud = o3d.t.geometry.PointCloud()
        cloud.point.positions = o3d.core.Tensor(np.c_[data[:, 0], data[:, 1], z])
        cloud.point.colors = o3d.core.Tensor(confidence_colours(data[:, 3]))
        cloud.point.sigma = o3d.core.Tensor(data[:, 3:4].astype(np.float32))
        cloud.point.line = o3d.core.Tensor(data[:, 4:5].astype(np.int32))
        with atomic_path(path) as tmp:
            if not o3d.t.io.write_point_cloud(str(tmp), cloud):
                raise DataError(f"writers.pointcloud: {path}: open3d could not write the point cloud")
        log.info("wrote %d points to %s", len(data), path)
        return [path]


def follow_grid(data: np.ndarray, grid: FusedGrid) -> np.ndarray:
    """Rows ``x, y, depth, sigma, line`` moved with their cell where the survey check moved the map.

    Every point of a cell moves by that cell's shift, so the points still fuse to the grid; points
    whose cell the blend dropped (the estimator had no weight left) are dropped too.
    """
    row, col, inside = grid.cells(data[:, 0], data[:, 1])
    shift = np.where(inside, grid.depth_shift_m[row, col], np.nan)  # type: ignore[index]
    keep = np.isfinite(shift)
    moved = data[keep].copy()
    moved[:, 2] += shift[keep]
    if not keep.all():
        log.info("writers.pointcloud: %d points in cells the survey check gave to the interpolation left out",
                 int((~keep).sum()))
    return moved


def confidence_colours(sigma: np.ndarray) -> np.ndarray:
    """uint8 RGB per point: log-confidence scaled over its 2nd-98th percentile, dark blue to yellow."""
    logc = -2.0 * np.log10(np.maximum(sigma, 1e-6))
    lo, hi = np.percentile(logc, [2, 98]) if logc.size else (0.0, 1.0)
    t = np.clip((logc - lo) / max(hi - lo, 1e-9), 0.0, 1.0)[:, None]
    low, high = np.array([[40, 20, 120]]), np.array([[250, 230, 30]])
    return (low + t * (high - low)).astype(np.uint8)
