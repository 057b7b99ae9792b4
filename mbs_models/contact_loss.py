"""Linear estimates of contact loss: the map from the screw's motion to every thread
contact's approach (:func:`contact_approach_maps`, with the rigid-screw support matrix
it subtracts, :func:`rigid_screw_support_matrix`), and the force amplitude at which the
first contact opens at resonance (:func:`contact_loss_force_n`): the default amplitudes
of ``prsa frf`` and ``prsa hbm`` and the reduced models' contact maps.
"""

from __future__ import annotations

import math

import numpy as np

from mbs_models.linear import (
    LinearModel,
    _Builder,
    _rigid_rows,
    _screw_point_rows_batch,
    nut_body,
)

from .beam import DOF_PER_NODE


def rigid_screw_support_matrix(model: LinearModel) -> np.ndarray:
    """Static stiffness of the modelled supports for rigid-screw motion (5 x 5).

    Rigid-body motions ``(ux, uy, uz, rx, ry)`` of the screw about the centre of
    the engaged zone, other bodies statically condensed.  Equals the
    ``contact_laws`` assembly matrix (without torsion) by construction of a correct
    model.
    """
    layout = model.layout
    zc = float(model.design.nut_centre_m)
    rigid = np.zeros((layout.screw_dofs, 5))
    for i, z in enumerate(model.mesh.node_z_m):
        rows = _rigid_rows(np.array([0.0, 0.0, z - zc]))
        # node DOF [ux, uy, uz, rx, ry] from rigid [u, theta] about (0, 0, zc)
        rigid[DOF_PER_NODE * i : DOF_PER_NODE * i + 3] = rows[:, :5]
        rigid[DOF_PER_NODE * i + 3, 3] = 1.0
        rigid[DOF_PER_NODE * i + 4, 4] = 1.0
    k = model.stiffness
    s = slice(0, layout.screw_dofs)
    o = slice(layout.screw_dofs, layout.total)
    k_ss = k[s, s] - model.beam_stiffness[s, s]
    if layout.total > layout.screw_dofs:
        k_ss = k_ss - k[s, o] @ np.linalg.solve(k[o, o], k[o, s])
    return rigid.T @ k_ss @ rigid


def contact_approach_maps(model: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """Rows mapping the full DOF vector to each contact's approach (screw sides, nut sides).

    Study form: one series approach per contact (the nut-side block is empty).
    """
    contacts = model.contacts
    builder = _Builder(model.mesh, model.section, model.options, model.layout, nut_body(model.design, model.options))
    index, maps = _screw_point_rows_batch(builder, contacts.z_m, contacts.screw_points_m)
    n = contacts.normals
    g_screw = np.einsum("ci,cij->cj", n, maps)
    total = model.layout.total
    screw = np.zeros((contacts.count, total))
    np.add.at(screw, (np.arange(contacts.count)[:, None], index), g_screw)
    body = builder.nut
    block = model.layout.nut_block
    if model.options.form == "study":
        if body is not None:
            for k in range(contacts.count):
                screw[k, block] -= n[k] @ body.point_rows(contacts.nut_points_m[k])
        return screw, np.zeros((0, total))
    nut = np.zeros((contacts.count, total))
    centres = contacts.roller_centres_m[contacts.roller_index]
    for k in range(contacts.count):
        sl = model.layout.roller_slice(int(contacts.roller_index[k]))
        screw[k, sl] -= np.concatenate([n[k], np.cross(contacts.screw_points_m[k] - centres[k], n[k])])
        nut[k, sl] += np.concatenate([n[k], np.cross(contacts.nut_points_m[k] - centres[k], n[k])])
        if body is not None:
            nut[k, block] -= n[k] @ body.point_rows(contacts.nut_points_m[k])
    return screw, nut


def contact_loss_force_n(model: LinearModel, frequency_hz: float, input_map: np.ndarray) -> float:
    """Linear estimate of the force amplitude at which a contact first opens.

    At ``frequency_hz`` the steady-state approach amplitude of every contact per
    unit force is ``|G x|`` with ``(K - w^2 M + i w C) x = b``; a contact opens
    when it reaches its approach at the preload, the opening approach of the law
    actually used: ``delta0 = 1.5 F0 / k_t`` (compliance in the Hertz law), or
    ``1.5 F0 / k_H + F0 / k_L`` (physical Hertz contact in series with a linear
    spring; the same tangent ``k_t``, a smaller ``delta0``).  Returns
    ``min delta0 / |G x|`` [N].  (The Hertz law softens on the opening side, so
    the real onset is somewhat lower.)
    """
    if model.options.spring_model != "flank":
        raise ValueError("contact_loss_force_n needs spring_model = 'flank' (unilateral contacts)")
    screw, nut = contact_approach_maps(model)
    contacts = model.contacts
    if model.options.form == "study":
        delta0 = contacts.series_preload_deflection_m
        maps = screw
    else:
        delta0 = np.concatenate([contacts.screw_preload_deflection_m, contacts.nut_preload_deflection_m])
        maps = np.vstack([screw, nut])
    m_red, k_red = model.reduced()
    c_red = model.reduced_damping()
    w = 2.0 * math.pi * frequency_hz
    x = np.zeros(model.layout.total, dtype=complex)
    x[model.free] = np.linalg.solve(k_red - w**2 * m_red + 1j * w * c_red, input_map[model.free])
    approach = np.abs(maps @ x)
    return float(np.min(delta0 / np.maximum(approach, 1e-300)))
