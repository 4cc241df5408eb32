"""The work folder's cache entries: what a resumed run takes from them, and what it reads again."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
from pyproj import CRS

from sssbathy.pipeline.resume import WorkFolder
from sssbathy.products import Soundings


def _soundings() -> Soundings:
    return Soundings(np.array([1.0]), np.array([2.0]), np.array([15.0]), np.array([0.1]), np.array([0]), "sparse.altimeter",
                     np.array([15.0]))


def test_soundings_round_trip_with_dropped_reasons_and_reach(tmp_path: Path) -> None:
    line = tmp_path / "line.npz"
    line.write_bytes(b"a line")
    work = WorkFolder(tmp_path / "work", {"grid": {}}, resume=True)
    work.folder.mkdir()
    work.copy_path(line).write_bytes(b"its working copy")
    work.save_soundings(line, _soundings(), 80, {"pitch_deg beyond +-90 deg": 2}, CRS.from_epsg(32633), (0.0, 1.0, 2.0, 3.0))
    soundings, pings, dropped, crs, reach = work.load_soundings(line)
    assert (pings, dropped, crs.to_epsg(), reach) == (80, {"pitch_deg beyond +-90 deg": 2}, 32633, (0.0, 1.0, 2.0, 3.0))
    assert soundings.count == 1 and soundings.depth_m[0] == 15.0


def test_an_entry_from_before_the_reasons_were_kept_is_read_again(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    line = tmp_path / "line.npz"
    line.write_bytes(b"a line")
    work = WorkFolder(tmp_path / "work", {"grid": {}}, resume=True)
    work.folder.mkdir()
    work.copy_path(line).write_bytes(b"its working copy")
    work.save_soundings(line, _soundings(), 80, {}, CRS.from_epsg(32633), (0.0, 1.0, 2.0, 3.0))
    entry = next(work.folder.glob("*.soundings.npz"))
    with np.load(entry) as data:
        arrays = dict(data)
    arrays["dropped"] = np.array(2)  # the count alone, as entries were written before
    np.savez(entry, **arrays)
    with caplog.at_level(logging.WARNING):
        assert work.load_soundings(line) is None
    assert "unreadable cache entry" in caplog.text
