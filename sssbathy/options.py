"""Typed stage options: every option is declared once, with a description and a unit.

A stage's ``Options`` class derives from :class:`StageOptions`. Each field is declared with
:func:`option`, which records a description and a unit (``"-"`` for dimensionless values); that
one declaration drives validation (unknown keys rejected, types and bounds checked),
``sssbathy stages TYPE`` tables and the docs.

Path options use :data:`InputPath` (must exist before the run starts) or :data:`OutputPath`
(its folder must be writable). Relative paths are resolved against the pipeline file's folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, get_args

from pydantic import BaseModel, ConfigDict, Field
from pydantic.fields import FieldInfo


class PathRole:
    """Marker placed in ``Annotated`` metadata to tell the validator how a path is used."""

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def __repr__(self) -> str:
        return f"PathRole({self.kind!r})"


INPUT = PathRole("input")
OUTPUT = PathRole("output")

InputPath = Annotated[Path, INPUT]
"""A file the stage reads: checked to exist when the pipeline is validated."""

OutputPath = Annotated[Path, OUTPUT]
"""A file the stage writes: its folder is created if needed and must be writable."""

InputGlobs = Annotated[list[str], PathRole("input-globs")]
"""A list of file names or glob patterns; each must match at least one file."""


class StageOptions(BaseModel):
    """Base of every stage's options model: unknown keys are errors, values are validated on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


def option(default: Any = ..., *, description: str, unit: str = "-", suffixes: tuple[str, ...] = (),
           **constraints: Any) -> Any:
    """Declare an option field with its description and unit (``"-"`` when dimensionless).

    ``constraints`` are pydantic's (``gt``, ``ge``, ``le``, ...). Pass ``...`` as ``default``
    for a required option. ``suffixes``: for a path option, the file suffixes (lower case, with
    the dot) the stage can handle; another suffix fails validation, before any data is read.
    """
    extra: dict[str, Any] = {"unit": unit}
    if suffixes:
        extra["suffixes"] = list(suffixes)
    return Field(default, description=description, json_schema_extra=extra, **constraints)


def field_unit(info: FieldInfo) -> str:
    """The unit declared for an options field (``"-"`` if none)."""
    extra = info.json_schema_extra
    if isinstance(extra, dict):
        return str(extra.get("unit", "-"))
    return "-"


def field_suffixes(info: FieldInfo) -> tuple[str, ...]:
    """The file suffixes declared for a path option (empty: any)."""
    extra = info.json_schema_extra
    if isinstance(extra, dict) and isinstance(extra.get("suffixes"), list):
        return tuple(str(v) for v in extra["suffixes"])
    return ()


def path_role(info: FieldInfo) -> str | None:
    """``"input"``, ``"output"``, ``"input-globs"`` or None for a field that is not a path.

    Looks through ``Optional[...]`` wrappers, where pydantic keeps the marker inside the union.
    """
    for item in info.metadata:
        if isinstance(item, PathRole):
            return item.kind
    return _role_in(info.annotation)


def _role_in(annotation: Any) -> str | None:
    for item in getattr(annotation, "__metadata__", ()):
        if isinstance(item, PathRole):
            return item.kind
    for arg in get_args(annotation):
        role = _role_in(arg)
        if role:
            return role
    return None
