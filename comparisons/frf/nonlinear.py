"""Amplitude-dependent response from sweeps: tracking-filter envelopes, backbones, jumps.

A nonlinear response to a slow sine sweep is evaluated *quasi-stationarily*: in
sliding windows of a few cycles the response is fitted with the sweep's own phase,
``y(t) ~ a cos(phi(t)) + b sin(phi(t)) + c`` (a tracking filter; ``phi`` is the exact
sweep phase of :class:`comparisons.frf.excitation.SweptSine`).  The first-harmonic
amplitude ``sqrt(a^2 + b^2)`` against the instantaneous frequency is the envelope.
Its maximum gives the peak frequency and response amplitude at that forcing level;
peaks at several levels trace the backbone.  The sweep rate of the runs,
``df/dt = 2 (zeta f)^2`` (:func:`comparisons.frf.excitation.sweep_rate_limit_hz_per_s`),
still biases the envelope: measured against the harmonic balance's steady state on
the default design, the up and down envelope peaks sit about +-1 % off in frequency
(the up sweep late, the down sweep early) and 10-15 % low in amplitude, and past a
fold the up sweep overshoots it (docs/frf.md; the report tabulates the bias of every
run).  The steady state is :mod:`comparisons.hbm.solve`'s.

Backbone of a softening or hardening oscillator (Lindstedt-Poincare / harmonic
balance): ``f / f0 = 1 - c (A / A_ref)^2`` for small A; :func:`fit_backbone` fits c
by least squares through the origin.  For a mass on a preloaded Hertz contact,
``m x'' + k (delta0 + x)^1.5 = F0``, the expansion
``(1 + u)^1.5 = 1 + 3u/2 + 3u^2/8 - u^3/16`` gives ``u'' + w0^2 (u + u^2/4 - u^3/24)``
and hence ``c = 5 (1/4)^2 / 12 - 3 (-1/24) / 8 = 1/24`` with ``A_ref = delta0``
(Nayfeh & Mook, *Nonlinear Oscillations*, 1979, sec. 4.1).

A jump (the up and down sweeps following different branches) is detected when
the two envelopes peak at clearly different frequencies, or when an envelope
drops by more than a set fraction of its peak within one window step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from comparisons.frf.excitation import SweptSine


@dataclass(frozen=True, eq=False)
class Envelope:
    """First-harmonic response of a sweep against its instantaneous frequency.

    Attributes
    ----------
    frequency_hz : ndarray
        Instantaneous sweep frequency at the window centres.
    amplitude : ndarray
        First-harmonic amplitude of the response (units of the response).
    phase_rad : ndarray
        Phase of the response relative to the force, ``arg(Y / F)``.
    force_amplitude_n : ndarray
        First-harmonic amplitude of the force in the same windows.
    direction : str
        ``"up"`` or ``"down"``.
    """

    frequency_hz: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    phase_rad: NDArray[np.float64]
    force_amplitude_n: NDArray[np.float64]
    direction: str

    @property
    def peak_index(self) -> int:
        return int(np.argmax(self.amplitude))

    def peak(self) -> tuple[float, float]:
        """(frequency, amplitude) at the envelope maximum, parabolically interpolated."""
        i = self.peak_index
        f, a = self.frequency_hz, self.amplitude
        if 0 < i < a.size - 1:
            x = f[i - 1 : i + 2]
            y = a[i - 1 : i + 2]
            coeff = np.polyfit(x - x[1], y, 2)
            if coeff[0] < 0:
                xp = -coeff[1] / (2 * coeff[0])
                if abs(xp) <= max(abs(x[0] - x[1]), abs(x[2] - x[1])):
                    return float(x[1] + xp), float(np.polyval(coeff, xp))
        return float(f[i]), float(a[i])

    def to_dict(self) -> dict[str, Any]:
        return {
            "direction": self.direction,
            "frequency_hz": self.frequency_hz.tolist(),
            "amplitude": self.amplitude.tolist(),
            "phase_deg": np.degrees(self.phase_rad).tolist(),
        }


def sweep_envelope(
    time_s: ArrayLike,
    force_n: ArrayLike,
    response: ArrayLike,
    sweep: SweptSine,
    cycles_per_window: float = 8.0,
    windows_per_cycle_step: float = 0.5,
) -> Envelope:
    """Tracking-filter envelope of a swept-sine record.

    Parameters
    ----------
    time_s, force_n, response : array_like
        Uniformly sampled record (time from the start of the record, as for
        :meth:`SweptSine.force_n`).
    sweep : SweptSine
        The excitation that produced the record.
    cycles_per_window : float
        Window length in cycles of the local frequency (>= 2).
    windows_per_cycle_step : float
        Window advance, in windows (0.5 = half-overlapping windows).
    """
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(response, dtype=float)
    f_rec = np.asarray(force_n, dtype=float)
    if t.shape != y.shape or t.shape != f_rec.shape or t.ndim != 1:
        raise ValueError("time_s, force_n and response must be 1-D arrays of equal length")
    if cycles_per_window < 2.0:
        raise ValueError(f"cycles_per_window = {cycles_per_window} is out of range; allowed [2, inf)")
    if not (0.0 < windows_per_cycle_step <= 1.0):
        raise ValueError(f"windows_per_cycle_step = {windows_per_cycle_step} is out of range; allowed (0, 1]")
    start = sweep.lead_in_s
    end = sweep.lead_in_s + sweep.sweep_duration_s
    phase = sweep.phase_rad(t)
    def half_window(tc: float) -> float:
        f_local = float(sweep.instantaneous_frequency_hz(np.array([min(max(tc, start), end)]))[0])
        return 0.5 * cycles_per_window / max(f_local, 1e-9)

    freqs, amps, phases, famps = [], [], [], []
    tc = start + half_window(start)
    while tc + half_window(tc) <= end:
        half = half_window(tc)
        mask = (t >= tc - half) & (t <= tc + half)
        if np.count_nonzero(mask) < 8:
            raise ValueError("record too coarsely sampled for the window length")
        basis = np.stack([np.cos(phase[mask]), np.sin(phase[mask]), np.ones(np.count_nonzero(mask))], axis=1)
        (a, b, _), *_ = np.linalg.lstsq(basis, y[mask], rcond=None)
        (fa, fb, _), *_ = np.linalg.lstsq(basis, f_rec[mask], rcond=None)
        y_c = complex(a, -b)  # y = Re(y_c exp(i phi))
        f_c = complex(fa, -fb)
        freqs.append(float(sweep.instantaneous_frequency_hz(np.array([tc]))[0]))
        amps.append(abs(y_c))
        famps.append(abs(f_c))
        phases.append(float(np.angle(y_c / f_c)) if abs(f_c) > 0 else 0.0)
        tc += 2.0 * half * windows_per_cycle_step
    if not freqs:
        raise ValueError("the sweep is shorter than one window")
    direction = "up" if sweep.end_hz > sweep.start_hz else "down"
    return Envelope(
        np.array(freqs), np.array(amps), np.unwrap(np.array(phases)), np.array(famps), direction
    )


@dataclass(frozen=True)
class BackbonePoint:
    """Peak of one envelope: frequency and response amplitude at one forcing level."""

    forcing_n: float
    direction: str
    frequency_hz: float
    amplitude: float


def backbone_points(envelopes: Sequence[tuple[float, Envelope]]) -> list[BackbonePoint]:
    """Peaks of several (forcing amplitude, envelope) pairs."""
    out = []
    for forcing, env in envelopes:
        f, a = env.peak()
        out.append(BackbonePoint(float(forcing), env.direction, f, a))
    return out


def fit_backbone(
    frequency_hz: ArrayLike, amplitude: ArrayLike, linear_frequency_hz: float, reference_amplitude: float
) -> float:
    """Least-squares c in ``1 - f / f0 = c (A / A_ref)^2`` (through the origin)."""
    f = np.asarray(frequency_hz, dtype=float)
    a = np.asarray(amplitude, dtype=float) / reference_amplitude
    x = a**2
    y = 1.0 - f / linear_frequency_hz
    if x.size < 1 or not np.any(x > 0):
        raise ValueError("need at least one point with non-zero amplitude")
    return float(np.sum(x * y) / np.sum(x * x))


@dataclass(frozen=True)
class JumpReport:
    """Comparison of the up and down envelopes at one forcing level."""

    detected: bool
    peak_shift: float
    largest_drop: float
    up_peak_hz: float
    down_peak_hz: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "detected": self.detected,
            "peak_shift": self.peak_shift,
            "largest_drop": self.largest_drop,
            "up_peak_hz": self.up_peak_hz,
            "down_peak_hz": self.down_peak_hz,
        }


def detect_jump(
    up: Envelope,
    down: Envelope,
    shift_tolerance: float = 0.01,
    drop_tolerance: float = 0.3,
    baseline_shift: float = 0.0,
) -> JumpReport:
    """Do the up and down sweeps follow different branches?

    Detected when the envelope peaks differ by more than ``baseline_shift +
    shift_tolerance`` (relative to their mean frequency) or when either
    envelope falls by more than ``drop_tolerance`` of its peak between
    neighbouring windows (the jump itself).  ``baseline_shift`` is the up/down
    split of the same sweeps at a small, linear amplitude: a finite sweep rate
    moves the two peaks apart even without nonlinearity (by about 0.3 % each at
    the rate ``2 (zeta f)^2`` with 8-cycle windows), and that split is not a jump.
    """
    fu, _ = up.peak()
    fd, _ = down.peak()
    shift = abs(fu - fd) / (0.5 * (fu + fd)) - baseline_shift
    drops = []
    for env in (up, down):
        a = env.amplitude
        drops.append(float(np.max(np.abs(np.diff(a))) / np.max(a)) if a.size > 1 else 0.0)
    largest = max(drops)
    return JumpReport(bool(shift > shift_tolerance or largest > drop_tolerance), float(shift), largest, fu, fd)
