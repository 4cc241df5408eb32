"""Writing outputs atomically: to a temporary name beside the target, checked, renamed when complete.

A run that is killed outright (SIGKILL, a power cut) cannot remove its temporary file; the next
write of the same target does (:func:`remove_stale_parts`).
"""

from __future__ import annotations

import contextlib
import glob
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from sssbathy.errors import DataError


@contextlib.contextmanager
def atomic_path(target: Path, verify: Callable[[Path], None] | None = None) -> Iterator[Path]:
    """Yield a temporary path (same folder, same suffix) that replaces ``target`` on success.

    On any exception the temporary file is removed and ``target`` is left as it was, so a
    failed run never leaves a half-written output. Before the rename the temporary file is
    flushed to disk and, with ``verify``, read back: a library that meets a full disk does not
    always raise (GDAL logs the error and closes a truncated file), and a file that does not
    read back must not replace a good one. ``verify`` raises when the file is not what was written.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_parts(target)
    fd, name = tempfile.mkstemp(prefix=f".{target.stem}.{os.getpid()}.", suffix=f".part{target.suffix}", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    # mkstemp creates the file 0600; give the output the permissions a plain open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        _flush(tmp, target)
        if verify is not None:
            try:
                verify(tmp)
            except Exception as error:  # whatever the reading library raises: the file is not usable
                raise DataError(f"{target}: the file written does not read back ({error}); is the disk full? "
                                f"{'the previous file is kept' if target.exists() else 'nothing was written'}") from error
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def remove_stale_parts(target: Path) -> list[Path]:
    """Remove the temporary files of ``target`` that a killed run left (returns what was removed).

    A temporary name carries the writing process's id (``.<stem>.<pid>.<random>.part<suffix>``);
    one whose process no longer exists was left by a run that could not clean up (SIGKILL, a
    power cut). Those of a live process are another run's, still writing, and are kept.
    """
    removed = []
    for part in target.parent.glob(f".{glob.escape(target.stem)}.*.part{glob.escape(target.suffix)}"):
        pid_text = part.name[len(target.stem) + 2:].split(".", 1)[0]
        if pid_text.isdigit() and not process_exists(int(pid_text)):
            with contextlib.suppress(OSError):
                part.unlink()
                removed.append(part)
    return removed


def process_exists(pid: int) -> bool:
    """Whether a process with this id is running (ours or anyone's)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: it exists
        return True
    return True


def _flush(tmp: Path, target: Path) -> None:
    """fsync the written file, so that a full disk shows here and not after the rename."""
    try:
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as error:
        raise DataError(f"{target}: could not write the file ({error.strerror or error})") from error
