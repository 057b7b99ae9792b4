"""Engines that run the points of a sweep: Dask distributed, a local process pool, or serially.

* ``dask``: without a scheduler address, a ``LocalCluster`` of ``workers``
  processes with one thread each (BLAS and OpenMP pinned to one thread by the
  environment of the workers; :func:`comparisons.sweeps.jobs.run_point` also
  holds them with threadpoolctl); with an address (``tcp://HOST:PORT``), the
  existing cluster behind it.  A worker that dies has its task rerun by the
  scheduler (up to ``distributed.scheduler.allowed-failures`` times, then the
  point is recorded as failed).
* ``processes``: ``concurrent.futures.ProcessPoolExecutor`` (spawn context) of
  ``workers`` processes, used when Dask is not installed.  When a process dies
  the pool is rebuilt and the unfinished points are submitted again (at most
  :data:`MAX_POOL_RESTARTS` times).
* ``serial``: every point in this process, one after another (the reference
  of the tests).

The engine is ``auto`` (Dask when it is installed, else processes) unless the
environment variable :data:`ENGINE_ENV` (``PRSA_SWEEP_ENGINE``) or the caller
names one.  Each engine yields outcomes in the order they finish; ``close``
stops the workers (a ``LocalCluster`` is shut down; a remote cluster is only
disconnected from).
"""

from __future__ import annotations

import concurrent.futures
import importlib.util
import logging
import multiprocessing
import os
import uuid
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterable, Iterator, Protocol

log = logging.getLogger(__name__)

#: Environment variable naming the engine (dask, processes, serial); overrides ``auto``.
ENGINE_ENV = "PRSA_SWEEP_ENGINE"
ENGINES = ("auto", "dask", "processes", "serial")
#: One thread per worker for BLAS / OpenMP libraries (set before they load).
THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
}
MAX_POOL_RESTARTS = 3
INSTALL_HINT = "pip install 'prsa-dynamics[distributed]'"


class EngineError(RuntimeError):
    """The engine cannot be used (Dask missing, scheduler unreachable, unknown engine)."""


class Engine(Protocol):
    name: str
    workers: int
    description: str

    def start(self) -> None: ...

    def run(self, fn: Callable[[Any], dict[str, Any]], tasks: Iterable[Any]) -> Iterator[dict[str, Any]]: ...

    def close(self, interrupted: bool = False) -> None: ...


def dask_available() -> bool:
    """Whether ``distributed`` can be imported."""
    try:
        return importlib.util.find_spec("distributed") is not None
    except (ImportError, ValueError):
        return False


def failed_outcome(task: Any, error: BaseException | str) -> dict[str, Any]:
    """Outcome of a point that the engine itself lost (dead workers, cancelled)."""
    message = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return {"index": task.index, "key": task.key, "status": "failed", "result": None, "error": message, "wall_s": None, "worker": None}


def make_engine(kind: str = "auto", scheduler: str | None = None, workers: int | None = None) -> Engine:
    """Choose the engine (not started yet).

    Parameters
    ----------
    kind : {"auto", "dask", "processes", "serial"}
        ``auto``: :data:`ENGINE_ENV` if set, else Dask when installed, else processes.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``); needs Dask.
    workers : int, optional
        Local workers (default: the CPU count); with ``scheduler``, the number of
        workers to wait for before submitting (default 1).
    """
    if kind == "auto":
        kind = os.environ.get(ENGINE_ENV, "").strip() or "auto"
    if kind not in ENGINES:
        raise EngineError(f"engine {kind!r} ({ENGINE_ENV}) is not known; allowed: {', '.join(ENGINES)}")
    if scheduler is not None and kind in ("processes", "serial"):
        raise EngineError(f"--scheduler needs the dask engine, but {ENGINE_ENV} = {kind!r}")
    if kind == "auto":
        if dask_available():
            kind = "dask"
        elif scheduler is not None:
            raise EngineError(f"--scheduler needs Dask, which is not installed: {INSTALL_HINT}")
        else:
            log.info("Dask is not installed (%s): running on a local process pool", INSTALL_HINT)
            kind = "processes"
    elif kind == "dask" and not dask_available():
        raise EngineError(f"the dask engine needs Dask, which is not installed: {INSTALL_HINT}")
    count = workers if workers is not None else (os.cpu_count() or 1)
    if kind == "dask":
        return DaskEngine(scheduler, workers)
    if kind == "processes":
        return ProcessEngine(count)
    return SerialEngine()


class SerialEngine:
    """Every point in this process, in order."""

    name = "serial"

    def __init__(self) -> None:
        self.workers = 1
        self.description = "serially in this process"

    def start(self) -> None:
        pass

    def run(self, fn: Callable[[Any], dict[str, Any]], tasks: Iterable[Any]) -> Iterator[dict[str, Any]]:
        for task in tasks:
            yield fn(task)

    def close(self, interrupted: bool = False) -> None:
        pass


def _init_pool_worker() -> None:
    """Process-pool worker set-up: one BLAS thread, then the package's one worker start-up
    (:func:`comparisons.runtime.workers.init_worker`: Ctrl-C is the parent's business,
    killed by the kernel when the parent dies, freed memory kept for reuse)."""
    from comparisons.runtime.workers import init_worker

    os.environ.update(THREAD_ENV)
    init_worker()


class ProcessEngine:
    """Local ``ProcessPoolExecutor`` (spawn) of ``workers`` processes."""

    name = "processes"

    def __init__(self, workers: int) -> None:
        self.workers = max(1, int(workers))
        self.description = f"on a local process pool of {self.workers} process(es)"
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None

    def start(self) -> None:
        pass  # the pool starts with the first submission

    def _new_pool(self) -> concurrent.futures.ProcessPoolExecutor:
        saved = {k: os.environ.get(k) for k in THREAD_ENV}
        os.environ.update(THREAD_ENV)  # inherited by the spawned processes before numpy loads
        try:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"), initializer=_init_pool_worker
            )
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        return self._pool

    def run(self, fn: Callable[[Any], dict[str, Any]], tasks: Iterable[Any]) -> Iterator[dict[str, Any]]:
        pending = {task.index: task for task in tasks}
        restarts = 0
        while pending:
            pool = self._new_pool()
            futures = {pool.submit(fn, task): index for index, task in pending.items()}
            broken = False
            for future in concurrent.futures.as_completed(futures):
                index = futures[future]
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                except Exception as exc:  # the task function catches its own errors; this is pickling etc.
                    outcome = failed_outcome(pending[index], exc)
                del pending[index]
                yield outcome
            self._shutdown(kill=broken)
            if broken:
                restarts += 1
                log.warning("a worker process died; %d point(s) are submitted again to a new pool", len(pending))
                if restarts > MAX_POOL_RESTARTS:
                    for task in list(pending.values()):
                        del pending[task.index]
                        yield failed_outcome(task, f"worker process died {restarts} times")

    def _shutdown(self, kill: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if kill:
            # ProcessPoolExecutor has no public way to stop running tasks; its
            # processes are in ``_processes`` (pid -> Process) in every CPython 3.x.
            for process in list(getattr(pool, "_processes", {}).values()):
                if process.is_alive():
                    process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    def close(self, interrupted: bool = False) -> None:
        self._shutdown(kill=True)


def local_cluster(workers: int) -> Any:
    """The ``LocalCluster`` of ``prsa sweep``: ``workers`` processes of one thread each,
    a free dashboard port, the worker set-up of :mod:`comparisons.sweeps.worker`
    (Ctrl-C ignored, one BLAS thread, freed memory kept for reuse)."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: never clashes with another cluster
        # CRITICAL, not ERROR: at shutdown on a loaded machine a worker's heartbeat can meet the
        # closed scheduler and log its traceback at ERROR; task errors come back through the
        # futures (failed_outcome) and dead workers as KilledWorker, so nothing is lost.
        silence_logs=logging.CRITICAL,
        env=dict(THREAD_ENV),
        preload=["comparisons.sweeps.worker"],
    )


class DaskEngine:
    """Dask distributed: a ``LocalCluster`` of one-thread worker processes, or an existing scheduler."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None, timeout_s: float = 20.0) -> None:
        self.scheduler = scheduler
        self.requested = workers
        self.timeout_s = timeout_s
        self.workers = 0
        self.description = ""
        self._client: Any = None
        self._cluster: Any = None
        self._futures: list[Any] = []

    def start(self) -> None:
        from distributed import Client

        if self.scheduler is None:
            count = self.requested if self.requested is not None else (os.cpu_count() or 1)
            self._cluster = local_cluster(count)
            self._client = Client(self._cluster, set_as_default=False)
            self.description = f"on a Dask LocalCluster of {count} worker process(es), one thread each"
        else:
            try:
                self._client = Client(self.scheduler, timeout=f"{self.timeout_s:g}s", set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise EngineError(f"cannot connect to the Dask scheduler at {self.scheduler}: {exc}") from None
            wanted = self.requested or 1
            if len(self._client.nthreads()) < wanted:
                log.info("waiting for %d worker(s) at %s", wanted, self.scheduler)
            try:
                self._client.wait_for_workers(wanted)  # batch-queued workers may take long: no timeout
            except BaseException:
                self.close()
                raise
            self.description = f"on the Dask cluster at {self.scheduler}"
        self.workers = int(sum(self._client.nthreads().values()))
        if self.scheduler is not None:
            self.description += f" ({self.workers} worker thread(s))"

    def run(self, fn: Callable[[Any], dict[str, Any]], tasks: Iterable[Any]) -> Iterator[dict[str, Any]]:
        from distributed import as_completed

        tasks = list(tasks)
        if not tasks:
            return
        token = uuid.uuid4().hex[:8]
        keys = [f"prsa-point-{task.index}-{token}" for task in tasks]
        futures = self._client.map(fn, tasks, key=keys, pure=False)
        self._futures = list(futures)
        by_key = {future.key: task for future, task in zip(futures, tasks)}
        for future in as_completed(futures, loop=self._client.loop):
            task = by_key[future.key]
            try:
                outcome = future.result()
            except Exception as exc:  # KilledWorker after repeated worker deaths, cancellation
                outcome = failed_outcome(task, exc)
            future.release()
            yield outcome
        self._futures = []

    def close(self, interrupted: bool = False) -> None:
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if client is not None:
            try:
                if self._futures:
                    client.cancel(self._futures, force=True)
            except Exception:  # closing anyway
                pass
            self._futures = []
            client.close()
        if cluster is not None:
            cluster.close()
