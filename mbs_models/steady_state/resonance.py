"""The contact-loss force at resonance: the peak followed in the force amplitude.

At a force amplitude A the resonance peak of a frequency-response branch is the point
where the first-harmonic amplitude ``a = |c_out . (Q_1c, Q_1s)|`` is stationary along the
branch: ``R(Q, Omega, A) = 0`` with the peak condition ``g = grad_z a . t = 0``, t the
unit tangent of the branch in ``z = (Q, Omega)`` (the ``dA/dOmega = 0`` of a single-valued
response; written with the tangent it stays regular where the branch folds).  The peak
is followed as A grows (:func:`peak_at_force`): predicted by the secant through the
last two peaks, corrected onto the branch of the new A on the hyperplane normal to the
old tangent, then moved along that branch (arclength steps) until g changes sign and
located by regula falsi (:func:`.continuation.refine_on_path`).

The *contact-loss force at resonance* is the smallest A at which some contact opens at
the peak: the root of ``m(A) = min over contacts and time of the approach delta(t)`` at
the peak.  ``m`` is the trigonometric polynomial of the solution evaluated on a time grid
8 times finer than the AFT samples, refined by a parabola through the smallest sample
(so the root does not carry the AFT sampling error).  ``m(0)`` is the static approach;
the root is bracketed by secant steps in A (each at most ``max_growth`` times the last
force) and then located by the Illinois variant of regula falsi to
``|A_open - A_closed| <= force_tolerance A``.  At the located force the peak's
stability is computed by Hill's method (:mod:`.stability`); an unstable peak is
reported as such (``stable = False``): the contact then opens first on an unstable
state, which the forced response does not settle on.

For a system that stays linear while every contact is closed (a unilateral *linear*
spring) the located force is the linear estimate exactly (``delta0 / |G x(Omega_peak)|``,
:mod:`mbs_models.contact_loss`); a Hertz contact softens as it unloads, and the force
comes out below that estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import threadpoolctl
from numpy.typing import NDArray

from .branch import Branch
from .continuation import PathPoint, arclength_corrector, constrained_solve, refine_on_path, tangent_vector
from .fourier import FourierBasis, first_harmonic_amplitude
from .frequency_response import _extended_function, _Scales, displacement_reference_m, force_reference_n
from .newton import NewtonOptions
from .residual import hb_residual
from .stability import floquet_exponents
from .system import ContactSystem, linearise
from .validation import check_integer, check_number

FloatArray = NDArray[np.float64]

#: Time grid of the approach minimum: this many times the AFT samples.
FINE_TIME_FACTOR = 8
#: The peak is located to ``|dA/ds| <= PEAK_SLOPE_TOLERANCE`` (scaled arclength; A
#: scaled by the linear peak response) or a bracket of relative width 1e-7.
PEAK_SLOPE_TOLERANCE = 1e-7


@dataclass(frozen=True, eq=False)
class ResonancePeak:
    """The located peak of the branch at one force amplitude (SI).

    Attributes
    ----------
    force_amplitude_n : float
    omega_rad_s : float
    coefficients : ndarray, shape (R (2H + 1),)
        Q [m].
    response_amplitude_m : float
        First-harmonic amplitude at the output row.
    min_approach_m : float
        Smallest approach over contacts and time (fine grid, parabola-refined) [m];
        negative: a contact opens.
    """

    force_amplitude_n: float
    omega_rad_s: float
    coefficients: FloatArray
    response_amplitude_m: float
    min_approach_m: float

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)


@dataclass(frozen=True)
class ContactLossAtResonance:
    """Result of :func:`contact_loss_at_resonance`.

    Attributes
    ----------
    force_n : float or None
        Smallest force amplitude [N] at which a contact opens at the peak (None: not found).
    frequency_hz, response_amplitude_m : float or None
        The peak there.
    stable : bool or None
        Hill stability of the peak at ``force_n`` (None: not computed).
    max_floquet_real_per_s : float or None
    bracket_n : (float, float) or None
        The last bracket: contacts closed at the low force, one open at the high force.
    force_tolerance : float
        Relative width of the bracket asked for.
    start_force_n : float
        The force of the branch the peak was followed from.
    peaks_solved : int
        Peaks located (forces tried).
    message : str
        How the search ended (why, when ``force_n`` is None).
    """

    force_n: float | None
    frequency_hz: float | None
    response_amplitude_m: float | None
    stable: bool | None
    max_floquet_real_per_s: float | None
    bracket_n: tuple[float, float] | None
    force_tolerance: float
    start_force_n: float
    peaks_solved: int
    message: str

    @property
    def found(self) -> bool:
        return self.force_n is not None

    def to_dict(self) -> dict[str, Any]:
        return {
            "force_n": self.force_n,
            "frequency_hz": self.frequency_hz,
            "response_amplitude_um": None if self.response_amplitude_m is None else 1e6 * self.response_amplitude_m,
            "stable": self.stable,
            "max_floquet_real_per_s": self.max_floquet_real_per_s,
            "bracket_n": None if self.bracket_n is None else list(self.bracket_n),
            "force_tolerance": self.force_tolerance,
            "start_force_n": self.start_force_n,
            "peaks_solved": self.peaks_solved,
            "message": self.message,
        }


def min_approach_m(system: ContactSystem, basis: FourierBasis, coefficients: FloatArray,
                   factor: int = FINE_TIME_FACTOR) -> float:
    """``min over contacts and time of delta(t) = delta0 + G q(t)`` [m] (module docstring).

    ``q(t)`` is the trigonometric polynomial of ``coefficients`` on ``factor N_t`` instants;
    the smallest value is refined by the parabola through it and its two neighbours.
    """
    q = np.asarray(coefficients, dtype=float).reshape(basis.size, system.coordinate_count)
    approach = q @ system.gap_map.T  # (2H + 1, n_c): coefficients of G q
    approach[0] += system.approach0_m
    n = factor * basis.time_samples
    tau = 2.0 * np.pi * np.arange(n) / n
    orders = np.arange(1, basis.harmonics + 1)
    synthesis = np.empty((n, basis.size))
    synthesis[:, 0] = 1.0
    synthesis[:, 1::2] = np.cos(np.outer(tau, orders))
    synthesis[:, 2::2] = np.sin(np.outer(tau, orders))
    delta = synthesis @ approach
    i, c = np.unravel_index(int(np.argmin(delta)), delta.shape)
    lo, mid, hi = float(delta[(i - 1) % n, c]), float(delta[i, c]), float(delta[(i + 1) % n, c])
    curvature = lo - 2.0 * mid + hi
    if curvature > 0.0:
        return mid - 0.125 * (hi - lo) ** 2 / curvature
    return mid


class _PeakProblem:
    """The scaled residual of one system at a variable force, and the peak condition."""

    def __init__(self, system: ContactSystem, basis: FourierBasis, q_ref: float, omega_ref: float, f_ref: float,
                 newton: NewtonOptions) -> None:
        self.system, self.basis, self.newton = system, basis, newton
        self.q_ref, self.omega_ref, self.f_ref = q_ref, omega_ref, f_ref
        #: |dA/ds| (scaled) at which the peak counts as located: the approach at the peak
        #: is stationary there too, so its error is second order in the peak's position
        self.slope_tolerance = PEAK_SLOPE_TOLERANCE

    def function(self, force_n: float) -> Any:
        """The scaled extended residual ``(Q, Omega)`` at ``force_n`` (the frequency response's own)."""
        return _extended_function(self.system, self.basis, force_n, _Scales(self.q_ref, self.omega_ref, self.f_ref),
                                  crossing_correction=True)

    def amplitude_gradient(self, z: FloatArray) -> FloatArray:
        """``d a / d z`` of the first-harmonic amplitude at the output row."""
        r = self.system.coordinate_count
        c = self.system.output_row
        q = (z[:-1] * self.q_ref).reshape(self.basis.size, r)
        a, b = float(c @ q[1]), float(c @ q[2])
        amplitude = math.hypot(a, b)
        grad = np.zeros((self.basis.size, r))
        if amplitude > 0.0:
            grad[1], grad[2] = a * c / amplitude, b * c / amplitude
        return np.append(grad.ravel() * self.q_ref, 0.0)

    def slope(self, z: FloatArray, t: FloatArray) -> float:
        return float(self.amplitude_gradient(z) @ t)

    def peak(self, force_n: float, z_guess: FloatArray, t_guess: FloatArray, step: float = 0.02,
             max_steps: int = 60) -> tuple[FloatArray, FloatArray] | str:
        """``(z, t)`` of the peak at ``force_n`` near ``z_guess``, or the reason it was not found."""
        fun = self.function(force_n)
        start = constrained_solve(fun, z_guess, t_guess, float(t_guess @ z_guess), self.newton)
        if not start.converged or start.jacobian is None:
            return f"no periodic solution near the predicted peak ({start.message})"
        t0 = tangent_vector(start.jacobian, t_guess)
        if t0 is None:
            return "singular tangent at the predicted peak"
        g0 = self.slope(start.x, t0)
        if g0 == 0.0:
            return start.x, t0
        t0 = t0 if g0 > 0.0 else -t0  # march the way the amplitude grows
        current = PathPoint(start.x, t0, 0.0, start.iterations, start.residual_norm)
        ds = step
        for _ in range(max_steps):
            solved = arclength_corrector(fun, current.z, current.tangent, ds, self.newton)
            t_new = tangent_vector(solved.jacobian, current.tangent) if solved.converged and solved.jacobian is not None else None
            if t_new is None or float((solved.x - current.z) @ current.tangent) <= 0.0:
                ds *= 0.5
                if ds < 1e-6:
                    return "the branch could not be followed to its peak (steps fell below 1e-6)"
                continue
            following = PathPoint(solved.x, t_new, current.arclength + float(np.linalg.norm(solved.x - current.z)),
                                  solved.iterations, solved.residual_norm)
            if self.slope(following.z, following.tangent) <= 0.0:
                located = refine_on_path(fun, current, following, self.slope, self.newton, tolerance=self.slope_tolerance)
                if located is None:
                    return "the peak could not be located between two branch points"
                z, _ = located
                _, jz = fun(z, True)
                assert jz is not None
                t = tangent_vector(jz, current.tangent)
                return z, (current.tangent if t is None else t)
            current = following
            ds = min(2.0 * ds, 0.1)
        return f"no peak within {max_steps} steps along the branch"


def _peak_result(problem: _PeakProblem, force_n: float, z: FloatArray) -> ResonancePeak:
    q = z[:-1] * problem.q_ref
    basis, system = problem.basis, problem.system
    return ResonancePeak(float(force_n), float(z[-1] * problem.omega_ref), q,
                         first_harmonic_amplitude(q.reshape(basis.size, -1), system.output_row),
                         min_approach_m(system, basis, q))


def _start_point(problem: _PeakProblem, branch: Branch) -> tuple[FloatArray, FloatArray] | str:
    """Scaled point and tangent of the branch's largest response (its dA/ds = 0 peak)."""
    n = branch.point_count
    if n < 3:
        return "the branch has fewer than 3 points"
    i = int(np.argmax(branch.response_amplitude))
    if i == 0 or i == n - 1:
        return "the branch's largest response is at an end of its band (no peak inside)"
    z = [np.append(branch.coefficients[k] / problem.q_ref, branch.omega_rad_s[k] / problem.omega_ref)
         for k in (i - 1, i, i + 1)]
    direction = z[2] - z[0]
    return z[1], direction / float(np.linalg.norm(direction))


def peak_at_force(system: ContactSystem, branch: Branch, force_n: float, *,
                  newton: NewtonOptions = NewtonOptions()) -> ResonancePeak:
    """The peak at ``force_n``, followed from the largest response of ``branch`` (located at
    the branch's own force first, then at ``force_n``; module docstring).  Raises ValueError
    when it is not found."""
    check_number("force_n", force_n, 0.0, math.inf, unit="N")
    with threadpoolctl.threadpool_limits(1):
        return _peak_at_force(system, branch, float(force_n), newton)


def _peak_at_force(system: ContactSystem, branch: Branch, force_n: float, newton: NewtonOptions) -> ResonancePeak:
    problem = _problem(system, branch, newton)
    start = _start_point(problem, branch)
    if isinstance(start, str):
        raise ValueError(f"peak_at_force: {start}")
    found = problem.peak(float(branch.force_amplitude_n), *start)
    if isinstance(found, str):
        raise ValueError(f"peak_at_force: at the branch's force: {found}")
    if force_n != branch.force_amplitude_n:
        found = problem.peak(force_n, *found)
        if isinstance(found, str):
            raise ValueError(f"peak_at_force: at {force_n:g} N: {found}")
    return _peak_result(problem, force_n, found[0])


def _problem(system: ContactSystem, branch: Branch, newton: NewtonOptions) -> _PeakProblem:
    basis = FourierBasis.build(branch.harmonics, branch.time_samples)
    low, high = branch.band_rad_s
    amplitude = float(branch.force_amplitude_n)
    q_ref = displacement_reference_m(system, linearise(system), (low, high), amplitude)
    return _PeakProblem(system, basis, q_ref, high - low, force_reference_n(system, amplitude), newton)


def contact_loss_at_resonance(system: ContactSystem, branch: Branch, *, force_tolerance: float = 2e-3,
                              max_growth: float = 2.0, max_force_factor: float = 20.0, max_peaks: int = 40,
                              stability: bool = True, stability_tolerance: float = 1e-6,
                              newton: NewtonOptions = NewtonOptions()) -> ContactLossAtResonance:
    """Smallest force amplitude at which a contact opens at the resonance peak (module docstring).

    Parameters
    ----------
    system : ContactSystem
    branch : Branch
        A frequency-response branch of ``system`` whose largest response is an interior
        peak; its force is where the peak is followed from.
    force_tolerance : float
        Stop when the bracket ``[A_closed, A_open]`` is narrower than this times A_open.
    max_growth : float
        Largest ratio of consecutive forces while the root is not yet bracketed (> 1).
    max_force_factor : float
        Give up above this times the branch's force.
    max_peaks : int
        Most peaks located.
    stability : bool
        Hill stability of the peak at the located force.

    Returns
    -------
    ContactLossAtResonance
        Never raises for a search that fails: ``force_n`` is None and ``message`` says why.
    """
    check_number("force_tolerance", force_tolerance, 0.0, 0.5)
    check_number("max_growth", max_growth, 1.0, math.inf)
    check_number("max_force_factor", max_force_factor, 1.0, math.inf)
    check_integer("max_peaks", max_peaks, 2, 10_000)
    # small dense matrices: one BLAS thread (several spin-wait badly on a loaded machine:
    # 0.2 s per 144 x 144 solve instead of 1 ms, measured on the 2-core machine at load 10)
    with threadpoolctl.threadpool_limits(1):
        return _contact_loss_at_resonance(system, branch, force_tolerance, max_growth, max_force_factor, max_peaks,
                                          stability, stability_tolerance, newton)


def _contact_loss_at_resonance(system: ContactSystem, branch: Branch, force_tolerance: float, max_growth: float,
                               max_force_factor: float, max_peaks: int, stability: bool, stability_tolerance: float,
                               newton: NewtonOptions) -> ContactLossAtResonance:
    start_force = float(branch.force_amplitude_n)

    def failed(message: str, solved: int, bracket: tuple[float, float] | None = None) -> ContactLossAtResonance:
        return ContactLossAtResonance(None, None, None, None, None, bracket, force_tolerance, start_force, solved,
                                      message)

    problem = _problem(system, branch, newton)
    lin = linearise(system)
    if not lin.converged:
        return failed(f"no static equilibrium: {lin.message}", 0)
    static = problem.basis.size * system.coordinate_count
    q_static = np.zeros(static)
    q_static[: system.coordinate_count] = lin.static_q
    m_static = min_approach_m(system, problem.basis, q_static)
    if m_static <= 0.0:
        return failed("a contact is open already at the static equilibrium", 0)
    start = _start_point(problem, branch)
    if isinstance(start, str):
        return failed(start, 0)
    found = problem.peak(start_force, *start)
    if isinstance(found, str):
        return failed(f"at the branch's force {start_force:g} N: {found}", 0)
    peaks = {start_force: (found, _peak_result(problem, start_force, found[0]))}

    def solve(force: float) -> tuple[tuple[FloatArray, FloatArray], ResonancePeak] | str:
        near = sorted(peaks, key=lambda f: abs(f - force))[:2]
        (za, ta), _ = peaks[near[0]]
        guess = za
        if len(near) == 2:  # secant prediction in the force
            zb = peaks[near[1]][0][0]
            guess = za + (force - near[0]) / (near[0] - near[1]) * (za - zb)
        located = problem.peak(force, guess, ta)
        if isinstance(located, str) and len(near) == 2:
            located = problem.peak(force, za, ta)
        if isinstance(located, str):
            return located
        peaks[force] = (located, _peak_result(problem, force, located[0]))
        return peaks[force]

    # bracket: closed (m > 0) at f_lo, open (m <= 0) at f_hi
    f_lo, m_lo = 0.0, m_static
    f_hi, m_hi = None, None
    force, m = start_force, peaks[start_force][1].min_approach_m
    while f_hi is None:
        if m <= 0.0:
            f_hi, m_hi = force, m
            break
        f_lo, m_lo = force, m
        if len(peaks) >= max_peaks:
            return failed(f"no contact opened at the peak within {max_peaks} forces (up to {force:g} N)", len(peaks))
        if force >= max_force_factor * start_force:
            return failed(f"no contact opened at the peak up to {force:g} N ({max_force_factor:g} times "
                          f"{start_force:g} N)", len(peaks))
        # secant through (0, m_static) or the last two closed forces, limited to max_growth
        closed = sorted(f for f, (_, p) in peaks.items() if p.min_approach_m > 0.0)
        f_prev = closed[-2] if len(closed) >= 2 else 0.0
        m_prev = peaks[f_prev][1].min_approach_m if f_prev in peaks else m_static
        slope = (m - m_prev) / (force - f_prev)
        target = force - m / slope * 1.02 if slope < 0.0 else max_growth * force
        target = min(max(target, force * 1.01), max_growth * force, max_force_factor * start_force)
        step_target = target
        while True:
            solved = solve(step_target)
            if not isinstance(solved, str):
                force, m = step_target, solved[1].min_approach_m
                break
            step_target = 0.5 * (force + step_target)
            if step_target - force <= 1e-3 * force:
                return failed(f"the peak could not be followed above {force:g} N ({solved})", len(peaks))
    # Illinois regula falsi on m(A) in [f_lo, f_hi] (f_lo = 0, the static state, when open already at the start)
    assert m_hi is not None
    side = 0
    while f_hi - f_lo > force_tolerance * f_hi:
        if len(peaks) >= max_peaks:
            return failed(f"the bracket [{f_lo:g}, {f_hi:g}] N did not shrink to the tolerance within {max_peaks} forces",
                          len(peaks), (f_lo, f_hi))
        target = f_lo + m_lo * (f_hi - f_lo) / (m_lo - m_hi)
        guard = 0.01 * (f_hi - f_lo)
        target = min(max(target, f_lo + guard), f_hi - guard)
        solved = solve(target)
        if isinstance(solved, str):  # bisect instead
            target = 0.5 * (f_lo + f_hi)
            solved = solve(target)
            if isinstance(solved, str):
                return failed(f"the peak could not be followed inside [{f_lo:g}, {f_hi:g}] N ({solved})",
                              len(peaks), (f_lo, f_hi))
        value = solved[1].min_approach_m
        if value > 0.0:
            f_lo, m_lo = target, value
            if side == -1:
                m_hi *= 0.5
            side = -1
        else:
            f_hi, m_hi = target, value
            if side == 1:
                m_lo *= 0.5
            side = 1
    m_lo_true = peaks[f_lo][1].min_approach_m if f_lo in peaks else m_static
    m_hi_true = peaks[f_hi][1].min_approach_m
    root = f_lo + m_lo_true * (f_hi - f_lo) / (m_lo_true - m_hi_true)
    solved = solve(root)
    if isinstance(solved, str):
        root, solved = f_hi, peaks[f_hi]
    (z, _), peak = solved
    stable = max_real = None
    if stability:
        q = z[:-1] * problem.q_ref
        ev = hb_residual(system, problem.basis, q, peak.omega_rad_s, root, jacobian=True)
        floquet = floquet_exponents(system, problem.basis, ev, peak.omega_rad_s, tolerance=stability_tolerance)
        stable, max_real = bool(floquet.stable), float(floquet.max_real)
    state = "" if stable is None else (" on a stable peak" if stable else
                                       " on an UNSTABLE peak (the forced response does not settle there)")
    return ContactLossAtResonance(float(root), peak.frequency_hz, peak.response_amplitude_m, stable, max_real,
                                  (float(f_lo), float(f_hi)), force_tolerance, start_force, len(peaks),
                                  f"a contact opens at the peak from {root:.6g} N{state}")
