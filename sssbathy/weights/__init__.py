"""Shipped network weights and their registry (file names, sha256, what produced them).

``registry.json`` maps a name (``builtin``, ``builtin-sidescan-only``) to its member files, each
with a sha256 that is checked on every load, and to how they were trained.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sssbathy.digests import sha256_of
from sssbathy.errors import ConfigError, DataFileError
from sssbathy.file_checks import is_file

WEIGHTS_DIR = Path(__file__).resolve().parent
REGISTRY = WEIGHTS_DIR / "registry.json"


def registry() -> dict[str, Any]:
    """The registry of shipped weights (empty if none are shipped)."""
    if not REGISTRY.is_file():
        return {}
    return json.loads(REGISTRY.read_text())


def builtin_members(name: str) -> list[tuple[Path, str]]:
    """(file, sha256) of each member of the shipped weights ``name``."""
    entries = registry()
    if name not in entries:
        known = ", ".join(sorted(entries)) or "none"
        raise ConfigError(f"no shipped weights named {name!r} (shipped: {known})")
    return [(WEIGHTS_DIR / m["file"], m["sha256"]) for m in entries[name]["members"]]


def verify_builtin(name: str) -> None:
    """Check that every member file of the shipped weights ``name`` is there and matches its sha256."""
    for path, expected in builtin_members(name):
        if not path.is_file():
            raise DataFileError(f"{path}: shipped weights file missing (reinstall sssbathy)")
        digest = sha256_of(path)
        if digest != expected:
            raise DataFileError(f"{path}: weights sha256 {digest[:12]}... does not match the registered {expected[:12]}...")


def initial_checkpoints(init: str | None, members: int) -> list[Path | None]:
    """What each of ``members`` trainings starts from: nothing, one checkpoint file for all, or,
    for the name of shipped weights (``builtin``), member ``k`` of those for member ``k`` (cycling
    when the ensemble is larger), checked against their sha256 first.

    Raises :class:`ConfigError` for a value that is neither a file nor a shipped name.
    """
    if init is None:
        return [None] * members
    if init in registry():
        verify_builtin(init)
        files = [path for path, _ in builtin_members(init)]
        return [files[k % len(files)] for k in range(members)]
    path = Path(init)
    if not is_file(path):
        known = ", ".join(sorted(registry())) or "none"
        raise ConfigError(f"--init {init}: no such checkpoint file, and no shipped weights of that name (shipped: {known})")
    return [path] * members
