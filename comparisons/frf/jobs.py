"""One job of a time-domain FRF run: one mode at one force amplitude.

:func:`run_job` builds the Exudyn model with the mode's actuation, solves the preload,
runs the up and down sweeps (or the stepped sine) from the preloaded state, and processes
each record into a :class:`comparisons.frf.results.SweepResult`: the FFT-ratio FRF with
modal identification, the tracking-filter envelope, contact loss and jumps.
:func:`job_tag` and :func:`job_key` name its checkpoint.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from comparisons.frf.excitation import (
    SteppedSchedule,
    SweptSine,
)
from comparisons.frf.identification import ModeIdentificationError, identify_modes
from comparisons.frf.nonlinear import sweep_envelope
from comparisons.frf.processing import frf_from_records
from comparisons.frf.results import (
    FRFCurve,
    JobResult,
    PreloadCheck,
    SweepResult,
)
from comparisons.frf.spec import (
    BandPlan,
    Direction,
    FRFRunSpec,
    _stepped_schedule,
    model_options,
)
from comparisons.runtime.checkpoints import (
    write_checkpoint,
)
from mbs_models import interrupts
from mbs_models.integrator import period_corrected_frequency_hz
from mbs_models.design_files import design_from_dict
from mbs_models.parameters import PRSADesign


def _process_stepped(
    plan: BandPlan, schedule: SteppedSchedule, direction: Direction, amplitude: float, record: Any
) -> SweepResult:
    """First-harmonic FRF points, steady-state flags, identification and peak of a stepped run."""
    from comparisons.frf.processing import FRF, stepped_sine_point

    t, force, response = _uniform_record(plan, record)
    starts = schedule.starts_s
    common = _common_summary(plan, direction, amplitude, record)
    if common["contact_loss"]:
        k = int(np.searchsorted(starts, common["contact_loss_onset_s"], side="right")) - 1
        common["contact_loss_onset_hz"] = schedule.frequencies_hz[min(k, len(schedule.frequencies_hz) - 1)]
    freqs, values, converged = [], [], []
    for k, f in enumerate(schedule.frequencies_hz):
        mask = (t >= starts[k] + schedule.settle_s) & (t < starts[k + 1])
        if np.count_nonzero(mask) < 16:
            break
        tt = t[mask] - t[mask][0]
        point = stepped_sine_point(tt, force[mask], response[mask], f, schedule.periods_per_block, 1e-2)
        freqs.append(f)
        values.append(point.response_per_force)
        converged.append(point.converged)
    common.update(steady_state_points=int(sum(converged)), points=len(freqs))
    if len(freqs) < 5:
        return SweepResult(**common)
    order = np.argsort(freqs)
    f_sorted = np.asarray(freqs)[order]
    h_sorted = np.asarray(values)[order]
    identified = _identify(FRF(f_sorted, h_sorted, None, "stepped"), plan)
    i = int(np.argmax(np.abs(h_sorted)))
    return SweepResult(
        **common,
        **identified,
        caveats=_caveats(common),
        peak_frequency_hz=float(f_sorted[i]),
        response_amplitude_m=float(np.abs(h_sorted[i]) * amplitude),
        frf=FRFCurve(f_sorted, h_sorted, "first-harmonic"),
    )


def _common_summary(plan: BandPlan, direction: Direction, amplitude: float, record: Any) -> dict[str, Any]:
    """The fields of a :class:`SweepResult` that every run has (time, completion, contact loss)."""
    t = record.time_s
    lost = np.flatnonzero(record.min_contact_force_n <= 0.0)
    return {
        "mode": plan.mode,
        "label": plan.label,
        "direction": direction,
        "amplitude_n": float(amplitude),
        "channel": plan.channel,
        "band_hz": (plan.low_hz, plan.high_hz),
        "completed": bool(record.completed),
        "message": record.message,
        "stopped_at_s": float(record.stopped_at_s),
        "steps": int(record.steps),
        "wall_s": float(record.wall_time_s),
        "contact_loss": bool(lost.size),
        "contact_loss_onset_s": float(t[lost[0]]) if lost.size else None,
        "contact_loss_onset_hz": None,
        "min_contact_force_n": float(np.min(record.min_contact_force_n)) if t.size else None,
    }


#: Caveat of the sweeps of an amplitude at which the up and down sweeps jumped.
JUMP_CAVEAT = ("the up and down sweeps followed different branches (a jump): the identified damping is an "
               "equivalent-linear fit across the jump, and the mean of the two peaks is on neither branch")


#: Caveat of a run in which thread contacts opened.
CONTACT_LOSS_CAVEAT = ("contacts opened: the response is not linear in the force, so the whole-record FFT ratio "
                       "is not an FRF and the single-mode fit is an equivalent-linear value (the HB describing-function "
                       "FRF is the steady-state answer)")


def _identify(frf: Any, plan: BandPlan) -> dict[str, Any]:
    """Natural frequency and damping by the single-mode fit (narrow band, isolated mode),
    and the frequency corrected for the integrator's period error at the plan's step."""
    try:
        (estimate,) = identify_modes(frf, [plan.linear_hz], band_hz=(plan.low_hz, plan.high_hz), method="sdof-fit")
        corrected = period_corrected_frequency_hz(estimate.frequency_hz, plan.time_step_s)
        return {"natural_frequency_hz": estimate.frequency_hz, "damping_ratio": estimate.damping_ratio,
                "identification": estimate.method, "period_corrected_frequency_hz": corrected}
    except ModeIdentificationError as error:
        return {"natural_frequency_hz": None, "damping_ratio": None, "identification": f"failed: {error}"}


def _caveats(common: dict[str, Any]) -> tuple[str, ...]:
    return (CONTACT_LOSS_CAVEAT,) if common["contact_loss"] else ()


class _SignalHolder:
    """Force signal of the actuation; the sweep is switched between runs."""

    def __init__(self) -> None:
        self.signal: Callable[[float], float] | None = None

    def __call__(self, t: float) -> float:
        return 0.0 if self.signal is None else self.signal(t)


def _uniform_record(plan: BandPlan, record: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, force, response) on the nominal uniform grid.

    The integrator may cut steps where Newton fails (contact impacts); the few
    shortened steps are interpolated linearly back onto the nominal output grid
    ``output_every * time_step_s`` that the FFT and the envelope need.  The force is
    recomputed exactly on the grid by the caller when it is known.
    """
    t = record.time_s
    channel = 0 if plan.channel == "lateral" else 2
    response = record.displacement_m[:, channel]
    dt = plan.output_every * plan.time_step_s
    if t.size < 2 or np.allclose(np.diff(t), dt, rtol=1e-6, atol=0.0):
        return t, record.actuation_n, response
    grid = np.arange(0.0, t[-1] + 0.5 * dt, dt)
    grid = grid[grid <= t[-1]]
    return grid, np.interp(grid, t, record.actuation_n), np.interp(grid, t, response)


def _process_sweep(
    plan: BandPlan, sweep: SweptSine, direction: Direction, amplitude: float, record: Any
) -> SweepResult:
    """Identification, envelope and contact loss of one simulated sweep."""
    t, force, response = _uniform_record(plan, record)
    force = sweep.force_n(t)
    common = _common_summary(plan, direction, amplitude, record)
    if common["contact_loss"]:
        common["contact_loss_onset_hz"] = float(sweep.instantaneous_frequency_hz(np.array([common["contact_loss_onset_s"]]))[0])
    if not record.completed or t.size < 64:
        return SweepResult(**common)
    frf = frf_from_records(t, force, response, band_hz=(plan.low_hz, plan.high_hz))
    identified = _identify(frf, plan)
    envelope = sweep_envelope(t, force, response, sweep)
    peak_f, peak_a = envelope.peak()
    return SweepResult(
        **common,
        **identified,
        caveats=_caveats(common),
        peak_frequency_hz=peak_f,
        response_amplitude_m=peak_a,
        frf=FRFCurve(frf.frequency_hz, frf.response_per_force, "fft-ratio"),
        envelope=envelope,
    )


def run_job(
    design_toml: str,
    spec: FRFRunSpec,
    plan: BandPlan,
    amplitude_n: float,
    out_dir: str | None,
    progress: Any = None,
) -> JobResult:
    """Simulate and process one mode at one force amplitude, up and/or down.

    Runs in a worker process (or in-process with one worker).  ``progress`` is a
    queue that receives the number of completed time steps; the result and its
    time records are written to ``out_dir`` as a checkpoint
    (:mod:`comparisons.runtime.checkpoints`) when it is given.
    """
    import tomllib

    from mbs_models.exudyn import (
        Actuation,
        build_exudyn_model,
        linearized_modes,
        quiet_console,
        simulate,
        solve_preload,
    )

    # Exudyn's console notes (solver retries at contact impacts, allocation warnings of
    # the vectorized contact function) would interleave with the progress bar; what
    # matters is returned in each record's ``completed`` / ``message``.
    quiet_console()
    design = design_from_dict(tomllib.loads(design_toml))
    holder = _SignalHolder()
    actuation = Actuation(holder, z_m=spec.force_z_m, direction=tuple(plan.force_direction))
    started = time.perf_counter()
    options = model_options(spec)
    built = design if design.errors.is_zero else _nominal(design, options)
    model = build_exudyn_model(
        built, options, contact_law="hertz", actuation=actuation, user_function="vectorized"
    )
    preload = solve_preload(model)
    static_state = None if design.errors.is_zero else error_static_state(design, options, model)
    modes = linearized_modes(model, 12, method="exudyn")
    if static_state is not None:
        static_state = static_state | _band_check(plan, modes)
    setup_s = time.perf_counter() - started
    sweeps: list[SweepResult] = []
    records: dict[str, np.ndarray] = {}

    def report(steps_done: int) -> None:
        if progress is not None and steps_done % 250 == 0:
            progress.put(250)

    for direction in spec.directions:
        if spec.method == "sweep":
            signal: Any = plan.sweep(amplitude_n, direction)
        else:
            signal = _stepped_schedule(plan, amplitude_n, direction, spec.stepped_points)
        holder.signal = signal.scalar_force_function()
        if interrupts.requested():  # arrived in the set-up, and a solver swallowed it
            raise KeyboardInterrupt
        record = simulate(
            model,
            signal.total_duration_s,
            plan.time_step_s,
            output_every=plan.output_every,
            progress=False,
            check_contacts_every_step=True,
            on_step=report,
            adaptive_step=True,
            relative_tolerance=spec.relative_tolerance,
        )
        if record.interrupted:  # stop the whole run here (the caller keeps the finished jobs)
            raise KeyboardInterrupt
        if progress is not None:
            progress.put(max(0, _steps(plan, spec) - 250 * (record.steps // 250)))
        if spec.method == "sweep":
            sweeps.append(_process_sweep(plan, signal, direction, amplitude_n, record))
        else:
            sweeps.append(_process_stepped(plan, signal, direction, amplitude_n, record))
        records[f"{direction}_time_s"] = record.time_s
        records[f"{direction}_force_n"] = record.actuation_n
        records[f"{direction}_displacement_m"] = record.displacement_m
        records[f"{direction}_min_contact_force_n"] = record.min_contact_force_n
    result = JobResult(
        mode=plan.mode,
        amplitude_n=float(amplitude_n),
        spec_key=spec.key(design),
        setup_s=setup_s,
        wall_s=time.perf_counter() - started,
        exudyn_linear_hz=tuple(float(f) for f in modes.frequencies_hz),
        exudyn_labels=tuple(modes.labels),
        preload=PreloadCheck.from_dict(preload.to_dict()),
        sweeps=tuple(sweeps),
        static_state=static_state,
    )
    if out_dir is not None:
        write_checkpoint(out_dir, job_tag(plan.mode, amplitude_n), job_key(result.spec_key, plan.mode, amplitude_n),
                         result.to_dict(), records)
    return result


def _nominal(design: PRSADesign, options: Any) -> PRSADesign:
    """The nominal nonlinear design of a design with errors (no errors; on rigid rollers the
    two-bar share, on elastic rollers the three-body share), the one the harmonic balance builds
    on (:func:`mbs_models.error_equilibrium.nonlinear_nominal_design`)."""
    from mbs_models.error_equilibrium import nonlinear_nominal_design

    return nonlinear_nominal_design(design, options.preload_arrangement, options.roller_axial)


def error_static_state(design: PRSADesign, options: Any, model: Any) -> dict[str, Any]:
    """Put a preloaded Exudyn model of :func:`_nominal` at its static equilibrium with the
    design's manufacturing errors and say what it is (``static_state`` of the job, SI units
    except where the key says).

    The gaps are the harmonic balance's (:func:`mbs_models.error_equilibrium.contact_row_gaps_m`
    on the nominal design's linear model), applied by Exudyn's own static solve with the axial
    load held at the design's, as the harmonic balance holds it
    (:func:`mbs_models.exudyn.solve_error_gaps`, ``axial_load = "held"``; docs/harmonic_balance.md).
    A design whose errors leave a roller or every contact unloaded fails the job with the
    reason (:class:`mbs_models.error_equilibrium.ErrorEquilibriumFailure`)."""
    from mbs_models.error_equilibrium import ErrorEquilibriumFailure, contact_row_gaps_m
    from mbs_models.exudyn import solve_error_gaps
    from mbs_models.linear import build_linear_model

    gaps = contact_row_gaps_m(design, build_linear_model(_nominal(design, options), options))
    state = solve_error_gaps(model, gaps, axial_load="held")
    closed = state.forces_n > 0.0
    if not np.any(closed):
        raise ErrorEquilibriumFailure("no static equilibrium with the manufacturing errors: they leave no contact "
                                      "carrying load")
    return {
        "method": "exudyn static solve with the errors as gaps, axial load held",
        "errors": design.errors.nonzero_dict(),
        "contacts": int(state.forces_n.size),
        "open_contacts": state.open_contacts,
        "nominal_max_contact_force_n": float(state.nominal_forces_n.max()),
        "nominal_min_contact_force_n": float(state.nominal_forces_n.min()),
        "max_contact_force_n": float(state.forces_n[closed].max()),
        "min_contact_force_n": float(state.forces_n[closed].min()),
        "axial_load_correction_n": state.axial_load_correction_n,
        "newton_steps": list(state.newton_steps),
    }


#: Relative distance of the Exudyn model's mode at its error state from the planned linear
#: frequency above which a run with errors says that its band was planned elsewhere.
BAND_SHIFT_NOTE = 0.03


def _band_check(plan: BandPlan, modes: Any) -> dict[str, Any]:
    """The analysed mode of the Exudyn model at its static state with the errors against the
    band's plan (made on the linear model of the design with its errors, as ``prsa hbm`` plans):
    ``exudyn_mode_hz`` (the nearest mode of the plan's label) and, when it lies more than
    :data:`BAND_SHIFT_NOTE` from the planned frequency, ``band_note``."""
    matches = [float(f) for f, label in zip(modes.frequencies_hz, modes.labels) if label == plan.label]
    if not matches:
        return {"exudyn_mode_hz": None, "band_note": f"no {plan.label} mode among the Exudyn model's lowest 12 at its "
                                                      "static state with the errors"}
    nearest = min(matches, key=lambda f: abs(f - plan.linear_hz))
    out: dict[str, Any] = {"exudyn_mode_hz": nearest}
    shift = nearest / plan.linear_hz - 1.0
    if abs(shift) > BAND_SHIFT_NOTE:
        out["band_note"] = (f"the {plan.label} mode of the Exudyn model at its static state with the errors is at "
                            f"{nearest:.4g} Hz, {100 * shift:+.1f} % from the planned {plan.linear_hz:.4g} Hz (the "
                            f"band {plan.low_hz:.4g}-{plan.high_hz:.4g} Hz was planned on the linear model of the "
                            "design with its errors); give --band to centre it")
    return out


def _steps(plan: BandPlan, spec: FRFRunSpec) -> int:
    """Time steps of one run of a band (sweep or stepped schedule)."""
    if spec.method == "sweep":
        return plan.steps_per_sweep
    schedule = _stepped_schedule(plan, 1.0, "up", spec.stepped_points)
    return int(round(schedule.total_duration_s / plan.time_step_s))


def job_tag(mode: int, amplitude_n: float) -> str:
    """File name stem of a job's checkpoint: the exact amplitude (shortest round-trip
    repr, so amplitudes that differ in any digit never share a file)."""
    return f"mode{mode}_{float(amplitude_n)!r}N".replace(".", "p").replace("+", "")


def job_key(spec_key: str, mode: int, amplitude_n: float) -> dict[str, Any]:
    """What a job's result depends on: spec and design (``FRFRunSpec.key``), mode, exact amplitude."""
    return {"spec_key": spec_key, "mode": int(mode), "amplitude_n": float(amplitude_n)}
