"""Writing outputs atomically: to a temporary name beside the target, checked, renamed when complete.

One file at a time (:func:`atomic_path`), or a run's outputs together (:func:`output_set`): inside
an output set every file is written and checked under its temporary name, and only when all of
them are does the set replace the previous files, so a run that fails or is killed before then
leaves the previous set whole. The renames themselves take milliseconds; a kill during them is
finished by the next run: a journal in each output folder lists the set's renames while they are
made, and :func:`finish_interrupted_sets` (which a run calls on its output folders before it
starts) completes those of a process that is gone. A run that is killed outright (SIGKILL, a power cut) cannot
remove its temporary files; the next write of the same target does (:func:`remove_stale_parts`).
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import glob
import json
import logging
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from sssbathy.errors import DataError

log = logging.getLogger(__name__)

JOURNAL_GLOB = ".sssbathy-outputs.*.journal"
STAGED_JOURNAL_GLOB = ".sssbathy-outputs.*.journal-new"
"""A journal still being written: its set was never committed, so the previous outputs stand."""


class OutputSet:
    """The files of one run that replace the previous ones together (module docs): temporary files
    already written and checked, each with the output it becomes."""

    def __init__(self) -> None:
        self.renames: list[tuple[Path, Path]] = []

    def add(self, tmp: Path, target: Path) -> None:
        self.renames.append((tmp, target))

    def commit(self) -> None:
        """Rename every file into place, under a journal per folder until all are.

        A journal that cannot be written (a full disk) leaves the previous set and removes the new
        files; a rename that fails once some are made leaves the journal for the next run to finish.
        """
        journals = []
        by_folder: dict[Path, list[tuple[str, str]]] = {}
        for tmp, target in self.renames:
            by_folder.setdefault(target.parent, []).append((tmp.name, target.name))
        try:
            for folder, names in by_folder.items():
                journal = folder / f".sssbathy-outputs.{os.getpid()}.journal"
                staged = folder / f".sssbathy-outputs.{os.getpid()}.journal-new"
                try:
                    staged.write_text(json.dumps(names))
                    _fsync(staged)
                    os.replace(staged, journal)
                finally:
                    staged.unlink(missing_ok=True)
                journals.append(journal)
        except OSError as error:
            for journal in journals:
                journal.unlink(missing_ok=True)
            self.discard()
            raise DataError(f"{folder}: could not write the outputs' journal ({error.strerror or error}); "
                            "the previous outputs are kept") from error
        for tmp, target in self.renames:
            try:
                os.replace(tmp, target)
            except OSError as error:
                raise DataError(f"{target}: could not put the outputs in place ({error.strerror or error}); "
                                "the next run into this folder finishes it") from error
        for journal in journals:
            journal.unlink(missing_ok=True)
        self.renames = []

    def discard(self) -> None:
        """Remove the temporary files: the previous outputs stay as they were."""
        for tmp, _ in self.renames:
            tmp.unlink(missing_ok=True)
        self.renames = []


_current_set: contextvars.ContextVar[OutputSet | None] = contextvars.ContextVar("sssbathy_output_set", default=None)


@contextlib.contextmanager
def output_set() -> Iterator[OutputSet]:
    """Within this block, :func:`atomic_path` keeps each finished file under its temporary name; at
    the end of the block all of them replace their targets together, or on an exception none does."""
    outputs = OutputSet()
    token = _current_set.set(outputs)
    try:
        yield outputs
    except BaseException:
        outputs.discard()
        raise
    finally:
        _current_set.reset(token)
    outputs.commit()


def finish_interrupted_sets(folder: Path) -> list[Path]:
    """Complete the renames of an output set whose process was killed while making them (returns the
    outputs put in place). Journals of live processes are theirs, still renaming, and left alone."""
    finished = []
    for staged in folder.glob(STAGED_JOURNAL_GLOB):  # killed while writing its journal: nothing to finish
        pid_text = staged.name.split(".")[2]
        if not (pid_text.isdigit() and process_exists(int(pid_text))):
            staged.unlink(missing_ok=True)
    for journal in sorted(folder.glob(JOURNAL_GLOB)):
        pid_text = journal.name.split(".")[2]
        if pid_text.isdigit() and process_exists(int(pid_text)):
            continue
        try:
            names = json.loads(journal.read_text())
        except (OSError, ValueError):
            names = []
        for tmp_name, target_name in names:
            tmp = folder / tmp_name
            if tmp.exists():
                os.replace(tmp, folder / target_name)
                finished.append(folder / target_name)
        journal.unlink(missing_ok=True)
    if finished:
        log.warning("%s: finished putting in place %d outputs of a run killed while doing so", folder, len(finished))
    return finished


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
    in_set = False  # handed to the output set, which renames or removes it
    try:
        # What C libraries print while writing and reading back is held until the file is known good.
        with _native_messages_held(target):
            try:
                yield tmp
            except Exception as error:  # noqa: BLE001 - re-raised unless it is a full disk
                failure = _disk_failure(error, target)
                if failure is None:
                    raise
                raise failure from error
            _flush(tmp, target)
            if verify is not None:
                try:
                    verify(tmp)
                except Exception as error:  # whatever the reading library raises: the file is not usable
                    full = _disk_failure(error, target)
                    if full is not None:
                        raise full from error
                    raise DataError(f"{target}: the file written does not read back ({error}); is the disk full? "
                                    f"{'the previous file is kept' if target.exists() else 'nothing was written'}") from error
        outputs = _current_set.get()
        if outputs is not None:
            outputs.add(tmp, target)
            in_set = True
        else:
            os.replace(tmp, target)
    finally:
        if not in_set:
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


@contextlib.contextmanager
def pid_lock(lock: Path, busy: Callable[[str], str]) -> Iterator[None]:
    """Hold ``lock`` (a file holding this process's id) for the block; DataError with ``busy(pid)``
    when a live process holds it. A lock left by a process that no longer exists (killed) is taken over."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = lock.read_text().strip()
            except OSError:
                holder = ""
            if holder.isdigit() and int(holder) != os.getpid() and process_exists(int(holder)):
                raise DataError(busy(holder)) from None
            lock.unlink(missing_ok=True)  # its run was killed
            continue
        with os.fdopen(descriptor, "w") as handle:
            handle.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


@contextlib.contextmanager
def outputs_held(targets: list[Path]) -> Iterator[None]:
    """Hold every output in ``targets`` for this run (a ``.<name>.sssbathy-lock`` beside each): another
    run writing any of them, from any pipeline, is refused naming the output and its process."""
    with contextlib.ExitStack() as stack:
        for target in sorted(set(targets)):
            stack.enter_context(pid_lock(
                target.parent / f".{target.name}.sssbathy-lock",
                lambda holder, target=target: f"{target}: another sssbathy run (process {holder}) is writing this output; "
                                              "wait for it to finish, or write this run's outputs elsewhere"))
        yield


def process_exists(pid: int) -> bool:
    """Whether a process with this id is running (ours or anyone's)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: it exists
        return True
    return True


@contextlib.contextmanager
def _native_messages_held(target: Path) -> Iterator[None]:
    """Hold what C libraries print to file descriptor 2 while a file is written: passed on to stderr
    when the write succeeds, logged at debug level when it fails (libtiff prints each failed write
    of a full disk, ``_tiffWriteProc: No space left on device.``, before the one error line).
    Only on the main thread: descriptor 2 is the process's, and writers on other threads (a Dask
    worker's) would restore each other's."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield
        return
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        failed = True
        try:
            yield
            failed = False
        finally:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            held.seek(0)
            text = held.read()
            if text and not failed:
                os.write(2, text)
            elif text:
                log.debug("%s: %s", target, text.decode(errors="replace").strip())


_DISK_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS)
# Less than this left on the output's file system after a failed write: the disk is full, whatever
# the writing library called its error (GDAL: "TIFFAppendToStrip: Seek error").
FULL_BYTES = 1 << 20


def _disk_failure(error: Exception, target: Path) -> DataError | None:
    """The one-line error for a write that failed because the disk is full (or read-only, or failing), else None."""
    reason = None
    if isinstance(error, OSError) and error.errno in _DISK_ERRNOS:
        reason = os.strerror(error.errno)
    elif "No space left on device" in str(error):
        reason = "No space left on device"
    else:
        try:
            stats = os.statvfs(target.parent)
            if stats.f_bavail * stats.f_frsize < FULL_BYTES:
                reason = "No space left on device"
        except OSError:
            pass
    if reason is None:
        return None
    kept = "the previous file is kept" if target.exists() else "nothing was written"
    return DataError(f"{target}: could not write the file ({reason}); {kept}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _flush(tmp: Path, target: Path) -> None:
    """fsync the written file, so that a full disk shows here and not after the rename."""
    try:
        _fsync(tmp)
    except OSError as error:
        raise DataError(f"{target}: could not write the file ({error.strerror or error})") from error
