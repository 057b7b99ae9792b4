"""Folds and Neimark-Sacker points of the PRSA's forced response tracked in force or preload
(``prsa hbm --track folds|neimark-sacker --over amplitude|preload``).

Per analysed mode (the modes, bands, force point and sensor of ``prsa hbm``,
:mod:`comparisons.hbm.solve`), on the same reduced contact system:

* ``--over amplitude``: p is the force amplitude A [N];
* ``--over preload``: p is the total axial preload [N] at the fixed force amplitude
  (the mode's top default amplitude, or the one ``--amplitudes`` value).  The system at
  preload p keeps the reduction basis, structure and contact kinematics of the
  design's preload and scales every contact's preload force by ``p / p_design``
  (the preload shares of :mod:`mbs_models.contacts` are linear in the total
  preload), with the approach ``delta0`` at which each contact carries it, the dead
  preload ``G^T F0`` and the contact damper ``c`` proportional to the contact's
  tangent stiffness (the preset's rule ``c = 2 zeta_c k_t / omega_ref``).  The modes
  move with the preload: a range whose end moves the analysed mode out of its band
  is refused.

``folds``: the fold curve by continuation of the fold point
(:func:`mbs_models.steady_state.tracking.fold_curve`), the cusp where it turns in p.
``neimark-sacker``: the Neimark-Sacker curve by continuation of the Neimark-Sacker point
(:func:`mbs_models.steady_state.ns_tracking.neimark_sacker_curve`) from the points located on the
branch at an end of the range (else on ``--points`` branches inside it), the onset where it
turns in p or ends at a codimension-2 point.  The repeated-branch method
(:func:`mbs_models.steady_state.tracking.neimark_sacker_points`) stays as the check.
See docs/harmonic_balance.md, "Bifurcations in two parameters".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np

from mbs_models.contact_system import contact_system, preload_approach_m, reduce_contact_system
from mbs_models.linear import build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.steady_state import ContactSystem
from mbs_models.steady_state.ns_tracking import neimark_sacker_curve
from mbs_models.steady_state.system import linear_modes
from mbs_models.steady_state.tracking import BifurcationCurve, ParameterFamily, amplitude_family, fold_curve

from comparisons.frf.spec import AMPLITUDE_CEILING_FACTOR, BandPlan, model_options, plan_run
from comparisons.hbm.solve import HBMSpec, sensor_rows
from comparisons.output.tables import fixed, number

TrackKind = Literal["folds", "neimark-sacker"]
TrackOver = Literal["amplitude", "preload"]
TRACK_KINDS = ("folds", "neimark-sacker")
TRACK_OVER = ("amplitude", "preload")
#: Default amplitude range: these fractions of the mode's top default amplitude.
AMPLITUDE_RANGE_FRACTIONS = (0.2, 1.0)
#: Default preload range: these fractions of the design's preload.
PRELOAD_RANGE_FRACTIONS = (0.5, 1.5)
#: Default number of branches inside the range searched for a start of a Neimark-Sacker track
#: when neither end of the range has a Neimark-Sacker point (``--points``).
DEFAULT_NS_POINTS = 5


@dataclass(frozen=True)
class TrackSpec:
    """What a ``prsa hbm --track`` run does (force and preload in N)."""

    kind: TrackKind = "folds"
    over: TrackOver = "amplitude"
    range_n: tuple[float, float] | None = None
    points: int = DEFAULT_NS_POINTS

    def __post_init__(self) -> None:
        if self.kind not in TRACK_KINDS:
            raise ValueError(f"track = {self.kind!r} is not allowed; allowed {', '.join(TRACK_KINDS)}")
        if self.over not in TRACK_OVER:
            raise ValueError(f"over = {self.over!r} is not allowed; allowed {', '.join(TRACK_OVER)}")
        if self.range_n is not None:
            low, high = (float(x) for x in self.range_n)
            if not (0.0 < low < high and math.isfinite(high)):
                raise ValueError(f"range {self.range_n!r} is out of range; allowed 0 < LOW < HIGH N")
        if not (2 <= int(self.points) <= 50):
            raise ValueError(f"points = {self.points} is out of range; allowed [2, 50]")


def preloaded_system(system: ContactSystem, factor: float) -> ContactSystem:
    """``system`` with every contact's preload force times ``factor`` (module docstring).

    ``system.law`` is a :class:`contact_laws.ContactLawSet`; the result is in balance at
    ``q = 0`` as the original (``f_static = G^T F0``).
    """
    law = system.law
    scaled = replace(law, preload_n=factor * law.preload_n)  # type: ignore[type-var]
    delta0 = preload_approach_m(scaled)
    _, k_old, _ = law.evaluate(system.approach0_m, np.zeros(law.count))  # type: ignore[attr-defined]
    _, k_new, _ = scaled.evaluate(delta0, np.zeros(law.count))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(k_old > 0.0, k_new / k_old, 1.0)
    scaled = replace(scaled, damping_n_s_per_m=law.damping_n_s_per_m * ratio)  # type: ignore[attr-defined]
    return replace(system, law=scaled, approach0_m=delta0, static_force_n=system.gap_map.T @ scaled.preload_n)


def preload_family(system: ContactSystem, design_preload_n: float, force_amplitude_n: float) -> ParameterFamily:
    """p = the total axial preload [N] (``system`` at ``design_preload_n``), force fixed."""
    cache: dict[float, ContactSystem] = {}

    def at(p: float) -> ContactSystem:
        if p not in cache:
            if len(cache) > 16:
                cache.clear()
            cache[p] = preloaded_system(system, p / design_preload_n)
        return cache[p]

    return ParameterFamily("preload", "N", at, lambda p: force_amplitude_n, True)


def _point_dict(p: Any) -> dict[str, Any]:
    """A curve point in JSON: parameter [N], frequency [Hz], response [µm] (and a Neimark-Sacker
    point's second frequency [Hz])."""
    out = {"parameter": p.parameter, "frequency_hz": p.frequency_hz, "response_amplitude_um": 1e6 * p.response_amplitude}
    if p.secondary_frequency_hz is not None:
        out["secondary_frequency_hz"] = p.secondary_frequency_hz
    return out


@dataclass(frozen=True, eq=False)
class ModeTrack:
    """The curve of one analysed mode."""

    mode: int
    label: str
    kind: str
    over: str
    force_amplitude_n: float | None
    curve: BifurcationCurve
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        c = self.curve
        cusp = None if c.cusp is None else {"parameter": c.cusp.parameter, "frequency_hz": c.cusp.frequency_hz,
                                            "response_amplitude_um": 1e6 * c.cusp.response_amplitude}
        return {
            "mode": self.mode,
            "label": self.label,
            "type": "fold" if self.kind == "folds" else "neimark-sacker",
            "over": self.over,
            "parameter_unit": "N",
            "range": list(c.parameter_range),
            "force_amplitude_n": self.force_amplitude_n,
            "points": [_point_dict(p) for p in c.points],
            "pieces": list(c.pieces),
            "cusp": cusp,
            "completed": c.completed,
            "message": c.message,
            "method": c.method,
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True, eq=False)
class TrackResult:
    """All tracks of a ``prsa hbm --track`` run."""

    spec: HBMSpec
    track: TrackSpec
    plans: tuple[BandPlan, ...]
    tracks: tuple[ModeTrack, ...]
    coordinates: int
    contacts: int
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "preset": self.spec.preset,
            "harmonics": self.spec.harmonics,
            "reduction": self.spec.reduction,
            "track": self.track.kind,
            "over": self.track.over,
            "tracks": [t.to_dict() for t in self.tracks],
            "linear_hz": [p.linear_hz for p in self.plans],
            "bands": [{"mode": p.mode, "label": p.label, "low_hz": p.low_hz, "high_hz": p.high_hz} for p in self.plans],
            "coordinates": self.coordinates,
            "contacts": self.contacts,
            "wall_s": self.wall_s,
        }

    def to_text(self) -> str:
        what = "folds" if self.track.kind == "folds" else "Neimark-Sacker points"
        lines = [f"PRSA harmonic balance: {what} tracked over the {'force amplitude' if self.track.over == 'amplitude' else 'preload'}, "
                 f"preset {self.spec.preset}, H = {self.spec.harmonics}, reduction {self.spec.reduction} modes "
                 f"({self.coordinates} coordinates), {self.contacts} contacts, {self.wall_s:.1f} s"]
        for t in self.tracks:
            c = t.curve
            force = "" if t.force_amplitude_n is None else f" at {number(t.force_amplitude_n)} N"
            lines.append(f"  f{t.mode} ({t.label}){force}, {t.over} {number(c.parameter_range[0])}–"
                         f"{number(c.parameter_range[1])} N: {len(c.points)} points"
                         + ("" if c.completed else " [incomplete]"))
            name = "cusp (two folds born)" if t.kind == "folds" else "onset"
            if c.cusp is None:
                lines.append(f"    no {name} in the range" + (f": {c.message}" if not c.points and c.completed else ""))
            else:
                lines.append(f"    {name}: {t.over} {number(c.cusp.parameter)} N at {fixed(c.cusp.frequency_hz, 2)} Hz, "
                             f"{number(1e6 * c.cusp.response_amplitude)} µm")
            for p in c.points[:: max(1, len(c.points) // 8)]:
                lines.append(f"    {t.over} {number(p.parameter):>8} N: {fixed(p.frequency_hz, 2)} Hz, "
                             f"{number(1e6 * p.response_amplitude)} µm")
            if not c.completed and c.message:
                lines.append(f"    ({c.message})")
        return "\n".join(lines)


def default_range_n(kind: TrackOver, plan: BandPlan, design: PRSADesign) -> tuple[float, float]:
    """The default range: 0.2-1 x the mode's top default amplitude, or 0.5-1.5 x the preload."""
    if kind == "amplitude":
        top = max(plan.amplitudes_n)
        return AMPLITUDE_RANGE_FRACTIONS[0] * top, AMPLITUDE_RANGE_FRACTIONS[1] * top
    return PRELOAD_RANGE_FRACTIONS[0] * design.axial_preload_n, PRELOAD_RANGE_FRACTIONS[1] * design.axial_preload_n


def amplitude_range_limit_n(plan: BandPlan) -> float:
    """Largest force of an amplitude track: as ``prsa hbm --amplitudes`` (``AMPLITUDE_CEILING_FACTOR``
    times the mode's contact-loss estimate)."""
    return AMPLITUDE_CEILING_FACTOR * plan.contact_loss_force_n


def mode_frequency_hz(system: ContactSystem, near_hz: float) -> float:
    """The linear (tangent) frequency of ``system`` nearest ``near_hz``."""
    omega, _ = linear_modes(system)
    f = np.abs(omega) / (2.0 * math.pi)
    return float(f[int(np.argmin(np.abs(f - near_hz)))])


def run_track(design: PRSADesign, spec: HBMSpec, track: TrackSpec,
              progress: Callable[[str], None] | None = None) -> TrackResult:
    """Every analysed mode's track (module docstring).  Ranges are checked by the CLI
    (:func:`check_track_ranges`) before this is called."""
    import threadpoolctl

    started = time.perf_counter()
    frf_spec = spec.frf_spec()
    plans, _ = plan_run(design, frf_spec)
    options = model_options(frf_spec)
    if spec.model_changes:
        options = replace(options, **dict(spec.model_changes))
    model = build_linear_model(design, options)
    tracks = []
    coordinates = contacts = 0
    with threadpoolctl.threadpool_limits(1):
        for plan in plans:
            b, c = sensor_rows(model, plan, frf_spec.force_z_m)
            full = contact_system(model, b, c)
            reduced = reduce_contact_system(full, min(spec.reduction, full.coordinate_count)).system
            coordinates, contacts = reduced.coordinate_count, full.contact_count
            band = (2.0 * math.pi * plan.low_hz, 2.0 * math.pi * plan.high_hz)
            low, high = track.range_n or default_range_n(track.over, plan, design)
            force = None
            if track.over == "amplitude":
                family = amplitude_family(reduced)
            else:
                force = track_force_n(spec, plan)
                family = preload_family(reduced, design.axial_preload_n, force)
            if progress is not None:
                progress(f"f{plan.mode} ({plan.label}): {track.kind} over {track.over} {low:g}–{high:g} N")
            t0 = time.perf_counter()
            if track.kind == "folds":
                curve = fold_curve(family, band, (low, high), spec.harmonics, spec.time_samples)
            else:
                curve = neimark_sacker_curve(family, band, (low, high), spec.harmonics, spec.time_samples,
                                             search_points=track.points)
            tracks.append(ModeTrack(plan.mode, plan.label, track.kind, track.over, force, curve,
                                    time.perf_counter() - t0))
    return TrackResult(spec, track, tuple(plans), tuple(tracks), coordinates, contacts, time.perf_counter() - started)


def track_force_n(spec: HBMSpec, plan: BandPlan) -> float:
    """The force of a preload track: the one ``--amplitudes`` value, else the mode's top default amplitude."""
    return float(spec.amplitudes_n[0]) if spec.amplitudes_n else float(max(plan.amplitudes_n))


def check_track_ranges(design: PRSADesign, spec: HBMSpec, track: TrackSpec, plans: list[BandPlan]) -> None:
    """Refuse (ValueError naming ``--range``) a range outside what the run can take: an
    amplitude above the ``prsa hbm`` ceiling, a preload that moves the analysed mode out
    of its band."""
    frf_spec = spec.frf_spec()
    model = None
    for plan in plans:
        low, high = track.range_n or default_range_n(track.over, plan, design)
        if track.over == "amplitude":
            ceiling = amplitude_range_limit_n(plan)
            if high > ceiling:
                raise ValueError(f"--range {low:g}:{high:g} is out of range for mode {plan.mode} ({plan.label}, "
                                 f"{plan.linear_hz:.4g} Hz); allowed forces up to {ceiling:.3g} N "
                                 f"({AMPLITUDE_CEILING_FACTOR:g} x its contact-loss estimate {plan.contact_loss_force_n:.3g} N)")
            continue
        if model is None:
            options = model_options(frf_spec)
            if spec.model_changes:
                options = replace(options, **dict(spec.model_changes))
            model = build_linear_model(design, options)
        b, c = sensor_rows(model, plan, frf_spec.force_z_m)
        full = contact_system(model, b, c)
        reduced = reduce_contact_system(full, min(spec.reduction, full.coordinate_count)).system
        for p in (low, high):
            f = mode_frequency_hz(preloaded_system(reduced, p / design.axial_preload_n), plan.linear_hz)
            if not (plan.low_hz < f < plan.high_hz):
                raise ValueError(
                    f"--range {low:g}:{high:g}: at a preload of {p:g} N mode {plan.mode} ({plan.label}) moves to "
                    f"{f:.4g} Hz, outside its band {plan.low_hz:.4g}:{plan.high_hz:.4g} Hz; narrow the range around "
                    f"the design's {design.axial_preload_n:g} N or give a --band that holds it")


def plot_tracks(result: TrackResult, path: str | Path) -> Path:
    """Per analysed mode: the bifurcation frequencies [Hz] against the parameter [N], the cusp marked."""
    from comparisons.output.figures import save_figure
    from comparisons.studies.plots import plt

    tracks = list(result.tracks)
    fig, axes = plt.subplots(1, max(1, len(tracks)), figsize=(6.0 * max(1, len(tracks)), 4.8), squeeze=False)
    for ax, t in zip(axes[0], tracks):
        c = t.curve
        start = 0
        for size in (c.pieces or (len(c.points),)):
            piece = c.points[start : start + size]
            start += size
            folds = t.kind == "folds"
            ax.plot([p.parameter for p in piece], [p.frequency_hz for p in piece], "-" if folds else ".-",
                    color="C0" if folds else "C3", markersize=3,
                    label=("folds" if folds else "Neimark-Sacker points") if start == size else None)
        if c.cusp is not None:
            ax.plot([c.cusp.parameter], [c.cusp.frequency_hz], "o", color="k",
                    label=f"{'cusp' if t.kind == 'folds' else 'onset'} {c.cusp.parameter:.4g} N, {c.cusp.frequency_hz:.2f} Hz")
        force = "" if t.force_amplitude_n is None else f" at {t.force_amplitude_n:g} N"
        ax.set_title(f"f{t.mode} ({t.label}){force}")
        ax.set_xlabel("force amplitude [N]" if t.over == "amplitude" else "axial preload [N]")
        ax.set_ylabel("frequency [Hz]")
        ax.grid(True, alpha=0.3)
        if c.points:
            ax.legend(fontsize=8)
        else:  # an empty axis says why, not a blank frame with made-up limits
            what = "fold" if t.kind == "folds" else "Neimark-Sacker point"
            low, high = c.parameter_range
            ax.set_xlim(low, high)
            import textwrap

            why = f"no {what} between {low:.4g} and {high:.4g} N" + (f": {c.message}" if c.message else "")
            ax.text(0.5, 0.5, textwrap.fill(why, 48), transform=ax.transAxes, ha="center", va="center", fontsize=9)
            ax.set_yticks([])
    return save_figure(fig, path)
