"""Time-domain check of a harmonic-balance solution with elastic-Coulomb friction.

The Jenkins element of :mod:`mbs_models.steady_state.elastic_friction` has a state (the
slider), so the HB's Floquet methods cannot tell whether a periodic solution with
friction is stable (``prsa hbm`` says "stability not computed").  This module integrates
the HB's own (reduced) contact system in time,

    M q'' + C q' + K q + G^T F(delta0 + G q, G q') + T_1^T f_1 + T_2^T f_2 = f_static + b A cos(Omega t),

from the HB solution's state at ``t = 0`` (``q(0) = E(0) Q``, ``q'(0) = Omega E(0) D Q``
and the HB's tangential forces at its first time sample as the slider state), and
measures the first harmonic of the output ``y = c . q`` period by period.  If the time
response stays at the HB's first harmonic the HB solution is (numerically) a periodic
state the system settles on; if it drifts away, the HB point is not attracting (or the
HB is inaccurate), and the drift shows where it goes.

**Integrator.**  Newmark's average-acceleration rule (trapezoidal; implicit,
unconditionally stable, no numerical damping, period error ``(Omega dt)^2 / 12``) on the
whole equation, with the nonlinear forces at the end of the step solved by Newton's
method.  The friction force is the implicit (backward) return map of the step,

    f_trial = f_n + k_t (T q_{n+1} - T q_n),   f_{n+1} = clip(f_trial, mu N(q_{n+1})),

``N`` the law's elastic force (zero rate) and the clip radial, as the HB's march on its
time samples (:meth:`ElasticCoulombFriction.march`) with the step for the sample
spacing.  The iteration matrix is the stuck tangent at the start state (inverted once);
a step whose modified-Newton iterations do not converge in :data:`MODIFIED_ITERATIONS`
gets the consistent tangent (the Jenkins derivative of
:mod:`mbs_models.steady_state.elastic_friction`'s module docstring, the law's
``dF/ddelta`` and ``2/dt dF/drate``).  An explicit central-difference scheme would need
``pi omega_max / Omega`` steps a period, about 155 at the default design's axial mode
(``omega_max / 2 pi`` = 58 kHz of the stuck tangent system).

**Prewarping** (the default).  The rule's period error ``(Omega dt)^2 / 12`` moves a
resonance by as much; on a resonance's flank, where the amplitude changes fast with the
frequency, it is the largest error of the first harmonic.  Newmark's average acceleration
is the trapezoidal rule, the bilinear map ``s = (2/dt) (z - 1) / (z + 1)``: a harmonic
``z^k``, ``z = exp(i 2 pi / n)`` with n steps a period, is integrated as the exact equation
at ``(2/dt) tan(pi / n)``.  With ``dt = (2 / Omega) tan(pi / n)`` the first harmonic of the
linear part is then exactly the one at Omega (velocities included); the harmonics h >= 2
keep a relative frequency error ``(h^2 - 1) (pi / n)^2 / 3``.  The step samples the periodic
solution at ``tau = 2 pi k / n`` as before (the excitation is ``cos(2 pi k / n)``), and the
friction's return map sees the same samples.

**Accuracy** (measured).  Every contact stuck (a linear system but for the Hertz
law): the prewarped first harmonic equals the HB's to 4e-9 in amplitude (default design,
axial mode, 15 N, 256 steps) and 2e-9 (the reduced test design at 1 N, 64 or 128
steps); without prewarping 3.3e-5 (256 steps, at the peak) and 4.4e-3 (128 steps, on a
flank).  With slip the
stick-slip instants fall between the steps and the first harmonic converges irregularly
with the step: within 1e-4 from 256 to 1024 steps at the default design's 120 N axial
branch, 3e-4 from 64 to 256 steps on the reduced design.

**Not an isolated state.**  A contact that sticks throughout keeps the tangential force
it had when it last slid (or at the start): the periodic states form a family, and the
HB picks the member whose stuck contacts are unloaded at their mean slip
(:mod:`mbs_models.steady_state.elastic_friction`).  From rest (``start_scale = 0``) the
default design's 120 N axial branch settles on the HB's first harmonic at and below the
peak (to 5e-6), but up to 8e-4 away from it above the peak, with mean tangential forces
up to 1 % of the largest tangential force different.  "Attracting" is meant in this sense: the motion
returns to the family, not to one orbit (the Floquet multipliers of the sliders of stuck
contacts are 1).

**First harmonic.**  ``y`` is sampled at the steps (``steps_per_period`` per period);
over whole periods the least-squares fit of ``y0 + a cos + b sin`` is the discrete
Fourier projection, amplitude ``|a - i b|`` and phase ``arg(a - i b)`` (the convention of
:func:`mbs_models.steady_state.fourier.first_harmonic_amplitude`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from mbs_models.steady_state import ContactSystem, FourierBasis, hb_residual
from mbs_models.steady_state.elastic_friction import hysteretic

FloatArray = NDArray[np.float64]

#: Default steps per period: the first-harmonic amplitude at the default design's 120 N
#: axial branch changes by less than 1e-4 when the step is halved (module docstring).
DEFAULT_STEPS_PER_PERIOD = 256
#: Periods at the end over which the settled first harmonic is fitted.
FIT_PERIODS = 5
#: Newton: relative increment tolerance (on the dynamic displacement scale) and iterations.
TOLERANCE = 1e-10
MODIFIED_ITERATIONS = 8
MAX_ITERATIONS = 30


def hb_start_state(system: ContactSystem, basis: FourierBasis, coefficients: FloatArray, omega_rad_s: float,
                   force_amplitude_n: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(q(0), q'(0), f(0))`` of an HB solution: the displacement and velocity at ``tau = 0``
    and the HB's tangential forces (2, n_c) at its first time sample."""
    r = system.coordinate_count
    q = np.asarray(coefficients, dtype=float).reshape(basis.size, r)
    row = basis.synthesis[0]  # [1, 1, 0, 1, 0, ...]
    q0 = row @ q
    v0 = omega_rad_s * (row @ (basis.derivative @ q))
    evaluation = hb_residual(system, basis, q.ravel(), omega_rad_s, force_amplitude_n, jacobian=False)
    forces = evaluation.samples.friction_force_n
    f0 = np.zeros((2, system.contact_count)) if forces is None else np.array(forces[:, 0, :], dtype=float)
    return q0, v0, f0


def first_harmonic(values: FloatArray, samples_per_period: int) -> tuple[FloatArray, FloatArray]:
    """Per whole period of ``values`` (uniform samples, ``samples_per_period`` a period) the
    cosine and sine coefficients ``(a, b)`` of the first harmonic (the discrete Fourier
    projection: the least-squares fit over the period)."""
    n = int(samples_per_period)
    periods = values.size // n
    block = values[: periods * n].reshape(periods, n)
    tau = 2.0 * np.pi * np.arange(n) / n
    return (2.0 / n) * block @ np.cos(tau), (2.0 / n) * block @ np.sin(tau)


def integrate_periodic(system: ContactSystem, omega_rad_s: float, force_amplitude_n: float,
                       start_coefficients: FloatArray, harmonics: int, periods: int,
                       steps_per_period: int | None = None, *, time_samples: int | None = None,
                       fit_periods: int = FIT_PERIODS, tolerance: float = TOLERANCE,
                       start_scale: float = 1.0, prewarp: bool = True) -> dict[str, Any]:
    """Integrate ``system`` over ``periods`` periods of the excitation from an HB solution (module docstring).

    Parameters
    ----------
    system : ContactSystem
        With :class:`ElasticCoulombFriction` (or none: then the slider is absent).
    omega_rad_s, force_amplitude_n : float
        Omega [rad/s] and A [N] of the HB point.
    start_coefficients : ndarray, shape (R (2H + 1),)
        The HB's Q (``branch.coefficients[i]``).
    harmonics, time_samples : int
        H and N_t of the HB solution (N_t None: the solver's default), for its start state.
    periods : int
        Periods integrated, >= fit_periods.
    steps_per_period : int, optional
        Newmark steps per period (default :data:`DEFAULT_STEPS_PER_PERIOD`).
    prewarp : bool
        Integrate with the step ``dt = (2 / Omega) tan(pi / steps_per_period)`` instead of
        ``2 pi / (Omega steps_per_period)`` (excitation and output still ``steps_per_period``
        samples a period): the trapezoidal rule is the bilinear map ``s = (2/dt) (z - 1) / (z + 1)``,
        so the first harmonic is then that of the exact equation at Omega (no period
        error; module docstring, "Prewarping").
    start_scale : float
        The start is the HB state of ``Q`` with its harmonics (not the mean) times this
        factor (1: the HB solution itself; 0: the static state at rest, no tangential
        force; others a perturbed start, to see whether the HB state attracts it).  The
        HB values returned are those of the unscaled ``Q``.

    Returns
    -------
    dict
        ``time_s``, ``output_m``: y over the last ``fit_periods`` periods (``time_s`` the instants of
        the periodic solution the steps stand for, ``2 pi k / (Omega steps_per_period)``); ``amplitude_m``,
        ``phase_rad``: the first harmonic of y fitted over them; ``amplitude_history_m``,
        ``phase_history_rad``: per period; ``hb_amplitude_m``, ``hb_phase_rad``: the HB's first
        harmonic; ``relative_difference``: ``amplitude_m / hb_amplitude_m - 1``;
        ``sliding_fraction``: the share of the normal force at the slip limit over the last
        period (as ``FrictionDamping.sliding_fraction``); ``friction_force_n`` (2, steps_per_period,
        n_c): the tangential forces over the last period, at ``tau = 2 pi j / steps_per_period``
        (comparable with the HB's samples); ``steps_per_period``, ``dt_s``,
        ``newton_iterations_max``, ``consistent_tangent_steps``, ``wall_s``.
    """
    t0 = time.perf_counter()
    omega = float(omega_rad_s)
    amplitude = float(force_amplitude_n)
    n_per = DEFAULT_STEPS_PER_PERIOD if steps_per_period is None else int(steps_per_period)
    periods, fit_periods = int(periods), int(fit_periods)
    if not (omega > 0.0 and math.isfinite(omega)):
        raise ValueError(f"omega_rad_s is {omega_rad_s!r}; allowed a finite value > 0")
    if n_per < 8:
        raise ValueError(f"steps_per_period is {steps_per_period!r}; allowed an integer >= 8")
    if not (1 <= fit_periods <= periods):
        raise ValueError(f"periods is {periods!r} and fit_periods {fit_periods!r}; allowed 1 <= fit_periods <= periods")
    basis = FourierBasis.build(harmonics, time_samples)
    r = system.coordinate_count
    coefficients = np.asarray(start_coefficients, dtype=float).reshape(basis.size, r)
    start = coefficients.copy()
    start[1:] *= float(start_scale)
    q, v, f = hb_start_state(system, basis, start, omega, amplitude)

    m, c, k = system.mass_matrix, system.damping_matrix, system.stiffness_matrix
    g, delta0, law = system.gap_map, system.approach0_m, system.law
    b, f_static, row = system.excitation_shape, system.static_force_n, system.output_row
    friction = system.friction
    if friction is not None and not hysteretic(friction):
        raise ValueError("integrate_periodic needs the elastic-Coulomb friction (or none)")
    maps = friction.tangent_maps if friction is not None else np.zeros((2, system.contact_count, r))
    mu = friction.coefficient if friction is not None else np.zeros(system.contact_count)
    k_t = friction.tangential_stiffness_n_per_m if friction is not None else np.zeros(system.contact_count)
    stacked = np.vstack([g, maps[0], maps[1]])  # (3 n_c, R): rows G, T_1, T_2
    n_c = system.contact_count

    sample_dt = 2.0 * math.pi / (omega * n_per)  # the periodic solution's time between samples
    dt = 2.0 / omega * math.tan(math.pi / n_per) if prewarp else sample_dt
    a0, a1 = 4.0 / dt**2, 2.0 / dt  # a_{n+1} = a0 (q - q_n) - (4/dt) v_n - a_n,  v_{n+1} = a1 (q - q_n) - v_n

    def friction_force(s_new: FloatArray, s_old: FloatArray, f_old: FloatArray, normal: FloatArray) -> tuple:
        trial = f_old + k_t * (s_new - s_old)
        size = np.hypot(trial[0], trial[1])
        limit = mu * np.maximum(normal, 0.0)
        slides = size > limit
        scale = np.where(slides, limit / np.where(slides, size, 1.0), 1.0)
        return trial * scale, slides, trial, size, limit

    law_delta = np.empty((2, n_c))
    law_rate = np.zeros((2, n_c))  # row 1 stays zero: the law's elastic part, the normal force N
    stacked_forces = np.empty(3 * n_c)

    def forces(q_new: FloatArray, v_new: FloatArray, s_old: FloatArray, f_old: FloatArray) -> tuple:
        kinematics = stacked @ q_new  # [G q, T_1 q, T_2 q]
        law_delta[:] = delta0 + kinematics[:n_c]
        law_rate[0] = g @ v_new
        both, k_both, r_both = law.evaluate(law_delta, law_rate)  # one call: the law and its elastic part
        normal = np.asarray(both[1], dtype=float)
        s_new = kinematics[n_c:].reshape(2, n_c)
        f_new, slides, trial, size, limit = friction_force(s_new, s_old, f_old, normal)
        stacked_forces[:n_c] = both[0]
        stacked_forces[n_c:] = f_new.ravel()
        generalised = stacked_forces @ stacked
        return generalised, f_new, slides, (k_both[0], r_both[0], k_both[1], trial, size, limit, normal)

    def consistent_tangent(parts: tuple, slides: FloatArray) -> FloatArray:
        """``a0 M + a1 C + K + d(generalised contact force)/dq`` at the current iterate."""
        k_d, k_r, k_n, trial, size, limit, _ = parts
        x = np.zeros((n_c, 3, 3))  # per contact: rows (normal, t1, t2) x columns (G, T_1, T_2)
        x[:, 0, 0] = k_d + a1 * k_r
        u = trial / np.where(size > 0.0, size, 1.0)
        ratio = np.where(slides, limit / np.where(slides, size, 1.0), 1.0)
        for i in range(2):
            for j in range(2):
                x[:, 1 + i, 1 + j] = k_t * ratio * ((i == j) - np.where(slides, u[i] * u[j], 0.0))
            x[:, 1 + i, 0] = np.where(slides & (limit > 0.0), mu * k_n * u[i], 0.0)
        blocks = np.einsum("cij,jcr->icr", x, stacked.reshape(3, n_c, r)).reshape(3 * n_c, r)
        return a0 * m + a1 * c + k + stacked.T @ blocks

    # the iteration matrix: the stuck tangent at the start state
    generalised, _, _, parts = forces(q, v, maps @ q, f)
    stuck = consistent_tangent(parts, np.zeros(n_c, dtype=bool))
    inverse = scipy.linalg.inv(stuck)  # R is small: a matrix product per iteration
    # start: the HB's slider state and the acceleration from the equation of motion
    f_old = f.copy()
    acc = np.linalg.solve(m, f_static + b * amplitude - c @ v - k @ q - generalised)
    dynamic = np.linalg.norm(coefficients[1:]) if basis.size > 1 else 0.0
    q_scale = max(float(dynamic), 1e-12 * float(np.linalg.norm(coefficients[0])), 1e-300)

    total = periods * n_per
    output = np.empty(total + 1)
    output[0] = row @ q
    keep_from = (periods - 1) * n_per  # sliding and the tangential forces over the last period
    last_forces = np.empty((2, n_per, n_c))
    sliding_weight, normal_weight = 0.0, 0.0
    worst_iterations, tangent_steps = 0, 0
    for n in range(total):
        t_new = (n + 1) * sample_dt
        rhs = f_static + b * (amplitude * math.cos(2.0 * math.pi * (n + 1) / n_per))
        s_old = maps @ q
        q_new = q + dt * v + 0.25 * dt**2 * acc  # predictor: constant acceleration
        converged = False
        for iteration in range(1, MAX_ITERATIONS + 1):
            v_new = a1 * (q_new - q) - v
            acc_new = a0 * (q_new - q) - (4.0 / dt) * v - acc
            generalised, f_new, slides, parts = forces(q_new, v_new, s_old, f_old)
            residual = m @ acc_new + c @ v_new + k @ q_new + generalised - rhs
            if iteration <= MODIFIED_ITERATIONS:
                step = inverse @ residual
            else:
                if iteration == MODIFIED_ITERATIONS + 1:
                    tangent_steps += 1
                step = np.linalg.solve(consistent_tangent(parts, slides), residual)
            q_new = q_new - step
            if np.max(np.abs(step)) <= tolerance * q_scale:
                converged = True
                break
        if not converged:
            raise RuntimeError(f"Newton did not converge at step {n + 1} (t = {t_new:.6g} s): increment "
                               f"{np.max(np.abs(step)):.3g} m")
        worst_iterations = max(worst_iterations, iteration)
        # the forces of the last iterate (within the tolerance of q_new) are the step's
        v_new = a1 * (q_new - q) - v
        acc = a0 * (q_new - q) - (4.0 / dt) * v - acc
        q, v, f_old = q_new, v_new, f_new
        output[n + 1] = row @ q
        if n >= keep_from:
            last_forces[:, (n + 1) % n_per] = f_new  # at t = (n + 1) dt: sample (n + 1) mod n_per of the period
            limit, normal = parts[5], np.asarray(parts[6], dtype=float)
            at_limit = (np.hypot(f_new[0], f_new[1]) >= limit * (1.0 - 1e-9)) & (limit > 0.0)
            sliding_weight += float(np.sum(normal[at_limit]))
            normal_weight += float(np.sum(normal))

    cos_b, sin_b = first_harmonic(output[:-1], n_per)  # t = 0 .. periods T - dt: whole periods
    hb_a = float(row @ coefficients[1])
    hb_b = float(row @ coefficients[2])
    history_amp = np.hypot(cos_b, sin_b)
    history_phase = np.angle(cos_b - 1j * sin_b)
    a_fit, b_fit = float(np.mean(cos_b[-fit_periods:])), float(np.mean(sin_b[-fit_periods:]))
    fitted = math.hypot(a_fit, b_fit)
    hb_amp = math.hypot(hb_a, hb_b)
    last = slice(total - fit_periods * n_per, total + 1)
    return {
        "time_s": sample_dt * np.arange(total + 1)[last],
        "output_m": output[last].copy(),
        "amplitude_m": fitted,
        "phase_rad": float(np.angle(a_fit - 1j * b_fit)),
        "amplitude_history_m": history_amp,
        "phase_history_rad": history_phase,
        "hb_amplitude_m": hb_amp,
        "hb_phase_rad": float(np.angle(hb_a - 1j * hb_b)),
        "relative_difference": fitted / hb_amp - 1.0 if hb_amp > 0.0 else math.nan,
        "sliding_fraction": sliding_weight / normal_weight if normal_weight > 0.0 else math.nan,
        "friction_force_n": last_forces,
        "steps_per_period": n_per,
        "dt_s": dt,
        "periods": periods,
        "newton_iterations_max": worst_iterations,
        "consistent_tangent_steps": tangent_steps,
        "wall_s": time.perf_counter() - t0,
    }
