"""On-disk state of a sweep: the manifest and one atomically written file per point.

Layout of a sweep directory::

    DIR/manifest.json        the spec, its fingerprint, the base design and every point's key
    DIR/points/00012.json    one finished point (done or failed), written atomically
    DIR/results.csv          the table (written by :func:`comparisons.sweeps.run.run_sweep`)

A point file is written to a temporary file in the same directory, flushed and
fsync'ed, then renamed into place (``os.replace``), so that a reader sees either
no file or a complete one.  It holds the point's index, its key (the fingerprint
of job, preset, options and design it was computed for), its parameter values,
the outcome, and the SHA-256 of all that; :meth:`SweepStore.open` verifies every
file on resume and recomputes what does not verify.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from comparisons.runtime.checkpoints import atomic_write_text
from comparisons.sweeps.jobs import SweepSpecError

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
POINTS = "points"
MANIFEST_FORMAT = "prsa-sweep/1"
POINT_FORMAT = "prsa-sweep-point/1"


def canonical_json(data: Any) -> str:
    """Deterministic JSON text (sorted keys, no NaN) used for hashes."""
    return json.dumps(data, sort_keys=True, allow_nan=False, separators=(",", ":"))


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class StoreState:
    """What :meth:`SweepStore.open` found.

    Attributes
    ----------
    reused : dict
        Index -> stored outcome of every point already done (not recomputed).
    invalid : tuple of (int, str)
        Points whose file did not verify (truncated, garbled, other key), with the reason.
    retried : tuple of int
        Points stored as failed; they are computed again.
    resumed : bool
        A manifest of the same spec was found.
    """

    reused: dict[int, dict[str, Any]] = field(default_factory=dict)
    invalid: tuple[tuple[int, str], ...] = ()
    retried: tuple[int, ...] = ()
    resumed: bool = False


class SweepStore:
    """The directory of one sweep (see the module docstring for the layout)."""

    def __init__(self, root: str | Path, point_count: int) -> None:
        self.root = Path(root)
        self.width = max(5, len(str(max(point_count - 1, 0))))

    @property
    def manifest_path(self) -> Path:
        return self.root / MANIFEST

    def point_path(self, index: int) -> Path:
        return self.root / POINTS / f"{index:0{self.width}d}.json"

    def open(self, manifest: Mapping[str, Any], keys: Sequence[str], resume: bool) -> StoreState:
        """Check the directory against ``manifest`` and read the finished points (writes nothing).

        :meth:`write_manifest` writes the manifest once the engine has started.

        Parameters
        ----------
        manifest : mapping
            The new manifest; ``manifest["spec_sha256"]`` is the fingerprint compared on resume.
        keys : sequence of str
            Key of every point, by index.
        resume : bool
            Continue a sweep of the same spec in this directory.

        Raises
        ------
        SweepSpecError
            The directory holds a sweep and ``resume`` is false (key ``--out``), or
            it holds a sweep of another spec (key ``--resume``, naming what changed).
        """
        old = self._read_manifest()
        if old is not None and not resume:
            raise SweepSpecError(
                "--out",
                f"{self.root} holds a sweep already ({self.manifest_path}); --resume continues it, or give another --out DIR",
                "a new directory, or --resume",
            )
        if old is not None and old.get("spec_sha256") != manifest["spec_sha256"]:
            changed = _changes(old.get("spec", {}), manifest["spec"])
            raise SweepSpecError(
                "--resume",
                f"--resume refused: the spec differs from the sweep in {self.root} (changed: {', '.join(changed) or 'the spec'}); "
                "run it with another --out DIR, or remove the directory to start again",
                "the spec of the sweep in --out DIR",
            )
        if old is None:
            return StoreState()
        reused: dict[int, dict[str, Any]] = {}
        invalid: list[tuple[int, str]] = []
        retried: list[int] = []
        for index, key in enumerate(keys):
            path = self.point_path(index)
            if not path.exists():
                continue
            stored, reason = self.read_point(path, index, key)
            if stored is None:
                invalid.append((index, reason))
                log.warning("point file %s does not verify (%s); recomputing it", path, reason)
            elif stored["status"] == "done":
                reused[index] = stored
            else:
                retried.append(index)
        return StoreState(reused, tuple(invalid), tuple(retried), True)

    def write_manifest(self, manifest: Mapping[str, Any]) -> None:
        """Create the directory, drop temporary files of an interrupted write, write the manifest."""
        (self.root / POINTS).mkdir(parents=True, exist_ok=True)
        for stale in (self.root / POINTS).glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        atomic_write_text(self.manifest_path, json.dumps(manifest, indent=1, allow_nan=False) + "\n")

    def _read_manifest(self) -> dict[str, Any] | None:
        if not self.manifest_path.exists():
            return None
        try:
            data = json.loads(self.manifest_path.read_text())
            if data.get("format") != MANIFEST_FORMAT:
                raise ValueError(f"format {data.get('format')!r}")
            return data
        except (ValueError, OSError) as exc:
            raise SweepSpecError(
                "--out", f"{self.manifest_path} is not a sweep manifest ({exc}); remove it or give another --out DIR", "a sweep directory"
            ) from None

    @staticmethod
    def read_point(path: Path, index: int, key: str) -> tuple[dict[str, Any] | None, str]:
        """``(payload, "")`` when the file verifies for ``index`` and ``key``, else ``(None, reason)``."""
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            return None, f"unreadable: {type(exc).__name__}"
        if not isinstance(data, dict):
            return None, "not a JSON object"
        digest = data.pop("sha256", None)
        try:
            actual = sha256_text(canonical_json(data))
        except (TypeError, ValueError):
            return None, "not canonical JSON"
        if digest != actual:
            return None, "checksum mismatch"
        if data.get("format") != POINT_FORMAT or data.get("index") != index:
            return None, "not this point's file"
        if data.get("key") != key:
            return None, "computed for another design or job"
        if data.get("status") not in ("done", "failed"):
            return None, f"unknown status {data.get('status')!r}"
        return data, ""

    def write_point(self, index: int, key: str, values: Mapping[str, Any], outcome: Mapping[str, Any]) -> Path:
        """Write one finished point atomically; return its path."""
        payload = {
            "format": POINT_FORMAT,
            "index": index,
            "key": key,
            "values": dict(values),
            **{k: outcome.get(k) for k in ("status", "result", "error", "traceback", "wall_s", "worker")},
        }
        payload["sha256"] = sha256_text(canonical_json(payload))
        path = self.point_path(index)
        atomic_write_text(path, json.dumps(payload, allow_nan=False) + "\n")
        return path


def _changes(old: Mapping[str, Any], new: Mapping[str, Any], prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two spec dicts."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += _changes(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key}")
    return out
