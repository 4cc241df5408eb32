"""The pipeline document as pydantic models: its top-level keys, the grid and each stage entry.

:func:`read_document` validates a parsed pipeline (a YAML mapping) in one pass and returns the
model together with every problem found, each as ``(location, message)``; a key with a problem
falls back to its default, so that the rest of the document (its stages above all) can still be
checked and every problem reported at once. What needs more than the document itself (the stage
registry, the file system, pyproj) is checked by :mod:`sssbathy.pipeline.config`.
"""

from __future__ import annotations

import difflib
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from sssbathy.fusers.accumulator import MAX_GRID_CELLS
from sssbathy.pipeline.executors import Execution
from sssbathy.stages.base import ROLE_PREFIX

PIPELINE_VERSION = 1
DEFAULT_RESOLUTION_M = 0.5
MIN_RESOLUTION_M = 0.01  # a centimetre: finer than any sidescan's footprint
MAX_RESOLUTION_M = 1000.0
# grid.max_cells may raise the default bound this far: 10^11 cells are 1.2 TB of float32 outputs.
MAX_CELLS_ALLOWED = 10**11
SURVEY_CHECK_MODES = ("blend", "report", "off")
"""``survey_check``: measure a learned estimator's map and move it (sssbathy.survey_check), measure only, or not at all."""
SINGLE_SLOTS = ("reader", "sparse_depth", "estimator", "fuser")
DEFAULT_TYPES = {"sparse_depth": "sparse.altimeter", "estimator": "estimators.flat", "fuser": "fusers.weighted"}

Problem = tuple[tuple[Any, ...], str]


class StageEntry(BaseModel):
    """One stage: its registered ``type`` and its ``options`` (validated by the stage's own model)."""

    model_config = ConfigDict(extra="forbid")

    type: str
    options: dict[str, Any] = Field(default_factory=dict)

    @field_validator("options", mode="before")
    @classmethod
    def _options_mapping(cls, value: Any) -> Any:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise ValueError("must be a mapping of option names to values")
        return value


class Grid(BaseModel):
    """The ``grid`` block: cell size, area of interest, and the bound on the grid's size."""

    model_config = ConfigDict(extra="forbid")

    resolution_m: float = DEFAULT_RESOLUTION_M
    aoi: str | None = None
    max_cells: int = MAX_GRID_CELLS

    @field_validator("resolution_m", mode="before")
    @classmethod
    def _resolution(cls, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ValueError(f"must be a positive number of metres, got {value!r}")
        if not MIN_RESOLUTION_M <= value <= MAX_RESOLUTION_M:
            raise ValueError(f"{value!r} m is outside {MIN_RESOLUTION_M} - {MAX_RESOLUTION_M} m "
                             "(finer than a sidescan resolves, or coarser than a survey)")
        return float(value)

    @field_validator("max_cells", mode="before")
    @classmethod
    def _max_cells(cls, value: Any) -> int:
        number = value
        if isinstance(value, str):  # YAML 1.1 reads 4e9 (no dot, no sign) as a string
            try:
                number = float(value)
            except ValueError:
                pass
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not 1 <= number <= MAX_CELLS_ALLOWED \
                or number != int(number):
            raise ValueError(f"must be a whole number of cells from 1 to {MAX_CELLS_ALLOWED:.0e}, got {value!r}")
        return int(number)

    @field_validator("aoi", mode="before")
    @classmethod
    def _aoi_text(cls, value: Any) -> Any:
        return None if value is None else str(value)


class PipelineDocument(BaseModel):
    """A whole pipeline file. Stage entries are checked for shape here, for type and options by the registry."""

    model_config = ConfigDict(extra="forbid")

    version: int
    crs: str = "auto"
    reader: StageEntry
    sparse_depth: StageEntry = StageEntry(type=DEFAULT_TYPES["sparse_depth"])
    estimator: StageEntry = StageEntry(type=DEFAULT_TYPES["estimator"])
    fuser: StageEntry = StageEntry(type=DEFAULT_TYPES["fuser"])
    grid: Grid = Field(default_factory=Grid)
    survey_check: Literal["blend", "report", "off"] = "blend"
    execution: Execution = Field(default_factory=Execution)
    writers: list[StageEntry] = Field(min_length=1)

    @field_validator("version", mode="before")
    @classmethod
    def _version(cls, value: Any) -> Any:
        if value != PIPELINE_VERSION:
            raise ValueError(f"unsupported pipeline version {value!r}; this sssbathy reads version {PIPELINE_VERSION}")
        return value

    @field_validator("crs", mode="before")
    @classmethod
    def _crs_text(cls, value: Any) -> Any:
        return str(value) if isinstance(value, int) and not isinstance(value, bool) else value

    @field_validator("reader", "sparse_depth", "estimator", "fuser", mode="before")
    @classmethod
    def _stage_shorthand(cls, value: Any) -> Any:
        return {"type": value} if isinstance(value, str) else value

    @field_validator("writers", mode="before")
    @classmethod
    def _writers_shorthand(cls, value: Any) -> Any:
        return [{"type": v} if isinstance(v, str) else v for v in value] if isinstance(value, list) else value

    @field_validator("survey_check", mode="before")
    @classmethod
    def _survey_check_off(cls, value: Any) -> Any:
        return "off" if value is False else value  # YAML reads a bare `off` as false

    @field_validator("grid", "execution", mode="before")
    @classmethod
    def _none_is_default(cls, value: Any) -> Any:
        return {} if value is None else value


TOP_KEYS = tuple(PipelineDocument.model_fields)


def read_document(data: dict[str, Any]) -> tuple[PipelineDocument | None, list[Problem]]:
    """The validated document and every problem in it; None when the stages themselves cannot be
    read (no reader, no writers). A key with a problem is left at its default in the document."""
    try:
        return PipelineDocument.model_validate(data), []
    except ValidationError as error:
        problems = [_problem(item) for item in error.errors()]
        failed = {item["loc"][0] for item in error.errors() if item["loc"]}
    # Again without the keys that failed, so the others are still checked further.
    # A key that is not text (YAML's `~:` or `1:`) is reported once and left out here too.
    kept = {key: value for key, value in data.items() if isinstance(key, str) and key not in failed}
    if "version" in failed or "version" not in kept:
        kept["version"] = PIPELINE_VERSION
    if "reader" not in kept or "writers" not in kept:
        return None, problems
    try:
        return PipelineDocument.model_validate(kept), problems
    except ValidationError as error:  # a problem the first pass could not place; every one is reported
        return None, problems + [_problem(item) for item in error.errors()]


def _problem(item: Any) -> Problem:
    """One pydantic error as ``(location, message)`` in the words the pipeline docs use."""
    loc = tuple(item["loc"])
    kind = item["type"]
    message = str(item["msg"]).removeprefix("Value error, ")
    if kind == "extra_forbidden":
        name = str(loc[-1])
        where = loc[:-1]
        if not where:
            return loc, f"unknown key{did_you_mean(name, TOP_KEYS)}; expected one of {', '.join(TOP_KEYS)}"
        if where == ("grid",):
            return loc, f"unknown grid option{did_you_mean(name, list(Grid.model_fields))}"
        if where == ("execution",):
            return loc, f"unknown key{did_you_mean(name, list(Execution.model_fields))}"
        return loc, f"unknown key{did_you_mean(name, ('type', 'options'))}; a stage has 'type' and 'options'"
    if kind == "invalid_key":  # YAML reads `~:` as a None key and `1:` as an int one
        return loc[:-1], f"a key must be a name, got {item.get('input')!r}"
    if kind == "missing":
        if loc == ("version",):
            return (), f"missing 'version' (use version: {PIPELINE_VERSION})"
        if loc == ("reader",):
            return (), "missing 'reader' stage"
        if loc == ("writers",):
            return (), "'writers' must be a non-empty list of writer stages"
        if loc[-1] == "type":
            slot = "writers" if loc[0] == "writers" else str(loc[0])
            return loc[:-1], f"missing stage 'type', e.g. type: {_prefix(slot)}.<name>"
        return loc, "required key is missing"
    if loc[:1] == ("writers",) and len(loc) == 1:
        return loc, "'writers' must be a non-empty list of writer stages"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        what = "a stage, a mapping with 'type' and optional 'options'" if _is_stage(loc) else "a mapping"
        return loc, f"must be {what}"
    if loc == ("survey_check",):
        return loc, f"must be one of {', '.join(SURVEY_CHECK_MODES)}, got {item.get('input')!r}"
    if kind == "value_error":
        return loc, message
    return loc, f"{message} (got {item.get('input')!r})"


def _is_stage(loc: tuple[Any, ...]) -> bool:
    return bool(loc) and (loc[0] in SINGLE_SLOTS or loc[0] == "writers")


def _prefix(slot: str) -> str:
    return ROLE_PREFIX.get(slot, slot)


def did_you_mean(name: str, choices: Any) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or nothing."""
    match = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""
