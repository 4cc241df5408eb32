"""peak_resident_mb: this process's own high-water mark, not its parent's."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from sssbathy.memory import peak_resident_mb


def test_the_peak_grows_with_what_this_process_touches() -> None:
    before = peak_resident_mb()
    block = np.ones(100 * 2**20 // 8 + int(before * 2**20 // 8))  # more than the peak so far, touched
    assert peak_resident_mb() >= before + 95
    del block


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="VmHWM is Linux's")
def test_a_child_of_a_large_process_reports_its_own_peak() -> None:
    """A 400 MB parent: the child's ru_maxrss carries the parent's size across exec, its VmHWM does not."""
    parent = np.ones(400 * 2**20 // 8)
    code = ("import resource; from sssbathy.memory import peak_resident_mb; "
            "print(peak_resident_mb(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    own, maxrss = map(float, subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                            check=True).stdout.split())
    assert maxrss >= 400 and own < 200
    del parent
