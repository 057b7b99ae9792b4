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
    roller_bar_columns,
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
    return _direction_maps(model, model.contacts.normals)


def contact_tangents(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents of every contact plane: ``t_1`` the axial direction's part in the
    plane (the flank's meridional direction, along which an axial vibration slips), ``t_2 =
    n x t_1`` (along the thread, circumferential).  ``normals`` (N, 3), unit."""
    n = np.asarray(normals, dtype=float)
    axial = np.array([0.0, 0.0, 1.0])
    t1 = axial[None, :] - (n @ axial)[:, None] * n
    norm = np.linalg.norm(t1, axis=1)
    if np.any(norm < 1e-9):  # pragma: no cover - a purely axial normal (no flank angle)
        radial = np.array([1.0, 0.0, 0.0])
        t1 = np.where((norm < 1e-9)[:, None], radial - (n @ radial)[:, None] * n, t1)
        norm = np.linalg.norm(t1, axis=1)
    t1 = t1 / norm[:, None]
    return t1, np.cross(n, t1)


def contact_tangent_maps(model: LinearModel) -> np.ndarray:
    """Rows mapping the full DOF vector to every contact's slip along its two tangents
    (:func:`contact_tangents`), in the contact order of :func:`contact_approach_maps`
    (screw sides, then nut sides): shape (2, n_rows, ndof).  The slip of the screw side is
    the screw's contact point against the roller's (roller form) or the nut's (study form:
    the roller is a massless series link), of the nut side the roller's against the nut's
    (docs/harmonic_balance.md, "Friction at the contacts")."""
    t1, t2 = contact_tangents(model.contacts.normals)
    maps = [np.vstack(_direction_maps(model, t)) for t in (t1, t2)]
    return np.stack(maps)


def _direction_maps(model: LinearModel, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative displacement of every contact's two bodies along ``directions`` (N, 3): the
    approach for the normals, the slip for a tangent (screw sides, nut sides)."""
    contacts = model.contacts
    builder = _Builder(model.mesh, model.section, model.options, model.layout, nut_body(model.design, model.options))
    index, maps = _screw_point_rows_batch(builder, contacts.z_m, contacts.screw_points_m)
    n = np.asarray(directions, dtype=float)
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
    bars = model.roller_bars
    if bars is not None:  # the roller's axial stretch at the contact's thread node
        bar_index, bar_weight = roller_bar_columns(model.layout, bars, contacts.roller_index)
        rows = np.arange(contacts.count)
        np.add.at(screw, (rows, bar_index), -bar_weight * n[:, 2])
        np.add.at(nut, (rows, bar_index), bar_weight * n[:, 2])
    return screw, nut


def contact_opening_forces_n(
    model: LinearModel, frequency_hz: float, input_map: np.ndarray,
    maps: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per contact spring, the linear force amplitude at which it opens, and its preload.

    The springs in the order of :func:`contact_approach_maps` (study form: one per contact;
    roller form: the screw sides, then the nut sides); a spring open at the preload (no
    load: a manufacturing-error gap) cannot open again and gets ``inf``.  ``maps``: the
    approach maps if already computed (they do not depend on the frequency).
    :func:`contact_loss_force_n` is the smallest of these forces.
    """
    if model.options.spring_model != "flank":
        raise ValueError("contact_loss_force_n needs spring_model = 'flank' (unilateral contacts)")
    screw, nut = contact_approach_maps(model) if maps is None else maps
    contacts = model.contacts
    if model.options.form == "study":
        delta0 = contacts.series_preload_deflection_m
        rows = screw
        preload = contacts.preload_n
    else:
        delta0 = np.concatenate([contacts.screw_preload_deflection_m, contacts.nut_preload_deflection_m])
        rows = np.vstack([screw, nut])
        preload = np.concatenate([contacts.preload_n, contacts.nut_side_preload_n])
    m_red, k_red = model.reduced()
    c_red = model.reduced_damping()
    w = 2.0 * math.pi * frequency_hz
    x = np.zeros(model.layout.total, dtype=complex)
    x[model.free] = np.linalg.solve(k_red - w**2 * m_red + 1j * w * c_red, input_map[model.free])
    approach = np.abs(rows @ x)
    closed = np.isfinite(delta0) & (delta0 > 0.0)
    forces = np.full(delta0.shape, np.inf)
    forces[closed] = delta0[closed] / np.maximum(approach[closed], 1e-300)
    return forces, np.asarray(preload, dtype=float)


def contact_loss_force_n(model: LinearModel, frequency_hz: float, input_map: np.ndarray) -> float:
    """Linear estimate of the force amplitude at which a contact first opens.

    At ``frequency_hz`` the steady-state approach amplitude of every contact per
    unit force is ``|G x|`` with ``(K - w^2 M + i w C) x = b``; a contact opens
    when it reaches its approach at the preload, the opening approach of the law
    actually used: ``delta0 = 1.5 F0 / k_t`` (compliance in the Hertz law), or
    ``1.5 F0 / k_H + F0 / k_L`` (physical Hertz contact in series with a linear
    spring; the same tangent ``k_t``, a smaller ``delta0``).  Returns
    ``min delta0 / |G x|`` [N] over the contacts that carry load at the preload
    (:func:`contact_opening_forces_n`).  (The Hertz law softens on the opening side, so
    the real onset is somewhat lower.)
    """
    forces, _ = contact_opening_forces_n(model, frequency_hz, input_map)
    if not np.any(np.isfinite(forces)):
        raise ValueError("contact_loss_force_n: no contact carries load at the preload")
    return float(np.min(forces))
