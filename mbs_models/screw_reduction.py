"""The screw beam reduced by component-mode synthesis (the reduced Exudyn screw).

The component is the screw alone, as the linear FE model has it (5 DOF per node
``ux, uy, uz, rx, ry``, torsion locked; :mod:`mbs_models.linear`): the beam
elements of ``options.beam_theory`` on ``options.mesh``, the added masses on the
engaged thread positions, the end supports (fixed DOF eliminated, elastic ones
as springs) and the Rayleigh damping ``C = a M_beam + b K_beam``:

    M_s = M_beam + M_added,   K_s = K_beam + K_support,   C_s = a M_beam + b K_beam.

It is reduced with :func:`mbs_models.reduction.modal_reduction`, ``u = T eta``:

* **normal modes**: the lowest ``options.screw_modes`` free-interface modes of
  ``(K_s, M_s)``, including the rigid-body modes (5 for free ends);
* **static correction modes** (residual flexibility; inertia relief for a free
  screw) for

  - the *contact-zone loads*: each of the five section loads (forces along x, y,
    z and moments about x, y) distributed over the contact cross-sections
    ``z_c`` with the Legendre weights ``P_p(s_c)``, ``p = 0 ..``
    :data:`ZONE_LOAD_DEGREE`, ``s`` mapping the zone onto [-1, 1]: every
    distribution of the contact loads whose section load varies along the zone
    as a polynomial of that degree has its static response in the basis
    (a contact force at a flank point is a section force and moment);
  - unit forces along x, y, z at the given points (the force point and the
    sensor), whose static response is then exact.

The basis is M-orthonormal and diagonalises K (``T^T M_s T = I``,
``T^T K_s T = diag(omega^2)``); ``T^T C_s T`` is not diagonal (the added masses
are not in ``M_beam``).  The contacts see the screw through its point map
``u(p) = N(z) T eta`` (the element's own shape functions, :meth:`ReducedScrew.point_map`),
so the contact kinematics are those of the linear model with ``u`` restricted to
the basis.

What the reduction drops: the beam's geometric nonlinearity (the full Exudyn
model's geometrically exact elements; its rotations here are ~1e-5 rad) and the
part of the beam's response outside the basis (modes above the kept ones that
the contact and point loads do not excite statically); docs/exudyn.md and
docs/performance.md give the measured errors.

**Torsion** (``options.has_torsion``: ``torsion`` or a ``drive``): the screw's
rotations about its axis (one per node, :func:`mbs_models.beam.torsion_element_matrices`,
uncoupled from the five DOF above in the beam) are reduced on their own and appended:
``eta = [eta_b, eta_t]``, ``phi = T_t eta_t`` (:attr:`ReducedScrew.torsion_basis`) with the
lowest :data:`TORSION_MODES` free-interface torsion modes (the rigid rotation first) and
static correction modes for the contact-zone torques (Legendre weights as above) and a
unit torque at either end node (the motor coupling or the screw lock), so the static
twist under any of those loads is exact.  The torsion block has no added mass (the added
masses sit on the axis) and the Rayleigh damping ``a M_t + b K_t`` of the linear model.
Without torsion nothing here changes (``torsion_basis`` is None).

References: Craig & Bampton (1968), AIAA J. 6:1313; Craig & Kurdila (2006),
*Fundamentals of Structural Dynamics*, 2nd ed., ch. 14 (residual flexibility,
inertia relief).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg
from numpy.polynomial import legendre

from .beam import DOF_PER_NODE, BeamSection, BeamTheory, interpolation_matrix
from .checks import check_integer
from .linear import LinearModel, _point_rows, build_linear_model
from .mesh import ScrewMesh
from .options import ModelOptions
from .parameters import PRSADesign
from .reduction import Reduction, modal_reduction

#: Highest Legendre degree of the contact-zone load distributions that get static
#: correction modes (docs/performance.md: degree 2 keeps the contact approaches of
#: the reduced model within 1e-5 of the full beam's in the forced responses).
ZONE_LOAD_DEGREE = 2
#: Normal torsion modes kept in the reduced screw with torsion (the rigid rotation and
#: the two lowest elastic ones; the static twists are exact through the correction modes).
TORSION_MODES = 3


@dataclass(frozen=True, eq=False)
class ReducedScrew:
    """The reduced screw: basis, reduced matrices and point maps.

    Attributes
    ----------
    mesh : ScrewMesh
    section : BeamSection
    beam_theory : str
        Element of the reduced beam (its shape functions also interpolate the point maps).
    basis : ndarray, shape (5 nodes, R)
        ``T``: screw node DOF ``[ux, uy, uz, rx, ry]`` (mesh order) ``= T eta``
        (zero rows on the DOF fixed by the supports).
    mass, stiffness, damping : ndarray, shape (R, R)
        ``T^T M_s T`` (= I), ``T^T K_s T`` (diagonal), ``T^T C_s T``.
    dof_mass : ndarray, shape (5 nodes, 5 nodes)
        ``M_s`` on all screw DOF (the kinetic-energy split of mode labels).
    normal_modes, static_modes : int
        Kept normal modes (``options.screw_modes``) and independent static
        correction modes (``R = normal_modes + static_modes``).
    frequencies_hz : ndarray, shape (R,)
        Natural frequencies of the reduced screw alone (0 for rigid-body modes).
    load_points_z_m : tuple of float
        Points whose unit forces have static correction modes.
    """

    mesh: ScrewMesh
    section: BeamSection
    beam_theory: BeamTheory
    basis: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    dof_mass: np.ndarray
    normal_modes: int
    static_modes: int
    frequencies_hz: np.ndarray
    load_points_z_m: tuple[float, ...]
    #: ``T_t`` (nodes, R): the screw's rotation about its axis at every node from ``eta``
    #: (zero columns on the bending coordinates); None without torsion
    torsion_basis: np.ndarray | None = None

    @property
    def size(self) -> int:
        """Number of reduced coordinates R."""
        return int(self.basis.shape[1])

    @property
    def torsion_size(self) -> int:
        """Reduced coordinates of the torsion (the last ones of ``eta``; 0 without torsion)."""
        if self.torsion_basis is None:
            return 0
        return int(np.count_nonzero(np.any(self.torsion_basis != 0.0, axis=0)))

    def torsion_map(self, z_m: float) -> np.ndarray:
        """(R,): the rotation about the axis [rad] of the cross-section at ``z_m`` from
        ``eta`` (linear interpolation of the nodal rotations, the linear model's)."""
        if self.torsion_basis is None:
            raise ValueError("this reduced screw has no torsion (ModelOptions.torsion = False, drive = None)")
        element, xi = self.mesh.locate(float(z_m))
        e, x = int(element[0]), float(xi[0])
        return (1.0 - x) * self.torsion_basis[e] + x * self.torsion_basis[e + 1]

    def node_rotations_rad(self, eta: np.ndarray) -> np.ndarray:
        """(nodes,): the rotation about the axis of every mesh node from ``eta``."""
        if self.torsion_basis is None:
            raise ValueError("this reduced screw has no torsion (ModelOptions.torsion = False, drive = None)")
        return self.torsion_basis @ np.asarray(eta, dtype=float)

    def section_map(self, z_m: float) -> np.ndarray:
        """(5, R): ``[ux, uy, uz, rx, ry]`` of the cross-section at axial ``z_m`` from ``eta``."""
        element, xi = self.mesh.locate(float(z_m))
        e = int(element[0])
        interp = interpolation_matrix(float(xi[0]), float(self.mesh.element_lengths_m[e]), self.section, self.beam_theory)
        return interp @ self.basis[DOF_PER_NODE * e : DOF_PER_NODE * (e + 2)]

    def point_map(self, z_m: float, offset_m: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """(3, R): displacement ``u + theta x a`` of the screw point at axial ``z_m`` and
        cross-section offset ``a = (x, y, 0)`` from ``eta`` (rigid cross-sections)."""
        arm = np.array([float(offset_m[0]), float(offset_m[1]), 0.0])
        return _point_rows(arm) @ self.section_map(z_m)

    def node_displacements(self, eta: np.ndarray) -> np.ndarray:
        """(nodes, 5): ``[ux, uy, uz, rx, ry]`` of every mesh node from ``eta`` (R,)."""
        return (self.basis @ np.asarray(eta, dtype=float)).reshape(-1, DOF_PER_NODE)


def _screw_matrices(model: LinearModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M_s, K_s, C_s, free screw DOF) of the screw block of a linear model."""
    options = model.options
    n = model.layout.screw_dofs
    screw = slice(0, n)
    mass = model.mass[screw, screw].copy()  # beam + added masses (bodies are other blocks)
    stiffness = model.beam_stiffness[screw, screw].copy()
    for node, support in ((0, options.left_end), (model.mesh.node_count - 1, options.right_end)):
        for d, k in enumerate(support.dof_stiffnesses):
            stiffness[DOF_PER_NODE * node + d, DOF_PER_NODE * node + d] += k
    spec = options.damping
    damping = spec.rayleigh_mass_per_s * model.beam_mass[screw, screw] + spec.rayleigh_stiffness_s * model.beam_stiffness[screw, screw]
    free = model.free[model.free < n]
    return mass, stiffness, damping, free


def zone_load_shapes(model: LinearModel, z_m: np.ndarray, degree: int = ZONE_LOAD_DEGREE) -> np.ndarray:
    """(5 nodes, 5 (degree + 1)): the five section loads distributed over the
    cross-sections ``z_m`` with Legendre weights ``P_p(s)``, ``p = 0 .. degree``
    (``s`` maps ``[min z, max z]`` onto [-1, 1]; one position: degree 0 only)."""
    z = np.unique(np.asarray(z_m, dtype=float))
    span = float(z.max() - z.min()) if z.size else 0.0
    degree = degree if z.size > degree else z.size - 1
    s = (2.0 * z - z.max() - z.min()) / span if span > 0.0 else np.zeros(z.size)
    maps = np.stack([_section_rows(model, float(zi)) for zi in z])  # (Z, 5, ndof)
    shapes = []
    for p in range(max(degree, 0) + 1):
        weight = legendre.legval(s, np.eye(p + 1)[p])
        for k in range(DOF_PER_NODE):
            shapes.append(weight @ maps[:, k, :])
    return np.array(shapes).T


def _section_rows(model: LinearModel, z_m: float) -> np.ndarray:
    """(5, screw DOF): the section DOF at ``z_m`` from the screw node DOF (its transpose
    maps a section load to nodal loads)."""
    mesh = model.mesh
    element, xi = mesh.locate(z_m)
    e = int(element[0])
    out = np.zeros((DOF_PER_NODE, model.layout.screw_dofs))
    out[:, DOF_PER_NODE * e : DOF_PER_NODE * (e + 2)] = interpolation_matrix(
        float(xi[0]), float(mesh.element_lengths_m[e]), model.section, model.options.beam_theory
    )
    return out


def reduce_screw(
    design: PRSADesign,
    options: ModelOptions,
    load_points_z_m: Sequence[float] = (),
    zone_degree: int = ZONE_LOAD_DEGREE,
) -> ReducedScrew:
    """Reduce the screw of ``design`` modelled with ``options`` (module docstring).

    Parameters
    ----------
    design : PRSADesign
    options : ModelOptions
        ``screw_modes`` normal modes; the beam of ``beam_theory`` on ``mesh``, the
        supports, added masses and damping as the linear model (any ``form``).
    load_points_z_m : sequence of float
        Axial positions on the screw axis whose unit forces (x, y, z) get static
        correction modes (the force point and the sensor).
    zone_degree : int
        Highest Legendre degree of the contact-zone load patterns (-1: none; the
        convergence study of docs/performance.md varies it).

    Raises
    ------
    ValueError
        ``options.screw_modes`` outside [5, free screw DOF - 1] or a point outside the screw.
    """
    model = build_linear_model(design, options)
    mass, stiffness, damping, free = _screw_matrices(model)
    modes = check_integer("screw_modes", options.screw_modes, 5, free.size - 1)
    loads = []
    if not options.bare and model.contacts.count and zone_degree >= 0:
        loads.append(zone_load_shapes(model, model.contacts.z_m, zone_degree))
    points = tuple(float(z) for z in load_points_z_m)
    length = float(model.mesh.node_z_m[-1])
    for z in points:
        if not (0.0 <= z <= length and math.isfinite(z)):
            raise ValueError(f"load point z = {z!r} m is out of range; allowed [0, {length:g}] m")
        loads.append(model.point_map(z)[:, : model.layout.screw_dofs].T)
    static = np.hstack(loads)[free] if loads else None
    ix = np.ix_(free, free)
    reduction = modal_reduction(mass[ix], stiffness[ix], modes, static_loads=static, damping=damping[ix])
    basis = np.zeros((model.layout.screw_dofs, reduction.size))
    basis[free] = reduction.basis
    reduced_mass, reduced_stiffness, reduced_damping = reduction.mass, reduction.stiffness, reduction.damping
    frequencies, torsion_basis = reduction.frequencies_hz, None
    if model.layout.torsion_nodes:
        torsion = _reduce_torsion(model, zone_degree)
        r_b, r_t = reduction.size, torsion.size
        basis = np.hstack([basis, np.zeros((basis.shape[0], r_t))])
        torsion_basis = np.hstack([np.zeros((model.layout.torsion_nodes, r_b)), torsion.basis])
        reduced_mass, reduced_stiffness, reduced_damping = (
            scipy.linalg.block_diag(a, b) for a, b in (
                (reduction.mass, torsion.mass), (reduction.stiffness, torsion.stiffness),
                (reduction.damping, torsion.damping),
            )
        )
        frequencies = np.concatenate([reduction.frequencies_hz, torsion.frequencies_hz])
    return ReducedScrew(
        mesh=model.mesh,
        section=model.section,
        beam_theory=options.beam_theory,
        basis=basis,
        mass=reduced_mass,
        stiffness=reduced_stiffness,
        damping=reduced_damping,
        dof_mass=mass,
        normal_modes=reduction.normal_modes,
        static_modes=reduction.static_modes,
        frequencies_hz=frequencies,
        load_points_z_m=points,
        torsion_basis=torsion_basis,
    )


def _reduce_torsion(model: LinearModel, zone_degree: int = ZONE_LOAD_DEGREE) -> Reduction:
    """The torsion block of the screw (module docstring): :data:`TORSION_MODES` normal
    modes plus the static twists of the contact-zone torques (Legendre weights on the
    linear interpolation of the nodal rotations) and of a unit torque at either end."""
    t = model.layout.torsion_slice
    nodes = model.layout.torsion_nodes
    mass, stiffness = model.beam_mass[t, t], model.beam_stiffness[t, t]
    spec = model.options.damping
    damping = spec.rayleigh_mass_per_s * mass + spec.rayleigh_stiffness_s * stiffness
    loads = [np.eye(nodes)[:, [0, nodes - 1]]]
    if not model.options.bare and model.contacts.count and zone_degree >= 0:
        z = np.unique(model.contacts.z_m)
        degree = min(zone_degree, z.size - 1)
        span = float(z.max() - z.min())
        s = (2.0 * z - z.max() - z.min()) / span if span > 0.0 else np.zeros(z.size)
        element, xi = model.mesh.locate(z)
        spread = np.zeros((z.size, nodes))  # row c: the interpolation weights of section z_c
        np.add.at(spread, (np.arange(z.size), element), 1.0 - xi)
        np.add.at(spread, (np.arange(z.size), element + 1), xi)
        for p in range(max(degree, 0) + 1):
            loads.append((legendre.legval(s, np.eye(p + 1)[p]) @ spread)[:, None])
    modes = min(TORSION_MODES, nodes - 1)
    return modal_reduction(mass, stiffness, modes, static_loads=np.hstack(loads), damping=damping)
