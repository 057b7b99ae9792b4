"""Models built from the design parameters.

Modules
-------
parameters  design dataclass (study Table 1 defaults), TOML I/O, validation
mesh        axial discretisation of the screw
beam        beam element matrices (Timoshenko, Euler-Bernoulli, Exudyn's linearised element)
options     how a design is modelled (form, mesh, supports, stiffness, masses, damping, fidelity)
contacts    the thread-contact springs (positions, normals, preloads, stiffness, laws)
linear      linear FE model and eigen-solver, receptances
reduction   modal and component-mode reduction (shared building block)
screw_reduction  the screw beam reduced by component modes (the reduced Exudyn screw)
labels      the one mode labeller of both models
presets     named, documented modelling presets
exudyn      the Exudyn multibody model (the one package that imports exudyn)
"""

from .parameter_ranges import GeometryWarning, ParameterError

from .parameters import PRSADesign, geometry_inconsistencies

from .design_files import design_from_dict, design_to_toml, load_design, save_design

__all__ = [
    "GeometryWarning",
    "ParameterError",
    "PRSADesign",
    "design_from_dict",
    "design_to_toml",
    "geometry_inconsistencies",
    "load_design",
    "save_design",
]
