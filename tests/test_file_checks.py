"""file_checks: every path a user can type gets an answer, never an exception."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from sssbathy.file_checks import exists, in_system_tree, input_file_problem, is_file, is_folder, shown

TOO_LONG = "x" * 5000  # longer than any filesystem's name limit (255 bytes on ext4, tmpfs)


def test_a_regular_file_has_no_problem(tmp_path: Path) -> None:
    path = tmp_path / "line.xtf"
    path.write_bytes(b"data")
    assert input_file_problem(path) is None
    assert is_file(path) and exists(path) and not is_folder(path)


@pytest.mark.parametrize("name, expected", [
    ("missing.xtf", "file not found"),
    ("missing/below.xtf", "file not found"),
    (TOO_LONG, "cannot open it: File name too long"),
    ("nul\x00byte.xtf", "not a valid file name (it holds a NUL character)"),
])
def test_a_path_that_cannot_be_stat_ed_gets_a_reason(tmp_path: Path, name: str, expected: str) -> None:
    path = tmp_path / name
    assert input_file_problem(path) == expected
    assert not is_file(path) and not is_folder(path) and not exists(path)


def test_a_folder_and_a_pipe_are_not_data_files(tmp_path: Path) -> None:
    assert input_file_problem(tmp_path) == "is a folder, expected a file"
    fifo = tmp_path / "pipe.xtf"
    os.mkfifo(fifo)
    assert input_file_problem(fifo) == "is not a regular file (a device, pipe or socket)"


@pytest.mark.skipif(not Path("/proc/self/mem").exists(), reason="no /proc on this system")
def test_a_proc_entry_is_refused_even_though_it_is_a_regular_file(tmp_path: Path) -> None:
    # /proc/self/mem stats as a regular file of size 0 and fails when read with EIO.
    assert is_file("/proc/self/mem")
    assert input_file_problem("/proc/self/mem") == "is a kernel entry (/proc or /sys), not a data file"
    link = tmp_path / "weights.pt"
    link.symlink_to("/proc/self/mem")
    assert in_system_tree(link) and input_file_problem(link) is not None
    assert not in_system_tree(tmp_path / "proc" / "x") and not in_system_tree("/processed/x")


def test_a_long_path_is_cut_in_the_middle_for_an_error_line() -> None:
    assert shown("/data/line.xtf") == "/data/line.xtf"
    text = shown("/data/" + TOO_LONG + ".xtf", limit=160)
    assert len(text) <= 160 + 30 and "(5010 characters)" in text
    assert text.startswith("/data/xxx") and text.endswith("xxx.xtf")


@pytest.mark.skipif(not Path("/dev/shm").is_dir(), reason="no /dev/shm on this system")
def test_files_on_dev_shm_are_data_but_devices_are_not() -> None:
    # /dev/shm is a tmpfs where users and tools keep ordinary files (the fuzz run works there).
    with tempfile.NamedTemporaryFile(dir="/dev/shm", suffix=".xtf") as handle:
        assert input_file_problem(handle.name) is None
    assert input_file_problem("/dev/null") == "is not a regular file (a device, pipe or socket)"
