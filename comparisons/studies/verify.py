"""Analytic verification: a mass on one preloaded Hertz contact (``prsa verify hertz-oscillator``).

The oscillator ``m x'' + c x' + k (delta0 + x)^1.5 = F0 + F(t)`` is built in Exudyn
with the same contact law, preload solve and time integration as the PRSA model
(:func:`mbs_models.exudyn.build_hertz_oscillator`) and run through the same
sweep / FFT / envelope pipeline as ``prsa frf``.  Closed forms it must reproduce:

* small-amplitude frequency ``f0 = sqrt(1.5 F0 / (m delta0)) / (2 pi)`` with
  ``delta0 = (F0 / k)^(2/3)`` (tangent stiffness ``1.5 F0 / delta0``);
* the backbone ``f / f0 = 1 - (A / delta0)^2 / 24`` (Lindstedt-Poincare, see
  :mod:`comparisons.frf.nonlinear`): the fitted coefficient must be within 10 % of 1/24 (the
  harmonic balance, without sweep or integrator bias, within 3 %).
  The peaks are the means of the up- and down-sweep envelope peaks (the
  sweep-rate shift moves them in opposite directions), and f0 is the linearised
  frequency as the trapezoidal rule reproduces it, ``(2/h) atan(w0 h / 2)``;
* above a forcing threshold the up and down sweeps part (a jump).

It runs the production configuration of ``prsa frf``: the vectorized contacts, the
generalised-alpha integrator with spectral radius 0.9, modified Newton with relative
and absolute tolerances 1e-6 / 1e-4 N, contacts checked after every step, adaptive
steps at Newton failures, omega h = 0.15 at the top of the band and the sweep rate
``2 (zeta f)^2``.  Where it differs, and why: a narrower band (-6 % / +3 % around f0,
the oscillator has one mode), output every 4th step, one degree of freedom instead of
the PRSA, and the backbone reference ``f0 (1 + e(omega_0 h))``, the linear frequency
as the integrator reproduces it (:func:`mbs_models.integrator.generalized_alpha_frequency_error`).

The same oscillator is also solved by the harmonic balance (:mod:`mbs_models.steady_state`,
H = ``harmonics``): its backbone (the nonlinear normal mode) gives the coefficient
without any sweep or integrator bias, and its forced peaks at the backbone levels are
compared with the sweeps' up/down means.

Choice of the levels: with damping ratio zeta the resonant amplitude is about
``A / delta0 = F / (3 zeta F0)`` (linear estimate), and the backbone shift
``(A/delta0)^2 / 24``.  The backbone levels keep ``A / delta0 <= 0.5`` (the
expansion's next term is below 2 % of the shift there); the jump level gives a
shift of about twice the half-power bandwidth, well past the jump threshold of a
softening oscillator (about ``sqrt(3) zeta``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from mbs_models.integrator import generalized_alpha_frequency_error

from comparisons.frf.excitation import SweptSine, sweep_rate_limit_hz_per_s
from comparisons.frf.processing import frf_from_records
from comparisons.frf.identification import identify_modes
from comparisons.frf.nonlinear import backbone_points, detect_jump, fit_backbone, sweep_envelope
from comparisons.frf.spec import FRFRunSpec

BACKBONE_COEFFICIENT = 1.0 / 24.0
#: The production configuration of the time-domain FRF runs (``prsa frf``).
PRODUCTION = FRFRunSpec()


@dataclass(frozen=True)
class HertzOscillatorSpec:
    """Parameters of the verification case (SI units).

    Defaults: 1 kg on a contact with k = 1e10 N/m^1.5 preloaded by 100 N
    (delta0 = 4.64 um, f0 = 904.8 Hz), 1 % viscous damping at f0.
    """

    mass_kg: float = 1.0
    stiffness_coefficient_n_per_m1p5: float = 1.0e10
    preload_n: float = 100.0
    damping_ratio: float = 0.01
    backbone_levels: tuple[float, ...] = (0.004, 0.008, 0.012)
    linear_level: float = 0.001
    jump_level: float = 0.026
    band_fraction: float = 0.06
    rate_factor: float = PRODUCTION.rate_factor
    omega_h: float = PRODUCTION.omega_h
    user_function: str = "vectorized"
    spectral_radius: float = 0.9
    relative_tolerance: float = 1e-6
    absolute_tolerance: float = 1e-4
    harmonics: int = 5

    @property
    def preload_deflection_m(self) -> float:
        return (self.preload_n / self.stiffness_coefficient_n_per_m1p5) ** (2.0 / 3.0)

    @property
    def f0_hz(self) -> float:
        return math.sqrt(1.5 * self.preload_n / (self.mass_kg * self.preload_deflection_m)) / (2.0 * math.pi)

    @property
    def damping_n_s_per_m(self) -> float:
        return 2.0 * self.damping_ratio * self.mass_kg * 2.0 * math.pi * self.f0_hz


@dataclass(frozen=True)
class HertzOscillatorResult:
    """Outcome of the verification."""

    spec: HertzOscillatorSpec
    f0_identified_hz: float
    exudyn_linear_hz: float
    backbone_coefficient: float
    jump_detected: bool
    linear_levels_jump: bool
    points: tuple[dict[str, Any], ...]
    hb_backbone_coefficient: float = math.nan
    hb_levels: tuple[dict[str, Any], ...] = ()
    sweep_backbone_hz: tuple[float, ...] = ()
    hb_jump_folds_hz: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa verify hertz-oscillator --json`` (public keys first)."""
        return {
            "f0_expected_hz": self.spec.f0_hz,
            "f0_identified_hz": self.f0_identified_hz,
            "backbone_coefficient": self.backbone_coefficient,
            "jump_detected": self.jump_detected,
            "backbone_coefficient_expected": BACKBONE_COEFFICIENT,
            "backbone_coefficient_error": self.backbone_coefficient / BACKBONE_COEFFICIENT - 1.0,
            "f0_error": self.f0_identified_hz / self.spec.f0_hz - 1.0,
            "exudyn_linear_hz": self.exudyn_linear_hz,
            "jump_at_lowest_backbone_level": self.linear_levels_jump,
            "preload_deflection_um": self.spec.preload_deflection_m * 1e6,
            "points": list(self.points),
            "hb_backbone_coefficient": self.hb_backbone_coefficient,
            "hb_backbone_coefficient_error": self.hb_backbone_coefficient / BACKBONE_COEFFICIENT - 1.0,
            "hb_levels": list(self.hb_levels),
            "sweep_backbone_hz": list(self.sweep_backbone_hz),
            "hb_jump_folds_hz": list(self.hb_jump_folds_hz),
            "configuration": {"user_function": self.spec.user_function, "spectral_radius": self.spec.spectral_radius,
                              "relative_tolerance": self.spec.relative_tolerance, "absolute_tolerance": self.spec.absolute_tolerance,
                              "omega_h": self.spec.omega_h, "rate_factor": self.spec.rate_factor},
        }

    def to_text(self) -> str:
        d = self.to_dict()
        lines = [
            "Hertz oscillator verification (mass on one preloaded Hertz contact, Exudyn)",
            f"  f0 expected sqrt(1.5 F0/(m delta0))/2pi = {d['f0_expected_hz']:.3f} Hz, "
            f"Exudyn linearisation {d['exudyn_linear_hz']:.3f} Hz, identified from the sweep FRF "
            f"{d['f0_identified_hz']:.3f} Hz ({100 * d['f0_error']:+.3f} %)",
            f"  backbone f/f0 = 1 - c (A/delta0)^2: c = {d['backbone_coefficient']:.5f}, "
            f"expected 1/24 = {BACKBONE_COEFFICIENT:.5f} ({100 * d['backbone_coefficient_error']:+.1f} %)",
            f"  harmonic balance (H = {self.spec.harmonics}): backbone c = {d['hb_backbone_coefficient']:.5f} "
            f"({100 * d['hb_backbone_coefficient_error']:+.1f} %), folds at the jump level "
            + (", ".join(f"{f:.2f}" for f in self.hb_jump_folds_hz) or "none") + " Hz",
            f"  jump (up and down sweeps part): {'yes' if d['jump_detected'] else 'no'} at the highest level, "
            f"{'yes' if d['jump_at_lowest_backbone_level'] else 'no'} at the lowest backbone level",
            "",
            f"  {'F/F0':>6} {'dir':>4} {'f_peak [Hz]':>11} {'A/delta0':>9}",
        ]
        for p in self.points:
            lines.append(f"  {p['level']:>6.3f} {p['direction']:>4} {p['peak_frequency_hz']:>11.3f} {p['amplitude_ratio']:>9.4f}")
        return "\n".join(lines)


@dataclass(frozen=True)
class _SweepTask:
    """One sweep of the oscillator (picklable: it runs in a worker process)."""

    spec: HertzOscillatorSpec
    level: float
    direction: str
    band_hz: tuple[float, float]
    rate_hz_per_s: float
    tail_s: float
    step_s: float

    def sweep(self) -> SweptSine:
        low, high = self.band_hz
        start, end = (low, high) if self.direction == "up" else (high, low)
        return SweptSine(start, end, (high - low) / self.rate_hz_per_s, self.level * self.spec.preload_n, tail_s=self.tail_s,
                         taper_fraction=0.02)


def _oscillator(spec: HertzOscillatorSpec, force: Callable[[float], float]) -> Any:
    """The preloaded Exudyn oscillator driven by ``force(t)`` [N] along z."""
    from mbs_models.exudyn import Actuation, build_hertz_oscillator, solve_preload

    model = build_hertz_oscillator(
        spec.mass_kg,
        spec.stiffness_coefficient_n_per_m1p5,
        spec.preload_n,
        spec.damping_n_s_per_m,
        Actuation(force, direction=(0.0, 0.0, 1.0)),
        user_function=spec.user_function,  # type: ignore[arg-type]
    )
    solve_preload(model)
    return model


def _run_sweep(task: _SweepTask, progress: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time, force and axial displacement of one sweep (a fresh model per sweep, so
    that sweeps can run in separate processes and give the same records)."""
    from mbs_models.exudyn import simulate

    spec = task.spec
    model = _oscillator(spec, task.sweep().scalar_force_function())
    record = simulate(
        model, task.sweep().total_duration_s, task.step_s, output_every=4, progress=progress,
        spectral_radius=spec.spectral_radius, relative_tolerance=spec.relative_tolerance,
        absolute_tolerance=spec.absolute_tolerance, check_contacts_every_step=True, adaptive_step=True,
    )
    if not record.completed:
        raise RuntimeError(f"oscillator sweep at F/F0 = {task.level} ({task.direction}) stopped: {record.message}")
    return record.time_s, record.actuation_n, record.displacement_m[:, 2]


def _worker_sweep(task: _SweepTask) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_run_sweep` in a worker process, Exudyn's console notes off there."""
    from mbs_models.exudyn import quiet_console

    quiet_console()
    return _run_sweep(task)


def verify_hertz_oscillator(
    spec: HertzOscillatorSpec = HertzOscillatorSpec(), progress: bool = False, workers: int | None = None
) -> HertzOscillatorResult:
    """Run the verification: ten independent sweeps of ~25 000 steps (about 60 s on
    one core), in ``workers`` processes (default: all cores; 1 runs them here)."""
    import os

    from mbs_models.exudyn import linearized_modes

    from comparisons.runtime.workers import map_in_processes

    model = _oscillator(spec, lambda t: 0.0)
    f_lin = float(linearized_modes(model, 1).frequencies_hz[0])
    f0 = spec.f0_hz
    low, high = f0 * (1 - spec.band_fraction), f0 * (1 + 0.5 * spec.band_fraction)
    rate = spec.rate_factor * sweep_rate_limit_hz_per_s(f0, spec.damping_ratio)
    tail = 8.0 / (spec.damping_ratio * 2 * math.pi * low)
    step = spec.omega_h / (2 * math.pi * high)
    delta0 = spec.preload_deflection_m
    levels = (spec.linear_level,) + tuple(spec.backbone_levels) + (spec.jump_level,)
    tasks = [_SweepTask(spec, level, direction, (low, high), rate, tail, step) for level in levels for direction in ("up", "down")]
    workers = min(len(tasks), workers or os.cpu_count() or 1)
    if workers == 1:
        records = [_run_sweep(task, progress) for task in tasks]
    else:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(tasks), desc="oscillator sweeps", unit="sweep")
        try:
            records = map_in_processes(_worker_sweep, tasks, workers, on_done=(lambda _: bar.update(1)) if bar else None)
        finally:
            if bar is not None:
                bar.close()
    runs = {(task.level, task.direction): (task.sweep(), record) for task, record in zip(tasks, records)}

    # small amplitude: natural frequency from the FFT-ratio FRF
    _, (time_s, force_n, response) = runs[(spec.linear_level, "up")]
    frf = frf_from_records(time_s, force_n, response, band_hz=(low, high))
    # a single isolated mode in a narrow band: the single-mode fit is the better
    # estimator (LSCF needs a wide band, docs/frf.md)
    (estimate,) = identify_modes(frf, [f0], band_hz=(low, high), method="sdof-fit")

    points = []
    pairs = {}
    for level in levels:
        for direction in ("up", "down"):
            sweep, (time_s, force_n, response) = runs[(level, direction)]
            env = sweep_envelope(time_s, force_n, response, sweep)
            pairs[(level, direction)] = env
            f_peak, a_peak = env.peak()
            points.append(
                {"level": level, "direction": direction, "peak_frequency_hz": f_peak, "amplitude_ratio": a_peak / delta0}
            )
    # backbone: mean of the up and down peaks per level (cancels the sweep-rate shift,
    # which moves them in opposite directions), against the linearised f0
    frequencies, amplitudes = [], []
    for level in spec.backbone_levels:
        peaks = backbone_points([(level, pairs[(level, "up")]), (level, pairs[(level, "down")])])
        frequencies.append(np.mean([p.frequency_hz for p in peaks]))
        amplitudes.append(np.mean([p.amplitude for p in peaks]))
    # reference: the linearised f0 as the integrator reproduces it at this step
    f_ref = f_lin * (1.0 + generalized_alpha_frequency_error(2.0 * math.pi * f_lin * step, spec.spectral_radius))
    coefficient = fit_backbone(frequencies, amplitudes, f_ref, delta0)
    baseline = detect_jump(pairs[(spec.linear_level, "up")], pairs[(spec.linear_level, "down")]).peak_shift
    jump = detect_jump(pairs[(spec.jump_level, "up")], pairs[(spec.jump_level, "down")], baseline_shift=baseline)
    low_jump = detect_jump(pairs[(spec.backbone_levels[0], "up")], pairs[(spec.backbone_levels[0], "down")], baseline_shift=baseline)
    hb = harmonic_balance_of(spec, low, high)
    for row in points:
        if row["direction"] == "up":
            row["hb_peak_frequency_hz"] = hb["peaks_hz"].get(row["level"])
    return HertzOscillatorResult(spec, estimate.frequency_hz, f_lin, coefficient, jump.detected, low_jump.detected, tuple(points),
                                 hb["backbone_coefficient"], tuple(hb["levels"]), tuple(float(f) for f in frequencies), hb["jump_folds_hz"])


def harmonic_balance_of(spec: HertzOscillatorSpec, low_hz: float, high_hz: float) -> dict[str, Any]:
    """The oscillator by harmonic balance: the backbone coefficient from the nonlinear
    normal mode (least squares of ``1 - f/f0 = c (A/delta0)^2`` over A/delta0 <= 0.3,
    where the next term of the expansion is below 1 % of the shift), the forced peaks
    at the backbone levels, and the folds at the jump level."""
    from contact_laws import ContactLawSet
    from mbs_models.steady_state import ContactSystem, backbone, frequency_response

    delta0 = spec.preload_deflection_m
    k, f0 = spec.stiffness_coefficient_n_per_m1p5, spec.preload_n

    def system(damping: float) -> ContactSystem:
        law = ContactLawSet([k], [damping], [f0], "viscous")
        return ContactSystem([[spec.mass_kg]], [[0.0]], [[0.0]], [[1.0]], [delta0], [f0], [1.0], [1.0], law)

    bb = backbone(system(0.0), 0, 0.5 * delta0, harmonics=spec.harmonics)
    ratio = bb.response_amplitude / delta0
    keep = (ratio > 0.0) & (ratio <= 0.3)
    x, y = ratio[keep] ** 2, 1.0 - bb.omega_rad_s[keep] / bb.linear_omega_rad_s
    coefficient = float(np.sum(x * y) / np.sum(x * x)) if np.any(keep) else math.nan
    band = (2 * math.pi * low_hz, 2 * math.pi * high_hz)
    damped = system(spec.damping_n_s_per_m)
    peaks, levels = {}, []
    for level in spec.backbone_levels:
        branch = frequency_response(damped, level * f0, band, harmonics=spec.harmonics)
        if branch.peak is not None:
            peaks[level] = branch.peak.frequency_hz
            levels.append({"level": level, "peak_frequency_hz": branch.peak.frequency_hz,
                           "amplitude_ratio": branch.peak.response_amplitude / delta0, "completed": bool(branch.completed)})
    jump = frequency_response(damped, spec.jump_level * f0, band, harmonics=spec.harmonics)
    return {"backbone_coefficient": coefficient, "peaks_hz": peaks, "levels": levels,
            "jump_folds_hz": tuple(e.frequency_hz for e in jump.folds)}
