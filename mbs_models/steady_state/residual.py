"""Harmonic-balance residual with its analytic Jacobian.

With ``Qmat`` (2H + 1, R) the Fourier coefficients of q (:mod:`.fourier`), the
Galerkin projection of the equation of motion on the basis is (Krack & Gross 2019,
eq. 3.11)

    R(Q, Omega, A) = S(Omega) Q + F_nl(Q, Omega) - F_ex(A) = 0,
    S(Omega) = kron(Omega^2 D^2, M) + kron(Omega D, C) + kron(I, K),
    F_ex     = f_static in the 0th harmonic + A b in the cosine of the 1st,

with ``F_nl`` from the AFT (:mod:`.aft`).  The derivatives are analytic:

    dR/dQ     = S(Omega) + K_nl + Omega B kron(D, I_R),
    dR/dOmega = kron(2 Omega D^2, M) Q + kron(D, C) Q + B kron(D, I_R) Q,
    dR/dA     = -(b in the cosine of the 1st harmonic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .aft import ContactSamples, contact_force_coefficients
from .fourier import FourierBasis
from .system import ContactSystem

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class HBEvaluation:
    """Residual and derivatives at one (Q, Omega, A).

    Attributes
    ----------
    residual : ndarray, shape (N,)
        R [N], N = R (2H + 1).
    jacobian : ndarray, shape (N, N) or None
        dR/dQ [N/m].
    d_omega : ndarray, shape (N,) or None
        dR/dOmega [N s].
    d_amplitude : ndarray, shape (N,)
        dR/dA (dimensionless).
    rate_matrix : ndarray, shape (N, N) or None
        B of :mod:`.aft` (needed by Hill's method).
    samples : ContactSamples
    """

    residual: FloatArray
    jacobian: FloatArray | None
    d_omega: FloatArray | None
    d_amplitude: FloatArray
    rate_matrix: FloatArray | None
    samples: ContactSamples


def excitation_coefficients(system: ContactSystem, basis: FourierBasis, force_amplitude_n: float) -> FloatArray:
    """``F_ex`` as a (2H + 1, R) matrix: f_static in row 0, A b in row 1 (cos Omega t)."""
    forcing = np.zeros((basis.size, system.coordinate_count))
    forcing[0] = system.static_force_n
    forcing[1] = force_amplitude_n * system.excitation_shape
    return forcing


def linear_dynamic_matrix(system: ContactSystem, basis: FourierBasis, omega_rad_s: float,
                          include_damping: bool = True) -> FloatArray:
    """``S(Omega) = kron(Omega^2 D^2, M) + kron(Omega D, C) + kron(I, K)`` (N, N).

    Assembled block by block (``D^2`` is diagonal, ``D`` has one 2 x 2 block per harmonic)
    on a kept copy of ``kron(I, K)``: the same products and sums as the Kronecker form, bit
    for bit, without forming three (N, N) products at every call.
    """
    r = system.coordinate_count
    d = basis.derivative
    s = _block_stiffness(system, basis).copy()
    mass_diagonal = np.diag(omega_rad_s**2 * (d @ d))
    for j in range(basis.size):
        block = slice(j * r, (j + 1) * r)
        s[block, block] += mass_diagonal[j] * system.mass_matrix
    if include_damping:
        scaled = omega_rad_s * d
        for i, j in zip(*np.nonzero(d)):
            s[i * r : (i + 1) * r, j * r : (j + 1) * r] += scaled[i, j] * system.damping_matrix
    return s


def _block_stiffness(system: ContactSystem, basis: FourierBasis) -> FloatArray:
    """``kron(I, K)`` on ``basis``, kept on the system for its last basis size."""
    cache = system.__dict__.setdefault("_block_stiffness_cache", {})
    value = cache.get(basis.size)
    if value is None:
        value = np.kron(np.eye(basis.size), system.stiffness_matrix)
        cache.clear()
        cache[basis.size] = value
    return value


def times_derivative(matrix: FloatArray, basis: FourierBasis, coordinates: int) -> FloatArray:
    """``matrix @ kron(D, I_R)`` without forming the Kronecker product."""
    n = matrix.shape[0]
    blocks = matrix.reshape(n, basis.size, coordinates)
    return np.einsum("ilr,lk->ikr", blocks, basis.derivative).reshape(n, -1)


def hb_residual(system: ContactSystem, basis: FourierBasis, coefficients: FloatArray, omega_rad_s: float,
                force_amplitude_n: float, *, jacobian: bool = True, include_damping: bool = True,
                crossing_correction: bool = True) -> HBEvaluation:
    """HB residual and (optionally) its derivatives, see the module docstring.

    Parameters
    ----------
    coefficients : ndarray, shape (N,)
        Q = ``Qmat.ravel()`` [m].
    omega_rad_s : float
        Excitation (response) frequency Omega [rad/s].
    force_amplitude_n : float
        A [N].
    include_damping : bool
        False drops C and evaluates the law at zero rate (the conservative system).
    crossing_correction : bool
        Exact treatment of force jumps at ``delta = 0`` between samples (:mod:`.aft`).
    """
    r = system.coordinate_count
    q = np.asarray(coefficients, dtype=float).reshape(basis.size, r)
    d = basis.derivative
    d2 = np.diag(d @ d)  # -h^2
    linear = omega_rad_s**2 * d2[:, None] * (q @ system.mass_matrix.T) + q @ system.stiffness_matrix.T
    velocity = d @ q
    if include_damping:
        linear += omega_rad_s * velocity @ system.damping_matrix.T
    aft = contact_force_coefficients(system, basis, q, omega_rad_s, jacobian=jacobian,
                                     include_rate=include_damping, crossing_correction=crossing_correction)
    residual = (linear + aft.force - excitation_coefficients(system, basis, force_amplitude_n)).ravel()
    d_amplitude = np.zeros(basis.size * r)
    d_amplitude[r : 2 * r] = -system.excitation_shape
    if not jacobian:
        return HBEvaluation(residual, None, None, d_amplitude, None, aft.samples)
    assert aft.stiffness is not None and aft.rate_matrix is not None
    dynamic = linear_dynamic_matrix(system, basis, omega_rad_s, include_damping)
    jac = dynamic + aft.stiffness + omega_rad_s * times_derivative(aft.rate_matrix, basis, r)
    d_omega = 2.0 * omega_rad_s * d2[:, None] * (q @ system.mass_matrix.T)
    if include_damping:
        d_omega = d_omega + velocity @ system.damping_matrix.T
    d_omega = d_omega.ravel() + aft.rate_matrix @ velocity.ravel()
    return HBEvaluation(residual, jac, d_omega, d_amplitude, aft.rate_matrix, aft.samples)
