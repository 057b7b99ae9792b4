"""Axially elastic rollers of the linear model: each roller an axial bar with a node per thread.

``ModelOptions.roller_axial = "elastic"`` (roller form).  A rigid roller forces the screw-side
and the nut-side loads of each of its threads to be transmitted without the roller stretching
between them, so the only static state it holds at the preload is one where the screw side and
the nut side of a roller take their loads in the same pattern.  The three-body load share
(:func:`contact_laws.three_body.three_body_load_distribution`) has rollers that are bars of
their root section, ``EA_r = E_r pi r_root^2`` (:func:`mbs_models.load_share.roller_root_axial_stiffness_n`),
with a node per thread: its screw-side and nut-side thread loads differ, and the difference is
carried by the roller's stretching.  This module gives the linear model the same roller:

* every roller keeps its six rigid-body DOF (``ux, uy, uz, rx, ry, rz`` at its centre); its
  axial displacement at thread node ``j`` is ``a_j = uz + b_j`` with ``b`` the relative axial
  DOF of every node but the *reference node* (the node nearest the roller's centre, where the
  carrier springs act; its ``b`` is 0);
* the nodes sit at the roller's contact groups (one per engaged thread, or per lumped group),
  at their axial positions; both contacts of a thread (screw side and nut side, and both flanks
  with opposed flanks) act on that thread's node, as in the three-body model's
  ``nut_contacts`` geometry (the nut-side contact point's position still enters through the
  rigid rotation's arm);
* stiffness ``EA_r / L_e [1 -1; -1 1]`` and consistent mass ``m_e / 6 [2 1; 1 2]`` per element
  between adjacent nodes, ``m_e = m_r L_e / L`` (``L``: the span of the nodes), so the roller's
  axial mass is the design's ``roller_mass_kg`` exactly; the rotary inertia and the lateral
  mass stay the rigid body's;
* the rollers' relative DOF come last in the DOF vector (after the motor), ``nodes - 1`` per
  roller (:attr:`mbs_models.linear.DofLayout.roller_bar_slice`).

With ``roller_axial = "rigid"`` (the default) nothing of this is built and the model is the one
it was.  The Exudyn model carries the same bars (:mod:`mbs_models.exudyn.roller_bars`, the
vectorized Hertz contacts only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RollerBars", "roller_bars", "bar_element_matrices"]


@dataclass(frozen=True, eq=False)
class RollerBars:
    """Where the rollers' bar nodes are and which contact acts on which node.

    Attributes
    ----------
    node_z_m : ndarray, shape (n_rollers, nodes)
        Axial position of every roller's bar nodes, increasing [m].
    reference_node : ndarray of int, shape (n_rollers,)
        Each roller's node whose relative DOF is 0 (nearest its centre).
    contact_node : ndarray of int, shape (N,)
        Bar node of every contact row (its roller's node of the row's thread group).
    axial_stiffness_n : float
        ``EA_r`` of one roller [N].
    """

    node_z_m: np.ndarray
    reference_node: np.ndarray
    contact_node: np.ndarray
    axial_stiffness_n: float

    @property
    def nodes(self) -> int:
        return int(self.node_z_m.shape[1])

    @property
    def dofs_per_roller(self) -> int:
        """Relative axial DOF of one roller (all nodes but the reference)."""
        return self.nodes - 1

    def dof_column(self, node: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Index of node ``node`` among a roller's relative DOF (-1: the reference node)."""
        node = np.asarray(node)
        column = np.where(node > reference, node - 1, node)
        return np.where(node == reference, -1, column)

    def contact_columns(self, first_bar_dof: np.ndarray, roller_dof_uz: np.ndarray,
                        roller_index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per contact row: the full-vector index of its node's relative axial DOF and the
        weight (1), or the roller's own ``uz`` with weight 0 at the reference node (so every
        row has one column and the scatter adds nothing there).

        ``first_bar_dof[i]``: the first relative DOF of roller ``i``; ``roller_dof_uz[i]``:
        its rigid ``uz``."""
        roller_index = np.asarray(roller_index, dtype=int)
        column = self.dof_column(self.contact_node, self.reference_node[roller_index])
        at_reference = column < 0
        index = np.where(at_reference, roller_dof_uz[roller_index], first_bar_dof[roller_index] + np.maximum(column, 0))
        return index.astype(int), np.where(at_reference, 0.0, 1.0)

    def transform(self, roller: int) -> np.ndarray:
        """``a = T [uz, b...]``: nodal axial displacements of roller ``roller`` from its rigid
        ``uz`` and its relative DOF, shape (nodes, nodes)."""
        t = np.zeros((self.nodes, self.nodes))
        t[:, 0] = 1.0
        others = np.delete(np.arange(self.nodes), self.reference_node[roller])
        t[others, 1 + np.arange(self.nodes - 1)] = 1.0
        return t

    def axial_matrices(self, roller: int, roller_mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
        """(mass, stiffness) of roller ``roller``'s bar on ``[uz, b...]``: ``T^T M_bar T`` and
        ``T^T K_bar T`` (:func:`bar_element_matrices`, :meth:`transform`); the axial mass
        ``1^T M_bar 1`` is ``roller_mass_kg``."""
        k_bar, m_bar = bar_element_matrices(self.node_z_m[roller], self.axial_stiffness_n, roller_mass_kg)
        transform = self.transform(roller)
        return transform.T @ m_bar @ transform, transform.T @ k_bar @ transform


def bar_element_matrices(node_z_m: np.ndarray, axial_stiffness_n: float,
                         mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of an axial bar over ``node_z_m`` (linear elements):
    ``EA / L_e [1 -1; -1 1]`` and ``m_e / 6 [2 1; 1 2]`` with ``m_e = mass_kg L_e / L``
    (total axial mass ``mass_kg``)."""
    nodes = node_z_m.size
    lengths = np.diff(node_z_m)
    span = float(node_z_m[-1] - node_z_m[0])
    k = np.zeros((nodes, nodes))
    m = np.zeros((nodes, nodes))
    for e, length in enumerate(lengths):
        idx = np.ix_([e, e + 1], [e, e + 1])
        k[idx] += axial_stiffness_n / length * np.array([[1.0, -1.0], [-1.0, 1.0]])
        m[idx] += mass_kg * length / span / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return k, m


def roller_bars(contacts: object, axial_stiffness_n: float) -> RollerBars | None:
    """The bars of a roller-form contact set (:class:`mbs_models.contacts.ContactSet`); None
    when a roller has a single thread group (nothing to stretch).

    Nodes: every roller's thread groups (``group_index``), at the mean axial position of the
    group's contact rows.  Every roller must have the same number of groups (the contact
    set's layout does)."""
    roller_index = np.asarray(contacts.roller_index, dtype=int)  # type: ignore[attr-defined]
    z = np.asarray(contacts.z_m, dtype=float)  # type: ignore[attr-defined]
    groups = contacts.group_index  # type: ignore[attr-defined]
    if groups is None:
        raise ValueError("roller_axial = 'elastic' needs a contact set with thread groups (group_index)")
    groups = np.asarray(groups, dtype=int)
    centres = np.asarray(contacts.roller_centres_m, dtype=float)  # type: ignore[attr-defined]
    rollers = centres.shape[0]
    per_roller = [np.unique(groups[roller_index == i]) for i in range(rollers)]
    counts = {g.size for g in per_roller}
    if len(counts) != 1:
        raise ValueError(f"roller_axial = 'elastic' needs the same number of thread groups on every roller, got {sorted(counts)}")
    nodes = counts.pop()
    if nodes < 2:
        return None
    node_z = np.zeros((rollers, nodes))
    contact_node = np.zeros(roller_index.size, dtype=int)
    for i, present in enumerate(per_roller):
        rows = roller_index == i
        node_of_row = np.searchsorted(present, groups[rows])
        contact_node[rows] = node_of_row
        node_z[i] = np.bincount(node_of_row, weights=z[rows], minlength=nodes) / np.bincount(node_of_row, minlength=nodes)
    if np.any(np.diff(node_z, axis=1) <= 0.0):
        raise ValueError("roller_axial = 'elastic': a roller's thread groups are not in increasing axial order")
    reference = np.argmin(np.abs(node_z - centres[:, 2:3]), axis=1)
    return RollerBars(node_z, reference, contact_node, float(axial_stiffness_n))
