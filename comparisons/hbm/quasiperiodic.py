"""Past a Neimark–Sacker point: the quasi-periodic response, by Exudyn time integration.

Where a periodic HB solution loses stability through a complex pair of Floquet
multipliers ``mu = exp(lambda T)`` leaving the unit circle (Neimark–Sacker), the motion
that remains is quasi-periodic: the forced frequency Omega and a second frequency
omega_2 set by the multipliers' angle.  This module computes it at a few frequencies
of such an interval:

* **prediction** (:func:`critical_exponent`, :func:`folded_frequency`): the
  critical Floquet exponent is the one with the largest real part; its imaginary part
  is defined only modulo Omega (``lambda`` and ``lambda + i k Omega`` give the same
  multiplier), so it is folded into ``[0, Omega / 2]``: ``omega_2 = arg(mu) / T`` with
  ``arg`` taken in ``[0, pi]``.  A point is *Neimark–Sacker unstable*
  (:func:`neimark_sacker_points`) when it is unstable, its critical exponent is complex
  (folded frequency away from 0 and Omega / 2) and no exponent with a positive real
  part is real (that would be a saddle: the middle branch between two folds).
* **the time domain** (:func:`run_quasiperiodic`): the Exudyn model of ``prsa frf``
  (the reduced screw by default) started from the HB periodic solution plus a small
  perturbation over every reduced mode (as the unstable starts of
  :mod:`comparisons.hbm.check`), integrated long enough for it to grow, then continued
  from its end state by two windows of ``window_periods`` forcing periods at a time
  until the envelope of the last two windows agrees within ``stationary_tolerance`` (or
  ``max_periods`` is reached: *not settled*).
* **the envelope** (:func:`sliding_first_harmonic`, :func:`envelope`): the axial
  first-harmonic amplitude demodulated by least squares over sliding windows of one
  forcing period (``a cos + b sin + c``), its min and max over the last window; the
  lateral amplitude ``r = sqrt(x^2 + y^2)`` of the response point, RMS and max.
* **the measured second frequency, two ways** (:func:`spectral_peak_rad_s`: the
  largest peak of a spectrum, Hann window, zero padding, a parabola through the
  log-magnitude of the three bins around the peak): in the perturbation's linear growth
  phase (:func:`growth_phase`: the critical Floquet mode ``exp(lambda t) p(t)``, its
  measured growth removed), which is what the prediction describes; and on the saturated
  torus (the lateral motion's largest line).  A combination resonance has sidebands: the
  lateral motion at ``f_l``, the 2-node bending at ``2 Omega - f_l``, the axial
  modulation at their differences; every one of them folds to the same ``omega_2`` in
  ``[0, Omega / 2]``, which is what is compared with the prediction.

The prediction belongs to the periodic solution at the point (the linearisation); the
saturated torus carries its own amplitude-dependent frequency, so only the growth
phase's is expected to match it (on the default design it does within 0.8 %; the
torus's lies 7 % lower: docs/harmonic_balance.md, "Past a Neimark–Sacker point").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from mbs_models.design_files import design_to_toml
from mbs_models.parameters import PRSADesign

from comparisons.frf.spec import BandPlan, FRFRunSpec
from comparisons.hbm.solve import HBMBranch, HBMResult


# -- the prediction from the Floquet exponents ------------------------------------------------
def folded_frequency(imaginary_rad_s: float | np.ndarray, omega_rad_s: float) -> float | np.ndarray:
    """The frequency of a Floquet exponent's imaginary part folded into ``[0, Omega / 2]``.

    ``theta = |Im lambda| mod Omega``, then ``Omega - theta`` if above ``Omega / 2``:
    the angle ``arg(mu) = Im(lambda) T`` of the multiplier ``mu = exp(lambda T)`` in
    ``[0, pi]``, divided by ``T = 2 pi / Omega`` (Nayfeh & Balachandran, Applied
    Nonlinear Dynamics, 1995, sec. 3.4).
    """
    theta = np.mod(np.abs(imaginary_rad_s), omega_rad_s)
    folded = np.where(theta > 0.5 * omega_rad_s, omega_rad_s - theta, theta)
    return float(folded) if np.ndim(folded) == 0 else folded


def critical_exponent(exponents: np.ndarray) -> complex:
    """The Floquet exponent with the largest real part."""
    exponents = np.asarray(exponents)
    return complex(exponents[int(np.argmax(exponents.real))])


def is_complex_exponent(exponent: complex, omega_rad_s: float, margin: float = 0.02) -> bool:
    """Its folded frequency lies inside ``(margin, 1 - margin) Omega / 2`` (not a real multiplier)."""
    folded = folded_frequency(exponent.imag, omega_rad_s)
    return margin * 0.5 * omega_rad_s < folded < (1.0 - margin) * 0.5 * omega_rad_s


def neimark_sacker_points(branch: HBMBranch, margin: float = 0.02) -> list[int]:
    """Indices of the points that are unstable through a complex pair only (module docstring)."""
    b = branch.branch
    if b.floquet_exponents is None:
        return []
    out = []
    for i in np.flatnonzero(~b.stable):
        omega = float(b.omega_rad_s[i])
        exponents = b.floquet_exponents[i]
        growing = exponents[exponents.real > 0.0]
        if growing.size and all(is_complex_exponent(complex(e), omega, margin) for e in growing):
            out.append(int(i))
    return out


def predicted_second_frequency_hz(branch: HBMBranch, index: int) -> float:
    """omega_2 / 2 pi of a point from its critical exponent, folded into ``[0, f / 2]``."""
    b = branch.branch
    omega = float(b.omega_rad_s[index])
    return float(folded_frequency(critical_exponent(b.floquet_exponents[index]).imag, omega)) / (2.0 * math.pi)


# -- analysis of a time record (any system) ------------------------------------------------------
def sliding_first_harmonic(time_s: np.ndarray, signal: np.ndarray, frequency_hz: float,
                           steps_per_window: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """First-harmonic amplitude over sliding windows of one forcing period.

    Least squares of ``a cos(w t) + b sin(w t) + c`` on each window ``[t0, t0 + T)``,
    the windows starting every ``T / steps_per_window``; returns (window centres [s],
    amplitudes ``sqrt(a^2 + b^2)``).
    """
    period = 1.0 / frequency_hz
    w = 2.0 * math.pi * frequency_hz
    starts = np.arange(time_s[0], time_s[-1] - period + 1e-12 * period, period / steps_per_window)
    centres, amplitudes = [], []
    for t0 in starts:
        mask = (time_s >= t0) & (time_s < t0 + period)
        if np.count_nonzero(mask) < 4:
            continue
        t = time_s[mask]
        basis = np.stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)], axis=1)
        (a, b, _), *_ = np.linalg.lstsq(basis, signal[mask], rcond=None)
        centres.append(t0 + 0.5 * period)
        amplitudes.append(math.hypot(a, b))
    return np.asarray(centres), np.asarray(amplitudes)


@dataclass(frozen=True)
class Envelope:
    """The envelope of a response over one time window (SI).

    ``first_harmonic_min_m``, ``first_harmonic_max_m``: min and max of the demodulated
    first-harmonic amplitude of the response channel; ``lateral_rms_m``,
    ``lateral_max_m``: RMS and max of the off-channel amplitude (for the PRSA:
    ``sqrt(x^2 + y^2)`` at the response point, the static offset removed).
    """

    first_harmonic_min_m: float
    first_harmonic_max_m: float
    lateral_rms_m: float
    lateral_max_m: float

    def change_from(self, other: "Envelope") -> float:
        """Largest relative change of the four quantities, each relative to the larger value."""
        pairs = ((self.first_harmonic_min_m, other.first_harmonic_min_m),
                 (self.first_harmonic_max_m, other.first_harmonic_max_m),
                 (self.lateral_rms_m, other.lateral_rms_m), (self.lateral_max_m, other.lateral_max_m))
        scale = max(self.first_harmonic_max_m, other.first_harmonic_max_m, 1e-300)
        lateral_scale = max(self.lateral_max_m, other.lateral_max_m, 1e-300)
        changes = [abs(a - b) / scale for a, b in pairs[:2]] + [abs(a - b) / lateral_scale for a, b in pairs[2:]]
        return float(max(changes))

    def to_dict(self) -> dict[str, float]:
        return {"first_harmonic_min_um": 1e6 * self.first_harmonic_min_m, "first_harmonic_max_um": 1e6 * self.first_harmonic_max_m,
                "lateral_rms_um": 1e6 * self.lateral_rms_m, "lateral_max_um": 1e6 * self.lateral_max_m}


def envelope(time_s: np.ndarray, channel_m: np.ndarray, lateral_m: np.ndarray, frequency_hz: float,
             start_s: float, stop_s: float) -> Envelope:
    """:class:`Envelope` over ``[start_s, stop_s]``.

    ``lateral_m``: shape (K,) or (K, n) (the amplitude is the norm over the columns);
    the mean over the window is removed from it first (a static offset is not motion).
    The sliding first harmonic uses windows lying entirely inside the interval.
    """
    mask = (time_s >= start_s - 1e-12) & (time_s <= stop_s + 1e-12)
    _, amplitude = sliding_first_harmonic(time_s[mask], channel_m[mask], frequency_hz)
    lateral = np.asarray(lateral_m, dtype=float)[mask]
    lateral = lateral.reshape(lateral.shape[0], -1)
    lateral = lateral - lateral.mean(axis=0)
    r = np.linalg.norm(lateral, axis=1)
    return Envelope(float(amplitude.min()), float(amplitude.max()), float(np.sqrt(np.mean(r**2))), float(r.max()))


def spectral_peak_rad_s(time_s: np.ndarray, signal: np.ndarray, band_rad_s: tuple[float, float] | None = None,
                        padding: int = 8) -> float:
    """Frequency of the largest peak of a record's spectrum [rad/s].

    Uniformly resampled (linear interpolation onto the mean step), mean removed, Hann
    window, zero padded ``padding`` times; the peak refined by the parabola through the
    log-magnitudes of its bin and its two neighbours (Quinn 1994; error well below the
    bin width ``1 / record length`` for a clean line).  ``signal`` of shape (K, n): the
    power spectra of the columns are summed.  ``band_rad_s`` restricts the search.
    """
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(signal, dtype=float).reshape(t.size, -1)
    step = (t[-1] - t[0]) / (t.size - 1)
    grid = t[0] + step * np.arange(t.size)
    y = np.stack([np.interp(grid, t, y[:, k]) for k in range(y.shape[1])], axis=1)
    y = (y - y.mean(axis=0)) * np.hanning(t.size)[:, None]
    n = padding * t.size
    power = np.sum(np.abs(np.fft.rfft(y, n=n, axis=0)) ** 2, axis=1)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n, step)
    allowed = np.ones_like(omega, dtype=bool)
    allowed[0] = False
    if band_rad_s is not None:
        allowed &= (omega >= band_rad_s[0]) & (omega <= band_rad_s[1])
    k = int(np.flatnonzero(allowed)[np.argmax(power[allowed])])
    if 0 < k < omega.size - 1:
        a, b, c = np.log(power[k - 1 : k + 2] + 1e-300)
        denominator = a - 2.0 * b + c
        if denominator < 0.0:
            return float(omega[k] + 0.5 * (a - c) / denominator * (omega[1] - omega[0]))
    return float(omega[k])


def period_rms(time_s: np.ndarray, signal: np.ndarray, frequency_hz: float) -> np.ndarray:
    """RMS of the norm of a (mean-removed per period) signal over each whole forcing period."""
    period = 1.0 / frequency_hz
    y = np.asarray(signal, dtype=float).reshape(time_s.size, -1)
    count = int(math.floor((time_s[-1] - time_s[0]) / period + 1e-9))
    out = np.zeros(count)
    for k in range(count):
        mask = (time_s >= time_s[0] + k * period) & (time_s < time_s[0] + (k + 1) * period)
        part = y[mask] - y[mask].mean(axis=0)
        out[k] = math.sqrt(float(np.mean(np.sum(part**2, axis=1)))) if part.size else 0.0
    return out


@dataclass(frozen=True)
class GrowthPhase:
    """The linear growth of the perturbation, before it saturates (SI).

    ``start_s``, ``stop_s``: the window (from the smallest per-period RMS of the motion to
    the first period above ``linear_fraction`` of its saturated RMS); ``growth_rate_per_s``:
    the slope of ``ln(RMS)`` over the periods of the window (least squares);
    ``peak_rad_s``: the spectral peak of the motion times ``exp(-sigma t)`` over it.
    """

    start_s: float
    stop_s: float
    growth_rate_per_s: float
    peak_rad_s: float


def growth_phase(time_s: np.ndarray, motion: np.ndarray, frequency_hz: float, saturated_rms: float,
                 linear_fraction: float = 0.1, min_periods: int = 10) -> GrowthPhase | None:
    """The perturbation's linear growth phase (:class:`GrowthPhase`), None if shorter than
    ``min_periods`` forcing periods (a start too close to saturation: a smaller seed).

    In it the motion is the critical Floquet mode ``exp(lambda t) p(t)`` (p periodic with
    the forcing), so its growth rate is ``Re lambda`` and its spectral lines lie at
    ``Im lambda + k Omega``: the direct measure of the critical multiplier.
    """
    period = 1.0 / frequency_hz
    rms = period_rms(time_s, motion, frequency_hz)
    above = np.flatnonzero(rms > linear_fraction * saturated_rms)
    if above.size == 0:
        return None
    stop = int(above[0])
    start = int(np.argmin(rms[:stop])) if stop > 0 else 0
    if stop - start < min_periods:
        return None
    k = np.arange(start, stop)
    sigma = float(np.polyfit((k + 0.5) * period, np.log(np.maximum(rms[start:stop], 1e-300)), 1)[0])
    t0, t1 = time_s[0] + start * period, time_s[0] + stop * period
    mask = (time_s >= t0) & (time_s <= t1)
    y = np.asarray(motion, dtype=float).reshape(time_s.size, -1)[mask] * np.exp(-sigma * (time_s[mask] - t0))[:, None]
    omega = 2.0 * math.pi * frequency_hz
    peak = spectral_peak_rad_s(time_s[mask], y, band_rad_s=(0.02 * omega, 0.98 * omega))
    return GrowthPhase(float(t0), float(t1), sigma, peak)


# -- the PRSA in the Exudyn time domain ------------------------------------------------------------
#: The HB's 12-coordinate Floquet growth rate over the Exudyn model's measured one at the
#: default design's 300 N Neimark–Sacker interval (50 /s against 34 /s at 722.75 Hz,
#: docs/harmonic_balance.md): the first integration length allows for it.
GROWTH_MARGIN = 1.5


@dataclass(frozen=True)
class QuasiPeriodicSettings:
    """Time-domain settings (module docstring).

    ``window_periods``: forcing periods per envelope window (successive windows are
    compared; the torus spectrum is taken over the last ``spectrum_windows``);
    ``min_periods`` before the first comparison (the perturbation must have grown: at
    least ``GROWTH_MARGIN ln(1 / seed) / sigma`` plus two windows is used when that is
    longer); ``max_periods``: give up (not settled).  ``frequencies``: points per branch
    (:func:`choose_points`); ``frequency_tolerance``: the growth phase's second frequency
    against the prediction.  ``seed``: the perturbation's RMS at the
    sensor relative to the response amplitude -- small, so that the growth phase is
    long enough (``min_growth_periods``) to measure the critical multiplier directly.
    ``steps_per_period``: 64 puts the generalised-alpha period error of the 2-node bending
    line (about 1.3 Omega) at ``(omega h)^2 / 12 = 1.4e-3``.
    """

    steps_per_period: int = 64
    window_periods: int = 20
    min_periods: int = 120
    max_periods: int = 360
    stationary_tolerance: float = 0.03
    seed: float = 1e-3
    frequencies: int = 3
    spectrum_windows: int = 2
    min_growth_periods: int = 10
    frequency_tolerance: float = 0.02

    def growth_periods(self, growth_rate_per_s: float, frequency_hz: float) -> int:
        """Periods before the first window comparison (settings docstring), with the HB's
        growth rate divided by ``GROWTH_MARGIN`` (the time domain grows slower, see there)."""
        need = (GROWTH_MARGIN * math.log(1.0 / self.seed) / max(growth_rate_per_s, 1e-9) * frequency_hz
                + 2 * self.window_periods)
        windows = math.ceil(max(self.min_periods, min(need, self.max_periods)) / self.window_periods)
        return int(windows * self.window_periods)


@dataclass(frozen=True)
class QuasiPeriodicPoint:
    """The quasi-periodic response at one frequency of a Neimark–Sacker interval (SI).

    Second frequencies, all folded into ``[0, f / 2]``: ``predicted_second_hz`` from the
    HB point's critical Floquet exponent; ``growth_second_hz`` measured in the growth
    phase (the linearisation about the periodic solution, what the prediction is);
    ``torus_second_hz`` on the saturated torus (amplitude dependent).
    ``lateral_peak_hz``: the torus's largest lateral line before folding;
    ``partner_peak_hz``: the largest on the other side of f (a combination resonance
    of two modes puts them at ``f_1 + f_2 = 2 f``)
    """

    mode: int
    label: str
    amplitude_n: float
    frequency_hz: float
    hb_amplitude_m: float
    growth_rate_per_s: float
    predicted_second_hz: float
    envelope: Envelope | None
    window_change: float | None
    torus_second_hz: float | None
    lateral_peak_hz: float | None
    partner_peak_hz: float | None
    growth: GrowthPhase | None
    periods: float
    completed: bool
    message: str
    wall_s: float
    tolerance: float
    frequency_tolerance: float = 0.02

    @property
    def settled(self) -> bool:
        return self.window_change is not None and self.window_change <= self.tolerance

    @property
    def growth_second_hz(self) -> float | None:
        if self.growth is None:
            return None
        return float(folded_frequency(self.growth.peak_rad_s / (2 * math.pi), self.frequency_hz))

    @property
    def measured_growth_rate_per_s(self) -> float | None:
        return None if self.growth is None else self.growth.growth_rate_per_s

    def _error(self, measured: float | None) -> float | None:
        if measured is None or self.predicted_second_hz <= 0.0:
            return None
        return measured / self.predicted_second_hz - 1.0

    @property
    def growth_second_error(self) -> float | None:
        return self._error(self.growth_second_hz)

    @property
    def torus_second_error(self) -> float | None:
        return self._error(self.torus_second_hz)

    @property
    def second_frequency_agrees(self) -> bool | None:
        """The growth phase's second frequency within ``frequency_tolerance`` of the prediction."""
        error = self.growth_second_error
        return None if error is None else abs(error) <= self.frequency_tolerance

    def to_dict(self) -> dict[str, Any]:
        return {
            "mode": self.mode, "label": self.label, "amplitude_n": self.amplitude_n, "frequency_hz": self.frequency_hz,
            "hb_response_amplitude_um": 1e6 * self.hb_amplitude_m, "floquet_growth_rate_per_s": self.growth_rate_per_s,
            "measured_growth_rate_per_s": self.measured_growth_rate_per_s,
            "envelope": None if self.envelope is None else self.envelope.to_dict(),
            "window_change": self.window_change, "settled": self.settled,
            "second_frequency_hz": {"predicted": self.predicted_second_hz, "growth_phase": self.growth_second_hz,
                                    "growth_phase_error": self.growth_second_error, "torus": self.torus_second_hz,
                                    "torus_error": self.torus_second_error, "agrees": self.second_frequency_agrees,
                                    "torus_lateral_line_hz": self.lateral_peak_hz,
                                    "torus_partner_line_hz": self.partner_peak_hz},
            "growth_phase_s": None if self.growth is None else [self.growth.start_s, self.growth.stop_s],
            "periods": self.periods, "completed": self.completed, "message": self.message, "wall_s": self.wall_s,
        }


@dataclass(frozen=True, eq=False)
class QuasiPeriodicResult:
    """Every computed point, and the Neimark–Sacker-unstable range of each branch."""

    points: tuple[QuasiPeriodicPoint, ...]
    intervals_hz: tuple[tuple[int, float, float, float], ...]  # (mode, amplitude [N], lowest, highest NS point [Hz])
    settings: QuasiPeriodicSettings
    wall_s: float
    workers: int = 1

    def to_dict(self) -> dict[str, Any]:
        return {"points": [p.to_dict() for p in self.points],
                "neimark_sacker_points_hz": [{"mode": m, "amplitude_n": a, "low_hz": lo, "high_hz": hi}
                                             for m, a, lo, hi in self.intervals_hz],
                "window_periods": self.settings.window_periods, "steps_per_period": self.settings.steps_per_period,
                "stationary_tolerance": self.settings.stationary_tolerance, "seed": self.settings.seed,
                "wall_s": self.wall_s, "workers": self.workers}

    def to_text(self) -> str:
        lines = [f"Quasi-periodic response past the Neimark–Sacker points (Exudyn time domain, {self.wall_s:.0f} s)"]
        for p in self.points:
            e = p.envelope
            env = "failed" if e is None else (
                f"axial first harmonic {1e6 * e.first_harmonic_min_m:.2f}–{1e6 * e.first_harmonic_max_m:.2f} µm, "
                f"lateral RMS {1e6 * e.lateral_rms_m:.2f} µm (max {1e6 * e.lateral_max_m:.2f})")
            fmt = lambda v: "–" if v is None else f"{v:.2f}"  # noqa: E731
            lines.append(f"  f{p.mode} {p.amplitude_n:g} N {p.frequency_hz:.2f} Hz (HB {1e6 * p.hb_amplitude_m:.2f} µm): {env}; "
                         f"omega2/2pi predicted {p.predicted_second_hz:.2f} Hz, growth phase {fmt(p.growth_second_hz)}, "
                         f"torus {fmt(p.torus_second_hz)}{'' if p.settled else ' (not settled)'}")
        return "\n".join(lines)


@dataclass(frozen=True)
class _Run:
    design_toml: str
    frf_spec: FRFRunSpec
    plan: BandPlan
    amplitude_n: float
    frequency_hz: float
    displacement: np.ndarray
    velocity: np.ndarray
    first_periods: int
    settings: QuasiPeriodicSettings


def _simulate_chunk(run: _Run, periods: float, offset: tuple[np.ndarray, np.ndarray] | None) -> tuple[Any, Any]:
    """Exudyn record of ``periods`` forcing periods from the preloaded state plus ``offset``
    (None: the run's initial state); returns (record, model)."""
    from mbs_models.exudyn import ode2_offset_from_linear, simulate

    from comparisons.hbm.check import _model_for, _Task

    task = _Task(run.design_toml, run.frf_spec, run.plan, run.amplitude_n, run.frequency_hz, run.displacement,
                 run.velocity, periods, run.settings.window_periods, run.settings.steps_per_period)
    model, force = _model_for(task)
    force.amplitude, force.omega = run.amplitude_n, 2.0 * math.pi * run.frequency_hz
    period = 1.0 / run.frequency_hz
    if offset is None:
        offset = ode2_offset_from_linear(model, run.displacement, run.velocity)
    record = simulate(model, periods * period, period / run.settings.steps_per_period,
                      output_every=max(1, run.settings.steps_per_period // 32), adaptive_step=True, initial_offset=offset)
    return record, model


def _end_offset(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """The end state of the last run as an offset from the preloaded state (to continue it)."""
    from mbs_models.exudyn.types import _state_vectors

    q, v = _state_vectors(model, "current")
    q0, v0 = _state_vectors(model, "initial")  # the preloaded state (restored after the run)
    return q - q0, v - v0


def analyse_record(time_s: np.ndarray, channel_m: np.ndarray, lateral_m: np.ndarray, frequency_hz: float,
                   settings: QuasiPeriodicSettings) -> tuple[Envelope, float, tuple[float, float], GrowthPhase | None]:
    """(envelope of the last window, its change from the window before, the torus's lateral
    spectral peak over the last ``spectrum_windows`` windows and its partner line -- the
    largest peak on the other side of Omega, within (0, 2 Omega) [rad/s] --, the growth phase)."""
    period = 1.0 / frequency_hz
    end = float(time_s[-1])
    span = settings.window_periods * period
    last = envelope(time_s, channel_m, lateral_m, frequency_hz, end - span, end)
    before = envelope(time_s, channel_m, lateral_m, frequency_hz, end - 2 * span, end - span)
    mask = time_s >= end - settings.spectrum_windows * span - 1e-12
    omega = 2.0 * math.pi * frequency_hz
    peak = spectral_peak_rad_s(time_s[mask], np.asarray(lateral_m)[mask], band_rad_s=(0.02 * omega, 1.98 * omega))
    other = (1.02 * omega, 1.98 * omega) if peak < omega else (0.02 * omega, 0.98 * omega)
    partner = spectral_peak_rad_s(time_s[mask], np.asarray(lateral_m)[mask], band_rad_s=other)
    growth = growth_phase(time_s, lateral_m, frequency_hz, last.lateral_rms_m, min_periods=settings.min_growth_periods)
    return last, last.change_from(before), (peak, partner), growth


def run_point(run: _Run) -> tuple[Envelope | None, float | None, tuple[float, float] | None, GrowthPhase | None,
                                  float, bool, str, float]:
    """Integrate until the envelope is stationary: (envelope, window change, the torus's lateral
    line and its partner [Hz], growth phase, periods, completed, message, wall [s]); when
    not yet stationary the run is continued from its end state by two more windows."""
    started = time.perf_counter()
    s = run.settings
    chunk, periods, offset = float(run.first_periods), 0.0, None
    times, displacements = [], []
    while True:
        record, model = _simulate_chunk(run, chunk, offset)
        if not record.completed:
            return None, None, None, None, periods + record.stopped_at_s * run.frequency_hz, False, record.message, \
                time.perf_counter() - started
        keep = slice(0, None) if not times else slice(1, None)  # a continuation repeats its start
        times.append(record.time_s[keep] + periods / run.frequency_hz)
        displacements.append(record.displacement_m[keep])
        periods += chunk
        t, d = np.concatenate(times), np.concatenate(displacements)
        channel = 2 if run.plan.channel == "axial" else 0
        lateral = d[:, [k for k in (0, 1, 2) if k != channel]]
        last, change, peak, growth = analyse_record(t, d[:, channel], lateral, run.frequency_hz, s)
        if change <= s.stationary_tolerance or periods + 2 * s.window_periods > s.max_periods:
            return (last, change, (peak[0] / (2 * math.pi), peak[1] / (2 * math.pi)), growth, periods, True,
                    record.message, time.perf_counter() - started)
        # continue from the end state: whole periods, so the force's phase carries on
        offset, chunk = _end_offset(model), float(2 * s.window_periods)


def choose_points(branch: HBMBranch, count: int, interior: bool = True) -> list[int]:
    """The ``count`` Neimark–Sacker-unstable points of a branch with the largest growth rates
    (the cheapest to settle), in frequency order; ``interior``: without the first and last
    point of the run when it has three or more (they lie next to the fold and the
    Neimark–Sacker point, where the growth is slow or the torus may not exist)."""
    points = neimark_sacker_points(branch)
    if interior and len(points) >= 3:
        order = sorted(points, key=lambda p: float(branch.frequency_hz[p]))
        points = order[1:-1]
    rate = branch.branch.max_floquet_real
    chosen = sorted(points, key=lambda p: -float(rate[p]))[:count]
    return sorted(chosen, key=lambda p: float(branch.frequency_hz[p]))


def run_quasiperiodic(
    design: PRSADesign,
    result: HBMResult,
    settings: QuasiPeriodicSettings = QuasiPeriodicSettings(),
    *,
    amplitudes: Callable[[BandPlan], Sequence[float]] | None = None,
    workers: int = 1,
    progress: Callable[[str], None] | None = None,
) -> QuasiPeriodicResult:
    """The quasi-periodic response at ``settings.frequencies`` Neimark–Sacker-unstable points
    of every branch (``amplitudes(plan)`` selects the branches; default: all)."""
    from comparisons.hbm.check import _initial_state, _map_function, _seed, selected_branches, time_domain_model

    started = time.perf_counter()
    frf_spec, model = time_domain_model(design, result)
    text = design_to_toml(design)
    runs: list[_Run] = []
    meta: list[tuple[HBMBranch, int, BandPlan]] = []
    intervals = []
    for plan, branch in selected_branches(result, amplitudes):
        ns = neimark_sacker_points(branch)
        if ns:
            f = branch.frequency_hz[ns]
            intervals.append((plan.mode, branch.amplitude_n, float(f.min()), float(f.max())))
        for index in choose_points(branch, settings.frequencies):
            disp, vel = _initial_state(result, branch, index, model.layout.total, model.free)
            disp = disp + _seed(result, branch, index, settings.seed, model.layout.total, model.free)
            frequency = float(branch.frequency_hz[index])
            rate = float(branch.branch.max_floquet_real[index])
            runs.append(_Run(text, frf_spec, plan, branch.amplitude_n, frequency, disp, vel,
                             settings.growth_periods(rate, frequency), settings))
            meta.append((branch, index, plan))
    label = lambda r: f"quasi-periodic f{r.plan.mode} {r.amplitude_n:g} N at {r.frequency_hz:.2f} Hz"  # noqa: E731
    outputs = _map_function(run_point, runs, workers, progress, label)
    points = []
    for (branch, index, plan), run, out in zip(meta, runs, outputs):
        env, change, peak_hz, growth, periods, completed, message, wall = out
        f = run.frequency_hz
        points.append(QuasiPeriodicPoint(
            mode=plan.mode, label=plan.label, amplitude_n=branch.amplitude_n, frequency_hz=f,
            hb_amplitude_m=float(branch.branch.response_amplitude[index]),
            growth_rate_per_s=float(branch.branch.max_floquet_real[index]),
            predicted_second_hz=predicted_second_frequency_hz(branch, index), envelope=env, window_change=change,
            torus_second_hz=None if peak_hz is None else float(folded_frequency(peak_hz[0], f)),
            lateral_peak_hz=None if peak_hz is None else peak_hz[0], partner_peak_hz=None if peak_hz is None else peak_hz[1],
            growth=growth, periods=periods, completed=completed, message=message, wall_s=wall,
            tolerance=settings.stationary_tolerance, frequency_tolerance=settings.frequency_tolerance))
    return QuasiPeriodicResult(tuple(points), tuple(intervals), settings, time.perf_counter() - started, workers)
