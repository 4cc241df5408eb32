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
        assert json.loads(src.tags()["SSSBATHY_PINGS"]) == {"used": 160, "dropped": 0, "dropped_by_reason": {}, "dropped_by_line": {}}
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
    """Pings the reader dropped (here a pitch no sonar records) are counted in the GeoTIFF's tags,
    by reason and by line; a resumed run, which reads no file again, tags the same counts."""
    from tests.pipeline.conftest import PIPELINE

    bad = flat_swath(heading_deg=0.0, pings=80)
    bad.pitch_deg[[10, 11]] = 1e30
    save_swath(bad, tmp_path / "lines" / "line_01.npz")
    save_swath(flat_swath(heading_deg=90.0, pings=80, x0=499_990.0, y0=6_400_020.0), tmp_path / "lines" / "line_02.npz")
    (tmp_path / "pipeline.yaml").write_text(PIPELINE)
    run_pipeline(load_pipeline(tmp_path / "pipeline.yaml"))
    with rasterio.open(tmp_path / "out" / "depth.tif") as src:
        assert json.loads(src.tags()["SSSBATHY_PINGS"]) == {"used": 158, "dropped": 2, "dropped_by_line": {"line_01.npz": 2},
                                                             "dropped_by_reason": {"pitch_deg beyond +-90 deg": 2}}
    # Again from a kept work folder, resuming: no file is read, the cached counts are the same.
    from sssbathy.pipeline.executors import Execution

    work = tmp_path / "work"
    run_pipeline(load_pipeline(tmp_path / "pipeline.yaml"), Execution(executor="local", work_dir=work))
    (tmp_path / "out" / "depth.tif").unlink()
    run_pipeline(load_pipeline(tmp_path / "pipeline.yaml"), Execution(executor="local", work_dir=work, resume=True))
    with rasterio.open(tmp_path / "out" / "depth.tif") as src:
        assert json.loads(src.tags()["SSSBATHY_PINGS"])["dropped_by_reason"] == {"pitch_deg beyond +-90 deg": 2}


def test_a_grid_over_max_cells_is_refused_before_any_line_is_estimated(pipeline_file: Path, monkeypatch) -> None:
    """The two lines reach x 499950-500049.75 (line 2's track 499990-500009.75 widened by its 40 m
    range) and y 6399960-6400060 (line 1's 6400000-6400019.75, line 2's 6400020, +-40 m). At 1 m
    those cells lie in tiles 1952-1953 (of 256 cells) across and 24999-25000 along: a grid of at
    most 512 x 512 = 262,144 cells, which ``grid.max_cells: 262144`` lets through."""
    import sssbathy.pipeline.runner as runner

    def no_line_phase(*args, **kwargs):
        raise AssertionError("the line phase ran")

    with monkeypatch.context() as patch:
        patch.setattr(runner, "_run_lines", no_line_phase)
        with pytest.raises(DataError, match=r"the grid would be 512 x 512 cells of 1 m .*more than grid\.max_cells \(2\.62e\+05\)"):
            run_pipeline(load_pipeline(pipeline_file, ["grid.max_cells=262143"]))
    assert not (pipeline_file.parent / "out" / "depth.tif").exists()
    summary = run_pipeline(load_pipeline(pipeline_file, ["grid.max_cells=262144"]))
    assert summary.grid is not None and summary.grid.depth_m.size <= 512 * 512  # cropped to the cells with data


def test_with_an_aoi_the_bound_is_the_aoi_grid(tmp_path: Path, flat_survey: Path) -> None:
    """An AOI of 60 x 50 m at 1 m is a 60 x 50 grid whatever the lines reach: 3,000 cells."""
    from tests.pipeline.conftest import PIPELINE

    aoi = "POLYGON ((499970 6399990, 500030 6399990, 500030 6400040, 499970 6400040, 499970 6399990))"
    (tmp_path / "pipeline.yaml").write_text(PIPELINE.replace("grid: {resolution_m: 1.0}", f"grid: {{resolution_m: 1.0, aoi: '{aoi}'}}"))
    with pytest.raises(DataError, match=r"the grid would be 60 x 50 cells"):
        run_pipeline(load_pipeline(tmp_path / "pipeline.yaml", ["grid.max_cells=2999"]))
    summary = run_pipeline(load_pipeline(tmp_path / "pipeline.yaml", ["grid.max_cells=3000"]))
    assert summary.grid is not None and summary.grid.depth_m.shape == (50, 60)


def test_a_geojson_aoi_in_wgs84_is_reprojected_to_the_output_crs(tmp_path: Path, flat_survey: Path) -> None:
    """The AOI 499970-500030 E, 6399990-6400040 N (UTM 33N) written as a WGS84 GeoJSON: the grid
    spans the reprojected polygon's bounds snapped outward to the 1 m lattice: the box, or a cell
    more on a side where the round trip through degrees put a corner a hair outside it."""
    from pyproj import Transformer

    from tests.pipeline.conftest import PIPELINE

    to_lonlat = Transformer.from_crs(32633, 4326, always_xy=True)
    ring = [to_lonlat.transform(x, y) for x, y in
            [(499970, 6399990), (500030, 6399990), (500030, 6400040), (499970, 6400040), (499970, 6399990)]]
    (tmp_path / "aoi.geojson").write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    (tmp_path / "pipeline.yaml").write_text(PIPELINE.replace("grid: {resolution_m: 1.0}",
                                                             "grid: {resolution_m: 1.0, aoi: aoi.geojson}"))
    summary = run_pipeline(load_pipeline(tmp_path / "pipeline.yaml"))
    assert summary.grid is not None
    left, top = summary.grid.transform.c, summary.grid.transform.f
    rows, cols = summary.grid.depth_m.shape
    assert left in (499969.0, 499970.0) and top in (6400040.0, 6400041.0)
    assert 60 <= cols <= 62 and 50 <= rows <= 52
