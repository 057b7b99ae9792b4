"""Argument checks of the steady-state package.

Every check raises ``ValueError`` naming the argument and its allowed range, in the
project's wording (``"name = value is out of range; allowed [low, high]"``), from
the shared :mod:`mbs_models.checks`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import check_integer, check_number

__all__ = ["check_integer", "check_number", "check_harmonics", "MAX_HARMONICS", "MAX_TIME_SAMPLES"]

MAX_HARMONICS = 64
MAX_TIME_SAMPLES = 2**14


def check_harmonics(harmonics: int) -> int:
    """Number of harmonics H in [1, 64]."""
    return check_integer("harmonics", harmonics, 1, MAX_HARMONICS)


def check_time_samples(time_samples: int, harmonics: int) -> int:
    """Time samples per period N_t in [2H + 1, 2^14]."""
    return check_integer("time_samples", time_samples, 2 * harmonics + 1, MAX_TIME_SAMPLES)


def check_band(name: str, band: tuple[float, float]) -> tuple[float, float]:
    """Frequency band ``(low, high)`` with ``0 < low < high < inf``."""
    try:
        low, high = (float(x) for x in band)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high) of numbers, got {band!r}") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
        raise ValueError(f"{name} = {band!r} is out of range; allowed 0 < low < high < inf rad/s")
    return low, high


def as_matrix(name: str, value: ArrayLike, rows: int, cols: int) -> NDArray[np.float64]:
    """Finite float array of shape (rows, cols)."""
    array = np.array(value, dtype=float)
    if array.shape != (rows, cols):
        raise ValueError(f"{name} has shape {array.shape}; allowed shape ({rows}, {cols})")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} has non-finite entries; allowed finite values")
    return array


def as_vector(name: str, value: ArrayLike, size: int) -> NDArray[np.float64]:
    """Finite float array of shape (size,)."""
    array = np.array(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} has shape {array.shape}; allowed shape ({size},)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} has non-finite entries; allowed finite values")
    return array


def as_per_contact(name: str, value: ArrayLike, *, minimum: float = 0.0, strict: bool = False) -> NDArray[np.float64]:
    """1-D float array of per-contact coefficients, all finite and >= (or >) ``minimum``."""
    array = np.atleast_1d(np.array(value, dtype=float))
    if array.ndim != 1:
        raise ValueError(f"{name} has shape {array.shape}; allowed a 1-D array (one value per contact)")
    bad = ~np.isfinite(array) | ((array <= minimum) if strict else (array < minimum))
    if np.any(bad):
        interval = f"({minimum:g}, inf)" if strict else f"[{minimum:g}, inf)"
        raise ValueError(f"{name} = {array[bad][0]!r} (entry {int(np.flatnonzero(bad)[0])}) is out of range; allowed {interval}")
    return array
