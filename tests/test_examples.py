"""The shipped examples run, and the quickstart meets the foundation's acceptance checks."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
import rasterio
from pyproj import Transformer
from rasterio.features import geometry_mask
from rio_cogeo.cogeo import cog_validate

from sssbathy.pipeline import load_pipeline, run_pipeline
from tests.helpers import read_layer

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.yaml"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_examples_validate(example: Path) -> None:
    load_pipeline(example)


@pytest.fixture(scope="module")
def quickstart(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Run a copy of examples/ so the test writes nothing into the repository."""
    work = tmp_path_factory.mktemp("examples")
    shutil.copytree(ROOT / "examples", work, dirs_exist_ok=True, ignore=shutil.ignore_patterns("out"))
    run_pipeline(load_pipeline(work / "quickstart.yaml"))
    return work / "out" / "quickstart"


def test_quickstart_depth_is_where_and_what_the_recording_says(quickstart: Path) -> None:
    with rasterio.open(quickstart / "depth.tif") as src:
        assert src.crs.to_epsg() == 32619  # auto: UTM 19N for 68.83 W
        depth = src.read(1, masked=True)
        transform, shape_ = src.transform, src.shape
        centre = src.xy(src.height // 2, src.width // 2)
    lon, lat = Transformer.from_crs(32619, 4326, always_xy=True).transform(*centre)
    assert lat == pytest.approx(48.445, abs=0.002) and lon == pytest.approx(-68.828, abs=0.002)
    # Recorded water depth under the track (sensor depth + altitude) is 25.3-27.2 m; the flat
    # estimator spreads those depths across the swath.
    assert 25.0 <= depth.min() and depth.max() <= 27.5
    assert depth.count() > 10_000
    _, footprints, _ = read_layer(quickstart / "coverage.gpkg", "footprints")
    footprint = footprints[0]
    outside = geometry_mask([footprint.buffer(1.0)], out_shape=shape_, transform=transform)
    assert depth.mask[outside].all()  # nodata outside the swath
    inside = ~geometry_mask([footprint.buffer(-1.0)], out_shape=shape_, transform=transform)
    assert (~depth.mask[inside]).mean() > 0.99


def test_quickstart_rasters_and_point_cloud(quickstart: Path) -> None:
    for name in ("depth.tif", "confidence.tif", "count.tif"):
        valid, errors, _ = cog_validate(str(quickstart / name), quiet=True)
        assert valid, (name, errors)
    with rasterio.open(quickstart / "confidence.tif") as src:
        conf = src.read(1, masked=True)
        assert src.nodata == -9999.0 and conf.min() > 0
    cloud = o3d.io.read_point_cloud(str(quickstart / "points.ply"))
    assert len(cloud.points) > 500_000 and cloud.has_colors()
    z = np.asarray(cloud.points)[:, 2]
    assert 25.0 <= z.min() and z.max() <= 27.5


def test_quickstart_quicklook_and_soundings(quickstart: Path) -> None:
    png = (quickstart / "quicklook.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    rows = (quickstart / "soundings.csv").read_text().splitlines()
    assert rows[0].startswith("easting,northing,depth_m") and len(rows) == 461  # header + one per ping
