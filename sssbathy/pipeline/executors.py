"""Where the survey's lines run: in this process, in worker processes, or on a Dask cluster.

Every executor has one method that matters, :meth:`Executor.map`: ``fn(shared, item)`` for each
item, results yielded **in item order** (the run merges them in that order, which is what makes
the grid bit-identical whichever executor made it). ``shared`` is sent once to each worker, not
once per task (the survey's soundings, the stages' options). At most a few tasks per worker are
in flight, so the results waiting to be merged stay bounded however long the survey.

- ``local``: here, one line after another (the network's progress within a line shows).
- ``auto`` (the default): ``processes`` with a worker per core on a machine with more than one
  core when the survey has more than two lines per core, else ``local``.
- ``processes``: worker processes on this machine (spawned, so each loads its own network),
  started once and used by every phase of the run; a worker that dies is replaced and its lines
  run again, a line that kills two workers is an error.
- ``dask``: a dask.distributed cluster: the scheduler at ``address``, or a ``LocalCluster`` of
  ``workers`` processes. Workers read the run's working copies by path, so on a real cluster the
  work folder must be on storage every worker sees; a worker that dies has its tasks rerun by
  the scheduler.
"""

from __future__ import annotations

import logging
import os
import pickle
import tempfile
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Literal, TypeVar

from sssbathy.errors import ConfigError, DataError
from sssbathy.options import StageOptions, option

log = logging.getLogger(__name__)

S = TypeVar("S")
T = TypeVar("T")
R = TypeVar("R")

EXECUTORS = ("auto", "local", "processes", "dask")
"""The executors ``sssbathy run --executor`` and the pipeline's ``execution.executor`` name."""

AUTO_LINES_PER_WORKER = 2
"""``auto`` takes worker processes when the survey has more than this many lines per core: below
that, starting the workers (each loads its own network, a few seconds) costs more than it saves."""

class Execution(StageOptions):
    """Where and how a run's lines run: the pipeline's ``execution`` block (``sssbathy run
    --executor/--workers/--scheduler/--work`` override it)."""

    executor: Literal["auto", "local", "processes", "dask"] = option(
        "auto", description="where the lines run: in this process, in worker processes on this machine, or on a "
        "dask.distributed cluster; auto: worker processes when this machine has more than one core and the survey "
        "more than two lines per core, else this process")
    workers: int | None = option(
        None, description="worker processes for 'processes' and a dask LocalCluster (none: one per core)", unit="workers",
        ge=1, le=1024)
    scheduler: str | None = option(
        None, description="address of a running dask scheduler (tcp://host:8786; with executor auto it means dask); "
        "none starts a LocalCluster")
    work_dir: Path | None = option(
        None, description="folder for the lines' working copies and finished lines, kept after the run (on a cluster: "
        "storage every worker sees); none: .sssbathy-work beside the pipeline, removed when the run succeeds")
    on_error: Literal["stop", "skip"] = option(
        "stop", description="a line whose file or data is bad: stop the run with its error, or skip it (named in the "
        "log and the summary) and map the others")
    resume: bool = option(
        False, description="take the lines a stopped run finished (same file, same settings) from the work folder")


IN_FLIGHT_PER_WORKER = 2
"""Tasks submitted ahead per worker: enough to keep it busy, few enough that finished lines
waiting for an earlier one to be merged stay few."""


class Executor:
    """Runs ``fn(shared, item)`` for items, yielding the results in item order."""

    name = "local"

    def map(self, fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> Iterator[R]:
        for item in items:
            yield fn(shared, item)

    def close(self) -> None:
        """Stop the workers (nothing for the local executor)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def default_workers() -> int:
    """Workers when none are asked for: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def resolve_auto(name: str, workers: int | None, lines: int) -> str:
    """``auto`` as ``processes`` or ``local`` for a survey of ``lines`` lines; other names as they are."""
    if name != "auto":
        return name
    cores = workers or default_workers()
    return "processes" if cores > 1 and lines > AUTO_LINES_PER_WORKER * cores else "local"


def make_executor(name: str, workers: int | None = None, address: str | None = None) -> Executor:
    """The executor called ``name`` (one of :data:`EXECUTORS` but ``auto``: see :func:`resolve_auto`)."""
    if name == "local":
        return Executor()
    if name == "processes":
        return ProcessExecutor(workers or default_workers())
    if name == "dask":
        return DaskExecutor(address, workers or default_workers())
    raise ConfigError(f"unknown executor {name!r} (one of {', '.join(EXECUTORS)})")


_worker_shared: tuple[str, Any] | None = None  # (token, value) of the map whose tasks this worker runs


ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
"""Each worker computes on one thread (the workers share the cores): torch, OpenBLAS and MKL read
these when they load, which in a spawned worker is before any initializer runs (unpickling its
arguments imports numpy), so they are set in the environment the workers start with."""


def _start_worker(log_level: int) -> None:
    """Worker-process start: log like the parent."""
    logging.basicConfig(level=log_level, format="%(levelname)s %(name)s: %(message)s")


def _run_in_worker(fn: Callable[[Any, T], R], shared_file: str, token: str, item: T) -> R:
    """``fn(shared, item)``, ``shared`` loaded from ``shared_file`` the first time this worker runs a task of its map."""
    global _worker_shared
    if _worker_shared is None or _worker_shared[0] != token:
        _worker_shared = None  # the previous map's value goes before the next one loads
        with open(shared_file, "rb") as stream:
            _worker_shared = (token, pickle.load(stream))
    return fn(_worker_shared[1], item)


class ProcessExecutor(Executor):
    """Worker processes on this machine, one pool for all the run's maps.

    A pool's workers start once (a spawned worker imports numpy, torch and the stages: seconds),
    and the survey phase, the line phase and the survey check's second pass all run on them. Each
    map's ``shared`` is pickled once into a file in a scratch folder (under ``TMPDIR``) and loaded
    by each worker on its first task of that map.
    """

    name = "processes"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        self._shared: Any = None
        self._shared_file: Path | None = None
        self._token = 0
        self._scratch: tempfile.TemporaryDirectory[str] | None = None

    def _running_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            pool = ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"), initializer=_start_worker,
                                       initargs=(logging.getLogger("sssbathy").getEffectiveLevel(),))
            # The workers inherit the environment when they start (on the first task): one thread
            # each, unless the user set the variables, and this process's own settings back after.
            saved = {name: os.environ.get(name) for name in ONE_THREAD}
            os.environ.update({name: value for name, value in ONE_THREAD.items() if saved[name] is None})
            try:
                # Workers start on demand: as many tasks at once as workers start them all now.
                for started in [pool.submit(int) for _ in range(self.workers)]:
                    started.result()
            finally:
                for name, value in saved.items():
                    if value is None:
                        os.environ.pop(name, None)
            self._pool = pool
        return self._pool

    def _share(self, shared: Any) -> tuple[str, str]:
        """The file and token the workers load ``shared`` by (written once per map's ``shared``)."""
        if shared is not self._shared or self._shared_file is None:
            if self._scratch is None:
                self._scratch = tempfile.TemporaryDirectory(prefix="sssbathy-shared-")
            if self._shared_file is not None:
                self._shared_file.unlink(missing_ok=True)
            self._token += 1
            path = Path(self._scratch.name) / f"shared-{self._token}.pickle"
            try:
                with open(path, "wb") as stream:
                    pickle.dump(shared, stream, protocol=pickle.HIGHEST_PROTOCOL)
            except OSError as error:  # a full scratch disk
                path.unlink(missing_ok=True)
                raise DataError(f"{path}: could not write what the workers share ({error.strerror or error}); "
                                "set TMPDIR to a folder on a disk with room") from None
            self._shared, self._shared_file = shared, path
        return str(self._shared_file), f"{os.getpid()}-{self._token}"

    def map(self, fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> Iterator[R]:
        shared_file, token = self._share(shared)
        todo: deque[int] = deque(range(len(items)))  # positions not yet submitted, in order
        pending: deque[tuple[int, Future]] = deque()
        deaths: dict[int, int] = {}  # item position -> worker deaths while it was in flight
        while todo or pending:
            try:
                while todo and len(pending) < IN_FLIGHT_PER_WORKER * self.workers:
                    future = self._running_pool().submit(_run_in_worker, fn, shared_file, token, items[todo[0]])
                    pending.append((todo[0], future))
                    todo.popleft()
                result = pending[0][1].result()
            except BrokenProcessPool:
                # A worker died (killed, out of memory): every task in flight failed with it, and
                # the pool says so on the next result or submission. New workers run those tasks
                # again; a task that was in flight at two deaths is taken to be the cause.
                again = [position for position, _ in pending]
                for position in again:
                    deaths[position] = deaths.get(position, 0) + 1
                if again and deaths[again[0]] >= 2:
                    what = getattr(items[again[0]], "path", f"task {again[0] + 1}")  # a SurveyLine names its file
                    raise DataError(f"{what}: worker processes died twice while running it (out of memory, or killed)") from None
                log.warning("a worker process died; starting new ones and running %d line(s) again", len(again))
                self._stop_pool()
                pending.clear()
                todo.extendleft(reversed(again))
                continue
            pending.popleft()
            yield result

    def _stop_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        self._stop_pool()
        self._shared = self._shared_file = None
        if self._scratch is not None:
            self._scratch.cleanup()
            self._scratch = None


TRIM_THRESHOLD = "MALLOC_TRIM_THRESHOLD_"
"""glibc's setting that dask's nanny puts in each worker's environment (to give memory back to the
system sooner). Any value of it also turns off glibc's adaptive mmap threshold, so every large
array the network allocates is mapped and unmapped again: its forward pass ran 1.9 times slower
(measured: docs/pipeline.md, "Where the lines run"). Workers sssbathy starts go without it."""

UNSET_TRIM_THRESHOLD = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_: null"
"""The dask configuration (a YAML file in ``~/.config/dask/`` or ``$DASK_CONFIG`` where ``dask
worker`` starts) that leaves the trim threshold out of the workers' environment. A ``DASK_...``
environment variable cannot say it: dask lowercases the keys it reads from the environment."""


def worker_trim_threshold() -> str | None:
    """:data:`TRIM_THRESHOLD` in this process's environment (run on each dask worker)."""
    return os.environ.get(TRIM_THRESHOLD)


class DaskExecutor(Executor):
    """A dask.distributed cluster: an existing scheduler, or a LocalCluster started for the run."""

    name = "dask"

    def __init__(self, address: str | None, workers: int) -> None:
        from dask.distributed import Client, LocalCluster  # noqa: PLC0415 (only for this executor)

        # dask configures its own loggers at info level: here they give warnings and errors (only
        # errors with -q), and their info lines with -vv.
        level = logging.getLogger("sssbathy").getEffectiveLevel()
        logging.getLogger("distributed").setLevel(logging.INFO if level <= logging.DEBUG else max(level, logging.WARNING))
        self.workers = workers
        self._cluster = None
        if address:
            try:
                self._client = Client(address, timeout="20s")
            except (OSError, TimeoutError) as error:
                raise DataError(f"dask scheduler {address}: cannot connect ({error})") from None
            slowed = sum(value is not None for value in self._client.run(worker_trim_threshold).values())
            if slowed:
                log.warning("%d dask worker(s) run with %s set (dask's default for the workers it starts), which makes the "
                            "network about twice as slow; start them with the dask configuration %s (docs/pipeline.md)", slowed,
                            TRIM_THRESHOLD, UNSET_TRIM_THRESHOLD)
        else:
            import dask  # noqa: PLC0415

            with dask.config.set({f"distributed.nanny.pre-spawn-environ.{TRIM_THRESHOLD}": None}):
                self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                             dashboard_address=None)
            self._client = Client(self._cluster)
        self._shared: Any = None
        self._shared_future: Any = None

    def map(self, fn: Callable[[S, T], R], shared: S, items: Sequence[T]) -> Iterator[R]:
        if shared is not self._shared:
            self._shared, self._shared_future = shared, self._client.scatter(shared, broadcast=True, hash=False)
        workers = max(1, len(self._client.scheduler_info().get("workers", {})) or self.workers)
        pending: deque[Any] = deque()
        next_item = 0
        while next_item < len(items) or pending:
            while next_item < len(items) and len(pending) < IN_FLIGHT_PER_WORKER * workers:
                # retries: a task whose worker died is rerun by the scheduler anyway; these cover
                # a worker lost while sending its result.
                pending.append(self._client.submit(fn, self._shared_future, items[next_item], pure=False, retries=2))
                next_item += 1
            future = pending.popleft()
            yield future.result()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()
