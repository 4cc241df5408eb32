"""writers.soundings: CSV and GeoJSON rows for every sounding a run used."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from sssbathy.pipeline import load_pipeline, run_pipeline


def test_soundings_written(pipeline_file: Path) -> None:
    overrides = ["writers.3.type=writers.soundings", "writers.3.options.csv_path=out/s.csv",
                 "writers.3.options.geojson_path=out/s.geojson"]
    summary = run_pipeline(load_pipeline(pipeline_file, overrides))
    rows = list(csv.DictReader((pipeline_file.parent / "out" / "s.csv").open()))
    assert len(rows) == sum(line["soundings"] for line in summary.lines) == 160
    assert {r["source"] for r in rows} == {"sparse.altimeter"}
    assert all(abs(float(r["depth_m"]) - 15.0) < 1e-6 for r in rows)
    doc = json.loads((pipeline_file.parent / "out" / "s.geojson").read_text())
    assert doc["crs"]["properties"]["name"].endswith("32633") and len(doc["features"]) == 160
    first = doc["features"][0]
    assert first["properties"]["ping"] == 0 and first["properties"]["line_file"].endswith("line_01.npz")
