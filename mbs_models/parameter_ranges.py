"""The allowed range of every design field, and the error that names a field, its value and
its range (:class:`ParameterError`).  Checked by :func:`mbs_models.parameters.validate_design`;
the limits that follow from several fields together are the rules in
:mod:`mbs_models.parameters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from contact_laws.load_distribution import (
    LOADINGS,
)

#: How the axial load is shared by the engaged threads (``PRSADesign.load_share``).
LOAD_SHARES = ("uniform", "elastic", "three-body")
#: Linear compliance of the thread teeth and rings in series with the Hertz contacts
#: (``PRSADesign.tooth_compliance``).
TOOTH_COMPLIANCES = ("off", "closed-form")

def _short(value: Any, limit: int = 60) -> str:
    """``repr`` of a value, cut to one short line for messages."""
    text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."



class ParameterError(ValueError):
    """A design parameter is unknown, of the wrong type or out of range.

    Attributes
    ----------
    key : str
        The offending key as the user gave it (``screw_material.poisson_ratio`` for
        nested keys; the alias ``roller_radius_mm`` when the file used it).
    allowed : str
        Human-readable allowed range or type (the derived range where the limit
        follows from other parameters, e.g. the roller radius that fits between
        screw and nut).
    field : str
        The design field the key sets (``roller_radius_m``); equals ``key`` unless
        the error was renamed (:meth:`named`).
    value_text : str or None
        The offending value as shown in the message (range errors only).
    reason : str
        Why the range is what it is (derived ranges), appended to the message.
    """

    def __init__(
        self,
        key: str,
        message: str,
        allowed: str = "",
        *,
        value_text: str | None = None,
        reason: str = "",
        related: tuple[str, ...] = (),
        alternative: Any = None,
    ) -> None:
        super().__init__(message)
        self.key = key
        self.allowed = allowed
        self.field = key
        self.value_text = value_text
        self.reason = reason
        #: other fields that take part in a derived limit (the user may have given one of them)
        self.related = related
        self._alternative = alternative

    @classmethod
    def out_of_range(
        cls, key: str, value_text: str, allowed: str, reason: str = "", *, related: tuple[str, ...] = (),
        alternative: Any = None,
    ) -> "ParameterError":
        """``key = value is out of range; allowed RANGE[: reason]``."""
        return cls(key, range_message(key, value_text, allowed, reason), allowed, value_text=value_text,
                   reason=reason, related=related, alternative=alternative)

    def named(self, name: str, separator: str = " = ", value_text: str | None = None) -> "ParameterError":
        """The same error under the name the user gave (a TOML alias key, a CLI option),
        optionally with the value as the user wrote it."""
        if self.value_text is not None:
            message = range_message(name, value_text or self.value_text, self.allowed, self.reason, separator)
        else:
            message = str(self).replace(self.key, name, 1)
        error = ParameterError(name, message, self.allowed, value_text=self.value_text, reason=self.reason,
                               related=self.related, alternative=self._alternative)
        error.field = self.field
        return error

    def for_field(self, field_name: str) -> "ParameterError | None":
        """The error of a derived limit stated for another field that takes part in it
        (``related``), e.g. the nut radius instead of the roller radius when the user
        gave the nut radius; ``None`` if there is no such statement."""
        if field_name == self.field:
            return self
        if self._alternative is None or field_name not in self.related:
            return None
        return self._alternative(field_name)


def range_message(name: str, value_text: str, allowed: str, reason: str = "", separator: str = " = ") -> str:
    """The one wording of a range error (parameters, CLI options)."""
    return f"{name}{separator}{value_text} is out of range; allowed {allowed}" + (f": {reason}" if reason else "")


def value_text(value: float) -> str:
    """A value for a range error, as the user gave it: the fewest digits (at least 6)
    that read back as the value to 12 digits, so ``89.99999`` deg stays ``89.99999``
    (``%g`` would print the ``90`` that the range excludes) while a unit conversion's
    round-off (``89.99999000000001``) is not shown; non-finite values as ``inf``/``nan``."""
    x = float(value)
    if not math.isfinite(x) or x == 0.0:
        return f"{x:g}"
    for digits in range(6, 18):
        text = f"{x:.{digits}g}"
        if abs(float(text) - x) <= 1e-12 * abs(x):
            return text
    return repr(x)


# -- floors of loads and stiffnesses: below them the solvers cannot resolve the contacts ----
#: Smallest total axial load [N] (the design's ``axial_preload_n``, ``--preload``,
#: ``--axial-load`` of every command, the Python functions that take an axial load).
#: Below 1 mN the thread contacts (stiffness ~ F^(1/3)) no longer hold the rollers:
#: Table 1 at 1 mN has 1.7 µN per thread, just above :data:`MIN_THREAD_LOAD_N`.
MIN_AXIAL_LOAD_N = 1e-3
#: Smallest normal load on one thread contact [N] (``--thread-load``,
#: :func:`comparisons.studies.stiffness.stiffness_summary`).  The Hertz approach of a
#: thread's two contacts in series is F / k_secant: on Table 1 (k_secant = 0.0243 N/µm
#: at 1 µN, from ``prsa stiffness --thread-load 1e-6``) 1 µN gives 41 pm, 1.9e4 times
#: the double-precision resolution of a position 10 m from the origin (2.2e-16 x 10 m
#: = 2.2e-15 m, the longest screw allowed), so the approach and the stiffness taken
#: from the model's positions keep 4 significant digits (the stiffest material allowed,
#: E = 2 TPa, makes the approach 4.5x smaller: 3 digits); at 1e-12 N the approach (4 fm) is the
#: resolution itself and the contact is numerical noise.
MIN_THREAD_LOAD_N = 1e-6
#: Smallest series tangent stiffness of a thread given as such [N/m]
#: (``prsa modes --thread-stiffness`` and the design files; the Python API's
#: ``ModelOptions.thread_stiffness_n_per_m`` takes any positive value, for limit studies).  The
#: contact modes go as sqrt(k): on Table 1 the swing mode is at 268 Hz x sqrt(k [N/µm])
#: (``prsa modes --thread-stiffness``: 8.5 Hz at 1e-3 N/µm, 0.27 Hz at 1e-6 N/µm).  At
#: 1e-3 N/µm = 1e3 N/m its eigenvalue (2 pi f)^2 is 1000x that of 0.27 Hz, where the
#: eigenvalues of Table 1's 490-coordinate model are round-off of its rigid-body modes
#: (its ``rigid_body_limit_hz`` of 0.266 Hz); at 1e-6 N/µm the swing mode sits on that
#: limit and at 1e-9 N/µm below it (``prsa modes`` reported f2 = null and a 949 Hz mode
#: as f1, unflagged).
#: It is also 36x below Hertz's tangent stiffness at :data:`MIN_THREAD_LOAD_N` on
#: Table 1 (0.0365 N/µm), so the two floors do not contradict each other.
MIN_THREAD_STIFFNESS_N_PER_M = 1e3


def below_floor(name: str, value: float, floor: float, unit: str, scale: float = 1.0, why: str = "",
                high: float = math.inf) -> "ParameterError | None":
    """The range error of a load or stiffness below its floor (or not finite and
    positive, or above ``high``), in the unit shown (``scale`` from SI); None if it is in range."""
    x = float(value)
    if math.isfinite(x) and floor <= x <= high:
        return None
    top = f"{_fmt(high * scale)}]" if math.isfinite(high) else "inf)"
    return ParameterError.out_of_range(name, f"{value_text(x * scale)}{' ' + unit if unit else ''}",
                                       f"[{_fmt(floor * scale)}, {top}{' ' + unit if unit else ''}", why)


#: Why the floors are there (appended to their range errors).
LOAD_FLOOR_REASON = ("below it the contacts' Hertz approach is lost in the double-precision resolution of the "
                     "positions (docs/parameters.md)")
AXIAL_LOAD_FLOOR_REASON = ("below it the thread contacts (stiffness ~ F^(1/3)) no longer hold the rollers "
                           "(docs/parameters.md)")
STIFFNESS_FLOOR_REASON = ("below it the contact modes cannot be told from the rigid-body modes "
                          "(docs/parameters.md)")


class GeometryWarning(UserWarning):
    """The design's geometry is not self-consistent (see :func:`geometry_inconsistencies`)."""


@dataclass(frozen=True)
class _Range:
    low: float
    high: float
    low_open: bool = True
    high_open: bool = False
    scale: float = 1.0  # display factor (SI -> shown unit)
    unit: str = ""

    def contains(self, value: float) -> bool:
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below and math.isfinite(value)

    def text(self) -> str:
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        return f"{lo}{_fmt(self.low * self.scale)}, {_fmt(self.high * self.scale)}{hi}" + (
            f" {self.unit}" if self.unit else ""
        )


def _fmt(value: float) -> str:
    return f"{value:.6g}"


_DEG = 180.0 / math.pi


_LENGTH = _Range(0.0, 10.0, scale=1e3, unit="mm")


_HELIX = _Range(0.0, math.radians(45.0), scale=_DEG, unit="deg")


_COUNT = _Range(1, 1000, low_open=False)
#: A support stiffness: positive and finite, from a soft rubber mount (1e3 N/m) to a
#: rigid one (1e13 N/m, far stiffer than any thread path).
_SUPPORT = _Range(1e3, 1e13, low_open=False, scale=1e-6, unit="N/µm")
_TILT = _Range(1.0, 1e11, low_open=False, scale=1e-3, unit="N m/mrad")


#: Allowed ranges of the design fields (SI values; shown in the unit given).
RANGES: dict[str, _Range] = {
    "screw_radius_m": _LENGTH,
    "screw_length_m": _LENGTH,
    "screw_starts": _COUNT,
    "screw_helix_angle_rad": _HELIX,
    "nut_radius_m": _LENGTH,
    "nut_length_m": _LENGTH,
    "nut_starts": _COUNT,
    "nut_helix_angle_rad": _HELIX,
    "nut_outer_radius_m": _LENGTH,
    "roller_radius_m": _LENGTH,
    "roller_length_m": _LENGTH,
    "roller_count": _COUNT,
    "threads_per_roller": _Range(1, 100000, low_open=False),
    "roller_starts": _COUNT,
    "roller_helix_angle_rad": _HELIX,
    "contact_angle_rad": _Range(0.0, math.pi / 2, high_open=True, scale=_DEG, unit="deg"),
    # below 1 mN the thread contacts (stiffness ~ F^(1/3)) no longer hold the rollers
    "axial_preload_n": _Range(MIN_AXIAL_LOAD_N, 1e8, low_open=False, unit="N"),
    "nut_centre_m": _LENGTH,
    "first_roller_angle_rad": _Range(-2 * math.pi, 2 * math.pi, low_open=False, scale=_DEG, unit="deg"),
    "roller_profile_radius_m": _LENGTH,
    "flank_length_m": _LENGTH,
    # supports: linear springs of the screw's end bearings and of the nut's housing
    "screw_bearing_axial_stiffness_n_per_m": _SUPPORT,
    "screw_bearing_radial_stiffness_n_per_m": _SUPPORT,
    "screw_bearing_tilt_stiffness_n_m_per_rad": _TILT,
    "nut_housing_axial_stiffness_n_per_m": _SUPPORT,
    "nut_housing_radial_stiffness_n_per_m": _SUPPORT,
    "nut_housing_tilt_stiffness_n_m_per_rad": _TILT,
    "nut_housing_spin_stiffness_n_m_per_rad": _TILT,
}


#: Allowed names of the design's text fields.
CHOICES: dict[str, tuple[str, ...]] = {
    "load_share": LOAD_SHARES,
    "loading": LOADINGS,
    "tooth_compliance": TOOTH_COMPLIANCES,
}


MATERIAL_RANGES: dict[str, _Range] = {
    # from stiff polymers (0.1 GPa) to diamond; softer bodies are no thread contacts
    "youngs_modulus_pa": _Range(1e8, 2e12, low_open=False, scale=1e-9, unit="GPa"),
    "poisson_ratio": _Range(-1.0, 0.5, high_open=True),
    "density_kg_per_m3": _Range(0.0, 1e5, unit="kg/m^3"),
}


def _check_value(key: str, value: Any, kind: type, allowed: _Range) -> None:
    if kind is int:
        ok_type = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
        type_name = "an integer"
    else:
        ok_type = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        type_name = "a number"
    if not ok_type:
        raise ParameterError(key, f"{key} must be {type_name}, got {_short(value)}", type_name)
    if not allowed.contains(float(value)):
        shown = f"{value_text(float(value) * allowed.scale)}{' ' + allowed.unit if allowed.unit else ''}"
        raise ParameterError.out_of_range(key, shown, allowed.text())
