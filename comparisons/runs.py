"""Time-domain FRF runs of the Exudyn model: amplitude sets, checkpoints, resume, parallel.

One run (``prsa frf``) analyses the first two modes of a preset -- f1, the lowest
elastic mode (the swing), and f2, the lowest axial mode -- at several force
amplitudes, sweeping up and down through a band around each mode:

1. **Plan** (:func:`plan_run`): the linear FE model of the preset (roller form,
   same fidelity and damping as the Exudyn model) gives f1, f2, their modal
   damping and whether a mode is lateral or axial.  Per mode: the band
   ``f (1 -+ band_fraction)``, the sweep rate ``rate_factor * 2 (zeta f)^2``
   (:func:`comparisons.excitation.sweep_rate_limit_hz_per_s`), a free-decay tail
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
(:func:`mbs_models.linear.contact_loss_force_n`): a linear level, a clearly
nonlinear one, and the onset of contact loss.  The two modes need very different
forces (about 6 N laterally for the swing, 300 N axially for the axial mode of the
calibrated preset), so one list for both would leave one of them linear or
drive the other far into impacts.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import json
import logging
import math
import multiprocessing
import os
import sys
import threading
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable, Literal, Sequence

import numpy as np

from mbs_models import interrupts
from mbs_models.integrator import period_corrected_frequency_hz
from mbs_models.linear import build_linear_model, modal_damping_ratios, solve_modes
from mbs_models.options import DEFAULT_LUMPED_CONTACTS, DEFAULT_SCREW_MODES, DampingSpec, ModelOptions, ScrewKind
from mbs_models.parameters import PRSADesign, design_from_dict, design_to_toml
from mbs_models.presets import DEFAULT_PRESET, STUDY_EXPERIMENT_HZ, STUDY_MODEL_HZ, get_preset

from .checkpoints import atomic_write_text, directory_lock, read_checkpoint, write_checkpoint
from .errors import InputError
from .excitation import SteppedSchedule, SweptSine, sweep_rate_limit_hz_per_s
from .frf import MAX_DAMPING_RATIO, ModeIdentificationError, frf_from_records, identify_modes
from .nonlinear import detect_jump, sweep_envelope
from .results import FRFCurve, JobResult, PreloadCheck, SweepResult, sweeps_of
from .workers import init_worker, terminate

logger = logging.getLogger(__name__)

Method = Literal["sweep", "stepped"]
Direction = Literal["up", "down"]

#: Default amplitudes as fractions of each mode's linear contact-loss force estimate.
AMPLITUDE_FRACTIONS = (0.05, 0.4, 1.0)
#: Relative Newton tolerance of the runs with the reduced screw (docs/performance.md:
#: with it the reduced screw's 300 N contact-loss response and small-amplitude peaks stay
#: within the targets of the per-thread full beam, and a step takes one Newton iteration;
#: the beam runs keep the simulate default 1e-6, the reference).
REDUCED_SCREW_NEWTON_TOLERANCE = 1e-3

#: Smallest linear peak response [m] of a run: the integrator's displacements carry
#: round-off noise of about 2e-19 m (reduced model, measured: 1e-300 N gives a
#: "response" of 2.4e-19 m and no resonance); 1e-14 m keeps it 5e4 times below.
#: (Down to 1e-8 N the identified frequency of the reduced model stays within 2e-6.)
RESPONSE_FLOOR_M = 1e-14
#: Largest amplitude as a multiple of a mode's linear contact-loss force estimate:
#: far beyond, the threads are open most of each cycle and the run only chatters.
AMPLITUDE_CEILING_FACTOR = 1000.0
#: Fewest FFT bins (1 / record length) a sweep band must hold: the single-mode fit
#: needs 5, and the regression tests identify to 0.5 % from 15.
MIN_BAND_BINS = 8
#: A given ``--band`` must reach this many half-power half-widths ``zeta f`` on each
#: side of its mode (measured on the reduced design: 1.8 fails the fit, 2.3 and 4
#: identify the mode).
MIN_BAND_HALF_WIDTHS = 2.0


class RunSpecError(InputError, ValueError):
    """An FRF run that cannot give a result, refused before it starts (exit 2).

    ``option`` names the ``prsa frf`` option (``--band``, ``--amplitudes``, ...)."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(message)
        self.option = option


@dataclass(frozen=True)
class FRFRunSpec:
    """What an FRF run does (all public, all in the run's manifest).

    Attributes
    ----------
    preset : str
    amplitudes_n : tuple of float or None
        Force amplitudes [N], each > 0, used for every mode; ``None`` = per mode
        ``amplitude_fractions`` of its contact-loss force estimate.
    amplitude_fractions : tuple of float
        The default amplitudes as fractions of each mode's contact-loss force
        estimate (``AMPLITUDE_FRACTIONS``; ``prsa report --quick`` runs ``(1.0,)``).
    band_hz : (float, float) or None
        One band for all modes [Hz]; ``None`` = a band around each analysed mode.
    method : {"sweep", "stepped"}
    directions : tuple of {"up", "down"}
    modes : int
        Number of analysed modes (1 = f1 only, 2 = f1 and f2).
    lumped_contacts : int or None
        Contact fidelity of the Exudyn model (docs/performance.md).
    band_fraction : float
        Half-width of the band around a mode, relative.
    rate_factor : float
        Sweep rate as a fraction of ``2 (zeta f)^2``.
    tail_time_constants : float
        Free decay recorded after each sweep, in time constants ``1/(zeta w)``.
    omega_h : float
        ``2 pi f_high h``: the time step in radians of the highest band frequency.
    samples_per_cycle : float
        Output sampling per cycle of the highest band frequency (>= 8).
    force_z_m : float
        Axial position of the force on the screw axis [m] (must be a mesh node).
    force_direction : (float, float, float) or None
        Unit direction of the force; ``None`` = lateral x for lateral modes,
        axial z for the axial mode.
    stepped_points : int
        Frequencies per band for ``method="stepped"``.
    damping : DampingSpec or None
        Damping of the models; ``None`` = the preset's (docs/frf.md).
    screw : {"beam", "reduced"}
        Screw of the Exudyn model (``ModelOptions.screw``): the reduced screw by default
        (within the accuracy targets of the per-thread full beam and about 3 x faster
        than the beam at the same contact fidelity, docs/performance.md); ``beam`` is
        the reference.
    screw_modes : int
        Normal modes of the reduced screw (``ModelOptions.screw_modes``).
    newton_relative_tolerance : float or None
        Relative Newton tolerance of the time integration (:func:`mbs_models.exudyn.simulate`);
        ``None`` = :data:`REDUCED_SCREW_NEWTON_TOLERANCE` for the reduced screw, 1e-6 (the
        ``simulate`` default) for the beam (docs/performance.md).
    """

    preset: str = DEFAULT_PRESET
    amplitudes_n: tuple[float, ...] | None = None
    band_hz: tuple[float, float] | None = None
    amplitude_fractions: tuple[float, ...] = AMPLITUDE_FRACTIONS
    method: Method = "sweep"
    directions: tuple[Direction, ...] = ("up", "down")
    modes: int = 2
    lumped_contacts: int | None = DEFAULT_LUMPED_CONTACTS
    band_fraction: float = 0.12
    rate_factor: float = 1.0
    tail_time_constants: float = 6.0
    omega_h: float = 0.15
    samples_per_cycle: float = 16.0
    force_z_m: float = 0.0
    force_direction: tuple[float, float, float] | None = None
    stepped_points: int = 21
    damping: DampingSpec | None = None
    screw: ScrewKind = "reduced"
    screw_modes: int = DEFAULT_SCREW_MODES
    newton_relative_tolerance: float | None = None

    def __post_init__(self) -> None:
        get_preset(self.preset)
        fractions = tuple(float(f) for f in self.amplitude_fractions)
        if not fractions or any(not (0.0 < f <= 100.0) for f in fractions):
            raise ValueError(f"amplitude_fractions = {self.amplitude_fractions!r} is out of range; allowed one or more in (0, 100]")
        object.__setattr__(self, "amplitude_fractions", fractions)
        ModelOptions(screw=self.screw, screw_modes=self.screw_modes)  # their checks
        if self.amplitudes_n is not None:
            amplitudes = tuple(float(a) for a in self.amplitudes_n)
            if not amplitudes or any(not (a > 0.0 and math.isfinite(a)) for a in amplitudes):
                raise ValueError(f"amplitudes_n must be one or more forces > 0 N, got {self.amplitudes_n!r}")
            object.__setattr__(self, "amplitudes_n", amplitudes)
        if self.band_hz is not None:
            low, high = (float(x) for x in self.band_hz)
            if not (0.0 < low < high and math.isfinite(high)):
                raise ValueError(f"band_hz must be LOW:HIGH with 0 < LOW < HIGH Hz, got {self.band_hz!r}")
            object.__setattr__(self, "band_hz", (low, high))
        if self.method not in ("sweep", "stepped"):
            raise ValueError(f"method must be 'sweep' or 'stepped', got {self.method!r}")
        if not self.directions or any(d not in ("up", "down") for d in self.directions):
            raise ValueError(f"directions must be up, down or both, got {self.directions!r}")
        if self.modes not in (1, 2):
            raise ValueError(f"modes = {self.modes!r} is out of range; allowed 1 or 2")
        for name, low, high in (
            ("band_fraction", 0.0, 0.5),
            ("rate_factor", 0.0, 10.0),
            ("tail_time_constants", 0.0, 100.0),
            ("omega_h", 0.0, 1.0),
        ):
            value = getattr(self, name)
            if not (low < value <= high):
                raise ValueError(f"{name} = {value!r} is out of range; allowed ({low:g}, {high:g}]")
        if self.samples_per_cycle < 8.0:
            raise ValueError(f"samples_per_cycle = {self.samples_per_cycle!r} is out of range; allowed [8, inf)")
        if self.force_direction is not None:
            direction = np.asarray(self.force_direction, dtype=float)
            if direction.shape != (3,) or abs(np.linalg.norm(direction) - 1.0) > 1e-9:
                raise ValueError(f"force_direction must be a unit 3-vector, got {self.force_direction!r}")
        if self.newton_relative_tolerance is not None and not (0.0 < self.newton_relative_tolerance <= 1e-2):
            raise ValueError(
                f"newton_relative_tolerance = {self.newton_relative_tolerance!r} is out of range; allowed (0, 0.01]"
            )
        if self.stepped_points < 3:
            raise ValueError(f"stepped_points = {self.stepped_points!r} is out of range; allowed [3, inf)")

    @property
    def relative_tolerance(self) -> float:
        """The relative Newton tolerance the runs use (``newton_relative_tolerance`` resolved)."""
        if self.newton_relative_tolerance is not None:
            return self.newton_relative_tolerance
        return REDUCED_SCREW_NEWTON_TOLERANCE if self.screw == "reduced" else 1e-6

    def to_dict(self) -> dict[str, Any]:
        return json.loads(json.dumps(asdict(self)))

    def key(self, design: PRSADesign) -> str:
        """Fingerprint of spec and design: checkpoints are reused only when they match."""
        spec = self.to_dict()
        spec.pop("amplitudes_n")  # adding an amplitude does not invalidate the others
        spec.pop("modes")
        text = json.dumps(spec, sort_keys=True) + design_to_toml(design)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class BandPlan:
    """Excitation plan of one analysed mode."""

    mode: int
    label: str
    channel: Literal["lateral", "axial"]
    linear_hz: float
    damping_ratio: float
    low_hz: float
    high_hz: float
    sweep_duration_s: float
    tail_s: float
    time_step_s: float
    output_every: int
    force_direction: tuple[float, float, float]
    contact_loss_force_n: float
    amplitudes_n: tuple[float, ...]
    peak_receptance_m_per_n: float | None = None

    @property
    def record_s(self) -> float:
        """Length of one sweep's record: sweep and free-decay tail [s]."""
        return self.sweep_duration_s + self.tail_s

    @property
    def steps_per_sweep(self) -> int:
        return int(round((self.sweep_duration_s + self.tail_s) / self.time_step_s))

    def sweep(self, amplitude_n: float, direction: Direction) -> SweptSine:
        start, end = (self.low_hz, self.high_hz) if direction == "up" else (self.high_hz, self.low_hz)
        return SweptSine(start, end, self.sweep_duration_s, amplitude_n, "linear", tail_s=self.tail_s, taper_fraction=0.02)


def fitted_spec(spec: FRFRunSpec, design: PRSADesign) -> FRFRunSpec:
    """``spec`` with its lumped contacts at most the design's threads per roller
    (the default 15 on a design with fewer threads is one contact per thread, and
    the spec then says so: ``lumped_contacts = m``)."""
    if spec.lumped_contacts is not None and spec.lumped_contacts > design.threads_per_roller:
        return replace(spec, lumped_contacts=design.threads_per_roller)
    return spec


def model_options(spec: FRFRunSpec) -> ModelOptions:
    """Options of the Exudyn model of a run: the preset in roller form at the run's fidelity.

    Lumped contacts get the zone mesh with nodes at the lumped contact positions
    (``MeshSpec(zone_groups=N)``), so that every contact sits on a node
    (docs/performance.md: the default N = 15 keeps the first six frequencies and
    the small-amplitude peaks within 0.5 % of the per-thread, study-mesh model).
    """
    options = get_preset(spec.preset).options_for("roller").at_contact_fidelity(spec.lumped_contacts)
    options = replace(options, screw=spec.screw, screw_modes=spec.screw_modes)
    return options if spec.damping is None else replace(options, damping=spec.damping)


def _round2(x: float) -> float:
    """Two significant digits."""
    return float(f"{x:.2g}")


def plan_run(design: PRSADesign, spec: FRFRunSpec) -> tuple[list[BandPlan], "LinearFacts"]:
    """Bands, sweeps, time steps, force directions and amplitudes from the linear model.

    Also returns linear facts (all elastic frequencies, labels, damping ratios).
    """
    from mbs_models.linear import contact_loss_force_n, direct_receptance
    from mbs_models.validation import check_model_size

    options = model_options(spec)
    check_model_size(design, options)
    model = build_linear_model(design, options)
    result = solve_modes(model, 16)
    zeta = modal_damping_ratios(result)
    elastic = result.elastic
    if elastic.size == 0:
        raise RunSpecError(
            "--params", f"the design has no elastic mode among its lowest 16 linear modes (all below the rigid-body "
            f"limit {result.rigid_body_limit_hz:.3g} Hz): nothing to excite"
        )
    # a mode damped beyond what the single-mode fit identifies has no resonance to
    # analyse (e.g. the swing of a short engaged zone under heavy damping): the next one
    resonant = [int(i) for i in elastic if zeta[i] < MAX_DAMPING_RATIO]
    if not resonant:
        raise RunSpecError(
            "--params", f"every elastic mode among the lowest 16 is damped beyond zeta = {MAX_DAMPING_RATIO:g} "
            "(no resonance to identify)"
        )
    targets = [resonant[0]]
    axial = next((i for i in resonant if result.labels[i] == "axial"), None)
    if spec.modes == 2:
        if axial is None:
            raise RunSpecError("--modes", "--modes 2: the design has no (identifiable) axial mode among its lowest 16 "
                               "linear modes; use --modes 1")
        targets.append(int(axial))
    plans = []
    for number, index in enumerate(targets, start=1):
        f = float(result.frequencies_hz[index])
        z = float(max(zeta[index], 1e-4))
        if spec.band_hz is not None:
            low, high = spec.band_hz
        else:
            low, high = f * (1.0 - spec.band_fraction), f * (1.0 + spec.band_fraction)
        rate = spec.rate_factor * sweep_rate_limit_hz_per_s(f, z)
        duration = (high - low) / rate
        tail = spec.tail_time_constants / (z * 2.0 * math.pi * low)
        step = spec.omega_h / (2.0 * math.pi * high)
        output_every = max(1, int(1.0 / (spec.samples_per_cycle * high * step)))
        label = result.labels[index]
        channel = "axial" if label == "axial" else "lateral"
        if spec.force_direction is not None:
            direction = tuple(float(x) for x in spec.force_direction)
        else:
            direction = (0.0, 0.0, 1.0) if channel == "axial" else (1.0, 0.0, 0.0)
        input_map = np.asarray(direction) @ model.point_map(spec.force_z_m)
        loss = contact_loss_force_n(model, f, input_map)
        axis = np.array([1.0, 0.0, 0.0]) if channel == "lateral" else np.array([0.0, 0.0, 1.0])
        peak = float(np.abs(direct_receptance(model, np.array([f]), input_map,
                                              axis @ model.point_map(float(model.mesh.thread_z_m[-1]))))[0])
        if spec.amplitudes_n is not None:
            amplitudes = tuple(spec.amplitudes_n)
        else:
            amplitudes = tuple(_round2(fraction * loss) for fraction in spec.amplitude_fractions)
        plans.append(
            BandPlan(
                number, label, channel, f, z, low, high, duration, tail, step, output_every,
                direction, loss, amplitudes, peak,  # type: ignore[arg-type]
            )
        )
    facts = LinearFacts(
        modes_hz=tuple(float(result.frequencies_hz[i]) for i in elastic),
        labels=tuple(result.labels[i] for i in elastic),
        damping_ratios=tuple(float(zeta[i]) for i in elastic),
        dof=model.dof_count,
    )
    return plans, facts


def _band_text(spec: FRFRunSpec) -> str:
    if spec.band_hz is None:
        return f"the default band (+-{spec.band_fraction:.0%} around each mode; give --band)"
    return f"--band {spec.band_hz[0]:g}:{spec.band_hz[1]:g}"


def minimum_band_width_hz(plan: BandPlan, spec: FRFRunSpec) -> float:
    """Narrowest band around the plan's mode that holds ``MIN_BAND_BINS`` FFT bins.

    The record is ``w / rate + tail`` long for a band of width ``w`` (sweep at
    ``rate``), so ``w (w / rate + tail) = MIN_BAND_BINS`` is solved for w."""
    rate = spec.rate_factor * sweep_rate_limit_hz_per_s(plan.linear_hz, plan.damping_ratio)
    tail = plan.tail_s
    return 0.5 * rate * (-tail + math.sqrt(tail * tail + 4.0 * MIN_BAND_BINS / rate))


def check_plans(plans: Sequence[BandPlan], spec: FRFRunSpec) -> None:
    """Refuse, before anything is simulated, a run that cannot give a result
    (:class:`RunSpecError` naming the option):

    * a band that holds no mode (its mode's linear frequency outside it);
    * a given band reaching fewer than ``MIN_BAND_HALF_WIDTHS`` half-power
      half-widths beyond its mode;
    * a sweep band narrower than ``MIN_BAND_BINS`` FFT bins of its record;
    * an amplitude whose linear peak response is below ``RESPONSE_FLOOR_M`` (a fit
      to round-off noise) or above ``AMPLITUDE_CEILING_FACTOR`` times the mode's
      contact-loss estimate.
    """
    band = _band_text(spec)
    for plan in plans:
        if not (plan.low_hz < plan.linear_hz < plan.high_hz):
            others = ", ".join(f"mode {p.mode} ({p.label}) at {p.linear_hz:.4g} Hz" for p in plans)
            hint = " or --modes 1" if spec.modes == 2 and plan.mode == 2 else ""
            raise RunSpecError(
                "--band",
                f"{band} holds no mode: mode {plan.mode} ({plan.label}) is at {plan.linear_hz:.4g} Hz "
                f"(the analysed modes: {others}); give a band around it{hint}",
            )
        half_width = plan.damping_ratio * plan.linear_hz
        reach = min(plan.linear_hz - plan.low_hz, plan.high_hz - plan.linear_hz) / half_width
        if spec.band_hz is not None and reach < MIN_BAND_HALF_WIDTHS:
            wide = MIN_BAND_HALF_WIDTHS * half_width
            raise RunSpecError(
                "--band",
                f"{band} is too narrow around mode {plan.mode} ({plan.label}, {plan.linear_hz:.4g} Hz, zeta "
                f"{plan.damping_ratio:.3g}): it reaches {reach:.2g} half-power half-widths (zeta f = {half_width:.3g} Hz) "
                f"beyond the mode, at least {MIN_BAND_HALF_WIDTHS:g} are needed: e.g. --band "
                f"{plan.linear_hz - wide:.4g}:{plan.linear_hz + wide:.4g}",
            )
        if spec.method == "sweep":
            bins = (plan.high_hz - plan.low_hz) * plan.record_s
            if not bins >= MIN_BAND_BINS:
                need = minimum_band_width_hz(plan, spec)
                raise RunSpecError(
                    "--band",
                    f"{band} is too narrow for the frequency resolution: mode {plan.mode}'s record of "
                    f"{plan.record_s:.3g} s resolves {1.0 / plan.record_s:.3g} Hz, so its band of "
                    f"{plan.high_hz - plan.low_hz:.3g} Hz holds {bins:.3g} FFT bins; at least {MIN_BAND_BINS} are needed, "
                    f"a band at least {need:.3g} Hz wide around {plan.linear_hz:.4g} Hz",
                )
        low = RESPONSE_FLOOR_M / plan.peak_receptance_m_per_n if plan.peak_receptance_m_per_n else 0.0
        high = AMPLITUDE_CEILING_FACTOR * plan.contact_loss_force_n
        source = "--amplitudes" if spec.amplitudes_n is not None else (
            f"the default amplitudes ({', '.join(f'{x:g}' for x in AMPLITUDE_FRACTIONS)} x the contact-loss estimate "
            f"{plan.contact_loss_force_n:.3g} N; give --amplitudes)"
        )
        for amplitude in plan.amplitudes_n:
            if not (low <= amplitude <= high):
                why = (
                    f"its linear peak response {amplitude * (plan.peak_receptance_m_per_n or 0.0):.3g} m is below the "
                    f"solver's resolution ({RESPONSE_FLOOR_M:g} m)" if amplitude < low else
                    f"it is more than {AMPLITUDE_CEILING_FACTOR:g} x mode {plan.mode}'s linear contact-loss force "
                    f"{plan.contact_loss_force_n:.3g} N"
                )
                raise RunSpecError(
                    "--amplitudes",
                    f"{source}: {amplitude:g} N is out of range for mode {plan.mode} ({plan.label}, "
                    f"{plan.linear_hz:.4g} Hz); allowed [{low:.3g}, {high:.3g}] N: {why}",
                )


# -- worker -------------------------------------------------------------------------------
def _stepped_schedule(plan: BandPlan, amplitude_n: float, direction: Direction, points: int) -> SteppedSchedule:
    freqs = np.linspace(plan.low_hz, plan.high_hz, points)
    if direction == "down":
        freqs = freqs[::-1]
    settle = 4.0 / (plan.damping_ratio * 2.0 * math.pi * plan.low_hz)
    return SteppedSchedule(tuple(float(f) for f in freqs), amplitude_n, settle)


def _process_stepped(
    plan: BandPlan, schedule: SteppedSchedule, direction: Direction, amplitude: float, record: Any
) -> SweepResult:
    """First-harmonic FRF points, steady-state flags, identification and peak of a stepped run."""
    from .frf import FRF, stepped_sine_point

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
    (:mod:`comparisons.checkpoints`) when it is given.
    """
    import tomllib

    from mbs_models.exudyn import Actuation, build_exudyn_model, linearized_modes, quiet_console, simulate, solve_preload

    # Exudyn's console notes (solver retries at contact impacts, allocation warnings of
    # the vectorized contact function) would interleave with the progress bar; what
    # matters is returned in each record's ``completed`` / ``message``.
    quiet_console()
    design = design_from_dict(tomllib.loads(design_toml))
    holder = _SignalHolder()
    actuation = Actuation(holder, z_m=spec.force_z_m, direction=tuple(plan.force_direction))
    started = time.perf_counter()
    model = build_exudyn_model(
        design, model_options(spec), contact_law="hertz", actuation=actuation, user_function="vectorized"
    )
    preload = solve_preload(model)
    modes = linearized_modes(model, 12, method="exudyn")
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
    )
    if out_dir is not None:
        write_checkpoint(out_dir, job_tag(plan.mode, amplitude_n), job_key(result.spec_key, plan.mode, amplitude_n),
                         result.to_dict(), records)
    return result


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


# -- run ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearFacts:
    """What the run's linear FE model says (roller form at the run's fidelity)."""

    modes_hz: tuple[float, ...]
    labels: tuple[str, ...]
    damping_ratios: tuple[float, ...]
    dof: int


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
        split beyond it (:func:`comparisons.nonlinear.detect_jump`).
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
            "peaks": self.peaks(),
            "jumps": self.jumps(),
            "contact_loss_onset_n": self.contact_loss_onset_n(),
            "contact_loss_estimate_n": {str(p.mode): p.contact_loss_force_n for p in self.plans},
            "exudyn_linear_hz": list(self.jobs[0].exudyn_linear_hz) if self.jobs else None,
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
    (:func:`comparisons.cost.check_cost`, unless ``allow_long``).

    Returns the plans, the linear facts and the cost estimate
    (:class:`comparisons.cost.RunCost`); pass ``planned=(plans, facts)`` to
    :func:`run_frf`.
    """
    from .cost import check_cost, frf_run_cost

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
        (:mod:`comparisons.checkpoints`).  The directory is locked while the run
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
                        logger.warning("checkpoint of mode %d at %g N not reused: %s", plan.mode, amplitude, problem)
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
    (:func:`mbs_models.linear.direct_receptance`).
    """
    from mbs_models.linear import direct_receptance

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
