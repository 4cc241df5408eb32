"""Expanding a reader's ``paths`` option (file names, folders and glob patterns) into files."""

from __future__ import annotations

import glob
from dataclasses import dataclass, field
from pathlib import Path

from sssbathy.file_checks import in_system_tree, is_file, is_folder


@dataclass
class Matched:
    """What a list of patterns matched.

    Attributes:
        files: the matching files the reader can read, sorted per pattern, without duplicates.
        unmatched: the patterns that matched no such file.
        skipped: files a pattern matched that the reader cannot read (another suffix).
    """

    files: list[Path] = field(default_factory=list)
    unmatched: list[str] = field(default_factory=list)
    skipped: list[Path] = field(default_factory=list)


def expand(patterns: list[str], base_dir: Path, suffixes: tuple[str, ...] = ()) -> Matched:
    """Files matched by ``patterns`` (relative to ``base_dir``); a folder stands for the files in it.

    With ``suffixes`` (lower case, with the dot), only files with one of them are kept; the other
    files matched are reported in :attr:`Matched.skipped` (hidden files are ignored), so that
    ``lines/*`` or ``lines/`` picks the survey lines out of a folder that also holds other files.
    """
    out = Matched()
    seen: set[Path] = set()
    for pattern in patterns:
        full = Path(pattern).expanduser()
        if not full.is_absolute():
            full = base_dir / full
        candidates = _folder_files(full) if is_folder(full) else sorted(Path(p) for p in glob.glob(str(full)))
        found = False
        for match in candidates:
            if not is_file(match) or match.name.startswith(".") or in_system_tree(match):
                continue
            if suffixes and match.suffix.lower() not in suffixes:
                if match.resolve() not in seen:
                    seen.add(match.resolve())
                    out.skipped.append(match)
                continue
            found = True
            if match.resolve() not in seen:
                seen.add(match.resolve())
                out.files.append(match)
        if not found:
            out.unmatched.append(pattern)
    return out


def _folder_files(folder: Path) -> list[Path]:
    """The entries of ``folder``, sorted; none when it cannot be listed (the pattern is then unmatched)."""
    try:
        return sorted(folder.iterdir())
    except OSError:
        return []
