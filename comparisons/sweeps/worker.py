"""Preload of the worker processes of a sweep's Dask ``LocalCluster`` (``preload=[__name__]``).

Run by each worker process when it starts, restarted workers included:

* the worker is killed by the kernel when its parent (the ``prsa sweep`` process, which
  holds the cluster's nannies) dies, even by SIGKILL
  (:func:`comparisons.runtime.workers.die_with_parent`), so that no worker outlives the
  sweep and burns CPU for nothing;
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

from typing import Any


def dask_setup(worker: Any) -> None:
    """Dask preload hook: the package's one worker start-up
    (:func:`comparisons.runtime.workers.init_worker`)."""
    from comparisons.runtime.workers import init_worker

    init_worker()
