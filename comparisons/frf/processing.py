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

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mbs_models.checks import check_integer, check_number

Estimator = Literal["ratio", "h1", "h2"]


ESTIMATORS: tuple[str, ...] = ("ratio", "h1", "h2")


#: Relative spread of the time steps accepted as uniform sampling.
UNIFORM_STEP_RTOL = 1e-6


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


def frf_from_records(time_s: ArrayLike, force_n: ArrayLike, response_m: ArrayLike,
                     band_hz: tuple[float, float] | None = None, estimator: Estimator = "ratio") -> FRF:
    """FRF from transient records (sweeps with free-decay tails) by whole-record FFT.

    With ``X_k, F_k`` the rectangular-window DFTs of record k (``numpy.fft.rfft``,
    bins ``j / T_record``):

    * ``"ratio"`` (one record): ``H = X / F``.  Valid without a window because the
      record holds the whole transient (zero force and a decayed response at both
      ends); see the module docstring.  Give ``lead_in_s``/``tail_s`` accordingly
      (:func:`comparisons.frf.excitation.recommended_tail_s`).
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
