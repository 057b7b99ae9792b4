"""Process set-up of :mod:`comparisons.runtime.workers`."""

from __future__ import annotations

import sys

from comparisons.runtime.workers import keep_freed_memory


def test_keep_freed_memory_takes_on_glibc_and_is_idempotent():
    import platform

    glibc = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"
    assert keep_freed_memory() is glibc
    assert keep_freed_memory() is glibc
