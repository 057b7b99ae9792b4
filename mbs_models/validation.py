"""Physical validity of a design and of the size of its models: the derived limits.

:func:`mbs_models.parameters.validate_design` checks every field against its own
range (``RANGES``) and then calls :func:`validate_design_physics`, which checks
what follows from several fields together.  Each violation raises
:class:`~mbs_models.parameters.ParameterError` naming one field and its *derived*
allowed range (e.g. the roller radius that fits between screw and nut), and can
restate itself for the other fields that take part (``ParameterError.for_field``),
so that the message names the parameter the user actually gave.

Errors (impossible physics, docs/parameters.md):

* the nut's pitch radius lies inside its outer radius, and outside the screw;
* the rollers fit between screw and nut: ``2 r_r <= (1 + FIT_TOLERANCE) (r_n - r_s)``;
* the rollers lie on the screw: ``L_r <= L_s``, and the engaged zone too
  (``L_r / 2 <= z_nut <= L_s - L_r / 2``);
* the relative curvature of both thread contacts is positive definite (Hertz
  theory applies); the allowed contact angles are computed for the design;
* the models fit in memory (:func:`check_model_size`: dense linear model, Exudyn
  model).

Warnings (``geometry_inconsistencies``): helix angles that do not match the
pitch (Table 1 rounds them), a gap between rollers and nut (rollers smaller than
``(r_n - r_s) / 2``), overlapping rollers (the study's own 4.5 mm row), rollers
longer than the nut, and the Hertz validity checks (ellipse on the flank, peak
pressure).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:  # pragma: no cover
    from .options import ModelOptions
    from .parameters import PRSADesign

#: Relative tolerance of the radial roller fit (``2 r_r`` against ``r_n - r_s``):
#: the rounding of the table's radii; beyond it the rollers cannot be assembled.
FIT_TOLERANCE = 0.01

#: Largest number of free DOF of the dense linear FE model (``mbs_models.linear``):
#: its ~9 dense n x n float64 matrices (M, K, C, the beam parts, the reduced copies
#: and the eigen-solver's work space) take about 1.8 GB at 5000 DOF, and the
#: eigen-solution about a minute on one core.
MAX_LINEAR_DOF = 5000

#: Largest number of contact springs of one model (per side and roller, summed over
#: rollers and sides).  The Exudyn model holds a sparse kinematic map of about 9
#: non-zeros per contact and every time step evaluates each contact about 3 times;
#: 10^6 contacts are about 100 times the study's per-thread model.
MAX_CONTACTS = 200_000

#: Largest contact layout (all n x m thread contacts of one side) for the Hertz
#: assembly totals (``prsa stiffness``): points and normals of 5e6 contacts take
#: about 0.5 GB.
MAX_LAYOUT_CONTACTS = 5_000_000

_DEG = 180.0 / math.pi


def _mm(x: float) -> str:
    return f"{x * 1e3:.6g}"


def _error(field: str, value_text: str, allowed: str, reason: str, related: tuple[str, ...] = (),
           alternative: Callable[[str], Any] | None = None) -> Exception:
    from .parameters import ParameterError

    return ParameterError.out_of_range(field, value_text, allowed, reason, related=related, alternative=alternative)


# -- the rules -------------------------------------------------------------------------------
def _check_nut(d: "PRSADesign") -> None:
    if d.nut_outer_radius_m <= d.nut_radius_m:
        def statement(field: str) -> Exception:
            if field == "nut_radius_m":
                return _error("nut_radius_m", f"{_mm(d.nut_radius_m)} mm",
                              f"({_mm(d.screw_radius_m)}, {_mm(d.nut_outer_radius_m)}) mm",
                              f"the nut's pitch radius must lie inside its outer radius "
                              f"nut_outer_radius = {_mm(d.nut_outer_radius_m)} mm", related, statement)
            return _error("nut_outer_radius_m", f"{_mm(d.nut_outer_radius_m)} mm", f"({_mm(d.nut_radius_m)}, 10000] mm",
                          f"the nut's outer radius must exceed its pitch radius nut_radius = {_mm(d.nut_radius_m)} mm",
                          related, statement)

        related = ("nut_outer_radius_m", "nut_radius_m")
        raise statement("nut_outer_radius_m")
    if d.nut_radius_m <= d.screw_radius_m:
        def statement2(field: str) -> Exception:
            if field == "screw_radius_m":
                return _error("screw_radius_m", f"{_mm(d.screw_radius_m)} mm", f"(0, {_mm(d.nut_radius_m)}) mm",
                              f"the screw must lie inside the nut (nut_radius = {_mm(d.nut_radius_m)} mm)",
                              related2, statement2)
            return _error("nut_radius_m", f"{_mm(d.nut_radius_m)} mm",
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
            return _error(field, f"{_mm(d.nut_radius_m)} mm", f"[{_mm(low)}, {_mm(d.nut_outer_radius_m)}) mm",
                          f"{fits}, with roller_radius = {_mm(d.roller_radius_m)} mm and screw_radius = "
                          f"{_mm(d.screw_radius_m)} mm", related, statement)
        if field == "screw_radius_m":
            high = d.nut_radius_m - 2.0 * d.roller_radius_m / (1.0 + FIT_TOLERANCE)
            allowed = f"(0, {_mm(high)}] mm" if high > 0 else "none for this roller and nut radius"
            return _error(field, f"{_mm(d.screw_radius_m)} mm", allowed,
                          f"{fits}, with roller_radius = {_mm(d.roller_radius_m)} mm and nut_radius = "
                          f"{_mm(d.nut_radius_m)} mm", related, statement)
        return _error("roller_radius_m", f"{_mm(d.roller_radius_m)} mm", f"(0, {_mm(roller_radius_limit_m(d))}] mm",
                      f"{fits}: r_s = {_mm(d.screw_radius_m)} mm, r_n = {_mm(d.nut_radius_m)} mm", related, statement)

    raise statement("roller_radius_m")


def _check_lengths(d: "PRSADesign") -> None:
    if d.roller_length_m > d.screw_length_m:
        related = ("screw_length_m", "roller_length_m")

        def statement(field: str) -> Exception:
            if field == "roller_length_m":
                return _error(field, f"{_mm(d.roller_length_m)} mm", f"(0, {_mm(d.screw_length_m)}] mm",
                              f"the rollers must lie on the screw (screw_length = {_mm(d.screw_length_m)} mm)",
                              related, statement)
            return _error("screw_length_m", f"{_mm(d.screw_length_m)} mm", f"[{_mm(d.roller_length_m)}, 10000] mm",
                          f"the screw must be at least as long as the rollers (roller_length = {_mm(d.roller_length_m)} mm)",
                          related, statement)

        raise statement("screw_length_m")
    half = 0.5 * d.roller_length_m
    low, high = half, d.screw_length_m - half
    if not (low <= d.nut_centre_m <= high):
        raise _error("nut_centre_m", f"{_mm(d.nut_centre_m)} mm", f"[{_mm(low)}, {_mm(high)}] mm",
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
            return _error(field, f"{_mm(d.roller_profile_radius_m)} mm", "a smaller profile radius (more convex flank)",
                          reason, related, statement)
        limit = contact_angle_limit_rad(d)
        allowed = f"(0, {limit * _DEG:.4g}] deg" if limit is not None else "none for this geometry"
        return _error("contact_angle_rad", f"{d.contact_angle_rad * _DEG:.6g} deg", allowed, reason, related, statement)

    raise statement("contact_angle_rad")


RULES: tuple[Callable[["PRSADesign"], None], ...] = (_check_nut, _check_roller_fit, _check_lengths, _check_curvature)


def validate_design_physics(design: "PRSADesign") -> None:
    """Raise :class:`ParameterError` for the first derived limit the design violates
    (module docstring); the fields are already within their own ranges."""
    for rule in RULES:
        rule(design)


# -- model sizes -------------------------------------------------------------------------------
def linear_model_dof(design: "PRSADesign", options: "ModelOptions") -> int:
    """DOF of the linear FE model of ``design`` with ``options`` (before supports):
    5 per screw node, 6 per roller (roller form), 6 for a rigid nut.  Counts the
    mesh nodes without building the mesh arrays for the per-thread zone."""
    nodes = screw_node_count(design, options)
    form = "study" if options.bare else options.form
    rollers = design.roller_count if form == "roller" else 0
    nut = 6 if form == "roller" and options.nut == "rigid" else 0
    return 5 * nodes + 6 * rollers + nut


def screw_node_count(design: "PRSADesign", options: "ModelOptions") -> int:
    """Screw mesh nodes of the model (:func:`mbs_models.mesh.screw_mesh`), counted."""
    spec = options.mesh
    m = design.threads_per_roller
    coarse = (spec.left_elements + spec.right_elements) * spec.coarse_refinement
    if spec.zone_groups is not None:
        zone = min(m, spec.zone_groups + 2)
    else:
        zone = m if spec.zone_elements is None else spec.zone_elements + 1
    return coarse + zone


def exudyn_coordinates(design: "PRSADesign", options: "ModelOptions") -> int:
    """ODE2 coordinates of the Exudyn model (roller form): 6 per screw node
    (geometrically exact beam), 6 per roller, 6 for a rigid nut (306 at the
    default fidelity, 654 per-thread)."""
    nut = 6 if options.nut == "rigid" else 0
    return 6 * screw_node_count(design, options) + 6 * design.roller_count + nut


def contact_count(design: "PRSADesign", options: "ModelOptions") -> int:
    """Contact springs of the model: per roller and side ``m`` (per thread) or ``N``
    (lumped); one side in the study form, two in the roller form."""
    per_roller = design.threads_per_roller if options.lumped_contacts is None else min(
        options.lumped_contacts, design.threads_per_roller
    )
    sides = 1 if options.form == "study" else 2
    return 0 if options.bare else design.roller_count * per_roller * sides


def check_model_size(design: "PRSADesign", options: "ModelOptions") -> None:
    """Raise :class:`ParameterError` if the models of ``design`` with ``options`` do
    not fit (``MAX_LINEAR_DOF``, ``MAX_CONTACTS``).  The message names
    ``threads_per_roller`` (or ``roller_count``) with the largest value that fits.

    (``lumped_contacts >= threads_per_roller`` is one contact per thread, as
    documented in :func:`mbs_models.mesh.thread_groups`; the command line refuses an
    explicit ``--contacts lumped:N`` above the threads per roller, so that its
    label states what runs.)"""
    from .parameters import ParameterError

    m = design.threads_per_roller
    dof = linear_model_dof(design, options)
    if dof > MAX_LINEAR_DOF:
        fixed = dof - 5 * m if options.mesh.zone_groups is None or options.bare else None
        if fixed is not None and fixed + 5 < MAX_LINEAR_DOF:
            largest = (MAX_LINEAR_DOF - fixed) // 5
            raise ParameterError.out_of_range(
                "threads_per_roller", f"{m}", f"[1, {largest}] for this model",
                f"its linear FE model would have {dof} DOF ({_gib(dof)} of dense matrices); the limit is "
                f"MAX_LINEAR_DOF = {MAX_LINEAR_DOF} (docs/parameters.md)",
            )
        largest_rollers = max(1, (MAX_LINEAR_DOF - (dof - 6 * design.roller_count)) // 6)
        raise ParameterError.out_of_range(
            "roller_count", f"{design.roller_count}", f"[1, {largest_rollers}] for this model",
            f"its linear FE model would have {dof} DOF ({_gib(dof)} of dense matrices); the limit is "
            f"MAX_LINEAR_DOF = {MAX_LINEAR_DOF} (docs/parameters.md)",
        )
    contacts = contact_count(design, options)
    if contacts > MAX_CONTACTS:
        per_roller = contacts // design.roller_count
        raise ParameterError.out_of_range(
            "roller_count", f"{design.roller_count}", f"[1, {max(1, MAX_CONTACTS // per_roller)}] for this model",
            f"it would have {contacts} contact springs ({per_roller} per roller); the limit is "
            f"MAX_CONTACTS = {MAX_CONTACTS} (docs/parameters.md)",
        )


def _gib(dof: int) -> str:
    size = 9 * 8.0 * float(dof) ** 2
    for unit, scale in (("TiB", 2.0**40), ("GiB", 2.0**30), ("MiB", 2.0**20)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size / 1024:.3g} KiB"
