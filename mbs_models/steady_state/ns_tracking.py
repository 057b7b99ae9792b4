"""Neimark-Sacker points followed as points in a second parameter (continuation of the NS point).

A Neimark-Sacker (torus) point of the forced response ``R(Q, Omega, p) = 0``
(:mod:`.residual`) is where a complex pair of Floquet multipliers crosses the unit
circle: the real part of the pair's Floquet exponent ``lambda_c`` (Hill's method,
:func:`.stability.floquet_exponents`) is zero.  The NS curve in the (p, Omega) plane is
the solution set of

    R(Q, Omega, p) = 0,      g(Q, Omega) = Re lambda_c / Omega - tol = 0,

N + 1 equations in N + 2 unknowns (tol the stability tolerance, 1e-6, so that the zero
of g is the point :mod:`.bifurcations` locates on a branch).  g is the "practical" test
function of Kuznetsov (2004, *Elements of applied bifurcation theory*, sec. 10.2.2):
the real part of the critical eigenvalue pair, computed directly.  The textbook
alternatives -- a bialternate-product determinant or a minimally augmented system
(Govaerts 2000, ch. 4; Kuznetsov sec. 10.2.2) -- need the second derivatives of R and
are not built here.

**Continuation** (a secant predictor and a pseudo-arclength corrector in the plane of
the two parameters; Allgower & Georg 1990, ch. 2).  In scaled parameters
``u = Omega / (Omega_high - Omega_low)`` and ``v = (p - p_low) / (p_high - p_low)``:

* *predictor*: from the last two points, the unit secant ``t`` in (u, v) and the point
  ``(u, v)_k + h t``; Q extrapolated along the same secant;
* *corrector*: on the line through the predicted point normal to ``t``, the root of
  ``g`` by the secant method switching to regula falsi (Illinois) once bracketed; every
  trial solves ``R = 0`` for Q at its fixed (Omega, p) by the damped Newton of
  :mod:`.newton`, warm-started from the previous trial, and recomputes Hill's
  exponents.  The line is normal to the curve, so a turning point in p (where the
  curve's tangent is along Omega) is passed like any other point;
* *step control*: h grows by 1.5 after a corrector of at most four trials, halves
  after a failed one or a secant that turns by more than ``max_turn_deg``; below
  ``min_step`` the curve ends with the reason.

**The critical pair** is followed by continuity: of the complex exponents (class
``"complex"`` of :func:`.bifurcations.exponent_class`) whose ``|Im|`` lies within
``pair_window`` Omega of the previous point's, the one with the largest real part.

**Ends of a curve**, each with its reason in ``message``:

* the end of the parameter range (the last point solved at the end exactly);
* the edge of the frequency band (solved at the edge);
* the pair becomes real or reaches the half-circle: its distance to the real axis
  ``|Im lambda_c|`` (or to ``Omega / 2``: multipliers at -1) tends to zero.  That is a
  codimension-2 point -- a double multiplier +1 (1:1 resonance, Bogdanov-Takens type,
  where the NS curve ends on a fold curve) or -1 (1:2 resonance, on a period-doubling
  curve; Kuznetsov 2004, sec. 9.5).  The curve ends when that distance falls below
  ``real_pair_fraction`` Omega, or when the corrector can no longer converge while it
  decreases; the codimension-2 point is estimated by extrapolating the squared
  distance (linear in arclength near such a point) to zero along the last secant.

**Onset** (``cusp`` of the result): the smallest p with a Neimark-Sacker point.  Where
the curve turns in p (the p component of the secant changes sign from decreasing to
increasing) it is the turning point: the vertex of the parabola through the three
points around it, then corrected onto the curve at that vertex's Omega (p is
stationary there, so the error is second order in the parabola's).  Otherwise, if the
curve ends at a codimension-2 point below all its points, that (extrapolated) point;
else None (the curve reaches the low end of the range).

**Starts**: the Neimark-Sacker points located on the branch (with Hill stability,
:func:`.frequency_response.frequency_response`) at the top of the range, followed
downwards; else at the bottom, upwards; else on ``search_points`` branches inside the
range (the repeated-branch method of :func:`.tracking.neimark_sacker_points`), followed
both ways.  A start that an earlier curve already reached is skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .branch import Branch
from .frequency_response import displacement_reference_m, force_reference_n, frequency_response
from .fourier import FourierBasis
from .ns_continuation import NSTrackOptions, _Evaluator, _Tracer, _Trial, _unit, critical_pair
from .system import linearise
from .tracking import BifurcationCurve, CurvePoint, ParameterFamily
from .validation import check_band, check_integer, check_number

__all__ = ["NSTrackOptions", "branch_neimark_sacker_starts", "critical_pair", "neimark_sacker_curve"]

FloatArray = NDArray[np.float64]

#: A branch's Neimark-Sacker point starts a curve only if its located exponent has ``|Re| <=`` this times Omega.
START_TOLERANCE = 1e-4

METHOD = ("continuation of the Neimark-Sacker point (R = 0 and Re lambda_c = 0; secant predictor, "
          "normal-line corrector)")


def branch_neimark_sacker_starts(branch: Branch) -> list[tuple[float, complex, FloatArray]]:
    """(Omega [rad/s], critical exponent, Q guess [m]) of the Neimark-Sacker points located on ``branch``
    (by regula falsi on the branch, with ``|Re lambda| <= START_TOLERANCE Omega`` there)."""
    out = []
    for b in branch.bifurcations:
        if b.type != "neimark-sacker" or not b.exponents or b.located != "on the branch":
            continue
        if abs(complex(b.exponents[0]).real) > START_TOLERANCE * b.omega_rad_s:
            continue  # not at Re lambda = 0: a collision of real exponents near a fold, not a crossing
        i = min(max(int(b.segment), 0), branch.point_count - 2)
        w0, w1 = branch.omega_rad_s[i], branch.omega_rad_s[i + 1]
        w = 0.5 if w1 == w0 else float(np.clip((b.omega_rad_s - w0) / (w1 - w0), 0.0, 1.0))
        q = (1.0 - w) * branch.coefficients[i] + w * branch.coefficients[i + 1]
        lead = max(b.exponents, key=lambda e: abs(complex(e).imag))
        out.append((float(b.omega_rad_s), complex(lead), q))
    return out


def neimark_sacker_curve(family: ParameterFamily, band_rad_s: tuple[float, float],
                         parameter_range: tuple[float, float], harmonics: int = 5, time_samples: int | None = None,
                         *, options: NSTrackOptions | None = None, search_points: int = 5,
                         start_branches: dict[float, Branch] | None = None,
                         crossing_correction: bool = True) -> BifurcationCurve:
    """The Neimark-Sacker curve followed in p, and the onset (module docstring).

    Parameters
    ----------
    family : ParameterFamily
    band_rad_s : (float, float)
        Frequency band [rad/s].
    parameter_range : (float, float)
        ``(low, high)`` of p.
    harmonics, time_samples
        H and N_t of the harmonic balance.
    options : NSTrackOptions, optional
    search_points : int
        Branches inside the range searched for a start when neither end has a Neimark-Sacker point.
    start_branches : dict, optional
        Branches (with stability) already computed, by parameter value.

    Returns
    -------
    BifurcationCurve
        ``kind="neimark-sacker"``; points in path order per piece (``pieces``); ``cusp`` the
        onset.  Never raises for non-convergence: ``completed`` and ``message`` say what ended it.
    """
    low_w, high_w = check_band("band_rad_s", band_rad_s)
    p_low = check_number("parameter_range low", parameter_range[0], 0.0, math.inf)
    p_high = check_number("parameter_range high", parameter_range[1], p_low, math.inf)
    check_integer("search_points", search_points, 0, 50)
    options = options or NSTrackOptions()
    basis = FourierBasis.build(harmonics, time_samples)
    rng = (p_low, p_high)
    cache = dict(start_branches or {})

    def branch_at(p: float) -> Branch:
        if p not in cache:
            cache[p] = frequency_response(family.system(p), family.force_amplitude_n(p), (low_w, high_w), harmonics,
                                          time_samples, stability=True, crossing_correction=crossing_correction)
        return cache[p]

    top = family.system(p_high)
    amplitude = family.force_amplitude_n(p_high)
    ev = _Evaluator(family, basis, (low_w, high_w), rng,
                    displacement_reference_m(top, linearise(top), (low_w, high_w), amplitude),
                    force_reference_n(top, amplitude), options, crossing_correction)
    tracer = _Tracer(ev, options)
    span = p_high - p_low
    search = [(p_high, (-1.0,)), (p_low, (1.0,))]
    search += [(float(p), (-1.0, 1.0)) for p in np.linspace(p_low, p_high, search_points + 2)[1:-1]]
    records: list[_Piece] = []
    for p_start, directions in search:
        starts = branch_neimark_sacker_starts(branch_at(p_start))
        if not starts:
            continue
        v0 = (p_start - p_low) / span
        for omega, exponent, q in starts:
            if any(_reached(r.trials, v0, omega / ev.omega_scale) for r in records):
                continue
            z = np.concatenate([q / ev.q_ref, [omega / ev.omega_scale, v0]])
            start = tracer.at_fixed(z.size - 1, v0, z, _unit(z.size - 2, z.size), exponent, 0.05)
            label = f"NS point at {omega / (2 * math.pi):.6g} Hz, {family.name} = {p_start:.6g} {family.unit}"
            if start is None or start.kind != "complex":
                records.append(_Piece([], False, [f"{label}: not converged on the augmented system"], [], [],
                                      (omega / ev.omega_scale, v0)))
                continue
            piece = _Piece([], True, [], [], [], (start.u, start.v))
            halves = []
            for direction in directions:
                pts, end, why, onset = tracer.trace(start, direction)
                halves.append(pts)
                piece.messages.append(f"{label}, {'down' if direction < 0 else 'up'}: {why}")
                piece.complete = piece.complete and end not in ("failed", "max_points")
                if onset is not None:
                    piece.onsets.append(ev.point(onset))
                if end == "pair" and len(pts) >= 2:
                    where = tracer.codimension_two(pts[-2], pts[-1])
                    if where is not None and 0.0 <= where[1] <= 1.0:
                        piece.ends.append(CurvePoint(ev.parameter(where[1]), ev.omega(where[0]),
                                                     ev.point(pts[-1]).response_amplitude, 0.0))
            piece.trials = halves[0] if len(halves) == 1 else halves[0][::-1] + halves[1][1:]
            records.append(piece)
        if records:
            break
    # a piece that stopped is dropped when a complete piece passed through its start (the same curve)
    kept = [r for r in records if r.complete or not any(
        o.complete and o is not r and _reached(o.trials, r.start[1], r.start[0]) for o in records)]
    dropped = len(records) - len(kept)
    if not any(r.trials for r in kept):
        text = "; ".join(m for r in records for m in r.messages)
        return BifurcationCurve("neimark-sacker", family.name, family.unit, (), None, rng, not records,
                                text or f"no Neimark-Sacker point on the branches at {family.name} = {p_low:g}, "
                                f"{p_high:g} {family.unit} and {search_points} values between", METHOD)
    pieces = [[ev.point(t) for t in r.trials] for r in kept if r.trials]
    onset = _onset(pieces, [o for r in kept for o in r.onsets], [e for r in kept for e in r.ends])
    notes = [f"{ev.evaluations} HB solves with Hill's exponents"]
    if tracer.kinks:
        notes.append(f"{tracer.kinks} kinks passed by a step at fixed p or Omega")
    if dropped:
        notes.append(f"{dropped} stopped piece(s) dropped: a complete piece passed through their start")
    message = "; ".join(m for r in kept for m in r.messages) + f" ({'; '.join(notes)})"
    return BifurcationCurve("neimark-sacker", family.name, family.unit, tuple(p for piece in pieces for p in piece),
                            onset, rng, all(r.complete for r in kept), message, METHOD,
                            tuple(len(p) for p in pieces))


@dataclass(eq=False)
class _Piece:
    """A followed piece: its points, whether both ends were reached, messages, onsets, codimension-2 ends, start (u, v)."""

    trials: list[_Trial]
    complete: bool
    messages: list[str]
    onsets: list[CurvePoint]
    ends: list[CurvePoint]
    start: tuple[float, float]


def _reached(piece: list[_Trial], v: float, u: float) -> bool:
    """A followed piece already passed through (u, v): a point there (the end solved at that
    parameter), or a step across the parameter v whose linear interpolation in u is there
    (a curve that turned in p and came back through a second start at the same p)."""
    if any(abs(t.v - v) <= 1e-9 and abs(t.u - u) <= 2e-3 for t in piece):
        return True
    for a, b in zip(piece, piece[1:]):
        if (a.v - v) * (b.v - v) < 0.0:
            at = a.u + (v - a.v) / (b.v - a.v) * (b.u - a.u)
            if abs(at - u) <= 2e-3:
                return True
    return False


def _onset(pieces: list[list[CurvePoint]], turning: list[CurvePoint], ends: list[CurvePoint]) -> CurvePoint | None:
    """The smallest p with a Neimark-Sacker point: a turning point, else a codimension-2 end below all points."""
    lowest = min(p.parameter for piece in pieces for p in piece)
    candidates = [t for t in turning if t.parameter <= lowest * (1.0 + 1e-9)]
    candidates += [e for e in ends if e.parameter <= lowest * (1.0 + 1e-9)]
    if candidates:
        return min(candidates, key=lambda c: c.parameter)
    return None
