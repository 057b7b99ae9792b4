"""Axially elastic rollers in the Exudyn model (``ModelOptions.roller_axial = "elastic"``).

The linear model's rollers of :mod:`mbs_models.roller_bars`, in the same coordinates:

* every roller keeps its ``NodeRigidBodyRxyz`` and ``ObjectRigidBody`` (mass ``m_r`` in all
  three translations, Exudyn's rigid-body mass is a scalar); its axial displacement at bar
  node ``j`` is ``a_j = u_z + b_j``, the relative coordinates ``b`` (every node but the
  reference node, nearest the roller's centre) one ``NodeGenericODE2`` per roller with
  ``nodes - 1`` coordinates;
* one ``ObjectGenericODE2`` per roller on ``[rigid node, bar node]`` with the constant
  matrices ``T^T K_bar T`` and ``T^T M_bar T - m_r e_z e_z^T`` on ``(u_z, b)``
  (:func:`mbs_models.roller_bars.bar_element_matrices`, ``a = T [u_z, b]``): the bar's
  stiffness, and its consistent mass less the axial mass the rigid body already carries, so
  the roller's total mass matrix is the linear model's (``0`` in ``u_z`` on the rigid body
  plus the bar's ``T^T M_bar T``);
* in the vectorized contacts (the gap map of :class:`~.kinematics._End`) the roller point of
  a contact of thread node ``j`` moves by ``e_z b_j`` more (both contacts of the thread, screw
  side and nut side, on that node; nothing at the reference node): its ``rows`` term on the
  bar node, so the contact forces act on ``b`` through ``G^T`` and the analytic Jacobian
  ``G^T diag(dF/d delta) G`` holds the bar's coordinates too.

The preloaded state (:func:`mbs_models.exudyn.contacts._expected_static`): with the sides'
preloads different (the three-body share) every contact's whole approach is its
interference, as ``preload_state = "assembled"`` takes it, and the dead preload is the
share's generalised force ``G^T F0`` on every body: the screw's flank points ``F0_s n``, the
nut's ``-F0_n n``, and each roller's contact points ``(F0_n - F0_s) n`` (through the bar's
rows too).  That is the harmonic balance's static force (docs/harmonic_balance.md): q = 0 is
the equilibrium and every contact carries its side's share force, the bars' prestretch
``K_bar b* = -G_b^T F0`` being measured from (a constant generalised force on the linear
bars).  A rigid-body preload state (the dead preload on the screw alone, the approach reached
by moving the bodies) does not hold the share there, so those sides take the assembled state
whatever ``preload_state`` says, as opposed flanks and torsion do.  With equal sides (the
uniform and two-bar shares) nothing of this changes: the roller loads vanish and the rigid-body
state holds the share with the bars unstretched.

Only the vectorized Hertz contacts carry the bars (the connectors' markers are points of the
rigid bodies, which cannot move with ``b``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..contacts import ContactSet
from ..parameters import PRSADesign
from ..roller_bars import RollerBars, roller_bars
from .context import _Context
from .kinematics import _End
from .system import _eii, _exu

__all__ = ["RollerBarParts", "add_roller_bars"]


@dataclass(frozen=True, eq=False)
class RollerBarParts:
    """The rollers' bars as built: the layout (:class:`mbs_models.roller_bars.RollerBars`),
    each roller's ``NodeGenericODE2`` of relative axial coordinates and its
    ``ObjectGenericODE2`` (bar stiffness and mass)."""

    bars: RollerBars
    nodes: tuple[int, ...]
    objects: tuple[int, ...]

    def contact_end(self, end: _End, contact: int, roller: int) -> _End:
        """The roller end of contact row ``contact`` (either side) with the axial displacement
        ``e_z b_j`` of its thread node ``j`` (unchanged at the reference node)."""
        bars = self.bars
        column = int(bars.dof_column(np.array(bars.contact_node[contact]), np.array(bars.reference_node[roller])))
        if column < 0:
            return end
        rows = np.zeros((3, bars.dofs_per_roller))
        rows[2, column] = 1.0
        return replace(end, rows=end.rows + ((int(self.nodes[roller]), rows),))


def roller_bar_matrices(bars: RollerBars, roller: int, roller_mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
    """(mass, stiffness) of roller ``roller``'s bar object on ``[6 rigid-node coordinates,
    nodes - 1 relative coordinates]``: ``T^T M_bar T`` less ``m_r`` in ``u_z``, and ``T^T K_bar T``."""
    bar_m, bar_k = bars.axial_matrices(roller, roller_mass_kg)
    size = 6 + bars.dofs_per_roller
    index = np.concatenate([[2], 6 + np.arange(bars.dofs_per_roller)])
    mass = np.zeros((size, size))
    stiffness = np.zeros((size, size))
    mass[np.ix_(index, index)] = bar_m
    mass[2, 2] = 0.0  # the whole axial mass m_r (1^T M_bar 1) is the rigid body's
    stiffness[np.ix_(index, index)] = bar_k
    return mass, stiffness


def add_roller_bars(ctx: _Context, design: PRSADesign, contacts: ContactSet,
                    rollers: list[tuple[int, int]]) -> RollerBarParts | None:
    """Each roller's bar node and bar object (module docstring); None when a roller has a
    single thread group (nothing to stretch, as in the linear model)."""
    import scipy.sparse

    from ..load_share import roller_root_axial_stiffness_n  # as the linear model takes it

    bars = roller_bars(contacts, roller_root_axial_stiffness_n(design))
    if bars is None:
        return None
    exu, eii = _exu(), _eii()
    mbs = ctx.mbs
    count = bars.dofs_per_roller
    zeros = [0.0] * count

    def container(matrix: np.ndarray) -> Any:
        sparse = scipy.sparse.csr_matrix(matrix)
        sparse.eliminate_zeros()
        out = exu.MatrixContainer()
        out.SetWithSparseMatrix(sparse, useDenseMatrix=False)
        return out

    nodes, objects = [], []
    for i, (rigid_node, _) in enumerate(rollers):
        node = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=count, referenceCoordinates=zeros,
                                               initialCoordinates=zeros, initialCoordinates_t=zeros))
        mass, stiffness = roller_bar_matrices(bars, i, design.roller_mass_kg)
        size = mass.shape[0]
        objects.append(mbs.AddObject(
            eii.ObjectGenericODE2(
                nodeNumbers=[int(rigid_node), int(node)],
                massMatrix=container(mass),
                stiffnessMatrix=container(stiffness),
                dampingMatrix=container(np.zeros((size, size))),
                visualization=eii.VObjectGenericODE2(show=False),
            )
        ))
        nodes.append(int(node))
    return RollerBarParts(bars, tuple(nodes), tuple(int(o) for o in objects))


def bar_dof_map(mbs: Any, parts: RollerBarParts | None, linear_start: int) -> tuple[list[int], list[int]]:
    """(Exudyn ODE2 index, linear-model DOF index) of every bar coordinate; the linear model's
    come after its torsion and motor, ``nodes - 1`` per roller in roller order
    (:attr:`mbs_models.linear.DofLayout.roller_bar_slice`), from ``linear_start``."""
    if parts is None:
        return [], []
    count = parts.bars.dofs_per_roller
    ex, lin = [], []
    for i, node in enumerate(parts.nodes):
        start = int(mbs.GetNodeODE2Index(node))
        ex += list(start + np.arange(count))
        lin += list(linear_start + count * i + np.arange(count))
    return ex, lin
