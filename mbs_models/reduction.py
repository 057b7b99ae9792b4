"""Modal and component-mode reduction of linear models (shared by the harmonic
balance and the reduced Exudyn screw).

A reduction is a basis ``T`` (n x R) with ``q = T eta``; the reduced matrices are
``T^T M T``, ``T^T C T``, ``T^T K T`` and a load ``f`` becomes ``T^T f``.  Two methods:

* :func:`modal_reduction` -- the lowest ``R`` normal modes of ``(K, M)`` plus
  *static correction modes* for given load shapes: the residual static response
  ``K^-1 f`` with the part in the kept modes removed (the residual-flexibility,
  or "modal acceleration", correction; Craig & Kurdila 2006, sec. 14.3; for a
  singular K the inertia-relief form with the rigid-body modes projected out).
  With the corrections the basis reproduces the static response to those loads
  exactly, which a truncated modal basis does not.
* :func:`craig_bampton` -- the Craig-Bampton component-mode synthesis (Craig &
  Bampton 1968): the *constraint modes* (the static shapes of unit boundary
  displacements, ``-K_ii^-1 K_ib``) and the lowest fixed-interface normal modes;
  the boundary coordinates stay physical.

Both bases are finally made M-orthonormal and, for :func:`modal_reduction`,
diagonalised (the reduced eigenproblem is solved once, so that every reduced
coordinate is a mode of the reduced system and the reduced frequencies are
available without a further solve).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import threadpoolctl

from .checks import check_integer


def _eigenvalue_scale(mass: np.ndarray, stiffness: np.ndarray) -> float:
    """``tr K / tr M`` [1/s^2]: a typical eigenvalue of ``(K, M)`` (between the lowest
    elastic and the highest one), the scale of the rigid-body test and of the
    regularisation of :func:`_static_response`."""
    return float(np.trace(stiffness) / np.trace(mass))


#: A mode with ``omega^2 < RIGID_BODY_TOLERANCE tr K / tr M`` counts as a rigid-body mode
#: (its eigenvalue is round-off: ~eps times the largest; e.g. the study mesh's steel
#: screw: tr K / tr M ~ (2e7 rad/s)^2, so below ~(3 Hz)^2).
RIGID_BODY_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class Reduction:
    """A reduction basis and the reduced matrices.

    Attributes
    ----------
    basis : ndarray, shape (n, R)
        ``q = basis @ eta``.
    mass, stiffness, damping : ndarray, shape (R, R)
        ``T^T M T``, ``T^T K T``, ``T^T C T`` (damping zero when no C was given).
    method : str
        ``"modal"`` or ``"craig-bampton"``.
    normal_modes : int
        Kept normal modes (fixed-interface modes for Craig-Bampton).
    static_modes : int
        Static correction modes (constraint modes for Craig-Bampton).
    frequencies_hz : ndarray, shape (R,)
        Natural frequencies of the reduced undamped system, ascending.
    """

    basis: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    method: str
    normal_modes: int
    static_modes: int
    frequencies_hz: np.ndarray

    @property
    def size(self) -> int:
        return int(self.basis.shape[1])

    def project_load(self, load: np.ndarray) -> np.ndarray:
        """``T^T f`` of a load vector (n,) or matrix (n, k)."""
        return self.basis.T @ load

    def project_map(self, rows: np.ndarray) -> np.ndarray:
        """``G T`` of an output or constraint map (k, n) or row (n,)."""
        return rows @ self.basis

    def expand(self, eta: np.ndarray) -> np.ndarray:
        """``T eta``: full coordinates of reduced ones (R,) or (R, k)."""
        return self.basis @ eta


def _check_square(name: str, matrix: np.ndarray, size: int) -> np.ndarray:
    matrix = np.asarray(matrix, dtype=float)
    if matrix.shape != (size, size):
        raise ValueError(f"{name} must be a ({size}, {size}) matrix, got shape {matrix.shape}")
    return matrix


def _orthonormal_reduction(
    basis: np.ndarray, mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray | None, drop_tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """M-orthonormalise a basis (dropping dependent columns) and diagonalise K on it.

    Returns (basis whose columns are the reduced system's mass-normalised modes,
    their frequencies in Hz).
    """
    m_r = basis.T @ mass @ basis
    m_r = 0.5 * (m_r + m_r.T)
    values, vectors = np.linalg.eigh(m_r)
    keep = values > drop_tolerance * values.max()
    basis = basis @ (vectors[:, keep] / np.sqrt(values[keep]))
    k_r = basis.T @ stiffness @ basis
    k_r = 0.5 * (k_r + k_r.T)
    omega2, modes = np.linalg.eigh(k_r)
    basis = basis @ modes
    omega2 = np.where(np.abs(omega2) < 1e-9 * max(float(np.abs(omega2).max()), 1.0), 0.0, omega2)
    return basis, np.sqrt(np.maximum(omega2, 0.0)) / (2.0 * math.pi)


def _reduced(basis: np.ndarray, mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray | None) -> tuple[np.ndarray, ...]:
    sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
    m_r = sym(basis.T @ mass @ basis)
    k_r = sym(basis.T @ stiffness @ basis)
    c_r = np.zeros_like(m_r) if damping is None else sym(basis.T @ damping @ basis)
    return m_r, k_r, c_r


def modal_reduction(
    mass: np.ndarray,
    stiffness: np.ndarray,
    modes: int,
    static_loads: np.ndarray | None = None,
    damping: np.ndarray | None = None,
    *,
    drop_tolerance: float = 1e-10,
) -> Reduction:
    """The lowest ``modes`` normal modes plus static correction modes for ``static_loads``.

    Parameters
    ----------
    mass, stiffness : ndarray, shape (n, n)
        Symmetric; M positive definite, K positive semi-definite.
    modes : int
        Normal modes kept, in [1, n].
    static_loads : ndarray, shape (n, s), optional
        Load shapes whose static response the basis must reproduce exactly
        (force points, sensor directions, contact load patterns).  Each gives the
        residual shape ``K^-1 f - Phi Omega^-2 Phi^T f`` (for a singular K the
        loads are first made self-equilibrated by removing their rigid-body part,
        and the response is taken orthogonal to the rigid-body modes: inertia
        relief).  Dependent shapes are dropped.
    damping : ndarray, shape (n, n), optional
        Projected as ``T^T C T``.
    drop_tolerance : float
        Relative eigenvalue of ``T^T M T`` below which a basis vector counts as dependent.

    Returns
    -------
    Reduction
        Basis columns are the mass-normalised modes of the reduced system.
    """
    m = np.asarray(mass, dtype=float)
    n = m.shape[0]
    m = _check_square("mass", m, n)
    k = _check_square("stiffness", stiffness, n)
    c = None if damping is None else _check_square("damping", damping, n)
    modes = check_integer("modes", modes, 1, n)
    with threadpoolctl.threadpool_limits(1):
        omega2, phi = scipy.linalg.eigh(k, m, subset_by_index=[0, modes - 1], driver="gvx", check_finite=False)
        columns = [phi]
        statics = 0
        if static_loads is not None:
            loads = np.asarray(static_loads, dtype=float).reshape(n, -1)
            rigid = omega2 < RIGID_BODY_TOLERANCE * _eigenvalue_scale(m, k)
            elastic = ~rigid
            # remove the rigid-body part of the loads (inertia relief) and the kept modes' static share
            phi_r = phi[:, rigid]
            loads_e = loads - m @ phi_r @ (phi_r.T @ loads) if phi_r.size else loads
            response = _static_response(k, m, loads_e, phi_r, _eigenvalue_scale(m, k))
            response -= phi[:, elastic] @ ((phi[:, elastic].T @ loads_e) / omega2[elastic][:, None])
            norms = np.sqrt(np.einsum("ij,ij->j", response, m @ response))
            scale = np.where(norms > 0.0, norms, 1.0)
            columns.append(response / scale)
            statics = loads.shape[1]
        basis = np.hstack(columns)
        basis, frequencies = _orthonormal_reduction(basis, m, k, c, drop_tolerance)
        m_r, k_r, c_r = _reduced(basis, m, k, c)
    return Reduction(basis, m_r, k_r, c_r, "modal", modes, basis.shape[1] - modes if statics else 0, frequencies)


def _static_response(
    stiffness: np.ndarray, mass: np.ndarray, loads: np.ndarray, rigid_modes: np.ndarray, scale: float = 1.0
) -> np.ndarray:
    """``K^-1 f`` for self-equilibrated loads; with rigid-body modes, the solution
    orthogonal (in M) to them, from the regularised ``(K + s M Phi_r Phi_r^T M)``.

    The regularised pencil has the eigenvalue ``s`` on the (M-normalised) rigid-body
    modes and keeps the elastic ones, so ``s = tr K / tr M`` (a typical elastic
    eigenvalue) keeps its condition that of the elastic spectrum; ``s = 1`` would
    make it ~1e-20 for a steel beam in SI units."""
    if rigid_modes.size:
        regular = stiffness + scale * (mass @ rigid_modes) @ (mass @ rigid_modes).T
        x = scipy.linalg.solve(regular, loads, assume_a="sym")
        return x - rigid_modes @ (rigid_modes.T @ mass @ x)
    return scipy.linalg.solve(stiffness, loads, assume_a="sym")


def craig_bampton(
    mass: np.ndarray,
    stiffness: np.ndarray,
    boundary: np.ndarray,
    modes: int,
    damping: np.ndarray | None = None,
) -> Reduction:
    """Craig-Bampton reduction with physical boundary coordinates ``boundary``.

    ``T = [[I, 0], [-K_ii^-1 K_ib, Phi_i]]`` in (boundary, interior) order,
    returned in the original coordinate order; ``Phi_i`` the lowest ``modes``
    normal modes of the interior with the boundary fixed (``modes = 0`` gives
    Guyan's static condensation).  The reduced coordinates are the boundary
    coordinates followed by the fixed-interface modal amplitudes (not re-diagonalised,
    so that the boundary stays physical: contacts and loads attach to it directly).
    ``frequencies_hz`` are those of the reduced system.
    """
    m = np.asarray(mass, dtype=float)
    n = m.shape[0]
    m = _check_square("mass", m, n)
    k = _check_square("stiffness", stiffness, n)
    c = None if damping is None else _check_square("damping", damping, n)
    b = np.unique(np.asarray(boundary, dtype=int))
    if b.size == 0 or b.min() < 0 or b.max() >= n:
        raise ValueError(f"boundary must hold coordinate indices in [0, {n - 1}], got {boundary!r}")
    interior = np.setdiff1d(np.arange(n), b)
    modes = check_integer("modes", modes, 0, interior.size)
    with threadpoolctl.threadpool_limits(1):
        k_ii = k[np.ix_(interior, interior)]
        constraint = -scipy.linalg.solve(k_ii, k[np.ix_(interior, b)], assume_a="sym")
        basis = np.zeros((n, b.size + modes))
        basis[b, np.arange(b.size)] = 1.0
        basis[np.ix_(interior, np.arange(b.size))] = constraint
        if modes:
            _, phi = scipy.linalg.eigh(k_ii, m[np.ix_(interior, interior)], subset_by_index=[0, modes - 1], driver="gvx")
            basis[np.ix_(interior, b.size + np.arange(modes))] = phi
        m_r, k_r, c_r = _reduced(basis, m, k, c)
        omega2 = scipy.linalg.eigh(k_r, m_r, eigvals_only=True)
    frequencies = np.sqrt(np.maximum(omega2, 0.0)) / (2.0 * math.pi)
    return Reduction(basis, m_r, k_r, c_r, "craig-bampton", modes, int(b.size), frequencies)
