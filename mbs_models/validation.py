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

import numpy as np

from .contacts import build_contacts
from .mesh import ScrewMesh, screw_mesh, thread_groups
from .options import ModelOptions
from .parameter_ranges import ParameterError
from .parameters import PRSADesign
from .supports import resolve_supports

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


#: The reduced screw's highest Legendre degree of the contact-zone loads and its normal
#: torsion modes: :data:`mbs_models.screw_reduction.ZONE_LOAD_DEGREE` and
#: :data:`~mbs_models.screw_reduction.TORSION_MODES`, restated here because that module
#: builds the linear model, which imports this one (a test holds them equal).
_ZONE_LOAD_DEGREE = 2
_TORSION_MODES = 3


def exudyn_coordinates(design: "PRSADesign", options: "ModelOptions", force_z_m: float | None = None) -> int:
    """ODE2 coordinates of the Exudyn model of ``design`` with ``options``, as
    :func:`mbs_models.exudyn.build_exudyn_model` builds it (its ``ode2_size``), counted
    without building it; ``force_z_m``: the axial position of the model's
    :class:`~mbs_models.exudyn.Actuation` (None: no actuation, or one at the response
    point).  The options are taken as the builder takes them (a bare screw is
    ``options.as_bare()``; ``supports = "design"`` makes the nut a rigid body):

    * the screw: 6 per node of its mesh (:func:`mbs_models.mesh.screw_mesh`; the torsion and
      the supported coordinates are locked by constraints, not removed), or the reduced
      screw's R modal coordinates (:func:`_reduced_screw_size`);
    * 6 per roller (roller form), and with axially elastic rollers (``roller_axial =
      "elastic"``) one relative axial coordinate per thread group but one on each; 6 for a
      rigid nut;
    * 1 for the motor's rotor (a ``drive``).

    The default fidelity's beam model has 306, the per-thread one 654; its reduced screw
    96 with the force of ``prsa frf`` at the screw end (30 + 66)."""
    if options.bare:
        options = options.as_bare()
    options = resolve_supports(design, options)
    mesh = screw_mesh(design, options.mesh)
    if options.screw == "reduced":
        screw = _reduced_screw_size(design, options, mesh, force_z_m)
    else:
        screw = 6 * mesh.node_count
    if options.bare:
        return screw
    rollers = design.roller_count if options.form == "roller" else 0
    nut = 6 if options.nut == "rigid" else 0
    motor = 1 if options.drive is not None else 0
    bars = 0
    if rollers and options.roller_axial == "elastic":  # a relative axial coordinate per thread group but one
        bars = rollers * max(len(thread_groups(design.threads_per_roller, options.lumped_contacts)) - 1, 0)
    return screw + 6 * rollers + nut + motor + bars


def _reduced_screw_size(design: "PRSADesign", options: "ModelOptions", mesh: "ScrewMesh", force_z_m: float | None) -> int:
    """R of :func:`mbs_models.screw_reduction.reduce_screw` for the builder's load points
    (the force point and the response point, the last engaged thread), counted: the
    ``screw_modes`` normal modes, the independent static correction modes and, with
    torsion, the torsion block.

    * Contact-zone loads: 5 section loads x ``(d + 1)`` Legendre weights over the ``Z``
      distinct contact sections, ``d = min(ZONE_LOAD_DEGREE, Z - 1)`` (none for a bare
      screw).  ``Z`` is at least the contact groups per roller, so only for 3 groups or
      fewer are the contacts built to count their sections.
    * Unit forces x, y, z per distinct load point, less those the basis already holds:
      none at a contact section when ``Z <= d + 1`` (the zone loads then span every
      section load there), and only the free translations at a pinned or clamped end.
    * Torsion (``has_torsion``): ``min(TORSION_MODES, nodes - 1)`` modes, the unit torques
      at both end nodes and ``d + 1`` zone torques.

    Points and sections elsewhere are taken as independent: the reduction drops only
    exactly (to round-off) dependent shapes, and the contacts of every fidelity the
    commands build sit on mesh nodes (tests/mbs_models/test_exudyn_coordinates.py
    compares the count with built models)."""
    nodes = mesh.node_count
    length = float(mesh.node_z_m[-1])
    sections = 0
    contact_z = np.zeros(0)
    if not options.bare:
        groups = len(thread_groups(design.threads_per_roller, options.lumped_contacts))
        if groups <= _ZONE_LOAD_DEGREE + 1:
            contact_z = np.unique(build_contacts(design, options).z_m)
        sections = contact_z.size if contact_z.size else groups
    degree = min(_ZONE_LOAD_DEGREE, sections - 1) if sections else -1
    static = 5 * (degree + 1)
    points = [float(mesh.thread_z_m[-1])] + ([] if force_z_m is None else [float(force_z_m)])
    tolerance = 1e-9 * length
    distinct: list[float] = []
    for z in points:
        if all(abs(z - other) > tolerance for other in distinct):
            distinct.append(z)
    for z in distinct:
        if sections and sections <= degree + 1 and np.any(np.abs(contact_z - z) <= tolerance):
            continue
        fixed = 0
        for end_z, support in ((0.0, options.left_end), (length, options.right_end)):
            if abs(z - end_z) <= tolerance:
                fixed = sum(1 for dof in support.fixed_dofs if dof < 3)
        static += 3 - fixed
    free = 5 * nodes - len(options.left_end.fixed_dofs) - len(options.right_end.fixed_dofs)
    bending = min(options.screw_modes + static, free)
    torsion = 0
    if options.has_torsion:  # a bare screw's reduction keeps its torsion block (without zone torques)
        torsion = min(min(_TORSION_MODES, nodes - 1) + 2 + (degree + 1), nodes)
    return bending + torsion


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
