"""Design-space sweeps (``prsa sweep``): spec, points, run, result table.

A sweep spec (TOML, docs/sweeps.md) names a job (``stiffness``, ``modes``,
``frf``; :mod:`comparisons.sweeps.jobs`), a modelling preset, a base design, and
the swept design parameters with their values, combined as a full grid or as
zipped lists.  :func:`load_sweep_spec` parses and validates it, and builds the
design of every point, before anything runs: bad input raises
:class:`~comparisons.sweeps.jobs.SweepSpecError` naming the key and its allowed
range.

:func:`run_sweep` runs the points that are not done yet on an engine
(:mod:`comparisons.sweeps.engines`: Dask distributed, a process pool, or
serially) under the lock of the sweep directory (:func:`sweep_directory_lock`, as
``prsa frf``), writes every finished point at once as its own file
(:mod:`comparisons.sweeps.store`), and at the end the table (``results.csv``, and
``results.parquet`` when pyarrow is installed) with a row per point and a column
per swept parameter and result, and the maps (``sweep.png``).

Swept values are in the units of their names, as in a design file
(``contact_angle_deg``, ``roller_radius_mm``, ``axial_preload_n``,
``roller_count``); the table's columns carry the same names and units.  A roller
radius goes through :meth:`PRSADesign.with_roller_radius` (the nut radius and
the helix angles follow), as in the parameter studies.
"""

from __future__ import annotations

import contextlib
import csv
import importlib.util
import io
import logging
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

from comparisons.sweeps.engines import failed_outcome, make_engine
from comparisons.sweeps.jobs import (
    PointBatch,
    PointTask,
    SweepSpecError,
    points_per_task,
    run_batch,
    run_point,
)
from comparisons.sweeps.spec import SweepSpec, default_out_dir, manifest_of
from comparisons.sweeps.store import (
    MANIFEST,
    SweepStore,
    atomic_write_text,
)

log = logging.getLogger(__name__)


TABLE = "results.csv"


PARQUET = "results.parquet"


FIGURE = "sweep.png"


SUMMARY = "summary.json"


# -- result -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SweepResult:
    """What a (possibly interrupted) sweep produced.

    Attributes
    ----------
    spec : SweepSpec
    out_dir : Path
    engine, engine_description : str
        ``"dask"``, ``"processes"`` or ``"serial"``, and what it ran on.
    workers : int
        Worker processes (threads, for a remote Dask cluster) used; 0 when nothing ran.
    outcomes : dict
        Point index -> outcome (``status``, ``result``, ``error``), reused or new.
    reused, computed : int
        Points taken from their files, and points run now.
    invalid : tuple of (int, str)
        Point files that did not verify (recomputed), with the reason.
    retried : int
        Points stored as failed and run again.
    wall_s : float
    table, parquet, figure : Path or None
    interrupted : bool
    points_per_task : int
        Points per engine task (:func:`comparisons.sweeps.jobs.points_per_task`; 1 serially).
    """

    spec: SweepSpec
    out_dir: Path
    engine: str
    engine_description: str
    workers: int
    outcomes: dict[int, dict[str, Any]]
    reused: int
    computed: int
    invalid: tuple[tuple[int, str], ...]
    retried: int
    wall_s: float
    table: Path | None = None
    parquet: Path | None = None
    figure: Path | None = None
    interrupted: bool = False
    points_per_task: int = 1

    @property
    def points(self) -> int:
        return self.spec.point_count

    @property
    def done(self) -> int:
        return sum(1 for o in self.outcomes.values() if o["status"] == "done")

    @property
    def failed(self) -> int:
        return sum(1 for o in self.outcomes.values() if o["status"] == "failed")

    @property
    def status(self) -> str:
        """``"interrupted"``, ``"failed"`` (some point failed: see the table's ``error``
        column) or ``"done"`` (every point done)."""
        if self.interrupted:
            return "interrupted"
        return "failed" if self.failed else "done"

    def rows(self) -> list[dict[str, Any]]:
        """One row per point (in index order): swept values, results, warnings, status, error."""
        return table_rows(self.spec, self.outcomes)

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa sweep --json`` (public keys: points, done, failed, table, engine, workers;
        ``status``: done, failed or interrupted)."""
        return {
            "points": self.points,
            "done": self.done,
            "failed": self.failed,
            "status": self.status,
            "table": None if self.table is None else str(self.table),
            "engine": self.engine,
            "workers": self.workers,
            "name": self.spec.name,
            "job": self.spec.job,
            "preset": self.spec.preset,
            "out": str(self.out_dir),
            "parquet": None if self.parquet is None else str(self.parquet),
            "figure": None if self.figure is None else str(self.figure),
            "reused": self.reused,
            "computed": self.computed,
            "recomputed_invalid": [{"point": i, "reason": r} for i, r in self.invalid],
            "retried_failed": self.retried,
            "interrupted": self.interrupted,
            "points_per_task": self.points_per_task,
            "wall_s": self.wall_s,
        }

    def to_text(self) -> str:
        s = self.spec
        axes = " x ".join(f"{a.name} ({len(a.values)})" for a in s.axes) if s.combine == "grid" else " | ".join(a.name for a in s.axes) + " (zipped)"
        lines = [
            f"PRSA sweep {s.name}: job {s.job}" + (f", preset {s.preset}" if s.preset else "") + f", {axes}",
            f"  {self.points} points: {self.done} done, {self.failed} failed ({self.reused} reused, {self.computed} computed"
            + (f", {len(self.invalid)} invalid file(s) recomputed" if self.invalid else "")
            + f") {self.engine_description or self.engine}, {self.wall_s:.1f} s",
        ]
        if self.table is not None:
            lines.append(f"  table: {self.table}" + (f" (and {self.parquet})" if self.parquet else ""))
        if self.figure is not None:
            lines.append(f"  maps: {self.figure}")
        rows = self.rows()
        if rows and len(rows) <= 40:
            shown = [c for c in s.columns() if c not in ("warnings", "error")]
            width = {c: max(len(c), *(len(_cell(row.get(c))) for row in rows)) for c in shown}
            lines += ["", "  " + "  ".join(f"{c:>{width[c]}}" for c in shown)]
            for row in rows:
                lines.append("  " + "  ".join(f"{_cell(row.get(c)):>{width[c]}}" for c in shown))
        errors = [(i, o["error"]) for i, o in sorted(self.outcomes.items()) if o["status"] == "failed"]
        for i, message in errors[:10]:
            lines.append(f"  point {i} failed: {message}")
        if len(errors) > 10:
            lines.append(f"  ... {len(errors) - 10} more failed points (see the table's error column)")
        return "\n".join(lines)


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


class SweepInterrupted(Exception):
    """The sweep was interrupted (SIGINT / SIGTERM); ``result`` holds what is saved."""

    def __init__(self, result: SweepResult) -> None:
        super().__init__(f"sweep interrupted: {result.done + result.failed} of {result.points} points saved in {result.out_dir}")
        self.result = result


# -- table ------------------------------------------------------------------------------
def table_rows(spec: SweepSpec, outcomes: Mapping[int, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows of the result table for the points in ``outcomes`` (index order)."""
    result_columns = spec.kind.columns(spec.options)
    rows = []
    for point in spec.points:
        outcome = outcomes.get(point.index)
        if outcome is None:
            continue
        result = outcome.get("result") or {}
        row: dict[str, Any] = {"point": point.index, **point.values_dict}
        for column in result_columns:
            row[column] = result.get(column)
        row["warnings"] = "; ".join(result.get("warnings") or [])
        row["status"] = outcome["status"]
        row["error"] = outcome.get("error") or ""
        rows.append(row)
    return rows


def table_csv(columns: tuple[str, ...], rows: list[dict[str, Any]]) -> str:
    """CSV text (empty cells for missing values; floats written with ``repr``, so they read back exactly)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow(["" if row.get(c) is None else row[c] for c in columns])
    return buffer.getvalue()


def read_table(path: str | Path) -> list[dict[str, str]]:
    """Rows of a ``results.csv`` as strings (column -> cell)."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _write_parquet(path: Path, columns: tuple[str, ...], rows: list[dict[str, Any]]) -> Path | None:
    if importlib.util.find_spec("pyarrow") is None:
        return None
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({c: [row.get(c) for row in rows] for c in columns})
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)
    return path


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path | None = None,
    *,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    engine: str = "auto",
    progress: bool = False,
    figures: bool = True,
) -> SweepResult:
    """Run (or resume) a sweep; every finished point is saved at once.

    Parameters
    ----------
    spec : SweepSpec
    out_dir : path, optional
        Sweep directory (default :func:`default_out_dir`).
    resume : bool
        Continue the sweep of the same spec in ``out_dir``: points whose files
        verify are reused, failed points and files that do not verify are
        computed again.  Without it, a directory holding a sweep is refused.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    workers : int, optional
        Local worker processes (default: the CPU count); with ``scheduler``, the
        workers to wait for.
    engine : {"auto", "dask", "processes", "serial"}
        See :mod:`comparisons.sweeps.engines` (``auto`` honours ``PRSA_SWEEP_ENGINE``).
    progress : bool
        Progress bar over the points (done, failed, rate, remaining time).
    figures : bool
        Write ``sweep.png`` (lines for one swept parameter, heat maps for two).

    Raises
    ------
    SweepSpecError
        Refused directory or changed spec on resume (before anything runs).
    comparisons.runtime.checkpoints.DirectoryLockedError
        Another run holds the lock of ``out_dir`` (:func:`sweep_directory_lock`), before
        anything is read or run.
    comparisons.sweeps.engines.EngineError
        No usable engine (before anything runs).
    SweepInterrupted
        On SIGINT (KeyboardInterrupt) or, inside :func:`sigterm_as_interrupt`,
        SIGTERM: the workers are stopped and what finished is kept.
    """
    started = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else default_out_dir(spec)
    chosen = make_engine(engine, scheduler, workers)
    with sweep_directory_lock(out):
        return _run_locked(spec, out, chosen, resume, progress, figures, started)


def _run_locked(spec: SweepSpec, out: Path, chosen: Any, resume: bool, progress: bool, figures: bool,
                started: float) -> SweepResult:
    """:func:`run_sweep` once the lock of ``out`` is held (the state is read under it)."""
    points = spec.points
    store = SweepStore(out, len(points))
    manifest = manifest_of(spec)
    state = store.open(manifest, [p.key for p in points], resume)
    if state.resumed:
        log.info(
            "resuming %s: %d of %d points done%s%s", out, len(state.reused), len(points),
            f", {len(state.retried)} failed point(s) run again" if state.retried else "",
            f", {len(state.invalid)} point file(s) did not verify and are recomputed" if state.invalid else "",
        )
    outcomes: dict[int, dict[str, Any]] = dict(state.reused)
    todo = [p for p in points if p.index not in state.reused]
    interrupted = False
    computed = 0
    size = 1
    if todo:
        tasks = [PointTask(p.index, p.key, spec.job, spec.preset, spec.options, p.design) for p in todo]

        def write(outcome: dict[str, Any]) -> None:
            point = points[outcome["index"]]
            store.write_point(point.index, point.key, point.values_dict, outcome)
            outcomes[point.index] = outcome

        computed, _, interrupted, size = run_on_engine(
            chosen, store, manifest, tasks, size_of=lambda n, w: points_per_task(spec.job, n, w), batch_of=PointBatch.of,
            single=run_point, batched=run_batch, write=write,
            bar=_progress_bar(progress, len(points), len(state.reused), spec.name),
        )
    result = SweepResult(
        spec, out, chosen.name, chosen.description, chosen.workers if todo else 0, outcomes,
        len(state.reused), computed, state.invalid, len(state.retried), time.perf_counter() - started,
        interrupted=interrupted, points_per_task=size,
    )
    if interrupted:
        raise SweepInterrupted(result)
    if not todo:
        store.write_manifest(manifest)
    columns = spec.columns()
    rows = result.rows()
    table = out / TABLE
    atomic_write_text(table, table_csv(columns, rows))
    parquet = _write_parquet(out / PARQUET, columns, rows)
    figure = None
    if figures:
        from comparisons.sweeps.plots import plot_sweep

        figure = plot_sweep(spec, rows, out / FIGURE)
    result = SweepResult(
        spec, out, result.engine, result.engine_description, result.workers, outcomes, result.reused, computed,
        result.invalid, result.retried, time.perf_counter() - started, table, parquet, figure,
        points_per_task=size,
    )
    import json

    atomic_write_text(out / SUMMARY, json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n")
    return result


@contextlib.contextmanager
def sweep_directory_lock(out: Path) -> Iterator[None]:
    """Hold the lock of the sweep directory ``out`` for the whole run, as ``prsa frf``
    holds its ``--out`` (:func:`comparisons.runtime.checkpoints.directory_lock`: the file
    ``out/.prsa-lock``, ``flock``-ed, so a lock left by a dead process is taken over).

    A second run into the same directory (two ``--resume`` runs at once) is refused at
    once with :class:`~comparisons.runtime.checkpoints.DirectoryLockedError` (exit
    status 2) naming the lock, before it reads the directory.  A lock that cannot be
    taken is one line too: a ``.prsa-lock`` that is no regular file (a directory) is
    refused by the lock helper (exit 2; :class:`SweepSpecError` naming ``--out`` should
    the OS report it as ``IsADirectoryError``), another OS error is
    :class:`~comparisons.runtime.errors.RunFailed` (exit 3).  A directory that this call created is removed again when the run
    fails before it wrote anything (a refused spec or engine leaves nothing).
    """
    from comparisons.runtime.checkpoints import LOCK_NAME, DirectoryLockedError, directory_lock
    from comparisons.runtime.errors import RunFailed

    lock_path = out / LOCK_NAME
    created = not out.exists()
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(directory_lock(out, LOCK_NAME, "--out"))
        except DirectoryLockedError as exc:
            text = str(exc)
            raise DirectoryLockedError(text if LOCK_NAME in text else f"{text} (lock {lock_path})") from None
        except IsADirectoryError:
            raise SweepSpecError("--out", f"--out {out}: the lock file {lock_path} is a directory; remove it or choose "
                                 "another --out DIR", "a directory whose .prsa-lock is a file (or absent)") from None
        except OSError as exc:
            raise RunFailed(f"cannot lock --out {out} ({lock_path}): {exc.strerror or exc}") from None
        try:
            yield
        except BaseException:
            if created and not (out / MANIFEST).exists():
                stack.close()  # release the lock, then remove what this run created
                with contextlib.suppress(OSError):
                    lock_path.unlink()
                    out.rmdir()
            raise


def run_on_engine(
    chosen: Any,
    store: SweepStore,
    manifest: dict[str, Any],
    tasks: list[Any],
    *,
    size_of: Callable[[int, int], int],
    batch_of: Callable[[list[Any]], Any],
    single: Callable[[Any], dict[str, Any]],
    batched: Callable[[Any], dict[str, Any]],
    write: Callable[[dict[str, Any]], None],
    bar: Any = None,
    noun: str = "point",
) -> tuple[int, int, bool, int]:
    """Run ``tasks`` on the engine ``chosen``, saving every outcome as it returns
    (``write(outcome)``); the one loop of ``prsa sweep`` and ``prsa tolerance``.

    The manifest is written only once the engine has started (a refused spec or an engine
    that fails to start leaves nothing).  Sub-second tasks travel ``size_of(tasks,
    workers)`` to an engine task (:class:`PointBatch`-like ``batch_of``); the serial engine
    runs them one by one.  An interrupt (KeyboardInterrupt) stops the engine and keeps what
    was saved.  Returns ``(computed, failed, interrupted, tasks per engine task)``.
    """
    computed = failed = 0
    interrupted = False
    size = 1
    try:
        chosen.start()
        store.write_manifest(manifest)
        size = 1 if chosen.name == "serial" else size_of(len(tasks), chosen.workers)
        units: list[Any] = tasks if size == 1 else [batch_of(tasks[k : k + size]) for k in range(0, len(tasks), size)]
        batches = {unit.index: unit for unit in units} if size > 1 else {}
        log.info("running %d %s(s) %s%s", len(tasks), noun, chosen.description, f", {size} per task" if size > 1 else "")
        for returned in chosen.run(batched if size > 1 else single, units):
            for outcome in _point_outcomes(returned, batches):
                write(outcome)
                computed += 1
                failed += outcome["status"] == "failed"
                if bar is not None:
                    bar.set_postfix(done=computed - failed, failed=failed, refresh=False)
                    bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
        with _signals_ignored():
            chosen.close(interrupted=interrupted)
    return computed, failed, interrupted, size


def _point_outcomes(returned: dict[str, Any], batches: dict[int, Any]) -> list[dict[str, Any]]:
    """The point outcomes in what an engine returned: one point, a batch's points, or
    (when the engine lost a whole batch: dead workers, cancelled) every point of the
    batch as failed with the engine's error."""
    if "batch" in returned:
        return list(returned["batch"])
    batch = batches.get(returned["index"])
    if batch is None:
        return [returned]
    return [failed_outcome(task, returned["error"]) for task in batch.tasks]


def _progress_bar(enabled: bool, total: int, initial: int, name: str) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="point", desc=f"sweep {name}", smoothing=0.1, dynamic_ncols=True)


@contextlib.contextmanager
def _signals_ignored() -> Iterator[None]:
    """Let the engine shut down without a second Ctrl-C cutting it short (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt like SIGINT (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
