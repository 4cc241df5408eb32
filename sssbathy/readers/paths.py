"""Expanding a reader's ``paths`` option (file names and glob patterns) into files."""

from __future__ import annotations

import glob
from pathlib import Path


def expand(patterns: list[str], base_dir: Path) -> tuple[list[Path], list[str]]:
    """Files matched by ``patterns`` (relative to ``base_dir``), sorted per pattern, no duplicates.

    Returns the files and the patterns that matched nothing.
    """
    files: list[Path] = []
    unmatched: list[str] = []
    seen: set[Path] = set()
    for pattern in patterns:
        full = Path(pattern).expanduser()
        if not full.is_absolute():
            full = base_dir / full
        matches = sorted(Path(p) for p in glob.glob(str(full)) if Path(p).is_file())
        if not matches:
            unmatched.append(pattern)
        for match in matches:
            if match.resolve() not in seen:
                seen.add(match.resolve())
                files.append(match)
    return files, unmatched
