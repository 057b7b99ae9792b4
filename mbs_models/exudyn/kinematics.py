"""Kinematics of the contact points: exact (from the Exudyn state) and linearised (the gap map)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .context import _Context
from .system import (
    SCREW_REFERENCE_ROTATION,
    _eii,
    rotation_matrices_rxyz,
)

#: screw nodes ([pi/2, 0, pi/2]): (phi_x, phi_y, phi_z) = (theta0, -theta2, theta1);
#: rollers and nut (zero reference rotation): phi = theta.
_SCREW_ROTATION_MAP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


_BODY_ROTATION_MAP = np.eye(3)
#: The rotation about global z (small angles) on a node's 6 coordinates: a screw node's
#: theta1 (phi_z = theta1 above), a rigid body's theta2.
_AXIS_ROTATION_BEAM = np.eye(6)[4]
_AXIS_ROTATION_BODY = np.eye(6)[5]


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
    spin : tuple of (node, ndarray)
        With torsion (``ModelOptions.has_torsion``): the rotation of the point's body
        about its own axis as coefficients on the node's coordinates (a beam node's
        coordinate 4, a rigid body's coordinate 5, the reduced screw's ``T_t`` row).
    lead_m : float
        ``h = lead / 2 pi`` of the body's thread: through the helicoid identity
        (:mod:`mbs_models.drive`) the rotation ``phi`` changes the approach along a
        flank normal ``n`` as the axial displacement ``-h phi`` does, so
        ``n . u(p)`` gains ``-h n_z phi`` (the linear model's lead coupling).
    """

    marker: int
    point: int
    reference_m: np.ndarray
    linear: tuple[tuple[int, float, np.ndarray, np.ndarray], ...]
    body: int
    rows: tuple[tuple[int, np.ndarray], ...] = ()
    spin: tuple[tuple[int, np.ndarray], ...] = ()
    lead_m: float = 0.0

    def coefficients(self, direction: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """``(node, coefficients)`` of ``direction . u(p)`` on the node coordinates
        (6 per rigid-body or beam node, R per generic node), with the lead coupling
        ``-h n_z phi`` of the body's rotation about its axis when it has one."""
        lead = -self.lead_m * float(direction[2])
        return [
            (int(node), weight * np.concatenate([direction, rot_map.T @ np.cross(arm, direction)]))
            for node, weight, arm, rot_map in self.linear
        ] + [(int(node), np.asarray(direction, dtype=float) @ rows) for node, rows in self.rows] + [
            (int(node), lead * np.asarray(row, dtype=float)) for node, row in self.spin if lead != 0.0
        ]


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
    spin: tuple[tuple[int, np.ndarray], ...] = ()
    if ctx.leads is not None:  # the rotation about global z is coordinate 4 (theta1) of a screw node
        spin = tuple((int(n), w * _AXIS_ROTATION_BEAM) for n, w, _, _ in linear)
    lead = 0.0 if ctx.leads is None else ctx.leads[0]
    return _End(marker, point, reference, linear, ctx.elements[e], spin=spin, lead_m=lead), node is not None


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
    spin: tuple[tuple[int, np.ndarray], ...] = ()
    if ctx.leads is not None:
        spin = ((ctx.screw_nodes[0], reduced.torsion_map(z_m)),)
    lead = 0.0 if ctx.leads is None else ctx.leads[0]
    return _End(-1, point, reference, (), ctx.screw_object, ((ctx.screw_nodes[0], rows),), spin=spin, lead_m=lead)


def _body_end(
    ctx: _Context, node: int, body: int, centre_m: np.ndarray, point_m: np.ndarray, lead_m: float = 0.0
) -> _End:
    """Material point of a rigid body with zero reference rotation; with torsion
    (``ctx.leads``) its spin (coordinate 5, the rotation about its axis, parallel to
    z) couples through the body's ``lead_m`` (:class:`_End`)."""
    eii = _eii()
    arm = np.asarray(point_m, dtype=float) - np.asarray(centre_m, dtype=float)
    marker = ctx.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[float(x) for x in arm]))
    point = ctx.parts.point(ctx.parts.body(node, True, (0.0, 0.0, 0.0)), arm)
    spin = ((int(node), _AXIS_ROTATION_BODY),) if ctx.leads is not None else ()
    return _End(marker, point, np.asarray(point_m, dtype=float), ((node, 1.0, arm, _BODY_ROTATION_MAP),), body,
                spin=spin, lead_m=lead_m if ctx.leads is not None else 0.0)


def _ground_end(ctx: _Context, point_m: np.ndarray) -> _End:
    eii = _eii()
    marker = ctx.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ctx.ground, localPosition=[float(x) for x in point_m]))
    return _End(marker, ctx.parts.point(-1, np.zeros(3)), np.asarray(point_m, dtype=float), (), ctx.ground)
