"""Shared fixtures: the real XTF recordings and small pipeline files."""

from __future__ import annotations

import logging
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_XTF = ROOT.parent / "shared" / "data" / "xtf"
EXAMPLE_XTF = ROOT / "examples" / "data" / "scotsman-iver2.xtf"


def default_sigint() -> None:
    """``preexec_fn`` for a child the test interrupts with SIGINT: the default disposition, as at a
    terminal. A suite started in the background (``nohup make test &``) hands its children SIGINT
    ignored, and Python then leaves it ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(autouse=True)
def root_log_level() -> Iterator[None]:
    """Each test starts from the root logger's level as pytest set it: the CLI's ``-q`` sets it to
    ERROR (logging.basicConfig), which would hide the warnings a later test's caplog looks for."""
    root = logging.getLogger()
    level = root.level
    yield
    root.setLevel(level)


@pytest.fixture
def scotsman_xtf() -> Path:
    """The real Iver2 / Sea Scan HDS recording (shared copy, or the one shipped in examples/)."""
    shared = SHARED_XTF / "scotsman-iver2.xtf"
    return shared if shared.is_file() else EXAMPLE_XTF


@pytest.fixture
def r2sonic_xtf() -> Path:
    """A real XTF file with multibeam data and no sidescan channel."""
    path = SHARED_XTF / "r2sonic-multibeam-no-sidescan.xtf"
    if not path.is_file():
        pytest.skip("../shared/data/xtf/r2sonic-multibeam-no-sidescan.xtf not available")
    return path
