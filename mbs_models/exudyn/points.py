"""Points of the model's bodies: the parts collected while a model is built
(:class:`_Parts`) and the exact kinematics of every contact point from the Exudyn state
(:class:`_Kinematics`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .system import (
    _angular_velocity_rxyz,
    rotation_matrices_rxyz,
)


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
