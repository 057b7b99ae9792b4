"""Design parameters of the planetary roller screw assembly (SI units), TOML I/O, validation.

The default :class:`PRSADesign` is the reference study's Table 1 (screw, nut, roller
geometry, contact angle, steel), completed with what the table leaves out:
separate materials for screw, roller and nut (all the table's steel, density
7850 kg/m^3), the axial preload, and the axial position of the nut on the screw.

TOML files use the field names below (SI: m, rad, Pa, kg/m^3, N).  For
convenience a length key may be given in millimetres with the suffix ``_mm``
instead of ``_m`` and an angle in degrees with ``_deg`` instead of ``_rad``
(``contact_angle_deg = 45``).  Unknown keys, wrong types and out-of-range values
raise :class:`ParameterError` naming the key and the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import warnings
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from contact_laws import (
    ContactLayout,
    Material,
    ThreadGeometry,
    ThreadMeshing,
    contact_layout,
    equivalent_modulus_pa,
    flank_length_m,
)
from contact_laws.hertz import HertzMethod
from contact_laws.load_distribution import (
    LOADINGS,
    HertzThreadLaw,
    ThreadLoadDistribution,
    thread_load_distribution,
    uniform_thread_loads,
)

#: How the axial load is shared by the engaged threads (``PRSADesign.load_share``).
LOAD_SHARES = ("uniform", "elastic")

STEEL = Material(youngs_modulus_pa=210.0e9, poisson_ratio=0.3, density_kg_per_m3=7850.0)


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
    "axial_preload_n": _Range(1e-3, 1e8, low_open=False, unit="N"),
    "nut_centre_m": _LENGTH,
    "first_roller_angle_rad": _Range(-2 * math.pi, 2 * math.pi, low_open=False, scale=_DEG, unit="deg"),
    "roller_profile_radius_m": _LENGTH,
    "flank_length_m": _LENGTH,
}

#: Allowed names of the design's text fields.
CHOICES: dict[str, tuple[str, ...]] = {"load_share": LOAD_SHARES, "loading": LOADINGS}

MATERIAL_RANGES: dict[str, _Range] = {
    # from stiff polymers (0.1 GPa) to diamond; softer bodies are no thread contacts
    "youngs_modulus_pa": _Range(1e8, 2e12, low_open=False, scale=1e-9, unit="GPa"),
    "poisson_ratio": _Range(-1.0, 0.5, high_open=True),
    "density_kg_per_m3": _Range(0.0, 1e5, unit="kg/m^3"),
}


@dataclass(frozen=True)
class PRSADesign:
    """Geometry, materials and preload of a planetary roller screw (SI units).

    Defaults: the reference study's Table 1.  Radii are pitch radii.

    Attributes
    ----------
    screw_radius_m, screw_length_m, screw_starts, screw_helix_angle_rad
        r_s = 10.5 mm, L_s = 256 mm, N_s = 5, alpha_s = 1.74 deg.
    nut_radius_m, nut_length_m, nut_starts, nut_helix_angle_rad, nut_outer_radius_m
        r_n = 17.5 mm, L_n = 65 mm, N_n = 5, alpha_n = 1.04 deg, r_n,o = 27 mm.
    roller_radius_m, roller_length_m, roller_count, threads_per_roller,
    roller_starts, roller_helix_angle_rad
        r_r = 3.5 mm, L_r = 30 mm, n = 11, m = 75, N_r = 1, alpha_r = 1.04 deg.
    contact_angle_rad : float
        beta = 45 deg, measured from the radial plane (see
        :mod:`contact_laws.geometry`).
    screw_material, roller_material, nut_material : Material
        Steel, E = 210 GPa, nu = 0.3 (Table 1); density 7850 kg/m^3 (not in the
        table; standard for steel).
    axial_preload_n : float
        Total axial preload carried by the threads, 5 kN by default (not given by
        the study; see ``docs/parameters.md`` for the justification).
    nut_centre_m : float
        Axial position of the centre of the engaged thread zone, measured from the
        screw end at z = 0; default mid-span (128 mm), where the study's mesh
        (12 coarse elements, 74 thread elements, 11 coarse elements) puts it.
    first_roller_angle_rad : float
        Azimuth of roller 0; the others follow at 2 pi / n.
    roller_profile_radius_m : float or None
        Roller flank profile radius; None = arc centred on the roller axis
        (``r_r / cos(beta)``).
    flank_length_m : float or None
        Usable flank length for the ellipse-fit check; None = sharp-V flank
        ``P / (2 cos beta)``.
    load_share : {"uniform", "elastic"}
        How the axial preload is shared by the engaged threads: ``uniform``
        (every thread ``F / (n m sin b)``, the study's assumption), or
        ``elastic``: from compatibility of the screw and the nut as axial bars
        and the nonlinear Hertz thread springs
        (:func:`contact_laws.load_distribution.thread_load_distribution`).
    loading : {"same-side", "opposite-side"}
        Where the load leaves the nut relative to where it enters the screw
        (thread 0 = the loaded end, the low-z end of the engaged zone); used by
        the elastic share.
    """

    screw_radius_m: float = 10.5e-3
    screw_length_m: float = 0.256
    screw_starts: int = 5
    screw_helix_angle_rad: float = math.radians(1.74)
    nut_radius_m: float = 17.5e-3
    nut_length_m: float = 65.0e-3
    nut_starts: int = 5
    nut_helix_angle_rad: float = math.radians(1.04)
    nut_outer_radius_m: float = 27.0e-3
    roller_radius_m: float = 3.5e-3
    roller_length_m: float = 30.0e-3
    roller_count: int = 11
    threads_per_roller: int = 75
    roller_starts: int = 1
    roller_helix_angle_rad: float = math.radians(1.04)
    contact_angle_rad: float = math.radians(45.0)
    screw_material: Material = field(default=STEEL)
    roller_material: Material = field(default=STEEL)
    nut_material: Material = field(default=STEEL)
    axial_preload_n: float = 5000.0
    nut_centre_m: float = 0.128
    first_roller_angle_rad: float = 0.0
    roller_profile_radius_m: float | None = None
    flank_length_m: float | None = None
    load_share: str = "uniform"
    loading: str = "same-side"

    def __post_init__(self) -> None:
        validate_design(self)

    # -- derived geometry -----------------------------------------------------------
    @property
    def thread_pitch_m(self) -> float:
        """Axial thread pitch ``P = L_r / m`` [m] (0.4 mm for Table 1)."""
        return self.roller_length_m / self.threads_per_roller

    @property
    def usable_flank_length_m(self) -> float:
        """Flank length for the ellipse-fit check [m]."""
        if self.flank_length_m is not None:
            return self.flank_length_m
        return flank_length_m(self.thread_pitch_m, self.contact_angle_rad)

    @property
    def thread_normal_preload_n(self) -> float:
        """Normal load per thread contact at the preload, ``F / (n m sin b)`` [N]."""
        return self.thread_normal_load_n(self.axial_preload_n)

    def thread_normal_load_n(self, axial_load_n: float) -> float:
        """Normal load per thread contact when ``axial_load_n`` is shared uniformly
        by all ``n m`` contacts: ``Q = F / (n m sin b)`` [N] (the axial component
        of a contact force is ``Q sin b``)."""
        return axial_load_n / (self.roller_count * self.threads_per_roller * math.sin(self.contact_angle_rad))

    @property
    def screw_axial_stiffness_n(self) -> float:
        """Axial rigidity of the screw, ``E pi r_s^2`` [N] (solid at the pitch radius,
        the beam section of the models)."""
        return self.screw_material.youngs_modulus_pa * math.pi * self.screw_radius_m**2

    @property
    def nut_axial_stiffness_n(self) -> float:
        """Axial rigidity of the nut, ``E pi (r_n,o^2 - r_n^2)`` [N]."""
        return self.nut_material.youngs_modulus_pa * math.pi * (self.nut_outer_radius_m**2 - self.nut_radius_m**2)

    def thread_load_distribution(
        self, axial_load_n: float | None = None, stiffness_scale: float = 1.0
    ) -> ThreadLoadDistribution:
        """Loads of the engaged thread positions under ``axial_load_n`` (default: the
        preload), shared as ``load_share`` says.

        ``elastic``: screw and nut as axial bars (:attr:`screw_axial_stiffness_n`,
        :attr:`nut_axial_stiffness_n`), the series Hertz pair of each roller thread
        (screw side + nut side) with its tangent scaled by ``stiffness_scale``
        (coefficient times ``stiffness_scale**1.5``: the thread springs of a model
        with that stiffness scale), loaded as ``loading`` says.
        """
        load = self.axial_preload_n if axial_load_n is None else float(axial_load_n)
        if self.load_share == "uniform":
            return uniform_thread_loads(load, self.threads_per_roller, self.roller_count, self.contact_angle_rad, self.loading)
        law = HertzThreadLaw(self.thread_meshing().series_coefficient_n_per_m1p5 * stiffness_scale**1.5)
        return thread_load_distribution(
            load,
            self.threads_per_roller,
            self.thread_pitch_m,
            self.screw_axial_stiffness_n,
            self.nut_axial_stiffness_n,
            law,
            self.contact_angle_rad,
            self.roller_count,
            self.loading,  # type: ignore[arg-type]
        )

    def thread_geometry(self) -> ThreadGeometry:
        """Flank geometry for :mod:`contact_laws.geometry`."""
        return ThreadGeometry(
            screw_radius_m=self.screw_radius_m,
            roller_radius_m=self.roller_radius_m,
            nut_radius_m=self.nut_radius_m,
            contact_angle_rad=self.contact_angle_rad,
            screw_helix_angle_rad=self.screw_helix_angle_rad,
            roller_helix_angle_rad=self.roller_helix_angle_rad,
            nut_helix_angle_rad=self.nut_helix_angle_rad,
            roller_profile_radius_m=self.roller_profile_radius_m,
        )

    def thread_meshing(self, method: HertzMethod = "exact") -> ThreadMeshing:
        """Screw-side and nut-side Hertz contacts of one thread."""
        return ThreadMeshing.from_geometry(
            self.thread_geometry(),
            equivalent_modulus_pa(self.screw_material, self.roller_material),
            equivalent_modulus_pa(self.roller_material, self.nut_material),
            method,
        )

    def contact_layout(self, phasing: str = "off", arrangement: str = "single-flank") -> ContactLayout:
        """Screw-side contact points and normals of all thread contacts
        (:func:`contact_laws.contact_layout`: phasing from the screw and nut starts
        and the pitch; flank arrangement)."""
        return contact_layout(
            self.roller_count,
            self.threads_per_roller,
            self.thread_pitch_m,
            self.nut_centre_m,
            self.screw_radius_m,
            self.contact_angle_rad,
            self.first_roller_angle_rad,
            phasing=phasing,  # type: ignore[arg-type]
            screw_starts=self.screw_starts,
            nut_starts=self.nut_starts,
            arrangement=arrangement,  # type: ignore[arg-type]
        )

    # -- masses (solid cylinders at the pitch radii) --------------------------------
    @property
    def screw_mass_kg(self) -> float:
        """``rho pi r_s^2 L_s`` [kg]."""
        return self.screw_material.density_kg_per_m3 * math.pi * self.screw_radius_m**2 * self.screw_length_m

    @property
    def roller_mass_kg(self) -> float:
        """Mass of one roller, ``rho pi r_r^2 L_r`` [kg]."""
        return (
            self.roller_material.density_kg_per_m3 * math.pi * self.roller_radius_m**2 * self.roller_length_m
        )

    @property
    def roller_inertia_kg_m2(self) -> tuple[float, float]:
        """(axial, transverse) moments of inertia of one roller about its centre [kg m^2]."""
        m, r, length = self.roller_mass_kg, self.roller_radius_m, self.roller_length_m
        return 0.5 * m * r**2, m * (3.0 * r**2 + length**2) / 12.0

    @property
    def nut_inertia_kg_m2(self) -> tuple[float, float]:
        """(axial, transverse) moments of inertia of the nut (thick-walled tube
        ``r_n .. r_n,o`` of length L_n) about its centre [kg m^2]:
        ``m (r_o^2 + r_i^2) / 2`` and ``m (3 (r_o^2 + r_i^2) + L^2) / 12``."""
        m, ro, ri, length = self.nut_mass_kg, self.nut_outer_radius_m, self.nut_radius_m, self.nut_length_m
        return 0.5 * m * (ro**2 + ri**2), m * (3.0 * (ro**2 + ri**2) + length**2) / 12.0

    @property
    def nut_mass_kg(self) -> float:
        """``rho pi (r_no^2 - r_n^2) L_n`` [kg]."""
        return (
            self.nut_material.density_kg_per_m3
            * math.pi
            * (self.nut_outer_radius_m**2 - self.nut_radius_m**2)
            * self.nut_length_m
        )

    # -- variants for parameter studies ---------------------------------------------
    def with_contact_angle(self, contact_angle_rad: float) -> "PRSADesign":
        """Same design with another contact angle (nothing else changes)."""
        return replace(self, contact_angle_rad=contact_angle_rad)

    def with_roller_radius(self, roller_radius_m: float) -> "PRSADesign":
        """Same design with another roller radius and what the geometry forces.

        Kept: screw radius, pitch, starts, roller count and length, nut length and
        outer radius, contact angle, materials, preload.  Changed: the nut pitch
        radius ``r_n = r_s + 2 r_r`` and the roller and nut helix angles
        ``tan(alpha) = N P / (2 pi r)`` (same pitch).  Roller mass and inertia
        follow from the radius, the nut (thinner wall) gets lighter.
        """
        from .validation import roller_radius_limit_m

        limit = roller_radius_limit_m(self, nut_follows=True)
        # the roller helix angle atan(N_r P / (2 pi r_r)) follows too and must stay within its range
        low = self.roller_starts * self.thread_pitch_m / (2.0 * math.pi * math.tan(RANGES["roller_helix_angle_rad"].high))
        if not (math.isfinite(roller_radius_m) and low <= roller_radius_m < limit):
            raise ParameterError.out_of_range(
                "roller_radius_m", f"{_fmt(roller_radius_m * 1e3)} mm", f"[{_fmt(low * 1e3)}, {_fmt(limit * 1e3)}) mm",
                f"the nut pitch radius r_s + 2 r_r follows the roller radius and must stay inside the nut's "
                f"outer radius nut_outer_radius = {_fmt(self.nut_outer_radius_m * 1e3)} mm "
                f"(screw_radius = {_fmt(self.screw_radius_m * 1e3)} mm), and the roller helix angle, which follows "
                f"from the pitch {_fmt(self.thread_pitch_m * 1e3)} mm, must stay at most 45 deg",
            )
        pitch = self.thread_pitch_m
        nut_radius = self.screw_radius_m + 2.0 * roller_radius_m
        return replace(
            self,
            roller_radius_m=roller_radius_m,
            nut_radius_m=nut_radius,
            roller_helix_angle_rad=math.atan(self.roller_starts * pitch / (2 * math.pi * roller_radius_m)),
            nut_helix_angle_rad=math.atan(self.nut_starts * pitch / (2 * math.pi * nut_radius)),
        )


def validate_design(design: PRSADesign) -> None:
    """Check types and ranges of every field, then the derived limits; raise
    :class:`ParameterError`.

    The derived limits (:func:`mbs_models.validation.validate_design_physics`)
    reject impossible combinations: a nut bore outside the nut or inside the screw,
    rollers that do not fit between screw and nut, rollers longer than the screw,
    an engaged zone off the screw, and contact geometries whose relative curvature
    is not positive definite.
    """
    from .validation import validate_design_physics

    for f in fields(design):
        value = getattr(design, f.name)
        if f.name.endswith("_material"):
            if not isinstance(value, Material):
                raise ParameterError(f.name, f"{f.name} must be a Material, got {type(value).__name__}", "Material")
            for mf in fields(Material):
                _check_value(f"{f.name}.{mf.name}", getattr(value, mf.name), float, MATERIAL_RANGES[mf.name])
            continue
        if value is None and f.name in ("roller_profile_radius_m", "flank_length_m"):
            continue
        if f.name in CHOICES:
            if value not in CHOICES[f.name]:
                allowed = ", ".join(CHOICES[f.name])
                raise ParameterError(f.name, f"{f.name} = {value!r} is unknown; allowed {allowed}", allowed)
            continue
        kind = int if f.type in ("int", int) else float
        _check_value(f.name, value, kind, RANGES[f.name])
    validate_design_physics(design)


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
        shown = f"{_fmt(float(value) * allowed.scale)}{' ' + allowed.unit if allowed.unit else ''}"
        raise ParameterError.out_of_range(key, shown, allowed.text())


def geometry_inconsistencies(design: PRSADesign, rel_tol: float = 0.01) -> list[str]:
    """Say what in the geometry does not fit together.

    Checks (relative tolerance ``rel_tol``, default 1 %, since Table 1 rounds the
    helix angles to 0.01 deg):

    * ``r_n = r_s + 2 r_r`` (rollers touch screw and nut at their pitch radii);
    * the pitch ``N 2 pi r tan(alpha) / N_starts`` of screw, roller and nut equals
      ``P = L_r / m``;
    * roller and nut helix angles equal (no axial roller migration);
    * the rollers do not overlap: ``2 (r_s + r_r) sin(pi / n) > 2 r_r``;
    * every roller can mesh with both screw and nut at one spin angle:
      ``N_n - N_s`` is a multiple of n (the screw and nut helices then have the
      same phase at every roller, up to one constant; see
      :func:`contact_laws.contact_layout`);
    * the roller fits in the nut: ``L_r <= L_n``.

    Returns
    -------
    list of str
        One message per inconsistency; empty when consistent.
    """
    out: list[str] = []
    d = design
    expected_rn = d.screw_radius_m + 2.0 * d.roller_radius_m
    if abs(d.nut_radius_m - expected_rn) > rel_tol * expected_rn:
        out.append(
            f"nut radius {d.nut_radius_m * 1e3:.4g} mm differs from r_s + 2 r_r = {expected_rn * 1e3:.4g} mm"
        )
    pitch = d.thread_pitch_m
    for name, radius, starts, helix in (
        ("screw", d.screw_radius_m, d.screw_starts, d.screw_helix_angle_rad),
        ("roller", d.roller_radius_m, d.roller_starts, d.roller_helix_angle_rad),
        ("nut", d.nut_radius_m, d.nut_starts, d.nut_helix_angle_rad),
    ):
        helix_pitch = 2.0 * math.pi * radius * math.tan(helix) / starts
        if abs(helix_pitch - pitch) > rel_tol * pitch:
            expected = math.degrees(math.atan(starts * pitch / (2.0 * math.pi * radius)))
            out.append(
                f"{name} helix angle {math.degrees(helix):.4g} deg gives a pitch of {helix_pitch * 1e3:.4g} mm, "
                f"not L_r / m = {pitch * 1e3:.4g} mm (expected {expected:.4g} deg)"
            )
    if abs(d.roller_helix_angle_rad - d.nut_helix_angle_rad) > rel_tol * d.nut_helix_angle_rad:
        out.append(
            f"roller helix angle {math.degrees(d.roller_helix_angle_rad):.4g} deg differs from the nut's "
            f"{math.degrees(d.nut_helix_angle_rad):.4g} deg: the rollers would migrate axially"
        )
    chord = 2.0 * (d.screw_radius_m + d.roller_radius_m) * math.sin(math.pi / d.roller_count)
    if d.roller_count > 1 and chord <= 2.0 * d.roller_radius_m:
        out.append(
            f"{d.roller_count} rollers of radius {d.roller_radius_m * 1e3:.4g} mm overlap: the distance between "
            f"neighbouring roller axes is {chord * 1e3:.4g} mm < 2 r_r = {2e3 * d.roller_radius_m:.4g} mm"
        )
    if (d.nut_starts - d.screw_starts) % d.roller_count != 0:
        out.append(
            f"nut starts {d.nut_starts} and screw starts {d.screw_starts} differ by a non-multiple of the "
            f"{d.roller_count} rollers: the helices' phases differ from roller to roller, so not every roller "
            "can mesh with both (the models put the nut-side contacts on the screw-side lines of action)"
        )
    if d.roller_length_m > d.nut_length_m:
        out.append(
            f"roller length {d.roller_length_m * 1e3:.4g} mm exceeds the nut length {d.nut_length_m * 1e3:.4g} mm"
        )
    return out


def warn_geometry(design: PRSADesign, rel_tol: float = 0.01) -> list[str]:
    """Issue a :class:`GeometryWarning` per inconsistency; return the messages."""
    messages = geometry_inconsistencies(design, rel_tol)
    for message in messages:
        warnings.warn(message, GeometryWarning, stacklevel=2)
    return messages


# -- TOML ------------------------------------------------------------------------------
_ALIASES = (("_deg", "_rad", math.radians), ("_mm", "_m", lambda v: v * 1e-3))


def _resolve_keys(table: dict[str, Any], known: set[str], prefix: str,
                  names: dict[str, str] | None = None) -> dict[str, Any]:
    """Field name -> SI value; ``names`` (if given) receives field -> the key as written."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        target, converted = key, value
        if key not in known:
            for suffix, si_suffix, convert in _ALIASES:
                if key.endswith(suffix) and key[: -len(suffix)] + si_suffix in known:
                    target = key[: -len(suffix)] + si_suffix
                    if isinstance(value, bool) or not isinstance(value, (int, float)):
                        raise ParameterError(prefix + key, f"{prefix + key} must be a number, got {_short(value)}", "a number")
                    converted = convert(value)
                    break
            else:
                raise ParameterError(
                    prefix + key,
                    f"unknown parameter {prefix + key!r}; known: {', '.join(sorted(known))}",
                    "a known key",
                )
        if target in out:
            first = (names or {}).get(prefix + target, prefix + target)
            raise ParameterError(prefix + key, f"{prefix + target} given twice (with two units: as {first} and as "
                                 f"{prefix + key})", "one unit")
        out[target] = converted
        if names is not None:
            names[prefix + target] = prefix + key
    return out


def _short(value: Any, limit: int = 60) -> str:
    """``repr`` of a value, cut to one short line for messages."""
    text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def design_from_dict(data: dict[str, Any], base: PRSADesign | None = None) -> PRSADesign:
    """Design from a (TOML-like) mapping; missing keys keep the ``base`` values.

    Errors name the key as written (``roller_radius_mm`` if the file used the
    alias); a derived limit that several fields take part in is stated for the
    field the mapping gave (e.g. the nut radius rather than the roller radius).
    """
    base = PRSADesign() if base is None else base
    if not isinstance(data, dict):
        raise ParameterError("params", f"a design must be a table of parameters, got {type(data).__name__}", "a table")
    names: dict[str, str] = {}
    try:
        return _design_from_dict(data, base, names)
    except ParameterError as error:
        raise _as_given(error, names) from None


def _as_given(error: ParameterError, names: dict[str, str]) -> ParameterError:
    """``error`` restated for a field the user gave, under the key as written."""
    if error.field not in names:
        for other in error.related:
            if other in names:
                restated = error.for_field(other)
                if restated is not None:
                    error = restated
                    break
    name = names.get(error.field)
    if error.value_text is None:  # type and key errors name the key as written already
        return error
    return error.named(name) if name is not None and name != error.key else error


def _design_from_dict(data: dict[str, Any], base: PRSADesign, names: dict[str, str]) -> PRSADesign:
    fields_ = {f.name for f in fields(PRSADesign)}
    resolved = _resolve_keys(data, fields_, "", names)
    changes: dict[str, Any] = {}
    for key, value in resolved.items():
        if key.endswith("_material"):
            if not isinstance(value, dict):
                raise ParameterError(key, f"{key} must be a table of material properties, got {_short(value)}", "a table")
            material_names = {f.name for f in fields(Material)}
            props = _resolve_keys(value, material_names, key + ".", names)
            for mkey, mval in props.items():
                _check_value(f"{key}.{mkey}", mval, float, MATERIAL_RANGES[mkey])
            changes[key] = replace(getattr(base, key), **props)
        else:
            changes[key] = value
    return replace(base, **changes)


def load_design(path: str | Path) -> PRSADesign:
    """Read a design from a TOML file (see the module docstring for keys and units).

    Every problem with the file (missing, a directory, unreadable, not UTF-8, not
    TOML, nested too deeply, too large) raises :class:`ParameterError` with the key
    ``params`` and a one-line message.
    """
    if str(path).strip() == "":
        raise ParameterError("params", "the parameter file name is empty", "a TOML file")
    path = Path(path)

    def fail(what: str, allowed: str = "a readable TOML file") -> ParameterError:
        return ParameterError("params", f"{path}: {what}", allowed)

    try:
        if path.is_dir():
            raise fail("is a directory, not a TOML file")
        with path.open("rb") as fh:
            raw = fh.read(MAX_DESIGN_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError("params", f"parameter file not found: {path}", "an existing TOML file") from None
    except PermissionError:
        raise fail("permission denied (cannot read it)") from None
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    if len(raw) > MAX_DESIGN_FILE_BYTES:
        raise fail(f"is larger than {MAX_DESIGN_FILE_BYTES // 1024} KiB; a design file is a short list of keys")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise fail(f"is not UTF-8 text (byte {exc.start}); is it a binary file?", "a UTF-8 TOML file") from None
    if "\x00" in text:
        raise fail("holds NUL bytes; is it a binary file?", "a UTF-8 TOML file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"is not valid TOML: {' '.join(str(exc).split())}", "valid TOML") from None
    except RecursionError:
        raise fail("is nested too deeply to be a design file", "valid TOML") from None
    return design_from_dict(data)


#: A design file is a few dozen keys; anything much larger is not one.
MAX_DESIGN_FILE_BYTES = 1 << 20


def design_to_toml(design: PRSADesign) -> str:
    """TOML text of a design (SI units, every field; ``None`` fields omitted)."""
    lines = ["# PRSA design parameters, SI units (m, rad, Pa, kg/m^3, N)"]
    tables = []
    for f in fields(design):
        value = getattr(design, f.name)
        if value is None:
            continue
        if isinstance(value, Material):
            body = [f"[{f.name}]"] + [f"{mf.name} = {_toml_value(getattr(value, mf.name))}" for mf in fields(Material)]
            tables.append("\n".join(body))
            continue
        lines.append(f"{f.name} = {_toml_value(value)}")
    return "\n".join(lines) + "\n\n" + "\n\n".join(tables) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    return repr(float(value))


def save_design(design: PRSADesign, path: str | Path) -> None:
    """Write a design as TOML."""
    Path(path).write_text(design_to_toml(design))


def design_as_dict(design: PRSADesign) -> dict[str, Any]:
    """Plain-dict view (nested dicts for materials), for JSON output."""
    return dataclasses.asdict(design)
