"""Floquet multipliers of a harmonic-balance solution from the monodromy matrix.

A perturbation ``y = (dq, dq')`` of the periodic solution ``q*(t)`` (the HB solution
synthesised from its coefficients, truncated at H harmonics) obeys the linear periodic
system (Seydel 2010, ch. 7; Nayfeh & Balachandran 1995, sec. 7.1)

    y' = A(t) y,   A(t) = [[0, I], [-M^-1 K_t(t), -M^-1 C_t(t)]],
    K_t(t) = K + G^T diag(dF/ddelta(t)) G,   C_t(t) = C + G^T diag(dF/drate(t)) G,

with the law's derivatives evaluated on ``delta(t), rate(t)`` of ``q*`` (the same law
evaluation the AFT uses, :mod:`.aft`).  The monodromy matrix ``Phi = Y(T)``, ``Y(0) =
I``, ``T = 2 pi / Omega``, has the Floquet multipliers ``mu = eig(Phi)`` (2R of them:
no shifted copies to sort out, unlike Hill's 2R (2H + 1) eigenvalues) and the exponents
``lambda = log(mu) / T`` (principal logarithm: ``-Omega/2 < Im lambda <= Omega/2``, the
folded representatives of :func:`.stability.fold_into_strip`).

**Integration.**  The period is cut into ``N`` equal steps ``h = T / N``; on each, the
fourth-order Magnus step written with the moments of A (Blanes, Casas, Oteo & Ros 2009,
Phys. Rep. 470, sec. 5.3; Iserles & Norsett 1999)

    A0_n = int_step A dt,   A1_n = int_step (t - t_mid) / h A dt,
    Omega_n = A0_n + [A1_n, A0_n],   Y_{n+1} = expm(Omega_n) Y_n,

exact for constant A (so the stiff, fast modes of the basis cost nothing) and of order 4
where A(t) is smooth (with the two Gauss points it is the familiar ``h/2 (A_1 + A_2) +
sqrt(3)/12 h^2 [A_2, A_1]``).  The contact law is not smooth where a contact opens or
closes (``dF/ddelta ~ sqrt(delta)``; the stiffness and damping switch off when the force
clips at zero), so the moments are integrated by the m-point Gauss-Legendre rule on each
step (``samples_per_step``; order 2m where A is smooth, and m samples to resolve a kink):
the law is evaluated on ``N m`` samples, but only ``N`` exponentials are taken.  The
moments are sums over contacts, ``int K_t dt = h K + G^T diag(int k dt) G`` (``w @
gap_outer``, as the AFT), so no (N m, R, R) stack is formed.  Before the exponentials the
blocks are balanced (``y~ = (d q, q')``, d the coordinates' frequencies) so that the
(13, 13) Pade approximant needs few squarings (:func:`batched_expm`).
Convergence in N and m on the default branches: docs/harmonic_balance.md.

**Friction** (``system.friction``, :mod:`.friction`): the regularised Coulomb force
adds ``sum_a T_a^T diag(df_a/ddelta) G`` to K_t(t) and ``sum_ab T_a^T diag(df_a/dv_b)
T_b`` to C_t(t) (not symmetric), integrated by the same quadrature; it is continuous
(the elastic normal force vanishes where a contact opens), so it brings no impulse.

**Saltation at a force jump.**  A law that jumps at ``delta = 0`` (viscous damping:
``F(0+, r) - F(0-, r) = c r`` when a contact closes at rate r) makes the acceleration
jump there; the perturbation then crosses the switching surface ``delta_c = 0`` with the
saltation matrix (Leine & Nijmeijer 2004, *Dynamics and bifurcations of non-smooth
mechanical systems*, sec. 3.5)

    S_c = I + (f_+ - f_-) n^T / (n^T f_-) = I - [[0, 0], [M^-1 X_c, 0]],
    X_c = (J_c / |r_c|) G_c^T G_c,   J_c = F(0+, r_c) - F(0-, r_c),

for a closing and an opening alike.  ``S_c = expm([[0, 0], [-M^-1 X_c, 0]])`` exactly
(the block is nilpotent) and all such blocks commute, so a crossing is an impulse
``X_c delta_Dirac(t - t_c)`` in K_t(t): it adds ``X_c`` to the step's zeroth moment of
K_t and ``X_c (t_c - t_mid) / h`` to the first.  The crossing times are found as the AFT
finds them (sign changes of delta between neighbouring samples, linear interpolation,
``theta = delta_n / (delta_n - delta_{n+1})``).  This is the jump the crossing-corrected
AFT Jacobian holds, so Hill's method and the monodromy matrix linearise the same residual.  A law continuous at
``delta = 0`` (Hunt-Crossley, the cubic spring) has ``J = 0`` and no impulse.

**Cost.**  One law evaluation on ``N m x n_c`` samples, ``N`` matrix exponentials of size
2R (batched) and one 2R eigenproblem: for the default PRSA basis (R = 13, n_c = 330,
N = 32, m = 8) about 4.5 ms a point against about 23 ms for Hill's 286 x 286 companion
eigenproblem (one core).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .elastic_friction import check_stability_supported
from .fourier import FourierBasis
from .system import ContactSystem
from .validation import check_integer, check_number

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Default Magnus steps per period N and quadrature samples per step m (convergence:
#: docs/harmonic_balance.md; on the default 300 N axial branch the upper Neimark-Sacker
#: point is within 0.17 Hz of its converged value, 733.94 Hz for N m >= 512).
DEFAULT_STEPS = 32
DEFAULT_SAMPLES_PER_STEP = 8
MAX_STEPS = 4096
MAX_SAMPLES_PER_STEP = 64

_TINY = float(np.finfo(float).tiny)


def _synthesis(harmonics: int, tau: FloatArray) -> FloatArray:
    """``E[n, :] = [1, cos tau_n, sin tau_n, cos 2 tau_n, ...]`` at arbitrary angles (:mod:`.fourier`)."""
    orders = np.arange(1, harmonics + 1)
    e = np.empty((tau.size, 2 * harmonics + 1))
    e[:, 0] = 1.0
    e[:, 1::2] = np.cos(np.outer(tau, orders))
    e[:, 2::2] = np.sin(np.outer(tau, orders))
    return e


def _gauss_legendre(count: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes on [0, 1] and their weights (summing to 1)."""
    nodes, weights = np.polynomial.legendre.leggauss(count)
    return 0.5 * (nodes + 1.0), 0.5 * weights


def _impulse_weights(system: ContactSystem, delta: FloatArray, rate: FloatArray, tau: FloatArray,
                     starts: FloatArray, step_rad: float) -> tuple[FloatArray, FloatArray] | None:
    """Per step and contact the impulse ``J / |r|`` of the crossings and its first moment (module docstring).

    ``delta``, ``rate`` (n_s, n_c) at the quadrature angles ``tau`` (n_s,), periodic.
    Returns ``(X0, X1)`` (N, n_c): ``sum J / |r|`` and ``sum (J / |r|) (s_c - h / 2) / h``
    over the crossings in each step; None when no crossing carries a jump.
    """
    d0, d1 = delta, np.roll(delta, -1, axis=0)
    cross = (d0 > 0.0) != (d1 > 0.0)
    if not np.any(cross):
        return None
    # the law broadcasts per-contact coefficients along the last axis: evaluate whole rows
    crossing_rows = np.flatnonzero(np.any(cross, axis=1))
    c0, c1 = d0[crossing_rows], d1[crossing_rows]
    sub = cross[crossing_rows]
    theta = np.where(sub, c0 / np.where(sub, c0 - c1, 1.0), 0.0)
    r0, r1 = rate[crossing_rows], np.roll(rate, -1, axis=0)[crossing_rows]
    r_star = np.where(sub, r0 + theta * (r1 - r0), 0.0)
    f_plus, _, _ = system.law.evaluate(np.full_like(c0, _TINY), r_star)
    f_minus, _, _ = system.law.evaluate(np.full_like(c0, -_TINY), r_star)
    jump = np.where(sub, np.asarray(f_plus, dtype=float) - np.asarray(f_minus, dtype=float), 0.0)
    speed = np.abs(r_star)
    keep = sub & (jump != 0.0) & (speed > 0.0)
    if not np.any(keep):
        return None
    local, cols = np.nonzero(keep)
    rows = crossing_rows[local]
    theta, jump, speed = theta[local, cols], jump[local, cols], speed[local, cols]
    following = np.append(tau[1:], tau[0] + 2.0 * math.pi)
    angle = tau[rows] + theta * (following[rows] - tau[rows])  # may pass 2 pi after the last sample
    angle = np.mod(angle, 2.0 * math.pi)
    step = np.minimum((angle // step_rad).astype(np.int64), starts.size - 1)
    weight = jump / speed
    position = (angle - starts[step]) / step_rad - 0.5  # (s_c - h/2) / h
    x0 = np.zeros((starts.size, delta.shape[1]))
    x1 = np.zeros_like(x0)
    np.add.at(x0, (step, cols), weight)
    np.add.at(x1, (step, cols), weight * position)
    return x0, x1


def monodromy_matrix(system: ContactSystem, coefficients: FloatArray, omega_rad_s: float, harmonics: int,
                     steps: int = DEFAULT_STEPS, *, samples_per_step: int = DEFAULT_SAMPLES_PER_STEP,
                     include_damping: bool = True, saltation: bool = True) -> FloatArray:
    """Monodromy matrix ``Phi`` (2R, 2R) of the linearisation about an HB solution (module docstring).

    Parameters
    ----------
    system : ContactSystem
    coefficients : ndarray, shape (R (2H + 1),) or (2H + 1, R)
        Q [m], the HB solution (:mod:`.fourier` layout).
    omega_rad_s : float
        Omega [rad/s], > 0.
    harmonics : int
        H of ``coefficients``.
    steps : int
        Magnus steps per period N in [4, 4096].
    samples_per_step : int
        Quadrature samples m per step in [1, 64] for the moments of A(t) (Gauss-Legendre).
    include_damping : bool
        False drops C and the law's rate terms (the conservative system).
    saltation : bool
        The impulse of a force jump at a contact crossing (module docstring).
    """
    omega = check_number("omega_rad_s", omega_rad_s, 0.0, math.inf, unit="rad/s")
    if include_damping:
        check_stability_supported(system.friction)
    n = check_integer("steps", steps, 4, MAX_STEPS)
    m = check_integer("samples_per_step", samples_per_step, 1, MAX_SAMPLES_PER_STEP)
    r = system.coordinate_count
    q = np.asarray(coefficients, dtype=float).reshape(2 * harmonics + 1, r)
    parts = step_moments(system, q, omega, harmonics, n, m, include_damping=include_damping, saltation=saltation)
    stiffness0, stiffness1, damping0, damping1 = parts.stiffness0, parts.stiffness1, parts.damping0, parts.damping1
    h, w0, w1, delta, velocity, g = parts.step_s, parts.w0, parts.w1, parts.delta, parts.velocity, system.gap_map
    friction = system.friction if include_damping else None
    if friction is not None:
        normal, normal_k, _ = system.law.evaluate(delta, np.zeros_like(delta))
        slip = friction.slip_velocities(velocity)
        _, df_ddelta, df_dslip = friction.evaluate(np.asarray(normal, dtype=float), np.asarray(normal_k, dtype=float),
                                                  slip)

        def moments(values: FloatArray, outer_ab: FloatArray) -> tuple[FloatArray, FloatArray]:
            per_step = values.reshape(n, m, -1)
            v0, v1 = np.einsum("nmc,m->nc", per_step, w0), np.einsum("nmc,m->nc", per_step, w1)
            return (v0 @ outer_ab).reshape(n, r, r), (v1 @ outer_ab).reshape(n, r, r)

        for a in range(2):  # (step_moments' arrays are this call's own: added to in place)
            k0_a, k1_a = moments(df_ddelta[a], friction.outer(a, g))
            stiffness0 += k0_a
            stiffness1 += k1_a
            for b in range(2):
                c0_ab, c1_ab = moments(df_dslip[a, b], friction.outer(a, b))
                damping0 += c0_ab
                damping1 += c1_ab
    return magnus_monodromy(system.mass_matrix, (stiffness0, stiffness1), (damping0, damping1), h)


@dataclass(frozen=True, eq=False)
class StepMoments:
    """Per Magnus step of an HB solution's linearisation (:func:`step_moments`): the zeroth and
    first moments of the stiffness and damping of the structure and the normal contacts (with
    the saltation impulses), and what the friction terms are built from."""

    stiffness0: FloatArray  # (N, R, R): int K dt over the step (with h K_s)
    stiffness1: FloatArray  # (N, R, R): int (t - t_mid) / h K dt
    damping0: FloatArray
    damping1: FloatArray
    step_s: float  # h, the step [s]
    w0: FloatArray  # (m,) quadrature weights of int A dt
    w1: FloatArray  # (m,) of int (t - t_mid) / h A dt
    delta: FloatArray  # (N m, n_c) approaches at the quadrature samples
    velocity: FloatArray | None  # (N m, R) generalised velocities there (None without damping)


def step_moments(system: ContactSystem, q: FloatArray, omega: float, harmonics: int, n: int, m: int, *,
                 include_damping: bool = True, saltation: bool = True) -> StepMoments:
    """The moments of A(t) over each of ``n`` Magnus steps (``m`` Gauss-Legendre samples a step)
    from the structure and the normal contact law, the saltation impulses at contact crossings
    included (module docstring); ``q`` (2H + 1, R).  The friction's own terms are not in it:
    :func:`monodromy_matrix` and :mod:`.jenkins_stability` add them each their way."""
    r = system.coordinate_count
    derivative = FourierBasis.build(harmonics).derivative
    h = 2.0 * math.pi / omega / n
    step_rad = 2.0 * math.pi / n
    starts = np.arange(n) * step_rad
    offsets, weights = _gauss_legendre(m)
    tau = (starts[:, None] + offsets[None, :] * step_rad).ravel()  # (N m,), step-major
    e = _synthesis(harmonics, tau)
    g = system.gap_map
    delta = system.approach0_m + (e @ q) @ g.T
    velocity = e @ (omega * (derivative @ q)) if include_damping else None  # (N m, R)
    rate = velocity @ g.T if velocity is not None else np.zeros_like(delta)
    _, k_d, k_r = system.law.evaluate(delta, rate)
    w0 = h * weights  # int A dt
    w1 = (offsets - 0.5) * w0  # int (t - t_mid) / h A dt
    k_d = np.asarray(k_d, dtype=float).reshape(n, m, -1)
    kd0, kd1 = np.einsum("nmc,m->nc", k_d, w0), np.einsum("nmc,m->nc", k_d, w1)
    if saltation and include_damping:
        impulses = _impulse_weights(system, delta, rate, tau, starts, step_rad)
        if impulses is not None:
            kd0, kd1 = kd0 + impulses[0], kd1 + impulses[1]
    outer = system.gap_outer
    stiffness0 = h * system.stiffness_matrix[None] + (kd0 @ outer).reshape(n, r, r)
    stiffness1 = (kd1 @ outer).reshape(n, r, r)
    if include_damping:
        k_r = np.asarray(k_r, dtype=float).reshape(n, m, -1)
        kr0, kr1 = np.einsum("nmc,m->nc", k_r, w0), np.einsum("nmc,m->nc", k_r, w1)
        damping0 = h * system.damping_matrix[None] + (kr0 @ outer).reshape(n, r, r)
        damping1 = (kr1 @ outer).reshape(n, r, r)
    else:
        damping0 = damping1 = np.zeros((n, r, r))
    return StepMoments(stiffness0, stiffness1, damping0, damping1, h, w0, w1, delta, velocity)


def magnus_monodromy(mass: FloatArray, stiffness_moments: tuple[FloatArray, FloatArray],
                     damping_moments: tuple[FloatArray, FloatArray], step_s: float) -> FloatArray:
    """``Phi = prod_n expm(A0_n + [A1_n, A0_n])`` of ``M y'' + C(t) y' + K(t) y = 0`` (module docstring).

    Parameters
    ----------
    mass : ndarray, shape (R, R)
        M, symmetric positive definite.
    stiffness_moments, damping_moments : (ndarray, ndarray), each shape (N, R, R)
        Per step ``int K dt`` and ``int (t - t_mid) / h K dt`` (and the same for C).
    step_s : float
        h [s].
    """
    k0, k1 = stiffness_moments
    c0, c1 = damping_moments
    n, r, _ = k0.shape
    factor = scipy.linalg.cho_factor(0.5 * (mass + mass.T))
    moment0 = np.zeros((n, 2 * r, 2 * r))
    moment1 = np.zeros_like(moment0)
    moment0[:, :r, r:] = step_s * np.eye(r)  # the first moment of a constant block is zero
    moment0[:, r:, :r] = -_solve_mass(factor, k0)
    moment1[:, r:, :r] = -_solve_mass(factor, k1)
    moment0[:, r:, r:] = -_solve_mass(factor, c0)
    moment1[:, r:, r:] = -_solve_mass(factor, c1)
    exponent = moment0 + (moment1 @ moment0 - moment0 @ moment1)
    # balance the blocks, y~ = (d q, q') with d_i ~ the coordinate's frequency, so the
    # exponentials need few squarings: expm(D X D^-1) = D expm(X) D^-1
    mean_stiffness = -moment0[:, r:, :r].sum(axis=0) / (n * step_s)
    d = np.sqrt(np.maximum(np.abs(np.diag(mean_stiffness)), (1.0 / (n * step_s)) ** 2))
    exponent[:, :r, :] *= d[:, None]
    exponent[:, :, :r] /= d[None, :]
    step_maps = batched_expm(exponent)
    phi = step_maps[0]
    for k in range(1, n):
        phi = step_maps[k] @ phi
    phi[:r, :] /= d[:, None]
    phi[:, :r] *= d[None, :]
    return phi


#: Pade (m, m) coefficients and the 1-norm bounds below which each is accurate to double
#: precision (Higham 2005, SIAM J. Matrix Anal. Appl. 26:1179, table 2.3 and eq. 2.3).
_PADE = {
    3: ((120.0, 60.0, 12.0, 1.0), 1.495585217958292e-2),
    5: ((30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0), 2.539398330063230e-1),
    7: ((17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0), 9.504178996162932e-1),
    9: ((17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0, 110880.0, 3960.0,
         90.0, 1.0), 2.097847961257068e0),
    13: ((64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
          129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
          40840800.0, 960960.0, 16380.0, 182.0, 1.0), 5.371920351148152e0),
}


def batched_expm(matrices: FloatArray) -> FloatArray:
    """``expm`` of every matrix of a stack (n, k, k) by Higham's (2005) scaling and squaring:
    the lowest Pade degree in {3, 5, 7, 9} whose bound holds for the whole stack, else degree
    13 with the number of squarings chosen per matrix.

    (scipy.linalg.expm on a stack is slow for small matrices: about 8 ms per 2 x 2 matrix
    in scipy 1.17.)
    """
    a = np.asarray(matrices, dtype=float)
    eye = np.eye(a.shape[-1])
    norms = np.abs(a).sum(axis=-2).max(axis=-1)
    largest = float(norms.max(initial=0.0))
    a2 = a @ a
    for degree in (3, 5, 7, 9):
        b, theta = _PADE[degree]
        if largest <= theta:
            powers = [eye, a2]
            while len(powers) <= degree // 2:
                powers.append(powers[-1] @ a2)
            u = a @ sum(b[2 * j + 1] * powers[j] for j in range(degree // 2 + 1))
            v = sum(b[2 * j] * powers[j] for j in range(degree // 2 + 1))
            return np.linalg.solve(v - u, v + u)
    b, theta = _PADE[13]
    squarings = np.maximum(0, np.ceil(np.log2(np.maximum(norms, 1e-300) / theta))).astype(np.int64)
    scale = (2.0 ** squarings)[:, None, None]
    a = a / scale
    a2 = a2 / scale**2
    a4 = a2 @ a2
    a6 = a4 @ a2
    u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * eye)
    v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * eye
    result = np.linalg.solve(v - u, v + u)
    for level in range(int(squarings.max(initial=0))):
        more = squarings > level
        result[more] = result[more] @ result[more]
    return result


def linear_periodic_monodromy(mass: FloatArray, stiffness_at: Callable[[FloatArray], FloatArray],
                              damping_at: Callable[[FloatArray], FloatArray], period_s: float,
                              steps: int = DEFAULT_STEPS,
                              samples_per_step: int = DEFAULT_SAMPLES_PER_STEP) -> FloatArray:
    """Monodromy matrix of ``M y'' + C(t) y' + K(t) y = 0`` with T-periodic K and C (e.g. Mathieu's equation).

    ``stiffness_at(t)``, ``damping_at(t)``: the matrices at the times ``t`` (n,) [s] as an
    (n, R, R) stack.  Same Magnus steps and moments as :func:`monodromy_matrix`.
    """
    period = check_number("period_s", period_s, 0.0, math.inf, unit="s")
    n = check_integer("steps", steps, 4, MAX_STEPS)
    m = check_integer("samples_per_step", samples_per_step, 1, MAX_SAMPLES_PER_STEP)
    h = period / n
    offsets, weights = _gauss_legendre(m)
    t = ((np.arange(n)[:, None] + offsets[None, :]) * h).ravel()
    w0 = h * weights
    w1 = (offsets - 0.5) * w0

    def moments(values: FloatArray) -> tuple[FloatArray, FloatArray]:
        v = np.asarray(values, dtype=float).reshape(n, m, *values.shape[1:])
        return np.einsum("nm...,m->n...", v, w0), np.einsum("nm...,m->n...", v, w1)

    return magnus_monodromy(np.asarray(mass, dtype=float), moments(stiffness_at(t)), moments(damping_at(t)), h)


def _solve_mass(factor: tuple[FloatArray, bool], matrices: FloatArray) -> FloatArray:
    """``M^-1 @ matrices[k]`` for a stack (m, R, R)."""
    m, r, _ = matrices.shape
    stacked = matrices.transpose(1, 0, 2).reshape(r, m * r)
    return scipy.linalg.cho_solve(factor, stacked).reshape(r, m, r).transpose(1, 0, 2)


def exponents_from_monodromy(phi: FloatArray, omega_rad_s: float) -> ComplexArray:
    """``log(eig(Phi)) / T`` [1/s], principal logarithm (``-Omega/2 < Im <= Omega/2``), by descending real part."""
    multipliers = scipy.linalg.eigvals(phi, check_finite=False)
    magnitude = np.maximum(np.abs(multipliers), _TINY)
    exponents = (np.log(magnitude) + 1j * np.angle(multipliers)) * (omega_rad_s / (2.0 * math.pi))
    return exponents[np.argsort(-exponents.real, kind="stable")]


def monodromy_exponents(system: ContactSystem, coefficients: FloatArray, omega_rad_s: float, harmonics: int,
                        steps: int = DEFAULT_STEPS, *, samples_per_step: int = DEFAULT_SAMPLES_PER_STEP,
                        include_damping: bool = True, saltation: bool = True) -> ComplexArray:
    """Floquet exponents [1/s] (2R,) of an HB solution from :func:`monodromy_matrix`, folded
    (``|Im| <= Omega / 2``), by descending real part."""
    phi = monodromy_matrix(system, coefficients, omega_rad_s, harmonics, steps, samples_per_step=samples_per_step,
                           include_damping=include_damping, saltation=saltation)
    return exponents_from_monodromy(phi, omega_rad_s)
