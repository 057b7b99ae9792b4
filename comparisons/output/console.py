"""What reaches stdout: exactly one JSON object under ``--json``, whatever the solvers print.

:class:`StdoutGuard` sends everything written to stdout while the work runs --
Python ``print`` and C/C++ writes to file descriptor 1 alike (Exudyn's solver
banners) -- to stderr instead, and :meth:`StdoutGuard.write` puts the result on
the real stdout.  Used by :func:`comparisons.cli.main.main` around every command run
with ``--json``.
"""

from __future__ import annotations

import errno
import os
import sys
from typing import Any, TextIO

from comparisons.runtime.errors import RunFailed


class StdoutFailed(RunFailed):
    """stdout cannot take the output (a full disk behind a redirection, exit status 3).

    A closed pipe (EPIPE) is not one: it propagates as ``BrokenPipeError`` and the
    command ends quietly (:func:`comparisons.cli.main.main`)."""


def _stdout_failed(exc: OSError) -> StdoutFailed:
    kept = "; the results finished before it are kept" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ""
    return StdoutFailed(f"writing stdout failed: {exc.strerror or exc}{kept}")


def flush_stdout() -> None:
    """Flush stdout: a full disk raises :class:`StdoutFailed`, a closed pipe ``BrokenPipeError``."""
    try:
        sys.stdout.flush()
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            raise
        raise _stdout_failed(exc) from exc


def print_stdout(text: str) -> None:
    """``print(text)`` on stdout and flush it, with the failures of :func:`flush_stdout`."""
    try:
        print(text)
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            raise
        raise _stdout_failed(exc) from exc
    flush_stdout()


class StdoutGuard:
    """Context manager: stdout (fd 1 and ``sys.stdout``) goes to stderr inside it."""

    def __init__(self) -> None:
        self._saved_fd: int | None = None
        self._saved_stream: TextIO | None = None
        self.active = False

    def __enter__(self) -> "StdoutGuard":
        self._saved_stream = sys.stdout
        _flush(sys.stdout)
        try:
            fd = sys.stdout.fileno()
        except (AttributeError, OSError, ValueError):
            fd = None  # an in-memory stream (tests): only Python writes can reach it
        if fd == 1:
            try:
                self._saved_fd = os.dup(1)
                os.dup2(2, 1)
            except OSError:
                self._saved_fd = None
        sys.stdout = sys.stderr
        self.active = True
        return self

    def _restore(self) -> None:
        _flush(sys.stdout)
        _flush(sys.stderr)
        if self._saved_fd is not None:
            os.dup2(self._saved_fd, 1)
        if self._saved_stream is not None:
            sys.stdout = self._saved_stream

    def real_stdout_fd(self) -> int | None:
        """The file descriptor of the real stdout (saved while guarded), if it has one."""
        if self._saved_fd is not None:
            return self._saved_fd
        stream = self._saved_stream if self._saved_stream is not None else sys.stdout
        try:
            return stream.fileno()
        except (AttributeError, OSError, ValueError):
            return None

    def write(self, text: str) -> None:
        """Write ``text`` and a newline to the real stdout (then guard again)."""
        if not self.active:
            print_stdout(text)
            return
        self._restore()
        try:
            print_stdout(text)  # a full stdout is a failure, not silently lost output
        finally:
            if self._saved_fd is not None:
                os.dup2(2, 1)
            sys.stdout = sys.stderr

    def __exit__(self, *exc: Any) -> None:
        self._restore()
        if self._saved_fd is not None:
            os.close(self._saved_fd)
            self._saved_fd = None
        self.active = False


def _flush(stream: Any) -> None:
    try:
        stream.flush()
    except (AttributeError, OSError, ValueError):
        pass
