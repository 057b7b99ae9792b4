"""Static preload of an Exudyn model: interference continuation and checks (:func:`solve_preload`)."""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
import scipy.linalg

from .system import INTERFERENCE_FRACTION, _check_positive, _static_settings
from .tangent import _linearize
from .types import ExudynModel, PreloadResult, _state_vectors


def _set_interference(model: ExudynModel, interference_m: np.ndarray) -> None:
    """Set g0 of every Hertz connector (``stiffness[2]``); the linear law has none."""
    if model.contact_law != "hertz":
        return
    if model._vectorized is not None:
        model._vectorized.interference_m = np.asarray(interference_m, dtype=float).copy()
        model._state.interference_m = model._vectorized.interference_m.copy()
        return
    mbs = model.mbs
    forces = model._forces
    objects = model.screw_side_contacts + model.nut_side_contacts
    for obj, k, c, g in zip(objects, forces.coefficient, forces.damping_n_s_per_m, interference_m):
        mbs.SetObjectParameter(obj, "stiffness", [float(k), float(c), float(g)])
    model._state.interference_m = np.asarray(interference_m, dtype=float).copy()

def _solve_static(model: ExudynModel, tolerances: Sequence[tuple[float, float]]) -> int:
    """``SolveStatic(updateInitialValues=True)`` with the first tolerances that
    converge; returns the Newton steps.  The residual stalls at a round-off
    floor that grows with the stiffness of the elements (about 1e-7 N for the
    reduced test models, 3e-5 N for the 0.4 mm elements of the full model), so
    a tighter goal is tried first and relaxed by 100 if it cannot be met."""
    mbs = model.mbs
    errors = []
    for relative, absolute in tolerances:
        ss = _static_settings(relative, absolute)
        ss.staticSolver.adaptiveStep = False
        ss.staticSolver.newton.maxIterations = 25
        try:
            if mbs.SolveStatic(ss, updateInitialValues=True) is not False:
                return int(mbs.sys["staticSolver"].it.newtonStepsCount)
            errors.append(f"no convergence at relTol={relative:g}, absTol={absolute:g}")
        except Exception as error:  # exudyn.SolverError
            errors.append(f"relTol={relative:g}, absTol={absolute:g}: {error}")
    raise RuntimeError("static preload solve failed: " + "; ".join(errors))


def solve_preload(
    model: ExudynModel,
    *,
    relative_tolerance: float = 1e-6,
    absolute_tolerance: float = 1e-6,
    check_eigenvalues: bool = True,
) -> PreloadResult:
    """Static equilibrium under the preload, then make it the initial state.

    Interference continuation (module docstring): solve with ``g0 = g_s + 0.5
    (a - g_s)`` (``a`` the expected approach of every contact, ``g_s`` its static
    interference: 0 for a uniform single-flank preload, the offsets of a
    non-uniform load share, or the whole approach for opposed flanks), then with
    ``g0 = g_s`` from that state; ``SolveStatic(updateInitialValues=True)``.  Checks
    the static displacement against the contact laws' secant deflection, the
    contact forces against ``ContactSet.preload_n`` and the eigenvalues of the
    linearised system for negative values.

    Parameters
    ----------
    relative_tolerance, absolute_tolerance : float
        Newton goals of the static solver (absolute: the residual norm in N as
        Exudyn defines it); relaxed by 100 once if they cannot be met.  Newton
        converges quadratically here, so the step that meets 1e-6 relative
        already lands at the round-off floor (about 1e-7 of the initial residual).
    check_eigenvalues : bool
        Linearise and compute the lowest eigenvalues (dense).

    Raises
    ------
    RuntimeError
        If the static solve does not converge.
    """
    if model.options is not None and model.options.bare:
        raise ValueError("the bare screw has no preload")
    _check_positive("relative_tolerance", relative_tolerance)
    _check_positive("absolute_tolerance", absolute_tolerance)
    tolerances = [(relative_tolerance, absolute_tolerance), (100.0 * relative_tolerance, 100.0 * absolute_tolerance)]
    started = time.perf_counter()
    iterations = [0, 0]
    fractions = (INTERFERENCE_FRACTION, 0.0) if model.contact_law == "hertz" else (0.0,)
    expected = model._expected_approach_m
    static = np.zeros_like(expected) if model._static_interference_m is None else model._static_interference_m
    for i, fraction in enumerate(fractions):
        _set_interference(model, static + fraction * (expected - static))
        iterations[i + 2 - len(fractions)] = _solve_static(model, tolerances)
    elapsed = time.perf_counter() - started

    forces = model.contact_forces_n("initial")
    n_screw = len(model.screw_side_contacts)
    q, _ = _state_vectors(model, "initial")
    lowest, negatives = math.nan, 0
    if check_eigenvalues:
        m, k, _ = _linearize(model)
        values = scipy.linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, min(20, k.shape[0]) - 1])
        lowest = float(values[0])
        if lowest < 0.0:
            values = scipy.linalg.eigh(k, m, eigvals_only=True)
        negatives = int(np.count_nonzero(values < -((2.0 * math.pi) ** 2)))
    result = PreloadResult(
        displacement_m=_preload_displacement(model, q),
        expected_displacement_m=model._expected_displacement_m,
        screw_side_forces_n=forces[:n_screw],
        nut_side_forces_n=forces[n_screw:],
        expected_forces_n=model._expected_preload_n,
        lowest_eigenvalue_rad2_per_s2=lowest,
        negative_eigenvalues=negatives,
        newton_iterations=(iterations[0], iterations[1]),
        solve_time_s=elapsed,
        displacement_scale_m=_displacement_scale_m(model),
        expected_nut_side_forces_n=model._expected_nut_preload_n,
    )
    model._state.preload = result
    return result


def _displacement_scale_m(model: ExudynModel) -> float:
    """Mean expected approach over sin(beta) [m] (the scale of a displacement error)."""
    approach = model._expected_approach_m
    if model.design is None or approach.size == 0:
        return float(np.mean(approach)) if approach.size else math.nan
    return float(np.mean(approach)) / math.sin(model.design.contact_angle_rad)


def _preload_displacement(model: ExudynModel, q: np.ndarray) -> float:
    """Mean axial displacement of the engaged screw nodes (oscillator: the mass)."""
    mbs = model.mbs
    if model.mesh is None:
        return float(q[mbs.GetNodeODE2Index(model.screw_nodes[0]) + 2])
    nodes = [model.mesh.node_at(float(z)) for z in model.mesh.thread_z_m]
    nodes = [n for n in nodes if n is not None] or list(range(model.mesh.node_count))
    return float(np.mean(model.screw_displacements_m(q)[nodes, 2]))
