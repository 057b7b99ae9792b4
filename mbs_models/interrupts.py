"""Interrupts that survive the solvers: a process-wide "stop requested" flag.

A KeyboardInterrupt raised inside a Python user function of an Exudyn solve
is caught by Exudyn (an error in the user function, which the adaptive time
step may simply retry), so it can be lost.  :func:`watch` makes SIGINT (and
SIGTERM, where a Python handler is installed, as ``prsa`` does) also set a flag
that the time integration checks after every step (:func:`requested`); the
previous handler still runs (raising KeyboardInterrupt as usual).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Iterator

_requested = False


def requested() -> bool:
    """Whether an interrupt arrived since :func:`clear`."""
    return _requested


def request() -> None:
    global _requested
    _requested = True


def clear() -> None:
    global _requested
    _requested = False


@contextlib.contextmanager
def watch() -> Iterator[None]:
    """While the block runs: SIGINT (and a Python-handled SIGTERM) set the flag,
    then run the previous handler.  Main thread only (elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[int, Any] = {}

    def handler(signum: int, frame: Any) -> None:
        request()
        old = previous.get(signum)
        if callable(old):
            old(signum, frame)
        elif signum == signal.SIGINT:
            raise KeyboardInterrupt

    for signum in (signal.SIGINT, signal.SIGTERM):
        old = signal.getsignal(signum)
        if callable(old) or (signum == signal.SIGINT and old == signal.SIG_DFL):
            previous[signum] = old
            signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
