"""Mechanical energy of an Exudyn model state (energy-balance checks)."""

from __future__ import annotations

import numpy as np

from .tangent import _linearize
from .types import EnergyTerms, ExudynModel, _state_vectors


# -- energy ------------------------------------------------------------------------------
def _energy_matrices(model: ExudynModel) -> tuple[np.ndarray, np.ndarray]:
    """(M, K_s) on all ODE2 coordinates: mass matrix, and the stiffness of
    everything but the contacts and the loads (central differences with the
    Hertz connectors deactivated and the loads set to zero)."""
    if model._state.energy_matrices is not None:
        return model._state.energy_matrices
    if model.contact_law != "hertz":
        raise ValueError("energy terms are implemented for contact_law='hertz' only")
    mbs = model.mbs
    if model._vectorized is not None:  # one object holds contacts and preload
        try:
            model._vectorized.active = False
            m, k, free = _linearize(model)
        finally:
            model._vectorized.active = True
        return _store_energy_matrices(model, m, k, free)
    objects = model.screw_side_contacts + model.nut_side_contacts
    vectors = [mbs.GetLoadParameter(load, "loadVector") for load in model.preload_loads]
    try:
        for obj in objects:
            mbs.SetObjectParameter(obj, "activeConnector", False)
        for load in model.preload_loads:
            mbs.SetLoadParameter(load, "loadVector", [0.0, 0.0, 0.0])
        m, k, free = _linearize(model)
    finally:
        for obj in objects:
            mbs.SetObjectParameter(obj, "activeConnector", True)
        for load, vector in zip(model.preload_loads, vectors):
            mbs.SetLoadParameter(load, "loadVector", vector)
    return _store_energy_matrices(model, m, k, free)


def _store_energy_matrices(
    model: ExudynModel, m: np.ndarray, k: np.ndarray, free: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n = model.ode2_size
    m_full, k_full = np.zeros((n, n)), np.zeros((n, n))
    m_full[np.ix_(free, free)] = m
    k_full[np.ix_(free, free)] = k
    model._state.energy_matrices = (m_full, k_full)
    return m_full, k_full


def mechanical_energy_j(model: ExudynModel, configuration: str = "current") -> EnergyTerms:
    """Energy terms of the ``"current"`` or ``"initial"`` state (:class:`EnergyTerms`).

    For energy-balance checks of free vibrations (no actuation, no damping):
    with ``spectral_radius = 1`` the generalized-alpha method is the trapezoidal
    rule, which conserves the energy of a linear system exactly.
    """
    m, k = _energy_matrices(model)
    q, v = _state_vectors(model, configuration)
    vectorized = model._vectorized
    if vectorized is not None:  # the kinematics the solver uses: delta = g0 + G q
        qo = q[vectorized.system_index]
        delta = vectorized.approaches_m(qo)
        contact = float(np.sum(vectorized.hertz.potential_j(delta)))
        return EnergyTerms(
            kinetic=0.5 * float(v @ m @ v),
            structural=0.5 * float(q @ k @ q),
            contact=contact,
            load=-float(vectorized.preload_force @ qo),
        )
    u, _ = model._kinematics.displacements(q)
    forces = model._forces
    delta = forces.approaches_m(u, model._state.interference_m)
    contact = float(np.sum(forces.hertz.potential_j(delta)))
    load = -float(np.sum(model._load_vectors * u[model._load_points])) if model._load_points.size else 0.0
    return EnergyTerms(
        kinetic=0.5 * float(v @ m @ v), structural=0.5 * float(q @ k @ q), contact=contact, load=load
    )
