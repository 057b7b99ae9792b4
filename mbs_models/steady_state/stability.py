"""Stability of periodic solutions by Hill's method.

A perturbation ``y = exp(lambda t) p(tau)`` of a periodic solution, with p periodic,
satisfies in the Fourier basis the quadratic eigenproblem (Krack & Gross 2019,
sec. 3.6; von Groll & Ewins 2001)

    (Delta2 lambda^2 + Delta1 lambda + Delta0) v = 0,
    Delta0 = dR/dQ,
    Delta1 = kron(2 Omega D, M) + kron(I, C) + B,
    Delta2 = kron(I, M),

where B is the Fourier matrix of ``G^T diag(dF/drate(t)) G`` (:mod:`.aft`; it includes
the crossing correction's rate terms).  It is solved as the linear eigenproblem of the
companion matrix ``[[0, I], [-Delta2^-1 Delta0, -Delta2^-1 Delta1]]`` (size 2N,
N = R (2H + 1)).

Of its 2N eigenvalues only 2R approximate Floquet exponents; the others are copies
shifted by ``i k Omega`` (exponents are defined modulo ``i Omega``) or artefacts of the
truncation.  Two ranking criteria:

* ``"imaginary"`` (default; Lazarus & Thomas 2010, C. R. Mecanique 338:510): the
  eigenvalues with the smallest ``|Im lambda|`` first.  Cheap (eigenvalues only).
* ``"symmetry"`` (Lazarus & Thomas 2010, eigenvector criterion): the eigenvalues
  whose eigenvectors' complex-exponential spectra ``c_k`` are most centred first, i.e.
  with the smallest ``|sum k |c_k|^2 / sum |c_k|^2|``.  Needs eigenvectors (slower).

**Each exponent once** (:func:`select_once`).  Taking simply the first 2R of either
ranking can return two shifted copies of one exponent (``lambda`` and ``lambda +- i
Omega``) and drop another exponent: a mode above about ``(H + 1/2) Omega`` has no copy
inside the strip (its copies are ``i omega_j - i k Omega`` with ``|k| <= H``), so the 2R
smallest ``|Im|`` hold the low exponents' first shifted copies instead (on the default
PRSA branch, 8 of the 26 selected exponents were such copies at every point).  The ranked eigenvalues are
therefore accepted one by one, and a candidate is rejected when its value folded
into the strip ``-Omega/2 < Im <= Omega/2`` equals (within ``1e-4 Omega``) the folded
value of an accepted one while their imaginary parts differ by more than ``Omega /
2``: it is a shifted copy.  A genuinely repeated exponent (the x/y pairs of an
axisymmetric screw) has copies at the same unfolded value and is kept twice.  With
``"imaginary"`` the returned exponents are the folded representatives (``|Im| <=
Omega / 2``; the real part, and so the multiplier, is that of every copy); with
``"symmetry"`` the unshifted ones (the most centred copy).

The solution is asymptotically stable iff all selected exponents have ``Re lambda <
tolerance``; the default tolerance ``1e-6 Omega`` keeps marginal (undamped, Re = 0)
exponents and round-off from flagging instability.  Floquet multipliers are
``exp(lambda 2 pi / Omega)``.

**Two methods** (:func:`floquet_stability`, ``method``): ``"hill"`` (this module) and
``"monodromy"`` (:mod:`.monodromy`: the monodromy matrix of the linearised periodic
system, 2R multipliers from a 2R eigenproblem, about 8x cheaper on the default PRSA
basis; the comparison on the default branches is in docs/harmonic_balance.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .fourier import FourierBasis
from .monodromy import DEFAULT_SAMPLES_PER_STEP, DEFAULT_STEPS, monodromy_exponents
from .residual import HBEvaluation
from .system import ContactSystem
from .validation import check_number

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
Sorting = Literal["imaginary", "symmetry"]
StabilityMethod = Literal["hill", "monodromy"]
#: The allowed values of ``stability_method`` (:func:`floquet_stability`).
STABILITY_METHODS: tuple[str, ...] = ("hill", "monodromy")


def check_stability_method(method: str) -> str:
    """``method`` if it is one of :data:`STABILITY_METHODS` (else a one-line ValueError)."""
    if method not in STABILITY_METHODS:
        raise ValueError(f"stability_method = {method!r} is not allowed; allowed 'hill' or 'monodromy'")
    return method


@dataclass(frozen=True, eq=False)
class FloquetResult:
    """Floquet exponents of one periodic solution.

    Attributes
    ----------
    exponents : ndarray of complex, shape (2R,)
        Selected Floquet exponents [1/s], sorted by descending real part.
    max_real : float
        ``max Re lambda`` [1/s].
    stable : bool
        ``max_real < tolerance``.
    omega_rad_s : float
    """

    exponents: ComplexArray
    max_real: float
    stable: bool
    omega_rad_s: float

    @property
    def multipliers(self) -> ComplexArray:
        """``exp(lambda T)``, T = 2 pi / Omega."""
        return np.exp(self.exponents * 2.0 * np.pi / self.omega_rad_s)


def hill_matrices(system: ContactSystem, basis: FourierBasis, evaluation: HBEvaluation, omega_rad_s: float,
                  include_damping: bool = True) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Delta0, Delta1, Delta2)`` of the quadratic eigenproblem (module docstring)."""
    if evaluation.jacobian is None or evaluation.rate_matrix is None:
        raise ValueError("evaluation must carry the Jacobian (hb_residual(..., jacobian=True))")
    n_h = basis.size
    delta1 = np.kron(2.0 * omega_rad_s * basis.derivative, system.mass_matrix) + evaluation.rate_matrix
    if include_damping:
        delta1 = delta1 + np.kron(np.eye(n_h), system.damping_matrix)
    delta2 = np.kron(np.eye(n_h), system.mass_matrix)
    return evaluation.jacobian, delta1, delta2


def _companion(delta0: FloatArray, delta1: FloatArray, mass: FloatArray, n_h: int) -> FloatArray:
    n = delta0.shape[0]
    r = mass.shape[0]
    factor = scipy.linalg.cho_factor(0.5 * (mass + mass.T))

    def solve_blocks(matrix: FloatArray) -> FloatArray:  # kron(I, M)^-1 @ matrix
        blocks = matrix.reshape(n_h, r, -1).transpose(1, 0, 2).reshape(r, -1)
        solved = scipy.linalg.cho_solve(factor, blocks)
        return solved.reshape(r, n_h, -1).transpose(1, 0, 2).reshape(n, -1)

    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -solve_blocks(delta0)
    a[n:, n:] = -solve_blocks(delta1)
    return a


def spectrum_centroid(vectors: ComplexArray, basis: FourierBasis, coordinates: int) -> FloatArray:
    """``sum k |c_k|^2 / sum |c_k|^2`` of each column's complex-exponential spectrum.

    ``vectors`` (N, m) holds real-basis coefficients (complex-valued); ``c_0 = v_0``,
    ``c_{+h} = (a_h - i b_h) / 2``, ``c_{-h} = (a_h + i b_h) / 2``.
    """
    v = vectors.reshape(basis.size, coordinates, -1)
    a, b = v[1::2], v[2::2]
    plus = np.sum(np.abs(0.5 * (a - 1j * b)) ** 2, axis=1)
    minus = np.sum(np.abs(0.5 * (a + 1j * b)) ** 2, axis=1)
    zero = np.sum(np.abs(v[0]) ** 2, axis=0)
    orders = np.arange(1, basis.harmonics + 1)[:, None]
    total = zero + plus.sum(axis=0) + minus.sum(axis=0)
    return (orders * (plus - minus)).sum(axis=0) / np.where(total > 0.0, total, 1.0)


#: Two eigenvalues whose folded values differ by less than this times Omega are copies
#: of one exponent when their imaginary parts differ by more than Omega / 2 (:func:`select_once`).
COPY_TOLERANCE = 1e-4


def fold_into_strip(values: ComplexArray, omega_rad_s: float) -> ComplexArray:
    """``lambda - i k Omega`` with the integer k that puts ``Im`` into ``(-Omega/2, Omega/2]``."""
    values = np.asarray(values, dtype=complex)
    shift = np.ceil(values.imag / omega_rad_s - 0.5)
    return values - 1j * omega_rad_s * shift


def select_once(eigenvalues: ComplexArray, order: NDArray[np.int64], count: int, omega_rad_s: float,
                tolerance: float = COPY_TOLERANCE) -> NDArray[np.int64]:
    """Indices of ``count`` eigenvalues, taken in ``order``, with no two shifted copies of one exponent.

    A candidate is skipped when its folded value (:func:`fold_into_strip`) lies within
    ``tolerance Omega`` (modulo ``i Omega``) of an accepted one's while their imaginary
    parts differ by more than ``Omega / 2`` (module docstring).  If fewer than ``count``
    survive (a degenerate spectrum), the skipped ones fill up in order.
    """
    folded = fold_into_strip(eigenvalues, omega_rad_s)
    accepted: list[int] = []
    skipped: list[int] = []
    for k in order:
        if len(accepted) == count:
            break
        k = int(k)
        if accepted:
            a = np.asarray(accepted)
            d = folded[a] - folded[k]
            d = d - 1j * omega_rad_s * np.round(d.imag / omega_rad_s)
            copy = (np.abs(d) < tolerance * omega_rad_s) & (np.abs(eigenvalues[a].imag - eigenvalues[k].imag)
                                                          > 0.5 * omega_rad_s)
            if np.any(copy):
                skipped.append(k)
                continue
        accepted.append(k)
    accepted += skipped[: count - len(accepted)]
    return np.asarray(accepted, dtype=np.int64)


def critical_eigenvector(system: ContactSystem, basis: FourierBasis, evaluation: HBEvaluation, omega_rad_s: float,
                         exponent: complex, include_damping: bool = True) -> ComplexArray:
    """Hill eigenvector of the Floquet exponent ``exponent`` [1/s]: its Fourier coefficients (2H + 1, R).

    Of the eigenvalues that are copies of ``exponent`` (folded values within
    ``COPY_TOLERANCE Omega``) the one with the most centred spectrum
    (:func:`spectrum_centroid`) is taken; its displacement part is returned,
    normalised to unit norm.
    """
    delta0, delta1, _ = hill_matrices(system, basis, evaluation, omega_rad_s, include_damping)
    r = system.coordinate_count
    companion = _companion(delta0, delta1, system.mass_matrix, basis.size)
    eigenvalues, vectors = scipy.linalg.eig(companion, check_finite=False)
    target = fold_into_strip(np.array([exponent]), omega_rad_s)[0]
    d = fold_into_strip(eigenvalues, omega_rad_s) - target
    d = d - 1j * omega_rad_s * np.round(d.imag / omega_rad_s)
    distance = np.abs(d)
    candidates = np.flatnonzero(distance <= max(COPY_TOLERANCE * omega_rad_s, 1.0001 * float(distance.min())))
    position = vectors[: delta0.shape[0]]
    centroid = spectrum_centroid(position[:, candidates], basis, r)
    best = int(candidates[int(np.argmin(np.abs(centroid)))])
    v = position[:, best]
    return (v / max(float(np.linalg.norm(v)), 1e-300)).reshape(basis.size, r)


def floquet_exponents(system: ContactSystem, basis: FourierBasis, evaluation: HBEvaluation, omega_rad_s: float,
                      *, sorting: Sorting = "imaginary", tolerance: float = 1e-6,
                      include_damping: bool = True) -> FloquetResult:
    """Floquet exponents by Hill's method (module docstring).

    Parameters
    ----------
    evaluation : HBEvaluation
        ``hb_residual(..., jacobian=True)`` at the periodic solution.
    sorting : {"imaginary", "symmetry"}
    tolerance : float
        Stability threshold relative to Omega: stable iff ``max Re < tolerance Omega``.
    """
    if sorting not in ("imaginary", "symmetry"):
        raise ValueError(f"sorting = {sorting!r} is not allowed; allowed 'imaginary' or 'symmetry'")
    check_number("tolerance", tolerance, 0.0, 1.0, low_open=False)
    delta0, delta1, _ = hill_matrices(system, basis, evaluation, omega_rad_s, include_damping)
    r = system.coordinate_count
    companion = _companion(delta0, delta1, system.mass_matrix, basis.size)
    count = 2 * r
    if sorting == "imaginary":
        eigenvalues = scipy.linalg.eigvals(companion, check_finite=False)
        order = np.lexsort((-eigenvalues.real, np.abs(eigenvalues.imag)))
    else:
        eigenvalues, vectors = scipy.linalg.eig(companion, check_finite=False)
        centroid = spectrum_centroid(vectors[: delta0.shape[0]], basis, r)
        order = np.lexsort((np.abs(eigenvalues.imag), np.abs(centroid)))
    selected = eigenvalues[select_once(eigenvalues, order, count, omega_rad_s)]
    if sorting == "imaginary":
        selected = fold_into_strip(selected, omega_rad_s)
    selected = selected[np.argsort(-selected.real, kind="stable")]
    max_real = float(np.max(selected.real))
    return FloquetResult(selected, max_real, bool(max_real < tolerance * omega_rad_s), float(omega_rad_s))


def floquet_stability(system: ContactSystem, basis: FourierBasis, evaluation: HBEvaluation | None,
                      coefficients: FloatArray, omega_rad_s: float, *, method: StabilityMethod = "hill",
                      sorting: Sorting = "imaginary", tolerance: float = 1e-6, include_damping: bool = True,
                      monodromy_steps: int = DEFAULT_STEPS,
                      monodromy_samples_per_step: int = DEFAULT_SAMPLES_PER_STEP) -> FloquetResult:
    """Floquet exponents of the HB solution ``coefficients`` [m] at Omega [rad/s] by ``method``.

    ``"hill"``: :func:`floquet_exponents` on ``evaluation`` (``hb_residual(...,
    jacobian=True)`` at the solution; ``sorting`` applies).  ``"monodromy"``:
    :func:`.monodromy.monodromy_exponents` with ``monodromy_steps`` Magnus steps of
    ``monodromy_samples_per_step`` quadrature samples (the folded exponents, as Hill's
    ``"imaginary"`` selection returns them; ``evaluation`` is not used).  Stable iff
    ``max Re lambda < tolerance Omega`` for both.
    """
    check_stability_method(method)
    if include_damping:
        from .elastic_friction import check_stability_supported

        check_stability_supported(system.friction)
    if method == "hill":
        if evaluation is None:
            raise ValueError("evaluation is needed by stability_method = 'hill'")
        return floquet_exponents(system, basis, evaluation, omega_rad_s, sorting=sorting, tolerance=tolerance,
                                 include_damping=include_damping)
    check_number("tolerance", tolerance, 0.0, 1.0, low_open=False)
    exponents = monodromy_exponents(system, coefficients, omega_rad_s, basis.harmonics, monodromy_steps,
                                    samples_per_step=monodromy_samples_per_step, include_damping=include_damping)
    max_real = float(np.max(exponents.real))
    return FloquetResult(exponents, max_real, bool(max_real < tolerance * omega_rad_s), float(omega_rad_s))
