"""The survey phase: every input file read once, into a frozen :class:`Survey` that the line phase maps over.

Each line's soundings are needed by every line it crosses, so all soundings must exist before any
line is estimated. The survey phase reads each file once: it resolves the output CRS (from the
first line when it is ``auto``) and the area of interest, drops lines that cannot reach the AOI,
measures each line's soundings, and keeps the line itself, converted to the output CRS, as an
uncompressed npz working copy in the run's work folder. Each file is a task (:func:`survey_file`)
on the run's executor, so the soundings of many lines (a bottom track takes about a second a
line) are measured in parallel; only the file that gives ``crs: auto`` its CRS is read in the
run's process. The line phase reads the working copies, so an input file is opened once per run
however many passes the run makes, and a worker process (or a Dask worker on shared storage)
needs nothing but the copy's path.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import shapely
from pyproj import CRS
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from sssbathy.association import concat_soundings
from sssbathy.crs import auto_crs
from sssbathy.digests import sha256_of
from sssbathy.errors import DataError
from sssbathy.formats.npz import load_swath, save_swath
from sssbathy.fusers.accumulator import aoi_window, grid_too_large, tile_window
from sssbathy.products import Soundings
from sssbathy.options import StageOptions
from sssbathy.pipeline.executors import Executor
from sssbathy.pipeline.resume import WorkFolder
from sssbathy.pipeline.steps import step
from sssbathy.progress import progress
from sssbathy.stages.base import GridSpec, Reader, RunContext, SparseSource, Stage
from sssbathy.swath import Swath, drop_position_jumps

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SurveyLine:
    """One line of the survey, as the line phase needs it.

    Attributes:
        index: position among the survey's input files (outputs and logs number lines by it).
        path: the input file.
        copy: the line in the output CRS, written by the survey phase (npz, read by :meth:`load`).
        pings: pings of the line.
        dropped_pings: pings the reader and the survey phase dropped (see :attr:`Swath.dropped_pings`).
        soundings: the line's own soundings (output CRS).
        reach: ``(minx, miny, maxx, maxy)`` that the line's pixels can reach: its track's bounds
            widened by its longest slant range (output CRS).
    """

    index: int
    path: Path
    copy: Path
    pings: int
    dropped_pings: int
    soundings: Soundings
    reach: tuple[float, float, float, float]
    dropped_reasons: dict[str, int] = field(default_factory=dict)
    """How many of the dropped pings were dropped for each reason."""

    def load(self) -> Swath:
        """The line in the output CRS, named by its input file."""
        swath = load_swath(self.copy, checksum=False)  # the run's own copy: its input was checksummed
        return replace(swath, source=self.path)


@dataclass(frozen=True)
class Survey:
    """Everything survey-wide that the line phase needs, fixed before any line is estimated.

    Attributes:
        crs: the output CRS (resolved, horizontal).
        grid: the grid the lines are fused into, its area of interest in ``crs`` (the fuser's alone).
        lines: the lines that may reach the AOI, in input order.
        skipped: input files outside the AOI.
        soundings: all lines' soundings together (what each line is associated with).
        failed: input files left out for bad data (``on_error: skip``), with the error.
    """

    crs: CRS
    grid: GridSpec
    lines: tuple[SurveyLine, ...]
    skipped: tuple[Path, ...]
    soundings: Soundings
    failed: tuple[tuple[Path, str], ...] = ()

    def others(self, line: SurveyLine) -> list[Soundings]:
        """The soundings of every other line, one entry per line (the survey check hides them by line)."""
        return [other.soundings for other in self.lines if other.index != line.index]

    @property
    def pings(self) -> int:
        """Pings of all lines."""
        return sum(line.pings for line in self.lines)


@dataclass
class SurveyStages:
    """What a process needs to survey files: picklable, sent once to each worker.

    Attributes:
        context: the run's context, its output CRS resolved.
        reader, sparse: ``(class, options)`` of the pipeline's reader and sparse-depth source
            (built once per process; the source chooses its lines from ``paths``).
        paths: every input file of the survey.
        work: the run's work folder (on a cluster: storage every worker sees).
        aoi: the area of interest in the output CRS, or None.
    """

    context: RunContext
    reader: tuple[type[Stage], StageOptions]
    sparse: tuple[type[Stage], StageOptions]
    paths: list[Path]
    work: WorkFolder
    aoi: BaseGeometry | None
    _built: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_built"] = {}  # stages are built where they run
        return state

    def stages(self) -> tuple[Reader, SparseSource]:
        """The reader and the sparse-depth source, built once in this process."""
        if not self._built:
            reader_cls, reader_options = self.reader
            sparse_cls, sparse_options = self.sparse
            sparse = sparse_cls(sparse_options, self.context)
            sparse.select_lines(self.paths)  # type: ignore[attr-defined]
            self._built.update(reader=reader_cls(reader_options, self.context), sparse=sparse)
        return self._built["reader"], self._built["sparse"]


@dataclass(frozen=True)
class SurveyedFile:
    """What surveying one file gave the survey (``soundings`` None: outside the AOI, and no ``sha256``)."""

    path: Path
    sha256: str
    soundings: Soundings | None = None
    pings: int = 0
    dropped_reasons: dict[str, int] = field(default_factory=dict)
    reach: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class FileFailure:
    """A file whose data was bad (``on_error: skip``), and the error's one line."""

    path: Path
    message: str


def survey_file(stages: SurveyStages, path: Path, swath: Swath | None = None) -> SurveyedFile:
    """Read one input file (unless ``swath`` is it, read already), put it in the output CRS,
    measure its soundings and keep its working copy and soundings in the work folder: a task any
    process can run (DataError on bad data)."""
    reader, sparse = stages.stages()
    crs = stages.context.crs
    if crs is None:
        raise ValueError("survey_file needs the output CRS resolved")
    swath = drop_position_jumps((swath or reader.read(path)).to_crs(crs), Path(path))
    if stages.aoi is not None and not may_touch(swath, stages.aoi):
        log.info("%s: outside the area of interest, skipped", path)
        return SurveyedFile(Path(path), "")  # no entries in the work folder: no key needed
    # The checksum of the bytes just parsed, so that no process opens the file again for it.
    sha256 = swath.source_sha256 or sha256_of(Path(path))
    with step(swath, f"soundings ({sparse.name})") as note:
        soundings = sparse.soundings(swath)
        note(f"{soundings.count} soundings")
    work = stages.work
    work.key(Path(path), sha256)
    save_swath(swath, work.copy_path(Path(path)), compressed=False)
    reasons = dict(swath.dropped_pings)
    reach = track_reach(swath)
    work.save_soundings(Path(path), soundings, swath.n_pings, reasons, crs, reach)
    return SurveyedFile(Path(path), sha256, soundings, swath.n_pings, reasons, reach)


def survey_file_or_failure(stages: SurveyStages, path: Path) -> SurveyedFile | FileFailure:
    """:func:`survey_file`, with a data error turned into a :class:`FileFailure` (``on_error: skip``)."""
    try:
        return survey_file(stages, path)
    except DataError as error:
        return FileFailure(Path(path), str(error))


def build_survey(reader: Reader, sparse: SparseSource, context: RunContext, paths: list[Path], work: WorkFolder,
                 grid: GridSpec, aoi_in: Callable[[CRS], BaseGeometry | None], skip_bad: bool = False,
                 executor: Executor | None = None) -> Survey:
    """Read every file of ``paths`` once and return the frozen survey; working copies go to ``work``
    (when it resumes, a line it holds is not read again).

    ``reader`` and ``sparse`` are the run's stages; with an ``executor``, the files are surveyed
    by its workers (the stages rebuilt there from their class and options), in file order, the
    first one here when the output CRS is still to be resolved from it.

    ``context.crs`` None (``crs: auto``) is resolved from the first line, and ``context`` updated
    with it for the stages. ``aoi_in(crs)`` gives the area of interest in a CRS (None for none);
    the survey's grid is ``grid`` with that area, checked against ``grid.max_cells`` before any
    line is estimated. ``skip_bad``: a file with bad data is left out (in :attr:`Survey.failed`)
    instead of stopping.
    """
    sparse.select_lines(paths)
    work.folder.mkdir(parents=True, exist_ok=True)
    outcomes: dict[Path, SurveyedFile | FileFailure] = {}
    kept: dict[Path, tuple] = {}
    for path in paths:
        entry = work.load_soundings(Path(path))
        if entry is not None:
            kept[Path(path)] = entry
            log.info("%s: soundings and working copy from the work folder (resumed)", path)
            if context.crs is None:
                context.crs = entry[3]
    to_read = [Path(path) for path in paths if Path(path) not in kept]
    here = SurveyStages(context, (type(reader), reader.options), (type(sparse), sparse.options), list(paths), work,
                        aoi_in(context.crs) if context.crs is not None else None)
    here._built.update(reader=reader, sparse=sparse)  # in this process, the run's own stages
    while context.crs is None and to_read:  # crs: auto, from the first file that reads
        path = to_read.pop(0)
        try:
            swath = reader.read(path)
            context.crs = auto_crs(swath.x, swath.y, swath.crs)
            log.info("output CRS: %s (%s)", context.crs.to_string(), context.crs.name)
            here.aoi = aoi_in(context.crs)
            outcomes[path] = survey_file(here, path, swath)
        except DataError as error:
            if not skip_bad:
                raise
            outcomes[path] = FileFailure(path, str(error))
    if to_read:
        # Sent to the workers without the stages built here (see SurveyStages.__getstate__).
        results = (executor or Executor()).map(survey_file_or_failure if skip_bad else survey_file, here, to_read)
        for outcome in progress(results, desc="survey", total=len(to_read), unit="line"):
            outcomes[outcome.path] = outcome
    aoi = here.aoi
    lines: list[SurveyLine] = []
    skipped: list[Path] = []
    failed: list[tuple[Path, str]] = []
    for index, path in enumerate(Path(p) for p in paths):
        if path in kept:
            soundings, pings, reasons, _, reach = kept[path]
            lines.append(SurveyLine(index, path, work.copy_path(path), pings, sum(reasons.values()), soundings, reach, reasons))
            continue
        outcome = outcomes[path]
        if isinstance(outcome, FileFailure):
            log.warning("%s; the line is skipped (on_error: skip)", outcome.message)
            failed.append((path, outcome.message))
        elif outcome.soundings is None:
            skipped.append(path)
        else:
            work.key(path, outcome.sha256)  # the key the worker named its entries by
            lines.append(SurveyLine(index, path, work.copy_path(path), outcome.pings, sum(outcome.dropped_reasons.values()),
                                    outcome.soundings, outcome.reach, outcome.dropped_reasons))
    all_soundings = concat_soundings([line.soundings for line in lines])
    log.info("%d soundings from %d lines", all_soundings.count, len(lines))
    if context.crs is None:  # every file failed (on_error: skip), so the CRS was never resolved
        raise DataError(f"no line could be read ({len(failed)} skipped for bad data)")
    grid = replace(grid, aoi=aoi)
    check_grid_size([line.reach for line in lines], grid.aoi, grid.resolution_m, grid.max_cells)
    return Survey(context.crs, grid, tuple(lines), tuple(skipped), all_soundings, tuple(failed))


def track_reach(swath: Swath) -> tuple[float, float, float, float]:
    """``(minx, miny, maxx, maxy)``: the bounds of the track widened by the longest slant range."""
    reach = float(swath.slant_range_m.max()) if swath.n_pings else 0.0
    return (float(swath.x.min()) - reach, float(swath.y.min()) - reach,
            float(swath.x.max()) + reach, float(swath.y.max()) + reach)


def check_grid_size(reaches: list[tuple[float, float, float, float]], aoi: BaseGeometry | None, resolution_m: float,
                    max_cells: int) -> None:
    """Refuse (DataError), before any line is estimated, a survey whose grid could have more than
    ``max_cells`` cells.

    With an AOI the grid is the AOI's bounds on the lattice, whatever the lines cover; without
    one it is the tiles of the fuser's accumulator that got a pixel, which lie within the tiles
    of the lines' reach together. So a survey that passes here is not refused at the end.
    """
    if aoi is not None:
        ix0, iy0, ix1, iy1 = aoi_window(aoi.bounds, resolution_m)
    elif reaches:
        ix0, iy0, ix1, iy1 = tile_window((min(r[0] for r in reaches), min(r[1] for r in reaches),
                                          max(r[2] for r in reaches), max(r[3] for r in reaches)), resolution_m)
    else:
        return
    if (ix1 - ix0) * (iy1 - iy0) > max_cells:
        raise DataError(grid_too_large(ix1 - ix0, iy1 - iy0, resolution_m, max_cells))


def may_touch(swath: Swath, aoi: BaseGeometry) -> bool:
    """Cheap test before processing: does the track, widened by the slant range, reach the AOI?"""
    track = LineString(list(zip(swath.x, swath.y))) if swath.n_pings > 1 else Point(swath.x[0], swath.y[0])
    reach = float(swath.slant_range_m.max())
    return shapely.intersects(track.buffer(reach), aoi)
