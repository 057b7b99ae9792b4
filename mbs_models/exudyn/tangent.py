"""The tangent system of an Exudyn model at its current state: mass and stiffness matrices of
the free coordinates by central differences or by Exudyn's own Jacobian
(:func:`_linearize`).  Used by the preload solve (its eigenvalue check), the energy
fractions and the linearised modes.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

LinearizationMethod = Literal["central", "exudyn"]



from .system import _exu, _static_settings
from .types import ExudynModel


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
    if model.motor_node is not None:  # the rotor angle: a rotation
        rotating[mbs.GetNodeODE2Index(model.motor_node)] = True
        steps[rotating[free]] = translation / lever
    if model.reduced_screw is not None:
        by_node = np.abs(model.reduced_screw.basis).reshape(-1, 5, model.reduced_screw.size)
        reach = np.maximum(by_node[:, :3].max(axis=(0, 1)), lever * by_node[:, 3:].max(axis=(0, 1)))
        if model.reduced_screw.torsion_basis is not None:  # the twist moves a flank point by r phi
            reach = np.maximum(reach, lever * np.abs(model.reduced_screw.torsion_basis).max(axis=0))
        per_coordinate = np.full(model.ode2_size, np.nan)
        per_coordinate[model.screw_modal_index()] = translation / reach
        modal = ~np.isnan(per_coordinate[free])
        steps[modal] = per_coordinate[free][modal]
    return steps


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
