"""Worker processes that behave: spawned, one BLAS thread, SIGINT ignored (the parent
decides), killed by the kernel when the parent dies (Linux ``PR_SET_PDEATHSIG``), and
terminated at once when the parent is interrupted."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import sys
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


def init_worker() -> None:
    """Set-up of every worker process (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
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


def map_in_processes(
    function: Callable[[Any], Any], tasks: Sequence[Any], workers: int, on_done: Callable[[Any], None] | None = None
) -> list[Any]:
    """``[function(t) for t in tasks]`` in ``workers`` spawned processes, in task order.

    An exception in a task is re-raised here; Ctrl-C terminates the workers and
    re-raises KeyboardInterrupt.
    """
    context = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=context, initializer=init_worker)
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
