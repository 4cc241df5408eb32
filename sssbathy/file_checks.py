"""Questions about paths a user named, answered without raising.

``Path.is_file()`` and friends raise on some paths a user can type (a name longer than the
filesystem allows raises ENAMETOOLONG, a NUL byte raises ValueError), and a path under /proc
can be a "regular file" that fails when read. These helpers turn every such path into an answer
(or a one-line reason) so that a check never becomes a traceback.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

# Kernel trees: their entries look like regular files but are not data (/proc/self/mem reads EIO).
# /dev is not one of them: its devices are caught as not regular, and /dev/shm is a tmpfs for files.
SYSTEM_TREES = (Path("/proc"), Path("/sys"))

NOT_FOUND = "file not found"
"""What :func:`input_file_problem` says of a path with nothing there (callers word that case themselves)."""


def is_file(path: Path | str) -> bool:
    """True for an existing regular file (following links); False for anything else, never an error."""
    return os.path.isfile(path)


def is_folder(path: Path | str) -> bool:
    """True for an existing folder (following links); False for anything else, never an error."""
    return os.path.isdir(path)


def exists(path: Path | str) -> bool:
    """True when something exists at ``path`` (following links); False otherwise, never an error."""
    return os.path.exists(path)


def in_system_tree(path: Path | str) -> bool:
    """True when ``path`` resolves into /proc or /sys (kernel entries, not data)."""
    try:
        resolved = Path(os.path.realpath(path))
    except (OSError, ValueError):
        return False
    return any(resolved == tree or tree in resolved.parents for tree in SYSTEM_TREES)


def input_file_problem(path: Path | str) -> str | None:
    """Why ``path`` cannot be read as a data file (None when it can): the reason, without the path.

    Not found, a folder, a device / pipe / socket, an entry of /proc or /sys, or the
    operating system's own reason (a name too long, no permission)."""
    try:
        status = os.stat(path)
    except ValueError:
        return "not a valid file name (it holds a NUL character)"
    except OSError as error:
        if error.errno in (errno.ENOENT, errno.ENOTDIR):
            return NOT_FOUND
        return f"cannot open it: {error.strerror or error}"
    if stat.S_ISDIR(status.st_mode):
        return "is a folder, expected a file"
    if not stat.S_ISREG(status.st_mode):
        return "is not a regular file (a device, pipe or socket)"
    if in_system_tree(path):
        return "is a kernel entry (/proc or /sys), not a data file"
    if not os.access(path, os.R_OK):
        return "is not readable (permission denied)"
    return None


def shown(path: Path | str, limit: int = 160) -> str:
    """``path`` as an error line shows it: whole, or cut in the middle when longer than ``limit``."""
    text = str(path)
    if len(text) <= limit:
        return text
    keep = (limit - 30) // 2
    return f"{text[:keep]}...({len(text)} characters)...{text[-keep:]}"
