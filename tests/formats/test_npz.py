"""The npz swath format: lossless round trip and clear errors."""

from __future__ import annotations

import hashlib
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


def test_the_swath_carries_the_sha256_of_the_file_read(tmp_path: Path) -> None:
    path = tmp_path / "line.npz"
    save_swath(flat_swath(), path)
    assert load_swath(path).source_sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert load_swath(path, checksum=False).source_sha256 == ""  # a working copy sssbathy wrote itself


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


def _rewrite(path: Path, **changes) -> None:
    with np.load(path, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    arrays.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del arrays[key]
    np.savez(path, **arrays)


@pytest.mark.parametrize("field", ["x", "y", "time_s", "heading_deg", "pitch_deg", "slant_range_m"])
def test_pings_with_non_finite_values_are_dropped_and_counted(tmp_path: Path, field: str,
                                                              caplog: pytest.LogCaptureFixture) -> None:
    path = tmp_path / "line.npz"
    save_swath(flat_swath(pings=40), path)
    values = getattr(flat_swath(pings=40), field).copy()
    values[[3, 7]] = np.nan
    values[9] = np.inf
    _rewrite(path, **{field: values})
    with caplog.at_level("WARNING"):
        swath = load_swath(path)
    assert swath.n_pings == 37
    assert f"dropped 3 of 40 pings: 3 with {field} not finite" in caplog.text


def test_hostile_npz_fields_are_one_line_errors(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    path = tmp_path / "line.npz"
    save_swath(flat_swath(pings=20), path)
    _rewrite(path, x=np.full(20, np.nan))
    with pytest.raises(DataFileError, match="line.npz: no usable ping .*20 with x not finite"):
        load_swath(path)
    save_swath(flat_swath(pings=20), path)
    _rewrite(path, format_version=None)
    with pytest.raises(DataFileError, match="line.npz: swath file without a readable format_version"):
        load_swath(path)
    save_swath(flat_swath(pings=20), path)
    _rewrite(path, crs=np.array("not a crs at all"))
    with pytest.raises(DataFileError, match="line.npz: swath file with an unreadable crs"):
        load_swath(path)
    save_swath(flat_swath(pings=20), path)
    shuffled = flat_swath(pings=20).time_s[::-1].copy()
    _rewrite(path, time_s=shuffled)
    with caplog.at_level("WARNING"):
        swath = load_swath(path)
    assert np.all(np.diff(swath.time_s) >= 0) and "pings out of time order; sorted by time" in caplog.text


def test_arrays_declaring_more_memory_than_max_line_gb_are_refused_before_loading(tmp_path: Path) -> None:
    """A tiny npz whose one array declares 10^6 x 10^5 float64 (800 GB, a zip bomb's worth) is
    refused from its header, by the readers' default bound, without allocating anything."""
    import io
    import zipfile

    import numpy as np

    from sssbathy.errors import DataFileError
    from sssbathy.formats.npz import declared_bytes, load_swath
    from sssbathy.swath import DEFAULT_MAX_LINE_GB

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (10**6, 10**5)})
    path = tmp_path / "bomb.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("port.npy", header.getvalue() + b"\0" * 64)
    assert declared_bytes(path) == 8 * 10**11
    with pytest.raises(DataFileError, match=r"bomb.npz: the arrays would take 800 GB of memory, more than the "
                                            r"reader's max_line_gb \(4 GB\)"):
        load_swath(path, DEFAULT_MAX_LINE_GB)
