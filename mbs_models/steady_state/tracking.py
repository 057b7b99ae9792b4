"""Folds and Neimark-Sacker points of the forced response followed in a second parameter.

**Folds: continuation of the fold point itself** (a minimally augmented system,
Govaerts 2000, ch. 4; Krack & Gross 2019, sec. 5.3).  A fold (turning point in Omega)
of the harmonic-balance branch ``R(Q, Omega, p) = 0`` (:mod:`.residual`) is where the
Jacobian ``J = dR/dQ`` is singular.  With two fixed border vectors b, c (the left and
right singular vectors of the smallest singular value of J at the last point) the
bordered system

    [ J    b ] [ v ]   [ 0 ]
    [ c^T  0 ] [ g ] = [ 1 ]

defines the scalar test function ``g(Q, Omega, p)``, zero exactly where J is singular
(for a bordered matrix that is not singular).  The fold curve is the solution set of
the N + 1 equations ``R = 0, g = 0`` in the N + 2 unknowns ``(Q, Omega, p)``: a curve,
followed by the pseudo-arclength continuation of :mod:`.continuation` with p as its
parameter.  The derivatives of g are ``g_y = -w^T J_y v`` with w from the transposed
bordered system; ``w^T J_Q v`` (a second derivative of R) is the gradient of
``w^T J(Q) v``, formed by a central finite difference of ``J^T w`` along v (two
Jacobian evaluations, Govaerts 2000, sec. 4.4); ``g_Omega`` from the same two
evaluations (the difference of ``dR/dOmega`` along v) and ``g_p`` by a mixed central
difference of R in v and p (four residual evaluations; zero when p is the force).  The borders are updated to the new (v, w) after every converged
point (the zero set of g does not depend on them).

The **cusp** -- the smallest parameter (force) at which the response becomes bistable,
where the two folds are born -- is where the fold curve turns in p: the sign change of
the p component of its tangent, located on the curve (:func:`.continuation.refine_turning_point`).
Started from a fold of the branch at the high end of the range and continued
downwards, the curve passes the cusp, turns and comes back up along the other fold.

**The parameter** is a :class:`ParameterFamily`: ``system(p)`` and the force amplitude
``force_amplitude_n(p)``; :func:`amplitude_family` makes p the force amplitude.
The HB coordinates must mean the same for every p (one basis for the whole family).

**Neimark-Sacker points** (:func:`neimark_sacker_points`) are found on repeated
branches: at each parameter value of a grid the branch with Hill stability
(:func:`.frequency_response.frequency_response`) and its stability changes whose
leading Floquet exponent is complex (a pair of multipliers leaving the unit circle
off the real axis); the onset (the smallest p with such a point) by bisection in p.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .branch import Branch
from .continuation import ContinuationOptions, PathPoint, constrained_solve, continue_path, refine_turning_point
from .fourier import FourierBasis, first_harmonic_amplitude
from .frequency_response import displacement_reference_m, force_reference_n, frequency_response
from .newton import NewtonOptions, newton_solve
from .residual import hb_residual
from .system import ContactSystem, linearise
from .validation import check_band, check_integer, check_number

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ParameterFamily:
    """A one-parameter family of forced systems.

    Attributes
    ----------
    name : str
        What p is (e.g. ``"amplitude"``, ``"preload"``).
    unit : str
        Its unit (e.g. ``"N"``).
    system : callable
        ``system(p) -> ContactSystem``; the same coordinates for every p.
    force_amplitude_n : callable
        ``force_amplitude_n(p) -> A`` [N].
    jacobian_depends_on_parameter : bool
        False when ``dR/dQ`` does not depend on p (p the force amplitude): ``g_p = 0``.
    """

    name: str
    unit: str
    system: Callable[[float], ContactSystem]
    force_amplitude_n: Callable[[float], float]
    jacobian_depends_on_parameter: bool = True


def amplitude_family(system: ContactSystem) -> ParameterFamily:
    """p = the force amplitude A [N] of ``system``."""
    return ParameterFamily("amplitude", "N", lambda p: system, lambda p: float(p), False)


@dataclass(frozen=True)
class CurvePoint:
    """A point of a bifurcation curve: parameter p, Omega [rad/s], response amplitude (first harmonic of
    c_out . q); for a Neimark-Sacker point also the second frequency ``|Im lambda_c| / (2 pi)`` [Hz]."""

    parameter: float
    omega_rad_s: float
    response_amplitude: float
    secondary_frequency_hz: float | None = None

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)


@dataclass(frozen=True, eq=False)
class BifurcationCurve:
    """Bifurcation points against the parameter, and the cusp (or onset).

    Attributes
    ----------
    kind : str
        ``"fold"`` or ``"neimark-sacker"``.
    parameter_name, parameter_unit : str
    points : tuple of CurvePoint
        Fold curve: in path order (down one fold, through the cusp, up the other);
        Neimark-Sacker: by parameter, then frequency.
    cusp : CurvePoint or None
        Fold curve: where it turns in p (the smallest p with two folds); NS: the onset
        (smallest p with a Neimark-Sacker point, by bisection).  None if not in the range.
    parameter_range : (float, float)
    completed : bool
        Every piece of the curve was followed to its end (range end, cusp and back).
    message : str
    method : str
        How the points were found (``"continuation of the fold point"`` or ``"repeated branches"``).
    """

    kind: str
    parameter_name: str
    parameter_unit: str
    points: tuple[CurvePoint, ...]
    cusp: CurvePoint | None
    parameter_range: tuple[float, float]
    completed: bool
    message: str
    method: str
    pieces: tuple[int, ...] = field(default=())

    @property
    def parameter(self) -> FloatArray:
        return np.array([p.parameter for p in self.points])

    @property
    def omega_rad_s(self) -> FloatArray:
        return np.array([p.omega_rad_s for p in self.points])


class _Borders:
    """The border vectors b, c of the bordered system (updated along the curve)."""

    def __init__(self, b: FloatArray, c: FloatArray) -> None:
        self.b = b / np.linalg.norm(b)
        self.c = c / np.linalg.norm(c)

    def solve(self, jac: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """``(v, w, g)`` of the bordered system and its transpose."""
        n = jac.shape[0]
        bordered = np.zeros((n + 1, n + 1))
        bordered[:n, :n] = jac
        bordered[:n, n] = self.b
        bordered[n, :n] = self.c
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        lu = scipy.linalg.lu_factor(bordered, check_finite=False)
        right = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
        left = scipy.linalg.lu_solve(lu, rhs, trans=1, check_finite=False)
        return right[:n], left[:n], float(right[n])

    def update(self, jac: FloatArray) -> None:
        v, w, _ = self.solve(jac)
        if np.all(np.isfinite(v)) and np.all(np.isfinite(w)) and np.any(v) and np.any(w):
            self.c = v / np.linalg.norm(v)
            self.b = w / np.linalg.norm(w)


@dataclass(frozen=True)
class _Scales:
    displacement: float
    omega: float
    force: float
    parameter_low: float
    parameter_span: float


class _FoldSystem:
    """``[R; g](z)``, z = (Q / q_ref, Omega / Omega_ref, (p - p_low) / span), and its Jacobian."""

    def __init__(self, family: ParameterFamily, basis: FourierBasis, scales: _Scales, borders: _Borders,
                 crossing_correction: bool = True, step: float = 1e-6, mixed_step: float = 1e-4) -> None:
        self.family, self.basis, self.scales, self.borders = family, basis, scales, borders
        self.crossing_correction = crossing_correction
        self.step = step
        self.mixed_step = mixed_step

    def physical(self, z: FloatArray) -> tuple[FloatArray, float, float]:
        s = self.scales
        return z[:-2] * s.displacement, float(z[-2]) * s.omega, s.parameter_low + float(z[-1]) * s.parameter_span

    def _evaluate(self, z: FloatArray, jacobian: bool) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
        q, omega, p = self.physical(z)
        ev = hb_residual(self.family.system(p), self.basis, q, omega, self.family.force_amplitude_n(p),
                         jacobian=jacobian, crossing_correction=self.crossing_correction)
        s = self.scales
        r = ev.residual / s.force
        if not jacobian:
            return r, None, None
        assert ev.jacobian is not None and ev.d_omega is not None
        return r, ev.jacobian * (s.displacement / s.force), ev.d_omega * (s.omega / s.force)

    def jacobian_q(self, z: FloatArray) -> FloatArray:
        _, jac, _ = self._evaluate(z, True)
        assert jac is not None
        return jac

    def __call__(self, z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        r, jac, d_omega = self._evaluate(z, True)
        assert jac is not None and d_omega is not None
        try:
            v, w, g = self.borders.solve(jac)
        except (ValueError, np.linalg.LinAlgError):
            return np.full(r.size + 1, np.nan), None
        residual = np.append(r, g)
        if not need_jacobian:
            return residual, None
        n = r.size
        h = self.step
        full = np.zeros((n + 1, n + 2))
        full[:n, :n] = jac
        full[:n, n] = d_omega
        # dR/dp by a central difference of the residual
        e_p = np.zeros_like(z)
        e_p[-1] = h
        r_plus, _, _ = self._evaluate(z + e_p, False)
        r_minus, _, _ = self._evaluate(z - e_p, False)
        full[:n, n + 1] = (r_plus - r_minus) / (2.0 * h)
        # g_Q = -grad_Q (w^T J(Q) v) = -(J(Q + h v)^T w - J(Q - h v)^T w) / (2 h), and from the same two
        # evaluations g_Omega = -w^T (dR/dOmega)_Q v = -w^T (R_Omega(Q + h v) - R_Omega(Q - h v)) / (2 h)
        norm_v = max(float(np.linalg.norm(v)), 1e-300)
        e_v = np.zeros_like(z)
        e_v[:n] = (h / norm_v) * v
        _, j_plus, w_plus = self._evaluate(z + e_v, True)
        _, j_minus, w_minus = self._evaluate(z - e_v, True)
        assert j_plus is not None and j_minus is not None and w_plus is not None and w_minus is not None
        full[n, :n] = -(j_plus.T @ w - j_minus.T @ w) * (norm_v / (2.0 * h))
        full[n, n] = -float(w @ (w_plus - w_minus)) * (norm_v / (2.0 * h))
        if self.family.jacobian_depends_on_parameter:
            # g_p = -w^T (dR/dp)_Q v: a mixed central difference of the residual (four evaluations)
            k = self.mixed_step
            e_v[:n] = (k / norm_v) * v
            e_k = np.zeros_like(z)
            e_k[-1] = k
            mixed = (self._evaluate(z + e_v + e_k, False)[0] - self._evaluate(z + e_v - e_k, False)[0]
                     - self._evaluate(z - e_v + e_k, False)[0] + self._evaluate(z - e_v - e_k, False)[0])
            full[n, n + 1] = -float(w @ mixed) * norm_v / (4.0 * k * k)
        return residual, full


def _fold_start(fold_system: _FoldSystem, guesses: list[FloatArray], p_scaled: float,
                newton: NewtonOptions) -> FloatArray | None:
    """Fold at fixed p by Newton on ``[R; g] = 0`` in (Q, Omega) from each guess in turn."""
    for guess in guesses:
        z = np.append(guess, p_scaled)
        jac = fold_system.jacobian_q(z)
        u, _, vt = np.linalg.svd(jac)
        fold_system.borders.b, fold_system.borders.c = u[:, -1].copy(), vt[-1].copy()

        def fixed(y: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
            r, full = fold_system(np.append(y, p_scaled), need_jacobian)
            return r, (full[:, :-1] if full is not None else None)

        solved = newton_solve(fixed, guess, newton)
        if solved.converged:
            z = np.append(solved.x, p_scaled)
            fold_system.borders.update(fold_system.jacobian_q(z))
            return z
    return None


def _point(fold_system: _FoldSystem, z: FloatArray) -> CurvePoint:
    q, omega, p = fold_system.physical(z)
    system = fold_system.family.system(p)
    amplitude = first_harmonic_amplitude(q.reshape(fold_system.basis.size, -1), system.output_row)
    return CurvePoint(p, omega, amplitude)


def fold_curve(family: ParameterFamily, band_rad_s: tuple[float, float], parameter_range: tuple[float, float],
               harmonics: int = 5, time_samples: int | None = None, *, start_branch: Branch | None = None,
               options: ContinuationOptions | None = None, max_folds: int = 4,
               crossing_correction: bool = True) -> BifurcationCurve:
    """The folds of the forced response followed in p, and the cusp (module docstring).

    Parameters
    ----------
    family : ParameterFamily
    band_rad_s : (float, float)
        Frequency band of the branch [rad/s] (its width is the Omega scale).
    parameter_range : (float, float)
        ``(low, high)`` of p; the curve starts at ``high`` where the branch folds there, else at
        ``low`` (where it must then fold), and is followed towards the other end.
    harmonics, time_samples
        H and N_t of the harmonic balance.
    start_branch : Branch, optional
        The branch at p = high (computed here without it).
    options : ContinuationOptions, optional
        Steps of the fold-curve continuation (scaled: the band, the parameter range and
        the linear peak response have length about one).
    max_folds : int
        At most this many folds of the start branch are followed.

    Returns
    -------
    BifurcationCurve
        Never raises for non-convergence: ``completed`` and ``message`` say what ended it.
    """
    low_w, high_w = check_band("band_rad_s", band_rad_s)
    p_low = check_number("parameter_range low", parameter_range[0], 0.0, math.inf)
    p_high = check_number("parameter_range high", parameter_range[1], p_low, math.inf)
    check_integer("max_folds", max_folds, 1, 64)
    basis = FourierBasis.build(harmonics, time_samples)
    if options is None:
        # a scaled residual of 1e-7 is far below any physical significance; the augmented
        # system's finite-difference row keeps Newton from the strict 1e-8 near contact kinks
        options = ContinuationOptions(initial_step=0.01, max_step=0.05, max_points=400,
                                      newton=NewtonOptions(max_iterations=15, stagnation_tolerance=1e-7))
    # the curve comes back past its start after the cusp: the stop below ends it there
    options = replace(options, reversal_tolerance=max(options.reversal_tolerance, 1e6))
    method = "continuation of the fold point (minimally augmented system)"
    rng = (p_low, p_high)
    # start where the branch folds: the top of the range, else its bottom
    start_p, start_scaled, direction = p_high, 1.0, -1.0
    if start_branch is None:
        start_branch = frequency_response(family.system(p_high), family.force_amplitude_n(p_high), (low_w, high_w),
                                          harmonics, time_samples, stability=False,
                                          crossing_correction=crossing_correction)
        if not start_branch.folds:
            start_p, start_scaled, direction = p_low, 0.0, 1.0
            start_branch = frequency_response(family.system(p_low), family.force_amplitude_n(p_low), (low_w, high_w),
                                              harmonics, time_samples, stability=False,
                                              crossing_correction=crossing_correction)
    if not start_branch.folds:
        return BifurcationCurve("fold", family.name, family.unit, (), None, rng, True,
                                f"no fold on the branches at {family.name} = {p_low:g} and {p_high:g} {family.unit}: "
                                "no bistability at the ends of the range", method)
    top = family.system(start_p)
    amplitude = family.force_amplitude_n(start_p)
    lin = linearise(top)
    scales = _Scales(displacement_reference_m(top, lin, (low_w, high_w), amplitude), high_w - low_w,
                     force_reference_n(top, amplitude), p_low, p_high - p_low)
    n = basis.size * top.coordinate_count
    fold_system = _FoldSystem(family, basis, scales, _Borders(np.ones(n), np.ones(n)), crossing_correction)
    newton = options.newton
    pieces: list[list[CurvePoint]] = []
    cusp: CurvePoint | None = None
    messages: list[str] = []
    completed = True
    for fold in start_branch.folds[:max_folds]:
        if any(_covers(piece, start_p, fold.omega_rad_s, high_w - low_w) for piece in pieces):
            continue
        i = min(fold.segment, start_branch.point_count - 2)
        guesses = []
        for k in (i, i + 1):
            guesses.append(np.append(start_branch.coefficients[k] / scales.displacement, fold.omega_rad_s / scales.omega))
        z0 = _fold_start(fold_system, guesses, start_scaled, newton)
        if z0 is None:
            completed = False
            messages.append(f"the fold at {fold.frequency_hz:.6g} Hz did not converge on the augmented system")
            continue
        _, j0 = fold_system(z0, True)
        assert j0 is not None
        farthest = [0.0]

        def back_at_start(z: FloatArray) -> str | None:
            fold_system.borders.update(fold_system.jacobian_q(z))
            away = direction * (float(z[-1]) - start_scaled)  # >= 0 inside the range
            farthest[0] = max(farthest[0], away)
            if farthest[0] > 1e-3 and away <= 0.0:
                return "back at the start of the range along the other fold"
            if away < -1e-3:
                return "left the range at the end it started from"
            return None

        path = continue_path(fold_system, z0, j0, direction, 1.0 - start_scaled, options, stop=back_at_start)
        points = list(path.points)
        piece = [_point(fold_system, pt.z) for pt in points]
        if path.completed:
            messages.append(f"fold at {fold.frequency_hz:.6g} Hz: {path.message}")
        else:
            completed = False
            messages.append(f"fold at {fold.frequency_hz:.6g} Hz: stopped: {path.message}")
        if cusp is None and farthest[0] > 1e-3:
            cusp = _locate_cusp(fold_system, points, newton, direction)
        if len(piece) >= 2 and direction * (piece[-1].parameter - start_p) < 0.0 and \
                direction * (piece[-2].parameter - start_p) >= 0.0:
            piece[-1] = _end_point(fold_system, points[-2].z, points[-1].z, start_scaled, newton) or \
                _at_end(piece[-2], piece[-1], start_p)
        pieces.append(piece)
    all_points = tuple(pt for piece in pieces for pt in piece)
    return BifurcationCurve("fold", family.name, family.unit, all_points, cusp, rng, completed,
                            "; ".join(messages), method, tuple(len(p) for p in pieces))


def _covers(piece: list[CurvePoint], parameter: float, omega: float, band_width: float) -> bool:
    """The piece already passes through (parameter, omega): a fold of the start branch
    reached along the curve (Omega interpolated where the piece crosses the parameter)."""
    for a, b in zip(piece[1:-1], piece[2:]):
        if (a.parameter - parameter) * (b.parameter - parameter) <= 0.0 and a.parameter != b.parameter:
            w = (parameter - a.parameter) / (b.parameter - a.parameter)
            if abs(a.omega_rad_s + w * (b.omega_rad_s - a.omega_rad_s) - omega) <= 1e-2 * band_width:
                return True
    return False


def _end_point(fold_system: _FoldSystem, inside: FloatArray, outside: FloatArray, end: float,
               newton: NewtonOptions) -> CurvePoint | None:
    """The fold at the parameter ``end`` (scaled) between two points, solved on the curve."""
    w = (end - inside[-1]) / (outside[-1] - inside[-1])
    row = np.zeros(inside.size)
    row[-1] = 1.0
    solved = constrained_solve(fold_system, inside + w * (outside - inside), row, end, newton)
    return _point(fold_system, solved.x) if solved.converged else None


def _at_end(below: CurvePoint, above: CurvePoint, parameter: float) -> CurvePoint:
    """The point where a segment crosses the end of the range it started from (linear interpolation)."""
    w = (parameter - below.parameter) / (above.parameter - below.parameter)
    return CurvePoint(parameter, below.omega_rad_s + w * (above.omega_rad_s - below.omega_rad_s),
                      below.response_amplitude + w * (above.response_amplitude - below.response_amplitude))


def _locate_cusp(fold_system: _FoldSystem, points: list[PathPoint], newton: NewtonOptions,
                 direction: float) -> CurvePoint | None:
    """Where the fold curve, started towards ``direction`` in p, turns back (``t_p`` changes sign)."""
    for first, second in zip(points[:-1], points[1:]):
        if direction * first.tangent[-1] > 0.0 >= direction * second.tangent[-1]:
            located = refine_turning_point(fold_system, first, second, newton)
            z = located[0] if located is not None else (first.z if first.z[-1] < second.z[-1] else second.z)
            return _point(fold_system, z)
    return None


# --------------------------------------------------------------------------------------------------------------
# Neimark-Sacker points on repeated branches


def neimark_sacker_frequencies(branch: Branch) -> list[tuple[float, float]]:
    """(Omega [rad/s], response amplitude) of the branch's Neimark-Sacker points: those located on
    the branch (:attr:`.branch.Branch.bifurcations`), else its stability changes through a complex
    pair of Floquet multipliers (the leading exponent at the unstable end has ``|Im| > 1e-8 Omega``)."""
    out: list[tuple[float, float]] = []
    if not branch.stability_computed or branch.floquet_exponents is None:
        return out
    located = [(b.omega_rad_s, b.response_amplitude) for b in branch.bifurcations if b.type == "neimark-sacker"]
    if located:  # located on the branch by regula falsi on Re lambda (:mod:`.bifurcations`)
        return located
    margin = branch.max_floquet_real
    for event in branch.stability_changes:
        i = event.segment
        if i + 1 >= branch.point_count:
            continue
        unstable = i if margin[i] > margin[i + 1] else i + 1
        exponents = branch.floquet_exponents[unstable]
        leading = exponents[int(np.argmax(exponents.real))]
        if abs(leading.imag) > 1e-8 * branch.omega_rad_s[unstable] and "at the fold" not in event.detail:
            out.append((event.omega_rad_s, event.response_amplitude))
    return out


def neimark_sacker_points(family: ParameterFamily, band_rad_s: tuple[float, float], parameters: FloatArray,
                          harmonics: int = 5, time_samples: int | None = None, *, onset_tolerance: float = 0.02,
                          max_bisections: int = 6) -> BifurcationCurve:
    """Neimark-Sacker points on the branches at each parameter value, and the onset.

    The onset (``cusp`` of the result) is bisected in p between the largest grid value
    without and the smallest with a Neimark-Sacker point, to ``onset_tolerance`` of the
    bracket's upper end (at most ``max_bisections`` more branches).
    """
    check_band("band_rad_s", band_rad_s)
    values = np.sort(np.asarray(parameters, dtype=float))
    if values.size < 1 or not np.all(np.isfinite(values)):
        raise ValueError("parameters must be one or more finite values")
    found: dict[float, list[tuple[float, float]]] = {}
    messages = []

    def at(p: float) -> list[tuple[float, float]]:
        branch = frequency_response(family.system(p), family.force_amplitude_n(p), band_rad_s, harmonics,
                                    time_samples, stability=True)
        if not branch.completed:
            messages.append(f"branch at {p:g} {family.unit} stopped: {branch.message}")
        return neimark_sacker_frequencies(branch)

    for p in values:
        found[float(p)] = at(float(p))
    points = tuple(CurvePoint(p, w, a) for p in sorted(found) for w, a in sorted(found[p]))
    onset: CurvePoint | None = None
    with_ns = [p for p in sorted(found) if found[p]]
    if with_ns:
        high = with_ns[0]
        lower = [p for p in sorted(found) if p < high and not found[p]]
        low = lower[-1] if lower else None
        best = found[high]
        for _ in range(max_bisections):
            if low is None or high - low <= onset_tolerance * high:
                break
            mid = 0.5 * (low + high)
            here = at(mid)
            if here:
                high, best = mid, here
            else:
                low = mid
        w, a = min(best)
        onset = CurvePoint(high, w, a)
    return BifurcationCurve("neimark-sacker", family.name, family.unit, points, onset,
                            (float(values[0]), float(values[-1])), not messages, "; ".join(messages),
                            "repeated branches with Hill stability; onset by bisection in the parameter")
