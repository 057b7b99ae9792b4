"""Argument checks shared by every layer (ValueError naming the argument and its allowed range)."""

from __future__ import annotations

import math

import numpy as np


def check_number(name: str, value: float, low: float, high: float, *, low_open: bool = True,
                  high_open: bool = True, unit: str = "") -> float:
    """Return ``float(value)`` or raise ValueError naming ``name`` and the allowed interval."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    above = number > low if low_open else number >= low
    below = number < high if high_open else number <= high
    if not (math.isfinite(number) and above and below):
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise ValueError(f"{name} = {value!r} is out of range; allowed {interval}{' ' + unit if unit else ''}")
    return number


def check_integer(name: str, value: int, low: int, high: float = math.inf) -> int:
    """Return ``value`` as int or raise ValueError naming ``name`` and the allowed interval."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is out of range; allowed integers [{low}, {high:g}]")
    return int(value)
