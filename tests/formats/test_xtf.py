"""XTF parsing: real file facts, damaged files, and the pyxtf index pickle."""

from __future__ import annotations

import hashlib
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from sssbathy.errors import DataFileError
from sssbathy.formats import read_swath
from sssbathy.formats.xtf import FILE_HEADER_BYTES, read_sonar


def test_real_file_packets_and_channels(scotsman_xtf: Path) -> None:
    sonar = read_sonar(scotsman_xtf)
    assert sonar.header.NavUnits == 3
    assert len(sonar.time_s) == 461
    assert sorted(sonar.channels) == [0, 1]
    assert {c.kind for c in sonar.channels.values()} == {1, 2}  # port, starboard
    assert all(s.size == 1024 and s.dtype == np.uint16 for s in sonar.channels[0].samples)
    # SoundVelocity is stored as half the sound speed (one-way convention).
    assert np.allclose(sonar.fields["SoundVelocity"], 750.0)


def test_the_sha256_is_that_of_the_bytes_parsed(scotsman_xtf: Path) -> None:
    assert read_sonar(scotsman_xtf).sha256 == hashlib.sha256(scotsman_xtf.read_bytes()).hexdigest()
    assert read_swath(scotsman_xtf).source_sha256 == read_sonar(scotsman_xtf).sha256  # through the conversion


def test_truncated_file_names_file_and_offset(scotsman_xtf: Path, tmp_path: Path) -> None:
    data = scotsman_xtf.read_bytes()
    cut = tmp_path / "cut.xtf"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFileError, match=r"cut\.xtf: truncated XTF: packet at byte offset \d+ declares \d+ bytes"):
        read_sonar(cut)


def test_corrupt_packet_marker(scotsman_xtf: Path, tmp_path: Path) -> None:
    data = bytearray(scotsman_xtf.read_bytes())
    data[FILE_HEADER_BYTES : FILE_HEADER_BYTES + 2] = b"\x00\x00"
    bad = tmp_path / "bad.xtf"
    bad.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="bad.xtf: corrupt XTF: no packet marker"):
        read_sonar(bad)


def test_corrupt_second_packet_reports_its_offset(scotsman_xtf: Path, tmp_path: Path) -> None:
    data = bytearray(scotsman_xtf.read_bytes())
    first_size = int.from_bytes(data[FILE_HEADER_BYTES + 10 : FILE_HEADER_BYTES + 14], "little")
    second = FILE_HEADER_BYTES + first_size
    data[second : second + 2] = b"\x12\x34"
    bad = tmp_path / "bad2.xtf"
    bad.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=f"at byte offset {second}$"):
        read_sonar(bad)


@pytest.mark.parametrize("content", [b"", b"hello", bytes(2000)])
def test_not_xtf(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "x.xtf"
    path.write_bytes(content)
    with pytest.raises(DataFileError, match="x.xtf: not an XTF file"):
        read_sonar(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DataFileError, match="nope.xtf: cannot read"):
        read_sonar(tmp_path / "nope.xtf")


def test_index_pickle_beside_file_is_never_loaded(scotsman_xtf: Path, tmp_path: Path) -> None:
    copy = tmp_path / "line.xtf"
    shutil.copy(scotsman_xtf, copy)
    marker = tmp_path / "unpickled"

    class Marker:
        def __reduce__(self):
            return (marker.touch, ())

    (tmp_path / "line.pyxtf_idx").write_bytes(pickle.dumps(Marker()))
    sonar = read_sonar(copy)
    assert len(sonar.time_s) == 461
    assert not marker.exists()
