"""Atomic outputs: a file that does not read back (a full disk) never replaces the previous one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from sssbathy.atomic import atomic_path
from sssbathy.errors import DataError
from sssbathy.readback import points_read_back, raster_reads_back


def _write_tif(path: Path, value: float, shape=(300, 300)) -> None:
    profile = dict(driver="GTiff", dtype="float32", count=1, height=shape[0], width=shape[1], tiled=True,
                   blockxsize=256, blockysize=256, compress="deflate", transform=from_origin(0, 300, 1, 1))
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(np.random.default_rng(0).normal(value, 1.0, shape).astype(np.float32), 1)


def test_a_raster_cut_short_keeps_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "depth.tif"
    _write_tif(target, 10.0)
    good = target.read_bytes()
    with pytest.raises(DataError, match=r"depth.tif: the file written does not read back .* the previous file is kept"):
        with atomic_path(target, raster_reads_back((300, 300), 1)) as tmp:
            _write_tif(tmp, 20.0)
            data = tmp.read_bytes()
            tmp.write_bytes(data[: len(data) * 2 // 3])  # what a full disk leaves
    assert target.read_bytes() == good
    assert not list(tmp_path.glob(".*part*"))


def test_a_whole_raster_replaces_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "depth.tif"
    _write_tif(target, 10.0)
    with atomic_path(target, raster_reads_back((300, 300), 1)) as tmp:
        _write_tif(tmp, 20.0)
    with rasterio.open(target) as src:
        assert src.read(1).mean() == pytest.approx(20.0, abs=0.1)


def test_a_raster_of_another_shape_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="300 x 300 x 1 instead of 200 x 300 x 1"):
        with atomic_path(tmp_path / "depth.tif", raster_reads_back((200, 300), 1)) as tmp:
            _write_tif(tmp, 1.0)
    assert not (tmp_path / "depth.tif").exists()


def test_a_point_cloud_cut_short_is_refused(tmp_path: Path) -> None:
    import laspy

    header = laspy.LasHeader(point_format=7, version="1.4")
    header.scales = np.full(3, 0.001)
    las = laspy.LasData(header)
    las.x, las.y, las.z = (np.arange(5000, dtype=np.float64) for _ in range(3))
    with pytest.raises(DataError, match="points.las: the file written does not read back"):
        with atomic_path(tmp_path / "points.las", points_read_back(5000)) as tmp:
            las.write(str(tmp))
            data = tmp.read_bytes()
            tmp.write_bytes(data[: len(data) // 2])
    assert not (tmp_path / "points.las").exists()
