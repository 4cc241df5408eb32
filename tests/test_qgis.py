"""Outputs of a survey with crossing lines: they open in QGIS with the run's CRS and pass GDAL's own
COG validator (the Python APIs of QGIS and GDAL, from Debian's python3-qgis; skipped without it);
the rasters are valid COGs, the LAZ has its CRS, and grids over one AOI align.

QGIS's Python API lives in the system Python, not in the virtual environment, so the check runs
there in a subprocess.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import laspy
import pytest
from rio_cogeo.cogeo import cog_validate

from sssbathy.pipeline import load_pipeline, run_pipeline
from tests.helpers import crossing_survey, read_layer

CHECK = r"""
import json, sys
from qgis.core import QgsApplication, QgsRasterLayer, QgsVectorLayer
QgsApplication.setPrefixPath("/usr", True)
app = QgsApplication([], False)
app.initQgis()
out = {}
for path in sys.argv[1:]:
    if path.endswith((".tif", ".bag")):
        layer = QgsRasterLayer(path, "r")
        out[path] = {"valid": layer.isValid(), "crs": layer.crs().authid(), "bands": layer.bandCount()}
    else:
        file, name = path.split("|")
        layer = QgsVectorLayer(f"{file}|layername={name}", name, "ogr")
        out[path] = {"valid": layer.isValid(), "crs": layer.crs().authid(), "features": layer.featureCount(),
                     "geometry": layer.wkbType()}
print(json.dumps(out), flush=True)
import os
os._exit(0)  # QGIS's own shutdown can crash a headless interpreter; the report is out
"""


def _python_with(module: str) -> str | None:
    """This interpreter or the system's, whichever can import ``module`` (None: neither)."""
    for candidate in (sys.executable, shutil.which("python3", path="/usr/bin")):
        if candidate and subprocess.run([candidate, "-c", f"import {module}"], capture_output=True).returncode == 0:
            return candidate
    return None


def _python_with_qgis() -> str | None:
    return _python_with("qgis.core")


def _gdal_cog_check(python: str, path: Path) -> None:
    result = subprocess.run([python, "-m", "osgeo_utils.samples.validate_cloud_optimized_geotiff", str(path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "is a valid cloud optimized GeoTIFF" in result.stdout, (path, result.stdout, result.stderr)


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulated survey with crossing lines (the tiny preset: three lines and a crossing one) and its outputs."""
    return crossing_survey(tmp_path_factory.mktemp("qgis"), 0.25, [
        "{type: writers.geotiff, options: {depth_path: out/depth.tif, uncertainty_path: out/uncertainty.tif, "
        "confidence_path: out/confidence.tif, count_path: out/count.tif}}",
        "{type: writers.bag, options: {path: out/survey.bag}}",
        "{type: writers.coverage, options: {path: out/coverage.gpkg}}",
        "{type: writers.soundings, options: {path: out/soundings.gpkg}}",
        "{type: writers.pointcloud, options: {path: out/points.laz}}"])


@pytest.fixture(scope="module")
def summary(survey: Path):
    """The run of the survey's pipeline (once for the module)."""
    return run_pipeline(load_pipeline(survey / "pipeline.yaml"))


def test_outputs_open_in_qgis(survey: Path, summary) -> None:
    python = _python_with_qgis()
    if python is None:
        pytest.skip("QGIS's Python API is not installed (Debian: apt-get install python3-qgis)")
    epsg = f"EPSG:{summary.grid.crs.to_epsg()}"
    out = survey / "out"
    items = [str(out / n) for n in ("depth.tif", "uncertainty.tif", "confidence.tif", "count.tif", "survey.bag")]
    items += [f"{out / 'coverage.gpkg'}|footprints", f"{out / 'coverage.gpkg'}|tracks", f"{out / 'soundings.gpkg'}|soundings"]
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    result = subprocess.run([python, "-c", CHECK, *items], capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    for item in items:
        assert report[item]["valid"], (item, report[item])
        assert report[item]["crs"] == epsg or item.endswith(".bag"), (item, report[item])
    assert report[str(out / "survey.bag")]["bands"] == 2
    assert report[f"{out / 'coverage.gpkg'}|footprints"]["features"] == 4
    assert report[f"{out / 'soundings.gpkg'}|soundings"]["features"] == sum(line["soundings"] for line in summary.lines)
    assert "partially supported" not in result.stderr  # the GeoPackage version QGIS 3.22's GDAL knows


def test_crossing_survey_outputs_are_valid_cogs_laz_and_aligned_grids(survey: Path, summary) -> None:
    out = survey / "out"
    for name in ("depth.tif", "uncertainty.tif", "confidence.tif", "count.tif"):
        valid, errors, _ = cog_validate(str(out / name), quiet=True)
        assert valid, (name, errors)
    las = laspy.read(out / "points.laz")
    assert las.header.parse_crs() == summary.grid.crs and len(las.points) > 100_000
    # Two estimators over the same AOI: the same transform and shape, so the maps difference cell for cell.
    west, north = summary.grid.transform.c + 5, summary.grid.transform.f - 5
    aoi = f"POLYGON (({west} {north - 40}, {west + 50} {north - 40}, {west + 50} {north}, {west} {north}, {west} {north - 40}))"
    grids = [run_pipeline(load_pipeline(survey / "pipeline.yaml", [f"grid.aoi={aoi}", f"estimator.type={estimator}",
                                                                    "writers=[{type: writers.geotiff, options: {depth_path: "
                                                                    f"out/aoi_{estimator}.tif}}}}]"])).grid
             for estimator in ("estimators.sparse_interp", "estimators.flat")]
    assert grids[0].transform == grids[1].transform and grids[0].shape == grids[1].shape == (160, 200)


def test_rasters_pass_gdal_s_own_cog_validation(survey: Path, summary) -> None:
    python = _python_with("osgeo_utils.samples.validate_cloud_optimized_geotiff")
    if python is None:
        pytest.skip("GDAL's Python utilities are not installed (Debian: apt-get install python3-gdal)")
    for name in ("depth.tif", "uncertainty.tif", "confidence.tif", "count.tif"):
        _gdal_cog_check(python, survey / "out" / name)


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`make demo`'s two pipelines, run on a copy of examples/ (nothing written into the repository)."""
    work = tmp_path_factory.mktemp("demo")
    shutil.copytree(Path(__file__).resolve().parents[1] / "examples", work, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("out"))
    for name in ("fcn.yaml", "quickstart.yaml"):
        run_pipeline(load_pipeline(work / name))
    return work / "out"


def test_demo_outputs_are_valid_cogs_valid_features_and_open_in_qgis(demo: Path) -> None:
    rasters = sorted(demo.glob("*/*.tif"))
    assert len(rasters) == 8  # depth, uncertainty, confidence, count of both examples
    for path in rasters:
        valid, errors, _ = cog_validate(str(path), quiet=True)
        assert valid, (path, errors)
    for layer in ("footprints", "tracks"):
        _, geometries, _ = read_layer(demo / "quickstart" / "coverage.gpkg", layer)
        assert geometries and all(g.is_valid for g in geometries)
    gdal_python = _python_with("osgeo_utils.samples.validate_cloud_optimized_geotiff")
    for path in rasters if gdal_python else []:
        _gdal_cog_check(gdal_python, path)
    python = _python_with_qgis()
    if python is None:
        pytest.skip("QGIS's Python API is not installed (Debian: apt-get install python3-qgis)")
    items = [str(p) for p in rasters] + [f"{demo / 'quickstart' / 'coverage.gpkg'}|footprints",
                                         f"{demo / 'quickstart' / 'soundings.gpkg'}|soundings"]
    result = subprocess.run([python, "-c", CHECK, *items], capture_output=True, text=True,
                            env=dict(os.environ, QT_QPA_PLATFORM="offscreen"), timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert all(report[i]["valid"] and report[i]["crs"] == "EPSG:32619" for i in items), report
