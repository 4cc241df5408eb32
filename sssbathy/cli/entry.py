"""The ``sssbathy`` executable: signals first, then the command group.

An interrupt (Ctrl-C) while the command group and its dependencies are still being imported
would otherwise end in a KeyboardInterrupt traceback, and a SIGTERM (``kill``, a batch system's
time limit) would end the process without running any ``finally``: the temporary ``.part`` files of
:mod:`sssbathy.atomic` would stay beside the outputs. Both become a clean exit here, with the
previous outputs left as they were.
"""

from __future__ import annotations

import signal
import sys
from types import FrameType

# Exit codes as a shell reports a process ended by the signal (128 + its number).
INTERRUPTED = 128 + signal.SIGINT
TERMINATED = 128 + signal.SIGTERM


def _terminate(signum: int, frame: FrameType | None) -> None:
    """Turn SIGTERM into SystemExit, so that every ``finally`` and context manager runs."""
    raise SystemExit(TERMINATED)


def install_signal_handlers() -> None:
    """SIGTERM exits through Python's unwinding (``finally`` blocks run)."""
    signal.signal(signal.SIGTERM, _terminate)


def main() -> None:
    """Run the ``sssbathy`` command group."""
    install_signal_handlers()
    try:
        from sssbathy.cli.main import cli
    except KeyboardInterrupt:
        sys.stderr.write("Aborted!\n")
        raise SystemExit(INTERRUPTED) from None
    cli()
