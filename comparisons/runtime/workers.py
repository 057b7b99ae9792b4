"""Worker processes that behave: spawned, one BLAS thread, SIGINT ignored (the parent
decides), killed by the kernel when the parent dies (Linux ``PR_SET_PDEATHSIG``),
freed heap memory kept for reuse (:func:`keep_freed_memory`), and terminated at once
when the parent is interrupted."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import sys
import threading
from typing import Any, Callable, Sequence


def die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux only)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(1)
    except OSError:  # pragma: no cover
        pass


#: glibc ``mallopt`` parameter numbers (``malloc.h``).
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
#: Freed heap memory that each process keeps for reuse [bytes] (:func:`keep_freed_memory`).
RETAINED_HEAP_BYTES = 64 * 2**20


def keep_freed_memory(retained_bytes: int = RETAINED_HEAP_BYTES) -> bool:
    """Let glibc's malloc keep up to ``retained_bytes`` of freed heap memory for reuse.

    The solvers allocate and free arrays of 0.1–1 MB in their inner loops (the AFT
    samples of 64 x 330 contacts, the Fourier matrices of the Jacobian).  glibc gives
    the freed top of the heap back to the kernel once it exceeds the trim threshold
    (128 kB by default; 64 kB in Dask workers, which set ``MALLOC_TRIM_THRESHOLD_ =
    65536``) and takes it back at the next allocation, so every such array costs page
    faults.  Measured on the default design: 1.35 s of system time in a 4.4 s swing
    backbone, 3.1 s in an 8.5 s two-worker ``prsa hbm`` (6.7–7.3 s with this
    setting).  It sets ``M_TOP_PAD`` and ``M_TRIM_THRESHOLD`` (``mallopt(3)``) for
    the whole process; the cost is at most ``retained_bytes`` of resident memory.

    Returns
    -------
    bool
        Whether the setting took (False off glibc, e.g. macOS, Windows, musl).
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return False
    return bool(mallopt(_M_TOP_PAD, int(retained_bytes))) and bool(mallopt(_M_TRIM_THRESHOLD, 2 * int(retained_bytes)))


def init_worker() -> None:
    """Set-up of every worker process of the package (see the module docstring): the
    ``prsa frf`` and ``prsa hbm`` pools, the sweep's process pool
    (:mod:`comparisons.sweeps.engines`) and its Dask ``LocalCluster`` workers (the
    preload :mod:`comparisons.sweeps.worker`, which Dask runs in the worker's main
    thread).  Ctrl-C is ignored only when called from the main thread (``signal.signal``
    works there only); the kernel keeps the parent-death signal per thread, so it is
    meant to be called from the main thread too."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    keep_freed_memory()
    try:
        import threadpoolctl

        threadpoolctl.threadpool_limits(1)
    except Exception:  # pragma: no cover - a speed-up only
        pass


def terminate(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Terminate a pool's processes now and drop its queued work."""
    for process in list(getattr(pool, "_processes", {}).values()):
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def spawn_pool(workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes set up by :func:`init_worker`."""
    return concurrent.futures.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=multiprocessing.get_context("spawn"),
                                                  initializer=init_worker)


def map_in_processes(
    function: Callable[[Any], Any], tasks: Sequence[Any], workers: int, on_done: Callable[[Any], None] | None = None
) -> list[Any]:
    """``[function(t) for t in tasks]`` in ``workers`` spawned processes, in task order.

    An exception in a task is re-raised here; Ctrl-C terminates the workers and
    re-raises KeyboardInterrupt.
    """
    pool = spawn_pool(workers)
    try:
        futures = {pool.submit(function, task): k for k, task in enumerate(tasks)}
        out: list[Any] = [None] * len(tasks)
        for future in concurrent.futures.as_completed(futures):
            k = futures[future]
            out[k] = future.result()
            if on_done is not None:
                on_done(tasks[k])
        return out
    except BaseException:
        terminate(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
