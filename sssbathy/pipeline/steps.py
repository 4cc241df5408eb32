"""The log line of one step of the run (``sssbathy run -v``): what it made and how long it took."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from sssbathy.swath import Swath

log = logging.getLogger("sssbathy.pipeline.runner")  # one logger for the run's steps, wherever they run


@contextmanager
def step(subject: Swath | str, name: str) -> Iterator[Callable[[str], None]]:
    """Log one step: ``FILE: NAME: what it made (seconds)`` for a line's swath, ``SUBJECT: NAME: ...``
    for a survey-wide step (``"survey"``); the caller adds what it made."""
    said: list[str] = []
    started = time.perf_counter()
    yield said.append
    where = subject if isinstance(subject, str) else subject.source
    log.info("%s: %s: %s (%.2f s)", where, name, "; ".join(said) or "done", time.perf_counter() - started)
