"""The continuation steps of a Neimark-Sacker curve (:mod:`.ns_tracking` describes the method):
the scaled residual in z = (Q / q_ref, Omega / band width, (p - p_low) / range), Hill's test
function g = Re lambda_c / Omega - tol, the corrector along the curve C = {R = 0, one linear
condition} by its own pseudo-arclength with secant / Illinois steps on g, the secant
predictor, the ends of a piece (range, band, the pair becoming real) and the onset at a
turning point in p.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .bifurcations import exponent_class
from .continuation import tangent_vector
from .fourier import FourierBasis, first_harmonic_amplitude
from .newton import NewtonOptions, newton_solve
from .residual import hb_residual
from .stability import floquet_exponents, fold_into_strip
from .tracking import CurvePoint, ParameterFamily
from .validation import check_integer, check_number

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NSTrackOptions:
    """Steps and tolerances of :func:`neimark_sacker_curve` (scaled parameters, module docstring).

    Attributes
    ----------
    initial_step, min_step, max_step : float
        Steps in the scaled (Omega, p) plane (band width and parameter range of length one).
    max_points : int
        Points per followed piece.
    corrector_trials : int
        Trials (HB solve + Hill) per corrector.
    line_tolerance : float
        The corrector has converged when its update along the normal line is below this.
    stability_tolerance : float
        ``tol`` of the test function (relative to Omega), as :func:`.stability.floquet_exponents`.
    real_pair_fraction : float
        The curve ends when the pair's distance to the real axis (or to ``Omega / 2``) is below this times Omega.
    pair_window : float
        The pair is followed among the complex exponents whose ``|Im|`` is within this times Omega of the last.
    max_turn_deg : float
        Largest turn of the secant per step.
    newton : NewtonOptions
        The HB solve of every trial (scaled residual).
    """

    initial_step: float = 0.02
    min_step: float = 2e-4
    max_step: float = 0.08
    max_points: int = 200
    corrector_trials: int = 14
    line_tolerance: float = 1e-7
    stability_tolerance: float = 1e-6
    real_pair_fraction: float = 2e-3
    pair_window: float = 0.05
    max_turn_deg: float = 35.0
    newton: NewtonOptions = NewtonOptions(max_iterations=20, stagnation_tolerance=1e-7)

    def __post_init__(self) -> None:
        check_number("min_step", self.min_step, 0.0, 1.0)
        check_number("initial_step", self.initial_step, self.min_step, 1.0, low_open=False)
        check_number("max_step", self.max_step, self.initial_step, 1.0, low_open=False)
        check_integer("max_points", self.max_points, 3, 100000)
        check_integer("corrector_trials", self.corrector_trials, 2, 100)


@dataclass(frozen=True, eq=False)
class _Trial:
    """A solved point: z = (Q / q_ref, u, v), the critical exponent (``Im >= 0``) and its class, g."""

    z: FloatArray
    exponent: complex
    kind: str
    g: float

    @property
    def u(self) -> float:
        return float(self.z[-2])

    @property
    def v(self) -> float:
        return float(self.z[-1])


class _Evaluator:
    """The scaled residual R(z) with its Jacobian in z, and the test function g (module docstring)."""

    def __init__(self, family: ParameterFamily, basis: FourierBasis, band: tuple[float, float],
                 parameter_range: tuple[float, float], q_ref: float, f_ref: float, options: NSTrackOptions,
                 crossing_correction: bool) -> None:
        self.family, self.basis, self.options = family, basis, options
        self.band = band
        self.omega_scale = band[1] - band[0]
        self.p_low, self.p_span = parameter_range[0], parameter_range[1] - parameter_range[0]
        self.q_ref, self.f_ref = q_ref, f_ref
        self.crossing_correction = crossing_correction
        self.evaluations = 0

    def omega(self, u: float) -> float:
        return u * self.omega_scale

    def parameter(self, v: float) -> float:
        return self.p_low + v * self.p_span

    def _residual(self, z: FloatArray, jacobian: bool):  # noqa: ANN202 (an HBEvaluation and the system)
        p = self.parameter(float(z[-1]))
        system = self.family.system(p)
        ev = hb_residual(system, self.basis, z[:-2] * self.q_ref, self.omega(float(z[-2])),
                         self.family.force_amplitude_n(p), jacobian=jacobian,
                         crossing_correction=self.crossing_correction)
        return ev, system

    def fun(self, z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        """``R(z) / f_ref`` and ``dR/dz`` (N, N + 2); dR/dp by a central difference of R."""
        ev, _ = self._residual(z, need_jacobian)
        r = ev.residual / self.f_ref
        if not need_jacobian:
            return r, None
        assert ev.jacobian is not None and ev.d_omega is not None
        n = r.size
        jz = np.empty((n, n + 2))
        jz[:, :n] = ev.jacobian * (self.q_ref / self.f_ref)
        jz[:, n] = ev.d_omega * (self.omega_scale / self.f_ref)
        k = 1e-6
        e = np.zeros_like(z)
        e[-1] = k
        jz[:, n + 1] = (self._residual(z + e, False)[0].residual - self._residual(z - e, False)[0].residual) / (
            2.0 * k * self.f_ref)
        return r, jz

    def trial(self, z: FloatArray, reference: complex) -> _Trial | None:
        """Hill's exponents at the solution z and the followed pair's g."""
        self.evaluations += 1
        omega = self.omega(float(z[-2]))
        ev, system = self._residual(z, True)
        try:
            lam = floquet_exponents(system, self.basis, ev, omega, tolerance=self.options.stability_tolerance).exponents
        except (np.linalg.LinAlgError, ValueError):
            return None
        exponent, kind = critical_pair(lam, omega, reference, self.options.pair_window)
        return _Trial(z, exponent, kind, exponent.real / omega - self.options.stability_tolerance)

    def point(self, trial: _Trial) -> CurvePoint:
        p = self.parameter(trial.v)
        system = self.family.system(p)
        q = trial.z[:-2] * self.q_ref
        amplitude = first_harmonic_amplitude(q.reshape(self.basis.size, -1), system.output_row)
        return CurvePoint(p, self.omega(trial.u), amplitude, abs(trial.exponent.imag) / (2.0 * math.pi))


def critical_pair(exponents: NDArray[np.complex128], omega_rad_s: float, reference: complex,
                  window: float) -> tuple[complex, str]:
    """The exponent of the followed pair (``Im >= 0``, folded into the strip) and its class.

    Of the ``"complex"`` exponents with ``| |Im| - |Im reference| | <= window Omega`` the
    one with the largest real part; if there is none, the exponent nearest ``reference``
    (in real part and ``|Im|``) with its class -- ``"real"`` or ``"half"`` when the pair
    has become real.
    """
    folded = fold_into_strip(np.asarray(exponents), omega_rad_s)
    folded = folded.real + 1j * np.abs(folded.imag)
    kinds = exponent_class(folded, omega_rad_s)
    ref = complex(reference.real, abs(reference.imag))
    near = (kinds == "complex") & (np.abs(folded.imag - ref.imag) <= window * omega_rad_s)
    if np.any(near):
        candidates = np.flatnonzero(near)
        best = int(candidates[int(np.argmax(folded.real[candidates]))])
    else:
        best = int(np.argmin(np.abs(folded.real - ref.real) + np.abs(folded.imag - ref.imag)))
    return complex(folded[best]), str(kinds[best])


def _pair_distance(trial: _Trial, omega_rad_s: float) -> float:
    """Distance of the pair to the real axis or to ``Omega / 2``, relative to Omega."""
    im = abs(trial.exponent.imag) / omega_rad_s
    return min(im, 0.5 - im)


def _pair_edge(trial: _Trial, omega_rad_s: float) -> str:
    im = abs(trial.exponent.imag) / omega_rad_s
    return ("real (a double multiplier +1: a 1:1 resonance, Bogdanov-Takens type point on a fold curve)"
            if im < 0.25 else "a double -1 (a 1:2 resonance on a period-doubling curve)")


def _unit(e: int, size: int) -> FloatArray:
    row = np.zeros(size)
    row[e] = 1.0
    return row


class _Tracer:
    """One piece of an NS curve from a start point (module docstring)."""

    def __init__(self, ev: _Evaluator, options: NSTrackOptions) -> None:
        self.ev, self.options = ev, options
        self.kinks = 0

    def _solve(self, rows: list[tuple[FloatArray, float]], guess: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """Newton on ``[R(z); row . z - value for each row]`` (N + 2 equations); (z, dR/dz) or None."""

        def extended(z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
            r, jz = self.ev.fun(z, need_jacobian)
            residual = np.concatenate([r, [float(row @ z) - value for row, value in rows]])
            if not need_jacobian:
                return residual, None
            assert jz is not None
            return residual, np.vstack([jz] + [row[None, :] for row, _ in rows])

        solved = newton_solve(extended, guess, self.options.newton)
        if not solved.converged or solved.jacobian is None:
            return None
        return solved.x, solved.jacobian[: -len(rows)]

    def correct(self, anchor: FloatArray, value: float, guess: FloatArray, orient: FloatArray,
                reference: complex, reach: float) -> _Trial | None:
        """The zero of g on the curve C = {R = 0, anchor . z = value} near ``guess``.

        C is followed by its own pseudo-arclength (so folds of C in Omega or p are no
        obstacle): a first point with ``tau* . (z - guess) = 0`` (tau* C's tangent
        estimated at the guess, oriented along ``orient``), then trials ``tau0 . (z - z0) = s``
        with s by secant steps, Illinois regula falsi once bracketed; |s| <= reach.
        A trial whose pair is not complex is returned as is."""
        r0, j0 = self.ev.fun(guess, True)
        assert j0 is not None
        tau = tangent_vector(np.vstack([j0, anchor[None, :]]), orient)
        if tau is None:
            return None
        solved = self._solve([(anchor, value), (tau, float(tau @ guess))], guess)
        if solved is None:
            return None
        z0, jz0 = solved
        tau0 = tangent_vector(np.vstack([jz0, anchor[None, :]]), tau)
        if tau0 is None:
            return None
        first = self.ev.trial(z0, reference)
        if first is None or first.kind != "complex" or first.g == 0.0:
            return first
        previous = {0.0: z0}

        def at(s: float) -> _Trial | None:
            nearest = min(previous, key=lambda k: abs(k - s))
            guess_s = previous[nearest] + (s - nearest) * tau0
            out = self._solve([(anchor, value), (tau0, float(tau0 @ z0) + s)], guess_s)
            if out is None:
                return None
            previous[s] = out[0]
            return self.ev.trial(out[0], reference)

        delta = 0.05 * reach
        second = at(delta)
        if second is None:
            delta = -delta
            second = at(delta)
            if second is None:
                return None
        if second.kind != "complex":
            return second
        (sa, ga), (sb, tb, gb) = (0.0, first.g), (delta, second, second.g)
        bracketed = ga * gb < 0.0
        for _ in range(self.options.corrector_trials - 2):
            if gb == ga:
                return None
            s = sb - gb * (sb - sa) / (gb - ga)
            if not (math.isfinite(s) and abs(s) <= reach):
                return None
            trial = at(s)
            if trial is None or trial.kind != "complex":
                return trial
            if abs(s - sb) <= self.options.line_tolerance or trial.g == 0.0:
                return trial
            if bracketed:
                if trial.g * gb < 0.0:
                    sa, ga = sb, gb
                else:
                    ga *= 0.5  # Illinois: the end kept twice has its value halved
            else:
                sa, ga = sb, gb
                bracketed = trial.g * ga < 0.0
            sb, tb, gb = s, trial, trial.g
            if bracketed and abs(sb - sa) <= self.options.line_tolerance:
                return tb
        return None

    def at_fixed(self, index: int, value: float, guess: FloatArray, orient: FloatArray, reference: complex,
                 reach: float) -> _Trial | None:
        """The NS point with z[index] = value (Omega or p fixed) near ``guess``."""
        g = guess.copy()
        g[index] = value
        return self.correct(_unit(index, guess.size), value, g, orient, reference, reach)

    def trace(self, start: _Trial, direction: float) -> tuple[list[_Trial], str, str, _Trial | None]:
        """Points from ``start`` with the first step towards ``direction`` in p: (points, end kind,
        message, onset trial or None).  End kinds: "range", "band", "pair", "failed", "max_points"."""
        opts = self.options
        size = start.z.size
        points = [start]
        h = opts.initial_step
        second = None
        while second is None:
            second = self.at_fixed(size - 1, start.v + direction * h, start.z, _unit(size - 2, size),
                                   start.exponent, 4.0 * h + 0.05)
            if second is not None and second.kind != "complex":
                return points, "pair", f"the pair is {_pair_edge(second, self.ev.omega(second.u))} next to the start", None
            if second is None:
                h *= 0.5
                if h < opts.min_step:
                    return points, "failed", "the first step from the start did not converge", None
        points.append(second)
        onset: _Trial | None = None
        shrink_for_pair = False
        while len(points) < opts.max_points:
            a, b = points[-2], points[-1]
            secant = b.z - a.z
            length = float(np.linalg.norm(secant))
            t = secant / length
            predicted = b.z + h * t
            trial = self.correct(t, float(t @ predicted), predicted, _normal(t), b.exponent, 2.0 * h)
            ok = trial is not None and trial.kind == "complex"
            if ok:
                assert trial is not None
                step = trial.z - b.z
                norm = float(np.linalg.norm(step))
                ok = norm > 0.0 and float(step @ t) / norm >= math.cos(math.radians(opts.max_turn_deg))
            if not ok:
                if trial is not None and trial.kind != "complex":
                    shrink_for_pair = True
                h *= 0.5
                if h < opts.min_step:
                    distance = _pair_distance(b, self.ev.omega(b.u))
                    if shrink_for_pair or (distance < 0.05 and distance < _pair_distance(a, self.ev.omega(a.u))):
                        return points, "pair", self._pair_message(a, b), onset
                    trial = self._jump(b, t)
                    if trial is None:
                        return points, "failed", (f"the corrector did not converge below the step "
                                                  f"{opts.min_step:g} after {self._where(b)}"), onset
                    self.kinks += 1
                    h = opts.initial_step
                else:
                    continue
            assert trial is not None
            if trial.v < 0.0 or trial.v > 1.0:  # leaving the range: the last point solved at its end
                edge = 0.0 if trial.v < 0.0 else 1.0
                w = (edge - b.v) / (trial.v - b.v)
                at_edge = self.at_fixed(size - 1, edge, b.z + w * (trial.z - b.z), t, b.exponent, 4.0 * h)
                points.append(at_edge if at_edge is not None and at_edge.kind == "complex" else trial)
                return points, "range", (f"reached the {'low' if edge == 0.0 else 'high'} end of the range, "
                                         f"{self.ev.family.name} = {self.ev.parameter(edge):.6g} "
                                         f"{self.ev.family.unit}"), onset
            low_u, high_u = self.ev.band[0] / self.ev.omega_scale, self.ev.band[1] / self.ev.omega_scale
            if trial.u < low_u or trial.u > high_u:  # leaving the band: the last point solved at its edge
                edge = low_u if trial.u < low_u else high_u
                w = (edge - b.u) / (trial.u - b.u)
                at_edge = self.at_fixed(size - 2, edge, b.z + w * (trial.z - b.z), t, b.exponent, 4.0 * h)
                points.append(at_edge if at_edge is not None and at_edge.kind == "complex" else trial)
                return points, "band", f"left the band at {self.ev.omega(edge) / (2 * math.pi):.6g} Hz", onset
            points.append(trial)
            shrink_for_pair = False
            if onset is None and (b.v - a.v) < 0.0 <= (trial.v - b.v):  # turning in p: the onset
                onset = self._turning(a, b, trial, h)
            distance = _pair_distance(trial, self.ev.omega(trial.u))
            if distance < opts.real_pair_fraction:
                return points, "pair", self._pair_message(b, trial), onset
            previous = _pair_distance(b, self.ev.omega(b.u))
            if distance < previous and distance < 0.05:
                # the squared distance extrapolated to zero: do not step past the codimension-2 point
                ahead = float(np.linalg.norm(trial.z - b.z)) * distance**2 / max(previous**2 - distance**2, 1e-300)
                if ahead < opts.min_step:
                    return points, "pair", self._pair_message(b, trial), onset
                h = max(min(h, 0.5 * ahead), 0.5 * opts.min_step)
                continue
            h = min(opts.max_step, 1.5 * h)
        return points, "max_points", f"stopped after {opts.max_points} points", onset

    def _jump(self, b: _Trial, t: FloatArray) -> _Trial | None:
        """Past a kink of the curve (a contact opening or closing changes Hill's exponents almost
        discontinuously and the secant corrector finds no root ahead): the NS point at p (else
        Omega) fixed a little ahead of ``b`` along the secant, on the branch through b."""
        size = b.z.size
        order = (size - 1, size - 2) if abs(t[-1]) >= abs(t[-2]) else (size - 2, size - 1)
        for delta in (0.25, 1.0, 4.0):
            delta *= self.options.initial_step
            for index in order:
                if abs(t[index]) < 1e-3:
                    continue
                target = float(b.z[index] + math.copysign(delta, t[index]))
                guess = b.z + (delta / abs(t[index])) * t
                found = self.at_fixed(index, target, guess, t, b.exponent, 4.0 * delta / abs(t[index]))
                if found is not None and found.kind == "complex" and float((found.z - b.z) @ t) > 0.0:
                    return found
        return None

    def _where(self, t: _Trial) -> str:
        return (f"{self.ev.family.name} = {self.ev.parameter(t.v):.6g} {self.ev.family.unit}, "
                f"{self.ev.omega(t.u) / (2 * math.pi):.6g} Hz")

    def codimension_two(self, a: _Trial, b: _Trial) -> tuple[float, float] | None:
        """(u, v) where the squared pair distance, extrapolated along the secant a -> b, is zero."""
        da, db = _pair_distance(a, self.ev.omega(a.u)) ** 2, _pair_distance(b, self.ev.omega(b.u)) ** 2
        if not da > db:
            return None
        w = db / (da - db)
        return b.u + w * (b.u - a.u), b.v + w * (b.v - a.v)

    def _pair_message(self, a: _Trial, b: _Trial) -> str:
        edge = _pair_edge(b, self.ev.omega(b.u))
        where = self.codimension_two(a, b)
        text = f"the critical pair of multipliers becomes {edge} after {self._where(b)}"
        if where is not None and not 0.0 <= where[1] <= 1.0:  # a far extrapolation along one secant says nothing
            text += "; its extrapolation to the codimension-2 point falls outside the range (not located)"
        elif where is not None:
            text += (f"; extrapolated codimension-2 point {self.ev.family.name} = {self.ev.parameter(where[1]):.6g} "
                     f"{self.ev.family.unit}, {self.ev.omega(where[0]) / (2 * math.pi):.6g} Hz")
        return text

    def _turning(self, a: _Trial, b: _Trial, c: _Trial, h: float) -> _Trial | None:
        """The onset between three points around a minimum of p: the parabola's vertex (in arclength),
        corrected onto the curve at the vertex's Omega (p is stationary there)."""
        s1 = float(np.linalg.norm(b.z - a.z))
        s = np.array([0.0, s1, s1 + float(np.linalg.norm(c.z - b.z))])
        pv = np.polyfit(s, [a.v, b.v, c.v], 2)
        lowest = min((a, b, c), key=lambda t: t.v)
        if pv[0] <= 0.0:
            return lowest
        sv = float(np.clip(-pv[1] / (2.0 * pv[0]), s[0], s[2]))
        i = 0 if sv < s1 else 1
        pair = ((a, b), (b, c))[i]
        w = (sv - s[i]) / (s[i + 1] - s[i])
        guess = pair[0].z + w * (pair[1].z - pair[0].z)
        guess[-1] = float(np.polyval(pv, sv))
        size = guess.size
        solved = self.at_fixed(size - 2, float(guess[-2]), guess, _unit(size - 1, size), lowest.exponent, 4.0 * h)
        if solved is None or solved.kind != "complex" or solved.v > lowest.v + 1e-12:
            return lowest
        return solved


def _normal(t: FloatArray) -> FloatArray:
    """A vector orienting C's tangent: the in-plane normal of the secant's (Omega, p) part, lifted."""
    out = np.zeros_like(t)
    out[-2], out[-1] = -t[-1], t[-2]
    if not np.any(out):
        out[-2] = 1.0
    return out
