"""The zero-stiffness rigid motions of a linear model: the rigid-body count its boundary
conditions imply.

Every zero-stiffness motion of the linear model (``K phi = 0``) is a rigid motion of its
bodies, since the screw beam strains under every other motion: the screw moves as a rigid
beam (three translations, two tilts, and the spin about its axis with torsion), each
roller and the nut as rigid bodies (six each; an elastic nut's bar at rest relative to its
body) and the motor rotor by its angle.  So ``dim null K = dim null (R^T K R)`` with ``R``
the rigid motions the supports admit (:func:`rigid_motions`): a small matrix of the support,
carrier, drive and contact springs alone, independent of the mesh and of the beam's
round-off (:data:`ZERO_STIFFNESS_FRACTION`).  The linear model's modes
(:func:`mbs_models.linear.solve_modes`) take at most that many rigid-body modes
(:func:`mbs_models.labels.rigid_body_modes`); :mod:`mbs_models.contact_set_check` compares
it between contact sets.

The functions read a :class:`mbs_models.linear.LinearModel` (``layout``, ``mesh``, ``free``,
``stiffness``, ``beam_stiffness``) without importing it (the linear model imports them).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from .beam import DOF_PER_NODE

#: A rigid motion has zero stiffness when its eigenvalue of the Jacobi-scaled
#: ``D^-1/2 R^T K R D^-1/2`` (``D`` its diagonal: free of the units and of the bodies'
#: sizes) is below this.  ``R^T K R`` is formed from the springs alone (``K - K_beam``: the
#: beam does not strain on rigid motions, and its round-off there would be ``eps`` times
#: its 0.4 mm thread elements' stiffness).  Measured for the study design: the zero
#: eigenvalues of ``lumped:1`` are at most 6e-16; the screw's helical motion through the
#: nut with torsion (a mechanism the thread leads leave; Table 1's rounded helix angles give
#: it a residual stiffness) 3e-9; the smallest restrained motion 1.4e-3 (the screw's tilt
#: in the roller form; the same for a 10 m screw).
ZERO_STIFFNESS_FRACTION = 1e-6


def rigid_motions(model: Any) -> np.ndarray:
    """Rigid motions of the model's bodies that its fixed supports admit,
    shape (total DOF, r), columns orthonormal on the fixed DOF's complement.

    Screw: translations ``ux, uy, uz`` and tilts ``rx`` (``uy = -z``), ``ry``
    (``ux = z``) of the node DOF ``[ux, uy, uz, rx, ry]`` (``u + theta x (z e_z)``), and
    with torsion its spin; rollers and nut: their six DOF; the motor: its angle.  The
    elastic nut's bar DOF and any other relative coordinate stay 0."""
    layout = model.layout
    total = layout.total
    nodes = layout.screw_nodes
    z = np.asarray(model.mesh.node_z_m, dtype=float)
    columns: list[np.ndarray] = []
    base = DOF_PER_NODE * np.arange(nodes)
    for direction in range(3):
        column = np.zeros(total)
        column[base + direction] = 1.0
        columns.append(column)
    tilt_x = np.zeros(total)
    tilt_x[base + 1] = -z
    tilt_x[base + 3] = 1.0
    tilt_y = np.zeros(total)
    tilt_y[base + 0] = z
    tilt_y[base + 4] = 1.0
    columns += [tilt_x, tilt_y]
    if layout.torsion_nodes:
        spin = np.zeros(total)
        spin[layout.torsion_slice] = 1.0
        columns.append(spin)
    bodies = [layout.roller_slice(i) for i in range(layout.rollers)]
    if layout.rigid_nut:
        bodies.append(layout.nut_slice)
    for body in bodies:
        for k in range(body.start, body.stop):
            column = np.zeros(total)
            column[k] = 1.0
            columns.append(column)
    if layout.motor_index is not None:
        column = np.zeros(total)
        column[layout.motor_index] = 1.0
        columns.append(column)
    basis = np.stack(columns, axis=1)
    fixed = np.setdiff1d(np.arange(total), model.free)
    if fixed.size:
        basis = basis @ scipy.linalg.null_space(basis[fixed])
    return basis


def zero_stiffness_motion_count(model: Any) -> int:
    """Independent rigid motions of ``model`` with zero stiffness (``dim null K``,
    module docstring): the eigenvalues of the Jacobi-scaled rigid-level stiffness below
    ``ZERO_STIFFNESS_FRACTION`` (a rigid coordinate no spring acts on counts as free)."""
    basis = rigid_motions(model)
    if basis.shape[1] == 0:
        return 0
    springs = model.stiffness - model.beam_stiffness  # the beam does not strain on rigid motions
    k_rigid = basis.T @ springs @ basis
    k_rigid = 0.5 * (k_rigid + k_rigid.T)
    diagonal = np.diag(k_rigid)
    scale = np.zeros_like(diagonal)
    np.divide(1.0, np.sqrt(diagonal, where=diagonal > 0.0, out=np.zeros_like(diagonal)), out=scale, where=diagonal > 0.0)
    values = np.linalg.eigvalsh(k_rigid * scale[:, None] * scale[None, :])
    if not np.all(np.isfinite(values)):
        raise RuntimeError("the rigid-level stiffness is not finite: the model's springs are not finite")
    return int(np.count_nonzero(values < ZERO_STIFFNESS_FRACTION))
