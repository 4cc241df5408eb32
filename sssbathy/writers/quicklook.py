"""``writers.quicklook``: a PNG to look at before opening QGIS."""

from __future__ import annotations

import logging
from pathlib import Path

from shapely.geometry import LineString

from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer

log = logging.getLogger(__name__)


class QuicklookOptions(StageOptions):
    path: OutputPath = option(description="image file to write (PNG, or another format matplotlib writes)", suffixes=(".png", ".jpg", ".jpeg", ".pdf", ".svg"))
    title: str = option("sssbathy", description="title above the panels")


class QuicklookWriter(Writer):
    """Hillshaded depth with a colour bar in metres, the one-sigma uncertainty map, tracks and footprints.

    With a scale bar, a north arrow and the CRS in the caption.
    """

    name = "writers.quicklook"
    Options = QuicklookOptions
    options: QuicklookOptions

    def __init__(self, options: QuicklookOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._footprints: list = []
        self._tracks: list[LineString] = []

    def outputs(self) -> list[Path]:
        return [self.options.path]

    def line_record(self, product: LineProduct) -> LineProduct:
        return product.without_images()

    def write_line(self, product: LineProduct) -> None:
        self._footprints.append(product.footprint)
        swath = product.swath
        if swath.n_pings > 1:
            step = max(1, swath.n_pings // 500)
            self._tracks.append(LineString(list(zip(swath.x[::step], swath.y[::step]))))

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        if grid is None:
            log.warning("writers.quicklook: no grid; %s not written", self.options.path)
            return []
        from sssbathy.plots import plot_quicklook

        plot_quicklook(grid, self._footprints, self._tracks, self.options.path, self.options.title)
        return [self.options.path]
