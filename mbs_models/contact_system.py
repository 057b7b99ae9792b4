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

**Degenerate pairs are kept whole.**  The axisymmetric screw has pairs of equal
frequencies (the x and y versions of every lateral and bending mode, e.g. the 5343 Hz
pair of the default design's 10-mode basis).  A basis cut between the two modes of a
pair keeps one direction and not the other, so x and y motions are represented
unequally.  :func:`reduce_contact_system` therefore *adds the partner(s)*: while the next mode's frequency lies within
``PAIR_TOLERANCE`` (relative) of the last kept one, it is kept too.  Adding rather than
dropping keeps every mode the caller asked for (the basis only grows, by at most the
multiplicity of the cut cluster), so a convergence study in the number of modes stays
monotonic in its content.  ``ReducedContactSystem.requested_modes`` is the number asked
for, ``reduction.normal_modes`` the number kept.  (Measured on the default 300 N axial
branch, ``benchmarks/hbm_stability_convergence.py``: keeping the 5343 Hz partner moves
the Neimark-Sacker end by 0.01 Hz and the stable peak by less than 0.01 µm; the pair is
a 4-node bending mode, far from the critical lateral and 2-node bending motion.)

**Mode labels.**  With the linear model given, every basis column (a mode of the
reduced tangent system) is named by the project's labeller (:mod:`mbs_models.labels`
through :mod:`mbs_models.linear`): ``axial``, ``swing``, ``lateral``, ``bending (k
nodes)``, ... (``ReducedContactSystem.mode_labels``; the harmonic balance names the
critical motion of a bifurcation with them).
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
    requested_modes: int = 0
    mode_labels: tuple[str, ...] = ()

    @property
    def coordinate_names(self) -> tuple[str, ...] | None:
        """``"<label> <frequency> Hz"`` of every reduced coordinate (None without labels)."""
        if not self.mode_labels:
            return None
        return tuple(f"{label} {f:.1f} Hz" for label, f in zip(self.mode_labels, self.reduction.frequencies_hz))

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


#: Two modes whose frequencies differ by less than this (relative) are one degenerate
#: cluster, kept whole by :func:`reduce_contact_system` (the default design's pairs are
#: equal to 1e-12; a mistuned pair splits by more than 1e-4 and is two modes).
PAIR_TOLERANCE = 1e-6


def whole_cluster_count(frequencies_hz: np.ndarray, modes: int, tolerance: float = PAIR_TOLERANCE) -> int:
    """``modes`` raised until the cut does not split a cluster of (near-)equal frequencies.

    ``frequencies_hz`` ascending (at least ``modes``; a cut at its end is left as it is).
    """
    f = np.asarray(frequencies_hz, dtype=float)
    while modes < f.size and abs(f[modes] - f[modes - 1]) <= tolerance * max(abs(f[modes - 1]), 1e-300):
        modes += 1
    return modes


def reduce_contact_system(system: ContactSystem, modes: int, static_corrections: bool = True,
                          model: LinearModel | None = None) -> ReducedContactSystem:
    """Project ``system`` on the lowest ``modes`` modes of its preloaded tangent system
    (plus the partners of a degenerate pair cut by that number, module docstring)
    plus (``static_corrections``) the static correction modes of the force shape and
    the sensor row (:func:`mbs_models.reduction.modal_reduction`).  With ``model`` (the
    linear model ``system`` came from) the basis modes are labelled."""
    import scipy.linalg

    modes = check_integer("modes", modes, 1, system.coordinate_count)
    loads = np.stack([system.excitation_shape, system.output_row], axis=1) if static_corrections else None
    k_t, c_t = tangent_matrices(system)
    kept = modes
    n = system.coordinate_count
    if modes < n:
        top = min(n - 1, modes + 16)
        omega2 = scipy.linalg.eigh(k_t, system.mass_matrix, eigvals_only=True, subset_by_index=[0, top],
                                   driver="gvx", check_finite=False)
        kept = whole_cluster_count(np.sqrt(np.maximum(omega2, 0.0)) / (2.0 * np.pi), modes)
    reduction = modal_reduction(system.mass_matrix, k_t, kept, static_loads=loads, damping=c_t)
    labels = reduced_mode_labels(model, reduction) if model is not None else ()
    return ReducedContactSystem(project_contact_system(system, reduction.basis), reduction, modes, labels)


def reduced_mode_labels(model: LinearModel, reduction: Reduction) -> tuple[str, ...]:
    """The label of every basis column of a reduction of ``model``'s free DOF
    (:func:`mbs_models.linear.solve_modes`' labeller on the expanded shapes)."""
    from .labels import rigid_body_limit_hz
    from .linear import _energy_fractions, _label

    m_red, k_red = model.reduced()
    limit_hz = rigid_body_limit_hz(np.diag(k_red), np.diag(m_red))
    shapes = np.zeros((model.layout.total, reduction.size))
    shapes[model.free] = reduction.basis
    energy = _energy_fractions(model, shapes)
    return tuple(_label(model, shapes[:, i], float(reduction.frequencies_hz[i]), {k: v[i] for k, v in energy.items()},
                        limit_hz) for i in range(reduction.size))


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
        friction=None if system.friction is None else system.friction.project(t),
    )
