"""Bifurcations of a frequency-response branch, from the Floquet exponents of its points.

A periodic solution changes stability when a Floquet multiplier ``mu = exp(lambda T)``
(``T = 2 pi / Omega``, exponents from Hill's method, :mod:`.stability`) leaves the unit
circle, i.e. an exponent's real part changes sign (Kuznetsov 2004, *Elements of applied
bifurcation theory*, ch. 4 and 7; Seydel 2010, ch. 7).  With the exponents folded into
the strip ``-Omega/2 < Im lambda <= Omega/2`` (:func:`.stability.fold_into_strip`) each
crossing exponent belongs to one of three classes:

* **real** (``Im lambda = 0``): a real multiplier through +1.  At a turning point of
  the path in Omega it is a **fold** (saddle-node); without one a **branch point**
  (a symmetry-breaking pitchfork or transcritical crossing of another branch);
* **half** (``|Im lambda| = Omega / 2``): a real multiplier through -1, a
  **period doubling**;
* **complex** (otherwise): a complex pair ``|mu| = 1``, ``arg mu = +-theta``, a
  **Neimark-Sacker** (torus) bifurcation; the new motion has the second frequency
  ``f_2 = theta / (2 pi T) = |Im lambda| / (2 pi)`` [Hz], in ``[0, f / 2]``
  (``secondary_frequency_hz``; ``f +- f_2`` and its combinations appear in the response).

Real exponents are exactly real in the companion eigenproblem (a real matrix), so the
classes are told apart with the tolerance ``CLASS_TOLERANCE Omega`` on ``Im``.

**Detection.**  Per point and class, ``n_c`` = the number of exponents of class c with
``Re lambda > tol Omega`` (``tol`` the stability tolerance).  A change of ``n_c``
between two neighbouring points, with the class holding as many exponents at both
(no collision of two real exponents into a complex pair in between), is a crossing of
class c.  Where exponents collide between the points (a complex pair becoming two
real ones, near a fold) and the total number of unstable exponents changes, the class
is told by parity: a real multiplier through +1 or -1 changes that number by one, a
complex pair by two.

**Location.**  The test function ``g(z) = Re lambda_c(z) / Omega - tol``, with
``lambda_c`` the ``(n_lo + 1)``-th largest real part of class c (``n_lo`` the smaller
of the two counts; for a pair both members share it), is zeroed *on the branch*:
regula falsi in arclength with every trial point corrected onto the path and its
exponents recomputed (:func:`.continuation.refine_on_path`), not interpolated between
the points.  Folds are the path's turning points (``t_Omega = 0``), located on the
branch by :func:`.continuation.refine_turning_point`; their multiplier is evaluated
there.  When a trial correction fails the location falls back to linear interpolation
of g in arclength (``located = "interpolated"``).

**Critical motion.**  The Hill eigenvector of the critical exponent (its most centred
copy, :func:`.stability.critical_eigenvector`), ``V`` (2H + 1, R), gives the share of
each coordinate ``sum_h |V_hj|^2 / sum |V|^2``.  For a modally reduced system the
coordinates are the reduced system's mass-normalised modes, named by the caller
(``coordinate_labels``, e.g. ``lateral 475.6 Hz``); shares of equal names add up (the
x and y modes of a pair), and ``critical_motion`` lists the names holding at least
``MOTION_SHARE`` of it, largest first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from .continuation import ExtendedFunction, PathPoint, refine_on_path
from .newton import NewtonOptions
from .stability import fold_into_strip

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: ``|Im lambda| <= CLASS_TOLERANCE Omega``: real; ``|Im lambda| >= (1/2 - CLASS_TOLERANCE) Omega``: half.
#: 1e-4 (a multiplier angle within 1e-4 of a turn of 0 or pi): the axisymmetric screw's
#: doubled x/y pairs cross -1 together and Hill's round-off splits them into a complex
#: pair 3e-6 of a turn from -1 (seen on the 55 deg / 7500 N design), a period doubling,
#: not a Neimark-Sacker point; the same threshold as the hbm sweep job's interval.
CLASS_TOLERANCE = 1e-4
#: Names holding at least this share of the critical eigenvector are listed in ``critical_motion``.
MOTION_SHARE = 0.1
#: Regula-falsi steps per located bifurcation and their tolerance on ``g`` (a fraction of Omega).
LOCATE_STEPS = 10
LOCATE_TOLERANCE = 1e-7

BIFURCATION_TYPES = ("fold", "branch-point", "period-doubling", "neimark-sacker")
_CLASSES = ("real", "half", "complex")


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation of a branch.

    Attributes
    ----------
    type : str
        ``"fold"``, ``"branch-point"``, ``"period-doubling"`` or ``"neimark-sacker"``.
    omega_rad_s : float
    response_amplitude : float
        First-harmonic amplitude at the output row there [m].
    arclength : float
        Position on the path (scaled arclength).
    segment : int
        Between points ``segment`` and ``segment + 1``.
    exponents : tuple of complex
        The critical Floquet exponent(s) at the located point [1/s], folded into the
        strip ``|Im| <= Omega / 2`` (one for a fold, branch point or period doubling,
        the pair for a Neimark-Sacker point).
    direction : str
        ``"gains"`` or ``"loses"``: along the path the solution gains (or loses) the
        unstable multiplier(s); ``""`` when not known (a fold without computed stability).
    located : str
        ``"on the branch"`` (test function zeroed on the path), ``"turning point"``
        (a fold), or ``"interpolated"`` (fallback).
    critical_modes : tuple of (str, float)
        Names and shares of the critical eigenvector (module docstring), largest first.
    """

    type: str
    omega_rad_s: float
    response_amplitude: float
    arclength: float
    segment: int
    exponents: tuple[complex, ...]
    direction: str
    located: str
    critical_modes: tuple[tuple[str, float], ...] = ()

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)

    @property
    def multipliers(self) -> tuple[complex, ...]:
        """``exp(lambda T)`` of the critical exponent(s)."""
        period = 2.0 * math.pi / self.omega_rad_s
        return tuple(complex(np.exp(e * period)) for e in self.exponents)

    @property
    def secondary_frequency_hz(self) -> float | None:
        """Neimark-Sacker: ``|arg mu| / (2 pi T) = |Im lambda| / (2 pi)`` [Hz] in ``[0, f / 2]``; else None."""
        if self.type != "neimark-sacker" or not self.exponents:
            return None
        return max(abs(complex(e).imag) for e in self.exponents) / (2.0 * math.pi)

    @property
    def critical_motion(self) -> str:
        """The names holding at least ``MOTION_SHARE`` of the critical eigenvector, e.g.
        ``"lateral 475.6 Hz (58 %) + bending (2 nodes) 969.9 Hz (40 %)"`` ("" if unknown)."""
        named = [(name, share) for name, share in self.critical_modes if share >= MOTION_SHARE] or list(
            self.critical_modes[:1])
        return " + ".join(f"{name} ({100.0 * share:.0f} %)" for name, share in named)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (SI): ``multipliers`` as ``[re, im]`` pairs, plus their modulus and angle [deg]."""
        mults = self.multipliers
        return {
            "type": self.type,
            "frequency_hz": self.frequency_hz,
            "response_amplitude_m": self.response_amplitude,
            "multipliers": [[m.real, m.imag] for m in mults],
            "multiplier_modulus": [abs(m) for m in mults],
            "multiplier_angle_deg": [math.degrees(math.atan2(m.imag, m.real)) for m in mults],
            "exponents_per_s": [[complex(e).real, complex(e).imag] for e in self.exponents],
            "secondary_frequency_hz": self.secondary_frequency_hz,
            "critical_motion": self.critical_motion,
            "critical_modes": [{"name": n, "share": s} for n, s in self.critical_modes],
            "direction": self.direction,
            "located": self.located,
            "arclength": self.arclength,
            "segment": self.segment,
        }


@dataclass(frozen=True, eq=False)
class BranchProbe:
    """What locating needs on the path, in the continuation's scaled unknowns z.

    Attributes
    ----------
    fun : ExtendedFunction
        The scaled residual of the continuation.
    newton : NewtonOptions
        The corrector's options.
    omega : callable
        ``omega(z)`` [rad/s].
    amplitude : callable
        ``amplitude(z)``: first-harmonic response at the output row [m].
    exponents : callable
        ``exponents(z)``: the selected Floquet exponents [1/s] (2R,).
    eigenvector : callable
        ``eigenvector(z, exponent)``: the Hill eigenvector, (2H + 1, R).
    """

    fun: ExtendedFunction
    newton: NewtonOptions
    omega: Callable[[FloatArray], float]
    amplitude: Callable[[FloatArray], float]
    exponents: Callable[[FloatArray], ComplexArray]
    eigenvector: Callable[[FloatArray, complex], ComplexArray]


def exponent_class(exponents: ComplexArray, omega_rad_s: float) -> NDArray[np.str_]:
    """``"real"``, ``"half"`` or ``"complex"`` for each exponent (module docstring)."""
    im = np.abs(fold_into_strip(np.asarray(exponents), omega_rad_s).imag)
    out = np.full(im.shape, "complex", dtype="<U7")
    out[im <= CLASS_TOLERANCE * omega_rad_s] = "real"
    out[im >= (0.5 - CLASS_TOLERANCE) * omega_rad_s] = "half"
    return out


def _class_reals(exponents: ComplexArray, omega_rad_s: float, kind: str) -> FloatArray:
    """Real parts of class ``kind``, descending."""
    cls = exponent_class(exponents, omega_rad_s)
    return np.sort(np.asarray(exponents).real[cls == kind])[::-1]


def unstable_counts(exponents: ComplexArray, omega_rad_s: float, tolerance: float) -> dict[str, int]:
    """Per class the number of exponents with ``Re > tolerance Omega``."""
    return {c: int(np.count_nonzero(_class_reals(exponents, omega_rad_s, c) > tolerance * omega_rad_s))
            for c in _CLASSES}


def mode_shares(vector: ComplexArray, labels: Sequence[str]) -> tuple[tuple[str, float], ...]:
    """``sum_h |V_hj|^2`` per coordinate, summed over equal labels, normalised, largest first."""
    v = np.asarray(vector).reshape(-1, len(labels))
    energy = np.sum(np.abs(v) ** 2, axis=0)
    total = float(energy.sum())
    grouped: dict[str, float] = {}
    for name, e in zip(labels, energy):
        grouped[name] = grouped.get(name, 0.0) + float(e) / (total if total > 0.0 else 1.0)
    return tuple(sorted(grouped.items(), key=lambda kv: -kv[1]))


def _type_of(kind: str, segment: int, fold_segments: Sequence[int]) -> str:
    if kind == "real":
        return "fold" if any(abs(segment - j) <= 1 for j in fold_segments) else "branch-point"
    return "period-doubling" if kind == "half" else "neimark-sacker"


def _critical(exponents: ComplexArray, omega_rad_s: float, kind: str, rank: int) -> tuple[complex, ...]:
    """The exponent(s) of class ``kind`` at real-part rank ``rank`` (the pair for a complex one)."""
    cls = exponent_class(exponents, omega_rad_s)
    members = fold_into_strip(np.asarray(exponents)[cls == kind], omega_rad_s)
    if members.size == 0:
        return ()
    members = members[np.argsort(-members.real, kind="stable")]
    rank = min(rank, members.size - 1)
    if kind != "complex":
        return (complex(members[rank]),)
    lead = members[rank]
    partner = members[np.argmin(np.abs(members - np.conj(lead)))]
    pair = sorted((complex(lead), complex(partner)), key=lambda e: -e.imag)
    return tuple(pair)


def locate_bifurcations(points: Sequence[PathPoint], exponents: ComplexArray, omega: FloatArray,
                        response: FloatArray, tolerance: float, folds: Sequence[tuple[Any, FloatArray | None]],
                        probe: BranchProbe | None, coordinate_labels: Sequence[str] | None = None,
                        refine: bool = True) -> tuple[Bifurcation, ...]:
    """Every bifurcation of a branch (module docstring), in path order.

    Parameters
    ----------
    points : sequence of PathPoint
        The branch's points (scaled z, tangent, arclength).
    exponents : ndarray of complex, shape (n, 2R)
        Selected Floquet exponents per point.
    omega, response : ndarray, shape (n,)
        Omega [rad/s] and the first-harmonic response [m] per point.
    tolerance : float
        Stability threshold relative to Omega (``Re lambda > tolerance Omega`` is unstable).
    folds : sequence of (BranchEvent, z or None)
        The path's turning points (:class:`.branch.BranchEvent` of kind ``"fold"``) and,
        where located on the branch, their scaled unknowns.
    probe : BranchProbe or None
        Needed to locate on the branch and for the critical motion (None: interpolate,
        no critical motion).
    coordinate_labels : sequence of str, optional
        Name of every coordinate (default ``"coordinate j"``).
    refine : bool
        Locate on the branch (else interpolate linearly in arclength).
    """
    n = len(points)
    r2 = exponents.shape[1] if exponents.ndim == 2 else 0
    if n == 0 or r2 == 0:
        return ()
    labels = list(coordinate_labels) if coordinate_labels is not None else [f"coordinate {j}" for j in range(r2 // 2)]
    arclength = np.array([p.arclength for p in points])
    counts = [unstable_counts(exponents[i], float(omega[i]), tolerance) for i in range(n)]
    sizes = [{c: int(np.count_nonzero(exponent_class(exponents[i], float(omega[i])) == c)) for c in _CLASSES}
             for i in range(n)]
    fold_segments = [event.segment for event, _ in folds]
    found: list[Bifurcation] = []
    for i in range(n - 1):
        crossings = [c for c in _CLASSES if counts[i][c] != counts[i + 1][c] and sizes[i][c] == sizes[i + 1][c]]
        total0, total1 = sum(counts[i].values()), sum(counts[i + 1].values())
        if not crossings and total0 != total1:  # exponents collided between the points: tell by parity
            if (total1 - total0) % 2:
                crossings = ["half" if counts[i]["half"] != counts[i + 1]["half"] else "real"]
            else:
                crossings = ["complex"]
        for kind in crossings:
            rank = min(counts[i][kind], counts[i + 1][kind])
            btype = _type_of(kind, i, fold_segments)
            if btype == "fold":
                continue  # the turning points below
            direction = "gains" if counts[i + 1][kind] > counts[i][kind] else "loses"
            found.append(_locate_crossing(points, i, kind, rank, btype, direction, exponents, omega, response,
                                          arclength, tolerance, probe, labels, refine))
    for event, z in folds:
        found.append(_fold(event, z, points, exponents, omega, tolerance, probe, labels, counts))
    return tuple(sorted(found, key=lambda b: b.arclength))


def _test_value(exponents: ComplexArray, omega_rad_s: float, kind: str, rank: int, tolerance: float) -> float:
    reals = _class_reals(exponents, omega_rad_s, kind)
    if reals.size == 0:
        reals = np.sort(np.asarray(exponents).real)[::-1]
    return float(reals[min(rank, reals.size - 1)]) / omega_rad_s - tolerance


def _locate_crossing(points: Sequence[PathPoint], i: int, kind: str, rank: int, btype: str, direction: str,
                     exponents: ComplexArray, omega: FloatArray, response: FloatArray, arclength: FloatArray,
                     tolerance: float, probe: BranchProbe | None, labels: Sequence[str],
                     refine: bool) -> Bifurcation:
    g0 = _test_value(exponents[i], float(omega[i]), kind, rank, tolerance)
    g1 = _test_value(exponents[i + 1], float(omega[i + 1]), kind, rank, tolerance)
    located = None
    if refine and probe is not None and g0 * g1 < 0.0:
        def indicator(z: FloatArray, _t: FloatArray) -> float:
            return _test_value(probe.exponents(z), probe.omega(z), kind, rank, tolerance)

        located = refine_on_path(probe.fun, points[i], points[i + 1], indicator, probe.newton,
                                 max_steps=LOCATE_STEPS, tolerance=LOCATE_TOLERANCE)
    if located is not None and probe is not None:
        z, s = located
        w_rad = probe.omega(z)
        lam = probe.exponents(z)
        critical = _critical(lam, w_rad, kind, rank)
        modes = _modes(probe, z, critical, labels)
        return Bifurcation(btype, w_rad, probe.amplitude(z), s, i, critical, direction, "on the branch", modes)
    w = g0 / (g0 - g1) if g0 != g1 else 0.5
    w = min(max(w, 0.0), 1.0)
    near = i if abs(g0) <= abs(g1) else i + 1
    critical = _critical(exponents[near], float(omega[near]), kind, rank)
    modes = _modes(probe, points[near].z, critical, labels) if probe is not None else ()
    return Bifurcation(btype, float(omega[i] + w * (omega[i + 1] - omega[i])),
                       float(response[i] + w * (response[i + 1] - response[i])),
                       float(arclength[i] + w * (arclength[i + 1] - arclength[i])), i, critical, direction,
                       "interpolated", modes)


def _fold(event: Any, z: FloatArray | None, points: Sequence[PathPoint], exponents: ComplexArray,
          omega: FloatArray, tolerance: float, probe: BranchProbe | None, labels: Sequence[str],
          counts: Sequence[dict[str, int]]) -> Bifurcation:
    i = int(event.segment)
    located = "turning point" if event.detail == "located on the branch" else "interpolated"
    direction = ""
    for a, b in ((i, i + 1), (i - 1, i), (i + 1, i + 2)):
        if 0 <= a and b < len(counts) and counts[a]["real"] != counts[b]["real"]:
            direction = "gains" if counts[b]["real"] > counts[a]["real"] else "loses"
            break
    if z is not None and probe is not None:
        lam = probe.exponents(z)
        w_rad = probe.omega(z)
        reals = fold_into_strip(lam, w_rad)
        reals = reals[exponent_class(lam, w_rad) == "real"]
        if reals.size:
            critical = (complex(reals[np.argmin(np.abs(reals.real))]),)
            return Bifurcation("fold", event.omega_rad_s, event.response_amplitude, event.arclength, i, critical,
                               direction, located, _modes(probe, z, critical, labels))
    near = i if i + 1 >= len(points) or abs(points[i].tangent[-1]) <= abs(points[i + 1].tangent[-1]) else i + 1
    lam = exponents[near]
    cls = exponent_class(lam, float(omega[near]))
    reals = lam[cls == "real"]
    critical = (complex(reals[np.argmin(np.abs(reals.real))]),) if reals.size else ()
    return Bifurcation("fold", event.omega_rad_s, event.response_amplitude, event.arclength, i, critical,
                       direction, located, ())


def folds_only(folds: Sequence[Any]) -> tuple[Bifurcation, ...]:
    """The turning points as fold bifurcations without multipliers (stability not computed)."""
    return tuple(Bifurcation("fold", e.omega_rad_s, e.response_amplitude, e.arclength, e.segment, (), "",
                             "turning point" if e.detail == "located on the branch" else "interpolated")
                 for e in folds)


def _modes(probe: BranchProbe | None, z: FloatArray, critical: tuple[complex, ...],
           labels: Sequence[str]) -> tuple[tuple[str, float], ...]:
    if probe is None or not critical:
        return ()
    try:
        vector = probe.eigenvector(z, critical[0])
    except (np.linalg.LinAlgError, ValueError):
        return ()
    return mode_shares(vector, labels)
