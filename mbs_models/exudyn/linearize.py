"""Linearisation of an Exudyn model at its preloaded state and its modes (:func:`linearized_modes`)."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ..labels import mode_label, rigid_body_limit_hz, rigid_body_modes
from .preload import solve_preload
from .system import _check_int
from .tangent import LinearizationMethod, _linearize
from .types import ExudynModel, ExudynModes


# -- linearised modes ------------------------------------------------------------------------
def linearized_modes(
    model: ExudynModel,
    count: int = 12,
    *,
    drop_rigid_body_modes: bool = True,
    method: LinearizationMethod = "central",
) -> ExudynModes:
    """Lowest modes of the system linearised at its initial (preloaded) state.

    Exudyn's mass matrix and ``K = -dRHS/dq`` by central differences of
    Exudyn's ODE2 right-hand side (including the loads; see the module
    docstring for why not ``mbs.ComputeLinearizedSystem``), K symmetrised, the
    locked coordinates eliminated, then ``scipy.linalg.eigh(K, M)``.  Solves
    the preload first if needed (not for the bare screw).  Costs two
    right-hand-side evaluations per free coordinate: 3.4 s for the full model
    (556 free coordinates, 1650 contacts).  A negative eigenvalue is reported
    as a negative frequency ``-sqrt(|omega^2|) / 2 pi``.

    Parameters
    ----------
    count : int
        Number of modes returned (after dropping rigid-body modes).
    drop_rigid_body_modes : bool
        Leave out the rigid-body modes (:func:`mbs_models.labels.rigid_body_modes`: as
        many as the boundary conditions leave rigid motions free, below the round-off
        level :func:`mbs_models.labels.rigid_body_limit_hz`)
        (otherwise they are reported with frequency 0).
    method : {"central", "exudyn"}
        ``"central"``: central differences (~1e-8, 3.4 s for the full model);
        ``"exudyn"``: Exudyn's one-sided Jacobian plus the loads' Jacobian
        (full model: errors up to 2e-5, pairs split by 1e-5; 0.1 s).
    """
    count = _check_int("count", count, 1)
    if method not in ("central", "exudyn"):
        raise ValueError(f"method must be 'central' or 'exudyn', got {method!r}")
    bare = model.options is not None and model.options.bare
    if not model.is_preloaded and not bare:
        solve_preload(model, check_eigenvalues=False)
    m, k, free = _linearize(model, method=method)
    n_free = free.size
    limit_hz = rigid_body_limit_hz(np.diag(k), np.diag(m))
    want = min(n_free, count + (12 if drop_rigid_body_modes else 0))
    values, vectors = scipy.linalg.eigh(k, m, subset_by_index=[0, want - 1], driver="gvx", check_finite=False)
    rigid = rigid_body_modes(values, _rigid_body_count(model), limit_hz)
    if drop_rigid_body_modes:
        keep = np.flatnonzero(~rigid)[:count]
    else:
        keep = np.arange(min(count, values.size))
    freqs = np.where(rigid[keep], 0.0, np.sqrt(np.abs(values[keep])) / (2.0 * math.pi) * np.sign(values[keep]))
    shapes = np.zeros((m.shape[0] + model.locked_coordinates.size, keep.size))
    shapes[free] = vectors[:, keep]
    m_full = np.zeros((shapes.shape[0], shapes.shape[0]))
    m_full[np.ix_(free, free)] = m
    k_full = None
    if model.options is not None and model.options.has_torsion and not model.options.bare:
        k_full = np.zeros_like(m_full)
        k_full[np.ix_(free, free)] = k
    labels = [_label(model, shapes[:, i], float(freqs[i]), m_full, limit_hz, bool(rigid[keep[i]]), k_full)
              for i in range(keep.size)]
    return ExudynModes(freqs, labels, shapes, int(np.count_nonzero(rigid)))


def _rigid_body_count(model: ExudynModel) -> int | None:
    """Rigid motions the model's supports and contacts leave free, from its linear model
    (:func:`mbs_models.contact_set_check.rigid_body_count`, ~10 ms); None (every mode
    below the round-off level is rigid) for the Hertz oscillator."""
    if model.mesh is None or model.options is None:
        return None
    from ..contact_set_check import rigid_body_count

    return rigid_body_count(model.design, model.options)


def _label(model: ExudynModel, shape: np.ndarray, freq: float, mass: np.ndarray, rigid_limit_hz: float,
           rigid: bool | None = None, stiffness: np.ndarray | None = None) -> str:
    """Mode label (:func:`mbs_models.labels.mode_label`, the linear model's labeller)
    from the kinetic-energy split on Exudyn's coordinates and the screw's deflection;
    with torsion (``stiffness`` given) first the linear model's ``torsional`` /
    ``axial-torsional`` rule (:func:`mbs_models.linear.torsion_label`)."""
    if model.mesh is None:  # the Hertz oscillator: one mode
        return "unstable" if freq <= -rigid_limit_hz else ("rigid-body" if freq < rigid_limit_hz else "oscillator")
    energy = shape * (mass @ shape)
    if stiffness is not None and not (rigid if rigid is not None else abs(freq) < rigid_limit_hz):
        special = _torsion_label(model, shape, energy, stiffness)
        if special is not None:
            return special
    mbs = model.mbs
    groups = {
        "roller": _roller_energy(model, energy),
        "nut": 0.0 if model.nut_node is None else float(np.sum(energy[mbs.GetNodeODE2Index(model.nut_node) + np.arange(6)])),
    }
    if model.reduced_screw is not None:  # the screw's DOF are T eta: its energy split on them
        reduced = model.reduced_screw
        u = model.screw_displacements_m(shape).ravel()
        screw_energy = (u * (reduced.dof_mass @ u)).reshape(-1, 5)
        ux = 5 * np.arange(reduced.mesh.node_count)
        node_mass = reduced.dof_mass[np.ix_(ux, ux)].sum(axis=1)
        deflection = u.reshape(-1, 5)[:, :2]
    else:
        starts = np.array([mbs.GetNodeODE2Index(n) for n in model.screw_nodes], dtype=int)
        screw_energy = np.stack([energy[starts + k] for k in (0, 1, 2, 3, 5)], axis=1)
        node_mass = mass[np.ix_(starts, starts)].sum(axis=1)
        deflection = np.stack([shape[starts], shape[starts + 1]], axis=1)
    groups["lateral"] = float(np.sum(screw_energy[:, [0, 1, 3, 4]]))
    groups["axial"] = float(np.sum(screw_energy[:, 2]))
    return mode_label(freq, groups, deflection, node_mass, model.mesh.node_z_m, model.design.nut_centre_m, rigid_limit_hz,
                      rigid)


def _roller_energy(model: ExudynModel, energy: np.ndarray) -> float:
    """The rollers' share of ``energy``: their rigid-body coordinates, and their bars' (``roller_axial
    = "elastic"``; the linear model's ``rollers`` group holds both)."""
    mbs = model.mbs
    rigid = float(sum(np.sum(energy[mbs.GetNodeODE2Index(n) + np.arange(6)]) for n in model.roller_nodes))
    if model.roller_bars is None:
        return rigid
    count = model.roller_bars.bars.dofs_per_roller
    return rigid + float(sum(np.sum(energy[mbs.GetNodeODE2Index(n) + np.arange(count)]) for n in model.roller_bars.nodes))


def _torsion_label(model: ExudynModel, shape: np.ndarray, energy: np.ndarray, stiffness: np.ndarray) -> str | None:
    """The linear model's torsion rule on Exudyn's coordinates: kinetic-energy shares of
    the screw's torsion, the motor, the screw's axial motion, the nut, the lateral motion
    and the rollers, and the strain share of the screw's torsion and the drive springs."""
    from ..linear import torsion_label

    mbs = model.mbs
    reduced = model.reduced_screw
    total = float(np.sum(energy))
    if total <= 0.0:
        return None
    motor = None if model.motor_node is None else int(mbs.GetNodeODE2Index(model.motor_node))
    if reduced is not None:
        index = model.screw_modal_index()
        r_b = reduced.size - reduced.torsion_size
        eta = shape[index]
        twist_kinetic = float(np.sum(energy[index[r_b:]]))
        twist_strain = float(eta[r_b:] @ reduced.stiffness[r_b:, r_b:] @ eta[r_b:])
        phi = reduced.node_rotations_rad(eta)
        u = reduced.node_displacements(eta).ravel()
        split = (u * (reduced.dof_mass @ u)).reshape(-1, 5)
        axial, lateral = float(np.sum(split[:, 2])), float(np.sum(split[:, [0, 1]]))
        rotation = float(np.sum(split[:, 3:]))
    else:
        starts = np.array([mbs.GetNodeODE2Index(n) for n in model.screw_nodes], dtype=int)
        twist_kinetic = float(np.sum(energy[starts + 4]))
        phi = shape[starts + 4]
        section = model.design.screw_material.shear_modulus_pa * np.pi * model.design.screw_radius_m**4 / 2.0
        twist_strain = float(np.sum(section / model.mesh.element_lengths_m * np.diff(phi) ** 2))
        axial = float(np.sum(energy[starts + 2]))
        lateral = float(np.sum(energy[starts]) + np.sum(energy[starts + 1]))
        rotation = float(np.sum(energy[starts + 3]) + np.sum(energy[starts + 5]))
    drive = model.options.drive if model.options is not None else None
    nut = 0.0 if model.nut_node is None else float(np.sum(energy[mbs.GetNodeODE2Index(model.nut_node) + np.arange(6)]))
    if drive is not None and motor is not None:
        end = 0 if drive.end == "left" else model.mesh.node_count - 1
        driven = phi[end] if drive.driven == "screw" else shape[mbs.GetNodeODE2Index(model.nut_node) + 5]
        twist_strain += drive.coupling_stiffness_n_m_per_rad * (shape[motor] - driven) ** 2
        if drive.driven == "nut":
            twist_strain += drive.screw_lock_stiffness_n_m_per_rad * phi[end] ** 2
    strain = float(shape @ stiffness @ shape)
    shares = {
        "torsion": twist_kinetic / total,
        "motor": (0.0 if motor is None else float(energy[motor])) / total,
        "axial": axial / total,
        "nut": nut / total,
        "lateral": lateral / total,
        "rotation": rotation / total,
        "rollers": _roller_energy(model, energy) / total,
    }
    return torsion_label(shares, twist_strain / strain if strain > 0.0 else 1.0)
