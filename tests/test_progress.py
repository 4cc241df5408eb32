"""Progress: plain periodic lines off a terminal, nothing when disabled."""

from __future__ import annotations

import io

import pytest

from sssbathy import progress as progress_module
from sssbathy.progress import progress, progress_line


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_off_a_terminal_a_plain_line_every_interval(monkeypatch: pytest.MonkeyPatch) -> None:
    stderr = io.StringIO()  # not a terminal
    clock = _Clock()
    monkeypatch.setattr(progress_module.sys, "stderr", stderr)
    monkeypatch.setattr(progress_module.time, "monotonic", clock)
    monkeypatch.setattr(progress_module, "enabled", True)
    seen = []
    for item in progress(range(8), desc="lines", total=8, unit="line"):
        seen.append(item)
        clock.now += 20.0  # each line takes 20 s
    assert seen == list(range(8))
    lines = stderr.getvalue().splitlines()
    # A line every 30 s at most: after items 2, 4 and 6 (40, 80, 120 s), none after the last.
    assert lines == [
        "lines: 2 of 8 lines done in 40 s, 3.0 line/min, about 2 min 0 s left",
        "lines: 4 of 8 lines done in 1 min 20 s, 3.0 line/min, about 1 min 20 s left",
        "lines: 6 of 8 lines done in 2 min 0 s, 3.0 line/min, about 40 s left",
    ]


def test_disabled_progress_writes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    stderr = io.StringIO()
    monkeypatch.setattr(progress_module.sys, "stderr", stderr)
    monkeypatch.setattr(progress_module, "enabled", False)
    assert list(progress(range(3), desc="lines", total=3)) == [0, 1, 2]
    assert stderr.getvalue() == ""


def test_progress_line_rates_and_unknown_totals() -> None:
    assert progress_line("pings", 1200, 4800, "ping", 60.0) == "pings: 1200 of 4800 pings done in 1 min 0 s, 20.0 ping/s, about 3 min 0 s left"
    assert progress_line("windows", 5, None, "window", 7200.0) == "windows: 5 windows done in 2 h 0 min, 0.0 window/min"
