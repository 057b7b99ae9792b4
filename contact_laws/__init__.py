"""Hertz thread-contact physics of the planetary roller screw (pure functions, SI units).

Modules
-------
materials  elastic materials and the equivalent modulus E*
geometry   principal curvatures of the thread flanks; contact-angle convention
hertz      exact elliptical Hertz contact and Hamrock-Brewe closed forms
laws       unilateral F = k <delta>_+^1.5 law with preload and damping
assembly   series thread stiffness, projections, contact layout (phasing, flanks), assembly totals
load_distribution  elastic load distribution along the engaged threads
"""

from .assembly import (
    DEFAULT_PRESSURE_LIMIT_PA,
    PHASINGS,
    PRELOAD_ARRANGEMENTS,
    Phasing,
    PreloadArrangement,
    thread_phase_shift_m,
    AssemblyStiffness,
    ContactLayout,
    ContactValidityWarning,
    ThreadMeshing,
    assembly_stiffness,
    contact_layout,
    contact_normals,
    flank_length_m,
    roller_angles_rad,
    support_stiffness_matrix,
    thread_positions_m,
)
from .geometry import (
    RelativeCurvature,
    SurfacePoint,
    ThreadGeometry,
    helical_surface_point,
    relative_curvature,
    relative_curvature_from_radii,
    roller_nut_contact,
    screw_roller_contact,
)
from .hertz import HertzContact, eccentricity_parameter, hamrock_brewe_constants, study_deflection_m
from .laws import (
    CONTACT_DAMPING_MODELS,
    ContactDampingModel,
    ContactLawSet,
    HertzLaw,
    hertz_force_n,
    hertz_tangent_stiffness_n_per_m,
    preload_deflection_m,
    series_hertz_approach_m,
    series_stiffness_coefficient,
)
from .load_distribution import (
    LOADINGS,
    HertzThreadLaw,
    LinearThreadLaw,
    Loading,
    ThreadLoadDistribution,
    continuous_layer_loads_n,
    thread_load_distribution,
    uniform_thread_loads,
)
from .materials import Material, equivalent_modulus_pa

__all__ = [
    "DEFAULT_PRESSURE_LIMIT_PA",
    "PHASINGS",
    "PRELOAD_ARRANGEMENTS",
    "Phasing",
    "PreloadArrangement",
    "thread_phase_shift_m",
    "LOADINGS",
    "HertzThreadLaw",
    "LinearThreadLaw",
    "Loading",
    "ThreadLoadDistribution",
    "continuous_layer_loads_n",
    "thread_load_distribution",
    "uniform_thread_loads",
    "AssemblyStiffness",
    "ContactLayout",
    "ContactValidityWarning",
    "ThreadMeshing",
    "assembly_stiffness",
    "contact_layout",
    "contact_normals",
    "flank_length_m",
    "roller_angles_rad",
    "support_stiffness_matrix",
    "thread_positions_m",
    "RelativeCurvature",
    "SurfacePoint",
    "ThreadGeometry",
    "helical_surface_point",
    "relative_curvature",
    "relative_curvature_from_radii",
    "roller_nut_contact",
    "screw_roller_contact",
    "HertzContact",
    "eccentricity_parameter",
    "hamrock_brewe_constants",
    "study_deflection_m",
    "CONTACT_DAMPING_MODELS",
    "ContactDampingModel",
    "ContactLawSet",
    "HertzLaw",
    "hertz_force_n",
    "hertz_tangent_stiffness_n_per_m",
    "preload_deflection_m",
    "series_hertz_approach_m",
    "series_stiffness_coefficient",
    "Material",
    "equivalent_modulus_pa",
]
