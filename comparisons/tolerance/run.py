"""The run of a tolerance study (``prsa tolerance``): samples on the sweep engine, the table,
the percentiles and the figures.

:func:`run_tolerance` runs the samples that are not done yet on an engine of
:mod:`comparisons.sweeps.engines` (Dask ``LocalCluster`` or a cluster, a process pool,
serially), writes every finished sample at once as its own file in the sweep store
(:class:`comparisons.sweeps.store.SweepStore`: verified on ``--resume``, recomputed when it
does not verify), and at the end

* ``samples.csv``: a row per sample (index order): the sampled errors, the results,
  ``status`` and ``error``; no timings, so the same seed gives the same bytes on any
  engine and number of workers;
* ``summary.json``: the study, the percentiles P5 / P50 / P95 (and mean, min, max) of every
  result over the samples that are done, the nominal design's values (no sampled errors),
  the worst sample (largest contact pressure) and the failures;
* ``histograms.png`` and ``worst_sample.png`` (:mod:`comparisons.tolerance.plots`).
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from comparisons.runtime.checkpoints import atomic_write_text
from comparisons.sweeps.engines import make_engine
from comparisons.sweeps.jobs import SweepSpecError
from comparisons.sweeps.run import run_on_engine, sweep_directory_lock, table_csv
from comparisons.sweeps.store import SweepStore
from comparisons.tolerance.jobs import (
    SampleBatch,
    SampleTask,
    compute,
    run_sample,
    run_sample_batch,
    samples_per_task,
)
from comparisons.tolerance.spec import ToleranceSpec, ToleranceSpecError

log = logging.getLogger(__name__)

TABLE = "samples.csv"
SUMMARY = "summary.json"
HISTOGRAMS = "histograms.png"
WORST = "worst_sample.png"
#: The percentiles of the summary.
PERCENTILES = (5, 50, 95)
#: The result that picks the worst sample (largest), and its label.
WORST_BY = "max_pressure_mpa"


@dataclass(frozen=True, eq=False)
class ToleranceResult:
    """What a (possibly interrupted) tolerance study produced.

    Attributes
    ----------
    spec : ToleranceSpec
    out_dir : Path
    engine, engine_description : str
    workers : int
    outcomes : dict
        Sample index -> outcome (``status``, ``result``, ``error``), reused or new.
    reused, computed : int
    invalid : tuple of (int, str)
        Sample files that did not verify (recomputed), with the reason.
    wall_s : float
    nominal : dict or None
        The results of the base design without sampled errors.
    table, histograms, worst_figure : Path or None
    interrupted : bool
    samples_per_task : int
    """

    spec: ToleranceSpec
    out_dir: Path
    engine: str
    engine_description: str
    workers: int
    outcomes: dict[int, dict[str, Any]]
    reused: int
    computed: int
    invalid: tuple[tuple[int, str], ...]
    wall_s: float
    nominal: dict[str, Any] | None = None
    table: Path | None = None
    histograms: Path | None = None
    worst_figure: Path | None = None
    interrupted: bool = False
    samples_per_task: int = 1
    figure_notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def done(self) -> int:
        return sum(1 for o in self.outcomes.values() if o["status"] == "done")

    @property
    def failed(self) -> int:
        return sum(1 for o in self.outcomes.values() if o["status"] == "failed")

    def rows(self) -> list[dict[str, Any]]:
        return table_rows(self.spec, self.outcomes)

    def percentiles(self) -> dict[str, dict[str, float | int | None]]:
        return percentiles(self.spec, self.outcomes)

    def worst_sample(self) -> int | None:
        return worst_sample(self.outcomes)

    def failures(self) -> list[dict[str, Any]]:
        return [{"sample": i, "error": o.get("error")} for i, o in sorted(self.outcomes.items()) if o["status"] == "failed"]

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa tolerance --json`` (and ``summary.json``)."""
        failures = self.failures()
        return {
            **self.spec.to_dict(),
            "done": self.done,
            "failed": self.failed,
            "percentiles": self.percentiles(),
            "nominal": self.nominal,
            "worst_sample": self.worst_sample(),
            "worst_by": WORST_BY,
            "failures": failures[:20],
            "failures_not_listed": max(0, len(failures) - 20),
            "table": None if self.table is None else str(self.table),
            "figures": [str(p) for p in (self.histograms, self.worst_figure) if p is not None],
            "out": str(self.out_dir),
            "engine": self.engine,
            "workers": self.workers,
            "samples_per_task": self.samples_per_task,
            "reused": self.reused,
            "computed": self.computed,
            "recomputed_invalid": [{"sample": i, "reason": r} for i, r in self.invalid],
            "interrupted": self.interrupted,
            "wall_s": self.wall_s,
        }

    def to_text(self) -> str:
        s = self.spec
        c = s.tolerance_class
        lines = [
            f"PRSA tolerance study: class {c.name} (ISO 3408-3 grade {c.iso_grade}), {s.samples} samples, seed {s.seed}, "
            f"job {s.job}" + (f", preset {s.preset}" if s.preset else "") + f", axial load {s.axial_load_n:g} N"
            + (f", {s.phasing} phasing" if s.phasing != "off" else ""),
            f"  {self.done} done, {self.failed} failed ({self.reused} reused, {self.computed} computed) "
            f"{self.engine_description or self.engine}, {self.wall_s:.1f} s",
        ]
        if s.base.errors.nonzero_dict():
            lines.append(f"  the design's own errors, kept in every sample: {s.base.errors.nonzero_dict()}")
        table = self.percentiles()
        if table:
            lines += ["", f"  {'quantity':<28}{'P5':>11}{'P50':>11}{'P95':>11}{'nominal':>11}"]
            for column, values in table.items():
                nominal = None if self.nominal is None else self.nominal.get(column)
                lines.append(f"  {column:<28}" + "".join(f"{_cell(values.get(k)):>11}" for k in ("p5", "p50", "p95"))
                             + f"{_cell(nominal):>11}")
        worst = self.worst_sample()
        if worst is not None:
            lines.append(f"  worst sample (largest contact pressure): {worst}")
        if self.table is not None:
            lines.append(f"  table: {self.table}")
        for path in (self.histograms, self.worst_figure):
            if path is not None:
                lines.append(f"  figure: {path}")
        for note in self.figure_notes:
            lines.append(f"  note: {note}")
        failures = self.failures()
        for item in failures[:10]:
            lines.append(f"  sample {item['sample']} failed: {item['error']}")
        if len(failures) > 10:
            lines.append(f"  ... {len(failures) - 10} more failed samples (the table's error column)")
        return "\n".join(lines)


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.5g}"
    return str(value)


class ToleranceInterrupted(Exception):
    """The study was interrupted (SIGINT / SIGTERM); ``result`` holds what is saved."""

    def __init__(self, result: ToleranceResult) -> None:
        super().__init__(f"tolerance study interrupted: {result.done + result.failed} of {result.spec.samples} samples "
                         f"saved in {result.out_dir}")
        self.result = result


# -- table and statistics ---------------------------------------------------------------
def table_rows(spec: ToleranceSpec, outcomes: Mapping[int, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows of ``samples.csv`` for the samples in ``outcomes`` (index order)."""
    results = spec.result_columns()
    rows = []
    for sample in spec.sample_list:
        outcome = outcomes.get(sample.index)
        if outcome is None:
            continue
        result = outcome.get("result") or {}
        row: dict[str, Any] = {"sample": sample.index, **sample.values(spec)}
        for column in results:
            row[column] = result.get(column)
        row["status"] = outcome["status"]
        row["error"] = outcome.get("error") or ""
        rows.append(row)
    return rows


def numeric_columns(spec: ToleranceSpec) -> tuple[str, ...]:
    from comparisons.tolerance.jobs import TEXT_COLUMNS

    return tuple(c for c in spec.result_columns() if c not in TEXT_COLUMNS)


def percentiles(spec: ToleranceSpec, outcomes: Mapping[int, Mapping[str, Any]]) -> dict[str, dict[str, float | int | None]]:
    """P5 / P50 / P95, mean, min, max and count of every numeric result over the done samples."""
    done = [o["result"] for _, o in sorted(outcomes.items()) if o["status"] == "done"]
    out: dict[str, dict[str, float | int | None]] = {}
    for column in numeric_columns(spec):
        values = np.array([r[column] for r in done if r.get(column) is not None], dtype=float)
        if values.size == 0:
            out[column] = {f"p{p}": None for p in PERCENTILES} | {"mean": None, "min": None, "max": None, "count": 0}
            continue
        entry: dict[str, float | int | None] = {f"p{p}": float(np.percentile(values, p)) for p in PERCENTILES}
        entry.update(mean=float(values.mean()), min=float(values.min()), max=float(values.max()), count=int(values.size))
        out[column] = entry
    return out


def worst_sample(outcomes: Mapping[int, Mapping[str, Any]]) -> int | None:
    """The done sample with the largest contact pressure (the lowest index among equals)."""
    best, index = -np.inf, None
    for i, o in sorted(outcomes.items()):
        if o["status"] != "done":
            continue
        value = o["result"].get(WORST_BY)
        if value is not None and value > best:
            best, index = value, i
    return index


def nominal_row(spec: ToleranceSpec) -> dict[str, Any] | None:
    """The job's results of the base design without sampled errors (None if it fails)."""
    from comparisons.sweeps.jobs import json_safe

    task = SampleTask(-1, "nominal", spec.job, spec.preset, spec.base, spec.hbm_modes, spec.hbm_contacts,
                      spec.phasing)
    try:
        return json_safe(compute(task))
    except Exception as exc:  # the nominal value is a reference only
        log.warning("the nominal design's %s job failed: %s", spec.job, exc)
        return None


# -- the run ------------------------------------------------------------------------------
def run_tolerance(
    spec: ToleranceSpec,
    out_dir: str | Path | None = None,
    *,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    engine: str = "auto",
    progress: bool = False,
    figures: bool = True,
) -> ToleranceResult:
    """Run (or resume) a tolerance study; every finished sample is saved at once.

    The engine, the store and the resume rules are the sweep's
    (:func:`comparisons.sweeps.run.run_sweep`): a directory that holds a study is refused
    without ``resume``, one that holds another study (class, seed, samples, job, preset,
    load or base design changed) is refused with ``resume``; every sample file that
    verifies is reused, failed samples and files that do not verify are computed again.

    Raises
    ------
    comparisons.sweeps.jobs.SweepSpecError
        Refused directory (key ``--out`` or ``--resume``), before anything runs.
    comparisons.sweeps.engines.EngineError
        No usable engine, before anything runs.
    comparisons.runtime.checkpoints.DirectoryLockedError
        Another run writes ``out_dir``.
    ToleranceInterrupted
        On SIGINT (or SIGTERM inside :func:`comparisons.sweeps.run.sigterm_as_interrupt`).
    """
    started = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else spec.default_out_dir()
    samples = spec.sample_list
    chosen = make_engine(engine, scheduler, workers)
    store = SweepStore(out, len(samples))
    manifest = spec.manifest()
    # the lock first, then the directory's state (two --resume runs must not both read it)
    with sweep_directory_lock(out):
        try:
            state = store.open(manifest, [s.key for s in samples], resume)
        except SweepSpecError as exc:  # the store's words are a sweep's
            text = str(exc).replace("holds a sweep already", "holds a study already").replace(
                "the spec differs from the sweep in", "the study differs from the one in")
            raise ToleranceSpecError(exc.key, text, exc.allowed) from None
        if state.resumed:
            log.info("resuming %s: %d of %d samples done%s%s", out, len(state.reused), len(samples),
                     f", {len(state.retried)} failed sample(s) run again" if state.retried else "",
                     f", {len(state.invalid)} sample file(s) did not verify and are recomputed" if state.invalid else "")
        outcomes: dict[int, dict[str, Any]] = dict(state.reused)
        todo = [s for s in samples if s.index not in state.reused]
        interrupted = False
        computed = 0
        size = 1
        if todo:
            tasks = [SampleTask(s.index, s.key, spec.job, spec.preset, s.design, spec.hbm_modes, spec.hbm_contacts,
                                spec.phasing)
                     for s in todo]
            bar = None
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=len(samples), initial=len(state.reused), unit="sample", smoothing=0.1,
                           desc=f"tolerance {spec.tolerance_class.name}", dynamic_ncols=True)

            def write(outcome: dict[str, Any]) -> None:
                sample = samples[outcome["index"]]
                store.write_point(sample.index, sample.key, {"sample": sample.index}, outcome)
                outcomes[sample.index] = outcome

            computed, _, interrupted, size = run_on_engine(
                chosen, store, manifest, tasks, size_of=lambda n, w: samples_per_task(spec.job, n, w),
                batch_of=SampleBatch.of, single=run_sample, batched=run_sample_batch, write=write, bar=bar,
                noun="sample",
            )
        partial = ToleranceResult(spec, out, chosen.name, chosen.description, chosen.workers if todo else 0, outcomes,
                                  len(state.reused), computed, state.invalid, time.perf_counter() - started,
                                  interrupted=interrupted, samples_per_task=size)
        if interrupted:
            raise ToleranceInterrupted(partial)
        if not todo:
            store.write_manifest(manifest)
        table = out / TABLE
        atomic_write_text(table, table_csv(spec.columns(), partial.rows()))
        nominal = nominal_row(spec)
        histograms = worst_figure = None
        notes: list[str] = []
        if figures and partial.done:
            from comparisons.tolerance.plots import plot_histograms, plot_worst_sample

            histograms = plot_histograms(spec, outcomes, nominal, out / HISTOGRAMS)
            worst = worst_sample(outcomes)
            if worst is not None:
                worst_figure, note = plot_worst_sample(spec, worst, out / WORST)
                if note:
                    notes.append(note)
        result = ToleranceResult(spec, out, chosen.name, chosen.description, partial.workers, outcomes, partial.reused,
                                 computed, state.invalid, time.perf_counter() - started, nominal, table, histograms,
                                 worst_figure, samples_per_task=size, figure_notes=tuple(notes))
        atomic_write_text(out / SUMMARY, json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n")
        return result
