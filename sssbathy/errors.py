"""The exceptions sssbathy raises for problems a user can fix.

Every expected problem derives from :class:`SssbathyError`. The CLI prints such an error as one
line on stderr and exits with :attr:`SssbathyError.exit_code`; anything else is a bug and keeps
its traceback.
"""

from __future__ import annotations


class SssbathyError(Exception):
    """Root of all expected sssbathy errors; ``str(error)`` is the one-line message."""

    exit_code: int = 1


class ConfigError(SssbathyError):
    """A problem with the pipeline or command-line configuration (exit code 2).

    ``problems`` holds every problem found, each already formatted as
    ``FILE:LINE location: message``, so that all of them can be reported at once.
    """

    exit_code = 2

    def __init__(self, message: str, problems: list[str] | None = None) -> None:
        self.problems = problems if problems is not None else [message]
        super().__init__(message)


class DataError(SssbathyError):
    """A problem with survey data: unreadable, truncated or inconsistent input files (exit code 1)."""

    exit_code = 1


class DataFileError(DataError, OSError):
    """A survey or raster file that cannot be read; the message names the file (and offset)."""


class PluginError(SssbathyError):
    """A plugin that cannot be loaded or registers conflicting stage names (exit code 2)."""

    exit_code = 2
