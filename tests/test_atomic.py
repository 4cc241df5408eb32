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


def _dead_pid() -> int:
    """The id of a process that has exited (and been reaped)."""
    import subprocess
    import sys

    child = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True)
    return int(child.stdout)


def test_a_killed_runs_temporary_file_goes_on_the_next_write(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import sys

    target = tmp_path / "depth.tif"
    # A writer killed (SIGKILL: no clean-up) while its temporary file exists.
    code = ("import time, sys; from pathlib import Path; from sssbathy.atomic import atomic_path\n"
            "with atomic_path(Path(sys.argv[1])) as tmp:\n    tmp.write_bytes(b'half'); print('ready', flush=True); time.sleep(60)\n")
    child = subprocess.Popen([sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "ready"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    left = list(tmp_path.glob(".depth.*.part.tif"))
    assert len(left) == 1 and f".{child.pid}." in left[0].name
    # Another run's temporary file, still being written by a live process, is kept.
    live = tmp_path / f".depth.{os.getpid()}.abc123.part.tif"
    live.write_bytes(b"busy")
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"whole")
    assert target.read_bytes() == b"whole"
    assert sorted(tmp_path.glob(".depth.*.part.tif")) == [live]


def test_only_this_targets_temporary_files_are_touched(tmp_path: Path) -> None:
    dead = _dead_pid()
    other = tmp_path / f".count.{dead}.x.part.tif"  # another output's
    odd = tmp_path / "[odd]*.tif"
    stale = tmp_path / f".[odd]*.{dead}.y.part.tif"
    other.write_bytes(b"")
    stale.write_bytes(b"")
    with atomic_path(odd) as tmp:
        tmp.write_bytes(b"x")
    assert other.exists() and not stale.exists() and odd.read_bytes() == b"x"
