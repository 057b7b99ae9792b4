"""Linearisation of an Exudyn model at its preloaded state and its modes (:func:`linearized_modes`)."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
import scipy.linalg

from ..labels import mode_label, rigid_body_limit_hz
from .system import _check_int, _exu, _static_settings
from .types import ExudynModel, ExudynModes


def _difference_steps(model: ExudynModel, free: np.ndarray) -> np.ndarray:
    """Central-difference steps per ODE2 coordinate [m or rad].

    Translations: ``1e-4`` of the smallest expected contact approach (the Hertz
    law's third-order truncation error is then ~1e-8, the round-off of
    positions ~0.1 m is ~1e-17 m); rotations: the same point displacement at a
    lever of the screw radius (1 cm for the oscillator); the reduced screw's
    modal coordinates: the same largest point displacement (translation, or
    rotation times the lever) of the screw in the mode.
    """
    approach = model._expected_approach_m
    translation = 1e-4 * float(np.min(approach)) if approach.size else 1e-10
    translation = max(translation, 1e-12)
    lever = model.design.screw_radius_m if model.design is not None else 1e-2
    steps = np.full(free.size, translation)
    rotating = np.zeros(model.ode2_size, dtype=bool)
    mbs = model.mbs
    beam_nodes = model.screw_nodes if model.mesh is not None and model.reduced_screw is None else ()
    for node in list(beam_nodes) + list(model.roller_nodes) + ([model.nut_node] if model.nut_node is not None else []):
        start = mbs.GetNodeODE2Index(node)
        rotating[start + 3 : start + 6] = True
    steps[rotating[free]] = translation / lever
    if model.reduced_screw is not None:
        by_node = np.abs(model.reduced_screw.basis).reshape(-1, 5, model.reduced_screw.size)
        reach = np.maximum(by_node[:, :3].max(axis=(0, 1)), lever * by_node[:, 3:].max(axis=(0, 1)))
        per_coordinate = np.full(model.ode2_size, np.nan)
        per_coordinate[model.screw_modal_index()] = translation / reach
        modal = ~np.isnan(per_coordinate[free])
        steps[modal] = per_coordinate[free][modal]
    return steps


LinearizationMethod = Literal["central", "exudyn"]


def _linearize(
    model: ExudynModel, ss: Any | None = None, method: LinearizationMethod = "central"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, K, free) at the initial state, locked coordinates eliminated.

    M from Exudyn's mass matrix; ``K = -d(RHS)/dq`` by central differences of
    Exudyn's own ODE2 right-hand side (``MainSolverStatic.ComputeODE2RHS``, the
    residual the solvers use), symmetrised.  Why not
    ``mbs.ComputeLinearizedSystem``: (1) it leaves out the loads' Jacobian, and
    the preload is a dead load at the flank points whose Jacobian
    ``d(J^T F)/dq`` cancels the contacts' geometric stiffness (without it the
    rocking mode of a short nut came out 18 % low); (2) its forward differences
    with one relative step for all coordinates cannot serve translations
    (steps ~1e-11 m against approaches ~1e-6 m) and rotations (the same step in
    rad moves a flank point by 1e-13 m, at the round-off of its position) at
    once: pair frequencies split by ~1e-5.  Central differences with separate
    steps agree with the analytic linear model to ~1e-8.  ``method="exudyn"``:
    Exudyn's own one-sided Jacobian with the loads' Jacobian included (fast;
    ~2e-5 accurate).
    """
    exu = _exu()
    mbs = model.mbs
    ss = _static_settings() if ss is None else ss
    current = mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Current)
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, ss)  # current state := initial state
    n = solver.GetODE2size()
    solver.ComputeMassMatrix(mbs)
    m = np.array(solver.GetSystemMassMatrix()[:n, :n])
    free = np.setdiff1d(np.arange(n), model.locked_coordinates)
    if method == "exudyn":
        solver.ComputeJacobianODE2RHS(
            mbs, scalarFactor_ODE2=-1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0, computeLoadsJacobian=1
        )
        k = np.array(solver.GetSystemJacobian()[:n, :n])[np.ix_(free, free)]
        solver.FinalizeSolver(mbs, ss)
        mbs.systemData.SetSystemState(current, configuration=exu.ConfigurationType.Current)
        return m[np.ix_(free, free)], 0.5 * (k + k.T), free
    steps = _difference_steps(model, free)
    data = mbs.systemData
    config = exu.ConfigurationType.Current
    q0 = np.array(data.GetODE2Coordinates(configuration=config), dtype=float)

    def rhs(q: np.ndarray) -> np.ndarray:
        data.SetODE2Coordinates(q, configuration=config)
        solver.ComputeODE2RHS(mbs)
        return np.array(solver.GetSystemResidual()[:n])[free]

    k = np.empty((free.size, free.size))
    try:
        for column, (j, h) in enumerate(zip(free, steps)):
            q = q0.copy()
            q[j] = q0[j] + h
            plus = rhs(q)
            q[j] = q0[j] - h
            k[:, column] = (rhs(q) - plus) / (2.0 * h)
    finally:
        solver.FinalizeSolver(mbs, ss)
        mbs.systemData.SetSystemState(current, configuration=config)
    return m[np.ix_(free, free)], 0.5 * (k + k.T), free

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
        Leave out modes below the model's rigid-body limit
        (:func:`mbs_models.labels.rigid_body_limit_hz`)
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
        from .preload import solve_preload

        solve_preload(model, check_eigenvalues=False)
    m, k, free = _linearize(model, method=method)
    n_free = free.size
    limit_hz = rigid_body_limit_hz(np.diag(k), np.diag(m))
    limit = (2.0 * math.pi * limit_hz) ** 2
    want = min(n_free, count + (12 if drop_rigid_body_modes else 0))
    values, vectors = scipy.linalg.eigh(k, m, subset_by_index=[0, want - 1], driver="gvx", check_finite=False)
    rigid = np.abs(values) < limit
    if drop_rigid_body_modes:
        keep = np.flatnonzero(~rigid)[:count]
    else:
        keep = np.arange(min(count, values.size))
    freqs = np.where(rigid[keep], 0.0, np.sqrt(np.abs(values[keep])) / (2.0 * math.pi) * np.sign(values[keep]))
    shapes = np.zeros((m.shape[0] + model.locked_coordinates.size, keep.size))
    shapes[free] = vectors[:, keep]
    m_full = np.zeros((shapes.shape[0], shapes.shape[0]))
    m_full[np.ix_(free, free)] = m
    labels = [_label(model, shapes[:, i], float(freqs[i]), m_full, limit_hz) for i in range(keep.size)]
    return ExudynModes(freqs, labels, shapes, int(np.count_nonzero(rigid)))


def _label(model: ExudynModel, shape: np.ndarray, freq: float, mass: np.ndarray, rigid_limit_hz: float) -> str:
    """Mode label (:func:`mbs_models.labels.mode_label`, the linear model's labeller)
    from the kinetic-energy split on Exudyn's coordinates and the screw's deflection."""
    if model.mesh is None:  # the Hertz oscillator: one mode
        return "unstable" if freq <= -rigid_limit_hz else ("rigid-body" if freq < rigid_limit_hz else "oscillator")
    energy = shape * (mass @ shape)
    mbs = model.mbs
    groups = {
        "roller": float(sum(np.sum(energy[mbs.GetNodeODE2Index(n) + np.arange(6)]) for n in model.roller_nodes)),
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
    return mode_label(freq, groups, deflection, node_mass, model.mesh.node_z_m, model.design.nut_centre_m, rigid_limit_hz)
