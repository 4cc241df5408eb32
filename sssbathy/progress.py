"""Progress bars for long work; the CLI decides whether they are shown."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")

enabled = True
"""Set to False (the CLI does for ``-q``) to suppress progress bars."""


def progress(items: Iterable[T], *, desc: str, total: int | None = None, unit: str = "it") -> Iterator[T] | tqdm:
    """Wrap ``items`` in a progress bar on stderr when enabled and stderr is a terminal."""
    show = enabled and sys.stderr.isatty()
    return tqdm(items, desc=desc, total=total, unit=unit, disable=not show, leave=False, file=sys.stderr)
