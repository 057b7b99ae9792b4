"""Modal identification from an FRF: natural frequency and damping of each mode.

:func:`identify_modes`: sdypy-EMA's LSCF poles (imported lazily: ~0.7 s), validated, with a
single-mode least-squares fit as fallback, or peak picking with half-power bandwidth as the
simple baseline (measurements in docs/frf.md).  The FRFs come from
:mod:`comparisons.frf.processing`.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from comparisons.frf.processing import FRF, _check_band, _is_uniform
from mbs_models.checks import check_integer, check_number

IdentificationMethod = Literal["lscf", "sdof-fit", "peak"]


IDENTIFICATION_METHODS: tuple[str, ...] = ("lscf", "sdof-fit", "peak")


#: A mode identified near a guess f_g must lie within ``SEARCH_FRACTION * f_g`` of it.
SEARCH_FRACTION = 0.15


#: Identified damping ratios must lie in (0, MAX_DAMPING_RATIO).
MAX_DAMPING_RATIO = 0.3


class ModeIdentificationError(ValueError):
    """No valid mode was found near a frequency guess."""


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
