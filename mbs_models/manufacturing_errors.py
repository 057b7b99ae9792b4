"""Manufacturing errors of a design and the per-contact gaps they give (``PRSADesign.errors``).

The errors are deterministic deviations of the real thread flanks from the nominal ones,
in micrometres and degrees (the units of their names), as the ``[errors]`` table of a
design file gives them (:mod:`mbs_models.design_files`).  Each one becomes an initial gap
or interference of every thread contact (δ0 per contact, :func:`contact_gaps_m`), which
the three-body load distribution takes (:func:`contact_laws.three_body.three_body_load_distribution`,
:func:`mbs_models.load_share.three_body_from_design`) and through it the linear model's
contact springs.  Random errors of a tolerance class: :mod:`mbs_models.tolerance_classes`.

Sign convention
---------------
Threads ``j = 0 .. m-1`` are numbered from the loaded end (the three-body model's
numbering), rollers ``i = 0 .. n-1`` by azimuth ``theta_i = first_roller_angle + 2 pi i / n``.
Every axial deviation is the axial position of the real flank minus the nominal one,
**positive in the direction +u**, the direction in which the external load pushes the
screw relative to the nut (it closes the loaded flank).  With ``s = sin(beta)``:

* a screw flank displaced by ``a_s`` closes the screw-side loaded flank:
  gap ``g_s = -s (a_s - a_r)``;
* a roller thread displaced by ``a_r`` (both its flanks move together) opens its
  screw-side and closes its nut-side loaded flank;
* a nut flank displaced by ``a_n`` opens the nut-side loaded flank:
  gap ``g_n = -s (a_r - a_n)``;
* on the opposed flank (opposed-flank preload) the same displacement acts with the
  opposite sign (the whole ridge moves);
* a radial closure ``c`` of the screw-to-nut distance at a roller (eccentricity) closes
  both flanks of both sides by ``cos(beta) c / 2`` (the roller centred between screw and
  nut).

So **a positive screw deviation or a negative nut deviation is an interference (it loads
that contact more); a negative screw or a positive nut deviation opens it.**  A gap larger
than the approach the load gives leaves the contact open: it carries nothing (unilateral
contacts, in the three-body solve and, through their zero preload, in the linear model).

The errors
----------
``screw_lead_error_um``, ``nut_lead_error_um``
    The cumulative axial deviation of that thread's flank over the engaged length,
    linear along it and zero at the first engaged thread: ``a_j = E j / (m - 1)``.
``roller_pitch_error_um``
    The same for the roller threads: one value for every roller, or one per roller.
``roller_flank_offset_um``
    One value per roller: its thread's axial position error (a constant ``a_r``).  The
    rollers float axially (the carrier does not hold them), so this is a rigid translation
    of the roller and moves no load -- kept so that a measured offset can be entered and
    the invariance checked.
``roller_index_error_deg``
    One value per roller: its azimuth error ``dphi`` (positive where the screw helix rises
    along +u).  The screw flank seen by the roller moves by ``N_s P dphi / 2 pi``, the
    nut's by ``N_n P dphi / 2 pi``; with ``N_s = N_n`` (Table 1) that is a rigid
    translation of the roller and moves no load.
``screw_eccentricity_um``, ``nut_eccentricity_um`` (with ``..._angle_deg``)
    Offset of the screw's (nut's) thread axis from the common axis, towards the azimuth
    ``angle``: the radial closure at roller i is
    ``e_s cos(theta_i - angle_s) - e_n cos(theta_i - angle_n)``.  Read with the screw and
    nut axes held coaxial: the axial three-body model has no lateral degree of freedom,
    and a screw that floats laterally takes up a pure eccentricity (a lateral rigid
    translation) -- so this is the upper bound of its effect.
``screw_start_offsets_um``, ``nut_start_offsets_um``
    One value per thread start (``N_s``, ``N_n`` values): the axial position error of
    each start of a multi-start thread, the start-to-start part of the lead deviation
    within one revolution.  Roller i meets start ``(j - floor(N theta_i / 2 pi + 1/2)) mod N``
    at its thread j (the project's helix phase, :func:`contact_laws.assembly.thread_phase_shift_m`).
``screw_lead_deviation_um``, ``nut_lead_deviation_um``
    Optional measured tables, one value per engaged thread (m values), added to the
    linear lead error.

An empty tuple means zeros.  Every value is checked on construction
(:class:`~mbs_models.parameter_ranges.ParameterError` naming ``errors.<field>`` and its
range); the number of values against the design (n rollers, m threads, the starts) by
:meth:`ManufacturingErrors.check_fits`, which :class:`~mbs_models.parameters.PRSADesign`
calls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from contact_laws.assembly import PHASINGS, roller_angles_rad, thread_phase_shift_m

from .parameter_ranges import ParameterError, _short, value_text

__all__ = [
    "ERROR_FIELDS",
    "ManufacturingErrors",
    "axial_deviation_gaps",
    "contact_gaps_m",
    "errors_from_table",
    "lead_error_fraction",
    "start_index",
]

#: Largest axial or radial error [µm]: beyond it a flank would meet its neighbour's
#: groove at the project's pitches (0.4 mm for Table 1), no longer an error.
MAX_ERROR_UM = 200.0
#: Largest roller index error [deg].
MAX_INDEX_DEG = 10.0

_UM = 1e-6


@dataclass(frozen=True)
class _Field:
    kind: str  # "scalar", "per-roller", "scalar-or-per-roller", "per-start-screw", "per-start-nut", "per-thread"
    low: float
    high: float
    unit: str


_LENGTH = (-MAX_ERROR_UM, MAX_ERROR_UM, "µm")
_ANGLE = (-360.0, 360.0, "deg")

#: Every error field: (kind, allowed range, unit).
ERROR_FIELDS: dict[str, _Field] = {
    "screw_lead_error_um": _Field("scalar", *_LENGTH),
    "nut_lead_error_um": _Field("scalar", *_LENGTH),
    "roller_pitch_error_um": _Field("scalar-or-per-roller", *_LENGTH),
    "roller_flank_offset_um": _Field("per-roller", *_LENGTH),
    "roller_index_error_deg": _Field("per-roller", -MAX_INDEX_DEG, MAX_INDEX_DEG, "deg"),
    "screw_eccentricity_um": _Field("scalar", 0.0, MAX_ERROR_UM, "µm"),
    "screw_eccentricity_angle_deg": _Field("scalar", *_ANGLE),
    "nut_eccentricity_um": _Field("scalar", 0.0, MAX_ERROR_UM, "µm"),
    "nut_eccentricity_angle_deg": _Field("scalar", *_ANGLE),
    "screw_start_offsets_um": _Field("per-start-screw", *_LENGTH),
    "nut_start_offsets_um": _Field("per-start-nut", *_LENGTH),
    "screw_lead_deviation_um": _Field("per-thread", *_LENGTH),
    "nut_lead_deviation_um": _Field("per-thread", *_LENGTH),
}


def _number(key: str, value: Any, spec: _Field) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(key, f"{key} must be a number, got {_short(value)}", "a number")
    x = float(value)
    if not (math.isfinite(x) and spec.low <= x <= spec.high):
        allowed = f"[{spec.low:g}, {spec.high:g}] {spec.unit}"
        raise ParameterError.out_of_range(key, f"{value_text(x)} {spec.unit}", allowed)
    return x


@dataclass(frozen=True)
class ManufacturingErrors:
    """Deterministic manufacturing errors of a design (µm and deg; module docstring).

    All zero by default: the nominal design.  Lists are stored as tuples (the design stays
    hashable); ``()`` means zeros.
    """

    screw_lead_error_um: float = 0.0
    nut_lead_error_um: float = 0.0
    roller_pitch_error_um: float | tuple[float, ...] = 0.0
    roller_flank_offset_um: tuple[float, ...] = ()
    roller_index_error_deg: tuple[float, ...] = ()
    screw_eccentricity_um: float = 0.0
    screw_eccentricity_angle_deg: float = 0.0
    nut_eccentricity_um: float = 0.0
    nut_eccentricity_angle_deg: float = 0.0
    screw_start_offsets_um: tuple[float, ...] = ()
    nut_start_offsets_um: tuple[float, ...] = ()
    screw_lead_deviation_um: tuple[float, ...] = ()
    nut_lead_deviation_um: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for f in fields(self):
            spec = ERROR_FIELDS[f.name]
            value = getattr(self, f.name)
            key = f"errors.{f.name}"
            if spec.kind == "scalar" or (spec.kind == "scalar-or-per-roller" and np.ndim(value) == 0
                                         and not isinstance(value, (list, tuple))):
                normal: Any = _number(key, value, spec)
            else:
                if isinstance(value, np.ndarray):
                    value = value.tolist()
                if not isinstance(value, (list, tuple)):
                    raise ParameterError(key, f"{key} must be a list of numbers, got {_short(value)}", "a list of numbers")
                normal = tuple(_number(f"{key}[{k}]", v, spec) for k, v in enumerate(value))
            object.__setattr__(self, f.name, normal)

    # -- views ------------------------------------------------------------------------
    @property
    def is_zero(self) -> bool:
        """True when every error is zero (the nominal design)."""
        for f in fields(self):
            if f.name.endswith("_angle_deg"):
                continue  # the direction of a zero eccentricity is no error
            value = getattr(self, f.name)
            if np.any(np.asarray(value, dtype=float) != 0.0):
                return False
        return True

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists), every field."""
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in fields(self)}

    def nonzero_dict(self) -> dict[str, Any]:
        """The fields that differ from the default (for a design file's ``[errors]`` table)."""
        default = ManufacturingErrors()
        return {k: v for k, v in self.to_dict().items()
                if (list(getattr(default, k)) if isinstance(getattr(default, k), tuple) else getattr(default, k)) != v}

    def plus(self, other: ManufacturingErrors) -> ManufacturingErrors:
        """The two sets of errors superposed (each field added; ``()`` counts as zeros).

        The eccentricities add as vectors (magnitude and angle of the sum)."""
        changes: dict[str, Any] = {}
        for f in fields(self):
            if f.name.endswith("eccentricity_um") or f.name.endswith("eccentricity_angle_deg"):
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, tuple) or isinstance(b, tuple):
                aa = np.atleast_1d(np.asarray(a, dtype=float))
                bb = np.atleast_1d(np.asarray(b, dtype=float))
                if aa.size == 0:
                    total = bb
                elif bb.size == 0:
                    total = aa
                else:
                    if aa.size != bb.size and 1 not in (aa.size, bb.size):
                        raise ParameterError(f"errors.{f.name}", f"errors.{f.name}: cannot add {aa.size} values to "
                                             f"{bb.size} values", f"{aa.size} values")
                    total = aa + bb
                changes[f.name] = tuple(float(x) for x in total)
            else:
                changes[f.name] = float(a) + float(b)
        for body in ("screw", "nut"):
            e1, t1 = getattr(self, f"{body}_eccentricity_um"), math.radians(getattr(self, f"{body}_eccentricity_angle_deg"))
            e2, t2 = getattr(other, f"{body}_eccentricity_um"), math.radians(getattr(other, f"{body}_eccentricity_angle_deg"))
            x, y = e1 * math.cos(t1) + e2 * math.cos(t2), e1 * math.sin(t1) + e2 * math.sin(t2)
            if e1 == 0.0 or e2 == 0.0:
                changes[f"{body}_eccentricity_um"] = e1 + e2
                changes[f"{body}_eccentricity_angle_deg"] = math.degrees(t2 if e1 == 0.0 else t1)
            else:
                changes[f"{body}_eccentricity_um"] = math.hypot(x, y)
                changes[f"{body}_eccentricity_angle_deg"] = math.degrees(math.atan2(y, x))
        return ManufacturingErrors(**changes)

    def check_fits(self, roller_count: int, thread_count: int, screw_starts: int, nut_starts: int) -> None:
        """Raise :class:`ParameterError` when a list does not have one value per roller
        (``roller_count``), per engaged thread (``thread_count``) or per start."""
        sizes = {
            "per-roller": (roller_count, f"one per roller, roller_count = {roller_count}"),
            "scalar-or-per-roller": (roller_count, f"one number, or one per roller (roller_count = {roller_count})"),
            "per-thread": (thread_count, f"one per engaged thread, threads_per_roller = {thread_count}"),
            "per-start-screw": (screw_starts, f"one per screw start, screw_starts = {screw_starts}"),
            "per-start-nut": (nut_starts, f"one per nut start, nut_starts = {nut_starts}"),
        }
        for f in fields(self):
            spec = ERROR_FIELDS[f.name]
            value = getattr(self, f.name)
            if spec.kind == "scalar" or not isinstance(value, tuple) or len(value) == 0:
                continue
            size, why = sizes[spec.kind]
            if len(value) != size:
                raise ParameterError(f"errors.{f.name}", f"errors.{f.name} has {len(value)} values; allowed {size} "
                                     f"values ({why}) or none", f"{size} values")


def errors_from_table(table: Any, base: ManufacturingErrors | None = None, prefix: str = "errors.") -> ManufacturingErrors:
    """Errors from a design file's ``[errors]`` table; keys not given keep ``base``'s values.

    Unknown keys are refused with the known ones (:class:`ParameterError`)."""
    base = ManufacturingErrors() if base is None else base
    if not isinstance(table, Mapping):
        raise ParameterError(prefix.rstrip("."), f"{prefix.rstrip('.')} must be a table of manufacturing errors "
                             f"(µm, deg), got {_short(table)}", "a table")
    known = set(ERROR_FIELDS)
    for key in table:
        if key not in known:
            raise ParameterError(prefix + str(key), f"unknown parameter {prefix + str(key)!r}; known: "
                                 f"{', '.join(sorted(known))}", "a known key")
    values = base.to_dict()
    values.update(dict(table))
    return ManufacturingErrors(**values)


# -- errors -> gaps ----------------------------------------------------------------------
def axial_deviation_gaps(
    screw_axial_m: np.ndarray,
    roller_axial_m: np.ndarray,
    nut_axial_m: np.ndarray,
    contact_angle_rad: float,
    radial_closure_m: np.ndarray | float = 0.0,
    flanks: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Normal gaps of every contact from axial flank deviations (module docstring).

    Parameters
    ----------
    screw_axial_m, roller_axial_m, nut_axial_m : array, broadcasting to (n, m)
        Axial deviation of the screw, roller and nut flank at every contact [m], positive
        along +u (the direction in which the load pushes the screw relative to the nut).
    contact_angle_rad : float
    radial_closure_m : array, broadcasting to (n, m)
        Decrease of the screw-to-nut radial distance at every contact [m].
    flanks : {1, 2}
        1: the loaded flank; 2: loaded and opposed flank (opposed-flank preload).

    Returns
    -------
    (screw_side_gap_m, nut_side_gap_m), each of shape (flanks, n, m): > 0 clearance, < 0
    interference (:func:`contact_laws.three_body.three_body_load_distribution`).
    """
    s, c = math.sin(contact_angle_rad), math.cos(contact_angle_rad)
    a_s, a_r, a_n = (np.asarray(x, dtype=float) for x in (screw_axial_m, roller_axial_m, nut_axial_m))
    radial = np.asarray(radial_closure_m, dtype=float)
    shape = np.broadcast_shapes(a_s.shape, a_r.shape, a_n.shape, radial.shape)
    sigma = np.array([1.0, -1.0])[:flanks].reshape((flanks,) + (1,) * len(shape))
    screw = -sigma * s * (a_s - a_r) - 0.5 * c * radial
    nut = -sigma * s * (a_r - a_n) - 0.5 * c * radial
    return np.broadcast_to(screw, (flanks,) + shape).copy(), np.broadcast_to(nut, (flanks,) + shape).copy()


def _per_roller(value: float | tuple[float, ...], n: int) -> np.ndarray:
    if isinstance(value, tuple):
        return np.zeros(n) if len(value) == 0 else np.asarray(value, dtype=float)
    return np.full(n, float(value))


def _per_thread(value: tuple[float, ...], m: int) -> np.ndarray:
    return np.zeros(m) if len(value) == 0 else np.asarray(value, dtype=float)


def start_index(thread_count: int, roller_angles: np.ndarray, starts: int) -> np.ndarray:
    """The start of an ``starts``-start helix that roller i meets at its thread j, shape (n, m):
    ``(j - floor(N theta_i / 2 pi + 1/2)) mod N`` (the project's helix phase)."""
    x = starts * np.asarray(roller_angles, dtype=float) / (2.0 * math.pi)
    shift = np.floor(x + 0.5).astype(int)
    return (np.arange(thread_count)[None, :] - shift[:, None]) % starts


def _table_at(table: tuple[float, ...], fraction: np.ndarray) -> np.ndarray:
    """A measured per-thread deviation table read where each roller meets each thread,
    (n, m): linear between the threads, its end values beyond them (a shifted roller's
    first and last threads lie at most P/2 outside the table)."""
    m = fraction.shape[1]
    if len(table) == 0:
        return np.zeros_like(fraction)
    at = np.arange(m) / (m - 1) if m > 1 else np.zeros(m)
    return np.interp(fraction, at, np.asarray(table, dtype=float))


def lead_error_fraction(thread_count: int, roller_angles: np.ndarray, starts: int, pitch_m: float,
                        phasing: str = "off") -> np.ndarray:
    """Where roller i meets thread j along the engaged length, as a fraction of it, (n, m).

    ``(j P + s_i) / ((m - 1) P)``: ``s_i = 0`` with ``phasing = "off"``, the helix phase
    ``thread_phase_shift_m(theta_i, starts, P)`` with ``"helical"``; 0 for m = 1.  A linear
    lead error E reads ``E`` times this fraction (zero at the first engaged thread of an
    unshifted roller).
    """
    theta = np.asarray(roller_angles, dtype=float)
    m = int(thread_count)
    if m < 2:
        return np.zeros((theta.size, m))
    if phasing != "helical":
        return np.broadcast_to(np.arange(m) / (m - 1), (theta.size, m)).copy()
    shift = thread_phase_shift_m(theta, starts, pitch_m) / pitch_m
    return (np.arange(m)[None, :] + shift[:, None]) / (m - 1)


def contact_gaps_m(
    errors: ManufacturingErrors,
    *,
    roller_count: int,
    thread_count: int,
    pitch_m: float,
    contact_angle_rad: float,
    first_roller_angle_rad: float = 0.0,
    screw_starts: int = 1,
    nut_starts: int = 1,
    flanks: int = 1,
    phasing: str = "off",
) -> tuple[np.ndarray, np.ndarray]:
    """The per-contact gaps of ``errors`` (screw side, nut side), each (flanks, n, m) [m].

    :meth:`ManufacturingErrors.check_fits` first; then the axial deviations of every flank
    (module docstring) through :func:`axial_deviation_gaps`.

    ``phasing`` says where along the screw and nut roller i meets its thread j, as the
    contact layout does (:func:`contact_laws.contact_layout`): ``"off"`` at ``z_j`` for every
    roller; ``"helical"`` at ``z_j + s_i`` with the helix phase ``s_i`` of the screw
    (``N_s`` starts) and of the nut (``N_n``) at the roller's azimuth
    (:func:`contact_laws.assembly.thread_phase_shift_m`, within ``[-P/2, P/2)``).  A linear
    lead error ``E`` is then read at the shifted height, ``E (j P + s_i) / ((m - 1) P)``
    (:func:`lead_error_fraction`): a per-roller offset of up to ``E / (2 (m - 1))``.  Where
    the screw's and the nut's offsets differ (``E_s != E_n``, or different starts) they do
    not cancel through the roller's axial float, so a lead error moves load between the
    rollers -- which with ``"off"`` it cannot (``docs/tolerance.md``).
    """
    if phasing not in PHASINGS:
        raise ValueError(f"phasing = {phasing!r} is unknown; allowed {', '.join(PHASINGS)}")
    n, m = int(roller_count), int(thread_count)
    errors.check_fits(n, m, screw_starts, nut_starts)
    frac = np.arange(m) / (m - 1) if m > 1 else np.zeros(m)
    theta = roller_angles_rad(n, first_roller_angle_rad)
    frac_s = lead_error_fraction(m, theta, screw_starts, pitch_m, phasing)
    frac_n = lead_error_fraction(m, theta, nut_starts, pitch_m, phasing)
    # screw and nut flanks: lead (linear), measured table, starts, and the roller's index error
    index = np.radians(_per_roller(errors.roller_index_error_deg, n))
    screw = (errors.screw_lead_error_um * frac_s + _table_at(errors.screw_lead_deviation_um, frac_s)) * _UM
    nut = (errors.nut_lead_error_um * frac_n + _table_at(errors.nut_lead_deviation_um, frac_n)) * _UM
    screw = screw + (screw_starts * pitch_m * index / (2.0 * math.pi))[:, None]
    nut = nut + (nut_starts * pitch_m * index / (2.0 * math.pi))[:, None]
    if errors.screw_start_offsets_um:
        screw = screw + np.asarray(errors.screw_start_offsets_um)[start_index(m, theta, screw_starts)] * _UM
    if errors.nut_start_offsets_um:
        nut = nut + np.asarray(errors.nut_start_offsets_um)[start_index(m, theta, nut_starts)] * _UM
    # roller threads: pitch error (linear along the roller) and the offset of the whole thread
    roller = (_per_roller(errors.roller_pitch_error_um, n)[:, None] * frac[None, :]
              + _per_roller(errors.roller_flank_offset_um, n)[:, None]) * _UM
    # radial closure of the screw-to-nut distance at each roller (eccentricities)
    radial = (errors.screw_eccentricity_um * np.cos(theta - math.radians(errors.screw_eccentricity_angle_deg))
              - errors.nut_eccentricity_um * np.cos(theta - math.radians(errors.nut_eccentricity_angle_deg))) * _UM
    return axial_deviation_gaps(np.broadcast_to(screw, (n, m)), roller, np.broadcast_to(nut, (n, m)),
                                contact_angle_rad, radial[:, None], flanks)
