"""Start-up time of the sssbathy command: the median wall time of a few runs of each command line.

    python -m benchmarks.startup [--repeat 5]

Target (issue #21): under 1 s for ``--help`` and ``--version`` on the 2-core CPU machine.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
COMMANDS = [
    ["--version"],
    ["--help"],
    ["stages"],
    ["validate", str(EXAMPLES / "quickstart.yaml")],
    ["validate", str(EXAMPLES / "fcn.yaml")],
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    exe = shutil.which("sssbathy")
    base = [exe] if exe else [sys.executable, "-m", "sssbathy"]
    print("| command | median s | min s |")
    print("| --- | --- | --- |")
    for command in COMMANDS:
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            subprocess.run([*base, *command], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times.append(time.perf_counter() - start)
        shown = " ".join(Path(c).name if "/" in c else c for c in command)
        print(f"| sssbathy {shown} | {statistics.median(times):.2f} | {min(times):.2f} |", flush=True)


if __name__ == "__main__":
    main()
