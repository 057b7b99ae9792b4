"""Process set-up of :mod:`comparisons.runtime.workers`."""

from __future__ import annotations

import sys

from comparisons.runtime.workers import keep_freed_memory


def test_keep_freed_memory_takes_on_glibc_and_is_idempotent():
    import platform

    glibc = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"
    assert keep_freed_memory() is glibc
    assert keep_freed_memory() is glibc


_PDEATHSIG_CHILD = (
    "import ctypes, signal, sys, threading\n"
    "from comparisons.runtime.workers import init_worker\n"
    "found = []\n"
    "def start():\n"
    "    try:\n"
    "        init_worker()\n"
    "    except Exception as exc:\n"
    "        found.append(repr(exc))\n"
    "    sig = ctypes.c_int(0)\n"
    "    ctypes.CDLL('libc.so.6').prctl(2, ctypes.byref(sig), 0, 0, 0)  # PR_GET_PDEATHSIG (of this thread)\n"
    "    found.insert(0, sig.value)\n"
    "if sys.argv[1] == 'thread':\n"
    "    t = threading.Thread(target=start); t.start(); t.join()\n"
    "else:\n"
    "    start()\n"
    "print(found[0], signal.getsignal(signal.SIGINT) is signal.SIG_IGN, found[1:])\n"
)


def test_init_worker_asks_for_sigkill_with_the_parent_from_any_thread():
    """The one worker start-up of every pool: PR_SET_PDEATHSIG = SIGKILL (the kernel kills
    the worker when its parent dies, even by SIGKILL), Ctrl-C ignored in the main thread;
    called from another thread it no longer raises ValueError (signal.signal) before
    reaching die_with_parent."""
    import os
    import signal
    import subprocess
    from pathlib import Path

    import pytest

    if not sys.platform.startswith("linux"):
        pytest.skip("PR_SET_PDEATHSIG is Linux only")
    root = Path(__file__).resolve().parents[3]
    env = dict(os.environ, PYTHONPATH=str(root))
    for where, ignored in (("main", True), ("thread", False)):
        out = subprocess.run([sys.executable, "-c", _PDEATHSIG_CHILD, where], capture_output=True, text=True, env=env,
                             cwd=root, timeout=60)
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip().split(maxsplit=2) == [str(int(signal.SIGKILL)), str(ignored), "[]"], (where, out.stdout)
