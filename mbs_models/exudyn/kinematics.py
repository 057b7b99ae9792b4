"""Kinematics of the contact points: exact (from the Exudyn state) and linearised (the gap map)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .system import (
    SCREW_REFERENCE_ROTATION,
    _angular_velocity_rxyz,
    _eii,
    rotation_matrices_rxyz,
)

if TYPE_CHECKING:
    from .context import _Context


@dataclass(frozen=True, eq=False)
class _Kinematics:
    """Exact positions and velocities of the contact points from the system state.

    Bodies are Exudyn nodes (``start`` = first ODE2 index); rotating bodies have
    Rxyz angles at ``start + 3 .. start + 5``.  Point ``i`` is
    ``sum_j w_ij (x_b + R_b local_ij)`` over up to two bodies ``b = point_body[i, j]``
    (two for a screw point inside an element: linear interpolation of the two
    node cross-sections), or a fixed ground point (body -1).
    """

    body_start: np.ndarray
    body_rotating: np.ndarray
    body_reference_angles: np.ndarray
    point_body: np.ndarray  # (P, 2), -1 = none/ground
    point_local: np.ndarray  # (P, 2, 3)
    point_weight: np.ndarray  # (P, 2)

    def displacements(self, q: np.ndarray, v: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """(u, du/dt) of every point, shape (P, 3), from ODE2 coordinates and
        velocities (du/dt is None without v)."""
        starts = self.body_start
        trans = q[starts[:, None] + np.arange(3)]
        # angles at start + 3..5 of rotating bodies; the others read zeros appended to q
        rot_idx = np.where(self.body_rotating, starts + 3, q.size)[:, None] + np.arange(3)
        theta = np.concatenate([q, np.zeros(3)])[rot_idx]
        angles = self.body_reference_angles + theta
        rot = rotation_matrices_rxyz(angles)
        rot0 = rotation_matrices_rxyz(self.body_reference_angles)
        omega = None
        if v is not None:
            rates = np.concatenate([v, np.zeros(3)])[rot_idx]
            omega = _angular_velocity_rxyz(angles, rates)
            trans_v = v[starts[:, None] + np.arange(3)]
        u = np.zeros((self.point_body.shape[0], 3))
        du = None if v is None else np.zeros_like(u)
        for j in range(self.point_body.shape[1]):
            weight = self.point_weight[:, j]
            rows = np.flatnonzero((self.point_body[:, j] >= 0) & (weight != 0.0))
            if rows.size == 0:
                continue
            b = self.point_body[rows, j]
            local = self.point_local[rows, j]
            w = weight[rows, None]
            arm = np.einsum("pik,pk->pi", rot[b], local)
            arm0 = np.einsum("pik,pk->pi", rot0[b], local)
            u[rows] += w * (trans[b] + arm - arm0)
            if du is not None and omega is not None:
                du[rows] += w * (trans_v[b] + np.cross(omega[b], arm))
        return u, du

@dataclass
class _Parts:
    """Collects items while a model is built."""

    bodies_node: list[int] = field(default_factory=list)
    bodies_rotating: list[bool] = field(default_factory=list)
    bodies_angles: list[tuple[float, float, float]] = field(default_factory=list)
    body_of_node: dict[int, int] = field(default_factory=dict)
    point_body: list[tuple[int, int]] = field(default_factory=list)
    point_local: list[np.ndarray] = field(default_factory=list)
    point_weight: list[tuple[float, float]] = field(default_factory=list)
    locked: list[tuple[int, int]] = field(default_factory=list)  # (node, coordinate)

    def body(self, node: int, rotating: bool, angles: Sequence[float]) -> int:
        """Index of the kinematic body of an Exudyn node (added on first use)."""
        key = int(node)
        if key not in self.body_of_node:
            self.body_of_node[key] = len(self.bodies_node)
            self.bodies_node.append(key)
            self.bodies_rotating.append(rotating)
            self.bodies_angles.append(tuple(float(a) for a in angles))
        return self.body_of_node[key]

    def point(self, body: int, local: np.ndarray, body2: int = -1, weight2: float = 0.0) -> int:
        """A point on ``body`` (-1 = ground, fixed), optionally interpolated with
        the same local vector on ``body2`` (weights ``1 - weight2``, ``weight2``)."""
        local = np.asarray(local, dtype=float)
        self.point_body.append((body, body2))
        self.point_local.append(np.stack([local, local]))
        self.point_weight.append((1.0 - weight2, weight2))
        return len(self.point_body) - 1

    def locked_coordinates(self, mbs: Any) -> np.ndarray:
        """ODE2 indices of the locked coordinates (after ``Assemble``)."""
        return np.array(sorted(int(mbs.GetNodeODE2Index(n)) + c for n, c in self.locked), dtype=int)

    def kinematics(self, mbs: Any) -> _Kinematics:
        """Point kinematics (after ``Assemble``, which numbers the coordinates)."""
        return _Kinematics(
            body_start=np.array([mbs.GetNodeODE2Index(n) for n in self.bodies_node], dtype=int),
            body_rotating=np.array(self.bodies_rotating, dtype=bool),
            body_reference_angles=np.array(self.bodies_angles, dtype=float).reshape(-1, 3),
            point_body=np.array(self.point_body, dtype=int).reshape(-1, 2),
            point_local=np.array(self.point_local, dtype=float).reshape(-1, 2, 3),
            point_weight=np.array(self.point_weight, dtype=float).reshape(-1, 2),
        )

#: screw nodes ([pi/2, 0, pi/2]): (phi_x, phi_y, phi_z) = (theta0, -theta2, theta1);
#: rollers and nut (zero reference rotation): phi = theta.
_SCREW_ROTATION_MAP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_BODY_ROTATION_MAP = np.eye(3)


@dataclass(frozen=True, eq=False)
class _End:
    """One end of a contact spring: a point on the screw, a roller, the nut or ground.

    Attributes
    ----------
    marker : int
        ``MarkerBodyPosition`` at the point (Hertz connector, preload load).
    point : int
        Index of the point in :class:`_Kinematics`.
    reference_m : ndarray
        Reference global position.
    linear : tuple of (node, weight, arm, rotation map)
        Linearised kinematics ``u(p) = sum w (u_node + phi x arm)`` with
        ``phi = map @ theta`` (empty for ground).
    body : int
        Exudyn body number (beam element, rigid body or ground; the reduced
        screw's ``ObjectGenericODE2``).
    rows : tuple of (node, ndarray (3, R))
        Further linear terms ``u(p) += P q_node`` on nodes with R generic
        coordinates (the reduced screw: ``P = N(z) T``, its point map).
    """

    marker: int
    point: int
    reference_m: np.ndarray
    linear: tuple[tuple[int, float, np.ndarray, np.ndarray], ...]
    body: int
    rows: tuple[tuple[int, np.ndarray], ...] = ()

    def coefficients(self, direction: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """``(node, coefficients)`` of ``direction . u(p)`` on the node coordinates
        (6 per rigid-body or beam node, R per generic node)."""
        return [
            (int(node), weight * np.concatenate([direction, rot_map.T @ np.cross(arm, direction)]))
            for node, weight, arm, rot_map in self.linear
        ] + [(int(node), np.asarray(direction, dtype=float) @ rows) for node, rows in self.rows]

def _screw_local(offset_global: np.ndarray, x_local: float) -> list[float]:
    """Element-local position of a cross-section offset (reference rotation x -> z)."""
    rot = rotation_matrices_rxyz(np.array(SCREW_REFERENCE_ROTATION))
    local = rot.T @ np.asarray(offset_global, dtype=float)
    return [float(x_local), float(local[1]), float(local[2])]

def _screw_end(ctx: _Context, z_m: float, offset_global: np.ndarray) -> tuple[_End, bool]:
    """Point of the screw cross-section at axial z with offset (x, y, 0).

    On a node: marker at the end of an adjacent element (exact kinematics).
    Inside an element: marker inside it (Exudyn: position on SE(3), forces with
    linear shape functions); kinematics and linear map interpolate the two node
    cross-sections linearly.  Returns (end, on_node).
    """
    if ctx.reduced is not None:
        return _reduced_screw_end(ctx, z_m, offset_global), True
    eii = _eii()
    mesh, mbs, parts = ctx.mesh, ctx.mbs, ctx.parts
    assert mesh is not None
    lengths = mesh.element_lengths_m
    cross_section = np.array(_screw_local(offset_global, 0.0)) * np.array([0.0, 1.0, 1.0])
    node = mesh.node_at(z_m)
    if node is not None:
        e = node - 1 if node > 0 else 0
        x_local = 0.5 * lengths[e] if node > 0 else -0.5 * lengths[e]
        body = parts.body(ctx.screw_nodes[node], True, SCREW_REFERENCE_ROTATION)
        point = parts.point(body, cross_section)
        linear = ((ctx.screw_nodes[node], 1.0, offset_global, _SCREW_ROTATION_MAP),)
    else:
        element, xi_array = mesh.locate(z_m)
        e, xi = int(element[0]), float(xi_array[0])
        x_local = (xi - 0.5) * lengths[e]
        body0 = parts.body(ctx.screw_nodes[e], True, SCREW_REFERENCE_ROTATION)
        body1 = parts.body(ctx.screw_nodes[e + 1], True, SCREW_REFERENCE_ROTATION)
        point = parts.point(body0, cross_section, body1, xi)
        linear = (
            (ctx.screw_nodes[e], 1.0 - xi, offset_global, _SCREW_ROTATION_MAP),
            (ctx.screw_nodes[e + 1], xi, offset_global, _SCREW_ROTATION_MAP),
        )
    marker = mbs.AddMarker(
        eii.MarkerBodyPosition(bodyNumber=ctx.elements[e], localPosition=_screw_local(offset_global, x_local))
    )
    reference = np.array([offset_global[0], offset_global[1], z_m])
    return _End(marker, point, reference, linear, ctx.elements[e]), node is not None


def _reduced_screw_end(ctx: _Context, z_m: float, offset_global: np.ndarray) -> _End:
    """Point of the reduced screw's cross-section at axial z with offset (x, y, 0):
    ``u(p) = N(z) T eta`` on the modal node (:meth:`ReducedScrew.point_map`).

    It has no Exudyn marker (``marker = -1``) and no exact kinematics: its point
    in :class:`_Kinematics` is a ground placeholder, because the reduced screw is
    built only with the laws that evaluate the contacts through the gap map (the
    vectorized Hertz law and the linear law).
    """
    reduced = ctx.reduced
    assert reduced is not None and ctx.screw_object is not None
    rows = reduced.point_map(z_m, offset_global)
    reference = np.array([offset_global[0], offset_global[1], z_m])
    point = ctx.parts.point(-1, np.zeros(3))
    return _End(-1, point, reference, (), ctx.screw_object, ((ctx.screw_nodes[0], rows),))


def _body_end(ctx: _Context, node: int, body: int, centre_m: np.ndarray, point_m: np.ndarray) -> _End:
    """Material point of a rigid body with zero reference rotation."""
    eii = _eii()
    arm = np.asarray(point_m, dtype=float) - np.asarray(centre_m, dtype=float)
    marker = ctx.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[float(x) for x in arm]))
    point = ctx.parts.point(ctx.parts.body(node, True, (0.0, 0.0, 0.0)), arm)
    return _End(marker, point, np.asarray(point_m, dtype=float), ((node, 1.0, arm, _BODY_ROTATION_MAP),), body)


def _ground_end(ctx: _Context, point_m: np.ndarray) -> _End:
    eii = _eii()
    marker = ctx.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ctx.ground, localPosition=[float(x) for x in point_m]))
    return _End(marker, ctx.parts.point(-1, np.zeros(3)), np.asarray(point_m, dtype=float), (), ctx.ground)
