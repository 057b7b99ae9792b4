"""The independent check of the harmonic balance: Exudyn steady states in the time domain.

For each branch (mode, amplitude) of a :class:`comparisons.hbm.solve.HBMResult` a set of
periodic solutions is picked (:func:`check_points`): without folds, the peak and both
flanks (6 points within a few half-power bandwidths); with folds, one point below and
one above the multi-valued region and, inside it, a point on each of the three
branches (upper stable, middle unstable, lower stable) at two frequencies.  Each is
simulated in the Exudyn model at the fidelity of ``prsa frf`` (the nonlinear multibody
model: by default the component-mode reduced screw, rigid rollers, the unilateral Hertz
spring-dampers):

* the force ``A cos(2 pi f t)`` at the FRF runs' force point, started from the HB
  solution at t = 0 (its displacement and velocity expanded from the reduced
  coordinates to the linear model's DOF and mapped to Exudyn's coordinates,
  :func:`mbs_models.exudyn.ode2_offset_from_linear`);
* ``settle_periods`` periods to let the difference between the reduced HB model and
  the full model decay (several time constants ``1 / (zeta omega)``), then the first
  harmonic of the sensor displacement by least squares over two successive windows
  of ``measure_periods`` periods each; *settled* when the two agree within
  ``settle_tolerance``;
* the time step ``1 / (steps_per_period f)``: 128 steps per period put the
  generalised-alpha period error at about ``(2 pi / 128)^2 / 12 = 2e-4``, which moves
  an amplitude on the steepest flank of a 2 %-damped resonance by about 0.5 % (at the
  ``prsa frf`` step, omega h = 0.15, it would be ~4 %).

Verdicts: a point started on a **stable** HB solution *agrees* when the settled
time-domain amplitude is within ``tolerance`` (2 %) of it.  A point started on an
**unstable** one is seeded with a small perturbation (``seed`` of the response
amplitude, spread at random over the reduced modes: the unstable direction may be
one the periodic solution does not excite at all, e.g. lateral motion of an axial
response) and run for as long as the HB's largest Floquet exponent needs to grow it
to half the response (at most ``max_unstable_periods``); it must leave: *left the
unstable branch* when its first harmonic moved by more than ``tolerance`` or the
motion off the response channel grew more than tenfold.  Anything else is a
disagreement (or *not settled* when a stable start's windows still differ, *undecided*
when an unstable start's exponent is too small to act within the limit).

Where an unstable start leaves a Neimark–Sacker-unstable branch, the motion it settles on
(quasi-periodic: its envelope and second frequency) is :mod:`comparisons.hbm.quasiperiodic`,
which reuses this module's models, initial states, seeds and process pool.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Iterator, Literal, Sequence

import numpy as np

from mbs_models.parameters import PRSADesign

from mbs_models.design_files import design_from_dict, design_to_toml

from comparisons.hbm.solve import HBMBranch, HBMResult
from comparisons.frf.spec import BandPlan, FRFRunSpec, model_options
from comparisons.output.tables import fixed, number, percent

logger = logging.getLogger(__name__)

Verdict = Literal["agrees", "left the unstable branch", "disagrees", "not settled", "undecided", "failed"]


@dataclass(frozen=True)
class CheckSettings:
    """Time-domain settings of the check (module docstring)."""

    steps_per_period: int = 128
    settle_periods: float | None = None  # None: 6 time constants 1 / (zeta omega), at least 30 periods
    measure_periods: int = 8
    tolerance: float = 0.02
    settle_tolerance: float = 0.005
    seed: float = 0.02
    max_unstable_periods: float = 200.0
    include_unstable: bool = True
    few_points: bool = False

    def unstable_periods_for(self, growth_rate_per_s: float, frequency_hz: float) -> float:
        """Periods for a perturbation of ``seed`` to grow to half the response at ``growth_rate``."""
        if growth_rate_per_s <= 0.0:
            return self.max_unstable_periods
        need = math.log(0.5 / self.seed) / growth_rate_per_s * frequency_hz + 2 * self.measure_periods
        return float(min(self.max_unstable_periods, max(need, 30.0)))

    def settle_for(self, damping_ratio: float) -> float:
        if self.settle_periods is not None:
            return float(self.settle_periods)
        return max(30.0, math.ceil(6.0 / (2.0 * math.pi * max(damping_ratio, 1e-3))))


@dataclass(frozen=True)
class CheckPoint:
    """One time-domain steady state against the HB solution it started from (SI)."""

    mode: int
    label: str
    amplitude_n: float
    frequency_hz: float
    linear_hz: float
    started_stable: bool
    hb_amplitude_m: float
    stable_hb_amplitudes_m: tuple[float, ...]
    time_domain_amplitude_m: float | None
    window_change: float | None
    contact_lost: bool | None
    hb_open_fraction: float
    completed: bool
    message: str
    wall_s: float
    tolerance: float
    settle_tolerance: float
    growth_rate_per_s: float = 0.0
    off_channel_growth: float | None = None
    periods: float = 0.0
    decidable: bool = True

    @property
    def settled(self) -> bool:
        return self.window_change is not None and abs(self.window_change) <= self.settle_tolerance

    @property
    def rel_error(self) -> float | None:
        """Relative difference of the time domain from the stable HB amplitude it is closest to."""
        if self.time_domain_amplitude_m is None or not self.stable_hb_amplitudes_m:
            return None
        nearest = min(self.stable_hb_amplitudes_m, key=lambda a: abs(a - self.time_domain_amplitude_m))
        return self.time_domain_amplitude_m / nearest - 1.0

    @property
    def verdict(self) -> Verdict:
        if not self.completed or self.time_domain_amplitude_m is None:
            return "failed"
        moved = abs(self.time_domain_amplitude_m / self.hb_amplitude_m - 1.0)
        if self.started_stable:
            if not self.settled:
                return "not settled"
            return "agrees" if moved <= self.tolerance else "disagrees"
        grew = self.off_channel_growth is not None and self.off_channel_growth > 10.0
        if moved > self.tolerance or grew:
            return "left the unstable branch"
        return "disagrees" if self.decidable else "undecided"

    def to_dict(self) -> dict[str, Any]:
        return {
            "mode": self.mode,
            "label": self.label,
            "amplitude_n": self.amplitude_n,
            "frequency_hz": self.frequency_hz,
            "started_stable": self.started_stable,
            "hb_response_amplitude_um": 1e6 * self.hb_amplitude_m,
            "stable_hb_response_amplitudes_um": [1e6 * a for a in self.stable_hb_amplitudes_m],
            "time_domain_response_amplitude_um": None if self.time_domain_amplitude_m is None else 1e6 * self.time_domain_amplitude_m,
            "rel_error": self.rel_error,
            "window_change": self.window_change,
            "settled": self.settled,
            "contact_lost": self.contact_lost,
            "hb_contact_open_fraction": self.hb_open_fraction,
            "verdict": self.verdict,
            "floquet_growth_rate_per_s": self.growth_rate_per_s,
            "off_channel_growth": self.off_channel_growth,
            "periods": self.periods,
            "completed": self.completed,
            "message": self.message,
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True, eq=False)
class HBMCheck:
    """All check points of a run."""

    points: tuple[CheckPoint, ...]
    settings: CheckSettings
    wall_s: float
    workers: int

    @property
    def tolerance(self) -> float:
        return self.settings.tolerance

    def points_of(self, mode: int) -> list[CheckPoint]:
        return [p for p in self.points if p.mode == mode]

    @property
    def passed(self) -> bool:
        """Every stable start agrees and no unstable start stayed (undecided ones, whose
        exponent is too small to act within the run, do not count against it)."""
        return bool(self.points) and all(p.verdict in ("agrees", "left the unstable branch", "undecided") for p in self.points)

    @property
    def max_stable_error(self) -> float | None:
        errors = [abs(p.time_domain_amplitude_m / p.hb_amplitude_m - 1.0) for p in self.points
                  if p.started_stable and p.time_domain_amplitude_m is not None]
        return max(errors) if errors else None

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "tolerance": self.tolerance,
            "max_stable_error": self.max_stable_error,
            "steps_per_period": self.settings.steps_per_period,
            "points": [p.to_dict() for p in self.points],
            "wall_s": self.wall_s,
            "workers": self.workers,
        }

    def to_text(self) -> str:
        lines = [f"Exudyn time-domain steady states against the HB branches (tolerance ±{100 * self.tolerance:g} %): "
                 f"{'all agree' if self.passed else 'NOT all agree'}, {len(self.points)} points, {self.wall_s:.0f} s"]
        for p in self.points:
            td = None if p.time_domain_amplitude_m is None else 1e6 * p.time_domain_amplitude_m
            lines.append(
                f"  f{p.mode} {number(p.amplitude_n):>5} N {fixed(p.frequency_hz, 2):>8} Hz, started {'stable  ' if p.started_stable else 'unstable'}"
                f" {number(1e6 * p.hb_amplitude_m):>7} µm -> {number(td):>7} µm ({percent(p.rel_error)} from the nearest stable HB): {p.verdict}"
            )
        return "\n".join(lines)


# -- choosing the points ------------------------------------------------------------------
def _segments(branch: HBMBranch) -> list[np.ndarray]:
    """Index runs of the path between folds (monotonic in frequency)."""
    f = branch.frequency_hz
    turns = np.flatnonzero(np.diff(np.sign(np.diff(f))) != 0) + 1
    return [idx for idx in np.split(np.arange(f.size), turns) if idx.size]


def _nearest(indices: np.ndarray, f: np.ndarray, target: float) -> int:
    return int(indices[np.argmin(np.abs(f[indices] - target))])


def check_points(branch: HBMBranch, damping_ratio: float, few: bool = False) -> list[int]:
    """Indices of branch points to check (module docstring), distinct, in path order.

    ``few``: the report's shorter set -- without folds the peak and one half-power
    width either side (3), with folds one point below and one above the region and,
    inside it, one point on each branch at its middle (5).
    """
    b = branch.branch
    f = branch.frequency_hz
    if f.size == 0:
        return []
    all_idx = np.arange(f.size)
    width = max(damping_ratio, 1e-3) * (b.peak.frequency_hz if b.peak else float(np.median(f)))
    chosen: list[int] = []
    folds = sorted(e.frequency_hz for e in b.folds)
    if len(folds) >= 2:
        f_low, f_high = folds[0], folds[-1]
        chosen.append(_nearest(all_idx, f, f_low - width))
        chosen.append(_nearest(all_idx, f, f_high + width))
        targets = (0.5 * (f_low + f_high),) if few else (0.5 * (f_low + f_high), f_low + 0.25 * (f_high - f_low))
        for target in targets:
            for segment in _segments(branch):
                lo, hi = f[segment].min(), f[segment].max()
                if lo <= target <= hi:
                    chosen.append(_nearest(segment, f, target))
    else:
        peak = b.peak.frequency_hz if b.peak else float(f[int(np.argmax(b.response_amplitude))])
        for offset in ((-1.0, 0.0, 1.0) if few else (-3.0, -1.0, 0.0, 0.5, 1.0, 3.0)):
            chosen.append(_nearest(all_idx, f, peak + offset * width))
    return sorted(set(chosen))


# -- the time-domain runs -------------------------------------------------------------------
@dataclass(frozen=True)
class _Task:
    design_toml: str
    frf_spec: FRFRunSpec
    plan: BandPlan
    amplitude_n: float
    frequency_hz: float
    displacement: np.ndarray
    velocity: np.ndarray
    periods: float
    measure_periods: int
    steps_per_period: int


_MODELS: dict[Any, Any] = {}


class _Force:
    def __init__(self) -> None:
        self.amplitude = 0.0
        self.omega = 0.0

    def __call__(self, t: float) -> float:
        return self.amplitude * math.cos(self.omega * t)


def _model_for(task: _Task) -> tuple[Any, _Force]:
    """The Exudyn model of a task's mode (built once per process and mode)."""
    import tomllib

    from mbs_models.exudyn import Actuation, build_exudyn_model, quiet_console, solve_preload

    key = (task.design_toml, task.frf_spec, task.plan.mode)
    if key not in _MODELS:
        quiet_console()
        design = design_from_dict(tomllib.loads(task.design_toml))
        force = _Force()
        actuation = Actuation(force, z_m=task.frf_spec.force_z_m, direction=tuple(task.plan.force_direction))
        model = build_exudyn_model(design, model_options(task.frf_spec), actuation=actuation, user_function="vectorized")
        solve_preload(model, check_eigenvalues=False)
        _MODELS.clear()
        _MODELS[key] = (model, force)
    return _MODELS[key]


def first_harmonic_amplitude(time_s: np.ndarray, signal: np.ndarray, frequency_hz: float) -> float:
    """Least-squares amplitude of ``a cos(w t) + b sin(w t) + c`` on a record."""
    w = 2.0 * math.pi * frequency_hz
    basis = np.stack([np.cos(w * time_s), np.sin(w * time_s), np.ones_like(time_s)], axis=1)
    (a, b, _), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return float(math.hypot(a, b))


def run_task(task: _Task) -> tuple[float | None, float | None, bool | None, bool, str, float, float | None]:
    """(amplitude [m], relative change between the two windows, contact lost, completed, message, wall [s],
    growth of the motion off the response channel from the first to the last window)."""
    from mbs_models.exudyn import ode2_offset_from_linear, simulate

    started = time.perf_counter()
    model, force = _model_for(task)
    force.amplitude, force.omega = task.amplitude_n, 2.0 * math.pi * task.frequency_hz
    period = 1.0 / task.frequency_hz
    total = task.periods
    step = period / task.steps_per_period
    offset = ode2_offset_from_linear(model, task.displacement, task.velocity)
    record = simulate(model, total * period, step, output_every=max(1, task.steps_per_period // 32),
                      check_contacts_every_step=True, adaptive_step=True, initial_offset=offset)
    wall = time.perf_counter() - started
    if not record.completed:
        return None, None, record.contact_lost, False, record.message, wall, None
    channel = 2 if task.plan.channel == "axial" else 0
    off = [k for k in (0, 1, 2) if k != channel]
    t, y = record.time_s, record.displacement_m[:, channel]
    end = t[-1]
    windows = []
    for k in (2, 1):
        mask = (t >= end - k * task.measure_periods * period - 1e-12) & (t <= end - (k - 1) * task.measure_periods * period + 1e-12)
        windows.append(first_harmonic_amplitude(t[mask], y[mask], task.frequency_hz))
    change = windows[1] / windows[0] - 1.0 if windows[0] > 0 else None
    first = t <= task.measure_periods * period
    last = t >= end - task.measure_periods * period
    rms = lambda mask: float(np.sqrt(np.mean(record.displacement_m[mask][:, off] ** 2)))  # noqa: E731
    growth = rms(last) / rms(first) if rms(first) > 0 else None
    return windows[1], change, record.contact_lost, True, record.message, wall, growth


def _initial_state(result: HBMResult, branch: HBMBranch, index: int, model_dofs: int, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and velocity at t = 0 of a branch point on the linear model's full DOF vector."""
    b = branch.branch
    n_h = 2 * b.harmonics + 1
    q = b.coefficients[index].reshape(n_h, -1)
    omega = float(b.omega_rad_s[index])
    harmonics = np.arange(1, b.harmonics + 1)
    eta0 = q[0] + q[1::2].sum(axis=0)                      # cos terms at tau = 0
    eta_dot0 = omega * (harmonics[:, None] * q[2::2]).sum(axis=0)  # d/dt of b_h sin(h Omega t)
    reduced = result.systems[branch.mode]
    disp, vel = np.zeros(model_dofs), np.zeros(model_dofs)
    disp[free] = reduced.expand(eta0)
    vel[free] = reduced.expand(eta_dot0)
    return disp, vel


def _seed(result: HBMResult, branch: HBMBranch, index: int, seed: float, model_dofs: int, free: np.ndarray) -> np.ndarray:
    """A perturbation of the displacement: random reduced-mode amplitudes (fixed seed)
    scaled so that its RMS response at the sensor row is ``seed`` times the HB amplitude;
    every reduced mode, so also directions the periodic solution does not excite."""
    reduced = result.systems[branch.mode]
    rng = np.random.default_rng(12345 + index)
    eta = rng.standard_normal(reduced.system.coordinate_count)
    row = reduced.system.output_row
    gain = max(abs(float(row @ eta)), 1e-3 * float(np.linalg.norm(row)) * float(np.linalg.norm(eta)))
    out = np.zeros(model_dofs)
    out[free] = reduced.expand(eta * (seed * float(branch.branch.response_amplitude[index]) / gain))
    return out


def time_domain_model(design: PRSADesign, result: HBMResult) -> tuple[Any, Any]:
    """``(frf_spec, linear model)`` of the time domain that checks ``result``: the run's own
    model (a reading's compliance, ...); its plan stays the base run's, as the harmonic
    balance planned it, and the time-domain model carries the changes."""
    from mbs_models.linear import build_linear_model

    frf_spec = result.spec.frf_spec()
    if result.spec.model_changes:
        frf_spec = replace(frf_spec, model_changes=result.spec.model_changes)
    return frf_spec, build_linear_model(design, model_options(frf_spec))


def selected_branches(result: HBMResult, amplitudes: Callable[[BandPlan], Sequence[float]] | None
                      ) -> Iterator[tuple[BandPlan, HBMBranch]]:
    """``(plan, branch)`` of every branch of ``result``, or of the amplitudes
    ``amplitudes(plan)`` selects per mode."""
    for plan in result.plans:
        wanted = None if amplitudes is None else set(amplitudes(plan))
        for branch in result.branches_of(plan.mode):
            if wanted is None or branch.amplitude_n in wanted:
                yield plan, branch


def run_check(
    design: PRSADesign,
    result: HBMResult,
    settings: CheckSettings = CheckSettings(),
    *,
    amplitudes: Callable[[BandPlan], Sequence[float]] | None = None,
    workers: int = 1,
    progress: Callable[[str], None] | None = None,
) -> HBMCheck:
    """Time-domain steady states at the check points of every branch (module docstring).

    ``amplitudes(plan)`` selects the branches to check (default: all).
    """
    started = time.perf_counter()
    frf_spec, model = time_domain_model(design, result)
    text = design_to_toml(design)
    tasks: list[_Task] = []
    meta: list[tuple[HBMBranch, int, BandPlan]] = []
    for plan, branch in selected_branches(result, amplitudes):
        for index in check_points(branch, plan.damping_ratio, settings.few_points):
            stable = bool(branch.branch.stable[index])
            if not stable and not settings.include_unstable:
                continue
            disp, vel = _initial_state(result, branch, index, model.layout.total, model.free)
            frequency = float(branch.frequency_hz[index])
            if stable:
                periods = settings.settle_for(plan.damping_ratio) + 2 * settings.measure_periods
            else:
                disp = disp + _seed(result, branch, index, settings.seed, model.layout.total, model.free)
                periods = settings.unstable_periods_for(float(branch.branch.max_floquet_real[index]), frequency)
            tasks.append(_Task(text, frf_spec, plan, branch.amplitude_n, frequency, disp, vel, periods,
                               settings.measure_periods, settings.steps_per_period))
            meta.append((branch, index, plan))
    outputs = _map(tasks, workers, progress)
    points = []
    for (branch, index, plan), task, (amplitude, change, lost, completed, message, wall, growth) in zip(meta, tasks, outputs):
        b = branch.branch
        rate = float(b.max_floquet_real[index])
        points.append(CheckPoint(
            mode=plan.mode, label=plan.label, amplitude_n=branch.amplitude_n, frequency_hz=task.frequency_hz,
            linear_hz=plan.linear_hz, started_stable=bool(b.stable[index]), hb_amplitude_m=float(b.response_amplitude[index]),
            stable_hb_amplitudes_m=tuple(branch.stable_response_at(task.frequency_hz)), time_domain_amplitude_m=amplitude,
            window_change=change, contact_lost=lost, hb_open_fraction=float(b.open_fraction[index]), completed=completed,
            message=message, wall_s=wall, tolerance=settings.tolerance, settle_tolerance=settings.settle_tolerance,
            growth_rate_per_s=rate, off_channel_growth=growth, periods=task.periods,
            decidable=bool(b.stable[index]) or task.periods < settings.max_unstable_periods,
        ))
    return HBMCheck(tuple(points), settings, time.perf_counter() - started, workers)


def _map(tasks: list[_Task], workers: int, progress: Callable[[str], None] | None) -> list[Any]:
    """Run the tasks in this process (one worker) or in a pool of processes."""
    label = lambda t: f"time domain f{t.plan.mode} {t.amplitude_n:g} N at {t.frequency_hz:.2f} Hz"  # noqa: E731
    return _map_function(run_task, tasks, workers, progress, label)


def _map_function(function: Callable[[Any], Any], tasks: list[Any], workers: int,
                  progress: Callable[[str], None] | None, label: Callable[[Any], str]) -> list[Any]:
    """``function`` over the tasks in this process (one worker) or in a pool of processes,
    in order (also :mod:`comparisons.hbm.quasiperiodic`)."""
    if workers <= 1 or len(tasks) <= 1:
        out = []
        for task in tasks:
            if progress is not None:
                progress(label(task))
            out.append(function(task))
        return out
    from comparisons.runtime.workers import map_in_processes

    return map_in_processes(function, tasks, workers, on_done=None if progress is None else (lambda t: progress(label(t))))
