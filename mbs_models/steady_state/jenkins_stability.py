"""Floquet stability of a harmonic-balance solution with elastic Coulomb friction (Jenkins elements).

The Jenkins element of :mod:`.elastic_friction` has a state, the slider: Hill's method
and :mod:`.monodromy` (a pointwise tangent of ``q`` alone) do not apply.  Here the
perturbation carries it: the state is ``x = (dq, dq', df)``, ``df`` (2, n_c) the
tangential-force perturbations of every contact (2R + 2 n_c numbers), and the monodromy
is that of the variational system *on the AFT's own time grid* ``tau_n = 2 pi n / N_t``,
about the HB solution ``q*(tau)`` and the slider forces of its return map.

**Friction, per sample** (the derivative formulas of :mod:`.elastic_friction` applied to
a perturbation; ``u = f_trial / |f_trial|``, ``ds = T dq``, ``dN = k_n G dq``)::

    stick:  df_n = df_{n-1} + k_t (ds_n - ds_{n-1}),
    slip:   df_n = mu u dN_n + (mu N_n / |f_trial|) (I - u u^T) (df_{n-1} + k_t (ds_n - ds_{n-1})).

**Structure, per step** ``(tau_{n-1}, tau_n]``: the exact solution operator of the frozen
linear system, by the fourth-order Magnus step of :mod:`.monodromy` (the law's tangent and
damping ``dF/ddelta``, ``dF/drate`` integrated by ``samples_per_step`` Gauss points, the
saltation impulse at a contact closure with a force jump, the same code), so that without
friction the result *is* :func:`.monodromy.monodromy_matrix` with ``steps = N_t``.  A
contact that sticks at ``tau_n`` is on that step what the continuous Jenkins element is in
stick: the spring ``k_t`` (added to the step's stiffness, exactly) plus the constant force
``df_{n-1} - k_t ds_{n-1}``; a contact that slips at ``tau_n`` acts with the force
interpolated linearly from ``df_{n-1}`` to ``df_n``.  These inputs are carried through the
exponential by the augmented matrix (Van Loan 1978)::

    d/dt (y, w, g) = [[A(t), B, 0], [0, 0, I/h], [0, 0, 0]] (y, w, g),   B = [0; -M^-1],

``y = (dq, dq')``, ``w`` the generalised force ``T^T df`` (the spring part excluded) and
``g`` its increment over the step; its Magnus exponential gives ``y_n = Phi y_{n-1} +
Gamma_w w_{n-1} + Gamma_g g``.  ``df_n`` depends on ``dq_n`` (the return map is implicit),
so each step solves an R x R system.  An implicit one-step scheme on the samples alone
(Newmark's average acceleration, as :mod:`comparisons.hbm.friction_check`) was not taken:
with 64 samples a period the PRSA's reduced bases hold modes at 60-80 kHz with damping
ratios 3e-4, whose multipliers the trapezoidal rule moves from 0.89 to 0.99 (it damps
``omega h`` >> 1 by ``1 / (1 + (omega h / 2)^2)``), and those would be the largest ones.

**Neutral multipliers.**  A contact that sticks at every sample keeps any slider offset:
``dz = df - k_t ds`` is constant over the period, so in the coordinates ``(y, dz_stuck,
df_others)`` the monodromy is block-triangular with an identity block: the ``2 n_stuck``
multipliers exactly 1 of the family of periodic states (docs/harmonic_balance.md: "not one
isolated orbit"), and the others are those of the monodromy with ``dz_stuck = 0``, i.e. with
those contacts replaced by their springs.  Only the latter is formed, of size ``2R + 2
n_slipping`` (n_slipping: the contacts that slip at some sample); the solution is called
stable when all *its* multipliers lie inside ``|mu| < exp(2 pi tolerance)`` (as
:mod:`.stability`: ``Re lambda < tolerance Omega``): it attracts its neighbourhood onto the
family, and the neutral count says how large the family is.  A contact that slips along a
fixed direction forgets its perturbation (multiplier 0); across the slip direction it keeps
the product of ``mu N / |f_trial|`` over its slip samples.  A sample where ``|f_trial|``
passes ``mu N`` only by round-off (:data:`MARGINAL_SLIP`) is linearised as stick (the map is
not differentiable there).

**Vibrations and quasi-static modes.**  A contact that slips little keeps most of its offset
across the slip: multipliers just below 1 (1 - 5e-5 on the reduced test design), whose
eigenvectors are slider offsets and the static deflection they hold, with no velocity.
They are the family's neighbourhood relaxing slowly, not a vibration that might grow;
:attr:`JenkinsFloquet.kinetic_share` (the eigenvector's kinetic share of its energy: about
1/2 for a vibration, below 1e-3 for these) tells them apart, and
:attr:`JenkinsFloquet.max_abs_vibration` is the largest multiplier of a vibration.

**Convergence.**  Stick-slip switches fall on the samples, so the multipliers converge to
the continuous Jenkins element's at first order in ``1 / N_t`` (``time_samples``; the slider
state is then re-marched on the finer grid from the HB's ``q*(tau)``), and on top the HB's
own truncation error.  Measured: docs/harmonic_balance.md, "Floquet stability with the
elastic law".

**Cost.**  One law evaluation on ``N_t m x n_c`` samples, N_t exponentials of size 4R, a
march of ``2R + 2 n_slipping`` columns and one dense eigenproblem of that size (Arnoldi on
the march as an operator, :func:`scipy.sparse.linalg.eigs`, above :data:`DENSE_LIMIT`):
0.5-1 s a point on the default PRSA (R = 26, 165 of 330 contacts slipping, state 382, one
core).  The quadrature, the saltation impulses and the exponentials are
:mod:`.monodromy`'s own functions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from numpy.typing import NDArray

from .branch import (
    Branch,
    BranchEvent,
    contact_open_intervals,
    locate_sign_changes,
    stable_peak,
)
from .elastic_friction import ElasticCoulombFriction, hysteretic
from .fourier import default_time_samples
from .friction import along_tangents
from .monodromy import (
    DEFAULT_SAMPLES_PER_STEP,
    MAX_SAMPLES_PER_STEP,
    _synthesis,
    batched_expm,
    step_moments,
)
from .system import ContactSystem
from .validation import check_harmonics, check_integer, check_number, check_time_samples

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Reduced state sizes ``2R + 2 n_slipping`` up to which the monodromy is formed and
#: solved densely ("auto"); above, the largest multipliers by Arnoldi.
DENSE_LIMIT = 1500
#: Arnoldi: multipliers computed beyond 2R.
ARNOLDI_EXTRA = 8
SOLVERS = ("auto", "dense", "arnoldi")
#: A sample where ``|f_trial|`` exceeds the limit ``mu N`` by less than this fraction of it
#: (round-off) is linearised as stick: the return map is not differentiable there, and the
#: stick branch keeps such a contact's slider offsets neutral (multipliers exactly 1)
#: instead of multipliers ``1 + O(1e-15)`` across the slip.
MARGINAL_SLIP = 1e-9
#: Kinetic energy share above which an eigenvector is a vibration (1/2 for an undamped
#: mode; ``(|lambda| / omega)^2 / 2`` for a slow real exponent).
VIBRATION_SHARE = 0.05

_TINY = float(np.finfo(float).tiny)


@dataclass(frozen=True, eq=False)
class JenkinsFloquet:
    """Floquet multipliers of an HB solution with Jenkins friction (module docstring).

    Attributes
    ----------
    multipliers : ndarray of complex
        The non-neutral multipliers, by descending magnitude (all ``2R + 2 n_slipping`` of
        them with the dense solver; the largest ``2R + ARNOLDI_EXTRA`` with Arnoldi).
    kinetic_share : ndarray
        Per multiplier the kinetic share of its eigenvector's energy, ``|dq'|_M^2 / (|dq'|_M^2
        + |dq|_K^2 + |df|^2 / k_t)`` in [0, 1/2]: about 1/2 for a vibration of the structure,
        near 0 for a quasi-static one: a slider's memory (a contact that slips little keeps
        most of its offset across the slip direction, a multiplier just below 1) and the
        deflection it holds.
    neutral_count : int
        Multipliers exactly 1 left out: 2 per contact stuck throughout the period.
    stable : bool
        ``max |mu| < exp(2 pi tolerance)`` over ``multipliers``.
    max_abs_multiplier : float
    omega_rad_s : float
    time_samples : int
        N_t of the grid the variational system is marched on.
    slipping_contacts : int
        Contacts that slip at some sample (their sliders are in the state).
    state_size : int
        ``2R + 2 n_c``, the full state (``len(multipliers) + neutral_count`` when dense).
    method : str
    """

    multipliers: ComplexArray
    kinetic_share: FloatArray
    neutral_count: int
    stable: bool
    max_abs_multiplier: float
    omega_rad_s: float
    time_samples: int
    slipping_contacts: int
    state_size: int
    method: str

    @property
    def exponents(self) -> ComplexArray:
        """``log(mu) / T`` [1/s] of :attr:`multipliers` (principal logarithm: ``|Im| <= Omega / 2``)."""
        return multipliers_to_exponents(self.multipliers, self.omega_rad_s)

    @property
    def vibration(self) -> ComplexArray:
        """The multipliers of vibrations (``kinetic_share >= VIBRATION_SHARE``), by descending magnitude."""
        return self.multipliers[self.kinetic_share >= VIBRATION_SHARE]

    @property
    def max_abs_vibration(self) -> float:
        """The largest ``|mu|`` of :attr:`vibration` (0 if none)."""
        chosen = self.vibration
        return float(np.abs(chosen[0])) if chosen.size else 0.0

    def leading_exponents(self, count: int) -> ComplexArray:
        """The exponents of the ``count`` largest multipliers, by descending real part
        (``count = 2R``: the shape of :attr:`.branch.Branch.floquet_exponents`)."""
        chosen = self.exponents[:count]
        return chosen[np.argsort(-chosen.real, kind="stable")]


def multipliers_to_exponents(multipliers: ComplexArray, omega_rad_s: float) -> ComplexArray:
    """``(log |mu| + i arg mu) Omega / (2 pi)``; a zero multiplier gives ``log(tiny)``."""
    mu = np.asarray(multipliers, dtype=complex)
    return (np.log(np.maximum(np.abs(mu), _TINY)) + 1j * np.angle(mu)) * (omega_rad_s / (2.0 * math.pi))


def periodic_slider_state(friction: ElasticCoulombFriction, slip_m: FloatArray,
                          normal_force_n: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The return map of :meth:`.elastic_friction.ElasticCoulombFriction.march` (same start, same
    passes) with its trial forces: ``(force, trial, sliding, limit)`` of the last pass, shapes
    (2, N_t, n_c), (2, N_t, n_c), (N_t, n_c) and (N_t, n_c)."""
    s = np.asarray(slip_m, dtype=float)
    limit = friction.coefficient * np.maximum(np.asarray(normal_force_n, dtype=float), 0.0)
    k_t = friction.tangential_stiffness_n_per_m
    n_t = s.shape[1]
    force, trial = np.empty_like(s), np.empty_like(s)
    sliding = np.zeros(limit.shape, dtype=bool)
    f = k_t * (s[:, 0] - s.mean(axis=1))
    previous = s[:, 0]
    for p in range(friction.passes):
        for n in range(n_t):
            t = f if (p == 0 and n == 0) else f + k_t * (s[:, n] - previous)
            size = np.sqrt(t[0] ** 2 + t[1] ** 2)
            slides = size > limit[n]
            f = np.where(slides, limit[n] * (t / np.where(slides, size, 1.0)), t)
            previous = s[:, n]
            if p == friction.passes - 1:
                force[:, n], trial[:, n], sliding[n] = f, t, slides
    return force, trial, sliding, limit


@dataclass(frozen=True, eq=False)
class _Steps:
    """Per step k (from tau_k to tau_{k+1}, its friction state that of sample (k + 1) mod N_t)."""

    phi: FloatArray  # (N, 2R, 2R)
    gamma_w: FloatArray  # (N, 2R, R)
    solve: FloatArray  # (N, R, R): (I - Gamma_g,q K_L)^-1
    correction: FloatArray  # (N, 2R, R): Gamma_g K_L
    gamma_g: FloatArray  # (N, 2R, R)
    stick: FloatArray  # (N, n_s): 1 where the tracked contact sticks
    p: FloatArray  # (N, 2, 2, n_s): I (stick) or ratio (I - u u^T) (slip)
    w: FloatArray  # (N, 2, n_s): 0 (stick) or mu u k_n (slip)
    maps: FloatArray  # (2, n_s, R)
    gap: FloatArray  # (n_s, R)
    k_t: FloatArray  # (n_s,)
    mass: FloatArray  # (R, R)
    stiffness: FloatArray  # (R, R): the mean of K(t) with the stuck springs (energy of an eigenvector)


def jenkins_floquet(system: ContactSystem, coefficients: FloatArray, omega_rad_s: float, harmonics: int,
                    time_samples: int | None = None, *, samples_per_step: int = DEFAULT_SAMPLES_PER_STEP,
                    saltation: bool = True, tolerance: float = 1e-6, solver: str = "auto") -> JenkinsFloquet:
    """Floquet multipliers of the HB solution ``coefficients`` with Jenkins friction (module docstring).

    Parameters
    ----------
    system : ContactSystem
        With :class:`.elastic_friction.ElasticCoulombFriction` (or no friction: then the
        result is :func:`.monodromy.monodromy_matrix`'s with ``steps = time_samples``).
    coefficients : ndarray, shape (R (2H + 1),) or (2H + 1, R)
        Q [m] as the solver stores it (``Branch.coefficients[i]``).
    omega_rad_s : float
    harmonics : int
        H of ``coefficients``.
    time_samples : int, optional
        N_t of the grid: the HB's (``Branch.time_samples``; default
        :func:`.fourier.default_time_samples`) reproduces its slider state exactly; a finer
        grid re-marches the return map on ``q*(tau)`` (convergence).
    samples_per_step : int
        Gauss points per step for the law's tangent (as :mod:`.monodromy`), in [1, 64].
    saltation : bool
        The impulse of a normal-force jump at a contact closure (as :mod:`.monodromy`).
    tolerance : float
        Stable iff ``max |mu| < exp(2 pi tolerance)`` (``Re lambda < tolerance Omega``).
    solver : {"auto", "dense", "arnoldi"}
        "auto": dense up to :data:`DENSE_LIMIT` states, else Arnoldi (which falls back to
        dense when the state is too small for ``2R + ARNOLDI_EXTRA`` eigenvalues).
    """
    omega = check_number("omega_rad_s", omega_rad_s, 0.0, math.inf, unit="rad/s")
    h_count = check_harmonics(harmonics)
    n = default_time_samples(h_count) if time_samples is None else check_time_samples(time_samples, h_count)
    m = check_integer("samples_per_step", samples_per_step, 1, MAX_SAMPLES_PER_STEP)
    check_number("tolerance", tolerance, 0.0, 1.0, low_open=False)
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r} is not allowed; allowed {', '.join(SOLVERS)}")
    friction = system.friction
    if friction is not None and not hysteretic(friction):
        raise ValueError("jenkins_floquet needs the elastic-Coulomb friction (or none); the regularised law has "
                         "no state: use the monodromy or Hill's method")
    r = system.coordinate_count
    q = np.asarray(coefficients, dtype=float).reshape(2 * h_count + 1, r)
    steps = _step_data(system, q, omega, h_count, n, m, saltation)
    size = 2 * r + 2 * steps.k_t.size
    use_dense = solver == "dense" or (solver == "auto" and size <= DENSE_LIMIT) or size <= 2 * r + ARNOLDI_EXTRA + 2
    if use_dense:
        x, f = _march(steps, np.eye(2 * r, size), np.eye(size)[2 * r :].reshape(2, steps.k_t.size, size))
        multipliers, vectors = scipy.linalg.eig(np.vstack([x, f.reshape(size - 2 * r, size)]), check_finite=False)
        how = "dense"
    else:
        operator = scipy.sparse.linalg.LinearOperator((size, size), matvec=lambda v: _apply(steps, v), dtype=float)
        multipliers, vectors = scipy.sparse.linalg.eigs(operator, k=2 * r + ARNOLDI_EXTRA, which="LM", tol=1e-10)
        how = "Arnoldi"
    order = np.argsort(-np.abs(multipliers), kind="stable")
    multipliers, share = multipliers[order], _kinetic_share(steps, vectors[:, order])
    largest = float(np.abs(multipliers[0])) if multipliers.size else 0.0
    stuck = system.contact_count - steps.k_t.size if friction is not None else 0
    method = (f"Jenkins monodromy on {n} samples ({how}, state {size} of {2 * r + 2 * system.contact_count}; "
              f"{2 * stuck} neutral multipliers of {stuck} stuck contacts)")
    return JenkinsFloquet(multipliers, share, 2 * stuck, bool(largest < math.exp(2.0 * math.pi * tolerance)),
                          largest, omega, n, int(steps.k_t.size), 2 * r + 2 * system.contact_count, method)


def _kinetic_share(steps: _Steps, vectors: ComplexArray) -> FloatArray:
    """Per eigenvector ``|dq'|_M^2 / (|dq'|_M^2 + |dq|_K^2 + |df|^2 / k_t)`` (K the mean stiffness
    over the period with the stuck springs, symmetric part)."""
    r = steps.mass.shape[0]
    dq, dv, df = vectors[:r], vectors[r : 2 * r], vectors[2 * r :]
    kinetic = np.abs(np.einsum("ik,ij,jk->k", dv.conj(), steps.mass, dv))
    potential = np.abs(np.einsum("ik,ij,jk->k", dq.conj(), steps.stiffness, dq))
    sliders = (np.abs(df) ** 2 / np.tile(steps.k_t, 2)[:, None]).sum(axis=0)
    return kinetic / np.maximum(kinetic + potential + sliders, _TINY)


def with_jenkins_stability(system: ContactSystem, branch: Branch, *, tolerance: float = 1e-6,
                           samples_per_step: int = DEFAULT_SAMPLES_PER_STEP,
                           progress: Callable[[int, JenkinsFloquet], None] | None = None) -> Branch:
    """``branch`` (solved with ``stability=False``) with every point's stability by :func:`jenkins_floquet`.

    Per point: ``stable``, ``max_floquet_real = log(max |mu|) Omega / (2 pi)``,
    ``floquet_exponents`` the 2R exponents of the largest multipliers; then, as
    :func:`.frequency_response.frequency_response` does with stability, the stability
    changes (sign changes of ``max_floquet_real - tolerance Omega``; a change by a real
    multiplier next to a fold is put at the fold), ``peak`` the largest *stable* response
    (:func:`.branch.stable_peak`, the branch's located peak and its folds as candidates),
    ``unstable_peak`` and the contact-open intervals of stable states.  The bifurcations
    stay the folds: the Neimark-Sacker and period-doubling location of :mod:`.bifurcations`
    works on Hill's eigenvectors, which this state does not have.  ``progress(i, result)``
    after each point.
    """
    if branch.stability_computed:
        raise ValueError("branch already has its stability; allowed a branch solved with stability = False")
    n, r = branch.point_count, system.coordinate_count
    omega = branch.omega_rad_s
    stable = np.zeros(n, dtype=bool)
    max_real = np.full(n, np.nan)
    exponents = np.zeros((n, 2 * r), dtype=complex)
    for i in range(n):
        result = jenkins_floquet(system, branch.coefficients[i], float(omega[i]), branch.harmonics,
                                 branch.time_samples, samples_per_step=samples_per_step, tolerance=tolerance)
        stable[i] = result.stable
        max_real[i] = math.log(max(result.max_abs_multiplier, _TINY)) * omega[i] / (2.0 * math.pi)
        exponents[i] = result.leading_exponents(2 * r)
        if progress is not None:
            progress(i, result)
    s, response = branch.arclength, branch.response_amplitude
    margin = max_real - tolerance * omega
    changes = []
    for event in locate_sign_changes("stability change", s, omega, response, margin, ("stable", "unstable")):
        i = event.segment
        unstable_end = i if margin[i] >= 0.0 else i + 1
        leading = exponents[unstable_end][np.argmax(exponents[unstable_end].real)]
        near = [f for f in branch.folds if abs(f.segment - i) <= 1]
        if abs(leading.imag) <= 1e-8 * omega[unstable_end] and near:
            fold = min(near, key=lambda f: abs(f.arclength - event.arclength))
            event = BranchEvent(event.kind, fold.omega_rad_s, fold.response_amplitude, fold.arclength, i,
                                event.detail + " (real multiplier +1: at the fold)")
        changes.append(event)
    boundaries = branch.bifurcations
    return replace(branch, stable=stable, max_floquet_real=max_real, floquet_exponents=exponents,
                   stability_changes=tuple(changes), stability_computed=True,
                   peak=stable_peak(s, omega, response, stable, branch.peak, boundaries),
                   unstable_peak=stable_peak(s, omega, response, stable, branch.peak, boundaries, want_stable=False),
                   contact_open_intervals_rad_s=contact_open_intervals(s, omega, branch.min_approach_m, stable,
                                                                       boundaries))


def _apply(steps: _Steps, vector: FloatArray) -> FloatArray:
    """The reduced monodromy applied to one state vector ``(dq, dq', df_slipping)``."""
    r = steps.phi.shape[2] // 2
    v = np.asarray(vector, dtype=float).ravel()
    x, f = _march(steps, v[: 2 * r, None], v[2 * r :].reshape(2, steps.k_t.size, 1))
    return np.concatenate([x[:, 0], f.reshape(-1)])


def _march(steps: _Steps, x: FloatArray, f: FloatArray) -> tuple[FloatArray, FloatArray]:
    """One period of the variational system for the columns ``x`` (2R, m), ``f`` (2, n_s, m)."""
    r = steps.phi.shape[2] // 2
    maps, k_t = steps.maps, steps.k_t[:, None]
    stacked = np.vstack([maps[0], maps[1], steps.gap])  # (3 n_s, R)
    n_s, columns = k_t.shape[0], x.shape[1]
    s_prev = (stacked[: 2 * n_s] @ x[:r]).reshape(2, n_s, columns)
    for k in range(steps.phi.shape[0]):
        stick = steps.stick[k][:, None]
        p = steps.p[k]
        relaxed = f - k_t * s_prev  # stick: the slider offset dz, constant on the step
        base = np.where(stick > 0.0, relaxed, f)
        increment = (1.0 - stick) * (np.einsum("abc,bcm->acm", p, relaxed) - f)
        w0 = maps[0].T @ base[0] + maps[1].T @ base[1]
        g = maps[0].T @ increment[0] + maps[1].T @ increment[1]
        predicted = steps.phi[k] @ x + steps.gamma_w[k] @ w0 + steps.gamma_g[k] @ g
        dq = steps.solve[k] @ predicted[:r]
        x = predicted + steps.correction[k] @ dq
        z = stacked @ dq
        s_new = z[: 2 * n_s].reshape(2, n_s, columns)
        f = np.einsum("abc,bcm->acm", p, f + k_t * (s_new - s_prev)) + steps.w[k][:, :, None] * z[2 * n_s :][None]
        s_prev = s_new
    return x, f


def _step_data(system: ContactSystem, q: FloatArray, omega: float, harmonics: int, n: int, m: int,
               saltation: bool) -> _Steps:
    """The slider state on the grid, the per-step exponentials and friction coefficients."""
    r = system.coordinate_count
    g = system.gap_map
    friction = system.friction
    tau_grid = 2.0 * math.pi * np.arange(n) / n
    samples = _synthesis(harmonics, tau_grid) @ q  # (N, R)
    n_c = system.contact_count
    if friction is None:
        stick_all = np.zeros((n, n_c))
        tracked = np.zeros(0, dtype=np.int64)
        p = np.zeros((n, 2, 2, 0))
        w = np.zeros((n, 2, 0))
        maps = np.zeros((2, 0, r))
        k_t = np.zeros(0)
    else:
        delta_grid = system.approach0_m + samples @ g.T
        normal, normal_k, _ = system.law.evaluate(delta_grid, np.zeros_like(delta_grid))
        normal, normal_k = np.asarray(normal, dtype=float), np.asarray(normal_k, dtype=float)
        _, trial, sliding, limit = periodic_slider_state(friction, along_tangents(friction.tangent_maps, samples),
                                                         normal)
        size = np.sqrt(trial[0] ** 2 + trial[1] ** 2)
        sliding = sliding & (size > limit * (1.0 + MARGINAL_SLIP))
        tracked = np.flatnonzero(np.any(sliding, axis=0))
        stick_all = (~sliding).astype(float)  # (N, n_c), by sample
        safe = np.where(sliding, size, 1.0)
        u = np.where(sliding[None], trial / safe[None], 0.0)
        ratio = np.where(sliding, limit / safe, 1.0)
        eye = np.eye(2)[:, :, None, None]
        p_all = ratio[None, None] * (eye - u[:, None] * u[None, :])  # (2, 2, N, n_c); stick: I
        w_all = u * (friction.coefficient * (limit > 0.0) * normal_k)[None]  # (2, N, n_c)
        p = np.moveaxis(p_all[:, :, :, tracked], 2, 0)
        w = np.moveaxis(w_all[:, :, tracked], 1, 0)
        maps, k_t = friction.tangent_maps[:, tracked], friction.tangential_stiffness_n_per_m[tracked]
    ends = (np.arange(n) + 1) % n  # step k ends at sample k + 1
    k0, k1, c0, c1 = _moments(system, q, omega, harmonics, n, m, saltation, stick_all[ends])
    h = 2.0 * math.pi / omega / n
    phi, gamma_w, gamma_g = _exponentials(system.mass_matrix, k0, k1, c0, c1, h)
    stick = stick_all[ends][:, tracked]
    p, w = p[ends], w[ends]
    # K_L = sum over the slipping contacts of T^T (P k_t T + W G), per step
    gap = g[tracked]
    coupling = np.zeros((n, r, r))
    slip = 1.0 - stick
    for a in range(2):
        for b, right in enumerate((maps[0], maps[1], gap)):
            weight = slip * (p[:, a, b] * k_t if b < 2 else w[:, a])
            coupling += (weight @ (maps[a][:, :, None] * right[:, None, :]).reshape(-1, r * r)).reshape(n, r, r)
    correction = gamma_g @ coupling
    solve = np.linalg.inv(np.eye(r)[None] - correction[:, :r])
    mean = k0.sum(axis=0) / (n * h)
    return _Steps(phi, gamma_w, solve, correction, gamma_g, stick, p, w, maps, gap, k_t, system.mass_matrix,
                  0.5 * (mean + mean.T))


def _moments(system: ContactSystem, q: FloatArray, omega: float, harmonics: int, n: int, m: int, saltation: bool,
             stuck: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Per step the zeroth and first moments of K(t) and C(t) (as :func:`.monodromy.monodromy_matrix`),
    the stiffness with the springs ``k_t`` of the contacts that stick at the step's end
    (``stuck`` (N, n_c), 1 or 0; constant over the step)."""
    r = system.coordinate_count
    parts = step_moments(system, q, omega, harmonics, n, m, saltation=saltation)
    k0, k1, c0, c1, h = parts.stiffness0, parts.stiffness1, parts.damping0, parts.damping1, parts.step_s
    friction = system.friction
    if friction is not None:
        maps = friction.tangent_maps
        springs = (maps[0][:, :, None] * maps[0][:, None, :] + maps[1][:, :, None] * maps[1][:, None, :])
        k0 = k0 + h * ((stuck * friction.tangential_stiffness_n_per_m) @ springs.reshape(-1, r * r)).reshape(n, r, r)
    return k0, k1, c0, c1


def _exponentials(mass: FloatArray, k0: FloatArray, k1: FloatArray, c0: FloatArray, c1: FloatArray,
                  h: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Phi, Gamma_w, Gamma_g)`` per step from the Magnus exponential of the augmented system
    (module docstring), balanced as :func:`.monodromy.magnus_monodromy`."""
    n, r, _ = k0.shape
    inverse = scipy.linalg.cho_solve(scipy.linalg.cho_factor(0.5 * (mass + mass.T)), np.eye(r))
    a0 = np.zeros((n, 2 * r, 2 * r))
    a1 = np.zeros_like(a0)
    a0[:, :r, r:] = h * np.eye(r)
    a0[:, r:, :r] = -inverse @ k0
    a0[:, r:, r:] = -inverse @ c0
    a1[:, r:, :r] = -inverse @ k1
    a1[:, r:, r:] = -inverse @ c1
    input_block = np.zeros((2 * r, r))
    input_block[r:] = -h * inverse  # h B
    yy = a0 + (a1 @ a0 - a0 @ a1)
    yw = input_block[None] + a1 @ input_block[None]
    # balance y~ = (d q, q'), d the coordinates' frequencies; scale the inputs to the same size
    mean_stiffness = -a0[:, r:, :r].sum(axis=0) / (n * h)
    d = np.sqrt(np.maximum(np.abs(np.diag(mean_stiffness)), (1.0 / (n * h)) ** 2))
    scale_rows = np.concatenate([d, np.ones(r)])
    yy = yy * scale_rows[None, :, None] / scale_rows[None, None, :]
    yw = yw * scale_rows[None, :, None]
    norm_yy = np.abs(yy).sum(axis=1).max(axis=1)
    norm_yw = np.maximum(np.abs(yw).sum(axis=1).max(axis=1), _TINY)
    s = np.maximum(norm_yy, 1.0) / norm_yw  # per step: w~ = w / s
    augmented = np.zeros((n, 4 * r, 4 * r))
    augmented[:, : 2 * r, : 2 * r] = yy
    augmented[:, : 2 * r, 2 * r : 3 * r] = yw * s[:, None, None]
    augmented[:, 2 * r : 3 * r, 3 * r :] = np.eye(r)
    exp = batched_expm(augmented)
    unscale = 1.0 / scale_rows
    phi = exp[:, : 2 * r, : 2 * r] * unscale[None, :, None] * scale_rows[None, None, :]
    gamma_w = exp[:, : 2 * r, 2 * r : 3 * r] * unscale[None, :, None] / s[:, None, None]
    gamma_g = exp[:, : 2 * r, 3 * r :] * unscale[None, :, None] / s[:, None, None]
    return phi, gamma_w, gamma_g
