"""A task that says it started and then computes for minutes holding the GIL, as a
solver in C++ (Exudyn) does, so that no Python thread of the worker (Dask's event loop,
the pool's result thread) can notice that its parent died (for the engine tests: an
importable function, so that spawned and Dask workers can unpickle it)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class SlowTask:
    index: int
    key: str
    marks: str
    terms: int = 10**11  # minutes of one C loop


def sleep_task(task: SlowTask) -> dict:
    """Write ``marks/<pid>`` (the worker has the task in hand), then sum ``terms`` integers in
    one C call (``sum`` over a ``range`` never releases the GIL)."""
    Path(task.marks, str(os.getpid())).write_text(str(task.index))
    sum(range(task.terms))
    return {"index": task.index, "key": task.key, "status": "done", "result": {}, "error": None}
