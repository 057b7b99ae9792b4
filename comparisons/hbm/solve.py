"""Steady-state nonlinear FRFs by harmonic balance (``prsa hbm``).

For each analysed mode (the same modes, bands, force points, directions and default
amplitudes as ``prsa frf``: :func:`comparisons.frf.spec.plan_run`):

1. the preloaded linear model at the run's fidelity becomes the contact system
   ``M q'' + C_s q' + K_s q + G^T F(delta0 + G q, G q') = G^T F0 + b A cos(Omega t)``
   (:mod:`mbs_models.contact_system`: the Exudyn vectorized contacts' kinematics and
   law), reduced to its lowest ``reduction`` modes plus static correction modes for
   the force and the sensor;
2. per amplitude, a branch of periodic solutions by harmonic balance with H harmonics
   and pseudo-arclength continuation from the low end of the band to the high end
   (:func:`mbs_models.steady_state.frequency_response`), every point's stability by
   Hill's method, folds, stability changes, the peak, the contact-open fraction and
   the contact-loss onset;
3. the backbone: the nonlinear normal mode of the undamped conservative system
   (damping matrix and contact damping set to zero) by the extended periodic motion
   concept (:func:`mbs_models.steady_state.backbone`), started from the analysed
   linear mode (for the doubled swing pair: the combination the force excites) and
   followed up to ``BACKBONE_REACH`` times the largest response of the mode's branch
   at its highest force amplitude.

The branches and backbones are independent tasks (a backbone waits only for its
mode's highest-amplitude branch); with ``HBMSpec.workers > 1`` they run in that many
worker processes, with the same result as in one process (``prsa hbm --workers``,
default all cores).

The response amplitude is the first-harmonic amplitude of the displacement at the
sensor ``prsa frf`` uses (the screw axis at the last engaged thread, along the
mode's channel: lateral x for the swing, axial z for the axial mode).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np
import threadpoolctl

from mbs_models.checks import check_integer
from mbs_models.contact_system import ReducedContactSystem, contact_system
from mbs_models.linear import LinearModel, build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET, get_preset
from mbs_models.steady_state import Branch, ContactSystem, ContinuationOptions, frequency_response
from mbs_models.steady_state.elastic_friction import hysteretic
from mbs_models.steady_state.jenkins_stability import with_jenkins_stability

from comparisons.frf.spec import BandPlan, FRFRunSpec, LinearFacts, model_options, plan_run
from comparisons.hbm.describe import (change_text, json_value, bifurcation_dict, bifurcation_text, contact_text,
                                      event_dict)
from comparisons.hbm.friction import (DEFAULT_FRICTION_LAW, DEFAULT_FRICTION_VELOCITY_M_PER_S, FrictionDamping,
                                      branch_friction_damping, check_friction, friction_band_hz, friction_facts_text,
                                      friction_reduction, friction_summary, friction_text, stuck_linear_hz, with_friction)
from comparisons.hbm.backbones import BackboneTask, HBMBackbone, analysed_mode_shape, conservative, solve_backbone
from comparisons.hbm.static_state import harmonic_balance_system, nonlinear_nominal_design, static_state_text
from comparisons.runtime.workers import spawn_pool, terminate
from comparisons.output.tables import fixed, number

logger = logging.getLogger(__name__)

#: Default number of harmonics (docs/harmonic_balance.md: the peaks move by less than
#: 0.1 % when H doubles).
DEFAULT_HARMONICS = 5
#: Default number of normal modes of the reduction (plus 2 static correction modes);
#: docs/harmonic_balance.md, convergence in R.
DEFAULT_REDUCTION = 10
#: Largest H and R accepted.
MAX_HARMONICS = 64
MAX_REDUCTION = 200
#: The backbone is followed up to this factor times the largest forced peak response.
BACKBONE_REACH = 1.25
#: Largest number of worker processes accepted.
MAX_WORKERS = 64


@dataclass(frozen=True)
class HBMSpec:
    """What a ``prsa hbm`` run does.

    ``amplitudes_n``, ``band_hz``, ``modes`` and ``lumped_contacts`` mean what they mean
    for ``prsa frf`` (:class:`comparisons.frf.spec.FRFRunSpec`); ``harmonics`` is H,
    ``reduction`` the number of normal modes kept, ``time_samples`` the AFT sampling
    (None: the solver's default, a power of two >= 4 (2H + 1)).  ``model_changes``:
    ``(field, value)`` pairs applied to the preset's model options (e.g. the reading
    ``(("compliance", "series"),)``); the bands and default amplitudes still come from
    the preset's plan, so two readings are driven by the same forces.
    ``friction_coefficient`` mu (0: none), ``friction_law`` (``elastic-coulomb``: a Jenkins
    element whose stuck stiffness is ``friction_stiffness_ratio`` (None: Mindlin's) times the
    normal one; ``regularised-coulomb`` with ``friction_velocity_m_per_s``): friction at every
    contact (:mod:`comparisons.hbm.friction`).
    """

    preset: str = DEFAULT_PRESET
    amplitudes_n: tuple[float, ...] | None = None
    band_hz: tuple[float, float] | None = None
    modes: int = 2
    harmonics: int = DEFAULT_HARMONICS
    reduction: int = DEFAULT_REDUCTION
    lumped_contacts: int | None = FRFRunSpec().lumped_contacts
    time_samples: int | None = None
    backbones: bool = True
    model_changes: tuple[tuple[str, Any], ...] = ()
    workers: int = 1
    friction_coefficient: float = 0.0
    friction_velocity_m_per_s: float = DEFAULT_FRICTION_VELOCITY_M_PER_S
    friction_law: str = DEFAULT_FRICTION_LAW
    friction_stiffness_ratio: float | None = None

    def __post_init__(self) -> None:
        check_friction(self.friction_coefficient, self.friction_velocity_m_per_s, self.friction_law,
                       self.friction_stiffness_ratio)
        check_integer("harmonics", self.harmonics, 1, MAX_HARMONICS)
        check_integer("reduction", self.reduction, 1, MAX_REDUCTION)
        check_integer("workers", self.workers, 1, MAX_WORKERS)
        if self.time_samples is not None:
            check_integer("time_samples", self.time_samples, 2 * self.harmonics + 1, 2**14)
        self.frf_spec()  # validates preset, amplitudes, band, modes, contacts

    def frf_spec(self) -> FRFRunSpec:
        """The FRF run whose plan (modes, bands, amplitudes, force, sensor) this run shares."""
        return FRFRunSpec(preset=self.preset, amplitudes_n=self.amplitudes_n, band_hz=self.band_hz, modes=self.modes,
                          lumped_contacts=self.lumped_contacts)

    def to_dict(self) -> dict[str, Any]:
        return {
            "preset": self.preset,
            "amplitudes_n": None if self.amplitudes_n is None else list(self.amplitudes_n),
            "band_hz": None if self.band_hz is None else list(self.band_hz),
            "modes": self.modes,
            "harmonics": self.harmonics,
            "reduction": self.reduction,
            "lumped_contacts": self.lumped_contacts,
            "time_samples": self.time_samples,
            "model_changes": {k: json_value(v) for k, v in self.model_changes},
        } | ({} if self.friction_coefficient == 0.0 else {
            "friction_coefficient": self.friction_coefficient, "friction_law": self.friction_law,
            "friction_velocity_m_per_s": self.friction_velocity_m_per_s,
            "friction_stiffness_ratio": self.friction_stiffness_ratio})


@dataclass(frozen=True, eq=False)
class HBMBranch:
    """One amplitude's frequency-response branch of one mode (SI inside)."""

    mode: int
    label: str
    amplitude_n: float
    branch: Branch
    wall_s: float
    friction: FrictionDamping | None = None  # with friction: its damping at every point

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.branch.omega_rad_s / (2.0 * math.pi)

    @property
    def response_amplitude_m(self) -> np.ndarray:
        return self.branch.response_amplitude

    @property
    def contact_loss_onset_hz(self) -> float | None:
        """The first point along the continuation path where a contact opens [Hz] (stable
        or not: not a frequency above which contacts stay open; see
        :attr:`contact_open_intervals_hz`)."""
        onset = self.branch.contact_loss_onset
        return None if onset is None else onset.frequency_hz

    @property
    def contact_open_intervals_hz(self) -> list[tuple[float, float]]:
        """Frequency intervals [Hz] over which a stable state has an open contact."""
        return [(lo / (2.0 * math.pi), hi / (2.0 * math.pi)) for lo, hi in self.branch.contact_open_intervals_rad_s]

    def first_harmonic_frf(self, output_row: np.ndarray) -> np.ndarray:
        """The describing-function FRF along the branch: the first harmonic of the
        response per unit force, ``(c a_1 - i c b_1) / A`` [m/N] (phasor convention
        ``Re(H e^{i Omega t})``, the force ``A cos(Omega t)``)."""
        b = self.branch
        n_h = 2 * b.harmonics + 1
        if b.coefficients.shape[0] == 0:  # a branch that found no start solution has no points
            return np.zeros(0, dtype=complex)
        q = b.coefficients.reshape(b.coefficients.shape[0], n_h, -1)
        return (q[:, 1, :] @ output_row - 1j * (q[:, 2, :] @ output_row)) / self.amplitude_n

    def stable_response_at(self, frequency_hz: float) -> list[float]:
        """First-harmonic response amplitudes [m] of the stable branch parts at a frequency
        (linear interpolation within each stable segment; one value per crossing)."""
        f, a, stable = self.frequency_hz, self.response_amplitude_m, self.branch.stable
        out = []
        for i in range(f.size - 1):
            if not (stable[i] and stable[i + 1]):
                continue
            lo, hi = sorted((f[i], f[i + 1]))
            if lo <= frequency_hz <= hi and hi > lo:
                w = (frequency_hz - f[i]) / (f[i + 1] - f[i])
                out.append(float(a[i] + w * (a[i + 1] - a[i])))
        return out

    def to_dict(self) -> dict[str, Any]:
        b = self.branch
        peak = b.peak
        return {
            "mode": self.mode,
            "label": self.label,
            "amplitude_n": self.amplitude_n,
            "points": [
                {"frequency_hz": float(f), "response_amplitude_um": 1e6 * float(a),
                 "stable": bool(s) if b.stability_computed else None,
                 "contact_open_fraction": float(o)} | ({} if self.friction is None else self.friction.point(i))
                for i, (f, a, s, o) in enumerate(zip(self.frequency_hz, b.response_amplitude, b.stable, b.open_fraction))
            ],
            "peak": event_dict(peak),
            "unstable_peak": event_dict(b.unstable_peak),
            "bifurcations": [bifurcation_dict(e) for e in b.bifurcations],
            "folds": [{"frequency_hz": e.frequency_hz, "response_amplitude_um": 1e6 * e.response_amplitude} for e in b.folds],
            "stability_changes": [{"frequency_hz": e.frequency_hz, "response_amplitude_um": 1e6 * e.response_amplitude,
                                   "detail": e.detail} for e in b.stability_changes],
            "contact_open_intervals_hz": [list(iv) for iv in self.contact_open_intervals_hz],
            "contact_loss_onset_along_path_hz": self.contact_loss_onset_hz,
            "contact_loss_onset_hz": self.contact_loss_onset_hz,
            "completed": bool(b.completed),
            "message": b.message,
            "stopped_at_hz": None if b.stop_omega_rad_s is None else b.stop_omega_rad_s / (2.0 * math.pi),
            "wall_s": self.wall_s,
        } | ({} if self.friction is None else {"friction": friction_summary(self, self.friction)})


@dataclass(frozen=True, eq=False)
class HBMResult:
    """All branches and backbones of a ``prsa hbm`` run."""

    spec: HBMSpec
    plans: tuple[BandPlan, ...]
    facts: LinearFacts
    branches: tuple[HBMBranch, ...]
    backbones: tuple[HBMBackbone, ...]
    coordinates: int
    contacts: int
    wall_s: float
    systems: dict[int, ReducedContactSystem] = field(default_factory=dict, repr=False)
    static_state: dict[str, Any] | None = None  # comparisons.hbm.static_state (None: the share's own state)
    friction: dict[str, Any] | None = None  # per mode: the stuck linear frequency and the band [Hz]

    @property
    def linear_hz(self) -> list[float]:
        return [p.linear_hz for p in self.plans]

    @property
    def incomplete(self) -> list[HBMBranch]:
        return [b for b in self.branches if not b.branch.completed]

    def branches_of(self, mode: int) -> list[HBMBranch]:
        return sorted((b for b in self.branches if b.mode == mode), key=lambda b: b.amplitude_n)

    def frf_records(self) -> list[Any]:
        """Every branch's describing-function FRF as a :class:`comparisons.measured.files.MeasuredFRF`
        (for UFF 58 / CSV export); points in path order, so a branch that folds back is
        cut into its monotonic pieces."""
        from comparisons.measured.files import MeasuredFRF

        out = []
        for hb in self.branches:
            system = self.systems[hb.mode].system
            f, h = hb.frequency_hz, hb.first_harmonic_frf(system.output_row)
            plan = next(p for p in self.plans if p.mode == hb.mode)
            pieces = np.split(np.arange(f.size), np.flatnonzero(np.diff(np.sign(np.diff(f))) != 0) + 1)
            for k, idx in enumerate(pieces):
                idx = idx[np.argsort(f[idx])]
                if idx.size >= 3 and np.all(np.diff(f[idx]) > 0):
                    name = f"f{hb.mode} {hb.label} {hb.amplitude_n:g} N HB first harmonic" + (f" part {k + 1}" if len(pieces) > 1 else "")
                    out.append(MeasuredFRF(name, f[idx], h[idx], plan.channel))  # type: ignore[arg-type]
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa hbm --json`` (public keys of the issue first)."""
        return {
            "preset": self.spec.preset,
            "fitted_parameters": get_preset(self.spec.preset).fitted_parameters(),
            "harmonics": self.spec.harmonics,
            "reduction": self.spec.reduction,
            "normal_modes_kept": {str(k): v for k, v in self.normal_modes_kept.items()},
            "linear_hz": self.linear_hz,
            "branches": [b.to_dict() for b in self.branches],
            "backbones": [b.to_dict() for b in self.backbones],
            "coordinates": self.coordinates,
            "contacts": self.contacts,
            "time_samples": self.branches[0].branch.time_samples if self.branches else None,
            "spec": self.spec.to_dict(),
            "bands": [{"mode": p.mode, "label": p.label, "low_hz": p.low_hz, "high_hz": p.high_hz,
                       "force_direction": list(p.force_direction), "contact_loss_force_n": p.contact_loss_force_n}
                      for p in self.plans],
            "wall_s": self.wall_s,
        } | ({} if self.static_state is None else {"static_state": self.static_state}) | (
            {} if self.friction is None else {"friction": self.friction})

    @property
    def normal_modes_kept(self) -> dict[int, int]:
        """Per analysed mode the normal modes of its reduction: ``spec.reduction``, or more
        where a degenerate pair was kept whole (:func:`mbs_models.contact_system.reduce_contact_system`)."""
        return {mode: reduced.reduction.normal_modes for mode, reduced in sorted(self.systems.items())}

    def reduction_text(self) -> str:
        """E.g. ``10 modes (11 kept: a degenerate pair whole) + 2 static corrections (13 coordinates)``."""
        kept = sorted(set(self.normal_modes_kept.values()))
        extra = ("" if not kept or kept == [self.spec.reduction] else
                 f" ({'/'.join(str(k) for k in kept)} kept: a degenerate pair whole)")
        return f"{self.spec.reduction} modes{extra} + 2 static corrections ({self.coordinates} coordinates)"

    def to_text(self) -> str:
        lines = [
            f"PRSA harmonic balance: preset {self.spec.preset}, H = {self.spec.harmonics}, reduction "
            f"{self.reduction_text()}, {self.contacts} contacts, {self.wall_s:.1f} s",
        ]
        lines += [] if self.static_state is None else ["  static state: " + static_state_text(self.static_state)]
        if self.spec.model_changes:
            lines.append("  model changes (the bands and default forces are the preset's): " + ", ".join(
                f"{k} = {change_text(v)}" for k, v in self.spec.model_changes))
        for plan in self.plans:
            preset = " (the preset's model)" if self.spec.model_changes else ""
            lines.append(f"  f{plan.mode} ({plan.label}): linear{preset} {fixed(plan.linear_hz, 2)} Hz, band "
                         f"{fixed(plan.low_hz, 1)}–{fixed(plan.high_hz, 1)} Hz")
            lines += friction_facts_text((self.friction or {}).get(str(plan.mode)))
            for b in self.branches_of(plan.mode):
                br = b.branch
                peak, unstable = br.peak, br.unstable_peak
                folds = ("folds at " + ", ".join(fixed(e.frequency_hz, 1) for e in br.folds) + " Hz") if br.folds else "no fold"
                status = "" if br.completed else f"  [stopped at {fixed((br.stop_omega_rad_s or 0) / (2 * math.pi), 1)} Hz: {br.message}]"
                largest = (f"largest unstable {number(1e6 * unstable.response_amplitude)} µm at "
                           f"{fixed(unstable.frequency_hz, 2)} Hz" if unstable is not None else "no unstable point")
                largest = largest if br.stability_computed else "stability not computed"
                lines.append(
                    f"    {number(b.amplitude_n):>6} N: peak ({'stable' if br.stability_computed else 'stability not computed'}) "
                    f"{fixed(peak.frequency_hz if peak else None, 2)} Hz, "
                    f"{number(1e6 * peak.response_amplitude if peak else None)} µm; {largest}; {folds}; "
                    + (f"unstable points {int(np.count_nonzero(~br.stable))}/{br.stable.size}" if br.stability_computed
                       else f"{br.stable.size} points") + status
                )
                lines.append(f"            {contact_text(b)}")
                lines += [] if b.friction is None else [f"            {friction_text(b)}"]
                for e in br.bifurcations:
                    if e.type != "fold":
                        lines.append(f"            {bifurcation_text(e)}")
        if self.spec.friction_coefficient > 0.0:
            lines.append("  no backbone: a backbone is a conservative system's, and friction is not conservative")
        for bb in self.backbones:
            f = bb.frequency_hz
            lines.append(f"  backbone f{bb.mode} ({bb.label}): {fixed(f[0] if f.size else None, 2)} → "
                         f"{fixed(f[-1] if f.size else None, 2)} Hz up to "
                         f"{number(1e6 * bb.backbone.response_amplitude[-1] if f.size else None)} µm"
                         + ("" if bb.backbone.completed else f" [{bb.backbone.message}]"))
        return "\n".join(lines)


def sensor_rows(model: LinearModel, plan: BandPlan, force_z_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(force row b, response row c) of a plan: the FRF runs' force point and sensor."""
    b = np.asarray(plan.force_direction) @ model.point_map(force_z_m)
    axis = np.array([0.0, 0.0, 1.0]) if plan.channel == "axial" else np.array([1.0, 0.0, 0.0])
    c = axis @ model.point_map(float(model.mesh.thread_z_m[-1]))
    return b, c


@dataclass(frozen=True, eq=False)
class BranchTask:
    """One amplitude branch to solve (picklable: it goes to a worker process)."""

    mode: int
    label: str
    amplitude_n: float
    system: ContactSystem
    band_rad_s: tuple[float, float]
    harmonics: int
    time_samples: int | None
    coordinate_labels: tuple[str, ...] | None = None
    stability_method: str = "hill"  # the Floquet method (mbs_models.steady_state.stability.STABILITY_METHODS)
    stability: bool = True  # Floquet stability at every point
    max_step: float = ContinuationOptions().max_step  # scaled arclength (friction's wider band: shorter)

    @property
    def title(self) -> str:
        return f"f{self.mode} ({self.label}) at {self.amplitude_n:g} N"


def solve_branch(task: BranchTask) -> HBMBranch:
    """The frequency-response branch of one task (in this process or a worker)."""
    t0 = time.perf_counter()
    with threadpoolctl.threadpool_limits(1):
        branch = frequency_response(task.system, task.amplitude_n, task.band_rad_s, harmonics=task.harmonics,
                                    time_samples=task.time_samples, coordinate_labels=task.coordinate_labels,
                                    stability_method=task.stability_method, stability=task.stability,  # type: ignore[arg-type]
                                    options=ContinuationOptions(initial_step=min(0.02, task.max_step), max_step=task.max_step))
        if hysteretic(task.system.friction):  # the Jenkins element's Floquet multipliers, its sliders in the state
            branch = with_jenkins_stability(task.system, branch)
        friction = branch_friction_damping(task.system, branch)
    return HBMBranch(task.mode, task.label, float(task.amplitude_n), branch, time.perf_counter() - t0, friction)


def run_hbm(
    design: PRSADesign,
    spec: HBMSpec = HBMSpec(),
    progress: Callable[[str], None] | None = None,
) -> HBMResult:
    """Branches and backbones of every analysed mode (module docstring).

    With ``spec.workers > 1`` the branches and backbones are solved in that many
    worker processes (spawned, one BLAS thread each, :mod:`comparisons.runtime.workers`);
    every task is the same function of the same inputs, so the result equals the
    one-process run exactly.  ``progress(label)`` is called before each branch or
    backbone in one process, and as each one finishes with workers (the CLI shows
    it).  A branch that does not converge is returned with ``completed=False``, the
    point where it stopped and why (never an exception).  Ctrl-C terminates the
    workers and raises KeyboardInterrupt.
    """
    # small dense matrices: one BLAS thread (several spin-wait badly on a loaded machine)
    with threadpoolctl.threadpool_limits(1):
        return _run_hbm(design, spec, progress)


def _backbone_task(plan: BandPlan, reduced: ReducedContactSystem, top: HBMBranch, spec: HBMSpec) -> BackboneTask:
    """The backbone of ``plan``'s mode, followed up to BACKBONE_REACH times the largest
    response of ``top``, the mode's branch at its highest force amplitude."""
    reach = float(np.max(top.branch.response_amplitude)) if top.branch.response_amplitude.size else 0.0
    phi = analysed_mode_shape(reduced, plan.linear_hz)
    if reach <= 0.0:
        reach = abs(float(reduced.system.output_row @ phi)) * 1e-6
    return BackboneTask(plan.mode, plan.label, conservative(reduced.system), phi, BACKBONE_REACH * reach,
                        spec.harmonics, spec.time_samples)


def _top_index(tasks: list[BranchTask], mode: int) -> int:
    """Index of the mode's highest-amplitude branch task (the first of equal ones)."""
    indices = [k for k, t in enumerate(tasks) if t.mode == mode]
    return max(indices, key=lambda k: (tasks[k].amplitude_n, -k))


def _run_hbm(design: PRSADesign, spec: HBMSpec, progress: Callable[[str], None] | None) -> HBMResult:
    started = time.perf_counter()
    # a backbone is of the conservative system: with friction (not conservative) none is run
    spec = replace(spec, backbones=spec.backbones and spec.friction_coefficient == 0.0)
    frf_spec = spec.frf_spec()
    plans, facts = plan_run(design, frf_spec)
    tasks = sum(len(plan.amplitudes_n) + (1 if spec.backbones else 0) for plan in plans)
    pool = spawn_pool(min(spec.workers, tasks)) if spec.workers > 1 and tasks > 1 else None
    try:
        options = replace(model_options(frf_spec), **dict(spec.model_changes))
        nominal_design = nonlinear_nominal_design(design, options.preload_arrangement, options.roller_axial)
        model = build_linear_model(nominal_design, options)
        systems: dict[int, ReducedContactSystem] = {}
        branch_tasks: list[BranchTask] = []
        coordinates, contacts, static_state = 0, 0, None
        friction_facts: dict[str, Any] = {}
        for plan in plans:
            rows = sensor_rows(model, plan, frf_spec.force_z_m)
            nominal = with_friction(contact_system(model, *rows), model, spec.friction_coefficient,
                                    spec.friction_velocity_m_per_s, spec.friction_law, spec.friction_stiffness_ratio)
            full, static_state = harmonic_balance_system(design, model, *rows, nominal=nominal)
            reduced = friction_reduction(full, min(spec.reduction, full.coordinate_count), model)
            systems[plan.mode] = reduced
            coordinates, contacts = reduced.system.coordinate_count, full.contact_count
            low_hz, high_hz = plan.low_hz, plan.high_hz
            if reduced.system.friction is not None:
                stuck = stuck_linear_hz(reduced.system, analysed_mode_shape(reduced, plan.linear_hz))
                if spec.band_hz is None:
                    low_hz, high_hz = friction_band_hz(plan, stuck)
                friction_facts[str(plan.mode)] = {"stuck_linear_hz": stuck,
                                                  "band_hz": None if spec.band_hz else [low_hz, high_hz]}
            band = (2.0 * math.pi * low_hz, 2.0 * math.pi * high_hz)
            branch_tasks += [BranchTask(plan.mode, plan.label, float(a), reduced.system, band, spec.harmonics,
                                        spec.time_samples, reduced.coordinate_names,
                                        stability=not hysteretic(reduced.system.friction),
                                        max_step=ContinuationOptions().max_step * min(1.0, (plan.high_hz - plan.low_hz)
                                                                                     / (high_hz - low_hz)) ** 0.5)
                             for a in plan.amplitudes_n]
        if pool is None:
            branches, backbones = _solve_here(plans, systems, branch_tasks, spec, progress)
        else:
            branches, backbones = _solve_in_pool(pool, min(spec.workers, tasks), plans, systems, branch_tasks, spec, progress)
    except BaseException:
        if pool is not None:
            terminate(pool)
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    for br in branches:
        if not br.branch.completed:
            logger.warning("f%d at %g N stopped at %.2f Hz: %s", br.mode, br.amplitude_n,
                           (br.branch.stop_omega_rad_s or 0.0) / (2 * math.pi), br.branch.message)
    return HBMResult(spec, tuple(plans), facts, tuple(branches), tuple(backbones), coordinates, contacts,
                     time.perf_counter() - started, systems, static_state, friction_facts or None)


def _solve_here(plans: list[BandPlan], systems: dict[int, ReducedContactSystem], branch_tasks: list[BranchTask],
                spec: HBMSpec, progress: Callable[[str], None] | None) -> tuple[list[HBMBranch], list[HBMBackbone]]:
    branches: list[HBMBranch] = []
    backbones: list[HBMBackbone] = []
    for plan in plans:
        solved = {}
        for k, task in enumerate(branch_tasks):
            if task.mode == plan.mode:
                if progress is not None:
                    progress(task.title)
                solved[k] = solve_branch(task)
        branches += solved.values()
        if spec.backbones and solved:
            bb_task = _backbone_task(plan, systems[plan.mode], solved[_top_index(branch_tasks, plan.mode)], spec)
            if progress is not None:
                progress(bb_task.title)
            backbones.append(solve_backbone(bb_task))
    return branches, backbones


def _solve_in_pool(pool: Any, workers: int, plans: list[BandPlan], systems: dict[int, ReducedContactSystem],
                   branch_tasks: list[BranchTask], spec: HBMSpec,
                   progress: Callable[[str], None] | None) -> tuple[list[HBMBranch], list[HBMBackbone]]:
    """Every task in the pool; at most ``workers`` in flight, so that a backbone (which
    needs its mode's branches) starts as soon as it can instead of queueing behind the
    other mode's branches."""
    import concurrent.futures

    modes = [plan.mode for plan in plans if any(t.mode == plan.mode for t in branch_tasks)]
    tops = {_top_index(branch_tasks, mode): mode for mode in modes}
    # each mode's highest-amplitude branch first: its backbone waits for it
    order = list(tops) + [k for k in range(len(branch_tasks)) if k not in tops]
    queue: list[tuple[int, BranchTask | BackboneTask]] = [(k, branch_tasks[k]) for k in order]
    branches: dict[int, HBMBranch] = {}
    backbones: dict[int, HBMBackbone] = {}
    running: dict[Any, tuple[int, BranchTask | BackboneTask]] = {}
    total = len(branch_tasks) + (len(modes) if spec.backbones else 0)
    finished = 0
    while queue or running:
        while queue and len(running) < workers:
            k, task = queue.pop(0)
            function = solve_branch if isinstance(task, BranchTask) else solve_backbone
            running[pool.submit(function, task)] = (k, task)
        done, _ = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
        for future in done:
            k, task = running.pop(future)
            result = future.result()
            finished += 1
            if progress is not None:
                progress(f"{task.title} done in {result.wall_s:.1f} s ({finished} of {total})")
            if isinstance(task, BranchTask):
                branches[k] = result
                if spec.backbones and k in tops:  # first in the queue: the backbone ends the run
                    plan = next(p for p in plans if p.mode == task.mode)
                    queue.insert(0, (-1, _backbone_task(plan, systems[task.mode], result, spec)))
            else:
                backbones[task.mode] = result
    return [branches[k] for k in sorted(branches)], [backbones[mode] for mode in modes if mode in backbones]
