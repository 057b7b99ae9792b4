"""The report's section on the quasi-periodic response where the periodic HB branch is
Neimark–Sacker unstable (:mod:`comparisons.hbm.quasiperiodic`), from
:class:`comparisons.report.job.ReportData`."""

from __future__ import annotations

import os
from typing import Any

from mbs_models.parameters import PRSADesign

from comparisons.hbm.quasiperiodic import QuasiPeriodicResult, QuasiPeriodicSettings, run_quasiperiodic
from comparisons.output.tables import fixed, markdown_table, number, percent, yes_no

#: The report's run: the highest force of each mode, the two interior Neimark–Sacker-unstable
#: HB points that grow fastest (the cheapest to settle; the full set of interior points is the
#: slow test in tests/comparisons/test_slow.py).
REPORT_QUASIPERIODIC = QuasiPeriodicSettings(frequencies=2)


def compute_quasiperiodic(design: PRSADesign, hbm: Any, settings: QuasiPeriodicSettings = REPORT_QUASIPERIODIC,
                          workers: int | None = None) -> QuasiPeriodicResult:
    """The quasi-periodic response on the highest-force branch of each mode."""
    return run_quasiperiodic(design, hbm, settings, amplitudes=lambda plan: [max(plan.amplitudes_n)],
                             workers=workers or os.cpu_count() or 1)


def quasiperiodic_rows(result: QuasiPeriodicResult) -> list[list[Any]]:
    rows = []
    for p in result.points:
        e = p.envelope
        um = lambda x: number(None if e is None else 1e6 * x(e))  # noqa: E731
        rows.append([f"f{p.mode} ({p.label})", number(p.amplitude_n), fixed(p.frequency_hz, 2), number(1e6 * p.hb_amplitude_m),
                     um(lambda e: e.first_harmonic_min_m), um(lambda e: e.first_harmonic_max_m),
                     um(lambda e: e.lateral_rms_m), um(lambda e: e.lateral_max_m),
                     fixed(p.predicted_second_hz, 2), fixed(p.growth_second_hz, 2), percent(p.growth_second_error),
                     fixed(p.torus_second_hz, 2), percent(p.torus_second_error),
                     number(p.growth_rate_per_s, 3), number(p.measured_growth_rate_per_s, 3),
                     yes_no(p.settled) + f" ({percent(p.window_change, 1)})", number(p.periods)])
    return rows


def quasiperiodic_section(data: Any, files: Any) -> str:
    from comparisons.hbm.quasiperiodic_plot import plot_quasiperiodic

    result: QuasiPeriodicResult = data.quasiperiodic
    s = result.settings
    files.json("quasiperiodic.json", "the quasi-periodic response past the Neimark–Sacker points (Exudyn time domain)",
               result.to_dict())
    intervals = "; ".join(f"f{m} {number(a)} N: {fixed(lo, 2)}–{fixed(hi, 2)} Hz" for m, a, lo, hi in result.intervals_hz)
    if not result.points:
        return ("## Past the Neimark–Sacker points: the quasi-periodic response\n\n"
                "No HB point of the highest-force branches is unstable through a complex pair of Floquet multipliers "
                "alone: nothing to compute.")
    figure = files.figure("quasiperiodic.png", "the quasi-periodic envelope against the periodic HB branch")
    plot_quasiperiodic(data.hbm, result, files.path("quasiperiodic.png"))
    agree = [p for p in result.points if p.second_frequency_agrees]
    torus = [p.torus_second_error for p in result.points if p.torus_second_error is not None]
    torus_text = ""
    if torus:
        lo, hi = min(torus), max(torus)
        span = percent(lo, 1) if lo == hi else f"{percent(lo, 1)} to {percent(hi, 1)}"
        torus_text = (f" On the torus the second frequency differs from the prediction by {span}"
                      + (": the saturated lateral and bending amplitudes detune their own frequencies, so the multiplier's "
                         "angle, a property of the periodic solution, does not carry over to the torus"
                         if max(abs(lo), abs(hi)) > s.frequency_tolerance else "")
                      + " (docs/harmonic_balance.md, \"Past a Neimark–Sacker point\").")
    return (
        "## Past the Neimark–Sacker points: the quasi-periodic response\n\n"
        f"Where the periodic HB branch is unstable through a complex pair of Floquet multipliers alone (HB points {intervals}), "
        "the motion that remains is quasi-periodic. The Exudyn time domain of the FRF runs (same model, force point and "
        f"sensor) started from the HB solution plus a perturbation of {number(s.seed)} × its amplitude over every reduced mode, "
        f"{s.steps_per_period} steps per period, integrated until the envelope over two successive windows of "
        f"{s.window_periods} periods agrees within {100 * s.stationary_tolerance:g} % (at most {s.max_periods} periods). "
        "Envelope over the last window: the first-harmonic axial amplitude demodulated over sliding one-period windows (min, max) "
        "and the lateral amplitude √(x² + y²) of the sensor point (RMS, max). Second frequency ω₂/2π, folded into [0, f/2]: "
        "predicted from the HB point's critical Floquet exponent; measured in the perturbation's linear growth phase (the "
        "linearisation the prediction belongs to, its spectrum with the measured growth removed) and on the saturated torus "
        "(the lateral motion's largest line; its partner, the 2-node bending line, lies at 2f minus it). Growth rate: the HB's "
        f"largest Re λ against the time domain's. Computed in {result.wall_s:.0f} s ({result.workers} processes).\n\n"
        + markdown_table(["mode", "F [N]", "f [Hz]", "periodic HB [µm]", "axial min [µm]", "axial max [µm]",
                          "lateral RMS [µm]", "lateral max [µm]", "ω₂ predicted [Hz]", "ω₂ growth phase [Hz]", "error",
                          "ω₂ torus [Hz]", "error", "growth HB [1/s]", "growth time domain [1/s]",
                          "settled (window change)", "periods"], quasiperiodic_rows(result))
        + f"\n\n{len(agree)} of {len(result.points)} growth-phase second frequencies within "
        f"{100 * s.frequency_tolerance:g} % of the critical multiplier's angle.{torus_text}\n\n"
        + figure
    )
