"""The screw as Exudyn beam elements: section, nodes, elements, supports, damping and added masses."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..beam import BeamSection, beam_element_matrices
from ..linear import default_added_mass_kg
from ..mesh import ScrewMesh
from ..options import EndSupport, ModelOptions
from ..parameters import PRSADesign
from .context import _Context, _lock
from .points import _Parts
from .system import SCREW_REFERENCE_ROTATION, _eii, _exu


def _screw_section(design: PRSADesign, options: ModelOptions) -> tuple[Any, BeamSection]:
    """(``exudyn.BeamSection``, :class:`BeamSection`) of the screw; the Exudyn
    section acts on (axial, two shear, torsion, two bending) strains in the
    element frame."""
    exu = _exu()
    section = BeamSection(design.screw_radius_m, design.screw_material)
    mat = design.screw_material
    e, g, rho = mat.youngs_modulus_pa, mat.shear_modulus_pa, mat.density_kg_per_m3
    area, inertia = section.area_m2, section.second_moment_m4
    polar = 2.0 * inertia
    kappa_ga = section.shear_stiffness_n
    stiffness = np.diag([e * area, kappa_ga, kappa_ga, g * polar, e * inertia, e * inertia])
    s = exu.BeamSection()
    s.stiffnessMatrix = stiffness
    s.inertia = rho * np.diag([polar, inertia, inertia])
    s.massPerLength = rho * area
    return s, section

def _add_support(mbs: Any, parts: _Parts, ground_coordinate: int, node: int, support: EndSupport) -> None:
    """Screw end support: coordinates (ux, uy, uz, rx, ry) = Exudyn (0, 1, 2, 3, 5)."""
    eii = _eii()
    coordinate_of = (0, 1, 2, 3, 5)
    for dof in support.fixed_dofs:
        _lock(mbs, parts, ground_coordinate, node, coordinate_of[dof])
    if support.kind == "elastic":
        for dof, k in enumerate(support.dof_stiffnesses):
            if k > 0.0:
                marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate_of[dof]))
                mbs.AddObject(
                    eii.ObjectConnectorCoordinateSpringDamper(
                        markerNumbers=[ground_coordinate, marker],
                        stiffness=float(k),
                        visualization=eii.VObjectConnectorCoordinateSpringDamper(show=False),
                    )
                )


def _exudyn_element_matrices(length_m: float, section: BeamSection) -> tuple[np.ndarray, np.ndarray]:
    """(K, M) of one linearised Exudyn beam element on its 12 node coordinates
    ``(x, y, z, theta0, theta1, theta2) x 2``: the ``"exudyn-linear"`` element of
    :mod:`mbs_models.beam` mapped by ``rx = theta0``, ``ry = -theta2``, plus the
    torsion ``theta1`` (``G I_p / L`` and the consistent ``rho I_p``)."""
    k10, m10 = beam_element_matrices(length_m, section, "exudyn-linear")
    pick = np.array([0, 1, 2, 3, 5, 6, 7, 8, 9, 11])
    sign = np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0])
    k, m = np.zeros((12, 12)), np.zeros((12, 12))
    k[np.ix_(pick, pick)] = k10 * np.outer(sign, sign)
    m[np.ix_(pick, pick)] = m10 * np.outer(sign, sign)
    polar = 2.0 * section.second_moment_m4
    torsion = np.ix_([4, 10], [4, 10])
    k[torsion] = section.material.shear_modulus_pa * polar / length_m * np.array([[1.0, -1.0], [-1.0, 1.0]])
    m[torsion] = section.material.density_kg_per_m3 * polar * length_m / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return k, m


def _screw_damping_matrix(mesh: ScrewMesh, section: BeamSection, a: float, b: float) -> Any:
    """Rayleigh damping ``a M_beam + b K_beam`` of the screw on the screw nodes'
    coordinates (6 per node, mesh order), sparse: the linearised element
    matrices, constant.  The beam section's own ``dampingMatrix`` has no effect
    on ``ObjectBeamGeometricallyExact`` in exudyn 1.13.6 (checked: free
    vibrations identical, linearised D zero), so it is not used."""
    size = 6 * mesh.node_count
    rows, cols, values = [], [], []
    if a > 0.0 or b > 0.0:
        for e, length in enumerate(mesh.element_lengths_m):
            k, m = _exudyn_element_matrices(float(length), section)
            index = 6 * e + np.arange(12)
            rows.append(np.repeat(index, 12))
            cols.append(np.tile(index, 12))
            values.append((a * m + b * k).ravel())
    return _sparse(rows, cols, values, size)


def _added_mass_matrix(mesh: ScrewMesh, total_kg: float) -> Any:
    """``total_kg`` split uniformly on the engaged thread positions (screw axis),
    on the screw nodes' coordinates (6 per node), sparse: the share on the
    translations of a node when the thread sits on one, else the consistent
    ``m N^T N`` of the linear interpolation on the two element nodes."""
    size = 6 * mesh.node_count
    rows, cols, values = [], [], []
    if total_kg > 0.0:
        share = total_kg / mesh.thread_z_m.size
        for z in mesh.thread_z_m:
            node = mesh.node_at(float(z))
            if node is not None:
                index = 6 * node + np.arange(3)
                rows.append(index)
                cols.append(index)
                values.append(np.full(3, share))
                continue
            element, xi = mesh.locate(float(z))
            e, x = int(element[0]), float(xi[0])
            shape = np.zeros((3, 12))
            shape[:, 0:3] = (1.0 - x) * np.eye(3)
            shape[:, 6:9] = x * np.eye(3)
            index = 6 * e + np.arange(12)
            rows.append(np.repeat(index, 12))
            cols.append(np.tile(index, 12))
            values.append((share * shape.T @ shape).ravel())
    return _sparse(rows, cols, values, size)


def _rig_mass_matrix(mesh: ScrewMesh, options: ModelOptions) -> Any:
    """``options.rig_mass_kg`` at the screw end z = 0 (node 0), on the screw nodes'
    coordinates: axially (``rig_coupling = "axial"``), or on the three translations
    and, as ``m k^2``, on the two bending rotations (coordinates 3 and 5:
    ``rx = theta0``, ``ry = -theta2``) -- the linear model's rig mass."""
    size = 6 * mesh.node_count
    m = 0.0 if options.bare else options.rig_mass_kg
    if m <= 0.0:
        return _sparse([], [], [], size)
    if options.rig_coupling == "axial":
        return _sparse([np.array([2])], [np.array([2])], [np.array([m])], size)
    inertia = m * options.rig_radius_of_gyration_m**2
    index = np.array([0, 1, 2, 3, 5])
    return _sparse([index], [index], [np.array([m, m, m, inertia, inertia])], size)


def _sparse(rows: list[np.ndarray], cols: list[np.ndarray], values: list[np.ndarray], size: int) -> Any:
    """CSR matrix from COO pieces (duplicates summed, explicit zeros removed)."""
    import scipy.sparse

    if not rows:
        return scipy.sparse.csr_matrix((size, size))
    matrix = scipy.sparse.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)
    )
    matrix.eliminate_zeros()
    return matrix


def _add_screw_mass_and_damping(mbs: Any, nodes: Sequence[int], mass: Any, damping: Any) -> int | None:
    """The screw's added masses and Rayleigh damping as ONE sparse
    ``ObjectGenericODE2`` on all screw nodes (constant matrices; one object
    instead of one per element and thread: the mass matrix, which Exudyn
    re-assembles every step because the rigid-body nodes make it configuration
    dependent, and the residual then cost a fraction)."""
    import scipy.sparse

    if mass.nnz == 0 and damping.nnz == 0:
        return None
    exu, eii = _exu(), _eii()

    def container(matrix: Any) -> Any:
        out = exu.MatrixContainer()
        out.SetWithSparseMatrix(matrix, useDenseMatrix=False)
        return out

    size = mass.shape[0]
    return mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=list(nodes),
            massMatrix=container(mass),
            stiffnessMatrix=container(scipy.sparse.csr_matrix((size, size))),
            dampingMatrix=container(damping),
            visualization=eii.VObjectGenericODE2(show=False),
        )
    )

def _add_screw(ctx: _Context, design: PRSADesign, options: ModelOptions) -> None:
    """Beam nodes and elements, torsion locks (unless ``ctx.leads``: torsion is a DOF), end
    supports, screw damping, added masses."""
    eii = _eii()
    mbs, mesh = ctx.mbs, ctx.mesh
    assert mesh is not None
    exu_section, section = _screw_section(design, options)
    ctx.screw_nodes = [
        mbs.AddNode(eii.NodeRigidBodyRxyz(referenceCoordinates=[0.0, 0.0, float(z)] + list(SCREW_REFERENCE_ROTATION)))
        for z in mesh.node_z_m
    ]
    ctx.elements = [
        mbs.AddObject(
            eii.ObjectBeamGeometricallyExact(
                nodeNumbers=[ctx.screw_nodes[e], ctx.screw_nodes[e + 1]],
                length=float(length),
                sectionData=exu_section,
                visualization=eii.VObjectBeamGeometricallyExact(show=False),
            )
        )
        for e, length in enumerate(mesh.element_lengths_m)
    ]
    if ctx.leads is None:  # torsion locked (the linear model without torsion); else coordinate 4 is the twist
        for node in ctx.screw_nodes:
            _lock(mbs, ctx.parts, ctx.ground_coordinate, node, 4)
    _add_support(mbs, ctx.parts, ctx.ground_coordinate, ctx.screw_nodes[0], options.left_end)
    _add_support(mbs, ctx.parts, ctx.ground_coordinate, ctx.screw_nodes[-1], options.right_end)
    spec = options.damping
    damping = _screw_damping_matrix(mesh, section, spec.rayleigh_mass_per_s, spec.rayleigh_stiffness_s)
    added = _added_mass_matrix(mesh, 0.0 if options.bare else default_added_mass_kg(design, options))
    added = (added + _rig_mass_matrix(mesh, options)).tocsr()
    added.eliminate_zeros()
    _add_screw_mass_and_damping(mbs, ctx.screw_nodes, added, damping)
