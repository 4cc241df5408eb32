"""sha256 of files: shipped weights, checkpoints, and the run cache's keys."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import BinaryIO


def sha256_of(path: Path) -> str:
    """Hex sha256 of a file, read in blocks (a survey line can be gigabytes)."""
    with open(path, "rb") as handle:
        return sha256_of_stream(handle)


def sha256_of_stream(handle: BinaryIO) -> str:
    """Hex sha256 of what is left to read in an open binary file, read in blocks; the file is left at its end."""
    digest = hashlib.sha256()
    for block in iter(lambda: handle.read(1 << 22), b""):
        digest.update(block)
    return digest.hexdigest()
