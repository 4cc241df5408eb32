"""``writers.pointcloud``: the placed seabed points as an open3d point cloud (PLY by default)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from pyproj import CRS

from sssbathy.atomic import atomic_path
from sssbathy.readback import points_read_back
from sssbathy.errors import DataError
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer

log = logging.getLogger(__name__)

OPEN3D_SUFFIXES = (".ply", ".pcd", ".xyzn", ".xyzrgb", ".pts")
LAS_SUFFIXES = (".las", ".laz")
SUFFIXES = (*OPEN3D_SUFFIXES, *LAS_SUFFIXES)
LAS_SCALE_M = 0.001  # LAS stores integer coordinates: millimetres


class PointCloudOptions(StageOptions):
    path: OutputPath = option(
        description="point cloud file; format from the suffix: .las / .laz (with the CRS, laspy) or .ply, .pcd, ... (open3d)",
        suffixes=SUFFIXES)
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

    Each point carries a ``sigma`` field (metres) and ``line`` (index of the survey line); colours
    map confidence 1/sigma^2 from low (dark blue) to high (yellow). LAS / LAZ files (LAS 1.4,
    point format 7, millimetre scale) carry the output CRS as WKT and ``sigma`` and ``line`` as
    extra dimensions; the open3d formats carry no CRS.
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

    def line_record(self, product: LineProduct) -> LineProduct:
        return product.without_images(max_points=self.options.max_points)

    def write_line(self, product: LineProduct) -> None:
        p = product.points
        step = max(1, int(np.ceil(p.count / self.options.max_points)))  # 1 for a record made by line_record
        rows = np.c_[p.x[::step], p.y[::step], p.depth_m[::step], p.sigma_m[::step]]
        self._parts.append(np.c_[rows, np.full(len(rows), product.index, dtype=np.float64)])

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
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
        with atomic_path(path, points_read_back(len(data), np.array([data[-1, 0], data[-1, 1], z[-1]]))) as tmp:
            if path.suffix.lower() in LAS_SUFFIXES:
                write_las(tmp, data, z, grid.crs if grid is not None else self.context.crs, compressed=path.suffix.lower() == ".laz")
            else:
                write_open3d(tmp, data, z, path)
        log.info("wrote %d points to %s", len(data), path)
        return [path]


def write_open3d(tmp: Path, data: np.ndarray, z: np.ndarray, path: Path) -> None:
    """Rows ``x, y, depth, sigma, line`` through open3d (format from the suffix of ``tmp``)."""
    import open3d as o3d  # imported here: open3d is slow to import and only this writer needs it

    cloud = o3d.t.geometry.PointCloud()
    cloud.point.positions = o3d.core.Tensor(np.c_[data[:, 0], data[:, 1], z])
    cloud.point.colors = o3d.core.Tensor(confidence_colours(data[:, 3]))
    cloud.point.sigma = o3d.core.Tensor(data[:, 3:4].astype(np.float32))
    cloud.point.line = o3d.core.Tensor(data[:, 4:5].astype(np.int32))
    if not o3d.t.io.write_point_cloud(str(tmp), cloud):
        raise DataError(f"writers.pointcloud: {path}: open3d could not write the point cloud")


def write_las(tmp: Path, data: np.ndarray, z: np.ndarray, crs: CRS | None, compressed: bool) -> None:
    """Rows ``x, y, depth, sigma, line`` as LAS 1.4 (LAZ when ``compressed``, through lazrs) with the CRS as WKT."""
    import laspy  # noqa: PLC0415 (only this writer needs it)

    header = laspy.LasHeader(point_format=7, version="1.4")
    header.scales = np.full(3, LAS_SCALE_M)
    header.offsets = np.floor(np.array([data[:, 0].min(), data[:, 1].min(), z.min()]))
    header.add_extra_dims([laspy.ExtraBytesParams("sigma", np.float32, description="one-sigma depth uncertainty, m"),
                           laspy.ExtraBytesParams("line", np.uint32, description="index of the survey line")])
    if crs is not None:
        header.add_crs(crs)
    las = laspy.LasData(header)
    las.x, las.y, las.z = data[:, 0], data[:, 1], z
    rgb = confidence_colours(data[:, 3]).astype(np.uint16) * 257  # LAS colours are 16 bit
    las.red, las.green, las.blue = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    las.sigma = data[:, 3].astype(np.float32)
    las.line = data[:, 4].astype(np.uint32)
    backend = laspy.LazBackend.Lazrs if compressed else None
    with open(tmp, "wb") as handle:
        las.write(handle, do_compress=compressed, laz_backend=backend)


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
