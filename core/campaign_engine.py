"""The campaign engine: run a function over tasks, on Dask distributed or in this process, resumably.

:func:`run_tasks` runs any task function over tasks (:class:`visiwalk.campaign_spec.Task`)
on a Dask cluster (a ``LocalCluster`` sized to the machine, or an existing
scheduler) or, with one worker, one by one in this process (no cluster to
start); it writes each finished task's row atomically as soon as it completes
(``DIR/rows/<task key>.json``) and skips the tasks whose row is already there,
so an interrupted campaign keeps what finished and a re-run resumes.
:func:`open_cluster` gives the runner (:class:`Cluster` or :class:`InProcess`)
so that one command can start one cluster and use it for several batches.

Worker processes keep what every task of theirs shares: the maps
(:func:`worker_map`), the heading fields (``visiwalk.planner.field_cache``) and
the compiled QP code (``visiwalk.pg.codegen``) are loaded once per process.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from visiwalk.errors import InputError

logger = logging.getLogger(__name__)

#: Row column with the task's own wall time in its worker, s.
TASK_WALL = "timing_wall_s"
#: Row entry holding the run's walk JSON (a document, or its bytes from ``visiwalk.output.json_bytes``).
WALK_ENTRY = "_walk"


def default_workers() -> int:
    """Worker processes of the default ``LocalCluster``: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


_MAPS: dict[str, Any] = {}


def worker_map(path: str):
    """The map of a file, loaded and built once per (worker) process."""
    world = _MAPS.get(path)
    if world is None:
        from visiwalk.maps.io import load_map

        world = _MAPS[path] = load_map(path).build_geometry()
    return world


def worker_address() -> str | None:
    """Address of the Dask worker running the current task (None outside a worker)."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return None


def row_path(directory: Path, key: str) -> Path:
    """Where a finished task's row is kept."""
    return directory / "rows" / f"{key}.json"


def finished_rows(directory: str | os.PathLike, tasks: Iterable) -> dict[str, dict]:
    """Rows already written for ``tasks`` (unreadable row files count as not finished)."""
    directory = Path(directory)
    rows = {}
    for task in tasks:
        path = row_path(directory, task.key)
        try:
            row = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(row, dict) and row.get("task") == task.key:
            rows[task.key] = row
    return rows


def _write_atomic(path: Path, document: Any) -> None:
    """One JSON file, atomically; ``document`` may already be its bytes."""
    from visiwalk.output import json_bytes, write_file

    path.parent.mkdir(parents=True, exist_ok=True)
    write_file(path, document if isinstance(document, bytes) else json_bytes(document))


@dataclass
class RunReport:
    """What :func:`run_tasks` did.

    Attributes:
        rows: One row per task, in task order.
        computed: Tasks run now.
        skipped: Tasks whose row was already written.
        workers: Worker processes used (0 when nothing was run, 1 in this process).
        wall_s: Wall time, s.
    """

    rows: list[dict]
    computed: int
    skipped: int
    workers: int
    wall_s: float


def run_tasks(tasks: Sequence, directory: str | os.PathLike, *,
              function: Callable[[Any], dict] | None = None, scheduler: str | None = None,
              workers: int | None = None, walks: bool = False,
              on_result: Callable[[dict, int, int], None] | None = None,
              cluster: Cluster | InProcess | None = None,
              documents: dict[str, Any] | None = None) -> RunReport:
    """Run ``function`` over the tasks not finished yet, on Dask distributed or in this process.

    Each finished task's row is written to ``DIR/rows/<key>.json`` (temporary
    file + rename) as soon as it is reported, so a killed run keeps every
    finished task and a re-run computes only the others.

    Args:
        tasks: The tasks (keys unique).
        directory: Output folder (created).
        function: Task -> row dict (importable by the workers: a module-level
            function); default :func:`visiwalk.campaign.walk_task`. A
            :data:`WALK_ENTRY` entry, if any, is the run's walk JSON (a document
            or its bytes); it never enters the row file.
        scheduler: Address of an existing Dask scheduler (``tcp://host:8786``);
            None starts a ``LocalCluster``, or none at all with one worker.
        workers: Worker processes of the ``LocalCluster`` (default
            :func:`default_workers`, never more than the tasks to run); 1 runs
            the tasks one by one in this process.
        walks: Write each run's walk JSON to ``DIR/walks/<key>.json``.
        on_result: Called ``(row, done, total)`` after each row is written
            (also for skipped tasks, first).
        cluster: A runner from :func:`open_cluster` to use (left open) instead
            of opening one from ``scheduler`` and ``workers``.
        documents: If given, receives each computed run's walk JSON by task key.

    Returns:
        The :class:`RunReport`; rows in task order.

    Raises:
        Exception: The first exception a task raised (after every other task
            finished and was written).
    """
    if function is None:
        from visiwalk.campaign import walk_task as function
    started = time.perf_counter()
    directory = Path(directory)
    (directory / "rows").mkdir(parents=True, exist_ok=True)
    done = finished_rows(directory, tasks)
    total = len(tasks)
    count = 0
    for task in tasks:
        if task.key in done and on_result is not None:
            count += 1
            on_result(done[task.key], count, total)
    todo = [task for task in tasks if task.key not in done]
    used = 0
    failures: list[BaseException] = []
    if todo:
        opened = open_cluster(scheduler, workers, len(todo)) if cluster is None else nullcontext(cluster)
        with opened as runner:
            used = runner.worker_count
            keys = [f"visiwalk-{task.key}" for task in todo]
            for index, row, error in runner.as_completed(function, todo, keys):
                if error is not None:  # a bug in one task: keep the others
                    logger.error("campaign task %s failed: %s", todo[index].key, error)
                    failures.append(error)
                    continue
                document = row.pop(WALK_ENTRY, None)
                if walks and document is not None:
                    _write_atomic(directory / "walks" / f"{row['task']}.json", document)
                if documents is not None and document is not None:
                    documents[row["task"]] = document
                _write_atomic(row_path(directory, row["task"]), row)
                done[row["task"]] = row
                count += 1
                if on_result is not None:
                    on_result(row, count, total)
    if failures:
        raise failures[0]
    rows = [done[task.key] for task in tasks]
    wall = time.perf_counter() - started
    busy = sum(done[task.key].get(TASK_WALL, 0.0) or 0.0 for task in todo)
    logger.info("campaign engine: %d tasks run on %d workers, %d already finished, %.2f s "
                "(tasks busy %.2f s: %.0f %% of the workers' time)", len(todo), used, total - len(todo),
                wall, busy, 100.0 * busy / max(wall * max(used, 1), 1e-9))
    return RunReport(rows, len(todo), total - len(todo), used, wall)


def open_cluster(scheduler: str | None = None, workers: int | None = None,
                 jobs: int | None = None, background_close: bool = False) -> Cluster | InProcess:
    """The runner for a batch of jobs: a :class:`Cluster`, or :class:`InProcess` for one local worker.

    Args:
        scheduler: Address of a running scheduler; None: a local runner.
        workers: Local worker processes (default :func:`default_workers`, at most ``jobs``).
        jobs: Number of jobs to come (bounds the worker count).
        background_close: See :class:`Cluster`.

    Returns:
        A context manager; enter it before use.
    """
    if scheduler:
        return Cluster(scheduler, background_close=background_close)
    count = default_workers() if workers is None else workers
    if jobs is not None:
        count = min(count, jobs)
    return InProcess() if count <= 1 else Cluster(None, count, background_close=background_close)


@contextmanager
def _sigint_blocked():
    """Block SIGINT in this thread for the block; threads and processes started in it keep it blocked.

    Ctrl-C on a terminal signals the whole process group; the command (the
    main thread) handles it and stops the cluster, so the worker processes
    must not die on it each with its own traceback. A signal mask is
    inherited by new threads (the cluster's event loop, which spawns the
    workers) and by new processes; a SIGINT arriving meanwhile stays pending
    and reaches this thread when the block ends.
    """
    if not hasattr(signal, "pthread_sigmask"):  # not POSIX
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def import_in_background(*modules: str) -> threading.Thread:
    """Import ``modules`` in a daemon thread; returns it (started).

    For a command that waits for its workers: what it needs afterwards (e.g.
    SciPy's statistics for the summary, 0.3 s) is imported meanwhile, off the
    critical path. An import the main thread starts meanwhile waits for this
    one (Python's import lock); a failed import is left for the main thread
    to raise.
    """
    import importlib

    def run() -> None:
        for name in modules:
            try:
                importlib.import_module(name)
            except Exception:  # noqa: BLE001 - the main thread's own import reports it
                logger.debug("background import of %s failed", name)

    thread = threading.Thread(target=run, name="visiwalk-imports", daemon=True)
    thread.start()
    return thread


#: Clusters closing in the background (:class:`Cluster` ``background_close``).
_CLOSING: list[threading.Thread] = []


def finish_closing() -> None:
    """Wait until every cluster closing in the background is closed."""
    while _CLOSING:
        _CLOSING.pop().join()


#: Modules the fork server imports before it forks any worker.
FORKSERVER_PRELOAD = ("distributed", "visiwalk.campaign", "visiwalk.pipeline", "visiwalk.experiments")


def _start_forkserver(preload: Sequence[str] = ()) -> None:
    """Start multiprocessing's fork server with visiwalk imported (no-op when it already runs).

    Spawned workers each start a fresh interpreter and import Dask and
    visiwalk (about 2 s of CPU each) and each exit through a full interpreter
    shutdown (about 1 s); workers forked from one server that imported them
    once start with everything loaded and exit at once. The server is a
    single-threaded process started for this (BLAS thread pools are off by
    then: ``OPENBLAS_NUM_THREADS=1``); it inherits the caller's signal mask.
    """
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload([*FORKSERVER_PRELOAD, *preload])
    forkserver.ensure_running()


def prepare_local_workers(preload: Sequence[str] = ()) -> str:
    """Get ready to start local worker processes; their start method (``forkserver`` or ``spawn``).

    ``preload``: more modules for the fork server to import (the command's
    tasks need them, e.g. matplotlib to draw figures in the workers); only
    the first call that starts the server counts.

    Sets one BLAS thread per process, starts the resource tracker and, where
    available, the fork server that imports visiwalk once for every worker
    (:func:`_start_forkserver`). Idempotent: a command calls it as early as it
    knows it will start a local cluster, so that the server's imports overlap
    the command's own work (reading the campaign file, importing Dask), and
    :class:`Cluster` calls it again on entry.
    """
    # One thread per worker process, and no BLAS thread pools inside them.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    _quiet_resource_tracker()
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    if method == "forkserver":
        with _sigint_blocked():
            _start_forkserver(preload)
    return method


def _quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker without its leaked-semaphore warning.

    Worker processes killed mid-task (the nanny kills a busy worker that does
    not stop within seconds, e.g. after Ctrl-C) cannot release their
    semaphores; the tracker releases them when the command ends, and would
    print a warning about it after the command's last line. It reads its
    warning filters from the interpreter options at its start.
    """
    import sys
    from multiprocessing import resource_tracker

    option = "ignore::UserWarning:multiprocessing.resource_tracker"
    sys.warnoptions.append(option)
    try:
        resource_tracker.ensure_running()
    finally:
        sys.warnoptions.remove(option)


def _capture(function: Callable, item) -> tuple[Any, BaseException | None]:
    try:
        return function(item), None
    except Exception as raised:  # a bug in one job: reported, the others go on
        return None, raised


class InProcess:
    """The runner of one local worker: every job one by one in this process (nothing to start).

    Same interface as :class:`Cluster`; the per-process caches (maps, fields,
    compiled QP code) are this process's.
    """

    address = None

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc) -> None:
        return None

    @property
    def worker_count(self) -> int:
        """Always 1."""
        return 1

    def as_completed(self, function: Callable, items: Sequence, keys: Sequence[str] | None = None):
        """``(index, result, error)`` of ``function(item)`` for every item, in order."""
        for index, item in enumerate(items):
            result, error = _capture(function, item)
            yield index, result, error

    def call(self, worker: str | None, function: Callable, *args):
        """``function(*args)`` here (``worker`` is ignored: this process is the only worker)."""
        return function(*args)

    def broadcast(self, function: Callable, *args) -> None:
        """``function(*args)`` on every worker: here."""
        function(*args)


class Cluster:
    """A Dask client on an existing scheduler, or on a ``LocalCluster`` closed at exit.

    Args:
        scheduler: Address of a running scheduler (``tcp://host:8786``); None
            starts a ``LocalCluster`` of worker processes, one thread each.
        workers: Worker processes of the ``LocalCluster`` (default
            :func:`default_workers`, at most ``jobs``).
        jobs: Number of jobs to come (bounds the default worker count).
        background_close: After a block that ended without an exception, close
            in a background thread, so the caller's next work (writing outputs,
            drawing figures) overlaps the workers' shutdown; :func:`finish_closing`
            waits for it.

    Raises:
        InputError: The scheduler cannot be reached.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 jobs: int | None = None, background_close: bool = False) -> None:
        self.scheduler, self.workers, self.jobs = scheduler, workers, jobs
        self.background_close = background_close
        self.cluster = None
        self.client = None

    def __enter__(self) -> Cluster:
        started = time.perf_counter()
        if self.scheduler:
            from dask.distributed import Client

            try:
                self.client = Client(self.scheduler, timeout=30)
            except (OSError, TimeoutError) as error:
                raise InputError(f"scheduler {self.scheduler}: cannot connect ({error})") from None
            logger.info("cluster: connected to %s in %.2f s", self.scheduler, time.perf_counter() - started)
            return self
        count = self.workers if self.workers is not None else default_workers()
        if self.jobs is not None:
            count = min(count, self.jobs)
        method = prepare_local_workers()
        with _sigint_blocked():
            import dask
            from dask.distributed import Client, LocalCluster

            # No statistical profiler in the workers: it samples the running task every 10 ms
            # (about 4 % of a worker's CPU time on walks); the nannies pass this to their workers.
            with dask.config.set({"distributed.worker.profile.enabled": False,
                                  "distributed.worker.multiprocessing-method": method}):
                self.cluster = LocalCluster(n_workers=max(1, count), threads_per_worker=1, processes=True,
                                            silence_logs=logging.CRITICAL,
                                            # no dashboard; its HTTP server on a free port, not 8787
                                            scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})
        self.client = Client(self.cluster)
        logger.info("cluster: %d local workers started in %.2f s", max(1, count),
                    time.perf_counter() - started)
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None and self.background_close:
            closing = threading.Thread(target=self._close, name="visiwalk-cluster-close")
            _CLOSING.append(closing)
            closing.start()
        else:
            self._close()

    def _close(self) -> None:
        started = time.perf_counter()
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        logger.info("cluster: closed in %.2f s", time.perf_counter() - started)

    @property
    def worker_count(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info()["workers"])

    @property
    def worker_addresses(self) -> list[str]:
        """Addresses of the workers connected now, sorted."""
        return sorted(self.client.scheduler_info()["workers"])

    def as_completed(self, function: Callable, items: Sequence, keys: Sequence[str] | None = None):
        """Submit ``function(item)`` for every item; yield ``(index, result, error)`` as each finishes.

        ``error`` is the exception the job raised (then ``result`` is None).
        ``function`` must be importable by the workers (a module-level function).
        """
        from dask.distributed import as_completed

        futures = {}
        for index, item in enumerate(items):
            key = keys[index] if keys is not None else None
            futures[self.client.submit(function, item, key=key, pure=False)] = index
        for future in as_completed(list(futures)):
            index = futures.pop(future)
            try:
                result, error = future.result(), None
            except Exception as raised:
                result, error = None, raised
            finally:
                future.release()
            yield index, result, error

    def call(self, worker: str | None, function: Callable, *args):
        """``function(*args)`` on the worker at address ``worker`` (any worker if None); its result."""
        future = self.client.submit(function, *args, workers=None if worker is None else [worker],
                                    allow_other_workers=worker is None, pure=False)
        try:
            return future.result()
        finally:
            future.release()

    def submit(self, function: Callable, *args, worker: str | None = None):
        """A Dask future of ``function(*args)``, preferably on the worker at address ``worker``.

        ``args`` may be futures of earlier calls: the job gets their results
        (moved between workers by Dask, not through this process). Another
        worker runs it if that one is gone.
        """
        if worker is None:
            return self.client.submit(function, *args, pure=False)
        return self.client.submit(function, *args, workers=[worker], allow_other_workers=True, pure=False)

    def broadcast(self, function: Callable, *args) -> None:
        """``function(*args)`` on every worker (their per-process state, e.g. to forget kept walks)."""
        self.client.run(function, *args)


__all__ = ["TASK_WALL", "WALK_ENTRY", "Cluster", "InProcess", "RunReport", "default_workers",
           "finish_closing", "finished_rows", "import_in_background", "open_cluster", "prepare_local_workers",
           "row_path", "run_tasks", "worker_address", "worker_map"]
