"""``writers.soundings``: the sparse soundings a run used, as CSV and a GeoPackage or GeoJSON point layer."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from shapely.geometry import Point

from sssbathy.atomic import atomic_path
from sssbathy.timestamps import iso_utc
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer
from sssbathy.vector import VECTOR_SUFFIXES, Layer, write_layers

COLUMNS = ("easting", "northing", "depth_m", "sigma_m", "source", "line_file", "ping", "ping_time")


class SoundingsOptions(StageOptions):
    csv_path: OutputPath | None = option(None, description="CSV table of the soundings (none: skip)", suffixes=(".csv",))
    path: OutputPath | None = option(
        None, description="point layer of the soundings: GeoPackage (.gpkg) or RFC 7946 GeoJSON (.geojson, WGS 84) "
        "(none: skip)", suffixes=VECTOR_SUFFIXES)


class SoundingsWriter(Writer):
    """One row per sounding: easting, northing, depth below the surface, sigma, source stage, line, ping, time.

    Lets a surveyor check the bottom track or altimeter in QGIS against other data. The CSV and
    the GeoPackage layer are in the output CRS; GeoJSON in WGS 84 (RFC 7946). Depths are metres
    below the water surface at survey time, positive down.
    """

    name = "writers.soundings"
    Options = SoundingsOptions
    options: SoundingsOptions

    def __init__(self, options: SoundingsOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._rows: list[tuple[Any, ...]] = []

    def outputs(self) -> list[Path]:
        return [p for p in (self.options.csv_path, self.options.path) if p is not None]

    def line_record(self, product: LineProduct) -> LineProduct:
        return product.without_images()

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
        if self.options.path is not None:
            layer = Layer("soundings", "Point")
            for row in self._rows:
                layer.add(Point(row[0], row[1]), **dict(zip(COLUMNS[2:], row[2:])))
            written.extend(write_layers(self.options.path, [layer], self.context.crs))
        return written
