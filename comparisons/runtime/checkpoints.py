"""Checkpoint files that cannot lie: atomic, hashed, and keyed by what they were computed for.

A checkpoint is a JSON file ``<tag>.json`` (and optionally the arrays ``<tag>.npz``)
in a run directory::

    {"format": "prsa-checkpoint/1",
     "key": {...},                      # everything the result depends on
     "payload": {...},                  # the result
     "payload_sha256": "...",           # of the canonical JSON of the payload
     "arrays_sha256": "..." | null}     # of the bytes of <tag>.npz

Writing (:func:`write_checkpoint`): the arrays first, then the JSON, each to a
temporary file in the same directory, flushed and ``fsync``-ed, then renamed into
place (``os.replace`` is atomic on POSIX), so a crash or a full disk leaves either
the old file or the new one, never a truncated one under the final name.  Reading
(:func:`read_checkpoint`): a checkpoint is used only if it parses, has the format,
its key equals the requested key exactly (floats compared exactly), and both
hashes verify; otherwise the reason is returned and the caller recomputes.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from comparisons.runtime.errors import InputError

FORMAT = "prsa-checkpoint/1"


def canonical_json(data: Any) -> str:
    """JSON with sorted keys and no NaN (the hashed form)."""
    return json.dumps(data, sort_keys=True, allow_nan=False, separators=(",", ":"))


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def default_file_mode() -> int:
    """``0o666`` less the umask: the mode ``open()`` gives new files (``mkstemp`` gives 0o600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, default_file_mode())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_checkpoint(
    directory: str | Path, tag: str, key: dict[str, Any], payload: dict[str, Any], arrays: dict[str, np.ndarray] | None = None
) -> None:
    """Write ``<tag>.npz`` (if arrays) and ``<tag>.json`` atomically, with hashes and key."""
    directory = Path(directory)
    arrays_hash = None
    if arrays is not None:
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        data = buffer.getvalue()
        arrays_hash = hashlib.sha256(data).hexdigest()
        atomic_write_bytes(directory / f"{tag}.npz", data)
    body = {
        "format": FORMAT,
        "key": key,
        "payload": payload,
        "payload_sha256": sha256_text(canonical_json(payload)),
        "arrays_sha256": arrays_hash,
    }
    atomic_write_text(directory / f"{tag}.json", json.dumps(body, allow_nan=False))


def read_checkpoint(directory: str | Path, tag: str, key: dict[str, Any]) -> tuple[dict[str, Any] | None, str | None]:
    """(payload, None) if ``<tag>`` is a valid checkpoint for ``key``; else (None, reason).

    A missing file gives the reason ``"missing"``.
    """
    directory = Path(directory)
    path = directory / f"{tag}.json"
    if not path.exists():
        return None, "missing"
    try:
        body = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as error:
        return None, f"{path.name} is unreadable or not JSON ({type(error).__name__})"
    if not isinstance(body, dict) or body.get("format") != FORMAT:
        return None, f"{path.name} is not a {FORMAT} checkpoint"
    if body.get("key") != key:
        return None, f"{path.name} was computed for another spec, design or amplitude"
    payload = body.get("payload")
    if not isinstance(payload, dict):
        return None, f"{path.name} has no payload"
    try:
        digest = sha256_text(canonical_json(payload))
    except ValueError:
        return None, f"{path.name} holds a non-finite number"
    if digest != body.get("payload_sha256"):
        return None, f"{path.name} was modified after it was written (hash mismatch)"
    expected = body.get("arrays_sha256")
    if expected is not None:
        arrays = directory / f"{tag}.npz"
        try:
            actual = hashlib.sha256(arrays.read_bytes()).hexdigest()
        except OSError:
            return None, f"{arrays.name} is missing"
        if actual != expected:
            return None, f"{arrays.name} is truncated or modified (hash mismatch)"
    return payload, None


class DirectoryLockedError(InputError, RuntimeError):
    """Another run holds the lock of an output directory (exit status 2)."""


#: Locks this process holds: lock file -> (fd, depth), so that a command that
#: holds a directory's lock can call a function that takes it again.
_HELD: dict[str, list[int]] = {}

LOCK_NAME = ".prsa-lock"


def lock_owner(directory: str | Path, name: str = LOCK_NAME) -> str | None:
    """The pid (as text) of another process holding the lock of ``directory``, or None."""
    import fcntl

    path = Path(directory) / name
    if str(path.resolve()) in _HELD or not path.exists():
        return None
    try:  # non-blocking: a FIFO put in the lock file's place must not hang the check
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None  # not a lock file: directory_lock refuses it (LockFileError)
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return os.read(fd, 32).decode(errors="replace").strip() or "unknown"
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _open_lock_file(path: Path, directory: Path, what: str) -> int:
    """The lock file's descriptor; a lock file that is not a regular file (a directory,
    a FIFO, a symbolic link put in its place) or cannot be opened is refused in one line
    (:class:`LockFileError`, exit status 2), never opened in a way that blocks."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        kind = _file_kind(path)
        problem = f"is {kind}, not the lock file prsa writes" if kind else f"cannot be opened ({exc.strerror or exc})"
        raise LockFileError(f"{what} {directory}: {path.name} {problem}; remove it (no prsa run uses it) and run again") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise LockFileError(f"{what} {directory}: {path.name} is {_file_kind(path) or 'not a regular file'}, not the "
                            "lock file prsa writes; remove it and run again")
    os.set_blocking(fd, True)
    return fd


def _file_kind(path: Path) -> str | None:
    """``'a directory'``, ``'a FIFO'``, ... for a path that is there but no regular file; else None."""
    try:
        mode = os.lstat(path).st_mode
    except OSError:
        return None
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISLNK, "a symbolic link"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return None


class LockFileError(InputError):
    """The lock file of an output directory is not a usable file (exit status 2)."""


@contextlib.contextmanager
def directory_lock(directory: str | Path, name: str = LOCK_NAME, what: str = "--out") -> Iterator[Path]:
    """Hold an exclusive lock on ``directory`` (created if needed) while the block runs.

    The lock is ``fcntl.flock`` on ``directory/<name>`` (released by the kernel
    when the process ends, also on SIGKILL, so a stale lock file never blocks a
    later run); the file holds the owner's pid for the message.  A second run
    into the same directory raises :class:`DirectoryLockedError` at once.  The
    lock is re-entrant within one process (a command holding it may call
    :func:`comparisons.frf.runs.run_frf`, which takes it too).
    """
    import fcntl

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    held = str(path.resolve())
    if held in _HELD:
        _HELD[held][1] += 1
        try:
            yield directory
        finally:
            _HELD[held][1] -= 1
        return
    fd = _open_lock_file(path, directory, what)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                owner = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
            except OSError:
                owner = "unknown"
            raise DirectoryLockedError(
                f"{what} {directory} is being written by another prsa run (pid {owner}); wait for it or choose "
                f"another {what}"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        _HELD[held] = [fd, 1]
        try:
            yield directory
        finally:
            del _HELD[held]
    finally:
        os.close(fd)
