"""Progress of long work: a bar on a terminal, plain periodic lines otherwise; the CLI decides whether either is shown."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")

enabled = True
"""Set to False (the CLI does for ``-q``) to suppress progress."""

LINE_INTERVAL_S = 30.0
"""Off a terminal (a log file, CI, nohup), one plain line at most this often."""


def progress(items: Iterable[T], *, desc: str, total: int | None = None, unit: str = "it") -> Iterator[T] | tqdm:
    """Wrap ``items`` in a progress bar on stderr when enabled and stderr is a terminal; when
    enabled and not a terminal, write a plain line (done, rate, time left) to stderr every
    ``LINE_INTERVAL_S`` seconds instead."""
    if not enabled:
        return iter(items)
    if sys.stderr.isatty():
        return tqdm(items, desc=desc, total=total, unit=unit, leave=False, file=sys.stderr)
    return _plain_lines(items, desc, total, unit)


def _plain_lines(items: Iterable[T], desc: str, total: int | None, unit: str) -> Iterator[T]:
    started = last = time.monotonic()
    done = 0
    for item in items:
        yield item
        done += 1
        now = time.monotonic()
        if now - last >= LINE_INTERVAL_S and (total is None or done < total):
            sys.stderr.write(progress_line(desc, done, total, unit, now - started) + "\n")
            sys.stderr.flush()
            last = now


def progress_line(desc: str, done: int, total: int | None, unit: str, elapsed_s: float) -> str:
    """``lines: 3 of 8 lines done in 1 min 12 s, 2.5 line/min, about 2 min left`` (the rate in the
    unit per second or per minute, whichever reads better)."""
    rate = done / elapsed_s if elapsed_s > 0 else 0.0
    per, scale = ("s", 1.0) if rate >= 1.0 else ("min", 60.0)
    text = f"{desc}: {done}{f' of {total}' if total is not None else ''} {unit}s done in {_duration(elapsed_s)}, " \
           f"{rate * scale:.1f} {unit}/{per}"
    if total is not None and rate > 0:
        text += f", about {_duration((total - done) / rate)} left"
    return text


def _duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds} s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes} min {seconds} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes} min"
