"""Base classes of the five stage roles and the context a stage runs in.

A stage class has a ``name`` of the form ``<prefix>.<name>`` (``readers.xtf``,
``estimators.flat``), a docstring whose first line is its summary, and an ``Options`` model
derived from :class:`~sssbathy.options.StageOptions`. Stages are constructed with validated
options and a :class:`RunContext`; nothing heavy happens in ``__init__`` so that a pipeline can
be validated without reading data.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from pyproj import CRS
from shapely.geometry.base import BaseGeometry

from sssbathy.fusers.accumulator import MAX_GRID_CELLS
from sssbathy.options import StageOptions
from sssbathy.products import DepthEstimate, FusedGrid, LineProduct, PlacedPoints, RunSummary, Soundings, SparseDepth
from sssbathy.swath import Swath

ROLE_PREFIX: dict[str, str] = {
    "reader": "readers",
    "sparse_depth": "sparse",
    "estimator": "estimators",
    "fuser": "fusers",
    "writers": "writers",
}
"""Pipeline slot -> the stage-name prefix a stage in that slot must have."""


@dataclass
class RunContext:
    """Settings every stage of one run shares.

    Attributes:
        crs: output CRS, or None while it is still ``auto`` (resolved from the first line read).
        settings: the validated pipeline as plain data, written into output metadata.
        base_dir: folder relative paths were resolved against.
    """

    crs: CRS | None
    settings: dict[str, Any] = field(default_factory=dict)
    base_dir: Path = Path(".")


@dataclass(frozen=True)
class GridSpec:
    """The survey's grid, as the pipeline's ``grid`` block and the survey phase fix it; a fuser's alone.

    Attributes:
        resolution_m: cell size, metres.
        aoi: area of interest in the output CRS (the grid is clipped to it), or None.
        max_cells: the most cells the grid may have (``grid.max_cells``).
    """

    resolution_m: float
    aoi: BaseGeometry | None = None
    max_cells: int = MAX_GRID_CELLS


class Stage:
    """Common base of all stages: a registered name, an options model and a summary."""

    name: ClassVar[str] = ""
    role: ClassVar[str] = ""
    Options: ClassVar[type[StageOptions]] = StageOptions

    def __init__(self, options: StageOptions, context: RunContext) -> None:
        self.options = options
        self.context = context

    @classmethod
    def check_options(cls, options: StageOptions, base_dir: Path) -> list[tuple[str, str]]:
        """Checks of validated options that need more than their types, run by ``sssbathy validate``
        before any data is read (e.g. that a weights file exists and is intact).

        Returns ``(option name, problem)`` pairs; default none. ``base_dir`` is the pipeline's folder.
        """
        return []

    @classmethod
    def summary(cls) -> str:
        """First line of the class docstring."""
        doc = inspect.getdoc(cls) or ""
        return doc.splitlines()[0] if doc else ""

    @classmethod
    def description(cls) -> str:
        """Whole class docstring."""
        return inspect.getdoc(cls) or ""


class Reader(Stage, ABC):
    """Turns survey files into :class:`~sssbathy.swath.Swath` objects, one per line."""

    role = "reader"

    @abstractmethod
    def paths(self) -> list[Path]:
        """The files this reader will read, in order; cheap (no data read)."""

    @abstractmethod
    def read(self, path: Path) -> Swath:
        """Read one line; navigation in the file's own CRS. Raise DataError on bad input."""


class SparseSource(Stage, ABC):
    """Produces sparse georeferenced soundings for a line (altimeter, DVL, nadir bottom track...)."""

    role = "sparse_depth"

    def select_lines(self, paths: list[Path]) -> list[Path]:
        """Which of the survey's lines contribute soundings (default: all)."""
        return list(paths)

    @abstractmethod
    def soundings(self, swath: Swath) -> Soundings:
        """Soundings of ``swath`` (already in the output CRS)."""


class Estimator(Stage, ABC):
    """Estimates per-pixel seabed depth and uncertainty from a waterfall and its soundings."""

    role = "estimator"
    learned: ClassVar[bool] = False
    """True for estimators whose depths come from training data (their maps get the survey check,
    :mod:`sssbathy.survey_check`); the baselines' depths come from the survey's own soundings."""

    @abstractmethod
    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        """Depth below the surface and sigma for every pixel of both sides (NaN where none).

        ``sparse.soundings`` are the line's own soundings (e.g. its altimeter under the track);
        ``sparse.image`` holds the soundings of every line of the survey associated into this
        line's waterfall (depth below the sonar, see :mod:`sssbathy.association`).
        """


class Fuser(Stage, ABC):
    """Accumulates placed points of all lines into one grid, line by line.

    Besides its options and the run's context, a fuser is given the survey's :class:`GridSpec`.
    A run fuses each line into a fuser of its own (where the line was processed, perhaps another
    process) and merges those into the survey's fuser in line order, so a fuser must be picklable
    and :meth:`merge` must give the same result as adding the lines' points in that order.
    """

    role = "fuser"

    def __init__(self, options: StageOptions, context: RunContext, grid: GridSpec) -> None:
        super().__init__(options, context)
        self.grid = grid

    @abstractmethod
    def add(self, points: PlacedPoints) -> None:
        """Add the points of one line."""

    def merge(self, other: Fuser) -> None:
        """Add everything ``other`` (a fuser of the same type and options) has accumulated."""
        raise NotImplementedError(f"{self.name} cannot merge another fuser's lines")

    def keep_on_disk(self, folder: Path) -> None:
        """Hold what is merged into this fuser in ``folder`` (a scratch folder of its own) rather
        than in memory, if it can: the run asks it of the survey's fuser, whose sums grow with
        the surveyed area, before merging any line. By default the fuser keeps them in memory."""

    def state(self) -> dict[str, Any] | None:
        """What the fuser has accumulated as plain numpy arrays (for a resumable run's cache), or
        None when it cannot say (then ``run --resume`` recomputes every line)."""
        return None

    def load_state(self, state: dict[str, Any]) -> None:
        """Take back what :meth:`state` gave (the fuser is new, of the same type and options)."""
        raise NotImplementedError(f"{self.name} cannot load a saved state")

    @abstractmethod
    def result(self) -> FusedGrid | None:
        """The fused grid (None if no point was added)."""


class Writer(Stage, ABC):
    """Writes products: called once per line, then once with the fused grid at the end."""

    role = "writers"

    def outputs(self) -> list[Path]:
        """Files this writer will create (checked for writability before the run)."""
        return []

    @classmethod
    def vertical_direction(cls, options: StageOptions) -> str | None:
        """Which way the writer's vertical values point, ``"up"`` or ``"down"`` (None: it writes none).

        Validation refuses a compound output CRS whose vertical axis points the other way.
        """
        return None

    def line_record(self, product: LineProduct) -> LineProduct:
        """What :meth:`write_line` needs of a line, made where the line was processed (perhaps a
        worker process, so it is pickled to the parent): by default the whole product. Writers
        that need less return less (:meth:`LineProduct.without_images`)."""
        return product

    def write_line(self, product: LineProduct) -> None:
        """Receive one finished line, as :meth:`line_record` made it, in line order (default: nothing)."""

    @abstractmethod
    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        """Write the final outputs; return the files written."""

    def abort(self) -> None:
        """Clean up after a failed run (remove temporary files); default: nothing."""
