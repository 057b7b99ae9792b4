"""Frequency response functions from time records, stepped-sine points, modal identification.

Conventions: an FRF is the response per unit force, by default the receptance
``H = X / F`` [m/N], on frequencies in Hz; a phasor ``P`` of a signal ``y`` means
``y(t) = Re(P exp(i omega t))``, so ``H = X / F`` carries the response phase
relative to the force.  The analytic reference is the viscous modal receptance
(:func:`modal_receptance`)

    H(f) = sum_r A_r / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega),   omega = 2 pi f.

Estimators (measurements in docs/frf.md):

* one swept-sine record: the whole-record FFT ratio X(f) / F(f), rectangular (no)
  window, the record holding the free decay after the sweep.  The record then
  contains the complete transient of both signals, so there is no leakage and the
  ratio is the system's transfer function at every bin, at any sweep rate
  (measured on a 182 Hz / 1 % SDOF up to 1600 Hz/s: f < 0.001 %, zeta < 0.1 %).
  A Hann window biases the damping by -2 to -40 %, Welch segments by +-10 to 45 %,
  and a record without tail by up to -10 %.
* several records of the same test (repeated sweeps, rows of 2-D arrays):
  bin-wise averages ``H1 = sum conj(F) X / sum |F|^2`` (unbiased by response noise),
  ``H2 = sum |X|^2 / sum conj(X) F`` (unbiased by force noise) and the ordinary
  coherence ``gamma^2 = |sum conj(F) X|^2 / (sum |F|^2 sum |X|^2) = |H1 / H2|``,
  in [0, 1], 1 for noise-free records of a linear system.
* stepped sine: first harmonic of each dwell by least squares
  (:func:`first_harmonic`), accepted once steady (:func:`stepped_sine_point`).

Modal identification (:func:`identify_modes`): sdypy-EMA's LSCF poles (imported
lazily: ~0.7 s), validated, with a single-mode least-squares fit as fallback, or
peak picking with half-power bandwidth as the simple baseline.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mbs_models.checks import check_integer, check_number

Estimator = Literal["ratio", "h1", "h2"]
ESTIMATORS: tuple[str, ...] = ("ratio", "h1", "h2")
IdentificationMethod = Literal["lscf", "sdof-fit", "peak"]
IDENTIFICATION_METHODS: tuple[str, ...] = ("lscf", "sdof-fit", "peak")

#: A mode identified near a guess f_g must lie within ``SEARCH_FRACTION * f_g`` of it.
SEARCH_FRACTION = 0.15
#: Identified damping ratios must lie in (0, MAX_DAMPING_RATIO).
MAX_DAMPING_RATIO = 0.3
#: Relative spread of the time steps accepted as uniform sampling.
UNIFORM_STEP_RTOL = 1e-6


class ModeIdentificationError(ValueError):
    """No valid mode was found near a frequency guess."""


# --------------------------------------------------------------------------- validation


def _check_band(band_hz: tuple[float, float] | None, name: str = "band_hz") -> tuple[float, float] | None:
    """Validate an optional (low, high) band with 0 <= low < high; return floats."""
    if band_hz is None:
        return None
    try:
        low, high = band_hz
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high) in Hz, got {band_hz!r}") from None
    low = check_number(f"{name}[0]", low, 0.0, math.inf, low_open=False, unit="Hz")
    high = check_number(f"{name}[1]", high, low, math.inf, unit="Hz")
    return low, high


def _uniform_step(values: NDArray[np.float64], name: str, unit: str) -> float:
    """Step of a uniformly spaced increasing 1-D grid, or ValueError.

    Uniform means every step is within ``UNIFORM_STEP_RTOL`` (relative) of the mean step.
    """
    if values.ndim != 1 or values.size < 2:
        raise ValueError(f"{name} must be 1-D with at least 2 samples, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} contains non-finite values")
    steps = np.diff(values)
    step = (values[-1] - values[0]) / (values.size - 1)
    if not step > 0:
        raise ValueError(f"{name} must be increasing")
    spread = float(np.max(np.abs(steps - step)) / step)
    if spread > UNIFORM_STEP_RTOL:
        raise ValueError(
            f"{name} is not uniformly sampled: steps range from {steps.min():.6g} to {steps.max():.6g} {unit} "
            f"(relative spread {spread:.2g}, allowed <= {UNIFORM_STEP_RTOL:g}); resample onto a uniform grid first"
        )
    return float(step)


def _is_uniform(values: NDArray[np.float64]) -> bool:
    try:
        _uniform_step(values, "grid", "")
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------- FRF container


@dataclass(frozen=True, eq=False)
class FRF:
    """A frequency response function on a frequency grid.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n,)
        Strictly increasing frequencies [Hz].
    response_per_force : ndarray of complex, shape (n,)
        Response per unit force; receptance [m/N] by convention.
    coherence : ndarray, shape (n,), or None
        Ordinary coherence gamma^2 in [0, 1] (H1/H2 estimates), None otherwise.
    estimator : str
        How it was obtained ("ratio", "h1", "h2", "stepped-sine", "analytic", ...).

    The arrays are copied and made read-only.
    """

    frequency_hz: NDArray[np.float64]
    response_per_force: NDArray[np.complex128]
    coherence: NDArray[np.float64] | None
    estimator: str

    def __post_init__(self) -> None:
        frequency = np.array(self.frequency_hz, dtype=float)
        response = np.array(self.response_per_force, dtype=complex)
        if frequency.ndim != 1 or frequency.size < 1:
            raise ValueError(f"frequency_hz must be 1-D and non-empty, got shape {frequency.shape}")
        if response.shape != frequency.shape:
            raise ValueError(
                f"response_per_force has shape {response.shape}; must match frequency_hz {frequency.shape}"
            )
        if not np.all(np.isfinite(frequency)) or np.any(frequency < 0) or np.any(np.diff(frequency) <= 0):
            raise ValueError("frequency_hz must be finite, >= 0 and strictly increasing")
        coherence = None
        if self.coherence is not None:
            coherence = np.array(self.coherence, dtype=float)
            if coherence.shape != frequency.shape:
                raise ValueError(f"coherence has shape {coherence.shape}; must match frequency_hz {frequency.shape}")
            coherence.setflags(write=False)
        frequency.setflags(write=False)
        response.setflags(write=False)
        object.__setattr__(self, "frequency_hz", frequency)
        object.__setattr__(self, "response_per_force", response)
        object.__setattr__(self, "coherence", coherence)
        object.__setattr__(self, "estimator", str(self.estimator))

    @property
    def magnitude(self) -> NDArray[np.float64]:
        """``|H|`` (m/N for a receptance)."""
        return np.abs(self.response_per_force)

    @property
    def phase_rad(self) -> NDArray[np.float64]:
        """Phase of H relative to the force, wrapped to (-pi, pi] [rad]."""
        return np.angle(self.response_per_force)

    def band(self, low_hz: float, high_hz: float) -> FRF:
        """Sub-FRF on ``low_hz <= f <= high_hz`` (same estimator); ValueError if that is empty."""
        low, high = _check_band((low_hz, high_hz), "band")
        keep = (self.frequency_hz >= low) & (self.frequency_hz <= high)
        if not np.any(keep):
            raise ValueError(
                f"band ({low:g}, {high:g}) Hz holds no frequency of this FRF; its data span "
                f"[{self.frequency_hz[0]:g}, {self.frequency_hz[-1]:g}] Hz"
            )
        coherence = None if self.coherence is None else self.coherence[keep]
        return FRF(self.frequency_hz[keep], self.response_per_force[keep], coherence, self.estimator)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``estimator``, ``frequency_hz``, ``magnitude_m_per_n``, ``phase_deg``,
        ``coherence`` (lists; non-finite values become None)."""

        def listed(values: NDArray[np.float64]) -> list[float | None]:
            return [float(v) if math.isfinite(v) else None for v in values]

        return {
            "estimator": self.estimator,
            "frequency_hz": listed(self.frequency_hz),
            "magnitude_m_per_n": listed(self.magnitude),
            "phase_deg": listed(np.degrees(self.phase_rad)),
            "coherence": None if self.coherence is None else listed(self.coherence),
        }


def modal_receptance(frequency_hz: ArrayLike, natural_hz: ArrayLike, damping_ratio: ArrayLike,
                     modal_constant: ArrayLike) -> NDArray[np.complex128]:
    """Receptance of a sum of viscously damped modes [m/N].

    ``H(f) = sum_r A_r / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)`` with
    ``omega = 2 pi f``, ``omega_r = 2 pi f_r`` and ``A_r = phi_j phi_k / m_r`` [1/kg]
    (Ewins, *Modal Testing*, 2000, eq. 2.71 with viscous damping).  A single mode
    with ``A = 1/m`` is the SDOF ``x/F = 1 / (k - m omega^2 + i c omega)``.

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies [Hz], >= 0.
    natural_hz, damping_ratio, modal_constant : array_like, shape (m,) or scalar
        Natural frequencies [Hz] (> 0), damping ratios (in [0, 1)) and modal
        constants [1/kg] (real or complex) of the m modes.

    Returns
    -------
    ndarray of complex, shape of ``frequency_hz``
    """
    f = np.asarray(frequency_hz, dtype=float)
    fr = np.atleast_1d(np.asarray(natural_hz, dtype=float))
    zeta = np.broadcast_to(np.atleast_1d(np.asarray(damping_ratio, dtype=float)), fr.shape)
    constant = np.broadcast_to(np.atleast_1d(np.asarray(modal_constant, dtype=complex)), fr.shape)
    if fr.ndim != 1:
        raise ValueError(f"natural_hz must be a scalar or 1-D, got shape {fr.shape}")
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("frequency_hz must be finite and >= 0")
    if not np.all(np.isfinite(fr)) or np.any(fr <= 0):
        raise ValueError(f"natural_hz = {fr.tolist()} is out of range; allowed (0, inf) Hz")
    if not np.all(np.isfinite(zeta)) or np.any((zeta < 0) | (zeta >= 1)):
        raise ValueError(f"damping_ratio = {zeta.tolist()} is out of range; allowed [0, 1)")
    omega = 2.0 * np.pi * f[..., None]
    omega_r = 2.0 * np.pi * fr
    return np.sum(constant / (omega_r**2 - omega**2 + 2j * zeta * omega_r * omega), axis=-1)


# --------------------------------------------------------------------------- FRF from time records


def frf_from_records(time_s: ArrayLike, force_n: ArrayLike, response_m: ArrayLike,
                     band_hz: tuple[float, float] | None = None, estimator: Estimator = "ratio") -> FRF:
    """FRF from transient records (sweeps with free-decay tails) by whole-record FFT.

    With ``X_k, F_k`` the rectangular-window DFTs of record k (``numpy.fft.rfft``,
    bins ``j / T_record``):

    * ``"ratio"`` (one record): ``H = X / F``.  Valid without a window because the
      record holds the whole transient (zero force and a decayed response at both
      ends); see the module docstring.  Give ``lead_in_s``/``tail_s`` accordingly
      (:func:`comparisons.excitation.recommended_tail_s`).
    * ``"h1"``: ``H1 = sum_k conj(F_k) X_k / sum_k |F_k|^2`` (Bendat & Piersol,
      *Random Data*, 2010, eq. 9.63 / Ewins 2000 sec. 3.11).
    * ``"h2"``: ``H2 = sum_k |X_k|^2 / sum_k conj(X_k) F_k``.

    For ``"h1"``/``"h2"`` the coherence ``gamma^2 = |H1 / H2|`` is returned as well
    (identically 1 for a single record, so it needs repeated records to mean
    anything).  Bins where F is zero give inf/nan; outside the excitation band H is
    meaningless, so restrict with ``band_hz``.

    Parameters
    ----------
    time_s : array_like, shape (n,)
        Sample times [s], uniformly spaced (checked to a relative 1e-6).
    force_n, response_m : array_like, shape (n,) or (k, n)
        Force [N] and response [m]: one record, or k records (one per row) on the
        same time grid.
    band_hz : (float, float), optional
        Keep only ``low <= f <= high`` [Hz].
    estimator : {"ratio", "h1", "h2"}
        ``"ratio"`` needs exactly one record.

    Returns
    -------
    FRF
    """
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator = {estimator!r} is not allowed; allowed {ESTIMATORS}")
    band = _check_band(band_hz)
    time = np.asarray(time_s, dtype=float)
    step_s = _uniform_step(time, "time_s", "s")
    force = np.atleast_2d(np.asarray(force_n, dtype=float))
    response = np.atleast_2d(np.asarray(response_m, dtype=float))
    if force.ndim != 2 or force.shape != response.shape or force.shape[1] != time.size:
        raise ValueError(
            f"force_n {np.shape(force_n)} and response_m {np.shape(response_m)} must both be (n,) or (k, n) "
            f"with n = len(time_s) = {time.size}"
        )
    if not (np.all(np.isfinite(force)) and np.all(np.isfinite(response))):
        raise ValueError("force_n and response_m must be finite")
    if estimator == "ratio" and force.shape[0] != 1:
        raise ValueError(
            f"estimator 'ratio' takes one record, got {force.shape[0]}; use 'h1' or 'h2' to average records"
        )
    frequency = np.fft.rfftfreq(time.size, step_s)
    if band is not None and not np.any((frequency >= band[0]) & (frequency <= band[1])):
        raise ValueError(f"band_hz = {band_hz!r} holds no FFT bin; bins span [0, {frequency[-1]:g}] Hz "
                         f"at {frequency[1]:g} Hz spacing")
    spectrum_f = np.fft.rfft(force, axis=-1)
    spectrum_x = np.fft.rfft(response, axis=-1)
    coherence = None
    with np.errstate(divide="ignore", invalid="ignore"):
        if estimator == "ratio":
            h = spectrum_x[0] / spectrum_f[0]
        else:
            cross_fx = np.sum(np.conj(spectrum_f) * spectrum_x, axis=0)
            auto_f = np.sum(np.abs(spectrum_f) ** 2, axis=0)
            auto_x = np.sum(np.abs(spectrum_x) ** 2, axis=0)
            h = cross_fx / auto_f if estimator == "h1" else auto_x / np.conj(cross_fx)
            coherence = np.abs(cross_fx) ** 2 / (auto_f * auto_x)
    result = FRF(frequency, h, coherence, estimator)
    return result if band is None else result.band(*band)


# --------------------------------------------------------------------------- stepped sine


def first_harmonic(signal: ArrayLike, sample_rate_hz: float, frequency_hz: float, with_offset: bool = True) -> complex:
    """Complex amplitude of the component of ``signal`` at ``frequency_hz``.

    Linear least squares ``y_k ~ a cos(omega t_k) + b sin(omega t_k) [+ c]`` with
    ``t_k = k / fs`` (t = 0 at the first sample), returning the phasor
    ``P = a - i b`` so that ``y ~ Re(P exp(i omega t))``.  Unlike a DFT bin it is
    exact for any record length, not only whole periods in whole samples.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples, at least one period long.
    sample_rate_hz : float
        Sampling rate fs [Hz], > 0.
    frequency_hz : float
        Known frequency [Hz], in (0, fs/2).
    with_offset : bool
        Fit a constant c as well (recommended: offsets would otherwise leak in).

    Returns
    -------
    complex
    """
    fs = check_number("sample_rate_hz", sample_rate_hz, 0.0, math.inf, unit="Hz")
    f = check_number("frequency_hz", frequency_hz, 0.0, 0.5 * fs, unit="Hz (0 to the Nyquist frequency)")
    y = np.asarray(signal, dtype=float)
    if y.ndim != 1 or not np.all(np.isfinite(y)):
        raise ValueError(f"signal must be 1-D and finite, got shape {y.shape}")
    if y.size < max(3, math.ceil(fs / f)):
        raise ValueError(f"signal has {y.size} samples, less than one period ({fs / f:.4g} samples) "
                         f"at {f:g} Hz; allowed >= max(3, fs/f)")
    omega_t = 2.0 * np.pi * f * np.arange(y.size) / fs
    columns = [np.cos(omega_t), np.sin(omega_t)] + ([np.ones_like(omega_t)] if with_offset else [])
    coefficients, *_ = np.linalg.lstsq(np.column_stack(columns), y, rcond=None)
    return complex(coefficients[0], -coefficients[1])


@dataclass(frozen=True)
class SteppedSinePoint:
    """Result of one stepped-sine dwell.

    Attributes
    ----------
    frequency_hz : float
        Dwell frequency [Hz].
    response_per_force : complex
        H of the last block used (the accepted one when converged) [m/N].
    converged : bool
        Whether the steady-state criterion was met within the record.
    blocks_used : int
        Number of blocks examined (up to and including the accepted one).
    """

    frequency_hz: float
    response_per_force: complex
    converged: bool
    blocks_used: int


def stepped_sine_point(time_s: ArrayLike, force_n: ArrayLike, response_m: ArrayLike, frequency_hz: float,
                       periods_per_block: int = 20, tolerance: float = 1e-3, min_blocks: int = 2) -> SteppedSinePoint:
    """Steady-state FRF value of one stepped-sine dwell.

    The record is cut into consecutive blocks of ``N = periods_per_block`` periods
    (``round(N fs / f)`` samples); block k gives ``H_k = P_x / P_F`` from
    :func:`first_harmonic` of response and force over that block (the phase
    reference cancels).  The dwell is accepted at the first k >= ``min_blocks``
    with ``|H_k - H_(k-1)| < tolerance |H_k|``; the residual transient error is
    then about ``tolerance / (1 - exp(-T_block / tau))`` (measured on an SDOF oscillator).

    Parameters
    ----------
    time_s : array_like, shape (n,)
        Uniform sample times [s] from the start of the dwell.
    force_n, response_m : array_like, shape (n,)
        Force [N] and response [m].
    frequency_hz : float
        Dwell frequency [Hz], in (0, fs/2).
    periods_per_block : int
        >= 1.
    tolerance : float
        In (0, 1).
    min_blocks : int
        >= 2; the record must hold at least this many blocks.

    Returns
    -------
    SteppedSinePoint
        If the criterion is never met, the last full block with ``converged=False``.
    """
    time = np.asarray(time_s, dtype=float)
    fs = 1.0 / _uniform_step(time, "time_s", "s")
    f = check_number("frequency_hz", frequency_hz, 0.0, 0.5 * fs, unit="Hz (0 to the Nyquist frequency)")
    periods = check_integer("periods_per_block", periods_per_block, 1)
    tol = check_number("tolerance", tolerance, 0.0, 1.0)
    blocks_min = check_integer("min_blocks", min_blocks, 2)
    force = np.asarray(force_n, dtype=float)
    response = np.asarray(response_m, dtype=float)
    if force.shape != time.shape or response.shape != time.shape:
        raise ValueError(f"force_n {force.shape} and response_m {response.shape} must match time_s {time.shape}")
    block_samples = int(round(periods * fs / f))
    n_blocks = time.size // block_samples
    if n_blocks < blocks_min:
        raise ValueError(
            f"the record holds {n_blocks} block(s) of {periods} periods ({block_samples} samples) at {f:g} Hz; "
            f"min_blocks = {blocks_min} needs >= {blocks_min * block_samples} samples, got {time.size}"
        )
    previous: complex | None = None
    h = 0j
    for k in range(n_blocks):
        block = slice(k * block_samples, (k + 1) * block_samples)
        h = first_harmonic(response[block], fs, f) / first_harmonic(force[block], fs, f)
        if previous is not None and k + 1 >= blocks_min and abs(h - previous) < tol * abs(h):
            return SteppedSinePoint(f, h, True, k + 1)
        previous = h
    return SteppedSinePoint(f, h, False, n_blocks)


# --------------------------------------------------------------------------- modal identification


@dataclass(frozen=True)
class ModalEstimate:
    """One identified mode.

    Attributes
    ----------
    frequency_hz : float
        Natural (undamped) frequency [Hz]; for ``method == "peak"`` the frequency
        of the |H| peak, which is lower by about zeta^2 (see :func:`identify_modes`).
    damping_ratio : float
        Viscous damping ratio (fraction of critical).
    peak_magnitude : float
        ``|H|`` of the data at the resonance peak, parabolically interpolated [m/N].
    method : str
        ``"lscf"``, ``"sdof-fit"`` (including LSCF fallbacks) or ``"peak"``.
    """

    frequency_hz: float
    damping_ratio: float
    peak_magnitude: float
    method: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "peak_magnitude_m_per_n": self.peak_magnitude,
            "method": self.method,
        }


def _parabolic_peak(frequency: NDArray[np.float64], magnitude: NDArray[np.float64]) -> tuple[float, float, int]:
    """Peak of |H| on a grid: (frequency, magnitude, index of the max bin).

    Three-point parabola through ``(f^2, 1/|H|^2)`` at the max bin and its two
    neighbours; exact for an isolated receptance mode, for which ``1/|H|^2 =
    ((omega_r^2 - omega^2)^2 + (2 zeta omega_r omega)^2) / |A|^2`` is quadratic in
    ``omega^2``.  At an edge of the grid, or without a proper minimum, the max bin.
    """
    i = int(np.argmax(magnitude))
    if 0 < i < magnitude.size - 1 and np.all(magnitude[i - 1:i + 2] > 0):
        u = frequency[i - 1:i + 2] ** 2
        v = 1.0 / magnitude[i - 1:i + 2] ** 2
        a, b, c = np.polyfit(u - u[1], v, 2)
        if a > 0:
            shift = -b / (2.0 * a)
            v_min = c - b * b / (4.0 * a)
            if u[0] - u[1] <= shift <= u[2] - u[1] and v_min > 0:
                return math.sqrt(u[1] + shift), 1.0 / math.sqrt(v_min), i
    return float(frequency[i]), float(magnitude[i]), i


def peak_frequency_hz(frf: FRF, band_hz: tuple[float, float] | None = None) -> float:
    """Frequency of the largest ``|H|`` in ``band_hz``, interpolated between bins [Hz].

    Parabolic interpolation around the max bin, in the variables ``(f^2, 1/|H|^2)``
    which make it exact for an isolated receptance mode (peak at
    ``f_r sqrt(1 - 2 zeta^2)``, Ewins 2000 sec. 2.2).

    Parameters
    ----------
    frf : FRF
    band_hz : (float, float), optional
        Search band [Hz]; the whole FRF if omitted.
    """
    sub = frf if band_hz is None else frf.band(*_check_band(band_hz))
    return _parabolic_peak(sub.frequency_hz, sub.magnitude)[0]


def _half_power_damping(frf: FRF, index: int, peak_hz: float, peak_magnitude: float) -> float | None:
    """Half-power damping ``(f_2 - f_1) / (2 f_peak)``; f_1, f_2 where |H| = peak / sqrt 2
    (linear interpolation between the bracketing bins).  None if a crossing is off the grid."""
    frequency, magnitude = frf.frequency_hz, frf.magnitude
    level = peak_magnitude / math.sqrt(2.0)
    below = np.nonzero(magnitude[:index + 1] < level)[0]
    above = np.nonzero(magnitude[index:] < level)[0]
    if below.size == 0 or above.size == 0:
        return None
    j = int(below[-1])
    k = index + int(above[0])
    f1 = float(np.interp(level, magnitude[j:j + 2], frequency[j:j + 2]))
    f2 = float(np.interp(level, magnitude[k - 1:k + 1][::-1], frequency[k - 1:k + 1][::-1]))
    return (f2 - f1) / (2.0 * peak_hz)


def _peak_near(frf: FRF, frequency_hz: float, damping_ratio: float) -> float:
    """Interpolated |H| peak within max(2 zeta f, 2 bins) of ``frequency_hz``."""
    step = float(np.median(np.diff(frf.frequency_hz))) if frf.frequency_hz.size > 1 else 0.0
    half_width = max(2.0 * damping_ratio * frequency_hz, 2.0 * step)
    keep = np.abs(frf.frequency_hz - frequency_hz) <= half_width
    if not np.any(keep):
        keep = np.abs(frf.frequency_hz - frequency_hz) == np.min(np.abs(frf.frequency_hz - frequency_hz))
    return _parabolic_peak(frf.frequency_hz[keep], frf.magnitude[keep])[1]


@contextlib.contextmanager
def _quiet_sdypy() -> Iterator[Any]:
    """Import sdypy.EMA lazily and silence it for the duration of the block.

    ``select_closest_poles`` always wraps its loop in ``tqdm`` (no switch in
    sdypy-EMA 0.31.0), so ``sdypy.EMA.stabilization.tqdm`` is replaced by an identity for the
    block and restored afterwards; its warnings (band clamping, deprecations) are
    suppressed.  Not thread-safe with concurrent sdypy users.
    """
    from sdypy import EMA
    from sdypy.EMA import stabilization

    original = getattr(stabilization, "tqdm", None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if original is not None:
            stabilization.tqdm = lambda iterable, *args, **kwargs: iterable
        try:
            yield EMA
        finally:
            if original is not None:
                stabilization.tqdm = original


def _lscf_modes(frf: FRF, guesses_hz: Sequence[float], order: int) -> list[tuple[float, float] | None]:
    """LSCF (sdypy-EMA 0.31.0) pole closest to each guess, or None where it fails the checks.

    ``Model(frf_form='receptance', lower=first positive bin, upper=last bin)``,
    ``get_poles(method='lscf')``, then per guess ``select_closest_poles([g],
    f_window=2 SEARCH_FRACTION g)``.  Accepted only if ``f > 0``,
    ``|f - g| <= SEARCH_FRACTION g``, ``0 < zeta < MAX_DAMPING_RATIO`` and f inside
    the band; sdypy otherwise returns -0.0 or the nearest other pole silently
    (sdypy-EMA 0.31.0; tests/comparisons/test_frf.py checks the guard).  Needs a uniform grid that is a multiple of its
    step (sdypy zero-pads down to 0 Hz; a misaligned grid biases f by ~0.03 %).
    """
    frequency = frf.frequency_hz
    if frequency.size < 8 or not _is_uniform(frequency):
        return [None] * len(guesses_hz)
    step = (frequency[-1] - frequency[0]) / (frequency.size - 1)
    if abs(frequency[0] / step - round(frequency[0] / step)) > 1e-6:
        return [None] * len(guesses_hz)
    lower = float(frequency[1] if frequency[0] == 0 else frequency[0])
    upper = float(frequency[-1])
    results: list[tuple[float, float] | None] = []
    try:
        with _quiet_sdypy() as EMA:
            model = EMA.Model(frf=frf.response_per_force[None, :], freq=frequency, lower=lower, upper=upper,
                              pol_order_high=int(order), frf_form="receptance")
            model.get_poles(method="lscf", show_progress=False)
            for guess in guesses_hz:
                try:
                    model.select_closest_poles([float(guess)], f_window=max(2.0 * SEARCH_FRACTION * guess, 4.0 * step))
                    f, zeta = float(model.nat_freq[0]), float(model.nat_xi[0])
                except Exception:  # sdypy raises bare Exception; an empty window breaks least_squares
                    results.append(None)
                    continue
                valid = (f > 0 and abs(f - guess) <= SEARCH_FRACTION * guess
                         and 0 < zeta < MAX_DAMPING_RATIO and lower <= f <= upper)
                results.append((f, zeta) if valid else None)
    except Exception:  # sdypy raises bare Exception (and LinAlgError); every mode then falls back
        return [None] * len(guesses_hz)
    return results


def _sdof_model(x: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Normalised single mode plus residuals: ``a / (x0^2 - x^2 + 2 i zeta x0 x) + c0 + c1 (x - 1)``."""
    x0, zeta, a_re, a_im, c0_re, c0_im, c1_re, c1_im = p
    return ((a_re + 1j * a_im) / (x0**2 - x**2 + 2j * zeta * x0 * x)
            + (c0_re + 1j * c0_im) + (c1_re + 1j * c1_im) * (x - 1.0))


def _sdof_fit(frf: FRF, guess_hz: float) -> tuple[float, float] | None:
    """Single-mode complex least-squares fit near ``guess_hz``; (f_r, zeta) or None.

    Model ``H(f) = A / (f_r^2 - f^2 + 2 i zeta f_r f) + R0 + R1 (f - f_p)`` (complex
    A, R0, R1: the constant and slope absorb the other modes), fitted with
    ``scipy.optimize.least_squares`` to the complex data in a window of half-width
    ``clip(6 zeta_0 f_p, 8 bins, 0.3 f_p)`` around the |H| peak f_p nearest the
    guess (zeta_0: half-power start value).  None without an interior peak within
    ``SEARCH_FRACTION`` of the guess, or if the fit fails the LSCF checks.
    """
    from scipy.optimize import least_squares

    frequency = frf.frequency_hz
    search = np.abs(frequency - guess_hz) <= SEARCH_FRACTION * guess_hz
    if np.count_nonzero(search) < 3:
        return None
    indices = np.nonzero(search)[0]
    local = int(np.argmax(frf.magnitude[search]))
    if local in (0, indices.size - 1):
        return None  # no resonance peak inside the search window, only a skirt
    f_peak, mag_peak, _ = _parabolic_peak(frequency[search], frf.magnitude[search])
    peak_index = int(indices[local])
    zeta0 = _half_power_damping(frf, peak_index, f_peak, mag_peak) or 0.02
    step = float(np.median(np.diff(frequency)))
    zeta0 = float(np.clip(zeta0, step / f_peak, MAX_DAMPING_RATIO))
    half_width = float(np.clip(6.0 * zeta0 * f_peak, 8.0 * step, 0.3 * f_peak))
    window = np.abs(frequency - f_peak) <= half_width
    if np.count_nonzero(window) < 12:
        return None
    x = frequency[window] / f_peak
    y = frf.response_per_force[window] / mag_peak
    phase = frf.response_per_force[peak_index] / abs(frf.response_per_force[peak_index])
    a0 = 2j * zeta0 * phase  # H(f_peak) ~ a / (2 i zeta) = phase
    start = np.array([1.0, zeta0, a0.real, a0.imag, 0.0, 0.0, 0.0, 0.0])
    lower = [0.5, 1e-6] + [-np.inf] * 6
    upper = [1.5, 0.9] + [np.inf] * 6

    def residual(p: NDArray[np.float64]) -> NDArray[np.float64]:
        r = _sdof_model(x, p) - y
        return np.concatenate([r.real, r.imag])

    solution = least_squares(residual, start, bounds=(lower, upper), x_scale="jac", xtol=1e-12, ftol=1e-12)
    if not solution.success:
        return None
    f_r, zeta = float(solution.x[0] * f_peak), float(solution.x[1])
    if abs(f_r - guess_hz) > SEARCH_FRACTION * guess_hz or not 0 < zeta < MAX_DAMPING_RATIO:
        return None
    return f_r, zeta


def _same_mode(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Two estimates closer than half a half-power bandwidth (zeta f) are one mode."""
    return abs(a[0] - b[0]) < max(a[1] * a[0], b[1] * b[0], 1e-9 * a[0])


def identify_modes(frf: FRF, guesses_hz: Sequence[float], band_hz: tuple[float, float] | None = None,
                   method: IdentificationMethod = "lscf", *, lscf_order: int = 30) -> tuple[ModalEstimate, ...]:
    """Natural frequency and damping of the modes nearest ``guesses_hz``.

    Parameters
    ----------
    frf : FRF
        Receptance (the LSFD form sdypy uses does not change the poles).
    guesses_hz : sequence of float
        Approximate natural frequencies [Hz], inside the analysed band; the mode
        found for a guess f_g must lie within ``SEARCH_FRACTION`` (15 %) of it.
    band_hz : (float, float), optional
        Analyse only this band [Hz] (keep it inside the excitation band).
    method : {"lscf", "sdof-fit", "peak"}
        See Notes.
    lscf_order : int
        Highest LSCF polynomial order, >= 4 (run time grows ~quadratically).

    Returns
    -------
    tuple of ModalEstimate
        One per guess, in the order of ``guesses_hz``; ``method`` says which
        estimator produced each.

    Raises
    ------
    ValueError
        Bad arguments (checked before any identification work).
    ModeIdentificationError
        No valid mode near a guess, or two guesses resolve to the same mode.

    Notes
    -----
    ``"lscf"``
        Least-squares complex frequency-domain poles (Guillaume et al., IMAC 2003,
        via sdypy-EMA 0.31.0, orders up to ``lscf_order``), the stable pole picked
        by ``select_closest_poles``, then validated: ``f > 0``, within 15 % of the
        guess, ``0 < zeta < 0.3``, not the pole of another guess.  A mode that
        fails falls back to ``"sdof-fit"`` (and says so in ``method``); so does
        every mode on a non-uniform grid.  Give a band of about +-40 % or more
        around an isolated mode (narrower bands cost LSCF accuracy: ±0.05 %
        scatter measured in narrow bands).
    ``"sdof-fit"``
        Complex least-squares fit of one mode plus a constant and a linear residual,
        ``A / (f_r^2 - f^2 + 2 i zeta f_r f) + R0 + R1 (f - f_p)``, in a window
        around the |H| peak (any grid).
    ``"peak"``
        Peak picking with the half-power bandwidth, the simple baseline:
        ``f`` = interpolated |H| peak (:func:`peak_frequency_hz`) and
        ``zeta = (f_2 - f_1) / (2 f)`` with ``|H(f_1,2)| = |H|_max / sqrt 2``
        (linear interpolation between bins).  For an isolated receptance mode it is
        biased by ``f / f_r - 1 = sqrt(1 - 2 zeta^2) - 1 ~ -zeta^2`` (the peak is
        not the natural frequency) and by ``zeta_hp / zeta - 1 = (r_2 - r_1) /
        (2 r_p zeta) - 1 ~ +2 zeta^2`` (``r_1,2^2 = 1 - 2 zeta^2 -+ 2 zeta sqrt(1 -
        zeta^2)``, ``r_p^2 = 1 - 2 zeta^2``); the half-power interpolation adds at
        most ``0.1 (df / (zeta f))^2`` (measured 0.06).  Neighbouring modes and
        noise add errors it cannot separate (1 % noise: ~0.1 % in f, ~2-3 % in
        zeta, against ~0.01 % / ~0.5 % for LSCF).
    """
    if method not in IDENTIFICATION_METHODS:
        raise ValueError(f"method = {method!r} is not allowed; allowed {IDENTIFICATION_METHODS}")
    order = check_integer("lscf_order", lscf_order, 4)
    band = _check_band(band_hz)
    data = frf if band is None else frf.band(*band)
    if data.frequency_hz.size < 5:
        raise ValueError(f"the analysed FRF has {data.frequency_hz.size} frequencies; need >= 5")
    guesses = [float(g) for g in np.atleast_1d(np.asarray(guesses_hz, dtype=float))]
    if not guesses:
        raise ValueError("guesses_hz is empty; give one approximate natural frequency per mode")
    low, high = float(data.frequency_hz[0]), float(data.frequency_hz[-1])
    for i, guess in enumerate(guesses):
        check_number(f"guesses_hz[{i}]", guess, low, high, low_open=False, high_open=False,
                      unit="Hz (the analysed band)")

    if method == "peak":
        return tuple(_peak_pick(data, guess) for guess in guesses)

    found: list[tuple[float, float] | None]
    found = _lscf_modes(data, guesses, order) if method == "lscf" else [None] * len(guesses)
    methods = ["lscf" if m is not None else "sdof-fit" for m in found]
    # the same LSCF pole picked for two guesses: keep it for the guess nearest to it
    for i in range(len(found)):
        for j in range(i + 1, len(found)):
            a, b = found[i], found[j]
            if a is not None and b is not None and _same_mode(a, b):
                far = i if abs(a[0] - guesses[i]) > abs(b[0] - guesses[j]) else j
                found[far], methods[far] = None, "sdof-fit"
    for i, guess in enumerate(guesses):
        if found[i] is None:
            found[i] = _sdof_fit(data, guess)
            if found[i] is None:
                raise ModeIdentificationError(
                    f"no mode found near guesses_hz[{i}] = {guess:g} Hz: "
                    f"{'LSCF and ' if method == 'lscf' else ''}the single-mode fit found no resonance peak with "
                    f"0 < zeta < {MAX_DAMPING_RATIO:g} within {SEARCH_FRACTION:.0%} of it in [{low:g}, {high:g}] Hz"
                )
    modes: list[tuple[float, float]] = [m for m in found if m is not None]
    for i in range(len(modes)):
        for j in range(i + 1, len(modes)):
            if _same_mode(modes[i], modes[j]):
                raise ModeIdentificationError(
                    f"guesses_hz[{i}] = {guesses[i]:g} Hz and guesses_hz[{j}] = {guesses[j]:g} Hz resolve to the same "
                    f"mode at {modes[i][0]:.6g} Hz"
                )
    return tuple(ModalEstimate(f, zeta, _peak_near(data, f, zeta), m) for (f, zeta), m in zip(modes, methods))


def _peak_pick(frf: FRF, guess_hz: float) -> ModalEstimate:
    """Peak picking + half-power bandwidth near one guess (see :func:`identify_modes`)."""
    search = np.abs(frf.frequency_hz - guess_hz) <= SEARCH_FRACTION * guess_hz
    indices = np.nonzero(search)[0]
    if indices.size < 3:
        raise ModeIdentificationError(f"fewer than 3 frequencies within {SEARCH_FRACTION:.0%} of {guess_hz:g} Hz")
    f_peak, mag_peak, local = _parabolic_peak(frf.frequency_hz[search], frf.magnitude[search])
    if local in (0, indices.size - 1):
        raise ModeIdentificationError(f"no resonance peak within {SEARCH_FRACTION:.0%} of {guess_hz:g} Hz")
    zeta = _half_power_damping(frf, int(indices[local]), f_peak, mag_peak)
    if zeta is None:
        raise ModeIdentificationError(f"the half-power points of the peak at {f_peak:.6g} Hz lie outside the data")
    return ModalEstimate(f_peak, zeta, mag_peak, "peak")
