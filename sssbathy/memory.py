"""The peak resident memory of this process, for run summaries and benchmarks."""

from __future__ import annotations

import resource
import sys


def peak_resident_mb() -> float:
    """The most resident memory (MB) this process has held so far.

    On Linux it is ``VmHWM``, this process's own high-water mark. ``getrusage``'s ``ru_maxrss`` is
    not: it is kept across ``exec``, so a process started by a large one (a benchmark that
    simulated its survey first, the run that spawned a worker) reports its parent's size. Elsewhere
    ``ru_maxrss`` is all there is (kilobytes on Linux and BSD, bytes on macOS).
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024
