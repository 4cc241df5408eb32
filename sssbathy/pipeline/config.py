"""Validating a pipeline before any survey data is read.

Everything ``sssbathy run`` needs is checked here. The document itself (its keys, the grid,
``execution``, the shape of each stage entry) is one pydantic model
(:mod:`sssbathy.pipeline.document`); each stage's options are its own pydantic model, looked up
by type in the registry; then what needs more than the document: input files exist, outputs can
be written and spare the inputs, the CRS parses, the area of interest reads, each stage's
``check_options``. All problems are collected and reported together, each as ``FILE:LINE
location: message``.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import shapely
from pydantic import ValidationError
from pyproj import CRS
from shapely.geometry import shape
from shapely.geometry.base import BaseGeometry

from sssbathy.crs import AUTO, INSTANTANEOUS_WATER_LEVEL, parse_crs, vertical_direction
from sssbathy.errors import ConfigError
from sssbathy.file_checks import NOT_FOUND, input_file_problem, shown
from sssbathy.fusers.accumulator import MAX_GRID_CELLS
from sssbathy.options import StageOptions, field_suffixes, path_role
from sssbathy.pipeline.document import SINGLE_SLOTS, Grid, StageEntry, did_you_mean, read_document
from sssbathy.pipeline.executors import Execution
from sssbathy.pipeline.source import Location, PipelineSource
from sssbathy.readers.paths import expand
from sssbathy.registry import StageRegistry, default_registry
from sssbathy.stages.base import ROLE_PREFIX, Stage

log = logging.getLogger(__name__)

DEGRADED_OPTIONS = ("fraction", "noise_m", "bias_m", "seed")
"""Options that thin or perturb sparse depth: ``sparse.degraded``'s, once every source's."""



@dataclass
class StageSpec:
    """One validated stage of the pipeline: its class and options."""

    slot: str
    cls: type[Stage]
    options: StageOptions


@dataclass
class Pipeline:
    """A validated pipeline, ready to run."""

    path: Path
    crs: CRS | None
    reader: StageSpec
    sparse_depth: StageSpec
    estimator: StageSpec
    fuser: StageSpec
    writers: list[StageSpec]
    resolution_m: float
    aoi: BaseGeometry | None
    aoi_crs: CRS | None
    max_grid_cells: int = MAX_GRID_CELLS
    survey_check: str = "blend"
    execution: Execution = field(default_factory=Execution)
    settings: dict[str, Any] = field(default_factory=dict)
    inputs: list[Path] = field(default_factory=list)

    @property
    def base_dir(self) -> Path:
        """Folder relative paths in the pipeline are resolved against."""
        return self.path.absolute().parent

    def stages(self) -> list[StageSpec]:
        """All stages in chain order."""
        return [self.reader, self.sparse_depth, self.estimator, self.fuser, *self.writers]


class _Problems:
    """Problems found so far; :attr:`items` lists them in the order of the lines they are on."""

    def __init__(self, source: PipelineSource) -> None:
        self.source = source
        self._found: list[tuple[int, int, str]] = []

    def add(self, location: Location, message: str) -> None:
        where = self.source.line_of(location)
        dotted = ".".join(str(p) for p in location)
        line = where.rsplit(":", 1)[-1]
        order = int(line) if line.isdigit() else 10**9  # --set and file-level problems after the file's lines
        self._found.append((order, len(self._found), f"{where} {dotted}: {message}" if dotted else f"{where}: {message}"))

    @property
    def items(self) -> list[str]:
        return [text for _, _, text in sorted(self._found)]


def load_pipeline(
    path: Path, overrides: list[str] | None = None, registry: StageRegistry | None = None, out_dir: Path | None = None
) -> Pipeline:
    """Read, override and validate a pipeline file (``-``: standard input); ConfigError listing every problem found.

    ``out_dir``: every writer's output goes into this folder under its own file name (``run --out``).
    """
    source = PipelineSource.from_file(path)
    for assignment in overrides or []:
        source.apply_override(assignment)
    return validate(source, registry or default_registry(), out_dir)


def validate(source: PipelineSource, registry: StageRegistry, out_dir: Path | None = None) -> Pipeline:
    """Validate parsed pipeline data (see module docs)."""
    problems = _Problems(source)
    data = source.data
    if not isinstance(data, dict):
        raise ConfigError(f"{source.path}: a pipeline must be a mapping of roles (reader, estimator, ...)")
    base_dir = source.path.absolute().parent
    outputs_into = None if out_dir is None else out_dir.expanduser().absolute()

    document, found = read_document(data)
    for location, message in found:
        problems.add(location, message)

    crs: CRS | None = None
    raw_crs = document.crs if document is not None else AUTO
    if raw_crs != AUTO:
        try:
            crs = parse_crs(raw_crs)
            if not crs.is_projected:
                problems.add(("crs",), f"{raw_crs!r} is not a projected CRS; grids need metres (use 'auto' for UTM)")
        except ConfigError as error:
            problems.add(("crs",), str(error))

    specs: dict[str, StageSpec | None] = {slot: None for slot in SINGLE_SLOTS}
    writers: list[StageSpec] = []
    if document is not None:
        for slot in SINGLE_SLOTS:
            specs[slot] = _stage(getattr(document, slot), (slot,), slot, registry, problems, base_dir, outputs_into)
        for i, entry in enumerate(document.writers):
            spec = _stage(entry, ("writers", i), "writers", registry, problems, base_dir, outputs_into)
            if spec is not None:
                writers.append(spec)
        _check_distinct_outputs(writers, problems)
        _check_vertical_axis(crs, raw_crs, writers, problems)

    grid = document.grid if document is not None else Grid()
    aoi, aoi_crs = None, None
    if grid.aoi is not None:
        try:
            aoi, aoi_crs = parse_aoi(grid.aoi, base_dir)
        except ConfigError as error:
            problems.add(("grid", "aoi"), str(error))

    execution = document.execution if document is not None else Execution()
    if execution.work_dir is not None and not execution.work_dir.is_absolute():
        execution = execution.model_copy(update={"work_dir": base_dir / execution.work_dir})

    inputs: list[Path] = []
    reader = specs.get("reader")
    if reader is not None:
        paths_field = type(reader.options).model_fields.get("paths")
        inputs = expand(getattr(reader.options, "paths", []), base_dir,
                        field_suffixes(paths_field) if paths_field is not None else ()).files
    _check_outputs_spare_inputs(writers, [*inputs, source.path], problems)

    if problems.items:
        count = len(problems.items)
        raise ConfigError(
            f"{count} problem{'s' if count > 1 else ''} in {source.path}:\n" + "\n".join(problems.items),
            problems.items,
        )
    assert document is not None and reader is not None and all(specs[s] is not None for s in SINGLE_SLOTS)
    settings = json.loads(json.dumps(data, default=str))
    return Pipeline(
        path=source.path,
        crs=crs,
        reader=reader,
        sparse_depth=specs["sparse_depth"],  # type: ignore[arg-type]
        estimator=specs["estimator"],  # type: ignore[arg-type]
        fuser=specs["fuser"],  # type: ignore[arg-type]
        writers=writers,
        resolution_m=grid.resolution_m,
        max_grid_cells=grid.max_cells,
        aoi=aoi,
        aoi_crs=aoi_crs,
        survey_check=document.survey_check,
        execution=execution,
        settings=settings,
        inputs=inputs,
    )


def _stage(
    entry: StageEntry, location: Location, slot: str, registry: StageRegistry, problems: _Problems, base_dir: Path,
    out_dir: Path | None = None,
) -> StageSpec | None:
    name = entry.type
    prefix = ROLE_PREFIX[slot]
    if not name.startswith(prefix + "."):
        known = registry.names(prefix)
        problems.add(
            (*location, "type"),
            f"{name!r} cannot be used as {slot}: this slot takes {prefix}.* stages ({', '.join(known)})",
        )
        return None
    try:
        cls = registry.get(name)
    except ConfigError as error:
        problems.add((*location, "type"), str(error))
        return None
    raw_options = entry.options
    previous = problems.source.replaced_types.get(location)
    if previous is not None:
        raw_options = _options_kept_for(raw_options, cls, previous, location, problems.source)
    resolved = _resolve_paths(cls.Options, raw_options, base_dir, out_dir)
    try:
        options = cls.Options.model_validate(resolved)
    except ValidationError as error:
        for item in _merge_union_errors(error.errors(), cls.Options):
            loc = (*location, "options", *item["loc"])
            if item["type"] == "extra_forbidden":
                option_name = str(item["loc"][0])
                hint = did_you_mean(option_name, list(cls.Options.model_fields))
                if slot == "sparse_depth" and option_name in DEGRADED_OPTIONS and name != "sparse.degraded":
                    hint = f"; {option_name} is an option of sparse.degraded, which wraps {name} (docs/sparse.md)"
                problems.add(loc, f"unknown option for {name!r}{hint}")
            elif item["type"] == "missing":
                problems.add(loc, f"required option of {name!r} is missing")
            else:
                problems.add(loc, f"{item['msg']} (got {item.get('input')!r})")
        return None
    _check_paths(options, (*location, "options"), problems, base_dir)
    for option_name, message in cls.check_options(options, base_dir):
        problems.add((*location, "options", option_name), message)
    return StageSpec(slot=slot, cls=cls, options=options)


def _merge_union_errors(errors: list[Any], model: type[StageOptions]) -> list[dict[str, Any]]:
    """One error per option whose value fitted none of the members of a union type.

    pydantic reports such a value once per member, each located at ``(option, member tag)``, e.g.
    ``layback.literal['none','recorded']`` and ``layback.constrained-float``; the user wants one
    line: ``layback: Input should be 'none' or 'recorded', or greater than or equal to 0``.
    """
    merged: list[dict[str, Any]] = []
    by_option: dict[Any, dict[str, Any]] = {}
    for item in errors:
        loc = tuple(item["loc"])
        field = model.model_fields.get(str(loc[0])) if loc else None
        is_union = field is not None and typing.get_origin(field.annotation) in (typing.Union, types.UnionType)
        if len(loc) == 2 and isinstance(loc[1], str) and is_union:
            first = by_option.get(loc[0])
            if first is None:
                first = by_option[loc[0]] = {**item, "loc": (loc[0],)}
                merged.append(first)
            else:
                more = str(item["msg"]).removeprefix("Input should be ")
                first["msg"] = f"{first['msg']}, or {more}"
            continue
        merged.append(dict(item))
    return merged


def _options_kept_for(raw_options: dict[str, Any], cls: type[Stage], previous: str, location: Location,
                      source: PipelineSource) -> dict[str, Any]:
    """The options to validate for a stage whose type ``--set`` changed from ``previous``.

    The file's options were written for ``previous``: those the new type does not have are dropped,
    with a warning, so that one ``--set estimator.type=...`` swaps the stage (an ablation). Options
    given on the command line, and options the new type shares by name, are kept and validated.
    """
    known = cls.Options.model_fields
    from_command_line = (*location, "options") in source.overridden
    kept: dict[str, Any] = {}
    dropped: list[str] = []
    for key, value in raw_options.items():
        if key in known or from_command_line or (*location, "options", key) in source.overridden:
            kept[key] = value
        else:
            dropped.append(str(key))
    if dropped:
        log.warning("%s %s: --set changed the type from %s to %s; ignoring the file's options that %s does not have: %s",
                    source.line_of((*location, "options")), ".".join(map(str, location)), previous, cls.name,
                    cls.name, ", ".join(dropped))
    return kept


def _resolve_paths(model: type[StageOptions], raw: dict[str, Any], base_dir: Path,
                   out_dir: Path | None = None) -> dict[str, Any]:
    """Make relative path options absolute against the pipeline's folder (outputs into ``out_dir`` if given)."""
    out = dict(raw)
    for name, info in model.model_fields.items():
        role = path_role(info)
        value = out.get(name)
        if value is None or role is None:
            continue
        if role == "input-globs":
            values = [value] if isinstance(value, str) else value
            if isinstance(values, list):
                out[name] = [str(_absolute(str(v), base_dir)) for v in values]
        elif isinstance(value, (str, Path)):
            if role == "output" and out_dir is not None:
                out[name] = str(out_dir / Path(str(value)).name)
            else:
                out[name] = str(_absolute(str(value), base_dir))
    return out


def _absolute(value: str, base_dir: Path) -> Path:
    path = Path(value).expanduser()
    return path if path.is_absolute() else (base_dir / path)


def _check_paths(options: StageOptions, location: Location, problems: _Problems, base_dir: Path) -> None:
    for name, info in type(options).model_fields.items():
        role = path_role(info)
        value = getattr(options, name)
        if role is None or value is None:
            continue
        where = (*location, name)
        if role == "input-globs":
            suffixes = field_suffixes(info)
            matched = expand(value, base_dir, suffixes)
            kinds = " or ".join(suffixes) if suffixes else "readable"
            for pattern in matched.unmatched:
                problems.add(where, f"no {kinds} file matches {shown(pattern)}")
            for skipped in matched.skipped:
                log.warning("%s: skipped: not a %s file", skipped, kinds)
        elif role == "input" and (problem := input_file_problem(value)) is not None:
            problems.add(where, f"input file not found: {shown(value)}" if problem == NOT_FOUND else f"{shown(value)}: {problem}")
        elif role == "output":
            suffixes = field_suffixes(info)
            if suffixes and Path(value).suffix.lower() not in suffixes:
                problems.add(where, f"{Path(value).name}: this writer cannot write {Path(value).suffix or 'files without a suffix'}"
                                    f" (use {' or '.join(suffixes)})")
                continue
            problem = writable_problem(Path(value))
            if problem:
                problems.add(where, problem)


def writable_problem(path: Path) -> str | None:
    """Why ``path`` could not be written (None if it can): an existing folder, no writable ancestor,
    or a name the operating system refuses (too long, a NUL character)."""
    try:
        return _writable_problem(path)
    except ValueError:
        return f"{shown(path)}: not a valid file name (it holds a NUL character)"
    except OSError as error:
        return f"cannot write {shown(path)}: {error.strerror or error}"


def _writable_problem(path: Path) -> str | None:
    if path.is_dir():
        return f"{path} is a folder, expected a file name"
    if path.exists() and not os.access(path, os.W_OK):
        return f"{path} exists and is not writable"
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"cannot create {path.parent}: {ancestor} is not a folder"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot write into {ancestor}"
    # Permission bits do not say everything (read-only mounts, /proc, /sys): try a file there.
    try:
        with tempfile.NamedTemporaryFile(dir=ancestor, prefix=".sssbathy-check-"):
            pass
    except OSError as error:
        return f"cannot write into {ancestor}: {error.strerror or error}"
    return None


def _check_distinct_outputs(writers: list[StageSpec], problems: _Problems) -> None:
    seen: dict[Path, int] = {}
    for i, spec in enumerate(writers):
        for name, info in type(spec.options).model_fields.items():
            value = getattr(spec.options, name)
            if path_role(info) == "output" and value is not None:
                key = Path(value).resolve()
                if key in seen:
                    problems.add(("writers", i, "options", name), f"{value} is also written by writers.{seen[key]}")
                seen[key] = i


def _check_vertical_axis(crs: CRS | None, raw_crs: Any, writers: list[StageSpec], problems: _Problems) -> None:
    """A compound CRS's vertical axis must point the way the writers' values do.

    sssbathy's values are relative to the water surface at survey time (no tide or datum
    reduction), which is EPSG:5831 (depth, down) or EPSG:5829 (height, up); another vertical
    datum in the same direction is accepted with a warning, one in the other direction refused.
    """
    direction = vertical_direction(crs)
    if direction is None:
        return
    for i, spec in enumerate(writers):
        wanted = spec.cls.vertical_direction(spec.options)
        if wanted is not None and wanted != direction:
            problems.add(("crs",), f"{raw_crs!r} has a vertical axis pointing {direction}, but writers.{i} ({spec.cls.name}) "
                                   f"writes values positive {wanted}; use {INSTANTANEOUS_WATER_LEVEL[wanted]} or the "
                                   f"horizontal CRS alone")
    assert crs is not None
    vertical = next(sub for sub in crs.sub_crs_list if sub.is_vertical)
    if vertical.to_epsg() not in (5831, 5829):
        log.warning("crs %s: values are relative to the water surface at survey time; sssbathy does not reduce them to "
                    "%s (EPSG:5831 / 5829 say what they are)", raw_crs, vertical.name)


def _check_outputs_spare_inputs(writers: list[StageSpec], inputs: list[Path], problems: _Problems) -> None:
    """No writer may write over an input file or the pipeline itself (it would be replaced by the output)."""
    protected = {path.resolve() for path in inputs if str(path) != "-"}
    for i, spec in enumerate(writers):
        for name, info in type(spec.options).model_fields.items():
            value = getattr(spec.options, name)
            if path_role(info) == "output" and value is not None and Path(value).resolve() in protected:
                problems.add(("writers", i, "options", name), f"{value} is an input of this pipeline; it would be overwritten")


def parse_aoi(value: str, base_dir: Path) -> tuple[BaseGeometry, CRS | None]:
    """An area of interest from a GeoJSON file (its CRS, WGS84 by default) or WKT (output CRS)."""
    candidate = _absolute(value, base_dir)
    if candidate.suffix.lower() in (".geojson", ".json"):
        problem = input_file_problem(candidate)
        if problem == NOT_FOUND:
            raise ConfigError(f"area-of-interest file not found: {candidate}")
        if problem is not None:
            raise ConfigError(f"area-of-interest file {candidate}: {problem}")
        try:
            doc = json.loads(candidate.read_text())
            features = doc.get("features") if doc.get("type") == "FeatureCollection" else [doc]
            geoms = [shape(f["geometry"] if "geometry" in f else f) for f in features]
        except (ValueError, KeyError, TypeError, AttributeError) as error:
            raise ConfigError(f"{candidate}: not a GeoJSON polygon layer ({error})") from error
        name = (doc.get("crs") or {}).get("properties", {}).get("name")
        crs = parse_crs(name) if name else CRS.from_epsg(4326)
        geom = shapely.union_all(geoms)
    else:
        try:
            geom = shapely.from_wkt(value)
        except shapely.errors.GEOSException as error:
            raise ConfigError(f"not a GeoJSON file name or WKT geometry: {value!r}") from error
        crs = None
    if geom.is_empty or geom.area <= 0:
        raise ConfigError(f"area of interest {value!r} has no area")
    return geom, crs
