"""Alternating frequency-time (AFT) evaluation of the contact forces and their derivatives.

For coefficients ``Qmat`` (2H + 1, R) the time samples of approach and rate are

    delta = delta0 + (E Qmat) G^T,     rate = Omega (E D Qmat) G^T      (N_t, n_c),

the law gives ``F, k = dF/ddelta, c = dF/drate`` on all samples at once, and the
Fourier coefficients of the generalised contact force are ``F_nl = P (F G)``
(:mod:`.fourier`).  The derivatives are sums over time samples,

    dF_nl/dQ[j r, l s]       = sum_n P[j, n] (G^T diag(k_n) G)[r, s] E[n, l]
    (rate part, per unit velocity coefficient)
    B[j r, l s]              = sum_n P[j, n] (G^T diag(c_n) G)[r, s] E[n, l],

so that ``dF_nl/dQ = K_nl + Omega B (D x I)`` and ``dF_nl/dOmega = B vec(D Qmat)``
(Krack & Gross 2019, sec. 3.3).  ``G^T diag(w) G`` for all samples is one matrix
product ``w @ gap_outer`` (no loop over contacts).

**Friction** (:mod:`.friction`, ``system.friction``): the slip velocities
``v_a = Omega (E D Qmat) T_a^T`` on the same samples, the regularised Coulomb force
``f_a`` with the elastic normal force ``N(delta)``, and its generalised force
``T_1^T f_1 + T_2^T f_2`` added before the transform; its derivatives enter ``K_nl``
(through N: ``T_a^T diag(df_a/ddelta) G``) and ``B`` (through the slip:
``T_a^T diag(df_a/dv_b) T_b``), so the residual's Jacobian, dR/dOmega and Hill's
matrices carry friction without further change.  The conservative evaluation
(``include_rate=False``) leaves friction out.

**Crossing correction.**  A unilateral law with viscous damping jumps from 0 to
``c rate`` when a contact closes.  Sampled on N_t points, the Fourier coefficients
then jump whenever a sample crosses ``delta = 0``, so the AFT residual is
discontinuous in Q and Newton can stall in the contact-loss region (the previous
independent check did).  With ``crossing_correction=True`` the solver locates each
sign change of delta between neighbouring samples n, n + 1 by linear
interpolation, ``theta = delta_n / (delta_n - delta_{n+1})``, takes the jump of the
law there, ``J = F(0+, r*) - F(0-, r*)`` with the interpolated rate ``r*``, and
integrates the step exactly against the piecewise-linear (hat) quadrature of the two
samples.  Relative to plain sampling this adds

    closing (delta_n <= 0 < delta_{n+1}):  +J (1 - theta)^2 / 2 at n,   -J theta^2 / 2 at n + 1
    opening (delta_n > 0 >= delta_{n+1}):  -J (1 - theta)^2 / 2 at n,   +J theta^2 / 2 at n + 1

which makes the residual continuous in Q (the correction at a crossing that reaches
a sample equals the change of that sample's force).  Its derivatives couple
neighbouring samples, so the Jacobian gains the terms with ``E`` shifted by one
sample.  The only place a law is assumed to jump is ``delta = 0``; for laws that are
continuous there (Hunt-Crossley, cubic spring) ``J = 0`` and the correction vanishes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .elastic_friction import elastic_friction_coefficients, hysteretic
from .fourier import FourierBasis
from .laws import ContactLaw
from .system import ContactSystem

FloatArray = NDArray[np.float64]

_TINY = float(np.finfo(float).tiny)


@dataclass(frozen=True, eq=False)
class ContactSamples:
    """Time samples of one AFT evaluation.

    Attributes
    ----------
    approach_m : ndarray, shape (N_t, n_c)
        delta at the samples.
    rate_m_per_s : ndarray, shape (N_t, n_c)
    force_n : ndarray, shape (N_t, n_c)
        Law force plus the crossing correction.
    friction_force_n, slip_m_per_s : ndarray, shape (2, N_t, n_c), or None
        The friction forces and slip velocities along the two tangents
        (:mod:`.friction`; None without friction or with the rate left out).
    """

    approach_m: FloatArray
    rate_m_per_s: FloatArray
    force_n: FloatArray
    friction_force_n: FloatArray | None = None
    slip_m_per_s: FloatArray | None = None


@dataclass(frozen=True, eq=False)
class AFTResult:
    """Fourier coefficients of the contact forces and their derivatives.

    Attributes
    ----------
    force : ndarray, shape (2H + 1, R)
        ``F_nl = P (F G)``.
    stiffness : ndarray, shape (N, N) or None
        ``K_nl``: derivative through delta (N = R (2H + 1)).
    rate_matrix : ndarray, shape (N, N) or None
        ``B``: derivative through the rate per unit velocity coefficient.
    samples : ContactSamples
    """

    force: FloatArray
    stiffness: FloatArray | None
    rate_matrix: FloatArray | None
    samples: ContactSamples


def fourier_matrix(analysis: FloatArray, weights: FloatArray, gap_outer: FloatArray,
                   synthesis: FloatArray, coordinates: int) -> FloatArray:
    """``sum_n P[j, n] (G^T diag(w_n) G)[r, s] E[n, l]`` as an (N, N) matrix, rows ``j R + r``.

    The direct sum over samples: the reference that :func:`fourier_matrix_sum` (used
    by the solver; 1.7 s against 0.8 s in a default ``prsa hbm`` run) is tested against.  Only samples with a non-zero
    weight are summed.
    """
    size = analysis.shape[0]
    rows = np.flatnonzero(np.any(weights != 0.0, axis=1))
    if rows.size == 0:
        return np.zeros((size * coordinates, size * coordinates))
    sample_matrices = weights[rows] @ gap_outer  # (n, R*R): G^T diag(w_n) G
    # T[n, l, rs] = E[n, l] K_n[rs]; contract n with P
    stacked = synthesis[rows][:, :, None] * sample_matrices[:, None, :]
    full = analysis[:, rows] @ stacked.reshape(rows.size, -1)  # (j, l * R * R)
    full = full.reshape(size, size, coordinates, coordinates)  # (j, l, r, s)
    return full.transpose(0, 2, 1, 3).reshape(size * coordinates, size * coordinates)


def fourier_matrix_sum(basis: FourierBasis, terms: list[tuple[int, FloatArray | None]], gap_outer: FloatArray,
                       coordinates: int) -> FloatArray:
    """``sum over (s, w) in terms`` of :func:`fourier_matrix` with ``E`` shifted by s samples.

    Each term is reduced to the spectrum of its sample matrices, ``(Z @ w) @ gap_outer``
    (harmonics 0..2H: every product of two basis functions is one of them), and the
    (N, N) matrix is assembled from the spectra by the product-to-sum weights
    :meth:`.fourier.FourierBasis.product_weights` (exact for any N_t): one
    ``2(2H+1) x N_t`` transform per term instead of a ``(2H+1) x N_t x (2H+1) R^2``
    product.  Terms with ``w = None`` or no non-zero weight are skipped.
    """
    size = basis.size
    spectra, weights = [], []
    for shift, w in terms:
        if w is None:
            continue
        rows = np.flatnonzero(np.any(w != 0.0, axis=1))
        if rows.size == 0:
            continue
        # spectrum of the weights first: (2(2H+1), n_c) @ gap_outer, half the flops of
        # forming every sample's G^T diag(w_n) G when n_c > R^2 / 2
        spectra.append((basis.product_spectrum[:, rows] @ w[rows]) @ gap_outer)  # (2(2H+1), R*R)
        weights.append(basis.product_weights(shift))
    if not spectra:
        return np.zeros((size * coordinates, size * coordinates))
    full = np.hstack(weights) @ np.vstack(spectra)
    full = full.reshape(size, size, coordinates, coordinates)  # (j, l, r, s)
    return full.transpose(0, 2, 1, 3).reshape(size * coordinates, size * coordinates)


def _crossing_correction(law: ContactLaw, delta: FloatArray, rate: FloatArray) -> tuple[FloatArray, ...] | None:
    """Force correction and its derivatives for sign changes of delta between samples.

    Returns ``(dF, kd_self, kd_next, kd_prev, kr_self, kr_next, kr_prev)`` (each
    (N_t, n_c)): ``d(dF_n)/d(delta_n)``, ``/d(delta_{n+1})``, ``/d(delta_{n-1})`` and the
    same for the rate; None when nothing crosses.  Computed on the crossing cells only (a
    few per contact that opens) and scattered into the sample arrays; the law is evaluated
    on the sample rows that hold a crossing (it broadcasts per-contact coefficients along
    the last axis).
    """
    closed = delta > 0.0
    closed_next = np.roll(closed, -1, axis=0)
    cross = closed != closed_next
    if not np.any(cross):
        return None
    samples = delta.shape[0]
    n, c = np.nonzero(cross)
    following = (n + 1) % samples
    d0, d1 = delta[n, c], delta[following, c]
    r0, r1 = rate[n, c], rate[following, c]
    denominator = d0 - d1
    theta = d0 / denominator
    dtheta_d0 = -d1 / denominator**2
    dtheta_d1 = d0 / denominator**2
    r_star = r0 + theta * (r1 - r0)
    rows, place = np.unique(n, return_inverse=True)
    rates_at_rows = np.zeros((rows.size, delta.shape[1]))
    rates_at_rows[place, c] = r_star
    f_plus, _, c_plus = law.evaluate(np.full_like(rates_at_rows, _TINY), rates_at_rows)
    f_minus, _, c_minus = law.evaluate(np.full_like(rates_at_rows, -_TINY), rates_at_rows)
    jump = (np.asarray(f_plus, dtype=float) - np.asarray(f_minus, dtype=float))[place, c]
    djump = (np.asarray(c_plus, dtype=float) - np.asarray(c_minus, dtype=float))[place, c]  # dJ/dr*
    if not (np.any(jump) or np.any(djump)):
        return None
    sigma = np.where(closed_next[n, c], 1.0, -1.0)  # +1 closing, -1 opening
    a = 0.5 * (1.0 - theta) ** 2
    b = 0.5 * theta**2
    da, db = -(1.0 - theta), theta
    # correction at n ("self") and at n + 1 ("next"), as functions of the cell's samples
    corr_self = sigma * jump * a
    corr_next = -sigma * jump * b
    djump_dtheta = djump * (r1 - r0)
    cs_theta = sigma * (a * djump_dtheta + jump * da)
    cn_theta = -sigma * (b * djump_dtheta + jump * db)
    cs_d0, cs_d1 = cs_theta * dtheta_d0, cs_theta * dtheta_d1
    cn_d0, cn_d1 = cn_theta * dtheta_d0, cn_theta * dtheta_d1
    cs_r0, cs_r1 = sigma * a * djump * (1.0 - theta), sigma * a * djump * theta
    cn_r0, cn_r1 = -sigma * b * djump * (1.0 - theta), -sigma * b * djump * theta

    def scatter(at_cell: FloatArray | None, at_following: FloatArray | None) -> FloatArray:
        """A cell's value at its sample n, a cell's value at n + 1 (the next one's), summed."""
        out = np.zeros_like(delta)
        if at_cell is not None:
            np.add.at(out, (n, c), at_cell)
        if at_following is not None:
            np.add.at(out, (following, c), at_following)
        return out

    return (
        scatter(corr_self, corr_next),
        scatter(cs_d0, cn_d1), scatter(cs_d1, None), scatter(None, cn_d0),
        scatter(cs_r0, cn_r1), scatter(cs_r1, None), scatter(None, cn_r0),
    )


def contact_force_coefficients(system: ContactSystem, basis: FourierBasis, coefficients: FloatArray,
                               omega_rad_s: float, *, jacobian: bool = True, include_rate: bool = True,
                               crossing_correction: bool = True) -> AFTResult:
    """AFT of the contact forces at ``Qmat = coefficients`` (2H + 1, R) and frequency Omega.

    ``include_rate=False`` evaluates the law at zero rate (its conservative part) and
    returns ``rate_matrix = 0``.
    """
    e, p, g = basis.synthesis, basis.analysis, system.gap_map
    r = system.coordinate_count
    delta = system.approach0_m + (e @ coefficients) @ g.T
    # generalised velocity per unit Omega (N_t, R); the rate as before, Omega applied last
    unit_velocity = e @ (basis.derivative @ coefficients) if include_rate else None
    rate = omega_rad_s * (unit_velocity @ g.T) if unit_velocity is not None else np.zeros_like(delta)
    force, k_d, k_r = system.law.evaluate(delta, rate)
    k_d = np.array(k_d, dtype=float)
    k_r = np.array(k_r, dtype=float) if include_rate else np.zeros_like(delta)
    kd_next = kd_prev = kr_next = kr_prev = None
    if crossing_correction:
        corrected = _crossing_correction(system.law, delta, rate)
        if corrected is not None:
            correction, kd_self, kd_next, kd_prev, kr_self, kr_next, kr_prev = corrected
            force = force + correction
            k_d = k_d + kd_self
            if include_rate:
                k_r = k_r + kr_self
            else:
                kr_next = kr_prev = None
    generalised = force @ g
    friction = system.friction if include_rate else None
    friction_terms = None
    elastic_jacobian = None
    if friction is not None:
        normal, normal_k, _ = system.law.evaluate(delta, np.zeros_like(delta))  # the elastic normal force
        normal, normal_k = np.asarray(normal, dtype=float), np.asarray(normal_k, dtype=float)
        slip = friction.slip_velocities(omega_rad_s * unit_velocity)
    if friction is not None and hysteretic(friction):
        extra, elastic_jacobian, f_t, _ = elastic_friction_coefficients(friction, e, p, coefficients, normal, normal_k,
                                                                        g, jacobian)
        generalised = generalised + extra
        samples = ContactSamples(delta, rate, force, f_t, slip)
        friction = None  # rate-independent: nothing for the rate terms below
    elif friction is not None:
        f_t, df_ddelta, df_dslip = friction.evaluate(normal, normal_k, slip)
        generalised = generalised + f_t[0] @ friction.tangent_maps[0] + f_t[1] @ friction.tangent_maps[1]
        friction_terms = (df_ddelta, df_dslip)
        samples = ContactSamples(delta, rate, force, f_t, slip)
    else:
        samples = ContactSamples(delta, rate, force)
    nonlinear_force = p @ generalised
    if not jacobian:
        return AFTResult(nonlinear_force, None, None, samples)
    # neighbouring-sample terms of the crossing correction: E shifted by +-1 sample
    outer = system.gap_outer
    stiffness = fourier_matrix_sum(basis, [(0, k_d), (1, kd_next), (-1, kd_prev)], outer, r)
    rate_matrix = fourier_matrix_sum(basis, [(0, k_r), (1, kr_next), (-1, kr_prev)], outer, r)
    if elastic_jacobian is not None:
        stiffness += elastic_jacobian
    if friction is not None and friction_terms is not None:
        df_ddelta, df_dslip = friction_terms
        for a in range(2):
            stiffness += fourier_matrix_sum(basis, [(0, df_ddelta[a])], friction.outer(a, g), r)
            for b in range(2):
                rate_matrix += fourier_matrix_sum(basis, [(0, df_dslip[a, b])], friction.outer(a, b), r)
    return AFTResult(nonlinear_force, stiffness, rate_matrix, samples)
