"""Time-domain FRF runs of the Exudyn model: amplitude sets, checkpoints, resume, parallel.

One run (``prsa frf``) analyses the first two modes of a preset -- f1, the lowest
elastic mode (the swing), and f2, the lowest axial mode -- at several force
amplitudes, sweeping up and down through a band around each mode:

1. **Plan** (:func:`plan_run`): the linear FE model of the preset (roller form,
   same fidelity and damping as the Exudyn model) gives f1, f2, their modal
   damping and whether a mode is lateral or axial.  Per mode: the band
   ``f (1 -+ band_fraction)``, the sweep rate ``rate_factor * 2 (zeta f)^2``
   (:func:`comparisons.frf.excitation.sweep_rate_limit_hz_per_s`), a free-decay tail
   of ``tail_time_constants`` time constants, and the time step
   ``h = omega_h / (2 pi f_high)`` (``omega_h = 0.15``: period error of the
   generalised-alpha scheme 0.19 % at the top of the band, docs/performance.md).
2. **Simulate** (:func:`run_job`, one process per amplitude and mode): build the
   Exudyn model with the mode's actuation (lateral at the screw end for the
   swing, axial for the axial mode, unless a direction is given), solve the
   preload, run the up and down sweeps from the preloaded state.
3. **Process** each sweep: the FFT ratio FRF of the mode's response channel
   (lateral x for the swing, axial z for the axial mode) with LSCF / single-mode
   fit identification (natural frequency and damping), the tracking-filter
   envelope (peak frequency and first-harmonic response amplitude: the
   backbone), contact loss (any thread contact force reaching 0) with its onset.
4. **Save** each finished amplitude at once (``mode<m>_<A>N.json`` and the time
   records ``mode<m>_<A>N.npz``), so an interrupted run keeps its results and
   ``resume=True`` goes on with the missing ones.

Default amplitudes (none given): per mode, ``AMPLITUDE_FRACTIONS`` (0.05, 0.4,
1.0) of the linear estimate of the force at which the first thread contact opens
(:func:`mbs_models.contact_loss.contact_loss_force_n`): a linear level, a clearly
nonlinear one, and the onset of contact loss.  The two modes need very different
forces (about 6 N laterally for the swing, 300 N axially for the axial mode of the
calibrated preset), so one list for both would leave one of them linear or
drive the other far into impacts.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import logging
import multiprocessing
import os
import sys
import threading
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from comparisons.frf.identification import MAX_DAMPING_RATIO
from comparisons.frf.jobs import JUMP_CAVEAT, _steps, job_key, job_tag, run_job
from comparisons.frf.nonlinear import detect_jump
from comparisons.frf.results import (
    JobResult,
    SweepResult,
    sweeps_of,
)
from comparisons.frf.spec import (
    BandPlan,
    FRFRunSpec,
    LinearFacts,
    check_plans,
    model_options,
    plan_run,
)
from comparisons.runtime.checkpoints import (
    atomic_write_text,
    directory_lock,
    read_checkpoint,
)
from comparisons.runtime.workers import init_worker, terminate
from mbs_models import interrupts
from mbs_models.linear import build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.design_files import design_to_toml
from mbs_models.presets import STUDY_EXPERIMENT_HZ, STUDY_MODEL_HZ, get_preset

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class JobFailure:
    """A job that raised (in its worker) instead of returning a result."""

    mode: int
    amplitude_n: float
    message: str


@dataclass(frozen=True, eq=False)
class FRFRunResult:
    """All jobs (mode x amplitude) of one run.

    Attributes
    ----------
    jobs : tuple of JobResult
        Finished jobs (complete or stopped early; see ``missing``), in plan order.
    missing : tuple of (mode, amplitude)
        Jobs without a complete result (failed, stopped early, or not run because
        the run was interrupted); ``--resume`` reruns them.
    failures : tuple of JobFailure
    interrupted : bool
        The run was stopped by the user (SIGINT/SIGTERM); finished jobs are kept.
    reused : int
        Jobs taken from verified checkpoints (``resume``).
    """

    spec: FRFRunSpec
    plans: tuple[BandPlan, ...]
    facts: LinearFacts
    jobs: tuple[JobResult, ...]
    missing: tuple[tuple[int, float], ...]
    wall_s: float
    workers: int
    failures: tuple[JobFailure, ...] = ()
    interrupted: bool = False
    reused: int = 0
    rejected_checkpoints: tuple[str, ...] = ()

    @property
    def linear_hz(self) -> list[float]:
        """Linear FE frequencies of the analysed modes (mode 1, mode 2)."""
        return [p.linear_hz for p in self.plans]

    def sweeps(self, mode: int | None = None) -> list[SweepResult]:
        """The sweeps, with the caveat of a detected jump added to those of its amplitude."""
        jumped = {(j["mode"], j["amplitude_n"]) for j in self.jumps() if j["detected"]}
        out = []
        for s in sweeps_of(self.jobs, mode):
            if (s.mode, s.amplitude_n) in jumped and JUMP_CAVEAT not in s.caveats:
                s = replace(s, caveats=s.caveats + (JUMP_CAVEAT,))
            out.append(s)
        return out

    def peaks(self) -> list[dict[str, Any]]:
        return [s.peak_row() for s in self.sweeps()]

    def jumps(self) -> list[dict[str, Any]]:
        """Up/down comparison per mode and amplitude (sweeps only).

        The up/down split at the mode's smallest amplitude is the baseline (a
        finite sweep rate parts the peaks even for a linear system); a jump is a
        split beyond it (:func:`comparisons.frf.nonlinear.detect_jump`).
        """
        out = []
        for plan in self.plans:
            pairs = []
            for job in sorted((j for j in self.jobs if j.mode == plan.mode), key=lambda j: j.amplitude_n):
                by_dir = {s.direction: s for s in job.sweeps}
                up, down = by_dir.get("up"), by_dir.get("down")
                if up and down and up.envelope is not None and down.envelope is not None:
                    pairs.append((job.amplitude_n, up.envelope, down.envelope))
            if not pairs:
                continue
            baseline = detect_jump(pairs[0][1], pairs[0][2]).peak_shift
            for k, (amplitude, up, down) in enumerate(pairs):
                report = detect_jump(up, down, baseline_shift=baseline if k else 0.0)
                out.append(
                    {"amplitude_n": amplitude, "mode": plan.mode, **report.to_dict(), "detected": bool(k and report.detected)}
                )
        return out

    def problems(self) -> list[str]:
        """Why this run is not a complete, valid result (empty if it is): failed,
        aborted or result-less sweeps, jobs not run, an interrupt."""
        out = [f"mode {f.mode} at {_amplitude_text(f.amplitude_n)} N failed: {f.message}" for f in self.failures]
        for sweep in self.sweeps():
            if sweep.status in ("aborted", "no result"):
                what = f"aborted at t = {sweep.stopped_at_s:.4g} s: {sweep.message}" if sweep.status == "aborted" else (
                    "completed without an FRF or a peak (record too short?)")
                out.append(f"mode {sweep.mode} at {_amplitude_text(sweep.amplitude_n)} N {sweep.direction}: {what}")
        if self.interrupted:
            out.append("interrupted")
        return out

    @property
    def ok(self) -> bool:
        """Every job ran and every sweep gave a result (``prsa frf`` exits 0)."""
        return not self.problems() and not self.missing

    def contact_loss_onset_n(self) -> dict[str, float | None]:
        """Smallest amplitude with contact loss, per mode."""
        out: dict[str, float | None] = {}
        for plan in self.plans:
            lost = [s.amplitude_n for s in self.sweeps(plan.mode) if s.contact_loss]
            out[str(plan.mode)] = min(lost) if lost else None
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa frf --json`` (public keys: linear_hz, peaks)."""
        return {
            "linear_hz": self.linear_hz,
            "preset": self.spec.preset,
            "fitted_parameters": get_preset(self.spec.preset).fitted_parameters(),
            "peaks": self.peaks(),
            "jumps": self.jumps(),
            "contact_loss_onset_n": self.contact_loss_onset_n(),
            "contact_loss_estimate_n": {str(p.mode): p.contact_loss_force_n for p in self.plans},
            "exudyn_linear_hz": list(self.jobs[0].exudyn_linear_hz) if self.jobs else None,
            **({"static_state": self.jobs[0].static_state} if self.jobs and self.jobs[0].static_state else {}),
            "linear_modes_hz": list(self.facts.modes_hz),
            "linear_labels": list(self.facts.labels),
            "linear_damping_ratios": [p.damping_ratio for p in self.plans],
            "bands": [asdict(p) for p in self.plans],
            "study_model_hz": list(STUDY_MODEL_HZ),
            "study_experiment_hz": list(STUDY_EXPERIMENT_HZ),
            "spec": self.spec.to_dict(),
            "missing": [{"mode": m, "amplitude_n": a} for m, a in self.missing],
            "failures": [{"mode": f.mode, "amplitude_n": f.amplitude_n, "message": f.message} for f in self.failures],
            "interrupted": self.interrupted,
            "status": "ok" if self.ok else ("interrupted" if self.interrupted else "failed"),
            "problems": self.problems(),
            "reused_checkpoints": self.reused,
            "rejected_checkpoints": list(self.rejected_checkpoints),
            "wall_s": self.wall_s,
            "workers": self.workers,
        }

    def to_text(self) -> str:
        lines = [
            f"PRSA nonlinear FRF run: preset {self.spec.preset}, method {self.spec.method}, "
            f"{len(self.jobs)} job(s) on {self.workers} process(es), {self.wall_s:.0f} s",
        ]
        state = self.jobs[0].static_state if self.jobs else None
        if state:
            lines.append(f"  static state with the errors (Exudyn, axial load held): contact forces "
                         f"{state['min_contact_force_n']:.4g}-{state['max_contact_force_n']:.4g} N (nominal "
                         f"{state['nominal_min_contact_force_n']:.4g}-{state['nominal_max_contact_force_n']:.4g} N), "
                         f"{state['open_contacts']} of {state['contacts']} contacts open")
        for job in self.jobs:
            if job.static_state and job.static_state.get("band_note"):
                lines.append(f"  warning: mode {job.mode}: {job.static_state['band_note']}")
        skipped = [(f, l, z) for f, l, z in zip(self.facts.modes_hz, self.facts.labels, self.facts.damping_ratios)
                   if self.plans and f < self.plans[0].linear_hz and z >= MAX_DAMPING_RATIO]
        if skipped:
            lines.append("  skipped, damped beyond zeta = 0.3 (no resonance to identify): "
                         + ", ".join(f"{f:.3g} Hz {l} (zeta {z:.3g})" for f, l, z in skipped))
        for p in self.plans:
            lines.append(
                f"  mode {p.mode}: {p.label}, linear {p.linear_hz:.2f} Hz, zeta {p.damping_ratio:.4f}, band "
                f"{p.low_hz:.1f}-{p.high_hz:.1f} Hz, force {tuple(round(x, 3) for x in p.force_direction)} at "
                f"z = {1e3 * self.spec.force_z_m:g} mm, contact loss expected from {p.contact_loss_force_n:.3g} N (linear estimate)"
            )
        lines += [
            "",
            f"  {'mode':>4} {'F [N]':>8} {'dir':>4} {'f_id [Hz]':>10} {'zeta':>7} {'f_peak [Hz]':>11} {'A [µm]':>9}  contact loss",
        ]

        def num(x: Any, fmt: str) -> str:
            return format(x, fmt) if x is not None else "-"

        for p in sorted(self.peaks(), key=lambda q: (q["mode"], q["amplitude_n"], q["direction"] != "up")):
            loss = f"yes, from {p['contact_loss_onset_hz']:.1f} Hz" if p["contact_loss"] and p["contact_loss_onset_hz"] else (
                "yes" if p["contact_loss"] else "no"
            )
            if p["status"] == "aborted":
                loss = ("yes" if p["contact_loss"] else "not known") + f" -- ABORTED: {p['message']}"
            elif p["status"] == "no result":
                loss += " -- NO RESULT (no FRF, no peak)"
            elif p["status"] == "unidentified":
                loss += " (fit failed; peak from the envelope)"
            lines.append(
                f"  {p['mode']:>4} {_amplitude_text(p['amplitude_n']):>8} {p['direction']:>4} {num(p['frequency_hz'], '10.2f')}"
                f" {num(p['damping_ratio'], '7.4f')} {num(p['peak_frequency_hz'], '11.2f')}"
                f" {num(p['response_amplitude_um'], '9.3f')}  {loss}"
            )
        jumps = [j for j in self.jumps() if j["detected"]]
        lines.append("")
        lines.append(
            "  jumps (up and down sweeps part): "
            + (", ".join(f"mode {j['mode']} at {_amplitude_text(j['amplitude_n'])} N" for j in jumps) if jumps else "none")
        )
        onset = self.contact_loss_onset_n()
        aborted = {m: sum(1 for s in self.sweeps(int(m)) if s.status == "aborted") for m in onset}

        def none_text(mode: str) -> str:
            return f"none in the completed sweeps ({aborted[mode]} aborted)" if aborted[mode] else "none in this run"

        lines.append(
            "  contact loss from: "
            + ", ".join(f"mode {m}: {none_text(m) if v is None else f'{_amplitude_text(v)} N'}" for m, v in onset.items())
        )
        for failure in self.failures:
            lines.append(f"  failed: mode {failure.mode} at {_amplitude_text(failure.amplitude_n)} N: {failure.message}")
        for note in self.rejected_checkpoints:
            lines.append(f"  checkpoint not reused: {note}")
        if self.interrupted:
            lines.append("  interrupted: the finished jobs are kept")
        if self.missing:
            lines.append(
                "  incomplete: " + ", ".join(f"mode {m} at {_amplitude_text(a)} N" for m, a in self.missing) + " (see messages; --resume reruns them)"
            )
        if not self.ok:
            lines.append("  RESULT NOT VALID: " + "; ".join(self.problems() or ["jobs missing"]))
        return "\n".join(lines)


def prepare_frf_run(
    design: PRSADesign,
    spec: FRFRunSpec,
    workers: int | None = None,
    allow_long: bool = False,
    command: str = "prsa frf",
) -> tuple[list[BandPlan], LinearFacts, Any]:
    """Plan an FRF run and refuse it before anything is simulated if it cannot give
    a result (:func:`check_plans`) or costs more than the limit
    (:func:`comparisons.frf.cost.check_cost`, unless ``allow_long``).

    Returns the plans, the linear facts and the cost estimate
    (:class:`comparisons.frf.cost.RunCost`); pass ``planned=(plans, facts)`` to
    :func:`run_frf`.
    """
    from comparisons.frf.cost import check_cost, frf_run_cost

    plans, facts = plan_run(design, spec)
    check_plans(plans, spec)
    cost = frf_run_cost(design, spec, plans, workers)
    check_cost(cost, allow_long, command, hint="narrow --band, give fewer --amplitudes or --direction up")
    return plans, facts, cost


def _amplitude_text(amplitude_n: float) -> str:
    """An amplitude as given (shortest exact form): 1.0000001 N is not shown as 1 N."""
    text = repr(float(amplitude_n))
    return text[:-2] if text.endswith(".0") else text


def run_frf(
    design: PRSADesign,
    spec: FRFRunSpec = FRFRunSpec(),
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: bool = False,
    workers: int | None = None,
    planned: tuple[list[BandPlan], "LinearFacts"] | None = None,
) -> FRFRunResult:
    """Run (or resume) an FRF run; independent (mode, amplitude) jobs run in parallel processes.

    Parameters
    ----------
    design : PRSADesign
    spec : FRFRunSpec
    out_dir : path, optional
        Checkpoint directory; every finished job is written there at once
        (:mod:`comparisons.runtime.checkpoints`).  The directory is locked while the run
        writes into it: a second run into the same directory raises
        :class:`DirectoryLockedError`.
    resume : bool
        Reuse the jobs in ``out_dir`` whose checkpoints verify for exactly this
        spec, design, mode and amplitude; anything else is recomputed and listed
        in ``rejected_checkpoints``.
    progress : bool
        Show a progress bar over all time steps (rate, remaining time); off by default.
    workers : int, optional
        Processes (default: ``min(jobs, cpu_count)``); with one worker the jobs
        run in this process.
    planned : (plans, facts), optional
        The run's plan from :func:`prepare_frf_run` (else planned here).  Runs
        that cannot give a result are refused either way (:func:`check_plans`).

    An interrupt (Ctrl-C, or SIGTERM turned into KeyboardInterrupt by the CLI)
    stops the worker processes within seconds; the finished jobs are returned
    with ``interrupted=True`` (and are on disk).  Worker processes end with their
    parent (Linux: ``PR_SET_PDEATHSIG``), so a killed run leaves none behind.
    """
    started = time.perf_counter()
    plans, facts = planned if planned is not None else plan_run(design, spec)
    check_plans(plans, spec)
    key = spec.key(design)
    path = Path(out_dir) if out_dir is not None else None
    jobs = [(plan, amplitude) for plan in plans for amplitude in plan.amplitudes_n]
    lock = directory_lock(path) if path is not None else contextlib.nullcontext()
    with lock:
        done: dict[tuple[int, float], JobResult] = {}
        rejected: list[str] = []
        if path is not None:
            atomic_write_text(path / "run.json", json.dumps({"spec": spec.to_dict(), "spec_key": key,
                                                             "plans": [asdict(p) for p in plans]}))
            if resume:
                for plan, amplitude in jobs:
                    payload, problem = read_checkpoint(path, job_tag(plan.mode, amplitude), job_key(key, plan.mode, amplitude))
                    if payload is not None:
                        try:
                            job = JobResult.from_dict(payload)
                        except (KeyError, TypeError, ValueError, IndexError) as error:
                            payload, problem = None, f"its result does not parse ({type(error).__name__}: {error})"
                            rejected.append(f"mode {plan.mode} at {_amplitude_text(amplitude)} N: {problem}; recomputed")
                            continue
                        if job.complete:
                            done[(plan.mode, amplitude)] = job
                            continue
                        problem = "stopped early"
                    if problem != "missing":
                        rejected.append(f"mode {plan.mode} at {_amplitude_text(amplitude)} N: {problem}; recomputed")
                        # INFO: the command line prints every rejection as a warning (rejected_checkpoints)
                        logger.info("checkpoint of mode %d at %g N not reused: %s", plan.mode, amplitude, problem)
        todo = [(plan, a) for plan, a in jobs if (plan.mode, a) not in done]
        n_workers = max(1, min(len(todo), workers or os.cpu_count() or 1)) if todo else 0
        total_steps = sum(_steps(plan, spec) for plan, _ in todo) * len(spec.directions)
        results: dict[tuple[int, float], JobResult] = dict(done)
        failures: list[JobFailure] = []
        interrupted = False
        if todo:
            out = None if path is None else str(path)
            runner = _run_in_process if n_workers == 1 else _run_in_pool
            interrupted = runner(design_to_toml(design), spec, todo, out, n_workers, total_steps, progress, results, failures)
    ordered = tuple(results[(p.mode, a)] for p, a in jobs if (p.mode, a) in results)
    missing = tuple((p.mode, a) for p, a in jobs if (p.mode, a) not in results or not results[(p.mode, a)].complete)
    return FRFRunResult(spec, tuple(plans), facts, ordered, missing, time.perf_counter() - started, n_workers,
                        tuple(failures), interrupted, len(done), tuple(rejected))


JobList = list[tuple[BandPlan, float]]


def _run_in_process(
    design_toml: str, spec: FRFRunSpec, todo: JobList, out: str | None, n_workers: int, total_steps: int,
    progress: bool, results: dict[tuple[int, float], JobResult], failures: list[JobFailure],
) -> bool:
    """One worker: the jobs one after another in this process (no child processes,
    so it also runs inside a daemonic worker, e.g. of a Dask cluster).  Returns
    whether it was interrupted."""
    interrupts.clear()
    bar = _progress_bar(total_steps, progress)
    queue = _BarQueue(bar)
    try:
        for plan, amplitude in todo:
            try:
                results[(plan.mode, amplitude)] = run_job(design_toml, spec, plan, amplitude, out, queue)
            except OSError:  # the output cannot be written (full disk): stop, keep what is on disk
                raise
            except Exception as error:  # keep the others; report this one
                if interrupts.requested():  # an interrupt that a solver turned into its own error
                    raise KeyboardInterrupt from None
                failures.append(JobFailure(plan.mode, amplitude, _error_text(error)))
                logger.error("mode %d at %g N failed: %s", plan.mode, amplitude, _error_text(error))
    except KeyboardInterrupt:
        return True
    finally:
        if bar is not None:
            bar.close()
    return False


def _run_in_pool(
    design_toml: str, spec: FRFRunSpec, todo: JobList, out: str | None, n_workers: int, total_steps: int,
    progress: bool, results: dict[tuple[int, float], JobResult], failures: list[JobFailure],
) -> bool:
    """Jobs in a pool of spawned processes that ignore SIGINT and die with their
    parent; an interrupt terminates them.  Returns whether it was interrupted."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    bar_thread, stop = _progress_thread(queue, total_steps, progress)
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=n_workers, mp_context=context, initializer=_init_worker, initargs=(queue,)
    )
    interrupted = False
    try:
        futures = {pool.submit(_pool_job, design_toml, spec, plan, a, out): (plan.mode, a) for plan, a in todo}
        for future in concurrent.futures.as_completed(futures):
            job = futures[future]
            try:
                results[job] = future.result()
            except OSError:  # the output cannot be written (full disk): stop, keep what is on disk
                raise
            except Exception as error:  # keep the others; report this one
                failures.append(JobFailure(job[0], job[1], _error_text(error)))
                logger.error("mode %d at %g N failed: %s", job[0], job[1], _error_text(error))
    except KeyboardInterrupt:
        interrupted = True
        terminate(pool)
    except BaseException:
        terminate(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        stop.set()
        bar_thread.join()
        queue.close()
        queue.join_thread()
    return interrupted


def _error_text(error: BaseException) -> str:
    """``Type: message`` on one line (without the Python stack that Exudyn appends
    to errors in user functions)."""
    from mbs_models.exudyn.simulate import one_line

    return one_line(f"{type(error).__name__}: {error}")


_WORKER_QUEUE: Any = None


def _init_worker(queue: Any) -> None:
    """Worker set-up: progress queue, SIGINT ignored (the parent stops the workers),
    die with the parent (Linux prctl PR_SET_PDEATHSIG), one BLAS thread."""
    global _WORKER_QUEUE
    _WORKER_QUEUE = queue
    init_worker()


def _pool_job(design_toml: str, spec: FRFRunSpec, plan: BandPlan, amplitude_n: float, out_dir: str | None) -> JobResult:
    """:func:`run_job` in a pool worker, reporting progress to the worker's queue."""
    return run_job(design_toml, spec, plan, amplitude_n, out_dir, _WORKER_QUEUE)


class _BarQueue:
    """A queue-like sink that advances a progress bar directly (in-process runs)."""

    def __init__(self, bar: Any) -> None:
        self.bar = bar

    def put(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)


def _progress_bar(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", desc="time steps", smoothing=0.05, file=sys.stderr)


def _progress_thread(queue: Any, total: int, enabled: bool) -> tuple[threading.Thread, threading.Event]:
    stop = threading.Event()

    def consume() -> None:
        bar = _progress_bar(total, enabled)
        while not stop.is_set():
            try:
                n = queue.get(timeout=0.2)
            except Exception:
                continue
            if bar is not None:
                bar.update(n)
        if bar is not None:
            bar.close()

    thread = threading.Thread(target=consume, daemon=True)
    thread.start()
    return thread, stop


def linear_reference(
    design: PRSADesign, spec: FRFRunSpec, plans: Sequence[BandPlan], points: int = 300
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Receptance of the linear FE model for each band (same options, damping, force and response point).

    The force acts on the screw axis at ``spec.force_z_m`` along the band's
    force direction; the response is the lateral x or axial z
    displacement of the axis at the last engaged thread, as in the Exudyn model.
    Solved directly, ``c^T (K - w^2 M + i w C)^-1 b``
    (:func:`mbs_models.receptance.direct_receptance`).
    """
    from mbs_models.receptance import direct_receptance

    model = build_linear_model(design, model_options(spec))
    z_response = float(model.mesh.thread_z_m[-1])
    out = {}
    for plan in plans:
        b = np.asarray(plan.force_direction) @ model.point_map(spec.force_z_m)
        axis = np.array([1.0, 0.0, 0.0]) if plan.channel == "lateral" else np.array([0.0, 0.0, 1.0])
        c = axis @ model.point_map(z_response)
        f = np.linspace(plan.low_hz, plan.high_hz, points)
        out[plan.mode] = (f, direct_receptance(model, f, b, c))
    return out
