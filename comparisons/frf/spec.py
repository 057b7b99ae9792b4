"""What a time-domain FRF run is asked to do, and its plan (``prsa frf``).

:class:`FRFRunSpec` holds the options of a run; :func:`plan_run` turns a design and a spec
into one :class:`BandPlan` per analysed mode from the linear FE model (band, sweep rate,
tail, time step, default amplitudes) and :func:`check_plans` refuses, before anything is
simulated, a plan that cannot give a result (exit 2).  The run itself is
:mod:`comparisons.frf.runs`; one job of it :mod:`comparisons.frf.jobs`.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, replace
from typing import Any, Literal, Sequence

import numpy as np

from comparisons.frf.excitation import (
    SteppedSchedule,
    SweptSine,
    sweep_rate_limit_hz_per_s,
)
from comparisons.frf.identification import MAX_DAMPING_RATIO
from comparisons.runtime.errors import InputError
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.receptance import modal_damping_ratios
from mbs_models.options import (
    DEFAULT_LUMPED_CONTACTS,
    DEFAULT_SCREW_MODES,
    DampingSpec,
    ModelOptions,
    ScrewKind,
)
from mbs_models.parameters import PRSADesign
from mbs_models.design_files import design_to_toml
from mbs_models.presets import (
    DEFAULT_PRESET,
    get_preset,
)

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


#: Largest amplitude of a *time-domain* run (``prsa frf``), as a multiple of the mode's
#: linear contact-loss force estimate.  Beyond contact loss the integrator cuts steps at
#: the contact impacts, and the record (sized for the nominal steps, sampled every
#: ``output_every`` steps) fills before the sweep ends: the tracking filter then finds
#: no samples ("record too coarsely sampled") after the whole simulation.  Measured on
#: the default design (``prsa frf`` defaults): the swing at 2x and 4x runs (the 4x down
#: sweep only just: 2908 cut steps, 2720 spare ones in the tail), 8x and 16.7x (100 N)
#: fail; the axial mode at 2.95x runs (718 cut steps of 2484 spare), 3.9x and 7.9x fail.
#: At the limit itself both run with a margin: swing 18 N 599 / 1544 (up / down) cut steps
#: of 2720 spare, axial 914 N 803 / 828 of 2484.
#: ``prsa hbm`` (harmonic balance) has no such limit.
TIME_DOMAIN_AMPLITUDE_FACTOR = 3.0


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
    model_changes: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        get_preset(self.preset)
        changes = tuple((str(k), v) for k, v in (dict(self.model_changes).items() if self.model_changes else ()))
        if any(k in ("damping", "screw", "screw_modes", "form", "lumped_contacts", "mesh") for k, _ in changes):
            raise ValueError("model_changes may not set damping, screw, screw_modes, form, lumped_contacts or mesh "
                             "(their own fields and the run's fidelity say them)")
        object.__setattr__(self, "model_changes", changes)
        if changes:
            model_options(self)  # unknown fields and values the preset's options refuse raise here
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
        if not spec.get("model_changes"):
            spec.pop("model_changes", None)  # runs without changes keep their keys from before the field
        # the preset's modelling options themselves, not only its name: a re-calibrated preset
        # (other fitted scalars) must not reuse checkpoints of the old one
        # (a field at the default it had before it existed is left out, so that older runs keep their keys)
        spec["model_options"] = (repr(model_options(self)).replace(", preload_state='rigid-body'", "")
                                 .replace(", roller_axial='rigid'", ""))
        text = json.dumps(spec, sort_keys=True) + design_to_toml(design)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class BandPlan:
    """Excitation plan of one analysed mode.

    ``mode`` is the run's number of the mode (1: the study's f1, the lowest resonant mode;
    2: f2, the lowest axial one); ``linear_mode`` its place among the linear model's elastic
    modes (1-based).  Mode 1 is not the linear model's first elastic mode when the lower
    ones are damped beyond ``MAX_DAMPING_RATIO`` and skipped (e.g. a 10 m screw's 0.15 Hz
    swing and its bending pairs below 12.8 Hz): :attr:`name` then says so."""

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
    linear_mode: int | None = None

    @property
    def name(self) -> str:
        """``mode N`` in the messages; mode 1 with the linear model's elastic mode number when
        lower modes were skipped as over-damped."""
        if self.mode != 1 or self.linear_mode is None or self.linear_mode == 1:
            return f"mode {self.mode}"
        return (f"mode {self.mode} (the linear model's elastic mode {self.linear_mode}: the "
                f"{self.linear_mode - 1} below it are damped beyond zeta = {MAX_DAMPING_RATIO:g})")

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
    options = replace(options, screw=spec.screw, screw_modes=spec.screw_modes, **dict(spec.model_changes))
    return options if spec.damping is None else replace(options, damping=spec.damping)


def _round2(x: float) -> float:
    """Two significant digits."""
    return float(f"{x:.2g}")


def plan_run(design: PRSADesign, spec: FRFRunSpec) -> tuple[list[BandPlan], "LinearFacts"]:
    """Bands, sweeps, time steps, force directions and amplitudes from the linear model.

    Also returns linear facts (all elastic frequencies, labels, damping ratios).
    """
    from mbs_models.contact_loss import contact_loss_force_n
    from mbs_models.receptance import direct_receptance
    from mbs_models.validation import check_model_size

    options = model_options(spec)
    check_model_size(design, options)
    model = build_linear_model(design, options)
    result = solve_modes(model, 16)
    zeta = modal_damping_ratios(result)
    elastic = result.elastic
    if elastic.size == 0:
        raise RunSpecError(
            "--params", f"the design has no elastic mode among its lowest 16 linear modes (all rigid-body modes: "
            f"{result.rigid_body_count} rigid motion(s) free, below the round-off level "
            f"{result.rigid_body_limit_hz:.3g} Hz): nothing to excite"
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
                int(np.flatnonzero(elastic == index)[0]) + 1,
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


def check_plans(plans: Sequence[BandPlan], spec: FRFRunSpec, time_domain: bool = True) -> None:
    """Refuse, before anything is simulated, a run that cannot give a result
    (:class:`RunSpecError` naming the option):

    * a band that holds no mode (its mode's linear frequency outside it);
    * a given band reaching fewer than ``MIN_BAND_HALF_WIDTHS`` half-power
      half-widths beyond its mode;
    * a sweep band narrower than ``MIN_BAND_BINS`` FFT bins of its record;
    * an amplitude whose linear peak response is below ``RESPONSE_FLOOR_M`` (a fit
      to round-off noise) or above ``AMPLITUDE_CEILING_FACTOR`` times the mode's
      contact-loss estimate -- for a time-domain run (``time_domain``, not the
      harmonic balance) above ``TIME_DOMAIN_AMPLITUDE_FACTOR`` times it, whose
      record would end before its sweep.
    """
    band = _band_text(spec)
    for plan in plans:
        if not (plan.low_hz < plan.linear_hz < plan.high_hz):
            others = ", ".join(f"mode {p.mode} ({p.label}) at {p.linear_hz:.4g} Hz" for p in plans)
            hint = " or --modes 1" if spec.modes == 2 and plan.mode == 2 else ""
            raise RunSpecError(
                "--band",
                f"{band} holds no mode: {plan.name} ({plan.label}) is at {plan.linear_hz:.4g} Hz "
                f"(the analysed modes: {others}); give a band around it{hint}",
            )
        half_width = plan.damping_ratio * plan.linear_hz
        reach = min(plan.linear_hz - plan.low_hz, plan.high_hz - plan.linear_hz) / half_width
        if spec.band_hz is not None and reach < MIN_BAND_HALF_WIDTHS:
            wide = MIN_BAND_HALF_WIDTHS * half_width
            raise RunSpecError(
                "--band",
                f"{band} is too narrow around {plan.name} ({plan.label}, {plan.linear_hz:.4g} Hz, zeta "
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
                    f"{band} is too narrow for the frequency resolution: the record of {plan.name}, "
                    f"{plan.record_s:.3g} s, resolves {1.0 / plan.record_s:.3g} Hz, so its band of "
                    f"{plan.high_hz - plan.low_hz:.3g} Hz holds {bins:.3g} FFT bins; at least {MIN_BAND_BINS} are needed, "
                    f"a band at least {need:.3g} Hz wide around {plan.linear_hz:.4g} Hz",
                )
        low = RESPONSE_FLOOR_M / plan.peak_receptance_m_per_n if plan.peak_receptance_m_per_n else 0.0
        factor = TIME_DOMAIN_AMPLITUDE_FACTOR if time_domain else AMPLITUDE_CEILING_FACTOR
        high = factor * plan.contact_loss_force_n
        source = "--amplitudes" if spec.amplitudes_n is not None else (
            f"the default amplitudes ({', '.join(f'{x:g}' for x in AMPLITUDE_FRACTIONS)} x the contact-loss estimate "
            f"{plan.contact_loss_force_n:.3g} N; give --amplitudes)"
        )
        for amplitude in plan.amplitudes_n:
            if not (low <= amplitude <= high):
                why = (
                    f"its linear peak response {amplitude * (plan.peak_receptance_m_per_n or 0.0):.3g} m is below the "
                    f"solver's resolution ({RESPONSE_FLOOR_M:g} m)" if amplitude < low else
                    f"it is more than {factor:g} x mode {plan.mode}'s linear contact-loss force "
                    f"{plan.contact_loss_force_n:.3g} N" + (
                        ", beyond which the time integration cuts so many steps at the contact impacts that its record "
                        "ends before the sweep does (prsa hbm computes the steady state at such forces)"
                        if time_domain else "")
                )
                raise RunSpecError(
                    "--amplitudes",
                    f"{source}: {amplitude:g} N is out of range for {plan.name} ({plan.label}, "
                    f"{plan.linear_hz:.4g} Hz); allowed [{low:.3g}, {high:.3g}] N: {why}",
                )


# -- worker -------------------------------------------------------------------------------
def _stepped_schedule(plan: BandPlan, amplitude_n: float, direction: Direction, points: int) -> SteppedSchedule:
    freqs = np.linspace(plan.low_hz, plan.high_hz, points)
    if direction == "down":
        freqs = freqs[::-1]
    settle = 4.0 / (plan.damping_ratio * 2.0 * math.pi * plan.low_hz)
    return SteppedSchedule(tuple(float(f) for f in freqs), amplitude_n, settle)


# -- run ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearFacts:
    """What the run's linear FE model says (roller form at the run's fidelity)."""

    modes_hz: tuple[float, ...]
    labels: tuple[str, ...]
    damping_ratios: tuple[float, ...]
    dof: int
