"""Result types of a continuation run and the post-processing that locates events on them.

Event locations are interpolated along the arclength s of the path:

* **peak**: the largest response amplitude, refined by the vertex of the parabola
  through the three points around the maximum (Omega from the same parabola in s);
* **sign changes** (stability changes: of ``max Re lambda``; contact-loss onset: of
  the smallest approach ``min_t,c delta``): linear interpolation of the quantity in s
  between the two points that bracket the change, Omega and the amplitude linear in s.

Folds are located on the branch itself (:func:`.continuation.refine_turning_point`),
and so are the bifurcations (:mod:`.bifurcations`).

**Peaks and contact loss on stable states.**  With stability computed, ``peak`` is
the largest *stable* response (:func:`stable_peak`: the largest stable point, the
located peak where it lies between stable points, or a stability boundary -- a
located bifurcation next to a stable point -- when the response is larger there),
``unstable_peak`` the largest unstable one; ``contact_open_intervals_rad_s`` the
frequency intervals over which a stable state has an open contact
(:func:`contact_open_intervals`), and ``contact_loss_onset`` the first point along the
path where a contact opens, stable or not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from .bifurcations import Bifurcation

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class BranchEvent:
    """A located event on a branch.

    Attributes
    ----------
    kind : str
        ``"fold"``, ``"stability change"``, ``"peak"`` or ``"contact-loss onset"``.
    omega_rad_s : float
    response_amplitude : float
        First-harmonic amplitude at the output row there.
    arclength : float
        Position on the path (scaled arclength).
    segment : int
        The event lies between points ``segment`` and ``segment + 1`` (the point itself
        for a peak at an end).
    detail : str
        E.g. ``"stable -> unstable"``.
    """

    kind: str
    omega_rad_s: float
    response_amplitude: float
    arclength: float
    segment: int
    detail: str = ""

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2.0 * math.pi)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "omega_rad_s": self.omega_rad_s,
            "frequency_hz": self.frequency_hz,
            "response_amplitude": self.response_amplitude,
            "arclength": self.arclength,
            "segment": self.segment,
            "detail": self.detail,
        }


def closed_samples_min(approach_m: FloatArray) -> int:
    """Fewest samples with ``delta > 0`` among contacts open during part of the period (N_t if none)."""
    closed = np.count_nonzero(approach_m > 0.0, axis=0)
    partial = (closed > 0) & (closed < approach_m.shape[0])
    return int(closed[partial].min()) if np.any(partial) else int(approach_m.shape[0])


def locate_peak(arclength: FloatArray, omega: FloatArray, amplitude: FloatArray) -> BranchEvent | None:
    """Largest amplitude, refined by a parabola in s through the three points around it."""
    if amplitude.size == 0:
        return None
    i = int(np.argmax(amplitude))
    if 0 < i < amplitude.size - 1:
        s = arclength[i - 1 : i + 2] - arclength[i]
        a = np.polyfit(s, amplitude[i - 1 : i + 2], 2)
        if a[0] < 0.0:
            s_peak = -a[1] / (2.0 * a[0])
            if s[0] <= s_peak <= s[2]:
                w = np.polyfit(s, omega[i - 1 : i + 2], 2)
                return BranchEvent("peak", float(np.polyval(w, s_peak)), float(np.polyval(a, s_peak)),
                                   float(arclength[i] + s_peak), i if s_peak >= 0 else i - 1)
    return BranchEvent("peak", float(omega[i]), float(amplitude[i]), float(arclength[i]), i)


def locate_sign_changes(kind: str, arclength: FloatArray, omega: FloatArray, amplitude: FloatArray,
                        value: FloatArray, labels: tuple[str, str] = ("negative", "positive")) -> tuple[BranchEvent, ...]:
    """Zero crossings of ``value`` between consecutive points (linear interpolation in s).

    ``labels`` name the sides ``value < 0`` and ``value >= 0`` in the event's detail.
    """
    events = []
    sign = value >= 0.0
    for i in np.flatnonzero(sign[:-1] != sign[1:]):
        v0, v1 = float(value[i]), float(value[i + 1])
        w = v0 / (v0 - v1) if v0 != v1 else 0.5
        w = min(max(w, 0.0), 1.0)
        detail = f"{labels[int(sign[i])]} -> {labels[int(sign[i + 1])]}"
        events.append(BranchEvent(
            kind,
            float(omega[i] + w * (omega[i + 1] - omega[i])),
            float(amplitude[i] + w * (amplitude[i + 1] - amplitude[i])),
            float(arclength[i] + w * (arclength[i + 1] - arclength[i])),
            int(i),
            detail,
        ))
    return tuple(events)


def contact_loss_onset(arclength: FloatArray, omega: FloatArray, amplitude: FloatArray,
                       min_approach_m: FloatArray) -> BranchEvent | None:
    """First point along the path where some contact opens (``min delta < 0``), interpolated.

    The smallest sampled approach is interpolated linearly in s between the last closed
    and the first open point.  At the first point of the path already open: the
    event is that point.  None if no contact ever opens.
    """
    open_points = np.flatnonzero(min_approach_m < 0.0)
    if open_points.size == 0:
        return None
    i = int(open_points[0])
    if i == 0:
        return BranchEvent("contact-loss onset", float(omega[0]), float(amplitude[0]), float(arclength[0]), 0,
                           "open at the first point")
    (event,) = locate_sign_changes("contact-loss onset", arclength[i - 1 : i + 1], omega[i - 1 : i + 1],
                                   amplitude[i - 1 : i + 1], min_approach_m[i - 1 : i + 1], ("open", "closed"))
    return BranchEvent(event.kind, event.omega_rad_s, event.response_amplitude, event.arclength, i - 1, "closed -> open")


def _interpolated(event: BranchEvent, kind: str, detail: str) -> BranchEvent:
    return BranchEvent(kind, event.omega_rad_s, event.response_amplitude, event.arclength, event.segment, detail)


def stable_peak(arclength: FloatArray, omega: FloatArray, amplitude: FloatArray, stable: NDArray[np.bool_],
                located_peak: BranchEvent | None, boundaries: Sequence[Bifurcation] = (),
                want_stable: bool = True) -> BranchEvent | None:
    """Largest response over the stable (``want_stable``) or the unstable points.

    Candidates: the largest point of that stability; ``located_peak`` (the branch's
    located maximum) when both points of its segment have that stability, else a
    parabola through the largest point and its two neighbours when they have it; and
    for the stable set, the located bifurcations whose segment joins a stable point (the
    boundary of the stable set, marginally stable).  The unstable set does not take
    the boundary: a boundary belongs to the stable peak, so ``unstable_peak`` never
    repeats ``peak`` when the largest response sits on the boundary.  None if no point
    has that stability.
    """
    mask = np.asarray(stable, dtype=bool) if want_stable else ~np.asarray(stable, dtype=bool)
    if not np.any(mask):
        return None
    name = "stable" if want_stable else "unstable"
    n = amplitude.size
    candidates: list[BranchEvent] = []
    idx = np.flatnonzero(mask)
    i = int(idx[np.argmax(amplitude[idx])])
    candidates.append(BranchEvent("peak", float(omega[i]), float(amplitude[i]), float(arclength[i]), i,
                                  f"largest {name} point"))
    located = located_peak is not None and 0 <= located_peak.segment < n and bool(
        mask[located_peak.segment] and mask[min(located_peak.segment + 1, n - 1)])
    if located:
        assert located_peak is not None
        candidates.append(_interpolated(located_peak, "peak", f"{name}, located on the branch"))
    elif 0 < i < n - 1 and mask[i - 1] and mask[i + 1]:  # the parabola only where no located maximum is valid
        fitted = locate_peak(arclength[i - 1 : i + 2], omega[i - 1 : i + 2], amplitude[i - 1 : i + 2])
        if fitted is not None:
            candidates.append(BranchEvent("peak", fitted.omega_rad_s, fitted.response_amplitude, fitted.arclength,
                                          i - 1 + fitted.segment, f"{name}, parabola"))
    for b in (boundaries if want_stable else ()):
        j = b.segment
        if 0 <= j < n - 1 and (mask[j] or mask[j + 1]) and mask[j] != mask[j + 1]:
            candidates.append(BranchEvent("peak", b.omega_rad_s, b.response_amplitude, b.arclength, j,
                                          f"{name}, at the {b.type} boundary"))
    return max(candidates, key=lambda e: e.response_amplitude)


def contact_open_intervals(arclength: FloatArray, omega: FloatArray, min_approach_m: FloatArray,
                           stable: NDArray[np.bool_], boundaries: Sequence[Bifurcation] = ()
                           ) -> tuple[tuple[float, float], ...]:
    """Omega intervals ``(low, high)`` [rad/s] where a *stable* state has an open contact.

    Per segment between two points: the stable part (the whole segment if both ends are
    stable; from the stable end to the located bifurcation in the segment, or just the
    stable end, if one is) intersected with the open part (``min delta < 0``; its end
    interpolated linearly in s like :func:`contact_loss_onset`), mapped to Omega linearly
    in s.  An isolated stable open point is a zero-width interval.  Overlapping intervals
    (several stable parts over the same frequencies) are merged; sorted by frequency.
    """
    n = omega.size
    stable = np.asarray(stable, dtype=bool)
    is_open = min_approach_m < 0.0
    pieces: list[tuple[float, float]] = []
    for i in range(n):
        if stable[i] and is_open[i]:
            pieces.append((float(omega[i]), float(omega[i])))
    for i in range(n - 1):
        if not (stable[i] or stable[i + 1]) or not (is_open[i] or is_open[i + 1]):
            continue
        ds = float(arclength[i + 1] - arclength[i])
        if stable[i] and stable[i + 1]:
            s_lo, s_hi = 0.0, 1.0
        else:
            inside = [b for b in boundaries if b.segment == i]
            w = min(max((inside[0].arclength - arclength[i]) / ds, 0.0), 1.0) if inside and ds > 0.0 else (
                0.0 if stable[i] else 1.0)
            s_lo, s_hi = (0.0, w) if stable[i] else (w, 1.0)
        if is_open[i] and is_open[i + 1]:
            o_lo, o_hi = 0.0, 1.0
        else:
            d0, d1 = float(min_approach_m[i]), float(min_approach_m[i + 1])
            w = min(max(d0 / (d0 - d1), 0.0), 1.0) if d0 != d1 else 0.5
            o_lo, o_hi = (0.0, w) if is_open[i] else (w, 1.0)
        lo, hi = max(s_lo, o_lo), min(s_hi, o_hi)
        if lo <= hi:
            a = float(omega[i] + lo * (omega[i + 1] - omega[i]))
            b = float(omega[i] + hi * (omega[i + 1] - omega[i]))
            pieces.append((min(a, b), max(a, b)))
    pieces.sort()
    merged: list[list[float]] = []
    for lo, hi in pieces:
        if merged and lo <= merged[-1][1] * (1.0 + 1e-12):
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return tuple((lo, hi) for lo, hi in merged)


@dataclass(frozen=True, eq=False)
class Branch:
    """A frequency-response branch from :func:`.frequency_response.frequency_response`.

    Attributes (arrays have one entry per point, in path order)
    ----------
    omega_rad_s : ndarray, shape (n,)
        Excitation frequency Omega [rad/s].
    coefficients : ndarray, shape (n, R (2H + 1))
        Q per point [m] (``Qmat = coefficients[i].reshape(2H + 1, R)``, :mod:`.fourier`).
    response_amplitude : ndarray, shape (n,)
        First-harmonic amplitude of ``y = c_out . q``.
    response_mean : ndarray, shape (n,)
        0th harmonic of y.
    open_fraction : ndarray, shape (n,)
        Fraction of contacts with ``delta < 0`` at some time sample.
    min_approach_m : ndarray, shape (n,)
        Smallest sampled approach over the period and all contacts [m].
    closed_samples_min : ndarray of int, shape (n,)
        Resolution of contact loss: over the contacts that open during part of the
        period, the fewest samples with ``delta > 0`` (N_t when none opens).  Below
        about 8 the closed phase is poorly resolved; raise ``time_samples``.
    max_floquet_real : ndarray, shape (n,)
        ``max Re lambda`` [1/s] (NaN where stability was not computed).
    stable : ndarray of bool, shape (n,)
        Hill stability (all False if not computed: see ``stability_computed``).
    floquet_exponents : ndarray of complex, shape (n, 2R) or None
    arclength : ndarray, shape (n,)
        Scaled arclength.
    newton_iterations : ndarray of int, shape (n,)
    residual_norm : ndarray, shape (n,)
        Scaled residual of the corrector at each point.
    folds, stability_changes : tuple of BranchEvent
    peak : BranchEvent or None
        With stability computed the largest *stable* response (:func:`stable_peak`),
        else the largest response.
    contact_loss_onset : BranchEvent or None
        Where the open fraction first becomes non-zero along the path (on a stable or
        an unstable state: not a frequency above which contacts stay open).
    completed : bool
        The band was covered (False: see ``message`` and ``stop_omega_rad_s``).
    message : str
    stop_omega_rad_s : float or None
        Omega of the last point when the run did not complete.
    force_amplitude_n : float
    band_rad_s : tuple of float
    harmonics, time_samples : int
    direction : str
    stability_computed : bool
    bifurcations : tuple of Bifurcation
        Folds, branch points, period doublings and Neimark-Sacker points located on the
        branch (:mod:`.bifurcations`), in path order; only folds (no multipliers) when
        stability was not computed.
    unstable_peak : BranchEvent or None
        The largest unstable response (None if no point is unstable or stability was
        not computed).
    contact_open_intervals_rad_s : tuple of (float, float)
        Omega intervals [rad/s] over which a stable state has an open contact
        (:func:`contact_open_intervals`; all points count when stability was not computed).
    """

    omega_rad_s: FloatArray
    coefficients: FloatArray
    response_amplitude: FloatArray
    response_mean: FloatArray
    open_fraction: FloatArray
    min_approach_m: FloatArray
    closed_samples_min: NDArray[np.int64]
    max_floquet_real: FloatArray
    stable: NDArray[np.bool_]
    floquet_exponents: NDArray[np.complex128] | None
    arclength: FloatArray
    newton_iterations: NDArray[np.int64]
    residual_norm: FloatArray
    folds: tuple[BranchEvent, ...]
    stability_changes: tuple[BranchEvent, ...]
    peak: BranchEvent | None
    contact_loss_onset: BranchEvent | None
    completed: bool
    message: str
    stop_omega_rad_s: float | None
    force_amplitude_n: float
    band_rad_s: tuple[float, float]
    harmonics: int
    time_samples: int
    direction: str
    stability_computed: bool
    bifurcations: tuple[Bifurcation, ...] = ()
    unstable_peak: BranchEvent | None = None
    contact_open_intervals_rad_s: tuple[tuple[float, float], ...] = ()

    @property
    def point_count(self) -> int:
        return int(self.omega_rad_s.size)

    @property
    def frequency_hz(self) -> FloatArray:
        return self.omega_rad_s / (2.0 * math.pi)

    @property
    def contact_loss_onset_rad_s(self) -> float | None:
        """Omega where contacts first open along the path (None if never)."""
        return None if self.contact_loss_onset is None else self.contact_loss_onset.omega_rad_s

    def coefficient_matrix(self, index: int) -> FloatArray:
        """``Qmat`` (2H + 1, R) of point ``index``."""
        return self.coefficients[index].reshape(2 * self.harmonics + 1, -1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (per-point arrays as lists, Q left out)."""
        return {
            "completed": self.completed,
            "message": self.message,
            "stop_omega_rad_s": self.stop_omega_rad_s,
            "force_amplitude_n": self.force_amplitude_n,
            "band_rad_s": list(self.band_rad_s),
            "harmonics": self.harmonics,
            "time_samples": self.time_samples,
            "direction": self.direction,
            "omega_rad_s": self.omega_rad_s.tolist(),
            "response_amplitude": self.response_amplitude.tolist(),
            "open_fraction": self.open_fraction.tolist(),
            "closed_samples_min": self.closed_samples_min.tolist(),
            "stable": self.stable.tolist() if self.stability_computed else None,
            "max_floquet_real": self.max_floquet_real.tolist() if self.stability_computed else None,
            "folds": [e.to_dict() for e in self.folds],
            "stability_changes": [e.to_dict() for e in self.stability_changes],
            "peak": None if self.peak is None else self.peak.to_dict(),
            "unstable_peak": None if self.unstable_peak is None else self.unstable_peak.to_dict(),
            "bifurcations": [b.to_dict() for b in self.bifurcations],
            "contact_open_intervals_hz": [[lo / (2.0 * math.pi), hi / (2.0 * math.pi)]
                                          for lo, hi in self.contact_open_intervals_rad_s],
            "contact_loss_onset_along_path": (None if self.contact_loss_onset is None
                                              else self.contact_loss_onset.to_dict()),
            "contact_loss_onset": None if self.contact_loss_onset is None else self.contact_loss_onset.to_dict(),
        }
