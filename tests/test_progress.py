"""Progress: plain periodic lines off a terminal, nothing when disabled."""

from __future__ import annotations

import io

import pytest

from sssbathy import progress as progress_module
from sssbathy.progress import Meter, advance, progress, progress_line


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


def test_a_meter_moves_within_a_part_and_never_past_its_end(monkeypatch: pytest.MonkeyPatch) -> None:
    """Two lines of 600 and 400 pings: the estimator's reports move the meter inside a line, a second
    pass over the same pings (the survey check) does not push it into the next line, and closing
    the line sets it to the line's end even when nothing reported."""
    stderr = io.StringIO()
    clock = _Clock()
    monkeypatch.setattr(progress_module.sys, "stderr", stderr)
    monkeypatch.setattr(progress_module.time, "monotonic", clock)
    monkeypatch.setattr(progress_module, "enabled", True)
    with Meter("lines", 1000, unit="ping", parts=2) as meter:
        with meter.part(600):
            for _ in range(3):
                clock.now += 20.0
                advance(100)  # 100 pings per 20 s
            assert meter.done == 300
            advance(500)  # a second pass: capped at the line's end
            assert meter.done == 600
        assert meter.done == 600
        with meter.part(400):
            clock.now += 40.0  # a line whose steps report nothing
        assert meter.done == 1000
    advance(10)  # no open part: nothing to move
    assert meter.done == 1000
    lines = stderr.getvalue().splitlines()
    assert lines == ["lines: 200 of 1000 pings done in 40 s, 5.0 ping/s, about 2 min 40 s left (line 1 of 2)"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_a_meter_is_a_bar_in_pings_with_the_line(monkeypatch: pytest.MonkeyPatch) -> None:
    terminal = _Terminal()
    monkeypatch.setattr(progress_module.sys, "stderr", terminal)
    monkeypatch.setattr(progress_module, "enabled", True)
    with Meter("lines", 1000, unit="ping", parts=2) as meter:
        with meter.part(600):
            advance(300)
            meter._bar.refresh()  # tqdm redraws at most every 0.1 s by itself
            shown = terminal.getvalue().split("\r")[-1]
    assert "lines:  30%" in shown and "300/1000" in shown and "ping/s" in shown and "line 1 of 2" in shown
