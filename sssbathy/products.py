"""What the stages hand each other: soundings, per-pixel depth estimates, placed points, fused grids."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from affine import Affine
from pyproj import CRS
from shapely.geometry.base import BaseGeometry

from sssbathy.swath import Swath


@dataclass
class Soundings:
    """Sparse georeferenced depths of one line (e.g. one altimeter sounding per ping).

    Attributes:
        x, y: position in the pipeline CRS, metres.
        depth_m: seabed depth below the water surface, metres, positive down.
        sigma_m: one-sigma uncertainty of ``depth_m``, metres.
        ping: index of the ping of the source line that produced each sounding.
        source: name of the stage that produced them (e.g. ``sparse.altimeter``).
        nadir_depth_m: per ping of the line, the seabed depth under the sensor (NaN where none);
            the flat-seabed estimator and the placement of the nadir use it.
    """

    x: np.ndarray
    y: np.ndarray
    depth_m: np.ndarray
    sigma_m: np.ndarray
    ping: np.ndarray
    source: str
    nadir_depth_m: np.ndarray

    @property
    def count(self) -> int:
        """Number of soundings."""
        return int(self.x.size)


@dataclass
class SparseImage:
    """Per-pixel sparse depth of a line: depth below the sonar (metres) where a sounding lies, else 0.

    ``port``/``starboard`` are ``(pings, samples)`` float32 nadir first, with ``*_mask`` True where a
    sounding was associated; ``count`` is the number of soundings placed.
    """

    port: np.ndarray
    starboard: np.ndarray
    port_mask: np.ndarray
    starboard_mask: np.ndarray
    count: int

    @classmethod
    def empty(cls, swath: Swath) -> SparseImage:
        shape = swath.port.shape
        return cls(np.zeros(shape, np.float32), np.zeros(shape, np.float32), np.zeros(shape, bool), np.zeros(shape, bool), 0)


@dataclass
class SparseDepth:
    """What an estimator gets besides the waterfall: the line's own soundings and the associated image."""

    soundings: Soundings
    image: SparseImage

    @property
    def has_own_nadir(self) -> bool:
        """Whether the line has a nadir depth of its own on at least one ping."""
        return bool(np.isfinite(self.soundings.nadir_depth_m).any())

    @property
    def has_any(self) -> bool:
        """Whether the line has sparse depth at all: its own nadir depth or soundings associated into it."""
        return self.has_own_nadir or self.image.count > 0


@dataclass
class DepthEstimate:
    """Per-pixel seabed depth (below the surface, metres, positive down) and its one-sigma uncertainty.

    Arrays are ``(pings, samples)`` like the swath's channels, nadir first; NaN where the
    estimator gives no value (water column, no data).
    """

    port_depth_m: np.ndarray
    starboard_depth_m: np.ndarray
    port_sigma_m: np.ndarray
    starboard_sigma_m: np.ndarray


@dataclass
class PlacedPoints:
    """Seabed points of one line in the pipeline CRS: easting, northing, depth, sigma."""

    x: np.ndarray
    y: np.ndarray
    depth_m: np.ndarray
    sigma_m: np.ndarray

    @property
    def count(self) -> int:
        """Number of points."""
        return int(self.x.size)


@dataclass
class LineProduct:
    """Everything the chain computed for one survey line, as handed to each writer."""

    index: int
    swath: Swath
    soundings: Soundings
    sparse_image: SparseImage
    estimate: DepthEstimate
    points: PlacedPoints
    footprint: BaseGeometry
    points_placed: int = -1
    """How many points the line placed (``points`` may hold fewer, see :meth:`without_images`)."""

    def __post_init__(self) -> None:
        if self.points_placed < 0:
            self.points_placed = self.points.count

    @classmethod
    def record(cls, index: int, swath: Swath, soundings: Soundings, points: PlacedPoints, footprint: BaseGeometry,
               points_placed: int) -> LineProduct:
        """A product without per-pixel arrays (the waterfall, sparse image and estimate have shape
        ``(pings, 0)``): navigation, soundings, the points a writer keeps, footprint and
        ``points_placed``. What a writer takes of a line, small enough to send from a worker
        process or keep in a run's work folder."""
        empty = np.zeros((swath.n_pings, 0), np.float32)
        navigation = replace(swath, port=empty, starboard=empty)
        return cls(index, navigation, soundings, SparseImage.empty(navigation), DepthEstimate(empty, empty, empty, empty),
                   points, footprint, points_placed)

    def without_images(self, max_points: int = 0) -> LineProduct:
        """This product as a :meth:`record`, with at most ``max_points`` of its points (evenly decimated)."""
        p = self.points
        if max_points > 0:
            step = max(1, int(np.ceil(p.count / max_points)))
            points = PlacedPoints(p.x[::step], p.y[::step], p.depth_m[::step], p.sigma_m[::step])
        else:
            points = PlacedPoints(*(np.zeros(0),) * 4)
        return LineProduct.record(self.index, self.swath, self.soundings, points, self.footprint, self.points_placed)


@dataclass
class FusedGrid:
    """The fused raster: depth, confidence and count per cell, north-up.

    ``depth_m`` is the fused depth below the surface (NaN where no estimate), ``confidence`` the
    mean weight 1/sigma^2 of the estimates in the cell (1/m^2), ``count`` the number of estimates.
    Row 0 is the northern edge; ``transform`` maps (col, row) to (easting, northing).
    ``notes`` are metadata for the outputs (e.g. the survey check's figures). ``depth_shift_m``,
    when the survey check moved the map (:mod:`sssbathy.survey_check`), is per cell how far the
    depth moved from what the estimator's points fused to (NaN: the estimator's cell was dropped).
    """

    depth_m: np.ndarray
    confidence: np.ndarray
    count: np.ndarray
    transform: Affine
    crs: CRS
    resolution_m: float
    notes: dict[str, str] = field(default_factory=dict)
    depth_shift_m: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (int(self.depth_m.shape[0]), int(self.depth_m.shape[1]))

    @property
    def uncertainty_m(self) -> np.ndarray:
        """One-sigma uncertainty per cell, metres: ``1 / sqrt(confidence)``.

        The root of the harmonic mean of the estimates' variances. It does not shrink with the
        count: the estimates that fall in one cell are neighbouring pixels of a few lines, whose
        errors are largely shared, so treating them as independent (``1 / sqrt(sum 1/sigma^2)``)
        would claim far more than the data holds.
        """
        return uncertainty_from_confidence(self.confidence)

    def cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row, column and an inside-the-grid mask of map points ``x, y`` (rows/cols clipped to the grid)."""
        col = np.floor((np.asarray(x) - self.transform.c) / self.resolution_m).astype(np.int64)
        row = np.floor((self.transform.f - np.asarray(y)) / self.resolution_m).astype(np.int64)
        inside = (row >= 0) & (row < self.shape[0]) & (col >= 0) & (col < self.shape[1])
        return np.clip(row, 0, self.shape[0] - 1), np.clip(col, 0, self.shape[1] - 1), inside


ROW_BLOCK_CELLS = 16_000_000
"""Cells of a grid that writers make and write at a time (64 MB of float32)."""


def row_blocks(shape: tuple[int, int]) -> list[slice]:
    """The blocks of rows a grid of ``shape`` (rows, cols) is written in, so that no writer holds a
    second copy of the whole grid: multiples of 256 rows (whole rows of 256-cell tiles), about
    :data:`ROW_BLOCK_CELLS` cells each; one block for a small grid."""
    height, width = shape
    step = max(256, ROW_BLOCK_CELLS // max(width, 1) // 256 * 256)
    return [slice(r0, min(r0 + step, height)) for r0 in range(0, height, step)]


def uncertainty_from_confidence(confidence: np.ndarray) -> np.ndarray:
    """:attr:`FusedGrid.uncertainty_m` of cells with ``confidence`` (any part of a grid): ``1 / sqrt``, NaN where not positive."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(confidence > 0, 1.0 / np.sqrt(confidence), np.nan).astype(np.float32)


@dataclass
class RunSummary:
    """What a finished run produced: the grid, per-line statistics, written files."""

    grid: FusedGrid | None
    lines: list[dict[str, Any]] = field(default_factory=list)
    outputs: list[Path] = field(default_factory=list)
    skipped_lines: list[Path] = field(default_factory=list)
    failed_lines: list[tuple[Path, str]] = field(default_factory=list)
    """Lines left out for bad data (``on_error: skip``), with the error."""
    phase_seconds: dict[str, float] = field(default_factory=dict)
    """Wall time of each phase: ``soundings`` (every line's soundings), ``lines`` (estimate, place, fuse), ``writing``."""
    survey_check: Any = None
    """The :class:`~sssbathy.survey_check.CheckResult` of the run, or None when no check ran."""
