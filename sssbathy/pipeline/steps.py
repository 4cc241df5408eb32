"""The log line of one step of one line (``sssbathy run -v``): what it made and how long it took."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from sssbathy.swath import Swath

log = logging.getLogger("sssbathy.pipeline.runner")  # one logger for the run's steps, wherever they run


@contextmanager
def step(swath: Swath, name: str) -> Iterator[Callable[[str], None]]:
    """Log one step of a line: ``FILE: NAME: what it made (seconds)``; the caller adds what it made."""
    said: list[str] = []
    started = time.perf_counter()
    yield said.append
    log.info("%s: %s: %s (%.2f s)", swath.source, name, "; ".join(said) or "done", time.perf_counter() - started)
