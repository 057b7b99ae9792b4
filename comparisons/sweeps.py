"""Design-space sweeps (``prsa sweep``): spec, points, run, result table.

A sweep spec (TOML, docs/sweeps.md) names a job (``stiffness``, ``modes``,
``frf``; :mod:`comparisons.sweep_jobs`), a modelling preset, a base design, and
the swept design parameters with their values, combined as a full grid or as
zipped lists.  :func:`load_sweep_spec` parses and validates it, and builds the
design of every point, before anything runs: bad input raises
:class:`~comparisons.sweep_jobs.SweepSpecError` naming the key and its allowed
range.

:func:`run_sweep` runs the points that are not done yet on an engine
(:mod:`comparisons.sweep_engines`: Dask distributed, a process pool, or
serially), writes every finished point at once as its own file
(:mod:`comparisons.sweep_store`), and at the end the table (``results.csv``, and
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
import itertools
import logging
import math
import signal
import threading
import time
import tomllib
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping

from mbs_models.parameters import (
    RANGES,
    ParameterError,
    PRSADesign,
    design_from_dict,
    design_to_toml,
    load_design,
)
from mbs_models.presets import PRESETS

from .sweep_engines import failed_outcome, make_engine
from .sweep_jobs import (
    JOBS,
    JobKind,
    PointBatch,
    PointTask,
    SweepSpecError,
    get_job,
    options_as_dict,
    points_per_task,
    run_batch,
    run_point,
    value_list,
    with_roller_radius_first,
)
from .sweep_store import MANIFEST_FORMAT, SweepStore, atomic_write_text, canonical_json, sha256_text

log = logging.getLogger(__name__)

Combine = Literal["grid", "zip"]
#: Most points of one sweep.
MAX_POINTS = 100_000
TABLE = "results.csv"
PARQUET = "results.parquet"
FIGURE = "sweep.png"
SUMMARY = "summary.json"
_TOP_KEYS = ("name", "job", "preset", "params", "combine", "design", "sweep")
_INT_FIELDS = {f.name for f in fields(PRSADesign) if f.type in ("int", int)}
_SI_UNITS = {"_m": "m", "_rad": "rad", "_n": "N"}


# -- spec -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepAxis:
    """One swept design parameter.

    Attributes
    ----------
    name : str
        The key in the spec and the table column (``contact_angle_deg``).
    field : str
        The :class:`PRSADesign` field (``contact_angle_rad``).
    values : tuple
        Values in the units of ``name``.
    si_values : tuple
        The same in SI (the field's units).
    """

    name: str
    field: str
    values: tuple[float | int, ...]
    si_values: tuple[float | int, ...]


@dataclass(frozen=True)
class SweepPoint:
    """One point: its index, swept values (spec units), design, and key (fingerprint of what it computes)."""

    index: int
    values: tuple[tuple[str, float | int], ...]
    design: PRSADesign
    key: str

    @property
    def values_dict(self) -> dict[str, float | int]:
        return dict(self.values)

    def describe(self) -> str:
        return ", ".join(f"{k} = {v:g}" for k, v in self.values)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated sweep spec (see the module docstring and docs/sweeps.md).

    Attributes
    ----------
    name : str
        Label (default: the spec file's stem).
    job : str
        Job kind (:data:`comparisons.sweep_jobs.JOBS`).
    preset : str or None
        Modelling preset of the job (None for ``stiffness``).
    options : object
        The job's options (a frozen dataclass of :mod:`comparisons.sweep_jobs`).
    base : PRSADesign
        The base design (``params`` file and ``[design]`` changes applied).
    base_source : str
        Where the base design came from (a path or ``"default"``), for information.
    axes : tuple of SweepAxis
    combine : {"grid", "zip"}
    """

    name: str
    job: str
    preset: str | None
    options: Any
    base: PRSADesign
    base_source: str
    axes: tuple[SweepAxis, ...]
    combine: Combine = "grid"

    @property
    def kind(self) -> JobKind:
        return JOBS[self.job]

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (one entry per axis) or ``(n,)`` for zipped lists."""
        if self.combine == "zip":
            return (len(self.axes[0].values),)
        return tuple(len(a.values) for a in self.axes)

    @property
    def point_count(self) -> int:
        return math.prod(self.shape)

    @cached_property
    def points(self) -> tuple[SweepPoint, ...]:
        """Every point with its design (constructed, hence validated) and key."""
        return tuple(_expand(self))

    @property
    def base_design_sha256(self) -> str:
        return sha256_text(design_to_toml(self.base))

    def columns(self) -> tuple[str, ...]:
        """Columns of the result table."""
        return ("point", *(a.name for a in self.axes), *self.kind.columns(self.options), "warnings", "status", "error")

    def to_dict(self) -> dict[str, Any]:
        """JSON view (the manifest's ``spec``)."""
        return {
            "name": self.name,
            "job": self.job,
            "preset": self.preset,
            "options": options_as_dict(self.options),
            "combine": self.combine,
            "sweep": {a.name: list(a.values) for a in self.axes},
            "base": self.base_source,
            "base_design_sha256": self.base_design_sha256,
        }

    def fingerprint(self) -> str:
        """SHA-256 of what the sweep computes (not its name or where the base design came from)."""
        data = self.to_dict()
        data.pop("name")
        data.pop("base")
        return sha256_text(canonical_json(data))


def load_sweep_spec(path: str | Path, params: str | Path | None = None) -> SweepSpec:
    """Read and validate a sweep spec; build every point's design.

    Parameters
    ----------
    path : path
        The spec (TOML).
    params : path, optional
        A base design file instead of the spec's ``params`` (relative to the
        current directory; the spec's own ``params`` is relative to the spec).

    Raises
    ------
    SweepSpecError
        Naming the key and its allowed range or values.
    """
    path = Path(path)
    if path.is_dir():
        raise SweepSpecError("spec", f"sweep spec {path} is a directory", "a TOML file")
    try:
        if path.stat().st_size > 2**20:
            raise SweepSpecError("spec", f"sweep spec {path} is larger than 1 MiB", "a TOML file up to 1 MiB")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepSpecError("spec", f"sweep spec not found: {path}", "an existing TOML file") from None
    except OSError as exc:
        raise SweepSpecError("spec", f"sweep spec {path} cannot be read ({exc.strerror})", "a readable TOML file") from None
    except UnicodeDecodeError:
        raise SweepSpecError("spec", f"sweep spec {path} is not UTF-8 text", "a UTF-8 TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError("spec", f"{path} is not valid TOML: {exc}", "valid TOML") from None
    return parse_sweep_spec(data, path.parent, path.stem, params)


def parse_sweep_spec(
    data: Mapping[str, Any], base_dir: str | Path = ".", name: str = "sweep", params: str | Path | None = None
) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML mapping (see :func:`load_sweep_spec`)."""
    known = set(_TOP_KEYS) | set(JOBS)
    for key in data:
        if key not in known:
            raise SweepSpecError(key, f"unknown key {key!r} in the sweep spec; known: {', '.join(_TOP_KEYS + tuple(JOBS))}", "a known key")
    if "job" not in data:
        raise SweepSpecError("job", f"the sweep spec needs job = one of {', '.join(JOBS)}", ", ".join(JOBS))
    kind = get_job(data["job"])
    for other in JOBS:
        if other != kind.name and other in data:
            raise SweepSpecError(other, f"[{other}] options given, but job = {kind.name!r}; only [{kind.name}] applies", f"[{kind.name}]")
    label = data.get("name", name)
    if not isinstance(label, str) or not label.strip() or any(c in label for c in "/\\"):
        raise SweepSpecError("name", f"name = {label!r} must be a non-empty string without slashes", "a file-name-like string")
    preset = data.get("preset", kind.default_preset)
    if kind.default_preset is None and "preset" in data:
        raise SweepSpecError("preset", f"preset has no meaning for job = {kind.name!r}; allowed: no preset", "no preset")
    if preset is not None and (not isinstance(preset, str) or preset not in PRESETS):
        raise SweepSpecError("preset", f"preset = {preset!r} is not known; allowed: {', '.join(PRESETS)}", ", ".join(PRESETS))
    combine = data.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise SweepSpecError("combine", f"combine = {combine!r} is not allowed; allowed: 'grid', 'zip'", "'grid', 'zip'")
    base, source = _base_design(data, Path(base_dir), params)
    options = kind.parse_options(data.get(kind.name, {}), preset)
    axes = _axes(data.get("sweep"))
    spec = SweepSpec(label, kind.name, preset, options, base, source, axes, combine)  # type: ignore[arg-type]
    _check_shape(spec)
    spec.points  # build and validate every point's design now
    return spec


def _base_design(data: Mapping[str, Any], base_dir: Path, params: str | Path | None) -> tuple[PRSADesign, str]:
    if params is not None:
        path: Path | None = Path(params)
    elif "params" in data:
        if not isinstance(data["params"], str):
            raise SweepSpecError("params", f"params must be the path of a design file, got {data['params']!r}", "a path")
        path = base_dir / data["params"]
    else:
        path = None
    base = load_design(path) if path is not None else PRSADesign()
    changes = data.get("design", {})
    if not isinstance(changes, Mapping):
        raise SweepSpecError("design", f"[design] must be a table of design parameters, got {changes!r}", "a table")
    if changes:
        try:
            base = design_from_dict(dict(changes), base)
        except ParameterError as exc:
            raise SweepSpecError(f"design.{exc.key}", f"[design]: {exc}", exc.allowed) from None
    return base, str(path) if path is not None else "default"


def _field_of(key: str) -> tuple[str, float]:
    """(design field, factor to SI) of a spec key; SweepSpecError for unknown keys."""
    if key in RANGES:
        return key, 1.0
    if key.endswith("_deg") and key[:-4] + "_rad" in RANGES:
        return key[:-4] + "_rad", math.pi / 180.0
    if key.endswith("_mm") and key[:-3] + "_m" in RANGES:
        return key[:-3] + "_m", 1e-3
    names = sorted(
        k[:-4] + "_deg" if k.endswith("_rad") else k[:-2] + "_mm" if k.endswith("_m") else k for k in RANGES
    )
    raise SweepSpecError(
        f"sweep.{key}",
        f"unknown design parameter sweep.{key!r}; allowed: {', '.join(names)} (or their SI names)",
        "a design parameter",
    )


def _range_text(key: str, field_name: str) -> str:
    allowed = RANGES[field_name]
    if key != field_name or allowed.scale == 1.0:
        return allowed.text()  # alias keys are in the range's display unit (deg, mm)
    unit = next((u for suffix, u in _SI_UNITS.items() if key.endswith(suffix)), "")
    lo, hi = "(" if allowed.low_open else "[", ")" if allowed.high_open else "]"
    return f"{lo}{allowed.low:.6g}, {allowed.high:.6g}{hi} {unit}".rstrip()


def _axes(raw: Any) -> tuple[SweepAxis, ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise SweepSpecError("sweep", "the sweep spec needs a [sweep] table with at least one design parameter", "a table of lists or ranges")
    axes = []
    seen: dict[str, str] = {}
    for key, spec in raw.items():
        field_name, factor = _field_of(key)
        if field_name in seen:
            raise SweepSpecError(f"sweep.{key}", f"sweep.{key} and sweep.{seen[field_name]} are the same parameter", "one of them")
        seen[field_name] = key
        values = value_list(f"sweep.{key}", spec)
        allowed = RANGES[field_name]
        checked = []
        for value in values:
            if field_name in _INT_FIELDS:
                if value != round(value):
                    raise SweepSpecError(f"sweep.{key}", f"sweep.{key} = {value!r} must be an integer; allowed integers {_range_text(key, field_name)}", _range_text(key, field_name))
                value = int(round(value))
            if not allowed.contains(value * factor):
                text = _range_text(key, field_name)
                raise SweepSpecError(f"sweep.{key}", f"sweep.{key} = {value:g} is out of range; allowed {text}", text)
            checked.append(value)
        si = tuple(v * factor if factor != 1.0 else v for v in checked)
        axes.append(SweepAxis(key, field_name, tuple(checked), si))
    return tuple(axes)


def _check_shape(spec: SweepSpec) -> None:
    if spec.combine == "zip":
        lengths = {a.name: len(a.values) for a in spec.axes}
        first = spec.axes[0]
        for axis in spec.axes[1:]:
            if len(axis.values) != len(first.values):
                raise SweepSpecError(
                    f"sweep.{axis.name}",
                    f"sweep.{axis.name} has {len(axis.values)} values but sweep.{first.name} has {len(first.values)}; "
                    f"combine = 'zip' needs lists of one length (got {lengths})",
                    f"{len(first.values)} values",
                )
    if spec.point_count > MAX_POINTS:
        raise SweepSpecError("sweep", f"the sweep has {spec.point_count} points, out of range; allowed [1, {MAX_POINTS}] points", f"[1, {MAX_POINTS}]")


def _expand(spec: SweepSpec) -> Iterator[SweepPoint]:
    names = [a.name for a in spec.axes]
    if spec.combine == "zip":
        combos: Any = zip(*(zip(a.values, a.si_values) for a in spec.axes))
    else:
        combos = itertools.product(*(tuple(zip(a.values, a.si_values)) for a in spec.axes))
    job = canonical_json({"job": spec.job, "preset": spec.preset, "options": options_as_dict(spec.options)})
    for index, combo in enumerate(combos):
        values = tuple((name, v) for name, (v, _) in zip(names, combo))
        changes = {axis.field: si for axis, (_, si) in zip(spec.axes, combo)}
        try:
            design = with_roller_radius_first(spec.base, changes)
        except ParameterError as exc:
            described = ", ".join(f"{k} = {v:g}" for k, v in values)
            raise SweepSpecError(exc.key, f"point {index} ({described}): {exc}", exc.allowed) from None
        yield SweepPoint(index, values, design, sha256_text(job + design_to_toml(design))[:16])


def default_out_dir(spec: SweepSpec) -> Path:
    """``sweeps/<name>``: where a sweep goes without ``--out``."""
    return Path("sweeps") / spec.name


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
        Points per engine task (:func:`comparisons.sweep_jobs.points_per_task`; 1 serially).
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

    def rows(self) -> list[dict[str, Any]]:
        """One row per point (in index order): swept values, results, warnings, status, error."""
        return table_rows(self.spec, self.outcomes)

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa sweep --json`` (public keys: points, done, failed, table, engine, workers)."""
        return {
            "points": self.points,
            "done": self.done,
            "failed": self.failed,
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


# -- run --------------------------------------------------------------------------------
def manifest_of(spec: SweepSpec) -> dict[str, Any]:
    """The manifest of a sweep directory: spec, its fingerprint, the base design, every point."""
    return {
        "format": MANIFEST_FORMAT,
        "spec_sha256": spec.fingerprint(),
        "spec": spec.to_dict(),
        "base_design_toml": design_to_toml(spec.base),
        "points": [{"index": p.index, "key": p.key, "values": p.values_dict} for p in spec.points],
    }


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
        See :mod:`comparisons.sweep_engines` (``auto`` honours ``PRSA_SWEEP_ENGINE``).
    progress : bool
        Progress bar over the points (done, failed, rate, remaining time).
    figures : bool
        Write ``sweep.png`` (lines for one swept parameter, heat maps for two).

    Raises
    ------
    SweepSpecError
        Refused directory or changed spec on resume (before anything runs).
    comparisons.sweep_engines.EngineError
        No usable engine (before anything runs).
    SweepInterrupted
        On SIGINT (KeyboardInterrupt) or, inside :func:`sigterm_as_interrupt`,
        SIGTERM: the workers are stopped and what finished is kept.
    """
    started = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else default_out_dir(spec)
    points = spec.points
    chosen = make_engine(engine, scheduler, workers)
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
    computed = failed = 0
    size = 1
    if todo:
        tasks = [PointTask(p.index, p.key, spec.job, spec.preset, spec.options, p.design) for p in todo]
        bar = None
        try:
            chosen.start()
            store.write_manifest(manifest)  # only now: a refused spec or an engine that fails to start leaves nothing
            # sub-second points share an engine task (points_per_task); in this process, no engine cost to share
            size = 1 if chosen.name == "serial" else points_per_task(spec.job, len(tasks), chosen.workers)
            units: list[Any] = tasks if size == 1 else [PointBatch.of(tasks[k : k + size]) for k in range(0, len(tasks), size)]
            batches = {unit.index: unit for unit in units} if size > 1 else {}
            log.info("running %d point(s) %s%s", len(todo), chosen.description,
                     f", {size} per task" if size > 1 else "")
            bar = _progress_bar(progress, len(points), len(state.reused), spec.name)
            for returned in chosen.run(run_batch if size > 1 else run_point, units):
                for outcome in _point_outcomes(returned, batches):
                    point = points[outcome["index"]]
                    store.write_point(point.index, point.key, point.values_dict, outcome)
                    outcomes[point.index] = outcome
                    computed += 1
                    failed += outcome["status"] == "failed"
                    if bar is not None:
                        bar.set_postfix(done=len(outcomes) - failed, failed=failed, refresh=False)
                        bar.update(1)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if bar is not None:
                bar.close()
            with _signals_ignored():
                chosen.close(interrupted=interrupted)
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
        from .sweep_plots import plot_sweep

        figure = plot_sweep(spec, rows, out / FIGURE)
    result = SweepResult(
        spec, out, result.engine, result.engine_description, result.workers, outcomes, result.reused, computed,
        result.invalid, result.retried, time.perf_counter() - started, table, parquet, figure,
        points_per_task=size,
    )
    import json

    atomic_write_text(out / SUMMARY, json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n")
    return result


def _point_outcomes(returned: dict[str, Any], batches: dict[int, PointBatch]) -> list[dict[str, Any]]:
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
