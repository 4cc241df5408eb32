"""Progress of long work: a bar on a terminal, plain periodic lines otherwise; the CLI decides whether either is shown.

Two forms: :func:`progress` wraps an iterable (lines, epochs); :class:`Meter` counts work in units
(pings) that long steps advance from inside a line, through :func:`advance`, so that a long line
shows its rate and the time left while it is being estimated.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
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


class Meter:
    """Work counted in ``unit`` toward ``total``, shown like :func:`progress` (a bar on a terminal,
    a plain line every ``LINE_INTERVAL_S`` otherwise, nothing when disabled).

    Work is done in parts (a line's pings): :meth:`part` opens one; inside it :func:`advance` moves
    the count, never past the part's end, since a step may go over the same pings again (the survey
    check estimates a line more than once); closing the part sets the count to its end, so steps
    that do not report still move the meter line by line.
    """

    def __init__(self, desc: str, total: int, unit: str = "ping", parts: int | None = None) -> None:
        self.desc, self.total, self.unit, self.parts = desc, total, unit, parts
        self.done = 0.0
        self.parts_done = 0
        self._end = 0.0
        self._started = self._last_line = time.monotonic()
        self._bar = None
        if enabled and sys.stderr.isatty():
            self._bar = tqdm(total=total, desc=desc, unit=unit, leave=False, file=sys.stderr)

    @contextmanager
    def part(self, size: int) -> Iterator[None]:
        """One part of ``size`` units (a line of that many pings), made the target of :func:`advance`."""
        self._end = min(float(self.total), self.done + size)
        _active.append(self)
        try:
            yield
        finally:
            _active.remove(self)
            self.parts_done += 1
            self._move_to(self._end)

    def advance(self, units: float) -> None:
        """``units`` more done within the current part (at most up to its end)."""
        self._move_to(min(self._end, self.done + units))

    def __enter__(self) -> Meter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Remove the bar (a terminal) or say nothing more (plain lines)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def _move_to(self, done: float) -> None:
        step, self.done = done - self.done, done
        if step <= 0 or not enabled:
            return
        of_parts = f"line {min(self.parts_done + 1, self.parts)} of {self.parts}" if self.parts else ""
        if self._bar is not None:
            self._bar.update(int(done) - int(done - step))  # whole pings (the estimator reports halves)
            if of_parts:
                self._bar.set_postfix_str(of_parts, refresh=False)
            return
        now = time.monotonic()
        if now - self._last_line >= LINE_INTERVAL_S and self.done < self.total:
            text = progress_line(self.desc, int(self.done), self.total, self.unit, now - self._started)
            sys.stderr.write(text + (f" ({of_parts})" if of_parts else "") + "\n")
            sys.stderr.flush()
            self._last_line = now


_active: list[Meter] = []


def advance(units: float) -> None:
    """Report ``units`` of work done to the meter whose part is open (a no-op when there is none):
    how a long step says how far it is without knowing who shows it."""
    if _active:
        _active[-1].advance(units)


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
