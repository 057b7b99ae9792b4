"""The supports of screw and nut from the design (``ModelOptions.supports = "design"``).

The design carries its supports as data (:class:`mbs_models.parameters.PRSADesign`:
``screw_bearing_*`` and ``nut_housing_*``).  :func:`resolve_supports` writes them into the
modelling options that every model reads, so that the linear FE model, the Exudyn model
and the harmonic balance (built on the linear model) all hold the same linear springs:

* the screw's end z = 0: an elastic support with the bearing's radial (both lateral
  directions), axial and tilt (both rotations about lateral axes) stiffness;
* the screw's end z = L_s: free (a floating end; a radial support bearing there would be
  a further design field);
* the nut: a rigid body (an elastic nut stays elastic) on mounting springs with the
  housing's radial stiffness in the lateral directions, its axial stiffness along the axis,
  its tilt stiffness about the lateral axes and its spin stiffness about the axis (the
  nut's anti-rotation).
"""

from __future__ import annotations

from dataclasses import replace

from .options import EndSupport, ModelOptions
from .parameters import PRSADesign


#: The design's support fields.
SUPPORT_FIELDS: tuple[str, ...] = (
    "screw_bearing_axial_stiffness_n_per_m",
    "screw_bearing_radial_stiffness_n_per_m",
    "screw_bearing_tilt_stiffness_n_m_per_rad",
    "nut_housing_axial_stiffness_n_per_m",
    "nut_housing_radial_stiffness_n_per_m",
    "nut_housing_tilt_stiffness_n_m_per_rad",
    "nut_housing_spin_stiffness_n_m_per_rad",
)


def resolve_supports(design: PRSADesign, options: ModelOptions) -> ModelOptions:
    """``options`` with the design's supports when ``options.supports == "design"``
    (unchanged otherwise); applying it twice gives the same options."""
    if options.supports != "design" or options.bare:
        return options
    if options.support_overrides:
        unknown = [name for name, _ in options.support_overrides if name not in SUPPORT_FIELDS]
        if unknown:
            raise ValueError(f"support_overrides names {', '.join(unknown)}; allowed {', '.join(SUPPORT_FIELDS)}")
        design = replace(design, **dict(options.support_overrides))
    return replace(
        options,
        left_end=EndSupport(
            "elastic",
            lateral_stiffness_n_per_m=design.screw_bearing_radial_stiffness_n_per_m,
            axial_stiffness_n_per_m=design.screw_bearing_axial_stiffness_n_per_m,
            rotational_stiffness_n_m_per_rad=design.screw_bearing_tilt_stiffness_n_m_per_rad,
        ),
        right_end=EndSupport("free"),
        nut="elastic" if options.nut == "elastic" else "rigid",
        nut_mount_stiffness_n_per_m=design.nut_housing_radial_stiffness_n_per_m,
        nut_mount_rotational_stiffness_n_m_per_rad=design.nut_housing_tilt_stiffness_n_m_per_rad,
        nut_mount_spin_stiffness_n_m_per_rad=design.nut_housing_spin_stiffness_n_m_per_rad,
        nut_housing_axial_stiffness_n_per_m=design.nut_housing_axial_stiffness_n_per_m,
    )
