"""Words and JSON for the located events of an HB branch (peaks, bifurcations, contact loss).

Shared by ``prsa hbm``'s text output (:mod:`comparisons.hbm.solve`) and the report's
harmonic-balance section (:mod:`comparisons.report.hbm_sections`).  The amplitudes are
in µm and the frequencies in Hz here; the branch holds SI values.
"""

from __future__ import annotations

import math
from typing import Any

from comparisons.output.tables import fixed, number


def event_dict(event: Any) -> dict[str, Any] | None:
    """A peak as JSON: frequency, amplitude [µm] and how it was found (``detail``)."""
    if event is None:
        return None
    return {"frequency_hz": event.frequency_hz, "response_amplitude_um": 1e6 * event.response_amplitude,
            "detail": event.detail}


def bifurcation_dict(event: Any) -> dict[str, Any]:
    """A bifurcation as JSON (the issue's keys first; :meth:`Bifurcation.to_dict` for the rest, amplitude in µm)."""
    d = event.to_dict()
    amplitude = d.pop("response_amplitude_m")
    return {"type": d.pop("type"), "frequency_hz": d.pop("frequency_hz"), "response_amplitude_um": 1e6 * amplitude,
            "multipliers": d.pop("multipliers"), "critical_motion": d.pop("critical_motion"), **d}


def contact_text(branch: Any) -> str:
    """Contact loss of a branch in words: the intervals on stable states, and the first point along the path."""
    intervals = branch.contact_open_intervals_hz
    if not branch.branch.stability_computed:
        onset = branch.contact_loss_onset_hz
        return ("stability not computed, so no contact-open interval on stable states"
                + ("; no contact opens along the path" if onset is None else
                   f"; first open point along the path: {fixed(onset, 1)} Hz"))
    on_stable = ("contacts open on stable states at " + ", ".join(f"{fixed(lo, 1)}–{fixed(hi, 1)}" for lo, hi in intervals)
                 + " Hz") if intervals else "no contact opens on a stable state"
    onset = branch.contact_loss_onset_hz
    return on_stable + ("" if onset is None else f" (first open point along the path: {fixed(onset, 1)} Hz)")


def bifurcation_text(event: Any) -> str:
    """One located bifurcation in words, e.g. ``neimark-sacker at 734.72 Hz, 39.3 µm (gains), |mu| = 1.000, ...``."""
    mults = event.multipliers
    mu = (f", |μ| = {abs(mults[0]):.4f} at ±{abs(math.degrees(math.atan2(mults[0].imag, mults[0].real))):.1f}°"
          if mults else "")
    second = (f", second frequency {fixed(event.secondary_frequency_hz, 1)} Hz"
              if event.secondary_frequency_hz is not None else "")
    motion = f"; critical motion {event.critical_motion}" if event.critical_motion else ""
    verb = {"gains": "becomes unstable", "loses": "becomes stable"}.get(event.direction, event.direction)
    where = "" if event.located != "interpolated" else " [interpolated between two points: not located on the branch]"
    return (f"{event.type} at {fixed(event.frequency_hz, 2)} Hz, {number(1e6 * event.response_amplitude)} µm "
            f"({verb} along the path){mu}{second}{motion}{where}")


def neimark_sacker_intervals_hz(branch: Any) -> list[tuple[float, float]]:
    """Frequency intervals [Hz] between consecutive Neimark-Sacker points of a
    :class:`mbs_models.steady_state.Branch` (one gaining the pair, the next losing it) along the path."""
    out: list[tuple[float, float]] = []
    start = None
    for b in branch.bifurcations:
        if b.type != "neimark-sacker":
            continue
        if b.direction == "gains":
            start = b.frequency_hz
        elif start is not None:
            lo, hi = sorted((start, b.frequency_hz))
            out.append((lo, hi))
            start = None
    return out


def branch_failure(branch: Any, title: str, plan: Any) -> str | None:
    """Why ``branch`` (titled ``title``) gives no result over ``plan``'s band: no periodic
    solution, or a stop inside the band; None when it completed.  The one message of the
    jobs that need a whole branch (the sweep's and the tolerance study's hbm jobs)."""
    if branch.point_count == 0:
        return f"{title}: no periodic solution ({branch.message})"
    if not branch.completed:
        stop = (branch.stop_omega_rad_s or 0.0) / (2.0 * math.pi)
        return (f"{title}: the branch stopped at {stop:.2f} Hz of the band {plan.low_hz:.1f}-{plan.high_hz:.1f} Hz "
                f"({branch.message})")
    return None


def json_value(value: Any) -> Any:
    """A model-option value as JSON (a :class:`~mbs_models.options.DampingSpec` as its fields)."""
    import dataclasses

    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) and not isinstance(value, type) else value


def change_text(value: Any) -> str:
    import dataclasses

    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return "(" + ", ".join(f"{f.name} {getattr(value, f.name)!r}" for f in dataclasses.fields(value)) + ")"
    return str(value)
