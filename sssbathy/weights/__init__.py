"""Shipped network weights and their registry (file names, sha256, what produced them).

``registry.json`` maps a name (``builtin``, ``builtin-sidescan-only``) to its member files, each
with a sha256 that is checked on every load, and to how they were trained.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sssbathy.errors import ConfigError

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
