"""What reaches stdout: exactly one JSON object under ``--json``, whatever the solvers print.

:class:`StdoutGuard` sends everything written to stdout while the work runs --
Python ``print`` and C/C++ writes to file descriptor 1 alike (Exudyn's solver
banners) -- to stderr instead, and :meth:`StdoutGuard.write` puts the result on
the real stdout.  Used by :func:`comparisons.cli.main.main` around every command run
with ``--json``.
"""

from __future__ import annotations

import os
import sys
from typing import Any, TextIO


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

    def write(self, text: str) -> None:
        """Write ``text`` and a newline to the real stdout (then guard again)."""
        if not self.active:
            print(text)
            return
        self._restore()
        try:
            print(text, file=sys.stdout)
            _flush(sys.stdout)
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
