"""Rigid bodies of the PRSA in Exudyn: rollers on their carrier springs, the nut on its mount."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..contacts import ContactSet
from ..linear import _carrier_springs
from ..options import ModelOptions
from ..parameters import PRSADesign
from .context import _Context
from .system import _eii


def _rigid_body(mbs: Any, centre: np.ndarray, mass: float, inertia_diag: Sequence[float]) -> tuple[int, int]:
    eii = _eii()
    node = mbs.AddNode(eii.NodeRigidBodyRxyz(referenceCoordinates=[float(x) for x in centre] + [0.0, 0.0, 0.0]))
    body = mbs.AddObject(
        eii.ObjectRigidBody(
            nodeNumber=node,
            mass=float(mass),
            inertia=[float(x) for x in inertia_diag] + [0.0, 0.0, 0.0],
            visualization=eii.VObjectRigidBody(show=False),
        )
    )
    return node, body


def _ground_spring(mbs: Any, ground: int, body: int, centre: np.ndarray, stiffness6: np.ndarray) -> int:
    """RigidBodySpringDamper from ground to a body at its centre (global frame)."""
    eii = _eii()
    m0 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[float(x) for x in centre]))
    m1 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    return mbs.AddObject(
        eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[m0, m1],
            stiffness=np.asarray(stiffness6, dtype=float),
            damping=np.zeros((6, 6)),
            visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False),
        )
    )

def _add_rollers(
    ctx: _Context, design: PRSADesign, options: ModelOptions, contacts: ContactSet
) -> list[tuple[int, int]]:
    """Rigid rollers on their carrier springs; returns (node, body) per roller."""
    m_r = design.roller_mass_kg
    j_axial, j_transverse = design.roller_inertia_kg_m2
    rollers = []
    for i, theta in enumerate(contacts.roller_angles_rad):
        centre = contacts.roller_centres_m[i]
        node, body = _rigid_body(ctx.mbs, centre, m_r, (j_transverse, j_transverse, j_axial))
        k6 = np.zeros((6, 6))
        for g6, k in _carrier_springs(float(theta), design.contact_angle_rad, options):
            k6 += k * np.outer(g6, g6)
        _ground_spring(ctx.mbs, ctx.ground, body, centre, k6)
        rollers.append((node, body))
    return rollers


def _add_nut(ctx: _Context, design: PRSADesign, options: ModelOptions) -> tuple[int, int]:
    """Rigid nut at the centre of the engaged zone on its mounting springs (axially:
    the housing stiffness), as in the linear model."""
    m_n = design.nut_mass_kg
    j_a, j_t = design.nut_inertia_kg_m2
    centre = np.array([0.0, 0.0, design.nut_centre_m])
    node, body = _rigid_body(ctx.mbs, centre, m_n, (j_t, j_t, j_a))
    kt, kr = options.nut_mount_stiffness_n_per_m, options.nut_mount_rotational_stiffness_n_m_per_rad
    ka = options.housing_axial_stiffness_n_per_m
    # a driven nut turns in its bearing: its mount holds every direction but the axis (the linear model's)
    driven = options.drive is not None and options.drive.driven == "nut"
    kz = 0.0 if driven else options.mount_spin_stiffness_n_m_per_rad
    _ground_spring(ctx.mbs, ctx.ground, body, centre, np.diag([kt, kt, ka, kr, kr, kz]))
    return node, body
