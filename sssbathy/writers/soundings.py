"""``writers.soundings``: the sparse soundings a run used, as CSV and a GeoJSON point layer."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from sssbathy.atomic import atomic_path
from sssbathy.geojson import feature_collection, iso_utc
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer

COLUMNS = ("easting", "northing", "depth_m", "sigma_m", "source", "line_file", "ping", "ping_time")


class SoundingsOptions(StageOptions):
    csv_path: OutputPath | None = option(None, description="CSV table of the soundings (none: skip)", suffixes=(".csv",))
    geojson_path: OutputPath | None = option(None, description="GeoJSON point layer of the soundings (none: skip)", suffixes=(".geojson", ".json"))


class SoundingsWriter(Writer):
    """One row per sounding: easting, northing, depth below the surface, sigma, source stage, line, ping, time.

    Lets a surveyor check the bottom track or altimeter in QGIS against other data. The GeoJSON
    declares the output CRS in a ``crs`` member; depths are metres, positive down.
    """

    name = "writers.soundings"
    Options = SoundingsOptions
    options: SoundingsOptions

    def __init__(self, options: SoundingsOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._rows: list[tuple[Any, ...]] = []

    def outputs(self) -> list[Path]:
        return [p for p in (self.options.csv_path, self.options.geojson_path) if p is not None]

    def write_line(self, product: LineProduct) -> None:
        s, swath = product.soundings, product.swath
        for i in range(s.count):
            k = int(s.ping[i])
            stamp = iso_utc(swath.time_s[k])
            self._rows.append((round(float(s.x[i]), 3), round(float(s.y[i]), 3), round(float(s.depth_m[i]), 3),
                               round(float(s.sigma_m[i]), 4), s.source, str(swath.source), k, stamp))

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        written = []
        if self.options.csv_path is not None:
            with atomic_path(self.options.csv_path) as tmp, open(tmp, "w", newline="") as handle:
                table = csv.writer(handle)
                table.writerow(COLUMNS)
                table.writerows(self._rows)
            written.append(self.options.csv_path)
        if self.options.geojson_path is not None:
            doc = feature_collection("sssbathy soundings", self.context.crs, [
                {"type": "Feature", "geometry": {"type": "Point", "coordinates": [row[0], row[1]]},
                 "properties": dict(zip(COLUMNS[2:], row[2:]))}
                for row in self._rows
            ])
            with atomic_path(self.options.geojson_path) as tmp:
                tmp.write_text(json.dumps(doc))
            written.append(self.options.geojson_path)
        return written
