"""Physical validity of a design and of the size of its models: the derived limits.

:func:`mbs_models.parameters.validate_design` checks every field against its own
range (``RANGES``) and then calls :func:`validate_design_physics`, which checks
what follows from several fields together.  Each violation raises
:class:`~mbs_models.parameter_ranges.ParameterError` naming one field and its *derived*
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
  model; :func:`check_design_size`: also the per-thread model of a lumped one, the same
  limit in every command).

Warnings (``geometry_inconsistencies``): helix angles that do not match the
pitch (Table 1 rounds them), a gap between rollers and nut (rollers smaller than
``(r_n - r_s) / 2``), overlapping rollers (the study's own 4.5 mm row), rollers
longer than the nut, and the Hertz validity checks (ellipse on the flank, peak
pressure).
"""

from __future__ import annotations

import math

from .options import ModelOptions
from .parameter_ranges import ParameterError
from .parameters import PRSADesign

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


# -- model sizes -------------------------------------------------------------------------------
def linear_model_dof(design: "PRSADesign", options: "ModelOptions") -> int:
    """DOF of the linear FE model of ``design`` with ``options`` (before supports):
    5 per screw node, 6 per roller (roller form), 6 for a rigid nut (plus
    ``NUT_BAR_ELEMENTS`` for an elastic one), one torsion rotation per node with torsion
    (and the motor's angle with a drive, not on a bare screw), and with axially elastic
    rollers (``roller_axial = "elastic"``) one axial DOF per thread group but one on every
    roller.  Counts the mesh nodes without building the mesh arrays for the per-thread zone."""
    from .mesh import screw_mesh
    from .options import NUT_BAR_ELEMENTS
    from .supports import resolve_supports

    options = resolve_supports(design, options)  # supports = "design" makes the nut a body
    # a lumped zone's mesh is small: counted from the mesh itself (a group mean on an end
    # thread is one node, which screw_node_count counts twice)
    nodes = screw_mesh(design, options.mesh).node_count if options.mesh.zone_groups is not None \
        else screw_node_count(design, options)
    form = "study" if options.bare else options.form
    rollers = design.roller_count if form == "roller" else 0
    nut = 0
    if not options.bare and options.nut != "ground":
        nut = 6 + (NUT_BAR_ELEMENTS if options.nut == "elastic" else 0)
    torsion = (nodes if options.has_torsion else 0) + (1 if options.drive is not None and not options.bare else 0)
    bars = 0
    if rollers and options.roller_axial == "elastic":
        groups = design.threads_per_roller if options.lumped_contacts is None else min(options.lumped_contacts,
                                                                                     design.threads_per_roller)
        bars = rollers * max(groups - 1, 0)
    return 5 * nodes + 6 * rollers + nut + torsion + bars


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


def check_design_size(design: "PRSADesign", options: "ModelOptions") -> None:
    """:func:`check_model_size` for ``options`` and for the same design with per-thread
    contacts on the study mesh (``options.at_contact_fidelity(None)``): the one limit of
    the design's size in every command.  A lumped model (``prsa frf``, ``prsa hbm``) of a
    design with 100 000 threads per roller would fit, but its per-thread reference (``prsa
    modes``, the lumping check, the reports' linear facts) would not, so every command
    refuses it with the same range."""
    check_model_size(design, options)
    if not options.bare and options.lumped_contacts is not None:
        check_model_size(design, options.at_contact_fidelity(None))


def _gib(dof: int) -> str:
    size = 9 * 8.0 * float(dof) ** 2
    for unit, scale in (("TiB", 2.0**40), ("GiB", 2.0**30), ("MiB", 2.0**20)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size / 1024:.3g} KiB"
