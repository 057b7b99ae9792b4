"""The preloaded PRSA as a second-order system with unilateral contacts, full or reduced.

The equations of motion about the preloaded static state (coordinates ``q`` from
that state, the linear model's DOF with the supports eliminated)::

    M q'' + C_s q' + K_s q + G^T F(delta0 + G q, G q') = G^T F0 + b f(t)

* ``M`` -- the linear model's mass (beam, rollers, nut, added masses);
* ``K_s``, ``C_s`` -- everything but the contacts: the beam, carrier springs, nut
  mount, end supports, and the beam's Rayleigh damping (the linear model's K and C
  minus the contact springs ``sum k_t g g^T`` and dampers ``sum c g g^T``);
* ``G`` -- the contact approach map (:func:`mbs_models.linear.contact_approach_maps`:
  screw sides, then nut sides; study form: the series springs), the same
  linearised kinematics ``delta = delta0 + G q`` as the Exudyn vectorized contacts;
* ``F`` -- the unilateral Hertz law of every contact
  (:func:`mbs_models.contacts.contact_law_set`, the Exudyn model's law), ``delta0``
  the approach at which each carries its preload ``F0``, and ``G^T F0`` the dead
  preload, in balance at ``q = 0``;
* ``b`` -- the unit force at the force point, ``c`` -- the response row at the sensor.

Linearised at ``q = 0`` this is exactly the linear model (``K_s + G^T diag(k_t) G =
K``, ``C_s + G^T diag(c) G = C``); a test checks it.  :func:`reduce_contact_system`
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
from .linear import LinearModel, contact_approach_maps
from .reduction import Reduction, modal_reduction


@dataclass(frozen=True, eq=False)
class ContactSystem:
    """Matrices and contact data of the system above (SI units).

    Attributes
    ----------
    mass, damping, stiffness : ndarray, shape (n, n)
        ``M``, ``C_s``, ``K_s`` (contacts excluded).
    gap_map : ndarray, shape (n_c, n)
        ``G``.
    preload_approach_m : ndarray, shape (n_c,)
        ``delta0``.
    law : ContactLawSet
    static_force : ndarray, shape (n,)
        ``G^T F0``.
    force_shape, response_row : ndarray, shape (n,)
        ``b`` and ``c``.
    contact_side : ndarray of str, shape (n_c,)
        ``"screw"``, ``"nut"`` or ``"series"`` per contact.
    reduction : Reduction or None
        The basis (``q_full_free = T eta``) when reduced.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    gap_map: np.ndarray
    preload_approach_m: np.ndarray
    law: ContactLawSet
    static_force: np.ndarray
    force_shape: np.ndarray
    response_row: np.ndarray
    contact_side: np.ndarray
    reduction: Reduction | None = None

    @property
    def size(self) -> int:
        return int(self.mass.shape[0])

    @property
    def contact_count(self) -> int:
        return int(self.gap_map.shape[0])

    def tangent_stiffness(self) -> np.ndarray:
        """``K_s + G^T diag(k_t) G`` at the preload (the linear model's K)."""
        _, k_t, _ = self.law.evaluate(self.preload_approach_m)
        return self.stiffness + self.gap_map.T @ (k_t[:, None] * self.gap_map)

    def tangent_damping(self) -> np.ndarray:
        """``C_s + G^T diag(c) G`` at the preload (the linear model's C)."""
        _, _, c = self.law.evaluate(self.preload_approach_m, np.zeros(self.contact_count))
        return self.damping + self.gap_map.T @ (c[:, None] * self.gap_map)

    def receptance(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Linear receptance ``c (K - w^2 M + i w C)^-1 b`` at the preload [m/N]."""
        k, c = self.tangent_stiffness(), self.tangent_damping()
        out = np.empty(np.size(frequency_hz), dtype=complex)
        for i, f in enumerate(np.atleast_1d(frequency_hz)):
            w = 2.0 * np.pi * float(f)
            out[i] = self.response_row @ np.linalg.solve(k - w**2 * self.mass + 1j * w * c, self.force_shape)
        return out


def preload_approach_m(law: ContactLawSet) -> np.ndarray:
    """Approach at which each contact of ``law`` carries its preload: ``(F0 / k)^(2/3)``
    plus ``F0 / k_L`` with a series compliance."""
    hertz = (law.preload_n / law.stiffness_coefficient_n_per_m1p5) ** (2.0 / 3.0)
    if law.series_stiffness_n_per_m is None:
        return hertz
    return hertz + law.preload_n / law.series_stiffness_n_per_m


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
    _, k_t, _ = law.evaluate(delta0)
    _, _, c = law.evaluate(delta0, np.zeros(law.count))
    m_red, k_red = model.reduced()
    c_red = model.reduced_damping()
    k_s = k_red - gap.T @ (k_t[:, None] * gap)
    c_s = c_red - gap.T @ (c[:, None] * gap)
    side = np.array(["series"] * screw.shape[0] if nut.shape[0] == 0 else ["screw"] * screw.shape[0] + ["nut"] * nut.shape[0])
    return ContactSystem(
        mass=m_red,
        damping=0.5 * (c_s + c_s.T),
        stiffness=0.5 * (k_s + k_s.T),
        gap_map=gap,
        preload_approach_m=delta0,
        law=law,
        static_force=gap.T @ law.preload_n,
        force_shape=np.asarray(force_row, dtype=float)[free],
        response_row=np.asarray(response_row, dtype=float)[free],
        contact_side=side,
    )


def reduce_contact_system(system: ContactSystem, modes: int, static_corrections: bool = True) -> ContactSystem:
    """Project ``system`` on the lowest ``modes`` modes of its preloaded tangent system
    plus (``static_corrections``) the static correction modes of the force shape and
    the sensor row (:func:`mbs_models.reduction.modal_reduction`)."""
    modes = check_integer("modes", modes, 1, system.size)
    loads = np.stack([system.force_shape, system.response_row], axis=1) if static_corrections else None
    basis = modal_reduction(system.mass, system.tangent_stiffness(), modes, static_loads=loads).basis
    return project_contact_system(system, basis)


def project_contact_system(system: ContactSystem, basis: np.ndarray) -> ContactSystem:
    """``q = T eta``: every matrix and row projected on the columns of ``basis``."""
    t = np.asarray(basis, dtype=float)
    sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
    m_r, k_r, c_r = sym(t.T @ system.mass @ t), sym(t.T @ system.stiffness @ t), sym(t.T @ system.damping @ t)
    k_tan = sym(t.T @ system.tangent_stiffness() @ t)
    w2 = np.linalg.eigvalsh(np.linalg.solve(m_r, k_tan)) if t.shape[1] <= 400 else np.zeros(0)
    frequencies = np.sqrt(np.maximum(np.sort(w2.real), 0.0)) / (2.0 * np.pi)
    reduction = Reduction(t, m_r, k_tan, sym(t.T @ system.tangent_damping() @ t), "modal", t.shape[1], 0, frequencies)
    return replace(
        system,
        mass=m_r,
        damping=c_r,
        stiffness=k_r,
        gap_map=system.gap_map @ t,
        static_force=t.T @ system.static_force,
        force_shape=t.T @ system.force_shape,
        response_row=system.response_row @ t,
        reduction=reduction,
    )
