"""The drive train in the Exudyn model: the motor's rotor, its coupling and the screw lock.

With ``ModelOptions.drive`` (:class:`mbs_models.drive.DriveTrain`) the model gets the
linear model's drive (:func:`mbs_models.linear._add_drive`): the rotor angle as one
extra ODE2 coordinate (a ``NodeGenericODE2`` with the rotor inertia ``J``), the coupling
spring ``k_c (phi_motor - phi_driven)^2 / 2`` to the driven member's rotation about the
axis (the screw's torsion at ``drive.end``, or the nut body's spin), and for a driven
nut the lock ``k_lock phi_screw(end)^2 / 2`` that holds the screw.  All of it is one
``ObjectGenericODE2`` with constant matrices ``M = J e_m e_m^T`` and ``K = sum k g g^T``
on the motor node and the driven nodes (``g`` the rotations' coefficients on the node
coordinates: a beam node's coordinate 4, the reduced screw's torsion row ``T_t``, the
nut's coordinate 5), so its linearisation is exact.

A prescribed motor angle (the driven rotation of :mod:`mbs_models.exudyn.driven`) is a
coordinate constraint on the rotor coordinate with an offset user function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..drive import DriveTrain
from .context import _Context
from .system import _eii, _exu


@dataclass(frozen=True)
class _DriveParts:
    """The motor node and the object holding the rotor inertia and the drive springs."""

    motor_node: int
    generic: int
    #: ``ObjectConnectorCoordinate`` ground -> rotor angle, inactive until a driven rotation
    #: prescribes the angle (:func:`mbs_models.exudyn.driven.driven_rotation`)
    motor_constraint: int


def _rotation_rows(ctx: _Context, node_end: int) -> tuple[int, np.ndarray]:
    """(node, coefficients) of the screw's rotation about the axis at mesh node ``node_end``."""
    if ctx.reduced is not None:
        assert ctx.reduced.torsion_basis is not None
        return int(ctx.screw_nodes[0]), np.asarray(ctx.reduced.torsion_basis[node_end], dtype=float)
    return int(ctx.screw_nodes[node_end]), np.eye(6)[4]


def _add_drive(ctx: _Context, drive: DriveTrain, nut_node: int | None) -> _DriveParts:
    """Motor node, rotor inertia, coupling and (nut drive) screw lock (module docstring)."""
    import scipy.sparse

    exu, eii = _exu(), _eii()
    mbs = ctx.mbs
    motor = mbs.AddNode(
        eii.NodeGenericODE2(
            numberOfODE2Coordinates=1, referenceCoordinates=[0.0], initialCoordinates=[0.0], initialCoordinates_t=[0.0]
        )
    )
    assert ctx.mesh is not None
    end = 0 if drive.end == "left" else ctx.mesh.node_count - 1
    screw_node, screw_row = _rotation_rows(ctx, end)
    springs: list[tuple[list[tuple[int, np.ndarray]], float]] = []
    if drive.driven == "screw":
        springs.append(([(int(motor), np.ones(1)), (screw_node, -screw_row)], drive.coupling_stiffness_n_m_per_rad))
    else:
        if nut_node is None:
            raise ValueError("drive.driven = 'nut' needs the nut as a body; allowed nut: rigid (or supports = 'design')")
        springs.append(([(int(motor), np.ones(1)), (int(nut_node), -np.eye(6)[5])], drive.coupling_stiffness_n_m_per_rad))
        springs.append(([(screw_node, screw_row)], drive.screw_lock_stiffness_n_m_per_rad))
    nodes = sorted({int(node) for terms, _ in springs for node, _ in terms})
    sizes = {node: ctx.reduced.size if ctx.reduced is not None and node == screw_node else (1 if node == int(motor) else 6)
             for node in nodes}
    starts, offset = {}, 0
    for node in nodes:
        starts[node] = offset
        offset += sizes[node]
    size = offset
    stiffness = np.zeros((size, size))
    for terms, k in springs:
        g = np.zeros(size)
        for node, row in terms:
            g[starts[node] : starts[node] + row.size] += row
        stiffness += k * np.outer(g, g)
    mass = np.zeros((size, size))
    mass[starts[int(motor)], starts[int(motor)]] = drive.motor_inertia_kg_m2

    def container(matrix: np.ndarray) -> Any:
        out = exu.MatrixContainer()
        sparse = scipy.sparse.csr_matrix(matrix)
        sparse.eliminate_zeros()
        out.SetWithSparseMatrix(sparse, useDenseMatrix=False)
        return out

    generic = mbs.AddObject(
        eii.ObjectGenericODE2(
            nodeNumbers=nodes,
            massMatrix=container(mass),
            stiffnessMatrix=container(stiffness),
            dampingMatrix=container(np.zeros((size, size))),
            visualization=eii.VObjectGenericODE2(show=False),
        )
    )
    marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=motor, coordinate=0))
    constraint = mbs.AddObject(
        eii.ObjectConnectorCoordinate(
            markerNumbers=[ctx.ground_coordinate, marker],
            activeConnector=False,
            visualization=eii.VObjectConnectorCoordinate(show=False),
        )
    )
    return _DriveParts(int(motor), int(generic), int(constraint))
