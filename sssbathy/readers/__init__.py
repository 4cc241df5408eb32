"""Reader stages (survey files to canonical swaths), and :func:`read_swath`, the same reading as a library call."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sssbathy.errors import ConfigError, DataFileError
from sssbathy.file_checks import input_file_problem
from sssbathy.stages.base import Reader, RunContext
from sssbathy.swath import Swath


def reader_for(path: Path) -> type[Reader]:
    """The reader stage class for a survey file, by its suffix."""
    from sssbathy.readers.npz import NpzReader  # noqa: PLC0415 (the readers import this package)
    from sssbathy.readers.xtf import XtfReader  # noqa: PLC0415

    by_suffix: dict[str, type[Reader]] = {".xtf": XtfReader, ".npz": NpzReader}
    cls = by_suffix.get(path.suffix.lower())
    if cls is None:
        raise DataFileError(f"{path}: unknown survey file type {path.suffix.lower()!r} (expected .xtf or .npz)")
    return cls


def make_reader(path: Path, **options: Any) -> Reader:
    """The reader stage for ``path`` with ``options`` (those of ``readers.xtf`` / ``readers.npz``, without ``paths``),
    validated as a pipeline validates them; ConfigError naming any option the reader does not take or a bad value."""
    cls = reader_for(path)
    if "paths" in options:
        raise ConfigError(f"{cls.name}: 'paths' is the file itself here, not an option")
    try:
        validated = cls.Options.model_validate({"paths": [str(path)], **options})
    except ValidationError as error:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or 'options'}: {e['msg']}" for e in error.errors())
        raise ConfigError(f"{cls.name} options: {problems}") from None
    for option, message in cls.check_options(validated, Path.cwd()):
        raise ConfigError(f"{cls.name} option {option}: {message}")
    return cls(validated, RunContext(crs=None, base_dir=Path.cwd()))


def read_swath(path: Path, **options: Any) -> Swath:
    """Read one survey line (``.xtf`` or ``.npz``) as the pipeline's reader would, with its options.

    >>> swath = read_swath(Path("line.xtf"), frequency="high", layback="recorded")  # doctest: +SKIP
    """
    problem = input_file_problem(path)
    if problem is not None:
        raise DataFileError(f"{path}: {problem}")
    return make_reader(path, **options).read(path)
