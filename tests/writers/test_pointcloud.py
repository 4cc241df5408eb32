"""writers.pointcloud: LAS / LAZ with the CRS and the extra dimensions, read back with laspy."""

from __future__ import annotations

from pathlib import Path

import laspy
import numpy as np
import pytest

from sssbathy.pipeline import load_pipeline, run_pipeline


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_las_and_laz_read_back_with_crs_sigma_and_line(pipeline_file: Path, suffix: str) -> None:
    summary = run_pipeline(load_pipeline(pipeline_file, [f"writers.1.options.path=out/points{suffix}"]))
    las = laspy.read(pipeline_file.parent / "out" / f"points{suffix}")
    assert las.header.version.minor == 4 and las.header.point_format.id == 7
    assert las.header.parse_crs().to_epsg() == 32633
    assert len(las.points) == sum(line["points"] for line in summary.lines)
    np.testing.assert_allclose(las.z, 15.0, atol=0.001)  # the flat seabed, depth positive down, to the millimetre
    assert set(np.unique(las.line)) == {0, 1}
    assert las.sigma.dtype == np.float32 and (las.sigma > 0).all()
    assert np.ptp(las.x) > 10 and np.ptp(las.y) > 10
