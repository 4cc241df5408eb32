"""File formats sssbathy reads and writes itself (XTF parsing, the npz survey format), and
:func:`read_swath`: one survey file as a :class:`~sssbathy.swath.Swath`, as a library call.

The reader stages (``readers.xtf``, ``readers.npz``) are these functions with a list of paths;
every command that reads a file (``info``, ``convert``, ``dataset``, ``calibrate-nadir``,
``drape``) reads it here, with the same options.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sssbathy.errors import ConfigError, DataFileError
from sssbathy.file_checks import input_file_problem, shown
from sssbathy.options import StageOptions
from sssbathy.swath import Swath

SUFFIXES = {".xtf": "readers.xtf", ".npz": "readers.npz"}
"""The survey file types read here, by suffix, and the reader stage of each."""


def read_options(path: Path, **options: Any) -> StageOptions:
    """``options`` validated for the file type of ``path`` (by its suffix), as a pipeline validates
    the reader's; ConfigError naming any option the type does not take or a bad value, DataFileError
    for a file type sssbathy does not read."""
    from pydantic import ValidationError  # noqa: PLC0415

    from sssbathy.formats.npz import NpzReadOptions  # noqa: PLC0415 (numpy and pyproj: only when a file is read)
    from sssbathy.formats.xtf_swath import XtfReadOptions, nav_crs_problem  # noqa: PLC0415

    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise DataFileError(f"{path}: unknown survey file type {suffix!r} (expected {' or '.join(SUFFIXES)})")
    stage = SUFFIXES[suffix]
    if "paths" in options:
        raise ConfigError(f"{stage}: 'paths' is the file itself here, not an option")
    model = XtfReadOptions if suffix == ".xtf" else NpzReadOptions
    try:
        validated = model.model_validate(options)
    except ValidationError as error:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or 'options'}: {e['msg']}" for e in error.errors())
        raise ConfigError(f"{stage} options: {problems}") from None
    problem = nav_crs_problem(validated) if isinstance(validated, XtfReadOptions) else None
    if problem is not None:
        raise ConfigError(f"{stage} option nav_crs: {problem}")
    return validated


def read_swath(path: Path, **options: Any) -> Swath:
    """Read one survey line (``.xtf`` or ``.npz``) as the pipeline's reader would, with its options
    (those of ``readers.xtf`` / ``readers.npz`` but ``paths``).

    >>> swath = read_swath(Path("line.xtf"), frequency="high", layback="recorded")  # doctest: +SKIP
    """
    from sssbathy.formats.npz import load_swath  # noqa: PLC0415
    from sssbathy.formats.xtf_swath import XtfReadOptions, read_xtf_swath  # noqa: PLC0415

    path = Path(path)
    validated = read_options(path, **options)
    problem = input_file_problem(path)
    if problem is not None:
        raise DataFileError(f"{shown(path)}: {problem}")
    if isinstance(validated, XtfReadOptions):
        return read_xtf_swath(path, validated)
    return load_swath(path, validated.max_line_gb)  # type: ignore[attr-defined]
