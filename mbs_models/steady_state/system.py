"""The generic system of the harmonic balance, its static equilibrium and linearisation.

    M q'' + C q' + K q + G^T F(delta, delta') = f_static + b A cos(Omega t),
    delta = delta0 + G q,

with R coordinates q, n_c contacts with approach delta (positive = closed) and a
contact law F (:class:`.laws.ContactLaw`).  ``f_static`` is a constant generalised
force (the dead preload); it need not balance ``G^T F(delta0)`` at q = 0, the 0th
harmonic absorbs any static shift.  ``b`` is the shape of the excitation (a unit force)
and ``c_out`` the output row: the response is ``y = c_out . q``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from .elastic_friction import ElasticCoulombFriction
from .friction import ContactFriction
from .laws import ContactLaw
from .newton import NewtonOptions, NewtonResult, newton_solve
from .validation import as_matrix, as_vector, check_integer

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ContactSystem:
    """Matrices, contact kinematics, loads and law of the system (SI units).

    Attributes
    ----------
    mass_matrix, damping_matrix, stiffness_matrix : ndarray, shape (R, R)
        M [kg], C [N s/m], K [N/m] (or their generalised counterparts).
    gap_map : ndarray, shape (n_c, R)
        G: approach ``delta = delta0 + G q`` [m].
    approach0_m : ndarray, shape (n_c,)
        delta0, the approach at q = 0 [m].
    static_force_n : ndarray, shape (R,)
        f_static [N].
    excitation_shape : ndarray, shape (R,)
        b, multiplied by the force amplitude A [N].
    output_row : ndarray, shape (R,)
        c_out: response ``y = c_out . q``.
    law : ContactLaw
        Vectorised contact law (:mod:`.laws`).
    friction : ContactFriction, ElasticCoulombFriction or None
        Friction at the contacts: regularised Coulomb (:mod:`.friction`) or elastic
        Coulomb, a Jenkins element (:mod:`.elastic_friction`); None: frictionless.  Its
        tangent maps have the contacts of ``gap_map``.
    """

    mass_matrix: FloatArray
    damping_matrix: FloatArray
    stiffness_matrix: FloatArray
    gap_map: FloatArray
    approach0_m: FloatArray
    static_force_n: FloatArray
    excitation_shape: FloatArray
    output_row: FloatArray
    law: ContactLaw
    friction: ContactFriction | ElasticCoulombFriction | None = None

    def __post_init__(self) -> None:
        mass = np.atleast_2d(np.array(self.mass_matrix, dtype=float))
        if mass.ndim != 2 or mass.shape[0] != mass.shape[1] or mass.shape[0] < 1:
            raise ValueError(f"mass_matrix has shape {mass.shape}; allowed a square (R, R) array, R >= 1")
        r = mass.shape[0]
        gap = np.atleast_2d(np.array(self.gap_map, dtype=float))
        if gap.ndim != 2 or gap.shape[1] != r or gap.shape[0] < 1:
            raise ValueError(f"gap_map has shape {gap.shape}; allowed (n_c, {r}) with n_c >= 1")
        n_c = gap.shape[0]
        values = {
            "mass_matrix": as_matrix("mass_matrix", mass, r, r),
            "damping_matrix": as_matrix("damping_matrix", np.atleast_2d(self.damping_matrix), r, r),
            "stiffness_matrix": as_matrix("stiffness_matrix", np.atleast_2d(self.stiffness_matrix), r, r),
            "gap_map": as_matrix("gap_map", gap, n_c, r),
            "approach0_m": as_vector("approach0_m", np.atleast_1d(self.approach0_m), n_c),
            "static_force_n": as_vector("static_force_n", np.atleast_1d(self.static_force_n), r),
            "excitation_shape": as_vector("excitation_shape", np.atleast_1d(self.excitation_shape), r),
            "output_row": as_vector("output_row", np.atleast_1d(self.output_row), r),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)
        if not callable(getattr(self.law, "evaluate", None)):
            raise ValueError("law must have a method evaluate(delta, rate) -> (force, dforce_ddelta, dforce_drate)")
        if self.friction is not None:
            if not isinstance(self.friction, (ContactFriction, ElasticCoulombFriction)):
                raise ValueError("friction must be a ContactFriction, an ElasticCoulombFriction or None")
            if self.friction.tangent_maps.shape[1:] != (n_c, r):
                raise ValueError(f"friction.tangent_maps has shape {self.friction.tangent_maps.shape}; "
                                 f"allowed (2, {n_c}, {r}) (the contacts and coordinates of gap_map)")
        count = getattr(self.law, "contact_count", n_c)
        if count != n_c:
            raise ValueError(f"law has {count} contacts; allowed {n_c} (the rows of gap_map)")
        try:
            np.linalg.cholesky(0.5 * (mass + mass.T))
        except np.linalg.LinAlgError:
            raise ValueError("mass_matrix must be symmetric positive definite") from None
        if not np.any(values["excitation_shape"]):
            raise ValueError("excitation_shape is all zero; allowed a non-zero force shape")

    @property
    def coordinate_count(self) -> int:
        """R."""
        return int(self.mass_matrix.shape[0])

    @property
    def contact_count(self) -> int:
        """n_c."""
        return int(self.gap_map.shape[0])

    @cached_property
    def gap_outer(self) -> FloatArray:
        """``G[c, r] G[c, s]`` as an (n_c, R*R) array: ``w @ gap_outer`` is ``G^T diag(w) G``."""
        g = self.gap_map
        return (g[:, :, None] * g[:, None, :]).reshape(g.shape[0], -1)

    def contact_forces(self, q: FloatArray, v: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Law output at one state: ``(F, dF/ddelta, dF/drate)``, each (n_c,)."""
        delta = self.approach0_m + self.gap_map @ q
        rate = np.zeros_like(delta) if v is None else self.gap_map @ v
        force, stiffness, damping = self.law.evaluate(delta[None, :], rate[None, :])
        return force[0], stiffness[0], damping[0]

    def static_residual(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``K q + G^T F(delta0 + G q, 0) - f_static`` [N] and its Jacobian."""
        force, stiffness, _ = self.contact_forces(q)
        residual = self.stiffness_matrix @ q + self.gap_map.T @ force - self.static_force_n
        jacobian = self.stiffness_matrix + (stiffness @ self.gap_outer).reshape(q.size, q.size)
        return residual, jacobian

    @cached_property
    def force_scale_n(self) -> float:
        """Reference force for residual tolerances: ``max(||f_static||, ||G^T F(delta0)||, 1e-300)`` [N]."""
        force, _, _ = self.contact_forces(np.zeros(self.coordinate_count))
        return float(max(np.linalg.norm(self.static_force_n), np.linalg.norm(self.gap_map.T @ force), 1e-300))


@dataclass(frozen=True, eq=False)
class Linearisation:
    """Static equilibrium and the tangent matrices there.

    Attributes
    ----------
    static_q : ndarray, shape (R,)
    stiffness_matrix : ndarray, shape (R, R)
        ``K + G^T diag(dF/ddelta) G`` at the equilibrium [N/m].
    damping_matrix : ndarray, shape (R, R)
        ``C + G^T diag(dF/drate) G`` at the equilibrium [N s/m].
    converged : bool
    message : str
    """

    static_q: FloatArray
    stiffness_matrix: FloatArray
    damping_matrix: FloatArray
    converged: bool
    message: str


def static_equilibrium(system: ContactSystem, options: NewtonOptions = NewtonOptions()) -> NewtonResult:
    """Solve ``K q + G^T F(delta0 + G q, 0) = f_static`` by damped Newton from q = 0.

    The residual is scaled by :attr:`ContactSystem.force_scale_n`, the unknowns by
    ``||f_static|| / ||K_t||`` (a static displacement scale); ``x`` of the result is q [m].
    """
    _, k0 = system.static_residual(np.zeros(system.coordinate_count))
    f_scale = system.force_scale_n
    stiffness_norm = max(float(np.linalg.norm(k0, 2)), 1e-300)
    q_scale = max(f_scale / stiffness_norm, 1e-300)

    def fun(x: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        residual, jacobian = system.static_residual(x * q_scale)
        return residual / f_scale, (jacobian * (q_scale / f_scale) if need_jacobian else None)

    solved = newton_solve(fun, np.zeros(system.coordinate_count), options)
    return NewtonResult(solved.x * q_scale, solved.converged, solved.criterion, solved.iterations,
                        solved.residual_norm, solved.jacobian, solved.evaluations, solved.message)


def linearise(system: ContactSystem, options: NewtonOptions = NewtonOptions()) -> Linearisation:
    """Static equilibrium and tangent stiffness and damping there (contact rates zero)."""
    solved = static_equilibrium(system, options)
    q = solved.x
    _, stiffness, damping = system.contact_forces(q, np.zeros_like(q))
    r = system.coordinate_count
    k_t = system.stiffness_matrix + (stiffness @ system.gap_outer).reshape(r, r)
    c_t = system.damping_matrix + (damping @ system.gap_outer).reshape(r, r)
    return Linearisation(q, k_t, c_t, solved.converged, solved.message)


def linear_modes(system: ContactSystem, linearisation: Linearisation | None = None) -> tuple[FloatArray, FloatArray]:
    """Undamped modes of the linearised system: ``(omega [rad/s], mass-normalised shapes (R, R))``.

    ``K_t phi = omega^2 M phi`` (symmetric parts), ascending; negative eigenvalues give
    omega = -sqrt(|lambda|) (an unstable equilibrium).
    """
    lin = linearise(system) if linearisation is None else linearisation
    k = 0.5 * (lin.stiffness_matrix + lin.stiffness_matrix.T)
    m = 0.5 * (system.mass_matrix + system.mass_matrix.T)
    eigenvalues, shapes = scipy.linalg.eigh(k, m)
    omega = np.sign(eigenvalues) * np.sqrt(np.abs(eigenvalues))
    return omega, shapes


def linear_response(system: ContactSystem, linearisation: Linearisation, omega_rad_s: float,
                    force_amplitude_n: float) -> np.ndarray:
    """Complex amplitude X of ``q = Re(X exp(i Omega t))`` of the linearised system [m]."""
    dynamic = (linearisation.stiffness_matrix - omega_rad_s**2 * system.mass_matrix
               + 1j * omega_rad_s * linearisation.damping_matrix)
    return np.linalg.solve(dynamic, force_amplitude_n * system.excitation_shape.astype(complex))


def mode_index_check(system: ContactSystem, mode: int) -> int:
    """Mode index in [0, R - 1]."""
    return check_integer("mode", mode, 0, system.coordinate_count - 1)


def as_shape(system: ContactSystem, shape: ArrayLike) -> FloatArray:
    """A mode shape vector (R,), finite and non-zero."""
    vector = as_vector("mode", shape, system.coordinate_count)
    if not np.any(vector):
        raise ValueError("mode is an all-zero vector; allowed a non-zero shape")
    return vector
