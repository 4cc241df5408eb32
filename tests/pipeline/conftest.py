"""Fixtures writing small synthetic surveys and pipeline files."""

from __future__ import annotations

from pathlib import Path

import pytest

from sssbathy.formats.npz import save_swath
from tests.helpers import flat_swath


@pytest.fixture
def flat_survey(tmp_path: Path) -> Path:
    """Two crossing lines over a flat seabed at 15 m (sensor 5 m deep, altitude 10 m), as npz."""
    data = tmp_path / "lines"
    save_swath(flat_swath(heading_deg=0.0, pings=80), data / "line_01.npz")
    save_swath(flat_swath(heading_deg=90.0, pings=80, x0=499_990.0, y0=6_400_020.0), data / "line_02.npz")
    return data


PIPELINE = """\
version: 1
crs: EPSG:32633
reader:
  type: readers.npz
  options:
    paths: [lines/*.npz]
sparse_depth: {type: sparse.altimeter}
estimator: {type: estimators.flat}
fuser: {type: fusers.weighted}
grid: {resolution_m: 1.0}
writers:
  - type: writers.geotiff
    options: {depth_path: out/depth.tif, confidence_path: out/confidence.tif, count_path: out/count.tif}
  - type: writers.pointcloud
    options: {path: out/points.ply}
  - type: writers.coverage
    options: {path: out/coverage.gpkg}
"""


@pytest.fixture
def pipeline_file(tmp_path: Path, flat_survey: Path) -> Path:
    path = tmp_path / "pipeline.yaml"
    path.write_text(PIPELINE)
    return path
