"""The report's harmonic-balance section: branches, backbones, the sweeps' biases, the
time-domain check (built from :class:`comparisons.report.ReportData`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .tables import fixed, markdown_table, number, percent, yes_no


def _unstable_ranges(branch: Any) -> str:
    """Frequency ranges of the unstable points along the path."""
    f, stable = branch.frequency_hz, branch.branch.stable
    ranges, start = [], None
    for i in range(f.size):
        if not stable[i] and start is None:
            start = i
        if (stable[i] or i == f.size - 1) and start is not None:
            stop = i if not stable[i] else i - 1
            lo, hi = sorted((f[start], f[stop]))
            ranges.append(f"{fixed(lo, 1)}–{fixed(hi, 1)}")
            start = None
    return ", ".join(ranges) if ranges else "none"


def sweep_bias_rows(hbm: Any, frf: Any) -> list[list[Any]]:
    """Envelope peaks of the time-domain sweeps against the HB peak of the same amplitude."""
    rows = []
    for hb in hbm.branches:
        peak = hb.branch.peak
        if peak is None:
            continue
        for sweep in frf.sweeps(hb.mode):
            if sweep.amplitude_n != hb.amplitude_n or sweep.peak_frequency_hz is None:
                continue
            rows.append([f"f{hb.mode} ({hb.label})", number(hb.amplitude_n), sweep.direction, fixed(peak.frequency_hz, 2),
                         fixed(sweep.peak_frequency_hz, 2), percent(sweep.peak_frequency_hz / peak.frequency_hz - 1),
                         number(1e6 * peak.response_amplitude), number(sweep.response_amplitude_um),
                         percent(sweep.response_amplitude_m / peak.response_amplitude - 1, 1)])
    return rows


def hbm_section(data: Any, files: Any) -> str:
    from .hbm_plots import branch_rows, plot_check_errors, plot_hbm

    hbm, check, frf = data.hbm, data.hbm_check, data.frf
    files.json("hbm.json", "the harmonic-balance run (`prsa hbm --json`)", hbm.to_dict())
    files.csv("hbm_branches.csv", "every HB branch point (response in µm)",
              ["mode", "label", "amplitude_n", "frequency_hz", "response_amplitude_um", "stable", "contact_open_fraction"],
              branch_rows(hbm))
    plot_hbm(hbm, files.path("hbm.png"), check, frf)
    rows = []
    for hb in hbm.branches:
        br = hb.branch
        peak = br.peak
        status = "" if br.completed else f" (stopped at {fixed((br.stop_omega_rad_s or 0) / (2 * np.pi), 1)} Hz: {br.message})"
        rows.append([f"f{hb.mode} ({hb.label})", number(hb.amplitude_n), fixed(peak.frequency_hz if peak else None, 2),
                     number(1e6 * peak.response_amplitude if peak else None),
                     ", ".join(fixed(e.frequency_hz, 1) for e in br.folds) or "none", _unstable_ranges(hb),
                     fixed(hb.contact_loss_onset_hz, 1), f"{int(br.omega_rad_s.size)}{status}"])
    backbone_rows = []
    for bb in hbm.backbones:
        f, a = bb.frequency_hz, bb.backbone.response_amplitude
        if f.size:
            backbone_rows.append([f"f{bb.mode} ({bb.label})", fixed(f[0], 2), fixed(f[-1], 2), number(1e6 * a[-1]),
                                  percent(f[-1] / f[0] - 1), yes_no(bb.backbone.completed) + ("" if bb.backbone.completed
                                                                                                else f" ({bb.backbone.message})")])
    bias = sweep_bias_rows(hbm, frf)
    text = (
        "## Steady-state nonlinear FRFs (harmonic balance)\n\n"
        f"The periodic steady state of the preloaded model (roller form, {hbm.contacts} unilateral Hertz contacts with the "
        f"Exudyn model's law and kinematics), reduced to {hbm.spec.reduction} normal modes plus 2 static corrections "
        f"({hbm.coordinates} coordinates), by harmonic balance with H = {hbm.spec.harmonics} harmonics and alternating "
        "frequency–time evaluation of the contact forces, pseudo-arclength continuation through the band, every point's "
        "stability by Hill's method; the same modes, bands, force points, sensor and amplitudes as the time-domain runs. "
        "Response: the first-harmonic amplitude at the sensor. "
        f"Computed in {hbm.wall_s:.0f} s.\n\n"
        + markdown_table(["mode", "F [N]", "peak [Hz]", "peak [µm]", "folds [Hz]", "unstable [Hz]", "contact loss from [Hz]",
                          "points"], rows)
        + "\n\n**Backbones** (the nonlinear normal modes of the undamped conservative system, extended periodic motion "
        "concept):\n\n"
        + markdown_table(["mode", "linear [Hz]", "last point [Hz]", "at [µm]", "shift", "completed"], backbone_rows)
        + "\n\n" + files.figure("hbm.png", "HB branches with the sweep envelopes, backbones and Exudyn steady states")
    )
    if bias:
        text += (
            "\n\n**What the sweeps show against the steady state.** The tracking-filter envelope peaks of the time-domain "
            "sweeps (the rate 2 (ζ f)² of `prsa frf`) against the HB peak at the same force:\n\n"
            + markdown_table(["mode", "F [N]", "sweep", "HB peak [Hz]", "sweep peak [Hz]", "Δf", "HB [µm]", "sweep [µm]", "ΔA"], bias)
        )
    if check is not None:
        files.json("hbm_check.json", "the Exudyn time-domain check of the HB branches", check.to_dict())
        plot_check_errors(check, files.path("hbm_check.png"))
        check_rows = [[f"f{p.mode}", number(p.amplitude_n), fixed(p.frequency_hz, 2), "stable" if p.started_stable else "unstable",
                       number(1e6 * p.hb_amplitude_m), number(None if p.time_domain_amplitude_m is None else 1e6 * p.time_domain_amplitude_m),
                       percent(None if p.time_domain_amplitude_m is None else p.time_domain_amplitude_m / p.hb_amplitude_m - 1),
                       p.verdict] for p in check.points]
        worst = check.max_stable_error
        text += (
            "\n\n### The independent check: Exudyn steady states\n\n"
            "Each point starts the Exudyn model (beam screw, rigid rollers, the unilateral Hertz spring-dampers, no reduction) "
            f"on an HB solution and integrates {check.settings.steps_per_period} steps per period: a point started on a stable "
            f"branch must stay within ±{100 * check.tolerance:g} % of it; one started on an unstable branch is seeded with a "
            f"{100 * check.settings.seed:g} % random perturbation over all reduced modes and must leave it "
            "(comparisons/hbm_check.py).\n\n"
            + markdown_table(["mode", "F [N]", "f [Hz]", "started", "HB [µm]", "Exudyn [µm]", "difference", "verdict"], check_rows)
            + f"\n\nLargest difference of a stable start: {percent(worst)}; "
            + ("every point agrees." if check.passed else "**not every point agrees** (see the verdicts).")
            + f" {len(check.points)} runs in {check.wall_s:.0f} s.\n\n" + files.figure("hbm_check.png", "Exudyn against HB")
        )
    return text
