"""``readers.npz``: the project's own npz survey format (see :mod:`sssbathy.formats.npz`)."""

from __future__ import annotations

from pathlib import Path

from sssbathy.formats.npz import NpzReadOptions, load_swath
from sssbathy.options import InputGlobs, field_suffixes, option
from sssbathy.readers.paths import expand
from sssbathy.stages.base import Reader
from sssbathy.swath import Swath


class NpzOptions(NpzReadOptions):
    paths: InputGlobs = option(description="npz swath files, folders or glob patterns, one file per survey line (other "
                               "files in a folder are skipped)", suffixes=(".npz",))


class NpzReader(Reader):
    """Read survey lines stored in the sssbathy npz swath format (lossless, versioned)."""

    name = "readers.npz"
    Options = NpzOptions
    options: NpzOptions

    def paths(self) -> list[Path]:
        return expand(self.options.paths, self.context.base_dir, field_suffixes(type(self.options).model_fields["paths"])).files

    def read(self, path: Path) -> Swath:
        swath = load_swath(path, self.options.max_line_gb)
        # Keep the file actually read as the source, so errors and outputs name it.
        swath.source = path
        return swath
