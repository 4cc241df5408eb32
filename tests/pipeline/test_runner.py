"""End-to-end runs on synthetic flat-seabed lines, where every output value is known."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
import rasterio
from pyproj import CRS

from sssbathy.errors import DataError
from sssbathy.formats.npz import save_swath
from sssbathy.pipeline import load_pipeline, run_pipeline
from tests.helpers import flat_swath, read_layer


def test_flat_survey_outputs(pipeline_file: Path) -> None:
    summary = run_pipeline(load_pipeline(pipeline_file))
    out = pipeline_file.parent / "out"
    assert len(summary.lines) == 2
    with rasterio.open(out / "depth.tif") as src:
        depth = src.read(1, masked=True)
        assert src.crs.to_epsg() == 32633
        assert src.nodata == -9999.0
        assert src.dtypes == ("float32",)
        # Flat seabed at 15 m: every fused cell is 15 m.
        np.testing.assert_allclose(depth.compressed(), 15.0, atol=1e-4)
        assert depth.mask.any()  # the two lines form a cross: corners have no data
        settings = json.loads(src.tags()["SSSBATHY_SETTINGS"])
        assert settings["estimator"]["type"] == "estimators.flat"
        assert json.loads(src.tags()["SSSBATHY_PINGS"]) == {"used": 160, "dropped": 0, "dropped_by_line": {}}
    with rasterio.open(out / "count.tif") as src:
        count = src.read(1, masked=True)
    assert count.sum() == sum(line["points"] for line in summary.lines)
    cloud = o3d.t.io.read_point_cloud(str(out / "points.ply"))
    positions = cloud.point.positions.numpy()
    assert len(positions) == count.sum()
    np.testing.assert_allclose(positions[:, 2], 15.0, atol=1e-4)
    assert set(np.unique(cloud.point.line.numpy())) == {0, 1}
    crs, footprints, attributes = read_layer(out / "coverage.gpkg", "footprints")
    assert CRS(crs).to_epsg() == 32633
    assert list(attributes["pings"]) == [80, 80]
    assert [g.geom_type for g in footprints] == ["MultiPolygon", "MultiPolygon"] and all(g.is_valid for g in footprints)
    _, tracks, _ = read_layer(out / "coverage.gpkg", "tracks")
    assert [g.geom_type for g in tracks] == ["LineString", "LineString"]
    assert not list(out.glob(".*"))  # no temporary files left behind


def test_failed_run_leaves_no_output(pipeline_file: Path) -> None:
    (pipeline_file.parent / "lines" / "line_03.npz").write_bytes(b"not an npz")
    with pytest.raises(DataError, match="line_03.npz: not a readable npz file"):
        run_pipeline(load_pipeline(pipeline_file))
    out = pipeline_file.parent / "out"
    assert not out.exists() or not any(out.iterdir())


def test_auto_crs_picks_utm_zone(pipeline_file: Path) -> None:
    summary = run_pipeline(load_pipeline(pipeline_file, ["crs=auto"]))
    assert summary.grid.crs.to_epsg() == 32633  # the lines were already in UTM 33N


def test_aoi_skips_lines_and_clips(pipeline_file: Path) -> None:
    far = pipeline_file.parent / "lines" / "line_03.npz"
    save_swath(flat_swath(heading_deg=0.0, x0=501_000.0), far)  # 1 km east of the others
    aoi = "POLYGON ((499950 6399990, 500050 6399990, 500050 6400005, 499950 6400005, 499950 6399990))"
    summary = run_pipeline(load_pipeline(pipeline_file, [f"grid.aoi={aoi}"]))
    assert summary.skipped_lines == [far]
    with rasterio.open(pipeline_file.parent / "out" / "depth.tif") as src:
        rows, cols = np.nonzero(~src.read(1, masked=True).mask)
        xs, ys = rasterio.transform.xy(src.transform, rows, cols)
    assert max(ys) < 6_400_005 and min(ys) > 6_399_990


def test_plain_mean_estimator_swap(pipeline_file: Path) -> None:
    summary = run_pipeline(load_pipeline(pipeline_file, ["fuser.type=fusers.mean"]))
    np.testing.assert_allclose(summary.grid.depth_m[np.isfinite(summary.grid.depth_m)], 15.0, atol=1e-4)


def test_the_map_says_how_many_pings_it_is_made_of(tmp_path: Path) -> None:
    """Pings the reader dropped (here a pitch no sonar records) are counted in the GeoTIFF's tags."""
    from tests.pipeline.conftest import PIPELINE

    bad = flat_swath(heading_deg=0.0, pings=80)
    bad.pitch_deg[[10, 11]] = 1e30
    save_swath(bad, tmp_path / "lines" / "line_01.npz")
    save_swath(flat_swath(heading_deg=90.0, pings=80, x0=499_990.0, y0=6_400_020.0), tmp_path / "lines" / "line_02.npz")
    (tmp_path / "pipeline.yaml").write_text(PIPELINE)
    run_pipeline(load_pipeline(tmp_path / "pipeline.yaml"))
    with rasterio.open(tmp_path / "out" / "depth.tif") as src:
        assert json.loads(src.tags()["SSSBATHY_PINGS"]) == {"used": 158, "dropped": 2, "dropped_by_line": {"line_01.npz": 2}}
