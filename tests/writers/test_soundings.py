"""writers.soundings: CSV rows and a GeoPackage / RFC 7946 GeoJSON point layer for every sounding a run used."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer

from sssbathy.pipeline import load_pipeline, run_pipeline
from tests.helpers import read_layer


def test_soundings_written(pipeline_file: Path) -> None:
    overrides = ["writers.3.type=writers.soundings", "writers.3.options.csv_path=out/s.csv",
                 "writers.3.options.path=out/s.gpkg"]
    summary = run_pipeline(load_pipeline(pipeline_file, overrides))
    rows = list(csv.DictReader((pipeline_file.parent / "out" / "s.csv").open()))
    assert len(rows) == sum(line["soundings"] for line in summary.lines) == 160
    assert {r["source"] for r in rows} == {"sparse.altimeter"}
    assert all(abs(float(r["depth_m"]) - 15.0) < 1e-6 for r in rows)
    crs, points, attributes = read_layer(pipeline_file.parent / "out" / "s.gpkg")
    assert CRS(crs).to_epsg() == 32633 and len(points) == 160
    assert attributes["ping"][0] == 0 and attributes["line_file"][0].endswith("line_01.npz")
    np.testing.assert_allclose([points[0].x, points[0].y], [float(rows[0]["easting"]), float(rows[0]["northing"])])


def test_geojson_is_rfc7946_wgs84(pipeline_file: Path) -> None:
    overrides = ["writers.3.type=writers.soundings", "writers.3.options.path=out/s.geojson",
                 "writers.2.options.path=out/coverage.geojson"]
    run_pipeline(load_pipeline(pipeline_file, overrides))
    out = pipeline_file.parent / "out"
    doc = json.loads((out / "s.geojson").read_text())
    assert "crs" not in doc  # RFC 7946: WGS 84 longitude / latitude, no crs member
    lon, lat = doc["features"][0]["geometry"]["coordinates"]
    x, y = Transformer.from_crs(4326, 32633, always_xy=True).transform(lon, lat)
    assert abs(x - 500_000.0) < 0.05 and abs(y - 6_400_000.0) < 0.05  # the first ping of line_01, to 7 decimals
    footprints = json.loads((out / "coverage.geojson").read_text())["features"]
    tracks = json.loads((out / "coverage.tracks.geojson").read_text())["features"]
    assert {f["geometry"]["type"] for f in footprints} == {"MultiPolygon"}
    assert {f["geometry"]["type"] for f in tracks} == {"LineString"}
