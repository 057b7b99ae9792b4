"""The preloaded PRSA as a second-order system with unilateral contacts, full or reduced.

The equations of motion about the preloaded static state (coordinates ``q`` from
that state, the linear model's DOF with the supports eliminated)::

    M q'' + C_s q' + K_s q + G^T F(delta0 + G q, G q') = G^T F0 + b f(t)

* ``M`` -- the linear model's mass (beam, rollers, nut, added masses);
* ``K_s``, ``C_s`` -- everything but the contacts: the beam, carrier springs, nut
  mount, end supports, and the beam's Rayleigh damping (the linear model's K and C
  minus the contact springs ``sum k_t g g^T`` and dampers ``sum c g g^T``);
* ``G`` -- the contact approach map (:func:`mbs_models.contact_loss.contact_approach_maps`:
  screw sides, then nut sides; study form: the series springs), the same
  linearised kinematics ``delta = delta0 + G q`` as the Exudyn vectorized contacts;
* ``F`` -- the unilateral Hertz law of every contact
  (:func:`mbs_models.contacts.contact_law_set`, the Exudyn model's law), ``delta0``
  the approach at which each carries its preload ``F0``, and ``G^T F0`` the dead
  preload, in balance at ``q = 0``;
* ``b`` -- the unit force at the force point, ``c`` -- the response row at the sensor.

The result is a :class:`mbs_models.steady_state.ContactSystem` (the harmonic
balance's system) whose law is the project's :class:`contact_laws.ContactLawSet`.
Linearised at ``q = 0`` it is exactly the linear model (``K_s + G^T diag(k_t) G = K``,
``C_s + G^T diag(c) G = C``); a test checks it.  :func:`reduce_contact_system`
projects it on a :mod:`mbs_models.reduction` basis (the preloaded system's lowest
modes plus static correction modes for the force and the sensor), ``q = T eta``:
the harmonic balance solves the reduced system, and the reduced Exudyn screw uses
the same building block.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from contact_laws import ContactLawSet

from .checks import check_integer
from .contacts import contact_law_set
from .linear import LinearModel
from .contact_loss import contact_approach_maps
from .reduction import Reduction, modal_reduction
from .steady_state import ContactSystem


@dataclass(frozen=True, eq=False)
class ReducedContactSystem:
    """A contact system projected on a basis: ``q_free = basis @ eta``.

    Attributes
    ----------
    system : ContactSystem
        The reduced system (coordinates eta).
    reduction : Reduction
        The basis and the reduced tangent matrices and frequencies.
    """

    system: ContactSystem
    reduction: Reduction

    def expand(self, eta: np.ndarray) -> np.ndarray:
        """Free DOF of the linear model from reduced coordinates (R,) or (R, k)."""
        return self.reduction.expand(eta)


def preload_approach_m(law: ContactLawSet) -> np.ndarray:
    """Approach at which each contact of ``law`` carries its preload: ``(F0 / k)^(2/3)``
    plus ``F0 / k_L`` with a series compliance."""
    hertz = (law.preload_n / law.stiffness_coefficient_n_per_m1p5) ** (2.0 / 3.0)
    if law.series_stiffness_n_per_m is None:
        return hertz
    return hertz + law.preload_n / law.series_stiffness_n_per_m


def contact_sides(model: LinearModel) -> np.ndarray:
    """``"screw"``/``"nut"`` (roller form) or ``"series"`` (study form) for every contact row."""
    n = model.contacts.count
    return np.array(["series"] * n if model.options.form == "study" else ["screw"] * n + ["nut"] * n)


def contact_system(model: LinearModel, force_row: np.ndarray, response_row: np.ndarray) -> ContactSystem:
    """The full (unreduced) contact system of a linear model.

    Parameters
    ----------
    model : LinearModel
        Any form; the supports' fixed DOF are eliminated.
    force_row, response_row : ndarray, shape (ndof_full,)
        Unit force shape ``b`` and output row ``c`` on the full DOF vector (e.g.
        ``direction @ model.point_map(z)``).
    """
    if model.options.bare:
        raise ValueError("the bare screw has no contacts")
    free = model.free
    screw, nut = contact_approach_maps(model)
    gap = np.vstack([screw, nut])[:, free]
    law = contact_law_set(model.contacts, model.options)
    if law.count != gap.shape[0]:  # pragma: no cover - a programming error
        raise RuntimeError(f"{law.count} contact laws for {gap.shape[0]} gap rows")
    delta0 = preload_approach_m(law)
    _, k_t, c = law.evaluate(delta0, np.zeros(law.count))
    m_red, k_red = model.reduced()
    c_red = model.reduced_damping()
    k_s = k_red - gap.T @ (k_t[:, None] * gap)
    c_s = c_red - gap.T @ (c[:, None] * gap)
    return ContactSystem(
        mass_matrix=m_red,
        damping_matrix=0.5 * (c_s + c_s.T),
        stiffness_matrix=0.5 * (k_s + k_s.T),
        gap_map=gap,
        approach0_m=delta0,
        static_force_n=gap.T @ law.preload_n,
        excitation_shape=np.asarray(force_row, dtype=float)[free],
        output_row=np.asarray(response_row, dtype=float)[free],
        law=law,
    )


def tangent_matrices(system: ContactSystem) -> tuple[np.ndarray, np.ndarray]:
    """``(K_s + G^T diag(k_t) G, C_s + G^T diag(c) G)`` at ``q = 0`` (the preloaded state)."""
    _, k_t, c = system.contact_forces(np.zeros(system.coordinate_count), np.zeros(system.coordinate_count))
    g = system.gap_map
    return system.stiffness_matrix + g.T @ (k_t[:, None] * g), system.damping_matrix + g.T @ (c[:, None] * g)


def receptance(system: ContactSystem, frequency_hz: np.ndarray) -> np.ndarray:
    """Linear receptance ``c (K_t - w^2 M + i w C_t)^-1 b`` at the preloaded state [m/N]."""
    k, c = tangent_matrices(system)
    out = np.empty(np.size(frequency_hz), dtype=complex)
    for i, f in enumerate(np.atleast_1d(frequency_hz)):
        w = 2.0 * np.pi * float(f)
        out[i] = system.output_row @ np.linalg.solve(k - w**2 * system.mass_matrix + 1j * w * c, system.excitation_shape)
    return out


def reduce_contact_system(system: ContactSystem, modes: int, static_corrections: bool = True) -> ReducedContactSystem:
    """Project ``system`` on the lowest ``modes`` modes of its preloaded tangent system
    plus (``static_corrections``) the static correction modes of the force shape and
    the sensor row (:func:`mbs_models.reduction.modal_reduction`)."""
    modes = check_integer("modes", modes, 1, system.coordinate_count)
    loads = np.stack([system.excitation_shape, system.output_row], axis=1) if static_corrections else None
    k_t, c_t = tangent_matrices(system)
    reduction = modal_reduction(system.mass_matrix, k_t, modes, static_loads=loads, damping=c_t)
    return ReducedContactSystem(project_contact_system(system, reduction.basis), reduction)


def project_contact_system(system: ContactSystem, basis: np.ndarray) -> ContactSystem:
    """``q = T eta``: every matrix and row projected on the columns of ``basis``."""
    t = np.asarray(basis, dtype=float)
    sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
    return replace(
        system,
        mass_matrix=sym(t.T @ system.mass_matrix @ t),
        damping_matrix=sym(t.T @ system.damping_matrix @ t),
        stiffness_matrix=sym(t.T @ system.stiffness_matrix @ t),
        gap_map=system.gap_map @ t,
        static_force_n=t.T @ system.static_force_n,
        excitation_shape=t.T @ system.excitation_shape,
        output_row=system.output_row @ t,
    )
