"""Periodic solutions at one frequency and frequency-response branches by continuation in Omega.

**Scaling.**  The solver works on ``z = (Q / q_ref, Omega / Omega_ref)`` and the
residual ``R / f_ref``:

* ``f_ref = max(||f_static||, ||G^T F(delta0)||, A ||b||)`` [N], so the residual
  tolerance (``NewtonOptions.residual_tolerance``, default 1e-9) is relative to the
  largest load on the system;
* ``Omega_ref = high - low``: the band has length one;
* ``q_ref`` = the largest norm of the linearised response ``|X(Omega)|`` over the
  band (200 frequencies and the linear resonances inside), so that the linear
  resonance peak has height about one (``displacement_scale`` overrides it).

With these, the arclength steps of :class:`.continuation.ContinuationOptions` are
fractions of the band and of the peak.

**Start.**  The first point is the periodic solution at the band end the run starts
from, with the linearised response about the static equilibrium as the initial
guess.  If Newton fails from there, the force amplitude is ramped up in eight steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .bifurcations import BranchProbe, folds_only, locate_bifurcations
from .branch import (
    Branch,
    BranchEvent,
    closed_samples_min,
    contact_loss_onset,
    contact_open_intervals,
    locate_peak,
    locate_sign_changes,
    stable_peak,
)
from .continuation import (
    ContinuationOptions,
    ExtendedFunction,
    PathPoint,
    continue_path,
    refine_on_path,
    refine_turning_point,
)
from .fourier import FourierBasis, first_harmonic_amplitude
from .monodromy import (
    DEFAULT_SAMPLES_PER_STEP,
    DEFAULT_STEPS,
    MAX_SAMPLES_PER_STEP,
    MAX_STEPS,
)
from .newton import NewtonOptions, NewtonResult, ResidualFunction, newton_solve
from .residual import HBEvaluation, hb_residual
from .elastic_friction import check_stability_supported
from .stability import (
    Sorting,
    StabilityMethod,
    check_stability_method,
    critical_eigenvector,
    floquet_stability,
)
from .system import (
    ContactSystem,
    Linearisation,
    linear_modes,
    linear_response,
    linearise,
)
from .validation import check_band, check_integer, check_number

FloatArray = NDArray[np.float64]
Direction = Literal["up", "down"]


@dataclass(frozen=True, eq=False)
class PeriodicSolution:
    """A periodic solution at fixed Omega and A.

    Attributes
    ----------
    coefficients : ndarray, shape (R (2H + 1),)
        Q [m].
    omega_rad_s, force_amplitude_n : float
    converged : bool
    message : str
    iterations : int
    residual_norm : float
        ``||R|| / f_ref``.
    response_amplitude : float
        First-harmonic amplitude of ``c_out . q``.
    open_fraction : float
        Fraction of contacts with ``delta < 0`` at some sample.
    min_approach_m : float
    harmonics, time_samples : int
    """

    coefficients: FloatArray
    omega_rad_s: float
    force_amplitude_n: float
    converged: bool
    message: str
    iterations: int
    residual_norm: float
    response_amplitude: float
    open_fraction: float
    min_approach_m: float
    harmonics: int
    time_samples: int

    def coefficient_matrix(self) -> FloatArray:
        """``Qmat`` (2H + 1, R)."""
        return self.coefficients.reshape(2 * self.harmonics + 1, -1)


@dataclass(frozen=True)
class _Scales:
    displacement: float
    omega: float
    force: float


def force_reference_n(system: ContactSystem, force_amplitude_n: float) -> float:
    """``f_ref = max(||f_static||, ||G^T F(delta0)||, A ||b||)`` [N]."""
    return max(system.force_scale_n, force_amplitude_n * float(np.linalg.norm(system.excitation_shape)))


def displacement_reference_m(system: ContactSystem, linearisation: Linearisation, band_rad_s: tuple[float, float],
                             force_amplitude_n: float) -> float:
    """Largest ``|X(Omega)|`` of the linearised response over the band (module docstring)."""
    low, high = band_rad_s
    omegas = list(np.linspace(low, high, 200))
    try:
        natural, _ = linear_modes(system, linearisation)
        omegas += [w for w in natural if low < w < high]
    except (np.linalg.LinAlgError, ValueError):
        pass
    largest = 0.0
    for w in omegas:
        try:
            x = linear_response(system, linearisation, float(w), force_amplitude_n)
        except np.linalg.LinAlgError:
            continue
        value = float(np.linalg.norm(x))
        if np.isfinite(value):
            largest = max(largest, value)
    if largest > 0.0:
        return largest
    stiffness = max(float(np.linalg.norm(linearisation.stiffness_matrix, 2)), 1e-300)
    return max(force_amplitude_n * float(np.linalg.norm(system.excitation_shape)) / stiffness, 1e-300)


def _extended_function(system: ContactSystem, basis: FourierBasis, force_amplitude_n: float, scales: _Scales,
                       crossing_correction: bool) -> ExtendedFunction:
    def fun(z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        ev = hb_residual(system, basis, z[:-1] * scales.displacement, float(z[-1]) * scales.omega,
                         force_amplitude_n, jacobian=need_jacobian, crossing_correction=crossing_correction)
        r = ev.residual / scales.force
        if not need_jacobian:
            return r, None
        assert ev.jacobian is not None and ev.d_omega is not None
        jz = np.empty((r.size, r.size + 1))
        jz[:, :-1] = ev.jacobian * (scales.displacement / scales.force)
        jz[:, -1] = ev.d_omega * (scales.omega / scales.force)
        return r, jz

    return fun


def _fixed_parameter(fun: ExtendedFunction, value: float) -> ResidualFunction:
    def fixed(x: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        r, jz = fun(np.append(x, value), need_jacobian)
        return r, (jz[:, :-1] if jz is not None else None)

    return fixed


def _linear_guess(system: ContactSystem, basis: FourierBasis, linearisation: Linearisation, omega_rad_s: float,
                  force_amplitude_n: float) -> FloatArray:
    guess = np.zeros((basis.size, system.coordinate_count))
    guess[0] = linearisation.static_q
    try:
        x = linear_response(system, linearisation, omega_rad_s, force_amplitude_n)
        guess[1], guess[2] = x.real, -x.imag
    except np.linalg.LinAlgError:
        pass
    return guess.ravel()


def _solve_start(system: ContactSystem, basis: FourierBasis, linearisation: Linearisation, omega_rad_s: float,
                 force_amplitude_n: float, scales: _Scales, crossing_correction: bool,
                 newton: NewtonOptions, guess: FloatArray | None = None) -> NewtonResult:
    """Newton at fixed Omega from the linear guess; on failure ramp A up in eight steps."""
    omega_scaled = omega_rad_s / scales.omega
    fun = _extended_function(system, basis, force_amplitude_n, scales, crossing_correction)
    x0 = (_linear_guess(system, basis, linearisation, omega_rad_s, force_amplitude_n) if guess is None else guess)
    solved = newton_solve(_fixed_parameter(fun, omega_scaled), x0 / scales.displacement, newton)
    if solved.converged:
        return solved
    x = _linear_guess(system, basis, linearisation, omega_rad_s, force_amplitude_n / 8.0) / scales.displacement
    for k in range(1, 9):
        level = force_amplitude_n * k / 8.0
        ramp = _extended_function(system, basis, level, scales, crossing_correction)
        step = newton_solve(_fixed_parameter(ramp, omega_scaled), x, newton)
        if not step.converged:
            return NewtonResult(step.x, False, "", step.iterations, step.residual_norm, None, step.evaluations,
                                f"no periodic solution at Omega = {omega_rad_s:.6g} rad/s (amplitude ramp stopped "
                                f"at A = {level:.4g} N: {step.message})")
        x = step.x
    return step


def _check_common(force_amplitude_n: float) -> float:
    return check_number("force_amplitude_n", force_amplitude_n, 0.0, math.inf, unit="N")


def solve_periodic(system: ContactSystem, omega_rad_s: float, force_amplitude_n: float, harmonics: int = 5,
                   time_samples: int | None = None, *, guess: FloatArray | None = None,
                   newton: NewtonOptions = NewtonOptions(), crossing_correction: bool = True,
                   displacement_scale: float | None = None) -> PeriodicSolution:
    """Periodic solution at fixed Omega [rad/s] and force amplitude A [N] (damped Newton).

    ``guess`` is a Q vector (e.g. from a neighbouring solution); by default the
    linearised response.  Non-convergence is reported in the result.
    """
    omega = check_number("omega_rad_s", omega_rad_s, 0.0, math.inf, unit="rad/s")
    amplitude = _check_common(force_amplitude_n)
    basis = FourierBasis.build(harmonics, time_samples)
    lin = linearise(system)
    if displacement_scale is None:
        q_ref = displacement_reference_m(system, lin, (0.5 * omega, 1.5 * omega), amplitude)
    else:
        q_ref = check_number("displacement_scale", displacement_scale, 0.0, math.inf)
    scales = _Scales(q_ref, omega, force_reference_n(system, amplitude))
    if guess is not None:
        guess = np.asarray(guess, dtype=float)
        if guess.shape != (basis.size * system.coordinate_count,):
            raise ValueError(f"guess has shape {guess.shape}; allowed ({basis.size * system.coordinate_count},)")
    solved = _solve_start(system, basis, lin, omega, amplitude, scales, crossing_correction, newton, guess)
    q = solved.x * scales.displacement
    ev = hb_residual(system, basis, q, omega, amplitude, jacobian=False, crossing_correction=crossing_correction)
    delta = ev.samples.approach_m
    return PeriodicSolution(
        q, omega, amplitude, solved.converged, solved.message, solved.iterations, solved.residual_norm,
        first_harmonic_amplitude(q.reshape(basis.size, -1), system.output_row),
        float(np.mean(np.any(delta < 0.0, axis=0))), float(delta.min()), basis.harmonics, basis.time_samples,
    )


def _empty_branch(message: str, omega_stop: float, amplitude: float, band: tuple[float, float], basis: FourierBasis,
                  direction: str, coordinates: int, stability: bool) -> Branch:
    e = np.zeros(0)
    return Branch(e, np.zeros((0, basis.size * coordinates)), e, e, e, e, np.zeros(0, dtype=np.int64), e,
                  np.zeros(0, dtype=bool),
                  np.zeros((0, 2 * coordinates), dtype=complex) if stability else None, e, np.zeros(0, dtype=np.int64),
                  e, (), (), None, None, False, message, omega_stop, amplitude, band, basis.harmonics,
                  basis.time_samples, direction, stability)


def frequency_response(system: ContactSystem, force_amplitude_n: float, band_rad_s: tuple[float, float],
                       harmonics: int = 5, time_samples: int | None = None, *, direction: Direction = "up",
                       options: ContinuationOptions = ContinuationOptions(), stability: bool = True,
                       sorting: Sorting = "imaginary", stability_tolerance: float = 1e-6,
                       crossing_correction: bool = True, displacement_scale: float | None = None,
                       coordinate_labels: tuple[str, ...] | None = None,
                       stability_method: StabilityMethod = "hill", monodromy_steps: int = DEFAULT_STEPS,
                       monodromy_samples_per_step: int = DEFAULT_SAMPLES_PER_STEP) -> Branch:
    """Frequency-response branch over ``band_rad_s`` by pseudo-arclength continuation in Omega.

    Parameters
    ----------
    system : ContactSystem
    force_amplitude_n : float
        A [N], > 0.
    band_rad_s : (float, float)
        ``(low, high)`` [rad/s], ``0 < low < high``.
    harmonics : int
        H in [1, 64].
    time_samples : int, optional
        N_t in [2H + 1, 2^14]; default :func:`.fourier.default_time_samples` (a power of
        two >= 4 (2H + 1)).  Finer sampling resolves contact loss better.
    direction : {"up", "down"}
        Start at ``low`` and continue upwards, or at ``high`` downwards.
    options : ContinuationOptions
        Steps (scaled arclength), point limit, corrector tolerances.
    stability : bool
        Floquet stability at every point (:mod:`.stability`).
    sorting, stability_tolerance
        Floquet-exponent selection (Hill only) and threshold (:func:`.stability.floquet_exponents`).
    crossing_correction : bool
        Exact quadrature of force jumps between samples (:mod:`.aft`).
    displacement_scale : float, optional
        q_ref [m] of the scaling (module docstring).
    coordinate_labels : tuple of str, optional
        A name for every coordinate (e.g. the reduced basis' mode labels), used for the
        bifurcations' critical motion (:mod:`.bifurcations`).
    stability_method : {"hill", "monodromy"}
        How the Floquet exponents of every point and of the bifurcation location are
        computed (:func:`.stability.floquet_stability`): Hill's method or the monodromy
        matrix of the linearised periodic system (:mod:`.monodromy`, about 8x cheaper
        on the default PRSA basis).  The critical eigenvector is Hill's for both.
    monodromy_steps, monodromy_samples_per_step : int
        Magnus steps per period in [4, 4096] and quadrature samples per step in [1, 64]
        of ``"monodromy"`` (:func:`.monodromy.monodromy_matrix`).

    Returns
    -------
    Branch
        Never raises for non-convergence: ``completed=False``, ``message`` and
        ``stop_omega_rad_s`` say where and why the run stopped.
    """
    amplitude = _check_common(force_amplitude_n)
    low, high = check_band("band_rad_s", band_rad_s)
    if direction not in ("up", "down"):
        raise ValueError(f"direction = {direction!r} is not allowed; allowed 'up' or 'down'")
    if sorting not in ("imaginary", "symmetry"):
        raise ValueError(f"sorting = {sorting!r} is not allowed; allowed 'imaginary' or 'symmetry'")
    check_number("stability_tolerance", stability_tolerance, 0.0, 1.0, low_open=False)
    check_stability_method(stability_method)
    if stability:
        check_stability_supported(system.friction)
    monodromy_resolution = (check_integer("monodromy_steps", monodromy_steps, 4, MAX_STEPS),
                            check_integer("monodromy_samples_per_step", monodromy_samples_per_step, 1,
                                          MAX_SAMPLES_PER_STEP))
    basis = FourierBasis.build(harmonics, time_samples)
    r = system.coordinate_count
    if coordinate_labels is not None and len(coordinate_labels) != r:
        raise ValueError(f"coordinate_labels has {len(coordinate_labels)} names; allowed {r} (one per coordinate)")
    lin = linearise(system)
    if displacement_scale is None:
        q_ref = displacement_reference_m(system, lin, (low, high), amplitude)
    else:
        q_ref = check_number("displacement_scale", displacement_scale, 0.0, math.inf, unit="m")
    scales = _Scales(q_ref, high - low, force_reference_n(system, amplitude))
    sign = 1.0 if direction == "up" else -1.0
    omega_start, omega_end = (low, high) if direction == "up" else (high, low)
    if not lin.converged:
        return _empty_branch(f"no static equilibrium: {lin.message}", omega_start, amplitude, (low, high), basis,
                             direction, r, stability)
    start = _solve_start(system, basis, lin, omega_start, amplitude, scales, crossing_correction, options.newton)
    if not start.converged:
        return _empty_branch(f"no start solution: {start.message}", omega_start, amplitude, (low, high), basis,
                             direction, r, stability)
    fun = _extended_function(system, basis, amplitude, scales, crossing_correction)
    z0 = np.append(start.x, omega_start / scales.omega)
    _, jz0 = fun(z0, True)
    assert jz0 is not None
    path = continue_path(fun, z0, jz0, sign, omega_end / scales.omega, options)
    if not path.points:
        return _empty_branch(path.message, omega_start, amplitude, (low, high), basis, direction, r, stability)
    return _branch_from_path(system, basis, path.points, path.completed, path.message, fun, scales, amplitude,
                             (low, high), direction, options, stability, sorting, stability_tolerance,
                             crossing_correction, coordinate_labels, stability_method, monodromy_resolution)


def _probe(system: ContactSystem, basis: FourierBasis, fun: ExtendedFunction, scales: _Scales, amplitude: float,
           options: ContinuationOptions, sorting: Sorting, stability_tolerance: float,
           crossing_correction: bool, stability_method: StabilityMethod = "hill",
           monodromy_resolution: tuple[int, int] = (DEFAULT_STEPS, DEFAULT_SAMPLES_PER_STEP)) -> BranchProbe:
    """Evaluations on the path for :func:`.bifurcations.locate_bifurcations`."""
    r = system.coordinate_count

    def unscaled(z: FloatArray) -> tuple[FloatArray, float]:
        return z[:-1] * scales.displacement, float(z[-1]) * scales.omega

    last: dict[bytes, tuple[HBEvaluation, float, NDArray[np.complex128]]] = {}  # the latest z only

    def evaluation(z: FloatArray) -> tuple[HBEvaluation, float, NDArray[np.complex128]]:
        key = np.asarray(z, dtype=float).tobytes()
        if key not in last:
            q, w = unscaled(z)
            ev = hb_residual(system, basis, q, w, amplitude, jacobian=True, crossing_correction=crossing_correction)
            lam = floquet_stability(system, basis, ev, q, w, method=stability_method, sorting=sorting,
                                    tolerance=stability_tolerance, monodromy_steps=monodromy_resolution[0],
                                    monodromy_samples_per_step=monodromy_resolution[1]).exponents
            last.clear()
            last[key] = (ev, w, lam)
        return last[key]

    def exponents(z: FloatArray) -> NDArray[np.complex128]:
        return evaluation(z)[2]

    def eigenvector(z: FloatArray, exponent: complex) -> NDArray[np.complex128]:
        ev, w, _ = evaluation(z)
        return critical_eigenvector(system, basis, ev, w, exponent)

    def response(z: FloatArray) -> float:
        q, _ = unscaled(z)
        return first_harmonic_amplitude(q.reshape(basis.size, r), system.output_row)

    return BranchProbe(fun, options.newton, lambda z: unscaled(z)[1], response, exponents, eigenvector)


def _branch_from_path(system: ContactSystem, basis: FourierBasis, points: tuple[PathPoint, ...], completed: bool,
                      message: str, fun: ExtendedFunction, scales: _Scales, amplitude: float,
                      band: tuple[float, float], direction: str, options: ContinuationOptions, stability: bool,
                      sorting: Sorting, stability_tolerance: float, crossing_correction: bool,
                      coordinate_labels: tuple[str, ...] | None = None,
                      stability_method: StabilityMethod = "hill",
                      monodromy_resolution: tuple[int, int] = (DEFAULT_STEPS, DEFAULT_SAMPLES_PER_STEP)) -> Branch:
    r = system.coordinate_count
    n = len(points)
    omega = np.array([p.z[-1] * scales.omega for p in points])
    coefficients = np.array([p.z[:-1] * scales.displacement for p in points])
    response = np.empty(n)
    mean = np.empty(n)
    open_fraction = np.empty(n)
    min_approach = np.empty(n)
    resolution = np.empty(n, dtype=np.int64)
    max_real = np.full(n, np.nan)
    stable = np.zeros(n, dtype=bool)
    exponents = np.zeros((n, 2 * r), dtype=complex) if stability else None
    for i in range(n):
        ev: HBEvaluation = hb_residual(system, basis, coefficients[i], float(omega[i]), amplitude,
                                       jacobian=stability and stability_method == "hill",
                                       crossing_correction=crossing_correction)
        q = coefficients[i].reshape(basis.size, r)
        response[i] = first_harmonic_amplitude(q, system.output_row)
        mean[i] = float(system.output_row @ q[0])
        delta = ev.samples.approach_m
        open_fraction[i] = float(np.mean(np.any(delta < 0.0, axis=0)))
        min_approach[i] = float(delta.min())
        resolution[i] = closed_samples_min(delta)
        if stability:
            floquet = floquet_stability(system, basis, ev, coefficients[i], float(omega[i]),
                                        method=stability_method, sorting=sorting, tolerance=stability_tolerance,
                                        monodromy_steps=monodromy_resolution[0],
                                        monodromy_samples_per_step=monodromy_resolution[1])
            assert exponents is not None
            exponents[i] = floquet.exponents
            max_real[i] = floquet.max_real
            stable[i] = floquet.stable
    arclength = np.array([p.arclength for p in points])

    folds = []
    fold_points: list[FloatArray | None] = []
    for i in range(n - 1):
        g0, g1 = points[i].tangent[-1], points[i + 1].tangent[-1]
        if g0 * g1 >= 0.0:
            continue
        located = refine_turning_point(fun, points[i], points[i + 1], options.newton) if options.refine_folds else None
        if located is not None:
            z, s = located
            q = z[:-1] * scales.displacement
            folds.append(BranchEvent("fold", float(z[-1] * scales.omega),
                                     first_harmonic_amplitude(q.reshape(basis.size, r), system.output_row), s, i,
                                     "located on the branch"))
            fold_points.append(z)
        else:
            fold_points.append(None)
            w = g0 / (g0 - g1)
            folds.append(BranchEvent("fold", float(omega[i] + w * (omega[i + 1] - omega[i])),
                                     float(response[i] + w * (response[i + 1] - response[i])),
                                     float(arclength[i] + w * (arclength[i + 1] - arclength[i])), i, "interpolated"))
    changes: tuple[BranchEvent, ...] = ()
    if stability:
        assert exponents is not None
        changes = _stability_changes(arclength, omega, response, max_real - stability_tolerance * omega, exponents,
                                     tuple(folds))
    located_peak = _refined_peak(system, basis, points, fun, scales, omega, response, arclength, options)
    if stability:
        assert exponents is not None
        probe = _probe(system, basis, fun, scales, amplitude, options, sorting, stability_tolerance,
                       crossing_correction, stability_method, monodromy_resolution)
        bifurcations = locate_bifurcations(points, exponents, omega, response, stability_tolerance,
                                           list(zip(folds, fold_points)), probe, coordinate_labels,
                                           refine=options.refine_folds)
        peak = stable_peak(arclength, omega, response, stable, located_peak, bifurcations)
        unstable_peak = stable_peak(arclength, omega, response, stable, located_peak, bifurcations,
                                    want_stable=False)
        intervals = contact_open_intervals(arclength, omega, min_approach, stable, bifurcations)
    else:
        bifurcations = folds_only(folds)
        peak, unstable_peak = located_peak, None
        intervals = contact_open_intervals(arclength, omega, min_approach, np.ones(n, dtype=bool))
    return Branch(
        omega_rad_s=omega,
        coefficients=coefficients,
        response_amplitude=response,
        response_mean=mean,
        open_fraction=open_fraction,
        min_approach_m=min_approach,
        closed_samples_min=resolution,
        max_floquet_real=max_real,
        stable=stable,
        floquet_exponents=exponents,
        arclength=arclength,
        newton_iterations=np.array([p.iterations for p in points], dtype=np.int64),
        residual_norm=np.array([p.residual_norm for p in points]),
        folds=tuple(folds),
        stability_changes=changes,
        peak=peak,
        contact_loss_onset=contact_loss_onset(arclength, omega, response, min_approach),
        completed=completed,
        message=message,
        stop_omega_rad_s=None if completed else float(omega[-1]),
        force_amplitude_n=amplitude,
        band_rad_s=band,
        harmonics=basis.harmonics,
        time_samples=basis.time_samples,
        direction=direction,
        stability_computed=stability,
        bifurcations=bifurcations,
        unstable_peak=unstable_peak,
        contact_open_intervals_rad_s=intervals,
    )


def _stability_changes(arclength: FloatArray, omega: FloatArray, response: FloatArray, margin: FloatArray,
                       exponents: NDArray[np.complex128], folds: tuple[BranchEvent, ...]) -> tuple[BranchEvent, ...]:
    """Sign changes of ``max Re lambda - tol Omega``; a change by a real exponent next to a fold is the fold.

    At a fold (saddle-node) of a forced response one real Floquet multiplier passes
    +1, so the stability change is the fold itself, located on the branch; other
    changes (complex or -1 multipliers) are interpolated linearly in s.
    """
    changes = []
    for event in locate_sign_changes("stability change", arclength, omega, response, margin, ("stable", "unstable")):
        i = event.segment
        unstable_end = i if margin[i] >= 0.0 else i + 1
        leading = exponents[unstable_end][np.argmax(exponents[unstable_end].real)]
        real = abs(leading.imag) <= 1e-8 * omega[unstable_end]
        near = [f for f in folds if abs(f.segment - i) <= 1]
        if real and near:
            fold = min(near, key=lambda f: abs(f.arclength - event.arclength))
            changes.append(BranchEvent(event.kind, fold.omega_rad_s, fold.response_amplitude, fold.arclength, i,
                                       event.detail + " (real multiplier +1: at the fold)"))
        else:
            changes.append(event)
    return tuple(changes)


def _refined_peak(system: ContactSystem, basis: FourierBasis, points: tuple[PathPoint, ...], fun: ExtendedFunction,
                  scales: _Scales, omega: FloatArray, response: FloatArray, arclength: FloatArray,
                  options: ContinuationOptions) -> BranchEvent | None:
    """Largest response amplitude, located on the branch where ``dA/ds = 0`` (fallback: parabola in s)."""
    fallback = locate_peak(arclength, omega, response)
    if fallback is None or not options.refine_folds:
        return fallback
    r = system.coordinate_count
    c = system.output_row

    def gradient(z: FloatArray) -> FloatArray:
        q = (z[:-1] * scales.displacement).reshape(basis.size, r)
        a, b = float(c @ q[1]), float(c @ q[2])
        amp = math.hypot(a, b)
        grad = np.zeros((basis.size, r))
        if amp > 0.0:
            grad[1], grad[2] = a * c / amp, b * c / amp
        return np.append(grad.ravel() * scales.displacement, 0.0)

    def slope(z: FloatArray, t: FloatArray) -> float:
        return float(gradient(z) @ t)

    i = int(np.argmax(response))
    segments = [j for j in (i - 1, i) if 0 <= j < len(points) - 1]
    for j in segments:
        if slope(points[j].z, points[j].tangent) > 0.0 > slope(points[j + 1].z, points[j + 1].tangent):
            located = refine_on_path(fun, points[j], points[j + 1], slope, options.newton)
            if located is not None:
                z, s = located
                q = (z[:-1] * scales.displacement).reshape(basis.size, r)
                return BranchEvent("peak", float(z[-1] * scales.omega), first_harmonic_amplitude(q, c), s, j,
                                   "located on the branch")
    return fallback
