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

Why this module is long: the design, its derived quantities and the rules that follow
from several of its fields together stay in one module, so that no design exists
unchecked (``__post_init__`` runs the rules); the field ranges and the design files have
modules of their own (:mod:`mbs_models.parameter_ranges`, :mod:`mbs_models.design_files`).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable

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
    HertzThreadLaw,
    ThreadLoadDistribution,
    thread_load_distribution,
    uniform_thread_loads,
)
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameter_ranges import (
    _DEG,
    CHOICES,
    MATERIAL_RANGES,
    RANGES,
    GeometryWarning,
    ParameterError,
    _check_value,
    _fmt,
    value_text,
)

STEEL = Material(youngs_modulus_pa=210.0e9, poisson_ratio=0.3, density_kg_per_m3=7850.0)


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
    load_share : {"uniform", "elastic", "three-body"}
        How the axial preload is shared by the engaged threads: ``uniform``
        (every thread ``F / (n m sin b)``, the study's assumption),
        ``elastic``: from compatibility of the screw and the nut as axial bars
        and the nonlinear Hertz thread springs, each roller thread a massless link
        (:func:`contact_laws.load_distribution.thread_load_distribution`, the
        two-bar model), or ``three-body``: screw, rollers and nut as axial bars
        with separate screw-side and nut-side contacts
        (:mod:`contact_laws.three_body`, :func:`mbs_models.load_share.thread_load_share`).
    loading : {"same-side", "opposite-side"}
        Where the load leaves the nut relative to where it enters the screw
        (thread 0 = the loaded end, the low-z end of the engaged zone); used by
        the elastic and three-body shares.
    tooth_compliance : {"off", "closed-form"}
        ``closed-form``: the bending, shear and root compliance of the screw,
        roller and nut teeth and the radial compliance of screw and nut rings
        (:mod:`contact_laws.teeth`) as linear springs in series with every Hertz
        contact; ``off``: rigid teeth (the study's model).
    screw_bearing_axial_stiffness_n_per_m, screw_bearing_radial_stiffness_n_per_m,
    screw_bearing_tilt_stiffness_n_m_per_rad : float
        The screw's end bearing (its thrust bearing pair at the fixed end): axial
        7.5e8 N/m (750 N/µm), radial 2.5e8 N/m, tilt 1e5 N m/rad by default --
        typical of a preloaded pair of 60-degree angular-contact thrust ball
        bearings for a 20 mm screw journal (docs/stiffness_chain.md: the catalogue
        range and why these are the least known links).
    nut_housing_axial_stiffness_n_per_m, nut_housing_radial_stiffness_n_per_m,
    nut_housing_tilt_stiffness_n_m_per_rad, nut_housing_spin_stiffness_n_m_per_rad : float
        The nut's mounting (flange, bolts, carriage): 1e9 N/m axially and radially,
        1e6 N m/rad in tilt and about the screw axis (its anti-rotation) by default.  The supports enter the stiffness chain and
        the ``physical`` presets; the study's presets keep their own supports.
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
    tooth_compliance: str = "off"
    screw_bearing_axial_stiffness_n_per_m: float = 7.5e8
    screw_bearing_radial_stiffness_n_per_m: float = 2.5e8
    screw_bearing_tilt_stiffness_n_m_per_rad: float = 1.0e5
    nut_housing_axial_stiffness_n_per_m: float = 1.0e9
    nut_housing_radial_stiffness_n_per_m: float = 1.0e9
    nut_housing_tilt_stiffness_n_m_per_rad: float = 1.0e6
    nut_housing_spin_stiffness_n_m_per_rad: float = 1.0e6
    #: manufacturing errors (µm, deg; the design file's [errors] table): mbs_models/manufacturing_errors.py
    errors: ManufacturingErrors = field(default_factory=ManufacturingErrors)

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

    The derived limits (:func:`mbs_models.parameters.validate_design_physics`)
    reject impossible combinations: a nut bore outside the nut or inside the screw,
    rollers that do not fit between screw and nut, rollers longer than the screw,
    an engaged zone off the screw, and contact geometries whose relative curvature
    is not positive definite.
    """
    for f in fields(design):
        value = getattr(design, f.name)
        if f.name.endswith("_material"):
            if not isinstance(value, Material):
                raise ParameterError(f.name, f"{f.name} must be a Material, got {type(value).__name__}", "Material")
            for mf in fields(Material):
                _check_value(f"{f.name}.{mf.name}", getattr(value, mf.name), float, MATERIAL_RANGES[mf.name])
            continue
        if f.name == "errors":  # its own ranges on construction; the list lengths against this design
            if not isinstance(value, ManufacturingErrors):
                raise ParameterError("errors", f"errors must be ManufacturingErrors, got {type(value).__name__}", "ManufacturingErrors")
            value.check_fits(design.roller_count, design.threads_per_roller, design.screw_starts, design.nut_starts)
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


# -- the limits that follow from several fields together ---------------------------------
#: Relative tolerance of the radial roller fit (``2 r_r`` against ``r_n - r_s``):
#: the rounding of the table's radii; beyond it the rollers cannot be assembled.
FIT_TOLERANCE = 0.01


def _mm(x: float) -> str:
    return f"{x * 1e3:.6g}"


def _mm_value(x: float) -> str:
    """An offending length in mm, as given (:func:`~mbs_models.parameter_ranges.value_text`)."""
    return value_text(x * 1e3)


def _error(field: str, value_text: str, allowed: str, reason: str, related: tuple[str, ...] = (),
           alternative: Callable[[str], Any] | None = None) -> Exception:
    from .parameter_ranges import ParameterError

    return ParameterError.out_of_range(field, value_text, allowed, reason, related=related, alternative=alternative)


# -- the rules -------------------------------------------------------------------------------
def _check_nut(d: "PRSADesign") -> None:
    if d.nut_outer_radius_m <= d.nut_radius_m:
        def statement(field: str) -> Exception:
            if field == "nut_radius_m":
                return _error("nut_radius_m", f"{_mm_value(d.nut_radius_m)} mm",
                              f"({_mm(d.screw_radius_m)}, {_mm(d.nut_outer_radius_m)}) mm",
                              f"the nut's pitch radius must lie inside its outer radius "
                              f"nut_outer_radius = {_mm(d.nut_outer_radius_m)} mm", related, statement)
            return _error("nut_outer_radius_m", f"{_mm_value(d.nut_outer_radius_m)} mm", f"({_mm(d.nut_radius_m)}, 10000] mm",
                          f"the nut's outer radius must exceed its pitch radius nut_radius = {_mm(d.nut_radius_m)} mm",
                          related, statement)

        related = ("nut_outer_radius_m", "nut_radius_m")
        raise statement("nut_outer_radius_m")
    if d.nut_radius_m <= d.screw_radius_m:
        def statement2(field: str) -> Exception:
            if field == "screw_radius_m":
                return _error("screw_radius_m", f"{_mm_value(d.screw_radius_m)} mm", f"(0, {_mm(d.nut_radius_m)}) mm",
                              f"the screw must lie inside the nut (nut_radius = {_mm(d.nut_radius_m)} mm)",
                              related2, statement2)
            return _error("nut_radius_m", f"{_mm_value(d.nut_radius_m)} mm",
                          f"({_mm(d.screw_radius_m)}, {_mm(d.nut_outer_radius_m)}) mm",
                          f"the nut must enclose the screw (screw_radius = {_mm(d.screw_radius_m)} mm)",
                          related2, statement2)

        related2 = ("nut_radius_m", "screw_radius_m")
        raise statement2("nut_radius_m")


def roller_radius_limit_m(design: "PRSADesign", nut_follows: bool = False) -> float:
    """Largest roller pitch radius of the design [m].

    With the nut fixed, the rollers must fit between the screw and nut pitch
    circles: ``r_r <= (1 + FIT_TOLERANCE) (r_n - r_s) / 2``.  With the nut
    following (:meth:`PRSADesign.with_roller_radius`, ``r_n = r_s + 2 r_r``) the nut
    pitch radius must stay inside the nut's outer radius: ``r_r < (r_no - r_s) / 2``.
    """
    if nut_follows:
        return 0.5 * (design.nut_outer_radius_m - design.screw_radius_m)
    return 0.5 * (1.0 + FIT_TOLERANCE) * (design.nut_radius_m - design.screw_radius_m)


def _check_roller_fit(d: "PRSADesign") -> None:
    gap = d.nut_radius_m - d.screw_radius_m
    if 2.0 * d.roller_radius_m <= (1.0 + FIT_TOLERANCE) * gap:
        return
    related = ("roller_radius_m", "nut_radius_m", "screw_radius_m")
    fits = f"the rollers (diameter 2 r_r) must fit between the screw and nut pitch circles, 2 r_r <= r_n - r_s (+{FIT_TOLERANCE:.0%})"

    def statement(field: str) -> Exception:
        if field == "nut_radius_m":
            low = d.screw_radius_m + 2.0 * d.roller_radius_m / (1.0 + FIT_TOLERANCE)
            return _error(field, f"{_mm_value(d.nut_radius_m)} mm", f"[{_mm(low)}, {_mm(d.nut_outer_radius_m)}) mm",
                          f"{fits}, with roller_radius = {_mm(d.roller_radius_m)} mm and screw_radius = "
                          f"{_mm(d.screw_radius_m)} mm", related, statement)
        if field == "screw_radius_m":
            high = d.nut_radius_m - 2.0 * d.roller_radius_m / (1.0 + FIT_TOLERANCE)
            allowed = f"(0, {_mm(high)}] mm" if high > 0 else "none for this roller and nut radius"
            return _error(field, f"{_mm_value(d.screw_radius_m)} mm", allowed,
                          f"{fits}, with roller_radius = {_mm(d.roller_radius_m)} mm and nut_radius = "
                          f"{_mm(d.nut_radius_m)} mm", related, statement)
        return _error("roller_radius_m", f"{_mm_value(d.roller_radius_m)} mm", f"(0, {_mm(roller_radius_limit_m(d))}] mm",
                      f"{fits}: r_s = {_mm(d.screw_radius_m)} mm, r_n = {_mm(d.nut_radius_m)} mm", related, statement)

    raise statement("roller_radius_m")


def _check_lengths(d: "PRSADesign") -> None:
    if d.roller_length_m > d.screw_length_m:
        related = ("screw_length_m", "roller_length_m")

        def statement(field: str) -> Exception:
            if field == "roller_length_m":
                return _error(field, f"{_mm_value(d.roller_length_m)} mm", f"(0, {_mm(d.screw_length_m)}] mm",
                              f"the rollers must lie on the screw (screw_length = {_mm(d.screw_length_m)} mm)",
                              related, statement)
            return _error("screw_length_m", f"{_mm_value(d.screw_length_m)} mm", f"[{_mm(d.roller_length_m)}, 10000] mm",
                          f"the screw must be at least as long as the rollers (roller_length = {_mm(d.roller_length_m)} mm)",
                          related, statement)

        raise statement("screw_length_m")
    half = 0.5 * d.roller_length_m
    low, high = half, d.screw_length_m - half
    if not (low <= d.nut_centre_m <= high):
        raise _error("nut_centre_m", f"{_mm_value(d.nut_centre_m)} mm", f"[{_mm(low)}, {_mm(high)}] mm",
                     f"the engaged zone (roller_length = {_mm(d.roller_length_m)} mm) must lie on the screw; "
                     f"outside it puts the engaged zone off the screw")


def curvature_is_positive_definite(design: "PRSADesign", **changes: float | None) -> bool:
    """Whether both thread contacts (screw side, nut side) have a positive-definite
    relative curvature (Hertz theory applies), for the design with ``changes`` to
    its :class:`~contact_laws.ThreadGeometry`."""
    from contact_laws.geometry import roller_nut_contact, screw_roller_contact

    geometry = dataclasses.replace(design.thread_geometry(), **changes)
    try:
        screw_roller_contact(geometry)
        roller_nut_contact(geometry)
    except (ValueError, FloatingPointError, ZeroDivisionError):
        return False
    return True


def contact_angle_limit_rad(design: "PRSADesign") -> float | None:
    """Largest contact angle with positive-definite relative curvatures [rad], the
    rest of the design kept; ``None`` if even a small angle (0.1 deg) fails.

    The flanks' circumferential curvature ``cos(b) / r`` vanishes as ``b -> 90 deg``
    while the helix terms do not, so above this angle a contact stops being
    elliptical (89.0 deg for Table 1).  Bisection to 1e-4 deg.
    """
    low = math.radians(0.1)
    if not curvature_is_positive_definite(design, contact_angle_rad=low):
        return None
    high = 0.5 * math.pi
    while high - low > math.radians(1e-4):
        mid = 0.5 * (low + high)
        if curvature_is_positive_definite(design, contact_angle_rad=mid):
            low = mid
        else:
            high = mid
    return low


def _check_curvature(d: "PRSADesign") -> None:
    if curvature_is_positive_definite(d):
        return
    related = ("contact_angle_rad", "roller_profile_radius_m")
    reason = ("the relative curvature of both thread contacts must stay positive definite for elliptical Hertz "
              "contacts (towards 90 deg the flanks' circumferential curvature cos(b)/r vanishes)")

    def statement(field: str) -> Exception:
        if field == "roller_profile_radius_m" and d.roller_profile_radius_m is not None:
            return _error(field, f"{_mm_value(d.roller_profile_radius_m)} mm", "a smaller profile radius (more convex flank)",
                          reason, related, statement)
        limit = contact_angle_limit_rad(d)
        allowed = f"(0, {limit * _DEG:.4g}] deg" if limit is not None else "none for this geometry"
        return _error("contact_angle_rad", f"{value_text(d.contact_angle_rad * _DEG)} deg", allowed, reason, related, statement)

    raise statement("contact_angle_rad")


def _rollers_overlap(screw_radius_m: float, roller_radius_m: float, count: int) -> bool:
    """Neighbouring rollers on the pitch circle ``r_s + r_r`` overlap:
    ``2 r_r > 2 (r_s + r_r) sin(pi / n)`` (one roller has no neighbour)."""
    return count > 1 and 2.0 * roller_radius_m > 2.0 * (screw_radius_m + roller_radius_m) * math.sin(math.pi / count)


def roller_count_limit(design: "PRSADesign") -> int:
    """Largest number of rollers of the design's radius that fit side by side on their
    pitch circle of radius ``r_s + r_r`` without overlapping (12 for Table 1)."""
    ratio = design.roller_radius_m / (design.screw_radius_m + design.roller_radius_m)
    n = max(1, int(math.pi / math.asin(min(ratio, 1.0))))
    while n > 1 and _rollers_overlap(design.screw_radius_m, design.roller_radius_m, n):  # round-off at the limit
        n -= 1
    while not _rollers_overlap(design.screw_radius_m, design.roller_radius_m, n + 1):
        n += 1
    return n


def roller_spacing_limit_m(design: "PRSADesign") -> float:
    """Largest roller radius at which the design's ``roller_count`` rollers do not
    overlap on their pitch circle: ``r_r <= r_s sin(pi/n) / (1 - sin(pi/n))`` [m]."""
    if design.roller_count <= 1:
        return math.inf
    s = math.sin(math.pi / design.roller_count)
    return design.screw_radius_m * s / (1.0 - s) if s < 1.0 else math.inf


def check_roller_spacing(d: "PRSADesign") -> None:
    """Refuse rollers that overlap their neighbours (:class:`ParameterError` naming
    ``roller_count`` with the largest count that fits, restated for ``roller_radius_m``).

    Applied by the command line to every design the user gives (``--params`` and the
    options); not one of :data:`RULES`, because the study's roller-radius row at 4.5 mm
    (11 rollers that overlap, docs/parameters.md) is computed on purpose and only warns
    (:func:`geometry_inconsistencies`)."""
    if not _rollers_overlap(d.screw_radius_m, d.roller_radius_m, d.roller_count):
        return
    related = ("roller_count", "roller_radius_m")
    pitch_circle = d.screw_radius_m + d.roller_radius_m
    chord = 2.0 * pitch_circle * math.sin(math.pi / d.roller_count)
    why = (f"neighbouring rollers on the pitch circle of radius r_s + r_r = {_mm(pitch_circle)} mm overlap when "
           f"2 r_r > 2 (r_s + r_r) sin(pi / n); {d.roller_count} rollers are {_mm(chord)} mm apart, "
           f"less than 2 r_r = {_mm(2.0 * d.roller_radius_m)} mm")

    def statement(field: str) -> Exception:
        if field == "roller_radius_m":
            # the option changes the nut with the roller (PRSADesign.with_roller_radius): its own range too
            low = d.roller_starts * d.thread_pitch_m / (2.0 * math.pi * math.tan(RANGES["roller_helix_angle_rad"].high))
            high = roller_spacing_limit_m(d)
            nut = roller_radius_limit_m(d, nut_follows=True)
            upper = f"{_mm(high)}]" if high < nut else f"{_mm(nut)})"
            return _error(field, f"{_mm_value(d.roller_radius_m)} mm", f"[{_mm(low)}, {upper} mm",
                          f"{why} (screw_radius = {_mm(d.screw_radius_m)} mm, roller_count = {d.roller_count})",
                          related, statement)
        return _error("roller_count", str(d.roller_count), f"[1, {roller_count_limit(d)}]",
                      f"{why} (roller_radius = {_mm(d.roller_radius_m)} mm, screw_radius = {_mm(d.screw_radius_m)} mm)",
                      related, statement)

    raise statement("roller_count")


RULES: tuple[Callable[["PRSADesign"], None], ...] = (_check_nut, _check_roller_fit, _check_lengths, _check_curvature)


def validate_design_physics(design: "PRSADesign") -> None:
    """Raise :class:`ParameterError` for the first derived limit the design violates
    (module docstring); the fields are already within their own ranges."""
    for rule in RULES:
        rule(design)
