"""Linear finite-element model of the screw on thread springs, and its eigen-solver.

Degrees of freedom (full vector, before supports are applied):

* screw: 5 per node, ``ux, uy, uz, rx, ry`` (:mod:`mbs_models.beam`);
* roller form: 6 per roller at its centre, ``ux, uy, uz, rx, ry, rz``;
* nut body (``nut = "rigid"`` or ``"elastic"``, either form): 6 at the centre of
  the engaged zone; an elastic nut adds the axial displacements of its bar nodes
  relative to its supported face (whose axial displacement is the body's uz);
* with ``options.torsion`` (or a ``drive``): one rotation about the axis per screw
  node after all bodies, and with a ``drive`` the motor's rotor angle last.  The
  threads act on them through the leads (:func:`_torsion_terms`, docs/actuator.md).

Every contact spring of stiffness k along the unit normal n contributes
``k g g^T``, where ``g`` maps the DOF to the approach ``n . (u_a - u_b)`` of its two
attachment points (rigid cross-sections and rigid bodies:
``u(p) = u + theta x (p - c)``).  Fixed support DOF are eliminated.  The generalised
eigenproblem ``K phi = omega^2 M phi`` is solved with ``scipy.linalg.eigh`` for the
lowest modes, and the modes are mass-normalised (``phi^T M phi = 1``).

Why this module is long: the assembly of M, K and C (screw beam, rollers, nut body,
contact and carrier springs, rig mass, torsion and drive) shares one private builder with the point maps
that place every spring, and the eigen-solver's mode labels read the same DOF layout;
what other floors borrow from the linear model lives in :mod:`mbs_models.receptance`
and :mod:`mbs_models.contact_loss`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import threadpoolctl

from .beam import DOF_PER_NODE, BeamSection, beam_element_matrices, interpolation_matrix, torsion_element_matrices
from .drive import DriveTrain, lead_parameter_m, thread_leads_m
from .contacts import ContactSet, build_contacts, study_literal_springs
from .rigid_motions import zero_stiffness_motion_count
from .labels import RIGID_BODY_LIMIT_HZ, mode_label, rigid_body_limit_hz, rigid_body_modes
from .mesh import ScrewMesh, screw_mesh
from .options import NUT_BAR_ELEMENTS, ModelOptions
from .parameters import PRSADesign
from .roller_bars import RollerBars, roller_bars
from .supports import resolve_supports


@dataclass(frozen=True)
class DofLayout:
    """Where each body's DOF sit in the full DOF vector.

    ``rigid_nut``: the nut is a body (rigid or elastic); ``nut_bar_dofs``: the
    relative axial displacements of an elastic nut's bar nodes (0: rigid).
    """

    screw_nodes: int
    rollers: int
    rigid_nut: bool
    nut_bar_dofs: int = 0
    torsion_nodes: int = 0
    motor_dofs: int = 0
    #: relative axial DOF per roller of axially elastic rollers (:mod:`mbs_models.roller_bars`)
    roller_bar_dofs: int = 0

    @property
    def screw_dofs(self) -> int:
        return DOF_PER_NODE * self.screw_nodes

    def roller_slice(self, index: int) -> slice:
        start = self.screw_dofs + 6 * index
        return slice(start, start + 6)

    @property
    def nut_slice(self) -> slice:
        start = self.screw_dofs + 6 * self.rollers
        return slice(start, start + 6)

    @property
    def nut_bar_slice(self) -> slice:
        start = self.nut_slice.stop
        return slice(start, start + self.nut_bar_dofs)

    @property
    def nut_block(self) -> slice:
        """All nut DOF (rigid body and bar)."""
        return slice(self.nut_slice.start, self.nut_slice.stop + self.nut_bar_dofs)

    @property
    def torsion_slice(self) -> slice:
        """The screw's rotations about the axis, one per node (``torsion``; empty otherwise)."""
        start = self.screw_dofs + 6 * self.rollers + ((6 + self.nut_bar_dofs) if self.rigid_nut else 0)
        return slice(start, start + self.torsion_nodes)

    @property
    def motor_index(self) -> int | None:
        """The motor's rotor angle (a ``drive``), or None."""
        return self.torsion_slice.stop if self.motor_dofs else None

    def roller_bar_slice(self, index: int) -> slice:
        """Roller ``index``'s relative axial DOF (``roller_axial = "elastic"``; empty
        otherwise), after every other DOF."""
        start = self.torsion_slice.stop + self.motor_dofs + self.roller_bar_dofs * index
        return slice(start, start + self.roller_bar_dofs)

    @property
    def roller_bars_block(self) -> slice:
        """All rollers' relative axial DOF."""
        start = self.torsion_slice.stop + self.motor_dofs
        return slice(start, start + self.roller_bar_dofs * self.rollers)

    @property
    def total(self) -> int:
        return self.torsion_slice.stop + self.motor_dofs + self.roller_bar_dofs * self.rollers


@dataclass(frozen=True, eq=False)
class LinearModel:
    """Assembled mass and stiffness of one modelled design.

    Attributes
    ----------
    mass, stiffness : ndarray
        Full matrices (all DOF, supports not yet eliminated).
    beam_stiffness, beam_mass : ndarray
        Screw beam parts of ``stiffness`` and ``mass`` (for Rayleigh damping).
    damping : ndarray
        Viscous damping matrix of ``options.damping``:
        ``a M_beam + b K_beam + sum c g g^T`` over the contacts, the same damping
        as the Exudyn model.
    free : ndarray of int
        DOF not fixed by the supports.
    """

    design: PRSADesign
    options: ModelOptions
    mesh: ScrewMesh
    section: BeamSection
    contacts: ContactSet
    layout: DofLayout
    mass: np.ndarray
    stiffness: np.ndarray
    beam_stiffness: np.ndarray
    beam_mass: np.ndarray
    damping: np.ndarray
    free: np.ndarray
    #: the rollers' axial bars (``roller_axial = "elastic"``), else None
    roller_bars: RollerBars | None = None

    @property
    def dof_count(self) -> int:
        """Number of free DOF (490 for the study's mesh in the study form)."""
        return int(self.free.size)

    def reduced(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, K) restricted to the free DOF."""
        idx = np.ix_(self.free, self.free)
        return self.mass[idx], self.stiffness[idx]

    def reduced_damping(self) -> np.ndarray:
        """C restricted to the free DOF."""
        return self.damping[np.ix_(self.free, self.free)]

    def point_map(self, z_m: float, offset_m: np.ndarray | None = None) -> np.ndarray:
        """3 x ndof matrix: displacement of the screw point at axial ``z_m`` and
        cross-section offset ``offset_m`` (x, y) from the full DOF vector."""
        return _screw_point_map(self, float(z_m), np.zeros(3) if offset_m is None else np.asarray(offset_m, float))


def _point_rows(arm: np.ndarray) -> np.ndarray:
    """3 x 5 map from node DOF ``[ux, uy, uz, rx, ry]`` to ``u + theta x arm``."""
    ax, ay, az = arm
    return np.array(
        [
            [1.0, 0.0, 0.0, 0.0, az],
            [0.0, 1.0, 0.0, -az, 0.0],
            [0.0, 0.0, 1.0, ay, -ax],
        ]
    )


def _rigid_rows(arm: np.ndarray) -> np.ndarray:
    """3 x 6 map from rigid-body DOF ``[u, theta]`` to ``u + theta x arm``."""
    ax, ay, az = arm
    skew = np.array([[0.0, az, -ay], [-az, 0.0, ax], [ay, -ax, 0.0]])  # theta x a = -a x theta
    return np.hstack([np.eye(3), skew])


def _screw_point_map(model: "LinearModel | _Builder", z_m: float, offset: np.ndarray) -> np.ndarray:
    mesh, section, theory = model.mesh, model.section, model.options.beam_theory
    element, xi = mesh.locate(z_m)
    e, x = int(element[0]), float(xi[0])
    n_interp = interpolation_matrix(x, mesh.element_lengths_m[e], section, theory)
    arm = np.array([offset[0], offset[1], 0.0])
    out = np.zeros((3, model.layout.total))
    out[:, DOF_PER_NODE * e : DOF_PER_NODE * (e + 2)] = _point_rows(arm) @ n_interp
    if model.layout.torsion_nodes:  # the rotation about the axis moves an offset point by theta e_z x arm
        t0 = model.layout.torsion_slice.start
        swirl = np.array([-arm[1], arm[0], 0.0])
        out[:, t0 + e] += (1.0 - x) * swirl
        out[:, t0 + e + 1] += x * swirl
    return out


@dataclass
class _Builder:
    mesh: ScrewMesh
    section: BeamSection
    options: ModelOptions
    layout: DofLayout
    nut: "NutBody | None" = None
    #: ``(h_screw, h_roller, h_nut)`` = lead / 2 pi of each body with torsion, else None
    leads: tuple[float, float, float] | None = None
    #: the rollers' axial bars (``roller_axial = "elastic"``), else None
    bars: RollerBars | None = None


@dataclass(frozen=True, eq=False)
class NutBody:
    """Kinematics of the nut body: rigid, or with an elastic axial bar.

    Attributes
    ----------
    centre_m : ndarray, shape (3,)
        Reference point of the rotations (centre of the engaged zone).
    bar_z_m : ndarray
        Axial positions of the bar nodes (elastic nut; empty for a rigid nut).
    supported_node : int
        Bar node at the supported face (its relative displacement is 0).
    """

    centre_m: np.ndarray
    bar_z_m: np.ndarray
    supported_node: int

    @property
    def elastic(self) -> bool:
        return self.bar_z_m.size > 0

    def bar_dof_nodes(self) -> np.ndarray:
        """Bar nodes that carry a relative axial DOF (all but the supported one)."""
        return np.delete(np.arange(self.bar_z_m.size), self.supported_node)

    def point_rows(self, point_m: np.ndarray) -> np.ndarray:
        """3 x (6 + bar DOF) map from the nut block to the displacement of a nut point:
        ``u + theta x (q - c)`` plus the bar's axial displacement at q (linear
        interpolation between the bar nodes)."""
        rows = _rigid_rows(np.asarray(point_m, dtype=float) - self.centre_m)
        if not self.elastic:
            return rows
        z = float(point_m[2])
        nodes = self.bar_z_m
        if not nodes[0] - 1e-12 <= z <= nodes[-1] + 1e-12:
            raise ValueError(
                f"a nut-side contact at z = {z * 1e3:.4g} mm lies outside the nut "
                f"[{nodes[0] * 1e3:.4g}, {nodes[-1] * 1e3:.4g}] mm"
            )
        e = int(np.clip(np.searchsorted(nodes, z, side="right") - 1, 0, nodes.size - 2))
        xi = (z - nodes[e]) / (nodes[e + 1] - nodes[e])
        weights = np.zeros(nodes.size)
        weights[e], weights[e + 1] = 1.0 - xi, xi
        bar = np.zeros((3, nodes.size - 1))
        bar[2] = weights[self.bar_dof_nodes()]
        return np.hstack([rows, bar])


def nut_body(design: PRSADesign, options: ModelOptions) -> NutBody | None:
    """The nut body of ``options.nut`` (None: ground).  An elastic nut's bar spans
    the nut length with ``NUT_BAR_ELEMENTS`` equal elements; it is held at the
    face at the loaded end (thread 0, low z) for ``design.loading = "same-side"``,
    else at the other face."""
    if options.nut == "ground" or options.bare:
        return None
    centre = np.array([0.0, 0.0, design.nut_centre_m])
    if options.nut == "rigid":
        return NutBody(centre, np.zeros(0), 0)
    half = 0.5 * design.nut_length_m
    bar = np.linspace(design.nut_centre_m - half, design.nut_centre_m + half, NUT_BAR_ELEMENTS + 1)
    return NutBody(centre, bar, 0 if design.loading == "same-side" else NUT_BAR_ELEMENTS)


def default_added_mass_kg(design: PRSADesign, options: ModelOptions) -> float:
    """Mass lumped uniformly on the engaged thread positions [kg].

    ``options.added_mass_kg`` if given, else what the study lumps there (its
    "additional mass elements ... of the rollers and nut") minus what the form
    models as bodies: the rollers unless they are bodies (roller form), the nut
    unless it is a body (``nut = "rigid"`` or ``"elastic"``); plus
    ``options.extra_mass_kg``.
    """
    if options.added_mass_kg is not None:
        base = options.added_mass_kg
    else:
        base = 0.0
        if options.form == "study":
            base += design.roller_count * design.roller_mass_kg
        if options.nut == "ground":
            base += design.nut_mass_kg
    return base + options.extra_mass_kg


def build_linear_model(design: PRSADesign, options: ModelOptions = ModelOptions()) -> LinearModel:
    """Assemble M and K of ``design`` modelled with ``options``.

    Refuses (:class:`~mbs_models.parameter_ranges.ParameterError`) a model that would not
    fit (:func:`mbs_models.validation.check_model_size`) before allocating it."""
    from .validation import check_model_size

    options = resolve_supports(design, options)
    check_model_size(design, options)
    mesh = screw_mesh(design, options.mesh)
    section = BeamSection(design.screw_radius_m, design.screw_material)
    if options.bare:
        options = options.as_bare()
    rollers = design.roller_count if options.form == "roller" else 0
    nut = nut_body(design, options)
    torsion = options.has_torsion
    drive = None if options.bare else options.drive
    if drive is not None and drive.driven == "nut" and nut is None:
        raise ValueError("drive.driven = 'nut' needs the nut as a body; allowed nut: rigid, elastic (or supports = 'design')")
    contacts = build_contacts(design, options)
    bars = _roller_bars(design, options, contacts) if rollers else None
    layout = DofLayout(mesh.node_count, rollers, nut is not None, 0 if nut is None else max(nut.bar_z_m.size - 1, 0),
                       mesh.node_count if torsion else 0, 1 if drive is not None else 0,
                       0 if bars is None else bars.dofs_per_roller)
    leads = tuple(lead_parameter_m(lead) for lead in thread_leads_m(design)) if torsion else None
    builder = _Builder(mesh, section, options, layout, nut, leads, bars)  # type: ignore[arg-type]
    ndof = layout.total
    mass = np.zeros((ndof, ndof))
    beam_k = np.zeros((ndof, ndof))

    for e, length in enumerate(mesh.element_lengths_m):
        ke, me = beam_element_matrices(float(length), section, options.beam_theory)
        sl = slice(DOF_PER_NODE * e, DOF_PER_NODE * (e + 2))
        beam_k[sl, sl] += ke
        mass[sl, sl] += me
        if torsion:
            kt, mt = torsion_element_matrices(float(length), section)
            st = slice(layout.torsion_slice.start + e, layout.torsion_slice.start + e + 2)
            beam_k[st, st] += kt
            mass[st, st] += mt
    stiffness = beam_k.copy()
    beam_m = mass.copy()

    # added masses: uniform over the engaged thread positions, on the screw axis
    added = 0.0 if options.bare else default_added_mass_kg(design, options)
    if added > 0.0:
        z_threads = mesh.thread_z_m
        index, maps = _screw_point_rows_batch(builder, z_threads, np.zeros((z_threads.size, 3)))
        weights = np.full(z_threads.size, added / z_threads.size)
        for direction in range(3):
            _scatter_springs(mass, index, maps[:, direction, :], weights)

    if options.rig_mass_kg > 0.0 and not options.bare:
        _add_rig_mass(mass, options)

    spec = options.damping
    damping = spec.rayleigh_mass_per_s * beam_m + spec.rayleigh_stiffness_s * beam_k
    if not options.bare and options.spring_model == "study-literal":
        z_springs, k_springs = study_literal_springs(design, options, mesh.thread_z_m)
        _add_nodal_springs(stiffness, builder, z_springs, k_springs)
        if spec.contact_damping_ratio > 0.0:
            _add_nodal_springs(damping, builder, z_springs, spec.contact_damping_n_s_per_m(k_springs))
    elif not options.bare:
        _add_contact_springs(stiffness, builder, contacts, design)
        if spec.contact_damping_ratio > 0.0:
            _add_contact_springs(
                damping,
                builder,
                contacts,
                design,
                (
                    spec.contact_damping_n_s_per_m(contacts.series_tangent_n_per_m),
                    spec.contact_damping_n_s_per_m(contacts.screw_tangent_n_per_m),
                    spec.contact_damping_n_s_per_m(contacts.nut_tangent_n_per_m),
                ),
            )
    if rollers:
        m_r = design.roller_mass_kg
        j_axial, j_transverse = design.roller_inertia_kg_m2
        for i, theta in enumerate(contacts.roller_angles_rad):
            sl = layout.roller_slice(i)
            mass[sl, sl] += np.diag([m_r, m_r, 0.0 if bars is not None else m_r, j_transverse, j_transverse, j_axial])
            for g6, k in _carrier_springs(theta, design.contact_angle_rad, options):
                stiffness[sl, sl] += k * np.outer(g6, g6)
            if bars is not None:  # the axial mass and stiffness of its bar on a = T [uz, b]
                bar_m, bar_k = bars.axial_matrices(i, m_r)
                index = np.concatenate([[sl.start + 2], np.arange(layout.roller_bar_slice(i).start, layout.roller_bar_slice(i).stop)])
                mass[np.ix_(index, index)] += bar_m
                stiffness[np.ix_(index, index)] += bar_k
    if nut is not None:
        _add_nut_body(mass, stiffness, layout, nut, design, options)
    if drive is not None:
        _add_drive(mass, stiffness, layout, drive)

    fixed: list[int] = []
    for node, support in ((0, options.left_end), (mesh.node_count - 1, options.right_end)):
        base = DOF_PER_NODE * node
        fixed += [base + d for d in support.fixed_dofs]
        for d, k in enumerate(support.dof_stiffnesses):
            stiffness[base + d, base + d] += k
    free = np.setdiff1d(np.arange(ndof), np.array(fixed, dtype=int))
    return LinearModel(design, options, mesh, section, contacts, layout, mass, stiffness, beam_k, beam_m, damping, free, bars)


def _roller_bars(design: PRSADesign, options: ModelOptions, contacts: ContactSet) -> RollerBars | None:
    """The rollers' axial bars of ``options.roller_axial = "elastic"`` (root-section
    ``EA_r``, :func:`mbs_models.load_share.roller_root_axial_stiffness_n`), else None."""
    if options.roller_axial != "elastic":
        return None
    from .load_share import roller_root_axial_stiffness_n

    return roller_bars(contacts, roller_root_axial_stiffness_n(design))


def roller_bar_columns(layout: DofLayout, bars: RollerBars, roller_index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per contact row, the full-vector index of its roller node's relative axial DOF and
    its weight (0 at the reference node: the roller's own uz, already in the rigid part)."""
    first = np.array([layout.roller_bar_slice(i).start for i in range(layout.rollers)], dtype=int)
    uz = np.array([layout.roller_slice(i).start + 2 for i in range(layout.rollers)], dtype=int)
    return bars.contact_columns(first, uz, roller_index)


def _add_nut_body(
    mass: np.ndarray, stiffness: np.ndarray, layout: DofLayout, nut: NutBody, design: PRSADesign, options: ModelOptions
) -> None:
    """Mass, rotary inertia and mounting springs of the nut body; an elastic nut's bar.

    Rigid nut: ``diag(m, m, m, J_t, J_t, J_a)`` and mounting springs ``diag(k_t,
    k_t, k_housing, k_r, k_r, k_r)`` at its centre.  Elastic nut: the same lateral
    and rotary terms; axially the consistent mass and stiffness of the bar
    (``rho A L_e / 6 [2 1; 1 2]``, ``EA / L_e [1 -1; -1 1]``) on the nodal axial
    displacements ``a_k = uz + b_k`` (``b`` = 0 at the supported face), and the
    housing spring on uz (the supported face).
    """
    sl = layout.nut_slice
    m_n = design.nut_mass_kg
    j_a, j_t = design.nut_inertia_kg_m2
    kt, kr = options.nut_mount_stiffness_n_per_m, options.nut_mount_rotational_stiffness_n_m_per_rad
    ka = options.housing_axial_stiffness_n_per_m
    # a driven nut turns in its bearing: its mount holds every direction but the axis
    kz = 0.0 if options.drive is not None and options.drive.driven == "nut" else options.mount_spin_stiffness_n_m_per_rad
    stiffness[sl, sl] += np.diag([kt, kt, ka, kr, kr, kz])
    if not nut.elastic:
        mass[sl, sl] += np.diag([m_n, m_n, m_n, j_t, j_t, j_a])
        return
    mass[sl, sl] += np.diag([m_n, m_n, 0.0, j_t, j_t, j_a])
    nodes = nut.bar_z_m.size
    transform = np.zeros((nodes, 1 + layout.nut_bar_dofs))  # a = T [uz, b...]
    transform[:, 0] = 1.0
    transform[nut.bar_dof_nodes(), 1 + np.arange(layout.nut_bar_dofs)] = 1.0
    bar_m = np.zeros((nodes, nodes))
    bar_k = np.zeros((nodes, nodes))
    area = math.pi * (design.nut_outer_radius_m**2 - design.nut_radius_m**2)
    rho, e_mod = design.nut_material.density_kg_per_m3, design.nut_material.youngs_modulus_pa
    for e, length in enumerate(np.diff(nut.bar_z_m)):
        idx = np.ix_([e, e + 1], [e, e + 1])
        bar_m[idx] += rho * area * length / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
        bar_k[idx] += e_mod * area / length * np.array([[1.0, -1.0], [-1.0, 1.0]])
    index = np.concatenate([[sl.start + 2], np.arange(layout.nut_bar_slice.start, layout.nut_bar_slice.stop)])
    mass[np.ix_(index, index)] += transform.T @ bar_m @ transform
    stiffness[np.ix_(index, index)] += transform.T @ bar_k @ transform


def _add_drive(mass: np.ndarray, stiffness: np.ndarray, layout: DofLayout, drive: DriveTrain) -> None:
    """The motor's rotor inertia on its own angle, the coupling spring between it and the
    driven member's rotation (the screw node at ``drive.end``, or the nut body), and for a
    driven nut the lock that holds the screw's rotation at ``drive.end``."""
    motor = layout.motor_index
    end_node = 0 if drive.end == "left" else layout.torsion_nodes - 1
    screw_end = layout.torsion_slice.start + end_node
    driven = screw_end if drive.driven == "screw" else layout.nut_slice.start + 5
    mass[motor, motor] += drive.motor_inertia_kg_m2
    pair = np.array([motor, driven])
    stiffness[np.ix_(pair, pair)] += drive.coupling_stiffness_n_m_per_rad * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if drive.driven == "nut":
        stiffness[screw_end, screw_end] += drive.screw_lock_stiffness_n_m_per_rad


def _torsion_terms(builder: "_Builder", z_m: np.ndarray, normal_z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The screw's rotation columns of the thread springs at ``z_m``: DOF indices (N, 2)
    and weights (N, 2), ``-h_s n_z`` times the linear interpolation of the nodal rotations.

    The helicoid identity (:mod:`mbs_models.drive`): a rotation ``phi`` of a body about
    its own axis changes the approach of a contact on its flank as the axial
    displacement ``-h phi`` does, ``n . (e_z x a) = -h n_z``; the same holds for the
    roller's spin (``h_r``, arm from the roller axis) and the nut's rotation (``h_n``).
    The normals' own circumferential tilt (of relative size tan(lambda) ~ 0.03) is left
    out of the translational and tilt terms, which are today's (docs/actuator.md)."""
    assert builder.leads is not None
    element, xi = builder.mesh.locate(z_m)
    index = builder.layout.torsion_slice.start + element[:, None] + np.arange(2)[None, :]
    weights = np.stack([1.0 - xi, xi], axis=1) * (-builder.leads[0] * normal_z)[:, None]
    return index, weights


def _add_rig_mass(mass: np.ndarray, options: ModelOptions) -> None:
    """The rig's moving mass at the screw end z = 0 (node 0): axially only
    (``rig_coupling = "axial"``), or rigidly with its lateral mass and the rotary
    inertia ``m k^2`` about both transverse axes (``"rigid"``)."""
    m = options.rig_mass_kg
    if options.rig_coupling == "axial":
        mass[2, 2] += m
        return
    inertia = m * options.rig_radius_of_gyration_m**2
    mass[np.arange(5), np.arange(5)] += np.array([m, m, m, inertia, inertia])


def _add_nodal_springs(matrix: np.ndarray, builder: "_Builder", z_m: np.ndarray, k: np.ndarray) -> None:
    """Springs of stiffness k in x, y and z on the screw axis at ``z_m`` (to ground,
    or to the nut body's point on the axis): the study-literal thread springs."""
    index, maps = _screw_point_rows_batch(builder, z_m, np.zeros((z_m.size, 3)))
    nut = builder.nut
    for direction in range(3):
        g = maps[:, direction, :]
        if nut is None:
            _scatter_springs(matrix, index, g, k)
            continue
        block = np.arange(builder.layout.nut_block.start, builder.layout.nut_block.stop)
        g_nut = np.stack([nut.point_rows(np.array([0.0, 0.0, z]))[direction] for z in z_m])
        _scatter_springs(
            matrix,
            np.concatenate([index, np.broadcast_to(block, (z_m.size, block.size))], axis=1),
            np.concatenate([g, -g_nut], axis=1),
            k,
        )


def _screw_point_rows_batch(builder: "_Builder", z_m: np.ndarray, arms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DOF indices (N, 10) and 3 x 10 maps (N, 3, 10) of screw points at ``z_m`` with arms."""
    mesh = builder.mesh
    element, xi = mesh.locate(z_m)
    interp = {}
    maps = np.empty((z_m.size, 3, 10))
    for k, (e, x) in enumerate(zip(element, xi)):
        key = (int(e), float(x))
        if key not in interp:
            interp[key] = interpolation_matrix(x, mesh.element_lengths_m[e], builder.section, builder.options.beam_theory)
        maps[k] = _point_rows(np.array([arms[k, 0], arms[k, 1], 0.0])) @ interp[key]
    index = DOF_PER_NODE * element[:, None] + np.arange(10)[None, :]
    return index, maps


def _scatter_springs(matrix: np.ndarray, index: np.ndarray, g: np.ndarray, k: np.ndarray) -> None:
    """``matrix += sum_c k_c g_c g_c^T`` for springs with DOF ``index[c]`` and weights ``g[c]``."""
    values = k[:, None, None] * g[:, :, None] * g[:, None, :]
    rows = np.broadcast_to(index[:, :, None], values.shape)
    cols = np.broadcast_to(index[:, None, :], values.shape)
    np.add.at(matrix, (rows.ravel(), cols.ravel()), values.ravel())


def _add_contact_springs(
    stiffness: np.ndarray,
    builder: "_Builder",
    contacts: ContactSet,
    design: PRSADesign,
    coefficients: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> None:
    """Thread-contact springs ``k g g^T`` (study form: series spring to ground).

    ``coefficients = (series, screw side, nut side)`` per contact replace the
    tangent stiffnesses (used to assemble the contact damping ``c g g^T``).
    """
    series_k, screw_k, nut_k = coefficients or (
        contacts.series_tangent_n_per_m,
        contacts.screw_tangent_n_per_m,
        contacts.nut_tangent_n_per_m,
    )
    layout = builder.layout
    n = contacts.normals
    index, maps = _screw_point_rows_batch(builder, contacts.z_m, contacts.screw_points_m)
    g_screw = np.einsum("ci,cij->cj", n, maps)
    if builder.leads is not None:  # the screw's rotation through its lead
        t_index, t_weights = _torsion_terms(builder, contacts.z_m, n[:, 2])
        index = np.concatenate([index, t_index], axis=1)
        g_screw = np.concatenate([g_screw, t_weights], axis=1)
    nut = builder.nut
    if nut is not None:
        nut_index = np.broadcast_to(np.arange(layout.nut_block.start, layout.nut_block.stop), (contacts.count, layout.nut_block.stop - layout.nut_block.start))
        g_nut = np.stack([n[c] @ nut.point_rows(contacts.nut_points_m[c]) for c in range(contacts.count)])
        if builder.leads is not None:  # the nut's rotation through its lead (arm and normal in one axial plane: 0 before)
            g_nut[:, 5] += -builder.leads[2] * n[:, 2]
    if builder.options.form == "study":
        if nut is None:
            _scatter_springs(stiffness, index, g_screw, series_k)
        else:
            _scatter_springs(
                stiffness, np.concatenate([index, nut_index], axis=1), np.concatenate([g_screw, -g_nut], axis=1), series_k
            )
        return
    centres = contacts.roller_centres_m[contacts.roller_index]
    roller_index = layout.screw_dofs + 6 * contacts.roller_index[:, None] + np.arange(6)[None, :]
    arm_p = contacts.screw_points_m - centres
    arm_q = contacts.nut_points_m - centres
    g_roller_p = np.concatenate([n, np.cross(arm_p, n)], axis=1)  # n . (u + theta x a) = n.u + theta.(a x n)
    g_roller_q = np.concatenate([n, np.cross(arm_q, n)], axis=1)
    if builder.leads is not None:  # the roller's spin through its lead (0 before: arm and normal in one axial plane)
        g_roller_p[:, 5] += -builder.leads[1] * n[:, 2]
        g_roller_q[:, 5] += -builder.leads[1] * n[:, 2]
    if builder.bars is not None:  # the roller's axial stretch at the contact's thread node
        bar_index, bar_weight = roller_bar_columns(layout, builder.bars, contacts.roller_index)
        roller_index = np.concatenate([roller_index, bar_index[:, None]], axis=1)
        g_roller_p = np.concatenate([g_roller_p, (bar_weight * n[:, 2])[:, None]], axis=1)
        g_roller_q = np.concatenate([g_roller_q, (bar_weight * n[:, 2])[:, None]], axis=1)
    _scatter_springs(
        stiffness,
        np.concatenate([index, roller_index], axis=1),
        np.concatenate([g_screw, -g_roller_p], axis=1),
        screw_k,
    )
    if nut is not None:
        _scatter_springs(
            stiffness,
            np.concatenate([roller_index, nut_index], axis=1),
            np.concatenate([g_roller_q, -g_nut], axis=1),
            nut_k,
        )
    else:
        _scatter_springs(stiffness, roller_index, g_roller_q, nut_k)


def _carrier_springs(theta: float, beta: float, options: ModelOptions) -> list[tuple[np.ndarray, float]]:
    """Springs of the planetary frame and ring gear on one roller (6-DOF g vectors).

    The threads of one flank give a roller stiffness only along the contact
    normal n and in tilt about the tangential axis e_t.  The carrier holds the
    four remaining directions: translation along e_t (orbit) and along the flank
    direction ``d = -sin(b) e_r + cos(b) e_z``, rotation about e_r and about the
    roller axis.  With opposed flanks the threads also hold d (the two normals
    span the axial plane), so the carrier holds only the other three.
    """
    e_r = np.array([math.cos(theta), math.sin(theta), 0.0])
    e_t = np.array([-math.sin(theta), math.cos(theta), 0.0])
    e_z = np.array([0.0, 0.0, 1.0])
    d = -math.sin(beta) * e_r + math.cos(beta) * e_z
    kt, kr = options.carrier_stiffness_n_per_m, options.carrier_rotational_stiffness_n_m_per_rad
    zero = np.zeros(3)
    springs = [
        (np.concatenate([e_t, zero]), kt),
        (np.concatenate([d, zero]), kt),
        (np.concatenate([zero, e_r]), kr),
        (np.concatenate([zero, e_z]), kr),
    ]
    if options.preload_arrangement == "opposed-flanks":
        del springs[1]
    return springs


# -- eigen-analysis ----------------------------------------------------------------------
#: Labels of the modes of a model with torsion, beside :data:`mbs_models.labels.MODE_NAMES`.
TORSION_MODE_NAMES = ("axial-torsional", "torsional")
#: A mode is ``axial-torsional`` when the rotations (screw torsion and motor) and the axial
#: motion (screw and nut) each hold at least this share of its kinetic energy.
AXIAL_TORSIONAL_SHARE = 0.1


def torsion_label(energy: dict[str, float], torsional_strain_share: float = 1.0) -> str | None:
    """``axial-torsional``, ``torsional`` or None (the usual labeller decides) for a mode
    of a model with torsion.

    From the kinetic-energy shares: when rotation (``torsion`` + ``motor``) or axial
    motion (``axial`` + ``nut``) outweighs the lateral and roller groups, the mode is
    ``axial-torsional`` if each holds at least :data:`AXIAL_TORSIONAL_SHARE`; a mode of
    mostly rotation is ``torsional`` when at least half its strain energy is in the
    screw's torsion and the drive's springs (``torsional_strain_share``), else
    ``axial-torsional``: the rotation strains the threads and the axial path through
    the lead (the motor inertia reflected on the thread stiffness)."""
    rotation = float(energy["torsion"] + energy.get("motor", 0.0))
    axial = float(energy["axial"] + energy["nut"])
    rest = max(float(energy["lateral"] + energy["rotation"]), float(energy["rollers"]))
    if max(rotation, axial) <= rest:
        return None
    if min(rotation, axial) >= AXIAL_TORSIONAL_SHARE:
        return "axial-torsional"
    if rotation > axial:
        return "torsional" if torsional_strain_share >= 0.5 else "axial-torsional"
    return None


def _torsional_strain_share(model: LinearModel, shape: np.ndarray) -> float:
    """Share of a mode's strain energy in the screw's torsion and the drive's coupling
    and screw lock."""
    total = float(shape @ model.stiffness @ shape)
    if total <= 0.0:
        return 1.0
    t = model.layout.torsion_slice
    part = float(shape[t] @ model.beam_stiffness[t, t] @ shape[t])
    drive = model.options.drive
    motor = model.layout.motor_index
    if drive is not None and motor is not None:
        end = t.start + (0 if drive.end == "left" else model.layout.torsion_nodes - 1)
        driven = end if drive.driven == "screw" else model.layout.nut_slice.start + 5
        part += drive.coupling_stiffness_n_m_per_rad * (shape[motor] - shape[driven]) ** 2
        if drive.driven == "nut":
            part += drive.screw_lock_stiffness_n_m_per_rad * shape[end] ** 2
    return part / total


@dataclass(frozen=True, eq=False)
class ModalResult:
    """Lowest modes of a linear model.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (N,)
        Natural frequencies; rigid-body modes are 0.
    shapes : ndarray, shape (ndof_full, N)
        Mass-normalised mode shapes on the full DOF vector (0 on fixed DOF).
    labels : list of str
    energy : dict of ndarray
        Kinetic-energy fractions per mode: ``lateral``, ``axial``, ``rotation``
        (screw bending rotations), ``rollers``, ``nut``.
    rigid_body_limit_hz : float
        The round-off level of this model's eigenvalues
        (:func:`mbs_models.labels.rigid_body_limit_hz`): rigid-body modes (frequency 0)
        lie below it, but not every mode below it is one (:attr:`rigid_body_count`).
    rigid_body_count : int or None
        Rigid motions the model's supports and contacts leave free
        (:func:`mbs_models.rigid_motions.zero_stiffness_motion_count`): at most this
        many of the lowest modes are rigid-body modes (:func:`mbs_models.labels.rigid_body_modes`).
    """

    model: LinearModel
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    labels: list[str]
    energy: dict[str, np.ndarray]
    rigid_body_limit_hz: float = RIGID_BODY_LIMIT_HZ
    rigid_body_count: int | None = None

    @property
    def elastic(self) -> np.ndarray:
        """Indices of the modes that are not rigid-body modes."""
        return np.flatnonzero(np.array([label != "rigid-body" for label in self.labels], dtype=bool))

    def first_of(self, label_start: str) -> int | None:
        """Index of the lowest mode whose label starts with ``label_start``."""
        for i, label in enumerate(self.labels):
            if label.startswith(label_start):
                return i
        return None

    def to_dict(self) -> dict[str, Any]:
        return {
            "frequencies_hz": [float(f) for f in self.frequencies_hz],
            "labels": list(self.labels),
        }


def solve_modes(model: LinearModel, count: int = 12) -> ModalResult:
    """Lowest ``count`` modes of ``model`` (``scipy.linalg.eigh``, subset driver)."""
    m_red, k_red = model.reduced()
    count = int(min(max(count, 1), model.dof_count))
    # one BLAS thread: for a few hundred DOF, threading costs more than it gains
    with threadpoolctl.threadpool_limits(1):
        eigenvalues, vectors = scipy.linalg.eigh(
            k_red, m_red, subset_by_index=[0, count - 1], driver="gvx", check_finite=False
        )
    limit_hz = rigid_body_limit_hz(np.diag(k_red), np.diag(m_red))
    limit = (2.0 * math.pi * limit_hz) ** 2
    if not np.all(np.isfinite(eigenvalues)):
        raise RuntimeError("the eigen-solver returned non-finite eigenvalues: the model's matrices are not finite")
    if np.any(eigenvalues < -limit):
        raise RuntimeError(f"negative eigenvalue {eigenvalues.min():.3g}: the stiffness matrix is not positive semi-definite")
    rigid_count = zero_stiffness_motion_count(model)
    eigenvalues, vectors = refine_low_modes(k_red, m_red, eigenvalues, vectors, rigid_count, limit)
    rigid = rigid_body_modes(eigenvalues, rigid_count, limit_hz)
    eigenvalues = np.where(rigid, 0.0, np.maximum(eigenvalues, 0.0))
    freqs = np.sqrt(eigenvalues) / (2.0 * math.pi)
    shapes = np.zeros((model.layout.total, count))
    shapes[model.free] = vectors
    energy = _energy_fractions(model, shapes)
    labels = [_label(model, shapes[:, i], freqs[i], {k: v[i] for k, v in energy.items()}, limit_hz, bool(rigid[i]))
              for i in range(count)]
    return ModalResult(model, freqs, shapes, labels, energy, limit_hz, rigid_count)


#: Elastic modes with ``omega^2`` below this multiple of the round-off level
#: ``(2 pi rigid_body_limit_hz)^2`` are refined (:func:`refine_low_modes`).
REFINE_FACTOR = 100.0
#: Inverse subspace iterations of :func:`refine_low_modes` at most, and their goal
#: (relative change of the refined eigenvalues).
REFINE_ITERATIONS = 50
REFINE_TOLERANCE = 1e-12
#: Eigenvalues of the Ritz subspace's mass matrix below this fraction of its largest are
#: dependent directions, left out (:func:`refine_low_modes`).
RITZ_RANK_TOLERANCE = 1e-13


def refine_low_modes(
    stiffness: np.ndarray,
    mass: np.ndarray,
    eigenvalues: np.ndarray,
    vectors: np.ndarray,
    rigid_count: int,
    roundoff_rad2_per_s2: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The (ascending) eigen-pairs of ``K phi = omega^2 M phi`` with the elastic ones near
    the round-off level recomputed accurately; the others unchanged.

    ``scipy.linalg.eigh`` resolves an eigenvalue only to ``~ eps lambda_max`` (the round-off
    level, :func:`mbs_models.labels.rigid_body_limit_hz`): the study mesh's 0.4 mm thread
    elements put ``lambda_max`` at 2e15 rad^2/s^2, so a 10 m screw's swing pair
    (``omega^2 = 0.86``) came out anywhere between 0.13 and 0.17 Hz.  Shift-invert subspace
    iteration (Bathe, *Finite Element Procedures*, sec. 11.6) on ``K + sigma M``
    (``sigma`` = the round-off level, positive definite with rigid-body modes too) with
    the Ritz matrices ``Y^T (K + sigma M) Y = Y^T M X`` (``Y = (K + sigma M)^-1 M X``) never
    multiplies by ``K``: the low eigenvalues come out to a relative accuracy set by
    ``sigma`` and the back-substitution, not by ``lambda_max`` (the 10 m screw: 0.147593 Hz,
    the same as a coarse zone mesh, whose round-off level is 0.02 Hz).  Applied to the
    modes above the ``rigid_count`` rigid-body modes with ``omega^2 < REFINE_FACTOR`` times
    the round-off level (none for the study's designs: their numbers stay bit for bit);
    the subspace is the solver's vectors up to eight above them plus four seeded random ones.
    """
    values = np.asarray(eigenvalues, dtype=float)
    index = np.arange(values.size)
    low = np.flatnonzero((index >= rigid_count) & (values < REFINE_FACTOR * roundoff_rad2_per_s2))
    if low.size == 0 or roundoff_rad2_per_s2 <= 0.0:
        return eigenvalues, vectors
    sigma = roundoff_rad2_per_s2
    try:
        factor = scipy.linalg.cho_factor(stiffness + sigma * mass, check_finite=False)
    except np.linalg.LinAlgError:  # not positive definite after the shift: leave the solver's pairs
        return eigenvalues, vectors
    n = stiffness.shape[0]
    span = min(vectors.shape[1], int(low.max()) + 9)  # the refined modes and a few above them
    extra = np.random.default_rng(0).standard_normal((n, max(0, min(4, n - span))))
    x = np.hstack([vectors[:, :span], extra])
    previous = None
    for _ in range(REFINE_ITERATIONS):
        y = scipy.linalg.cho_solve(factor, mass @ x, check_finite=False)
        a = y.T @ (mass @ y)
        b = y.T @ (mass @ x)
        # a subspace that has become (nearly) dependent makes ``a`` singular: solve the
        # Ritz problem in the span of ``a``'s well-conditioned eigenvectors
        # (``y -> y W``: ``a -> W^T a W``, ``b -> W^T b W``), which is the same subspace
        a_values, a_vectors = scipy.linalg.eigh(0.5 * (a + a.T))
        keep = a_values > RITZ_RANK_TOLERANCE * a_values.max()
        w = a_vectors[:, keep] / np.sqrt(a_values[keep])
        ritz_small, v_small = scipy.linalg.eigh(w.T @ (0.5 * (b + b.T)) @ w)
        if ritz_small.size <= int(low.max()):
            return eigenvalues, vectors  # the subspace lost the modes to refine: keep the solver's pairs
        ritz, v = ritz_small, w @ v_small
        x = y @ v
        x = x / np.sqrt(np.sum(x * (mass @ x), axis=0))
        current = ritz[low]
        if previous is not None and np.all(np.abs(current - previous) <= REFINE_TOLERANCE * np.abs(current)):
            break
        previous = current
    values = values.copy()
    refined = np.array(vectors, dtype=float, copy=True)
    values[low] = ritz[low] - sigma
    refined[:, low] = x[:, low]
    return values, refined


def _energy_fractions(model: LinearModel, shapes: np.ndarray) -> dict[str, np.ndarray]:
    ms = model.mass @ shapes
    per_dof = shapes * ms  # phi_i (M phi)_i: sums to phi^T M phi = 1
    screw = model.layout.screw_dofs
    node = np.arange(screw) % DOF_PER_NODE
    out = {
        "lateral": per_dof[:screw][node < 2].sum(axis=0),
        "axial": per_dof[:screw][node == 2].sum(axis=0),
        "rotation": per_dof[:screw][node > 2].sum(axis=0),
        "rollers": per_dof[screw : screw + 6 * model.layout.rollers].sum(axis=0)
        + per_dof[model.layout.roller_bars_block].sum(axis=0),
        "nut": per_dof[model.layout.nut_block].sum(axis=0) if model.layout.rigid_nut else np.zeros(shapes.shape[1]),
    }
    if model.layout.torsion_nodes:  # only models with torsion have these groups
        out["torsion"] = per_dof[model.layout.torsion_slice].sum(axis=0)
        motor = model.layout.motor_index
        out["motor"] = per_dof[motor] if motor is not None else np.zeros(shapes.shape[1])
    total = sum(out.values())
    return {k: v / np.where(np.abs(total) > 0, total, 1.0) for k, v in out.items()}


def _label(model: LinearModel, shape: np.ndarray, freq: float, energy: dict[str, float],
           rigid_limit_hz: float = RIGID_BODY_LIMIT_HZ, rigid: bool | None = None) -> str:
    """Mode label (:func:`mbs_models.labels.mode_label`) from the energy split and the shape;
    with torsion also ``torsional`` and ``axial-torsional`` (:func:`torsion_label`)."""
    if rigid is None:
        rigid = freq < rigid_limit_hz
    if "torsion" in energy and not rigid:
        special = torsion_label(energy, _torsional_strain_share(model, shape))
        if special is not None:
            return special
    nodes = model.layout.screw_nodes
    w = shape[: DOF_PER_NODE * nodes].reshape(nodes, DOF_PER_NODE)[:, :2]
    ux = np.arange(nodes) * DOF_PER_NODE
    node_mass = model.mass[np.ix_(ux, ux)].sum(axis=1)
    groups = {
        "axial": energy["axial"],
        "roller": energy["rollers"],
        "nut": energy["nut"],
        "lateral": energy["lateral"] + energy["rotation"],
    }
    return mode_label(freq, groups, w, node_mass, model.mesh.node_z_m, model.design.nut_centre_m, rigid_limit_hz, rigid)
