"""Preload of the worker processes of a sweep's Dask ``LocalCluster`` (``preload=[__name__]``).

Run by each worker process when it starts, restarted workers included:

* Ctrl-C in a terminal reaches the whole process group; the workers ignore it, so
  that only ``prsa sweep`` reacts (it cancels the tasks and closes the cluster)
  instead of every worker printing a KeyboardInterrupt traceback;
* BLAS and OpenMP pools are held to one thread (the environment already asks for it);
* freed heap memory is kept for reuse (:func:`comparisons.runtime.workers.keep_freed_memory`):
  Dask sets ``MALLOC_TRIM_THRESHOLD_ = 65536`` in its workers, which made every point
  pay page faults for its arrays.

Workers of a cluster started by hand do not load this module.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """Dask preload hook."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    import threadpoolctl

    from comparisons.runtime.workers import keep_freed_memory

    threadpoolctl.threadpool_limits(1)
    keep_freed_memory()
