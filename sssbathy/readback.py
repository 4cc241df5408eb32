"""Reading a written output back, to check it is whole before it replaces the previous one (sssbathy.atomic)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import rasterio
from rasterio.windows import Window


def raster_reads_back(shape: tuple[int, int], bands: int) -> Callable[[Path], None]:
    """A check that a raster has ``shape`` (rows, cols) and ``bands`` bands and that the last row of
    each band decodes (a file cut short by a full disk loses its last blocks first)."""

    def verify(path: Path) -> None:
        with rasterio.open(path) as src:
            if (src.height, src.width) != tuple(shape) or src.count != bands:
                raise ValueError(f"{src.height} x {src.width} x {src.count} instead of {shape[0]} x {shape[1]} x {bands}")
            last = Window(0, src.height - 1, src.width, 1)
            for band in range(1, bands + 1):
                src.read(band, window=last)

    return verify


def points_read_back(count: int, last_xyz: np.ndarray | None = None) -> Callable[[Path], None]:
    """A check that a point cloud (LAS/LAZ through laspy, others through open3d) holds ``count`` points
    and, with ``last_xyz``, that its last point is that one (within a millimetre): a PLY cut short by
    a full disk reads back with all its points, the missing ones zero."""

    def verify(path: Path) -> None:
        if path.suffix.lower() in (".las", ".laz"):
            import laspy  # noqa: PLC0415 (only point clouds need it)

            points = laspy.read(str(path))
            found = len(points.points)
            last = np.array([points.x[-1], points.y[-1], points.z[-1]], dtype=np.float64) if found else None
        else:
            import open3d as o3d  # noqa: PLC0415 (slow to import; only point clouds need it)

            positions = np.asarray(o3d.io.read_point_cloud(str(path)).points)
            found = int(positions.shape[0])
            last = positions[-1] if found else None
        if found != count:
            raise ValueError(f"{found} points instead of {count}")
        if last_xyz is not None and last is not None and not np.allclose(last, last_xyz, rtol=0.0, atol=1e-3):
            raise ValueError(f"the last point reads back as {last.tolist()} instead of {np.asarray(last_xyz).tolist()}")

    return verify
