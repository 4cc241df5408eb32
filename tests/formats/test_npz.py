"""The npz swath format: lossless round trip and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.errors import DataFileError
from sssbathy.formats.npz import load_swath, save_swath
from sssbathy.swath import PER_PING_FIELDS
from tests.helpers import flat_swath


def test_round_trip_is_lossless(tmp_path: Path) -> None:
    swath = flat_swath(heading_deg=37.0)
    swath.altitude_m[3] = np.nan
    swath.extra["dvl_range_m"] = np.arange(swath.n_pings * 4, dtype=np.float32).reshape(-1, 4)
    path = tmp_path / "line.npz"
    save_swath(swath, path)
    back = load_swath(path)
    assert back.port.dtype == swath.port.dtype
    np.testing.assert_array_equal(back.port, swath.port)
    np.testing.assert_array_equal(back.starboard, swath.starboard)
    for name in PER_PING_FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(swath, name), err_msg=name)
    assert back.crs == swath.crs
    assert back.frequency_hz == swath.frequency_hz
    np.testing.assert_array_equal(back.extra["dvl_range_m"], swath.extra["dvl_range_m"])
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_not_a_swath_file(tmp_path: Path) -> None:
    path = tmp_path / "other.npz"
    np.savez(path, a=np.zeros(3))
    with pytest.raises(DataFileError, match="other.npz: not an sssbathy swath file"):
        load_swath(path)


def test_garbage_file(tmp_path: Path) -> None:
    path = tmp_path / "junk.npz"
    path.write_bytes(b"PK\x03\x04garbage")
    with pytest.raises(DataFileError, match="junk.npz: not a readable npz file"):
        load_swath(path)
