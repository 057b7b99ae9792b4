"""Excitation signals for FRF runs: swept sine (chirp) and stepped sine.

Time starts at 0 at the first sample of the record.  A :class:`SweptSine` record is

    [lead-in: zero force] [sweep: A w(tau) sin(phi(tau))] [tail: zero force]

where ``tau = t - lead_in_s`` is the time into the sweep, ``w`` an optional
cosine taper and ``phi`` the integral of the instantaneous frequency, so the
force has no phase jump and starts from zero.  The tail records the free decay
of the structure: with it, the whole-record FFT ratio X(f)/F(f)
(:func:`comparisons.frf.processing.frf_from_records`) is the exact transfer function of a
linear system at any sweep rate, because the record then holds the complete
transient of both force and response.  Without it the decay of a resonance passed
near the end of the sweep is truncated and the damping comes out low.

Sweep-rate rule (measured for this package, docs/frf.md; SDOF 182 Hz /
1 %, linear sweeps 0.5-128 s): only when the sweep is evaluated *quasi-
stationarily* (tracking filter, envelope or peak hold versus the instantaneous
frequency) does the FRF depend on the sweep rate; the peak moves in the sweep
direction by about 0.28 eta % and the half-power damping grows by about
2.6 eta^2 %, with eta = (df/dt) / (zeta f)^2.  Keeping df/dt <= 2 (zeta f)^2
holds these errors below 0.5 % and 10 % (df/dt <= (zeta f)^2: 0.3 % / 2.5 %).
ISO 7626-2 quotes a similar limit (about 0.9 (zeta f)^2 Hz/s, not checked here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mbs_models.checks import check_integer, check_number

SweepLaw = Literal["linear", "log"]
SWEEP_LAWS: tuple[str, ...] = ("linear", "log")


def recommended_tail_s(frequency_hz: float, damping_ratio: float, time_constants: float = 10.0) -> float:
    """Zero-force time after a sweep that records the free decay of a mode.

    ``T_tail = n tau = n / (2 pi f zeta)`` with the envelope time constant
    ``tau = 1 / (zeta omega)`` and ``n = 10`` by default.  Measured on an SDOF
    oscillator during development: a record that stops 3.4 tau after the resonance is passed biases the
    identified damping by -10 %, 6.8 tau by -2 %, 13.6 tau by -0.2 %.

    Parameters
    ----------
    frequency_hz : float
        Natural frequency of the lowest (slowest-decaying) mode of interest [Hz], > 0.
    damping_ratio : float
        Its damping ratio, in (0, 1).
    time_constants : float
        Number n of time constants, > 0.

    Returns
    -------
    float
        Tail duration [s].
    """
    f = check_number("frequency_hz", frequency_hz, 0.0, math.inf, unit="Hz")
    zeta = check_number("damping_ratio", damping_ratio, 0.0, 1.0)
    n = check_number("time_constants", time_constants, 0.0, math.inf)
    return n / (2.0 * math.pi * f * zeta)


def sweep_rate_limit_hz_per_s(frequency_hz: float, damping_ratio: float) -> float:
    """Fastest sweep rate for a quasi-stationary FRF evaluation near one mode.

    ``df/dt <= 2 (zeta f)^2`` (measured rule, module docstring): the peak then
    moves by < 0.5 % and the half-power damping by < 10 %.  Equivalently the
    sweep takes about 2 pi tau to cross one half-power bandwidth.  The whole-
    record FFT ratio with a decay tail has no such limit.

    Parameters
    ----------
    frequency_hz : float
        Natural frequency [Hz], > 0.
    damping_ratio : float
        Damping ratio, in (0, 1).

    Returns
    -------
    float
        Sweep rate [Hz/s].
    """
    f = check_number("frequency_hz", frequency_hz, 0.0, math.inf, unit="Hz")
    zeta = check_number("damping_ratio", damping_ratio, 0.0, 1.0)
    return 2.0 * (zeta * f) ** 2


def minimum_sweep_duration_s(band_hz: tuple[float, float], frequency_hz: float, damping_ratio: float,
                             law: SweepLaw = "linear") -> float:
    """Shortest sweep over ``band_hz`` that respects :func:`sweep_rate_limit_hz_per_s` at one mode.

    Linear sweep (constant rate): ``T >= |f_end - f_start| / (2 (zeta f)^2)``.
    Log sweep (rate ``f ln(f_end/f_start) / T`` at frequency f):
    ``T >= f |ln(f_end/f_start)| / (2 (zeta f)^2)``.
    For several modes take the largest of the per-mode durations.

    Parameters
    ----------
    band_hz : (float, float)
        Start and end frequency of the sweep [Hz], both > 0 and distinct.
    frequency_hz : float
        Natural frequency of the mode [Hz], > 0.
    damping_ratio : float
        Its damping ratio, in (0, 1).
    law : {"linear", "log"}

    Returns
    -------
    float
        Sweep duration [s].
    """
    low, high = _check_band(band_hz)
    if law not in SWEEP_LAWS:
        raise ValueError(f"law = {law!r} is not allowed; allowed {SWEEP_LAWS}")
    rate = sweep_rate_limit_hz_per_s(frequency_hz, damping_ratio)
    if law == "linear":
        return (high - low) / rate
    return float(frequency_hz) * math.log(high / low) / rate


def _check_band(band_hz: tuple[float, float]) -> tuple[float, float]:
    """Validate a (start, end) frequency pair; return (low, high)."""
    try:
        first, second = band_hz
    except (TypeError, ValueError):
        raise ValueError(f"band_hz must be a pair (start, end) in Hz, got {band_hz!r}") from None
    a = check_number("band_hz[0]", first, 0.0, math.inf, unit="Hz")
    b = check_number("band_hz[1]", second, 0.0, math.inf, unit="Hz")
    if a == b:
        raise ValueError(f"band_hz = {band_hz!r} is empty; the two frequencies must differ")
    return min(a, b), max(a, b)


@dataclass(frozen=True)
class SweptSine:
    """Swept-sine force: lead-in zeros, chirp, zero tail.

    The sweep runs for ``tau = t - lead_in_s`` in [0, T], T = ``sweep_duration_s``,
    with instantaneous frequency (f0 = ``start_hz``, f1 = ``end_hz``)

        linear:  f(tau) = f0 + (f1 - f0) tau / T
        log:     f(tau) = f0 (f1 / f0)^(tau / T)

    and phase ``phi(tau) = 2 pi int_0^tau f`` (closed form in :meth:`phase_rad`):
    ``F(t) = A w(tau) sin(phi(tau))`` inside the sweep, 0 outside.  It sweeps up if
    ``end_hz > start_hz`` and down otherwise.  ``w`` is 1 unless
    ``taper_fraction > 0``: then half-cosine ramps ``(1 - cos(pi s / T_r)) / 2`` of
    length ``T_r = taper_fraction T`` fade the force in at the start and out at the
    end (``taper_fraction`` is per end; a Tukey window with alpha = 2 taper_fraction).

    Attributes
    ----------
    start_hz, end_hz : float
        Frequencies at the start and the end of the sweep [Hz], > 0, distinct.
    sweep_duration_s : float
        Duration T of the sweep [s], > 0.
    amplitude_n : float
        Force amplitude A [N], > 0.
    law : {"linear", "log"}
    lead_in_s : float
        Zero force before the sweep [s], >= 0.
    tail_s : float
        Zero force after the sweep, to record the free decay [s], >= 0; keyword
        only and without default, so the caller chooses it (see
        :func:`recommended_tail_s`).
    taper_fraction : float
        Length of each cosine ramp as a fraction of the sweep, in [0, 0.5].
    """

    start_hz: float
    end_hz: float
    sweep_duration_s: float
    amplitude_n: float
    law: SweepLaw = "linear"
    lead_in_s: float = 0.0
    tail_s: float = field(kw_only=True)
    taper_fraction: float = 0.0

    def __post_init__(self) -> None:
        check_number("start_hz", self.start_hz, 0.0, math.inf, unit="Hz")
        check_number("end_hz", self.end_hz, 0.0, math.inf, unit="Hz")
        if float(self.start_hz) == float(self.end_hz):
            raise ValueError(f"end_hz = {self.end_hz!r} must differ from start_hz = {self.start_hz!r}")
        check_number("sweep_duration_s", self.sweep_duration_s, 0.0, math.inf, unit="s")
        check_number("amplitude_n", self.amplitude_n, 0.0, math.inf, unit="N")
        if self.law not in SWEEP_LAWS:
            raise ValueError(f"law = {self.law!r} is not allowed; allowed {SWEEP_LAWS}")
        check_number("lead_in_s", self.lead_in_s, 0.0, math.inf, low_open=False, unit="s")
        check_number("tail_s", self.tail_s, 0.0, math.inf, low_open=False, unit="s")
        check_number("taper_fraction", self.taper_fraction, 0.0, 0.5, low_open=False, high_open=False)

    @property
    def total_duration_s(self) -> float:
        """Record duration ``lead_in_s + sweep_duration_s + tail_s`` [s]."""
        return float(self.lead_in_s) + float(self.sweep_duration_s) + float(self.tail_s)

    @property
    def sweep_rate_hz_per_s(self) -> float:
        """Mean sweep rate ``(end_hz - start_hz) / sweep_duration_s`` [Hz/s] (negative when sweeping down)."""
        return (float(self.end_hz) - float(self.start_hz)) / float(self.sweep_duration_s)

    def _sweep_time_s(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Time into the sweep clipped to [0, T], and the mask of times inside the sweep."""
        tau = np.asarray(t, dtype=float) - float(self.lead_in_s)
        duration = float(self.sweep_duration_s)
        inside = (tau >= 0.0) & (tau <= duration)
        return np.clip(tau, 0.0, duration), inside

    def instantaneous_frequency_hz(self, t: ArrayLike) -> NDArray[np.float64]:
        """Instantaneous frequency ``f = (1 / 2 pi) d phi / dt`` at times ``t`` [Hz].

        The sweep law of the class docstring inside the sweep; 0 in the lead-in and
        the tail, where the phase is constant and the force zero.
        """
        tau, inside = self._sweep_time_s(t)
        f0, f1, duration = float(self.start_hz), float(self.end_hz), float(self.sweep_duration_s)
        if self.law == "linear":
            f = f0 + (f1 - f0) * tau / duration
        else:
            f = f0 * (f1 / f0) ** (tau / duration)
        return np.where(inside, f, 0.0)

    def phase_rad(self, t: ArrayLike) -> NDArray[np.float64]:
        """Phase ``phi(tau) = 2 pi int_0^tau f(s) ds`` [rad], constant outside the sweep.

        linear: ``phi = 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T))``;
        log:    ``phi = 2 pi f0 (exp(k tau) - 1) / k`` with ``k = ln(f1 / f0) / T``.
        """
        tau, _ = self._sweep_time_s(t)
        f0, f1, duration = float(self.start_hz), float(self.end_hz), float(self.sweep_duration_s)
        if self.law == "linear":
            cycles = f0 * tau + 0.5 * (f1 - f0) * tau**2 / duration
        else:
            k = math.log(f1 / f0) / duration
            cycles = f0 * np.expm1(k * tau) / k
        return 2.0 * np.pi * cycles

    def envelope(self, t: ArrayLike) -> NDArray[np.float64]:
        """Taper ``w`` (1 in the sweep body, half-cosine ramps at the ends, 0 outside the sweep)."""
        tau, inside = self._sweep_time_s(t)
        ramp_s = float(self.taper_fraction) * float(self.sweep_duration_s)
        w = np.ones_like(tau)
        if ramp_s > 0.0:
            distance_to_end = np.minimum(tau, float(self.sweep_duration_s) - tau)
            in_ramp = distance_to_end < ramp_s
            w = np.where(in_ramp, 0.5 * (1.0 - np.cos(np.pi * distance_to_end / ramp_s)), 1.0)
        return np.where(inside, w, 0.0)

    def force_n(self, t: ArrayLike) -> NDArray[np.float64]:
        """Force ``F(t) = A w(tau) sin(phi(tau))`` [N], vectorised over ``t`` [s] (0 outside the sweep)."""
        return float(self.amplitude_n) * self.envelope(t) * np.sin(self.phase_rad(t))

    def scalar_force_function(self) -> Callable[[float], float]:
        """``F(t)`` for one scalar time, with ``math`` only (fast in simulation user functions).

        Same values as :meth:`force_n` (tested to 1e-12 relative).
        """
        amplitude = float(self.amplitude_n)
        lead, duration = float(self.lead_in_s), float(self.sweep_duration_s)
        f0, f1 = float(self.start_hz), float(self.end_hz)
        ramp = float(self.taper_fraction) * duration
        linear = self.law == "linear"
        slope = (f1 - f0) / duration
        k = 0.0 if linear else math.log(f1 / f0) / duration
        two_pi = 2.0 * math.pi

        def force(t: float) -> float:
            tau = t - lead
            if tau < 0.0 or tau > duration:
                return 0.0
            cycles = f0 * tau + 0.5 * slope * tau * tau if linear else f0 * math.expm1(k * tau) / k
            w = 1.0
            if ramp > 0.0:
                edge = min(tau, duration - tau)
                if edge < ramp:
                    w = 0.5 * (1.0 - math.cos(math.pi * edge / ramp))
            return amplitude * w * math.sin(two_pi * cycles)

        return force

    def sample_times_s(self, sample_rate_hz: float) -> NDArray[np.float64]:
        """Sample times ``k / fs``, k = 0 .. round(total_duration_s fs) - 1, covering the record [s].

        Raises ValueError unless the highest swept frequency is below the Nyquist
        frequency ``fs / 2``.
        """
        fs = check_number("sample_rate_hz", sample_rate_hz, 0.0, math.inf, unit="Hz")
        f_max = max(float(self.start_hz), float(self.end_hz))
        if f_max >= 0.5 * fs:
            raise ValueError(f"sample_rate_hz = {sample_rate_hz!r} is out of range; allowed "
                             f"(> 2 x {f_max:g} Hz, the highest swept frequency)")
        return np.arange(int(round(self.total_duration_s * fs))) / fs


@dataclass(frozen=True)
class SteppedSine:
    """Stepped-sine plan: dwell at each frequency until the FRF estimate settles.

    At each frequency the force is ``F(t) = A sin(2 pi f t)``; the response is cut
    into blocks of ``periods_per_block`` whole periods and the first-harmonic ratio
    H_k of block k is accepted when ``|H_k - H_(k-1)| < tolerance |H_k|`` after at
    least ``min_blocks`` blocks (:func:`comparisons.frf.processing.stepped_sine_point`).
    Measured on an SDOF oscillator during development: the residual transient error is about
    ``tolerance / (1 - exp(-T_block / tau))``, so use blocks ``T_block >~ tau`` or a
    proportionally tighter tolerance; 20 periods and 1e-3 gave <= 2e-3 on a 1 % SDOF.

    Attributes
    ----------
    frequencies_hz : tuple of float
        Dwell frequencies [Hz], each > 0 (non-empty).
    amplitude_n : float
        Force amplitude [N], > 0.
    periods_per_block : int
        Whole periods per block, >= 1.
    tolerance : float
        Relative steady-state tolerance, in (0, 1).
    min_blocks : int
        Fewest blocks before a dwell may be accepted, >= 2.
    max_blocks : int
        Most blocks per dwell, >= ``min_blocks``.
    """

    frequencies_hz: tuple[float, ...]
    amplitude_n: float
    periods_per_block: int = 20
    tolerance: float = 1e-3
    min_blocks: int = 2
    max_blocks: int = 50

    def __post_init__(self) -> None:
        try:
            frequencies = tuple(float(f) for f in np.atleast_1d(np.asarray(self.frequencies_hz, dtype=float)))
        except (TypeError, ValueError):
            raise ValueError(f"frequencies_hz must be a sequence of numbers, got {self.frequencies_hz!r}") from None
        if not frequencies:
            raise ValueError("frequencies_hz is empty; give at least one frequency in Hz")
        for i, f in enumerate(frequencies):
            check_number(f"frequencies_hz[{i}]", f, 0.0, math.inf, unit="Hz")
        object.__setattr__(self, "frequencies_hz", frequencies)
        check_number("amplitude_n", self.amplitude_n, 0.0, math.inf, unit="N")
        check_integer("periods_per_block", self.periods_per_block, 1)
        check_number("tolerance", self.tolerance, 0.0, 1.0)
        check_integer("min_blocks", self.min_blocks, 2)
        check_integer("max_blocks", self.max_blocks, int(self.min_blocks))

    def block_duration_s(self, frequency_hz: float) -> float:
        """Duration of one block, ``periods_per_block / f`` [s]."""
        f = check_number("frequency_hz", frequency_hz, 0.0, math.inf, unit="Hz")
        return self.periods_per_block / f

    def max_dwell_s(self, frequency_hz: float) -> float:
        """Longest dwell at ``frequency_hz``, ``max_blocks periods_per_block / f`` [s]."""
        return self.max_blocks * self.block_duration_s(frequency_hz)

    def force_n(self, t: ArrayLike, frequency_hz: float) -> NDArray[np.float64]:
        """Force ``A sin(2 pi f t)`` [N] at times ``t`` [s], vectorised."""
        f = check_number("frequency_hz", frequency_hz, 0.0, math.inf, unit="Hz")
        return float(self.amplitude_n) * np.sin(2.0 * np.pi * f * np.asarray(t, dtype=float))


@dataclass(frozen=True)
class SteppedSchedule:
    """Stepped sine as one phase-continuous force record (for one time-domain run).

    Dwell k lasts ``settle_s + blocks * periods_per_block / f_k`` at
    ``frequencies_hz[k]``; the phase carries over between dwells, so the force has
    no jumps.  The blocks after the settling time are what
    :func:`comparisons.frf.processing.stepped_sine_point` checks for steady state.  (A
    :class:`SteppedSine` plan instead dwells adaptively, one record per frequency.)
    """

    frequencies_hz: tuple[float, ...]
    amplitude_n: float
    settle_s: float
    periods_per_block: int = 20
    blocks: int = 3

    def dwell_s(self, k: int) -> float:
        return self.settle_s + self.blocks * self.periods_per_block / self.frequencies_hz[k]

    @property
    def starts_s(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum([self.dwell_s(k) for k in range(len(self.frequencies_hz))])])

    @property
    def total_duration_s(self) -> float:
        return float(self.starts_s[-1])

    def scalar_force_function(self) -> Callable[[float], float]:
        starts = self.starts_s
        freqs = np.asarray(self.frequencies_hz)
        phase0 = np.concatenate([[0.0], np.cumsum(2 * np.pi * freqs * np.diff(starts))])
        amplitude = float(self.amplitude_n)
        last = len(freqs) - 1

        def force(t: float) -> float:
            k = min(int(np.searchsorted(starts, t, side="right")) - 1, last)
            if k < 0:
                return 0.0
            return amplitude * math.sin(phase0[k] + 2 * math.pi * freqs[k] * (t - starts[k]))

        return force
