"""The linear tooth and ring springs of a design, in series with each Hertz contact.

``design.tooth_compliance``:

* ``off``: rigid teeth and rings (the study's model): :attr:`ToothSprings.active` is
  False and both springs are infinitely stiff;
* ``closed-form``: per contact, along its normal, the screw side is the screw tooth, the
  roller tooth and the screw's radial (ring) compliance in series, the nut side the nut
  tooth, the roller tooth and the nut's radial compliance (:mod:`contact_laws.teeth`:
  Yamamoto's bending, shear, root rotation and root translation, Lamé rings; verified
  against a 2-D elastic FE of each tooth, docs/teeth.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from contact_laws.teeth import (
    BODIES,
    DEFAULT_CREST_FLAT_FRACTION,
    DEFAULT_EFFECTIVE_WIDTH_PITCHES,
    DEFAULT_PITCH_LINE_THICKNESS_FRACTION,
    DEFAULT_ROOT_GAP_FRACTION,
    TOOTH_MODELS,
    RingCompliance,
    ToothProfile,
    ToothStiffness,
    _range_error,
    effective_width_m,
    lame_bore_displacement_m,
    solid_cylinder_displacement_m,
    yamamoto_tooth_compliance,
)

from .parameters import PRSADesign


@dataclass(frozen=True)
class ToothSprings:
    """Linear springs in series with one roller's contact, along its normal [N/m].

    Attributes
    ----------
    model : {"off", "closed-form"}
    screw_side_n_per_m, nut_side_n_per_m : float
        ``inf`` when ``model = "off"``.
    terms_m_per_n : dict
        Each compliance term along the normal [m/N] (``screw_tooth``, ``roller_tooth``,
        ``nut_tooth``, ``screw_ring``, ``nut_ring``); empty when off.
    """

    model: str
    screw_side_n_per_m: float = math.inf
    nut_side_n_per_m: float = math.inf
    terms_m_per_n: dict[str, float] = field(default_factory=dict)

    @property
    def active(self) -> bool:
        return self.model != "off"


def tooth_springs(design: PRSADesign) -> ToothSprings:
    """The tooth and ring springs of ``design`` (``design.tooth_compliance``)."""
    if design.tooth_compliance == "off":
        return ToothSprings("off")
    terms = contact_tooth_compliance_terms_m_per_n(design)
    screw = terms["screw_tooth"] + terms["roller_tooth"] + terms["screw_ring"]
    nut = terms["nut_tooth"] + terms["roller_tooth"] + terms["nut_ring"]
    return ToothSprings(design.tooth_compliance, 1.0 / screw, 1.0 / nut, dict(terms))


# -- the teeth and rings of a design (contact_laws.teeth on its geometry) ------------------
def radial_ring_compliance(design: PRSADesign, body: str) -> RingCompliance:
    """Yamamoto's radial term of the nut (``body="nut"``) or the screw (``"screw"``).

    The radial loads ``W_c cot(beta)`` of the n rollers at one thread position are
    smeared into the pressure ``p = n W_c cot(beta) / (2 pi r P)`` on the pitch
    cylinder over one pitch; the nut is the thick cylinder ``r_n .. r_n,o`` under
    internal pressure (:func:`lame_bore_displacement_m`), the screw the solid
    cylinder ``r_s`` under external pressure (:func:`solid_cylinder_displacement_m`),
    both in plane stress; the flank moves axially by ``u cot(beta)``.  Per contact::

        c_nut   = n cot^2(beta) [ (r_no^2 + r_n^2) / (r_no^2 - r_n^2) + nu ] / (2 pi P E)
        c_screw = n cot^2(beta) (1 - nu) / (2 pi P E)

    (Yamamoto 1980's ``(tan^2(phi) D / (2 P E)) [...]`` per unit line load times the
    line load ``n W_c / (2 pi r)``).  The screw is taken solid at its pitch radius
    and the nut a plain tube from its pitch radius, as in
    :attr:`~mbs_models.parameters.PRSADesign.screw_axial_stiffness_n`.
    """
    beta = design.contact_angle_rad
    pitch = design.thread_pitch_m
    if body == "nut":
        radius = design.nut_radius_m
        compliance = lame_bore_displacement_m(1.0, radius, design.nut_outer_radius_m, design.nut_material)
    elif body == "screw":
        radius = design.screw_radius_m
        compliance = -solid_cylinder_displacement_m(1.0, radius, design.screw_material)
    else:
        raise ValueError(f"body = {body!r} is unknown; allowed screw, nut (the roller has no ring term)")
    pressure = design.roller_count / math.tan(beta) / (2.0 * math.pi * radius * pitch)
    return RingCompliance(body, radius, compliance, pressure, beta)


# ------------------------------------------------------------------------------ profiles of a design
def hertz_patch_extents_m(design: PRSADesign, load_n: float | None = None) -> dict[str, tuple[float, float]]:
    """Extent of the screw-side and nut-side Hertz ellipses along the flank profile and
    along the thread, at the normal load ``load_n`` (default: the preload share
    :attr:`~mbs_models.parameters.PRSADesign.thread_normal_preload_n`) [m].

    The extent of an ellipse of semi-axes (a, b) along the unit directions (d_a,
    d_b) in the direction t is ``2 sqrt(a^2 (t.d_a)^2 + b^2 (t.d_b)^2)``; t is the
    flank profile tangent ``(-sin b, 0, cos b)`` or the circumferential direction
    ``(0, 1, 0)`` at the contact (roller on the +x axis, as in
    :mod:`contact_laws.geometry`; the helix tilts the thread by 1-2 deg).

    Returns
    -------
    dict
        ``{"screw": (along_flank, along_thread), "nut": (...)}``.
    """
    meshing = design.thread_meshing()
    q = design.thread_normal_preload_n if load_n is None else float(load_n)
    beta = design.contact_angle_rad
    directions = (np.array([-math.sin(beta), 0.0, math.cos(beta)]), np.array([0.0, 1.0, 0.0]))
    out = {}
    for side, contact, curvature in (("screw", meshing.screw_side, meshing.screw_curvature),
                                     ("nut", meshing.nut_side, meshing.nut_curvature)):
        a, b = (float(v) for v in contact.semi_axes_m(q))
        da, db = np.asarray(curvature.direction_a), np.asarray(curvature.direction_b)
        out[side] = tuple(float(2.0 * math.hypot(a * (t @ da), b * (t @ db))) for t in directions)
    return out


def tooth_profiles(
    design: PRSADesign,
    *,
    pitch_line_thickness_fraction: float = DEFAULT_PITCH_LINE_THICKNESS_FRACTION,
    crest_flat_fraction: float = DEFAULT_CREST_FLAT_FRACTION,
    root_gap_fraction: float = DEFAULT_ROOT_GAP_FRACTION,
    effective_width_pitches: float = DEFAULT_EFFECTIVE_WIDTH_PITCHES,
) -> dict[str, ToothProfile]:
    """Screw, roller and nut tooth profiles of a design (module docstring).

    Parameters
    ----------
    design : PRSADesign
    pitch_line_thickness_fraction : float
        Tooth thickness at the contact line / P, in (0, 1); 0.5 (symmetric).
    crest_flat_fraction : float
        Crest flat / P, in [root_gap_fraction, pitch_line_thickness_fraction); 1/8.
    root_gap_fraction : float
        Root flat between neighbouring teeth / P, in [0, 1 - pitch_line_thickness_fraction); 1/16.
    effective_width_pitches : float
        Effective circumferential width of one contact in pitches, > 0
        (:func:`effective_width_m`).

    Returns
    -------
    dict
        ``{"screw": ToothProfile, "roller": ..., "nut": ...}``.

    Raises
    ------
    ValueError
        A fraction outside its range (named, with the range), or a profile that
        does not fit (e.g. a tooth taller than the roller radius).
    """
    f_b, f_c, f_g, kappa = pitch_line_thickness_fraction, crest_flat_fraction, root_gap_fraction, effective_width_pitches
    if not (math.isfinite(f_b) and 0.0 < f_b < 1.0):
        raise _range_error("pitch_line_thickness_fraction", f_b, "(0, 1)")
    if not (math.isfinite(f_g) and 0.0 <= f_g < 1.0 - f_b):
        raise _range_error("root_gap_fraction", f_g, f"[0, {1.0 - f_b:.6g})",
                           "the tooth must be thicker at the root than at the contact line")
    if not (math.isfinite(f_c) and f_g <= f_c < f_b):
        raise _range_error("crest_flat_fraction", f_c, f"[{f_g:.6g}, {f_b:.6g})",
                           "the crest must be narrower than the tooth at the contact line and leave "
                           "the mating root a radial clearance (crest flat >= root gap)")
    if not (math.isfinite(kappa) and kappa > 0.0):
        raise _range_error("effective_width_pitches", kappa, "(0, inf)")
    pitch = design.thread_pitch_m
    extents = hertz_patch_extents_m(design)
    mean = tuple(0.5 * (s + n) for s, n in zip(extents["screw"], extents["nut"]))
    bodies = {
        "screw": (design.screw_radius_m, design.roller_count, extents["screw"]),
        "roller": (design.roller_radius_m, 1, mean),
        "nut": (design.nut_radius_m, design.roller_count, extents["nut"]),
    }
    out = {}
    for body, (radius, contacts, (along_flank, along_thread)) in bodies.items():
        width = effective_width_m(pitch, radius, contacts, kappa)
        out[body] = ToothProfile(
            body=body,
            pitch_m=pitch,
            contact_angle_rad=design.contact_angle_rad,
            root_thickness_m=(1.0 - f_g) * pitch,
            load_thickness_m=f_b * pitch,
            crest_thickness_m=f_c * pitch,
            pitch_radius_m=radius,
            effective_width_m=width,
            contacts_per_turn=contacts,
            load_patch_length_m=along_flank,
            load_patch_width_m=along_thread,
        )
    return out


def tooth_series_stiffness(
    design: PRSADesign,
    tooth: str = "closed-form",
    *,
    profiles: dict[str, ToothProfile] | None = None,
    **profile_options: float,
) -> ToothStiffness:
    """Linear tooth and ring stiffness in series with each Hertz contact of a design.

    Parameters
    ----------
    design : PRSADesign
    tooth : {"off", "closed-form"}
        ``off``: no tooth compliance (infinite stiffness); ``closed-form``:
        Yamamoto's tooth terms (:func:`yamamoto_tooth_compliance`) of the screw,
        roller and nut teeth plus the Lamé ring terms
        (:func:`radial_ring_compliance`).
    profiles : dict, optional
        ``{"screw", "roller", "nut"} -> ToothProfile``; default
        :func:`tooth_profiles` of the design with ``profile_options``.
    **profile_options
        Passed on to :func:`tooth_profiles` (fractions, ``effective_width_pitches``).

    Returns
    -------
    ToothStiffness
    """
    if tooth not in TOOTH_MODELS:
        raise ValueError(f"tooth = {tooth!r} is unknown; allowed {', '.join(TOOTH_MODELS)}")
    beta = design.contact_angle_rad
    if tooth == "off":
        return ToothStiffness("off", beta)
    if profiles is None:
        profiles = tooth_profiles(design, **profile_options)
    elif profile_options:
        raise ValueError("give either profiles or profile options, not both")
    missing = set(BODIES) - set(profiles)
    if missing:
        raise ValueError(f"profiles lacks {', '.join(sorted(missing))}; needed screw, roller, nut")
    materials = {"screw": design.screw_material, "roller": design.roller_material, "nut": design.nut_material}
    terms = {body: yamamoto_tooth_compliance(profiles[body], materials[body]) for body in BODIES}
    return ToothStiffness(
        "closed-form", beta, terms["screw"], terms["roller"], terms["nut"],
        radial_ring_compliance(design, "screw"), radial_ring_compliance(design, "nut"),
    )


def contact_tooth_compliance_terms_m_per_n(design: PRSADesign, **profile_options: float) -> dict[str, float]:
    """One contact's closed-form linear compliances along the contact normal [m/N].

    Keys ``screw_tooth``, ``roller_tooth``, ``nut_tooth``, ``screw_ring``,
    ``nut_ring``: each axial compliance of :func:`tooth_series_stiffness` times
    ``sin^2(beta)``.  The screw side is ``screw_tooth + roller_tooth + screw_ring``,
    the nut side ``nut_tooth + roller_tooth + nut_ring`` (their inverses are
    :attr:`ToothStiffness.screw_side_stiffness_n_per_m` and
    :attr:`ToothStiffness.nut_side_stiffness_n_per_m`).

    Parameters
    ----------
    design : PRSADesign
    **profile_options
        Passed on to :func:`tooth_profiles`.
    """
    ts = tooth_series_stiffness(design, "closed-form", **profile_options)
    s2 = math.sin(design.contact_angle_rad) ** 2
    assert ts.screw_tooth and ts.roller_tooth and ts.nut_tooth and ts.screw_ring and ts.nut_ring
    return {
        "screw_tooth": ts.screw_tooth.axial_compliance_m_per_n * s2,
        "roller_tooth": ts.roller_tooth.axial_compliance_m_per_n * s2,
        "nut_tooth": ts.nut_tooth.axial_compliance_m_per_n * s2,
        "screw_ring": ts.screw_ring.axial_compliance_m_per_n * s2,
        "nut_ring": ts.nut_ring.axial_compliance_m_per_n * s2,
    }
