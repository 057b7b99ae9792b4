"""The main job (``prsa report``): a self-contained Markdown report with figures and data.

Two steps with typed data between them:

1. :func:`compute_report` runs every part and returns a :class:`ReportData` of
   typed results (stiffness summary, the stiffness chain, modes per preset, parameter
   studies, the Exudyn cross-check, the time-domain FRF run and its linear reference, a
   tolerance study, the actuator with its motor, the Hertz-oscillator verification, the
   predictive preset's harmonic balance at the top force of each mode);
2. :func:`render_report` builds the report section by section from them
   (:mod:`comparisons.report.sections`): every number and every statement about
   the design, mesh, band or amplitudes comes from these results, and every
   figure and data file written is listed.

:func:`write_report` does both into a fresh directory next to ``out_dir`` and
moves it into place at the end, so a report directory never mixes two runs (an
interrupted report leaves the previous one untouched).
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

from mbs_models.parameters import PRSADesign, geometry_inconsistencies

from comparisons.studies.crosscheck import CrossCheck, cross_check
from comparisons.hbm.solve import HBMSpec, run_hbm
from comparisons.hbm.check import CheckSettings, run_check
from comparisons.report.actuator_sections import compute_actuator
from comparisons.report.chain_sections import compute_chain
from comparisons.report.hbm_sections import reading_runs, run_readings
from comparisons.report.predictive_sections import compute_predictive, failed_run
from comparisons.report.quasiperiodic_sections import REPORT_QUASIPERIODIC, compute_quasiperiodic
from comparisons.report.tolerance_sections import compute_tolerance
from comparisons.studies.modes import ModesReport, modes_report
from comparisons.frf.runs import FRFRunResult, linear_reference, run_frf
from comparisons.frf.spec import FRFRunSpec, fitted_spec
from comparisons.studies.stiffness import StiffnessSummary, stiffness_summary
from comparisons.studies.parameter_study import StudyTable, parameter_study

logger = logging.getLogger(__name__)

#: Presets shown side by side in the modes section; the first calibrated reading
#: and the end-support reading bracket the parameter studies.
MODE_PRESETS = ("study", "study-calibrated", "study-calibrated-support")
STUDY_PRESETS = ("study-calibrated", "study-calibrated-support")
STUDY_PARAMETERS = ("contact-angle", "roller-radius")
#: The report's time-domain check of the HB: the highest amplitude of each mode, the
#: shorter point set (3 per branch without folds, 5 with), 24 periods to settle from an HB
#: start, unstable starts for at most 80 periods (the full check: tests/comparisons/test_slow.py).
REPORT_CHECK = CheckSettings(max_unstable_periods=80.0, settle_periods=24.0, few_points=True)


#: Force levels of the report's time-domain sweeps, as fractions of each mode's
#: contact-loss estimate: the nearly linear level (the regression against the linear
#: eigen-model) and the contact-loss level (jumps, contact loss).  The harmonic balance
#: covers every default level (``AMPLITUDE_FRACTIONS``) with stability, and
#: ``prsa frf`` sweeps all of them; leaving the middle level to the HB keeps the report
#: near 3 minutes on 2 cores (README).
REPORT_AMPLITUDE_FRACTIONS = (0.05, 1.0)


def report_spec() -> FRFRunSpec:
    """The time-domain run of the default report (``REPORT_AMPLITUDE_FRACTIONS``)."""
    return replace(FRFRunSpec(), amplitude_fractions=REPORT_AMPLITUDE_FRACTIONS)


def quick_spec() -> FRFRunSpec:
    """The ``--quick`` time-domain run: only the highest default amplitude of each mode
    (the contact-loss estimate), sweeps 3x faster, half the time resolution (omega h =
    0.3) and a shorter free decay; the same model.  The harmonic balance still covers
    every amplitude.  (Its measured error against the full run is in the README.)"""
    return replace(FRFRunSpec(), amplitude_fractions=(1.0,), rate_factor=3.0, omega_h=0.3, tail_time_constants=4.0)


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything a report shows, as typed results of one run."""

    design: PRSADesign
    quick: bool
    geometry_notes: tuple[str, ...]
    stiffness: StiffnessSummary
    modes: dict[str, ModesReport]
    studies: dict[str, tuple[StudyTable, ...]]
    crosscheck: CrossCheck
    frf_spec: FRFRunSpec
    frf: FRFRunResult
    frf_reference: dict[int, Any]
    verification: Any | None
    hbm: Any | None = None
    hbm_check: Any | None = None
    quasiperiodic: Any | None = None
    readings: Any | None = None
    predictive: Any | None = None
    chain: Any | None = None
    tolerance: Any | None = None
    actuator: Any | None = None
    timings_s: dict[str, float] = field(default_factory=dict)


Section = Callable[[], Any]


def compute_report(
    design: PRSADesign,
    quick: bool = False,
    workers: int | None = None,
    progress: bool = False,
    frf_dir: str | Path | None = None,
    check_settings: CheckSettings | None = None,
    quasiperiodic_settings: Any | None = None,
) -> ReportData:
    """Run every part of the report (the progress bar names the running part).

    ``check_settings``: the Exudyn time-domain check of the HB branches at the
    highest amplitude of each mode (None: no check); ``quasiperiodic_settings``: the
    quasi-periodic response where those branches are Neimark–Sacker unstable
    (:mod:`comparisons.report.quasiperiodic_sections`; None: not computed).
    """
    spec = fitted_spec(quick_spec() if quick else report_spec(), design)
    hbm_spec = HBMSpec(preset=spec.preset, lumped_contacts=spec.lumped_contacts)
    parts: list[tuple[str, Section]] = [
        ("contact stiffness", lambda: stiffness_summary(design)),
        ("stiffness chain", lambda: compute_chain(design)),
        ("linear modes", lambda: {p: modes_report(design, p, count=12) for p in MODE_PRESETS}),
        ("parameter studies", lambda: {q: tuple(parameter_study(q, p, design) for p in STUDY_PRESETS) for q in STUDY_PARAMETERS}),
        ("Exudyn cross-check", lambda: cross_check(design, spec.preset, spec.lumped_contacts, user_function="vectorized")),
        # with the background process below, the HB has this process's core; --quick
        # has no background process, so the HB takes every core
        ("harmonic balance", lambda: run_hbm(design, hbm_spec if not quick else replace(
            hbm_spec, workers=workers or os.cpu_count() or 1))),
        ("nonlinear FRFs (time domain)", lambda: run_frf(design, spec, frf_dir, progress=progress, workers=workers)),
    ]
    results: dict[str, Any] = {}
    # one core-bound process beside the main one: the predictive preset's HB (beside the
    # main HB, which has one core here), the compliance readings' HB runs (they need the
    # HB spec, not its result; wanted after the time-domain sweeps), the oscillator's
    # verification, the tolerance study (serial) and the actuator, while the modes,
    # studies, harmonic balance and time-domain sweeps are computed here
    background = None
    if not quick and (workers or os.cpu_count() or 1) > 1:
        background, (predictive_future, readings_future, verification_future, tolerance_future,
                     actuator_future) = _start_in_background(
            (_background_timed, (compute_predictive, design, hbm_spec)), (_background_readings, (design, hbm_spec)),
            (_background_verification, ()), (_background_timed, (compute_tolerance, design)),
            (_background_timed, (compute_actuator, design)))
    if not quick:
        if background is not None:
            parts.append(("compliance readings (HB, in parallel)", lambda: _with_wall_time(
                readings_future, lambda runs: run_readings(design, results["harmonic balance"], runs))))
        else:
            parts.append(("compliance readings (HB)", lambda: run_readings(design, results["harmonic balance"])))
    if check_settings is not None:
        parts.append(("time-domain check of the HB", lambda: run_check(
            design, results["harmonic balance"], check_settings, amplitudes=lambda plan: [max(plan.amplitudes_n)],
            workers=workers or os.cpu_count() or 1)))
    if quasiperiodic_settings is not None:
        parts.append(("quasi-periodic response (time domain)", lambda: compute_quasiperiodic(
            design, results["harmonic balance"], quasiperiodic_settings, workers)))
    if not quick:
        from comparisons.studies.verify import verify_hertz_oscillator

        if background is not None:
            parts.append(("Hertz-oscillator verification (in parallel)", lambda: _with_wall_time(verification_future)))
        else:
            parts.append(("Hertz-oscillator verification", lambda: verify_hertz_oscillator(workers=1)))
    if background is not None:
        parts.append(("tolerance study (in parallel)", lambda: _with_wall_time(tolerance_future)))
        parts.append(("actuator (in parallel)", lambda: _with_wall_time(actuator_future)))
        # a failure of the predictive preset's run is its section's, not the report's
        parts.append(("predictive preset (HB, in parallel)", lambda: _with_wall_time_or(
            predictive_future, lambda exc: failed_run(hbm_spec, exc))))
    else:
        parts.append(("tolerance study", lambda: compute_tolerance(design)))
        parts.append(("actuator", lambda: compute_actuator(design)))
        if not quick:
            parts.append(("predictive preset (HB)", lambda: compute_predictive(design, hbm_spec)))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(parts), desc="report", unit="part")
    timings: dict[str, float] = {}
    try:
        for name, run in parts:
            if bar is not None:
                bar.set_description(f"report: {name}")
            started = time.perf_counter()
            results[name] = run()
            if getattr(results[name], "interrupted", False):  # an interrupted FRF run: stop the report
                raise KeyboardInterrupt
            timings[name] = time.perf_counter() - started
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if background is not None:
            from comparisons.runtime.workers import terminate

            terminate(background)  # done by now, or an interrupt / failure: stop it
    for key, name in (("Hertz-oscillator verification (in parallel)", "Hertz-oscillator verification"),
                      ("compliance readings (HB, in parallel)", "compliance readings (HB)"),
                      ("tolerance study (in parallel)", "tolerance study"), ("actuator (in parallel)", "actuator"),
                      ("predictive preset (HB, in parallel)", "predictive preset (HB)")):
        if key in results:
            results[name], timings[key] = results.pop(key)  # the background task's own wall time
    frf: FRFRunResult = results["nonlinear FRFs (time domain)"]
    return ReportData(
        design=design,
        quick=quick,
        geometry_notes=tuple(geometry_inconsistencies(design)),
        stiffness=results["contact stiffness"],
        modes=results["linear modes"],
        studies=results["parameter studies"],
        crosscheck=results["Exudyn cross-check"],
        frf_spec=spec,
        frf=frf,
        frf_reference=linear_reference(design, spec, frf.plans),
        verification=results.get("Hertz-oscillator verification"),
        hbm=results["harmonic balance"],
        hbm_check=results.get("time-domain check of the HB"),
        quasiperiodic=results.get("quasi-periodic response (time domain)"),
        readings=results.get("compliance readings (HB)"),
        predictive=results.get("predictive preset (HB)"),
        chain=results["stiffness chain"],
        tolerance=results["tolerance study"],
        actuator=results["actuator"],
        timings_s=timings,
    )


def _background_readings(design: PRSADesign, hbm_spec: HBMSpec) -> tuple[Any, float]:
    """The compliance readings' HB runs (:func:`reading_runs`) in a worker process: (runs, wall time)."""
    started = time.perf_counter()
    runs = reading_runs(design, hbm_spec)
    return runs, time.perf_counter() - started


def _background_timed(function: Callable[..., Any], *args: Any) -> tuple[Any, float]:
    """``function(*args)`` in a worker process: (result, wall time)."""
    started = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - started


def _background_verification() -> tuple[Any, float]:
    """The Hertz-oscillator verification in a worker process: (result, wall time)."""
    from mbs_models.exudyn import quiet_console

    from comparisons.studies.verify import verify_hertz_oscillator

    quiet_console()
    started = time.perf_counter()
    result = verify_hertz_oscillator(workers=1)
    return result, time.perf_counter() - started


def _start_in_background(*tasks: tuple[Callable[..., Any], tuple[Any, ...]]) -> tuple[Any, list[Any]]:
    """``function(*args)`` of every task, in order, in one spawned worker process
    (:mod:`comparisons.runtime.workers`): (pool, futures)."""
    import concurrent.futures
    import multiprocessing

    from comparisons.runtime.workers import init_worker

    pool = concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                                  initializer=init_worker)
    return pool, [pool.submit(function, *args) for function, args in tasks]


def _with_wall_time(future: Any, then: Callable[[Any], Any] | None = None) -> tuple[Any, float]:
    """A background task's (result, its own wall time), the result passed through ``then``."""
    result, wall_s = future.result()
    return (result if then is None else then(result)), wall_s


def _with_wall_time_or(future: Any, failed: Callable[[BaseException], Any]) -> tuple[Any, float]:
    """:func:`_with_wall_time`, or ``(failed(exception), 0.0)`` when the task raised."""
    try:
        return _with_wall_time(future)
    except Exception as exc:  # noqa: BLE001 - the section reports it
        return failed(exc), 0.0


def render_report(data: ReportData, out: Path, command: str = "prsa report") -> Path:
    """Write ``out/report.md`` with its figures and data files; returns its path."""
    from comparisons.report.sections import render

    return render(data, out, command)


def prepare_report(
    design: PRSADesign,
    out_dir: str | Path = "report",
    quick: bool = False,
    workers: int | None = None,
    allow_long: bool = False,
) -> Any:
    """Check a report before any part of it runs: the models fit
    (:func:`mbs_models.validation.check_model_size`), the FRF run can give a result
    and, with the cross-check, stays within the cost limit (unless ``allow_long``),
    and no other report is being written into ``out_dir``.  Returns the cost
    estimate (:class:`comparisons.frf.cost.RunCost`)."""
    from mbs_models.presets import get_preset
    from mbs_models.validation import check_model_size, contact_count, exudyn_coordinates

    from comparisons.runtime.checkpoints import DirectoryLockedError, lock_owner
    from comparisons.frf.cost import check_cost, crosscheck_cost, frf_run_cost
    from comparisons.frf.spec import check_plans, model_options, plan_run

    out = Path(out_dir).resolve()
    owner = lock_owner(out.parent, _lock_name(out))
    if owner is not None:
        raise DirectoryLockedError(f"--out {out_dir} is being written by another prsa report (pid {owner}); wait for it "
                                   "or choose another --out")
    spec = fitted_spec(quick_spec() if quick else report_spec(), design)
    for preset in MODE_PRESETS:
        check_model_size(design, get_preset(preset).options)
    options = model_options(spec)
    check_model_size(design, options)
    plans, _ = plan_run(design, spec)
    check_plans(plans, spec)
    cost = frf_run_cost(design, spec, plans, workers) + crosscheck_cost(
        design, exudyn_coordinates(design, options), contact_count(design, options))
    check_cost(cost, allow_long, "prsa report", hint="use --quick")
    return cost


def _lock_name(out: Path) -> str:
    """The report's lock file, beside its directory (the directory itself is replaced)."""
    return f".{out.name}.prsa-lock"


def write_report(
    design: PRSADesign,
    out_dir: str | Path = "report",
    quick: bool = False,
    workers: int | None = None,
    progress: bool = False,
) -> Path:
    """Compute everything and write ``out_dir/report.md`` with figures and data.

    The report is built in a fresh temporary directory beside ``out_dir`` and
    moved into place only when complete: an existing ``out_dir`` is replaced as a
    whole (never mixed), and an interrupted or failed report leaves it as it was.
    While it runs, ``out_dir`` is locked (a lock file beside it): a second report
    into it is refused (:class:`comparisons.runtime.checkpoints.DirectoryLockedError`).
    """
    return write_report_data(design, out_dir, quick, workers, progress)[0]


def write_report_data(
    design: PRSADesign,
    out_dir: str | Path = "report",
    quick: bool = False,
    workers: int | None = None,
    progress: bool = False,
) -> tuple[Path, ReportData]:
    """:func:`write_report`, also returning the report's data (e.g. to check ``data.frf.ok``)."""
    from comparisons.runtime.checkpoints import directory_lock

    out = Path(out_dir).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out_dir} exists and is not a directory")
    with directory_lock(out.parent, _lock_name(out)):
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
        try:
            started = time.perf_counter()
            data = compute_report(design, quick, workers, progress, frf_dir=staging / "frf_run",
                                  check_settings=None if quick else REPORT_CHECK,
                                  quasiperiodic_settings=None if quick else REPORT_QUASIPERIODIC)
            data.timings_s["total"] = time.perf_counter() - started
            command = "prsa report" + (" --quick" if quick else "")
            render_report(data, staging, command)
            _replace_directory(staging, out)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
    return out / "report.md", data


def _replace_directory(new: Path, target: Path) -> None:
    """Move the finished ``new`` directory to ``target`` (replacing an old one)."""
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{os.getpid()}")
        os.replace(target, old)
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
