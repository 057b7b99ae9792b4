"""Jobs of a design-space sweep (``prsa sweep``): what is computed at every point.

A job kind turns one design into one row of results.  Each kind is one entry of
:data:`JOBS`: a parser of its options table in the spec (``[modes]``,
``[stiffness]``, ``[frf]``), its result columns, its run function and the
columns the sweep maps show.  Adding a kind is one run function and one :class:`JobKind` entry (the
harmonic-balance job's live in :mod:`comparisons.sweeps.hbm_job`).

:func:`run_point` is the task every engine runs: one point, one BLAS thread,
every exception caught and returned as a failed outcome, so that one bad point
does not stop the sweep.

Values in the options tables use the units of their names (``_n``, ``_hz``);
rows hold the JSON units of the other commands (``_hz``, ``_n_per_um``, ``_mpa``).
"""

from __future__ import annotations

import math
import os
import socket
import time
import traceback
import warnings
from dataclasses import dataclass, fields, replace
from typing import Any, Callable, Mapping

import numpy as np

from mbs_models.parameter_ranges import ParameterError

from mbs_models.parameters import PRSADesign, geometry_inconsistencies
from mbs_models.presets import DEFAULT_PRESET

#: Most values of one list (a swept parameter or the amplitudes of an FRF job).
MAX_VALUES = 10_000


class SweepSpecError(ParameterError):
    """A sweep spec is invalid: names the key (``sweep.contact_angle_deg``) and its allowed range."""


class PointFailed(RuntimeError):
    """A point's job ran but did not complete with a valid result (the point is ``failed``)."""


# -- value lists ----------------------------------------------------------------------
def value_list(key: str, raw: Any) -> tuple[float, ...]:
    """Numbers of a list or of a range table ``{start, stop, num}`` / ``{start, stop, step}``.

    ``num`` values are evenly spaced from ``start`` to ``stop`` inclusive
    (``numpy.linspace``); ``step`` counts from ``start`` towards ``stop`` and keeps
    ``stop`` when it is reached to within 1e-9 of a step.

    Raises
    ------
    SweepSpecError
        Naming ``key``: not a list or range table, empty, longer than
        :data:`MAX_VALUES`, or not numbers.
    """
    allowed = f"a non-empty list of numbers or a table {{start, stop, num}} / {{start, stop, step}}, at most {MAX_VALUES} values"
    if isinstance(raw, Mapping):
        values = _range_values(key, raw)
    elif isinstance(raw, list):
        values = [_number(f"{key}[{i}]", v) for i, v in enumerate(raw)]
    else:
        raise SweepSpecError(key, f"{key} must be a list or a range table, got {raw!r}; allowed {allowed}", allowed)
    if not values:
        raise SweepSpecError(key, f"{key} is empty; allowed {allowed}", allowed)
    if len(values) > MAX_VALUES:
        raise SweepSpecError(key, f"{key} has {len(values)} values, out of range; allowed [1, {MAX_VALUES}] values", f"[1, {MAX_VALUES}] values")
    return tuple(values)


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SweepSpecError(key, f"{key} must be a finite number, got {value!r}", "a finite number")
    return value


def _range_values(key: str, table: Mapping[str, Any]) -> list[float]:
    known = {"start", "stop", "num", "step"}
    unknown = sorted(set(table) - known)
    if unknown:
        raise SweepSpecError(f"{key}.{unknown[0]}", f"unknown key {key}.{unknown[0]!r} in a range table; known: start, stop, num, step", "start, stop, num or step")
    for name in ("start", "stop"):
        if name not in table:
            raise SweepSpecError(f"{key}.{name}", f"range table {key} needs {name!r} (and num or step)", "start, stop and num or step")
    start, stop = _number(f"{key}.start", table["start"]), _number(f"{key}.stop", table["stop"])
    if not math.isfinite(float(stop) - float(start)):  # e.g. -1.7e308 to 1.7e308: the span overflows
        raise SweepSpecError(key, f"range table {key} from start = {start!r} to stop = {stop!r} spans more than the largest float; "
                             "allowed a finite stop - start", "a finite stop - start")
    if ("num" in table) == ("step" in table):
        raise SweepSpecError(key, f"range table {key} needs exactly one of 'num' and 'step'", "num or step")
    if "num" in table:
        num = table["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_VALUES:
            raise SweepSpecError(f"{key}.num", f"{key}.num = {num!r} is out of range; allowed integers [1, {MAX_VALUES}]", f"[1, {MAX_VALUES}]")
        if num == 1 and start != stop:
            raise SweepSpecError(f"{key}.num", f"{key}.num = 1 needs start = stop; allowed integers [2, {MAX_VALUES}] for start != stop", f"[2, {MAX_VALUES}]")
        values = np.linspace(start, stop, num)
        values[0], values[-1] = start, stop
        out = [_plain(v, start, stop) for v in values]
    else:
        step = _number(f"{key}.step", table["step"])
        if step == 0 or (stop - start) * step < 0:
            raise SweepSpecError(f"{key}.step", f"{key}.step = {step!r} does not lead from start = {start!r} to stop = {stop!r}; allowed a non-zero step with the sign of stop - start", "a step towards stop")
        steps = (float(stop) - float(start)) / float(step)  # inf for a step of 5e-324: refused before counting
        if not math.isfinite(steps) or steps + 1 > MAX_VALUES:
            count_text = f"{steps + 1:.3g}" if math.isfinite(steps) else "more than 1e308"
            raise SweepSpecError(key, f"{key} with step = {step!r} has {count_text} values, out of range; allowed [1, {MAX_VALUES}] values",
                                 f"[1, {MAX_VALUES}] values")
        count = math.floor(steps + 1e-9) + 1
        out = [_plain(start + k * step, start, stop) for k in range(count)]
    for i, v in enumerate(out):
        if not math.isfinite(v):
            raise SweepSpecError(key, f"{key}: value {i} of the range is {v!r}; allowed finite values", "finite values")
    return out


def _plain(value: float, start: float, stop: float) -> float:
    """Python number; integers stay integers when the range's ends are integers."""
    value = float(value)
    if isinstance(start, int) and isinstance(stop, int) and value == round(value):
        return int(round(value))
    return float(f"{value:.12g}")  # 30.000000000000004 -> 30.0


def _options_table(job: str, raw: Any, known: set[str]) -> dict[str, Any]:
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise SweepSpecError(job, f"[{job}] must be a table of job options, got {raw!r}", "a table")
    unknown = sorted(set(raw) - known)
    if unknown:
        raise SweepSpecError(f"{job}.{unknown[0]}", f"unknown option {job}.{unknown[0]!r}; known: {', '.join(sorted(known))}", "a known option")
    return dict(raw)


def _choice(key: str, value: Any, allowed: tuple[Any, ...]) -> Any:
    if value not in allowed:
        text = ", ".join(repr(a) for a in allowed)
        raise SweepSpecError(key, f"{key} = {value!r} is not allowed; allowed: {text}", text)
    return value


def _integer(key: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise SweepSpecError(key, f"{key} = {value!r} is out of range; allowed integers [{low}, {high}]", f"[{low}, {high}]")
    return value


def _positive(key: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value > 0 and math.isfinite(value)):
        raise SweepSpecError(key, f"{key} = {value!r} is out of range; allowed (0, inf) {unit}", f"(0, inf) {unit}")
    return float(value)


# -- job kinds ------------------------------------------------------------------------
@dataclass(frozen=True)
class JobKind:
    """One kind of sweep job.

    Attributes
    ----------
    name : str
        The spec's ``job`` value and the name of its options table.
    summary : str
    default_preset : str or None
        Modelling preset when the spec names none; ``None``: the job takes no preset.
    parse_options : callable
        ``(table, preset) -> options`` (a frozen dataclass); raises
        :class:`SweepSpecError` naming ``<job>.<option>``.
    columns : callable
        ``options -> column names`` of the job's results, in table order.
    run : callable
        ``(design, preset, options) -> {column: value}`` (may add ``"warnings"``, a list of str).
    map_columns : callable
        ``options -> columns`` shown in the sweep's figures.
    max_points_per_task : int
        Most points one engine task may carry (:func:`points_per_task`): 1 for jobs
        of seconds or more; more for the sub-second jobs, whose points would
        otherwise spend a large share of their time in the engine's per-task work.
    """

    name: str
    summary: str
    default_preset: str | None
    parse_options: Callable[[Mapping[str, Any], str | None], Any]
    columns: Callable[[Any], tuple[str, ...]]
    run: Callable[[PRSADesign, str | None, Any], dict[str, Any]]
    map_columns: Callable[[Any], tuple[str, ...]]
    max_points_per_task: int = 1


# stiffness ----------------------------------------------------------------------------
@dataclass(frozen=True)
class StiffnessJobOptions:
    """Options of the ``stiffness`` job (``prsa stiffness``): Hertz method and the load."""

    method: str = "exact"
    thread_load_n: float | None = None
    axial_load_n: float | None = None


def _stiffness_options(raw: Mapping[str, Any], preset: str | None) -> StiffnessJobOptions:
    table = _options_table("stiffness", raw, {f.name for f in fields(StiffnessJobOptions)})
    method = _choice("stiffness.method", table.get("method", "exact"), ("exact", "hamrock-brewe"))
    thread = table.get("thread_load_n")
    axial = table.get("axial_load_n")
    if thread is not None and axial is not None:
        raise SweepSpecError("stiffness.thread_load_n", "give stiffness.thread_load_n or stiffness.axial_load_n, not both", "one of them")
    return StiffnessJobOptions(
        method,
        None if thread is None else _positive("stiffness.thread_load_n", thread, "N"),
        None if axial is None else _positive("stiffness.axial_load_n", axial, "N"),
    )


_STIFFNESS_COLUMNS = (
    "thread_normal_load_n",
    "series_tangent_stiffness_n_per_um",
    "axial_stiffness_n_per_um",
    "radial_stiffness_n_per_um",
    "tilting_stiffness_n_m_per_urad",
    "screw_max_pressure_mpa",
    "nut_max_pressure_mpa",
)


def _run_stiffness(design: PRSADesign, preset: str | None, options: StiffnessJobOptions) -> dict[str, Any]:
    from comparisons.studies.stiffness import stiffness_summary

    d = stiffness_summary(design, options.thread_load_n, options.axial_load_n, options.method, with_chain=False).to_dict()  # type: ignore[arg-type]
    a = d["assembly"]
    return {
        "thread_normal_load_n": d["thread_normal_load_n"],
        "series_tangent_stiffness_n_per_um": d["series_tangent_stiffness_n_per_um"],
        "axial_stiffness_n_per_um": a["axial_stiffness_n_per_um"],
        "radial_stiffness_n_per_um": a["radial_stiffness_n_per_um"],
        "tilting_stiffness_n_m_per_urad": a["tilting_stiffness_n_m_per_urad"],
        "screw_max_pressure_mpa": d["screw_side"]["max_pressure_mpa"],
        "nut_max_pressure_mpa": d["nut_side"]["max_pressure_mpa"],
        "warnings": d["warnings"],
    }


# modes --------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModesJobOptions:
    """Options of the ``modes`` job (``prsa modes``): model form and number of modes."""

    form: str | None = None
    count: int = 12


def _modes_options(raw: Mapping[str, Any], preset: str | None) -> ModesJobOptions:
    table = _options_table("modes", raw, {f.name for f in fields(ModesJobOptions)})
    form = table.get("form")
    if form is not None:
        _choice("modes.form", form, ("study", "roller"))
    return ModesJobOptions(form, _integer("modes.count", table.get("count", 12), 2, 400))


def _run_modes(design: PRSADesign, preset: str | None, options: ModesJobOptions) -> dict[str, Any]:
    from comparisons.studies.modes import modes_report
    from comparisons.studies.stiffness import stiffness_summary

    report = modes_report(design, preset or DEFAULT_PRESET, options.form, None, False, options.count)  # type: ignore[arg-type]
    elastic = report.result.elastic
    return {
        "f1_hz": report.f1_hz,
        "f2_hz": report.f2_hz,
        "f1_label": report.result.labels[int(elastic[0])] if elastic.size else None,
        "axial_stiffness_n_per_um": stiffness_summary(design, with_chain=False).axial_stiffness_n_per_m * 1e-6,
    }


# frf ----------------------------------------------------------------------------------
_FRF_KEYS = {
    "amplitudes_n", "band_hz", "method", "direction", "modes", "contacts", "band_fraction", "rate_factor",
    "tail_time_constants", "omega_h", "samples_per_cycle", "stepped_points", "force_z_mm", "damping",
}


def _frf_options(raw: Mapping[str, Any], preset: str | None) -> Any:
    from comparisons.frf.spec import FRFRunSpec
    from comparisons.studies.crosscheck import parse_contacts
    from mbs_models.options import DampingSpec

    table = _options_table("frf", raw, _FRF_KEYS)
    changes: dict[str, Any] = {"preset": preset or "study-calibrated"}
    if "amplitudes_n" in table:
        amplitudes = value_list("frf.amplitudes_n", table.pop("amplitudes_n"))
        for i, a in enumerate(amplitudes):
            _positive(f"frf.amplitudes_n[{i}]", a, "N")
        changes["amplitudes_n"] = tuple(float(a) for a in amplitudes)
    if "band_hz" in table:
        band = table.pop("band_hz")
        if not (isinstance(band, list) and len(band) == 2):
            raise SweepSpecError("frf.band_hz", f"frf.band_hz must be [LOW, HIGH] in Hz, got {band!r}", "[LOW, HIGH] with 0 < LOW < HIGH Hz")
        changes["band_hz"] = (_number("frf.band_hz[0]", band[0]), _number("frf.band_hz[1]", band[1]))
    if "direction" in table:
        direction = _choice("frf.direction", table.pop("direction"), ("up", "down", "both"))
        changes["directions"] = ("up", "down") if direction == "both" else (direction,)
    if "contacts" in table:
        text = table.pop("contacts")
        try:
            changes["lumped_contacts"] = parse_contacts(str(text))
        except ValueError:
            raise SweepSpecError("frf.contacts", f"frf.contacts = {text!r} is not allowed; allowed 'per-thread' or 'lumped:N' with N >= 1", "'per-thread' or 'lumped:N'") from None
    if "force_z_mm" in table:
        changes["force_z_m"] = _number("frf.force_z_mm", table.pop("force_z_mm")) * 1e-3
    if "damping" in table:
        damping = table.pop("damping")
        names = {f.name for f in fields(DampingSpec)}
        if not isinstance(damping, Mapping) or set(damping) - names:
            raise SweepSpecError("frf.damping", f"frf.damping must be a table with keys among {', '.join(sorted(names))}, got {damping!r}", ", ".join(sorted(names)))
        try:
            changes["damping"] = DampingSpec(**{k: float(_number(f"frf.damping.{k}", v)) for k, v in damping.items()})
        except TypeError as exc:
            raise SweepSpecError("frf.damping", f"frf.damping: {exc}", "numbers") from None
    if "modes" in table:
        changes["modes"] = _integer("frf.modes", table.pop("modes"), 1, 2)
    if "stepped_points" in table:
        changes["stepped_points"] = _integer("frf.stepped_points", table.pop("stepped_points"), 3, 100_000)
    if "method" in table:
        changes["method"] = _choice("frf.method", table.pop("method"), ("sweep", "stepped"))
    for key in ("band_fraction", "rate_factor", "tail_time_constants", "omega_h", "samples_per_cycle"):
        if key in table:
            changes[key] = _number(f"frf.{key}", table.pop(key))
    try:
        return FRFRunSpec(**changes)
    except (ValueError, TypeError) as exc:  # FRFRunSpec's messages start with the field name
        message = str(exc)
        field = next((k for k in sorted(_FRF_KEYS, key=len, reverse=True) if message.startswith(k)), None)
        key = f"frf.{field}" if field else "frf"
        raise SweepSpecError(key, f"{key}: {message}", message) from None


def _amplitude_count(spec: Any) -> int:
    from comparisons.frf.spec import AMPLITUDE_FRACTIONS

    return len(spec.amplitudes_n) if spec.amplitudes_n is not None else len(AMPLITUDE_FRACTIONS)


def _frf_columns(spec: Any) -> tuple[str, ...]:
    columns = ["f1_hz", "f2_hz", "axial_stiffness_n_per_um"]
    for mode in range(1, spec.modes + 1):
        for k in range(1, _amplitude_count(spec) + 1):
            columns.append(f"mode{mode}_a{k}_n")
            columns += [f"mode{mode}_a{k}_{d}_peak_hz" for d in spec.directions]
        columns += [f"mode{mode}_peak_shift_hz", f"mode{mode}_peak_shift_pct", f"mode{mode}_contact_loss_n"]
        if len(spec.directions) == 2 and spec.method == "sweep":
            columns.append(f"mode{mode}_jump_n")
    columns.append("complete")
    return tuple(columns)


def _run_frf(design: PRSADesign, preset: str | None, spec: Any) -> dict[str, Any]:
    """One FRF run (every mode and amplitude) in this process (one worker: no child
    processes, so it also runs inside a daemonic Dask worker)."""
    from mbs_models.contact_set_check import contact_set_refusal

    from comparisons.frf.runs import run_frf
    from comparisons.frf.spec import model_options
    from comparisons.studies.stiffness import stiffness_summary

    refusal = contact_set_refusal(design, model_options(spec))  # as prsa frf refuses it (lumped:1)
    if refusal is not None:
        raise PointFailed(refusal)
    result = run_frf(design, spec, None, progress=False, workers=1)
    if not result.ok:  # a point is done only when every job of its run completed with a result
        problems = result.problems() or ["jobs missing"]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise PointFailed(f"{problems[0]}{more}")
    plans, facts, missing = list(result.plans), result.facts, result.missing
    row: dict[str, Any] = {
        "f1_hz": plans[0].linear_hz,
        "f2_hz": plans[1].linear_hz if len(plans) > 1 else _first_axial_hz(facts),
        "axial_stiffness_n_per_um": stiffness_summary(design, with_chain=False).axial_stiffness_n_per_m * 1e-6,
    }
    peaks = result.peaks()
    onset = result.contact_loss_onset_n()
    jumps = result.jumps()
    first = spec.directions[0]
    for plan in plans:
        m = plan.mode
        by_amplitude = {}
        for k, amplitude in enumerate(plan.amplitudes_n, start=1):
            row[f"mode{m}_a{k}_n"] = amplitude
            for d in spec.directions:
                hit = [p for p in peaks if p["mode"] == m and p["amplitude_n"] == amplitude and p["direction"] == d]
                value = hit[0]["peak_frequency_hz"] if hit else None
                row[f"mode{m}_a{k}_{d}_peak_hz"] = value
                if d == first:
                    by_amplitude[amplitude] = value
        low, high = by_amplitude.get(min(plan.amplitudes_n)), by_amplitude.get(max(plan.amplitudes_n))
        shift = None if low is None or high is None else high - low
        row[f"mode{m}_peak_shift_hz"] = shift
        row[f"mode{m}_peak_shift_pct"] = None if shift is None else 100.0 * shift / low
        row[f"mode{m}_contact_loss_n"] = onset.get(str(m))
        if len(spec.directions) == 2 and spec.method == "sweep":
            detected = [j["amplitude_n"] for j in jumps if j["mode"] == m and j["detected"]]
            row[f"mode{m}_jump_n"] = min(detected) if detected else None
    row["complete"] = not missing
    return row


def _first_axial_hz(facts: Any) -> float | None:
    """Lowest axial linear frequency of a run's model (f2 when only mode 1 is analysed)."""
    for f, label in zip(facts.modes_hz, facts.labels):
        if label == "axial":
            return float(f)
    return None


#: Most points per engine task of the sub-second jobs (stiffness, modes).
MAX_POINTS_PER_TASK = 8
#: Batches are sized to give each worker at least this many tasks (load balance).
TASKS_PER_WORKER = 6

#: The job kinds of ``prsa sweep`` by name.
JOBS: dict[str, JobKind] = {
    "stiffness": JobKind(
        "stiffness",
        "Hertz thread-contact and assembly stiffness (prsa stiffness)",
        None,
        _stiffness_options,
        lambda options: _STIFFNESS_COLUMNS,
        _run_stiffness,
        lambda options: ("axial_stiffness_n_per_um", "series_tangent_stiffness_n_per_um"),
        MAX_POINTS_PER_TASK,
    ),
    "modes": JobKind(
        "modes",
        "linear FE modes: f1 (lowest elastic), f2 (lowest axial), Hertz axial stiffness (prsa modes)",
        DEFAULT_PRESET,
        _modes_options,
        lambda options: ("f1_hz", "f2_hz", "f1_label", "axial_stiffness_n_per_um"),
        _run_modes,
        lambda options: ("f1_hz", "f2_hz", "axial_stiffness_n_per_um"),
        MAX_POINTS_PER_TASK,
    ),
    "frf": JobKind(
        "frf",
        "nonlinear time-domain FRFs at several amplitudes, peak shift with amplitude (prsa frf)",
        DEFAULT_PRESET,
        _frf_options,
        _frf_columns,
        _run_frf,
        lambda spec: ("f1_hz", "f2_hz", "axial_stiffness_n_per_um")
        + tuple(f"mode{m}_peak_shift_pct" for m in range(1, spec.modes + 1)),
    ),
    "hbm": JobKind(
        "hbm",
        "harmonic balance per mode: peak, folds, Neimark-Sacker interval, contact-loss force at resonance (prsa hbm)",
        DEFAULT_PRESET,
        lambda raw, preset: _hbm_options(raw, preset),
        lambda options: _hbm_job().columns(options),
        lambda design, preset, options: _hbm_job().run(design, preset, options),
        lambda options: _hbm_job().map_columns(options),
    ),
}


def _hbm_job() -> Any:
    """The ``hbm`` job's module (:mod:`comparisons.sweeps.hbm_job`), imported on first use."""
    from comparisons.sweeps import hbm_job

    return hbm_job


def _hbm_options(raw: Mapping[str, Any], preset: str | None) -> Any:
    try:
        return _hbm_job().parse_options(raw, preset)
    except ParameterError as exc:
        raise SweepSpecError(exc.key, str(exc), exc.allowed) from None


def get_job(name: Any) -> JobKind:
    """Job kind by name; :class:`SweepSpecError` naming ``job`` and the known kinds otherwise."""
    if not isinstance(name, str) or name not in JOBS:
        allowed = ", ".join(JOBS)
        raise SweepSpecError("job", f"job = {name!r} is not a known job; allowed: {allowed}", allowed)
    return JOBS[name]


def options_as_dict(options: Any) -> dict[str, Any]:
    """JSON-ready view of a job's options (for the manifest and its fingerprint)."""
    import json
    from dataclasses import asdict

    return json.loads(json.dumps(asdict(options), default=str))


# -- the task ---------------------------------------------------------------------------
@dataclass(frozen=True)
class PointTask:
    """Everything one point needs; pickled to the engine's workers."""

    index: int
    key: str
    job: str
    preset: str | None
    options: Any
    design: PRSADesign


def run_point(task: PointTask) -> dict[str, Any]:
    """Compute one point: ``{"index", "key", "status", "result", "error", "wall_s", "worker"}``.

    ``status`` is ``"done"`` with ``result`` the job's row values (plus
    ``"warnings"``: geometry and contact-validity messages), or ``"failed"`` with
    ``error`` (``"Type: message"``) and ``traceback``.  BLAS and OpenMP are held
    to one thread, so that a point gives the same numbers on every engine.
    """
    import threadpoolctl

    started = time.perf_counter()
    out: dict[str, Any] = {"index": task.index, "key": task.key, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        with threadpoolctl.threadpool_limits(1), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = dict(JOBS[task.job].run(task.design, task.preset, task.options))
            messages = geometry_inconsistencies(task.design) + list(values.pop("warnings", []))
        values["warnings"] = messages
        out.update(status="done", result=json_safe(values), error=None)
    except Exception as exc:  # a failed point is data: recorded, the sweep goes on
        out.update(status="failed", result=None, error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=-8))
    out["wall_s"] = time.perf_counter() - started
    return out


@dataclass(frozen=True)
class PointBatch:
    """Consecutive points computed by one engine task, one after another.

    ``index`` (the first point's) and ``key`` name the task for the engines.  A
    point of a batch is saved when the batch returns, so an interrupt loses at most
    the batches in flight (each a fraction of a second: only sub-second jobs batch).
    """

    index: int
    key: str
    tasks: tuple[PointTask, ...]

    @classmethod
    def of(cls, tasks: list[PointTask]) -> "PointBatch":
        return cls(tasks[0].index, f"points-{tasks[0].index}-{tasks[-1].index}", tuple(tasks))


def run_batch(batch: PointBatch) -> dict[str, Any]:
    """Every point of a batch (:func:`run_point` each): ``{"index", "key", "batch": [outcome, ...]}``."""
    return {"index": batch.index, "key": batch.key, "batch": [run_point(task) for task in batch.tasks]}


def points_per_task(job: str, points: int, workers: int) -> int:
    """Points per engine task: ``points // (TASKS_PER_WORKER workers)``, within
    ``[1, JOBS[job].max_points_per_task]``.

    A ``modes`` point takes 60–120 ms; the Dask scheduler, client and worker event
    loops spend about 15–20 ms of CPU per task on the same cores (measured on the
    2-core machine, 40 points on 2 workers), so one task per point loses a fifth of
    the machine.  Three points per task there (40 points, 2 workers) cut it to a
    third of that; the batches stay small enough to balance the load.
    """
    most = get_job(job).max_points_per_task
    return max(1, min(most, int(points) // (TASKS_PER_WORKER * max(1, int(workers)))))


def json_safe(value: Any) -> Any:
    """Plain JSON types: numpy scalars to Python, NaN and inf to None, tuples to lists."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def with_roller_radius_first(base: PRSADesign, changes: Mapping[str, Any]) -> PRSADesign:
    """``base`` with SI field ``changes``; a roller radius goes through
    :meth:`PRSADesign.with_roller_radius` first (the nut radius and helix angles
    follow), the other fields after it."""
    changes = dict(changes)
    design = base
    if "roller_radius_m" in changes:
        design = design.with_roller_radius(changes.pop("roller_radius_m"))
    return replace(design, **changes) if changes else design
