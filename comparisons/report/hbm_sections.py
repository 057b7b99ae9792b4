"""The report's harmonic-balance section: branches, backbones, the sweeps' biases, the
time-domain check (built from :class:`comparisons.report.job.ReportData`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from comparisons.output.tables import fixed, markdown_table, number, percent, yes_no


def _backbone_end(bb: Any) -> str:
    """How a backbone ended, for the report's table."""
    from mbs_models.steady_state.backbone import REACHED, TURN_BACK_FRACTION, TURNED_BACK

    from comparisons.hbm.solve import BACKBONE_REACH

    if bb.message.startswith(TURNED_BACK):
        return (f"where its amplitude turned back by more than {100 * TURN_BACK_FRACTION:g} % "
                "(docs/harmonic_balance.md, Backbones)")
    if bb.message == REACHED:
        return f"at {BACKBONE_REACH:g} × the largest forced response"
    if bb.completed and bb.ended["reason"] == "closed-on-itself":
        return (f"where its path closed on itself (point {bb.ended['point']}; the loop after it is left out, "
                "docs/harmonic_balance.md, Backbones)")
    return ("" if bb.completed else "stopped early: ") + bb.message


#: How the report names the unstable multipliers of each class (:mod:`mbs_models.steady_state.bifurcations`).
_CAUSES = {"real": "real μ > 1", "half": "real μ < −1", "complex": "complex pair |μ| > 1"}
#: Short names of the bifurcation types in the table.
_SHORT = {"fold": "fold", "branch-point": "BP", "period-doubling": "PD", "neimark-sacker": "NS"}


def _unstable_ranges(branch: Any) -> str:
    """The unstable parts along the path, each with its cause: consecutive points with
    the same classes of unstable multipliers, bounded by the located bifurcations in
    the segments at their ends (e.g. the middle branch between two folds and a
    Neimark-Sacker interval on the upper branch are separate entries)."""
    from mbs_models.steady_state.bifurcations import unstable_counts

    br = branch.branch
    f, stable = branch.frequency_hz, br.stable
    if not br.stability_computed or br.floquet_exponents is None:
        return "not computed"
    tol = 1e-6
    causes = [tuple(c for c, n in unstable_counts(br.floquet_exponents[i], float(br.omega_rad_s[i]), tol).items() if n)
              if not stable[i] else () for i in range(f.size)]
    events = {}
    for e in br.bifurcations:
        events.setdefault(e.segment, []).append(e.frequency_hz)
    parts, start = [], None
    for i in range(f.size + 1):
        same = start is not None and i < f.size and causes[i] == causes[start]
        if start is not None and not same:
            ends = list(f[start:i]) + events.get(start - 1, []) + events.get(i - 1, [])
            cause = ", ".join(_CAUSES[c] for c in causes[start]) or "unstable"
            parts.append(f"{fixed(min(ends), 1)}–{fixed(max(ends), 1)} ({cause})")
            start = None
        if start is None and i < f.size and causes[i]:
            start = i
    return "; ".join(parts) if parts else "none"


def _bifurcation_list(branch: Any) -> str:
    """The located bifurcations in path order, e.g. ``fold 750.6, NS 744.3 ↑, fold 716.1, NS 734.7 ↓``
    (↑ the branch becomes unstable along the path, ↓ stable)."""
    arrows = {"gains": " ↑", "loses": " ↓"}
    return ", ".join(f"{_SHORT[e.type]} {fixed(e.frequency_hz, 1)}" + (arrows.get(e.direction, "") if e.type != "fold" else "")
                     for e in branch.branch.bifurcations) or "none"


def _open_intervals(branch: Any) -> str:
    return ", ".join(f"{fixed(lo, 1)}–{fixed(hi, 1)}" for lo, hi in branch.contact_open_intervals_hz) or "none"


def _critical_motions(hbm: Any) -> str:
    """One sentence per Neimark-Sacker, period-doubling or branch point: its motion and second frequency."""
    from comparisons.hbm.describe import bifurcation_text

    lines = [f"- f{hb.mode} ({hb.label}) {number(hb.amplitude_n)} N: {bifurcation_text(e)}"
             for hb in hbm.branches for e in hb.branch.bifurcations if e.type != "fold"]
    return "\n".join(lines)


def _exudyn_model_text(data: Any) -> str:
    spec = data.frf_spec
    screw = getattr(spec, "screw", "beam")
    if screw == "reduced":
        return f"the screw reduced by component modes ({getattr(spec, 'screw_modes', '')} normal modes plus static corrections) as one ObjectGenericODE2"
    return "the screw as geometrically exact beam elements"


def sweep_bias_rows(hbm: Any, frf: Any) -> list[list[Any]]:
    """Envelope peaks of the time-domain sweeps against the HB peak of the same amplitude
    (the largest *stable* response: what a sweep can follow)."""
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


def _amplitude_text(hbm: Any, frf: Any) -> str:
    """Which forces the HB ran, against those the time-domain sweeps ran (computed)."""
    hb = sorted({(b.mode, b.amplitude_n) for b in hbm.branches})
    td = sorted({(p.mode, a) for p in frf.plans for a in p.amplitudes_n})
    if hb == td:
        return "at the same forces"
    per_mode = "; ".join(
        f"f{mode}: " + ", ".join(number(a) for m, a in hb if m == mode) + " N"
        + (f" (time domain: {', '.join(number(a) for m, a in td if m == mode) or 'none'})")
        for mode in sorted({m for m, _ in hb})
    )
    return f"at the forces {per_mode}"


def _kept_text(hbm: Any) -> str:
    kept = sorted(set(getattr(hbm, "normal_modes_kept", {}).values()))
    if not kept or kept == [hbm.spec.reduction]:
        return ""
    return f"; {'/'.join(str(k) for k in kept)} normal modes kept, a degenerate pair whole"


def hbm_section(data: Any, files: Any) -> str:
    from comparisons.hbm.plots import branch_rows, plot_check_errors, plot_hbm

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
        unstable = br.unstable_peak
        rows.append([f"f{hb.mode} ({hb.label})", number(hb.amplitude_n), fixed(peak.frequency_hz if peak else None, 2),
                     number(1e6 * peak.response_amplitude if peak else None),
                     "none" if unstable is None else f"{number(1e6 * unstable.response_amplitude)} at {fixed(unstable.frequency_hz, 1)}",
                     _bifurcation_list(hb), _unstable_ranges(hb), _open_intervals(hb),
                     f"{int(br.omega_rad_s.size)}{status}"])
    backbone_rows = []
    for bb in hbm.backbones:
        f, a = bb.frequency_hz, bb.backbone.response_amplitude
        if f.size:
            backbone_rows.append([f"f{bb.mode} ({bb.label})", fixed(f[0], 2), fixed(f[-1], 2), number(1e6 * a[-1]),
                                  percent(f[-1] / f[0] - 1), _backbone_end(bb.backbone)])
    bias = sweep_bias_rows(hbm, frf)
    text = (
        "## Steady-state nonlinear FRFs (harmonic balance)\n\n"
        f"The periodic steady state of the preloaded model (roller form, {hbm.contacts} unilateral Hertz contacts with the "
        f"Exudyn model's law and kinematics), reduced to {hbm.spec.reduction} normal modes plus 2 static corrections "
        f"({hbm.coordinates} coordinates{_kept_text(hbm)}), by harmonic balance with H = {hbm.spec.harmonics} harmonics and alternating "
        "frequency–time evaluation of the contact forces, pseudo-arclength continuation through the band, every point's "
        f"stability by Hill's method; the same modes, bands, force points and sensor as the time-domain runs, {_amplitude_text(hbm, frf)}. "
        "Response: the first-harmonic amplitude at the sensor. "
        f"Computed in {hbm.wall_s:.0f} s.\n\n"
        + markdown_table(["mode", "F [N]", "stable peak [Hz]", "stable peak [µm]", "largest unstable [µm at Hz]",
                          "bifurcations [Hz]", "unstable [Hz]", "contact open, stable states [Hz]", "points"], rows)
        + "\n\nThe peak is the largest *stable* response (a sweep cannot follow an unstable one); bifurcations are "
        "located on the branch from the Floquet multipliers (NS Neimark–Sacker, PD period doubling, BP branch point; ↑ the "
        "branch becomes unstable along the path, ↓ stable again); the unstable parts are given with the multipliers that "
        "make them unstable; contact loss is given as the frequency intervals where a stable state has an open contact."
        + (("\n\n" + _critical_motions(hbm)) if _critical_motions(hbm) else "")
        + "\n\n**Backbones** (the nonlinear normal modes of the undamped conservative system, extended periodic motion "
        "concept):\n\n"
        + markdown_table(["mode", "linear [Hz]", "last point [Hz]", "at [µm]", "shift", "ended"], backbone_rows)
        + "\n\n" + files.figure("hbm.png", "HB branches with the sweep envelopes, backbones and Exudyn steady states")
    )
    if bias:
        text += (
            "\n\n**What the sweeps show against the steady state.** The tracking-filter envelope peaks of the time-domain "
            "sweeps (the rate 2 (ζ f)² of `prsa frf`) against the HB's largest stable response at the same force:\n\n"
            + markdown_table(["mode", "F [N]", "sweep", "HB stable peak [Hz]", "sweep peak [Hz]", "Δf", "HB [µm]", "sweep [µm]",
                              "ΔA"], bias)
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
            f"Each point starts the Exudyn model at the time-domain runs' fidelity ({_exudyn_model_text(data)}, rigid rollers "
            "as Exudyn bodies, the unilateral Hertz spring-dampers; independent of the HB's modal reduction of the whole system) "
            f"on an HB solution and integrates {check.settings.steps_per_period} steps per period: a point started on a stable "
            f"branch must stay within ±{100 * check.tolerance:g} % of it; one started on an unstable branch is seeded with a "
            f"{100 * check.settings.seed:g} % random perturbation over all reduced modes and must leave it "
            "(comparisons/hbm/check.py).\n\n"
            + markdown_table(["mode", "F [N]", "f [Hz]", "started", "HB [µm]", "Exudyn [µm]", "difference", "verdict"], check_rows)
            + f"\n\nLargest difference of a stable start: {percent(worst)}; "
            + ("every point agrees." if check.passed else "**not every point agrees** (see the verdicts).")
            + f" {len(check.points)} runs in {check.wall_s:.0f} s.\n\n" + files.figure("hbm_check.png", "Exudyn against HB")
        )
    return text


#: The compliance readings compared in the report (docs/model.md): the calibrated
#: compliance inside the Hertz law, or physical Hertz in series with a linear spring.
READINGS = (("in the Hertz law", ()), ("Hertz in series with a linear spring", (("compliance", "series"),)))


def reading_runs(design: Any, spec: Any) -> dict[str, Any]:
    """The HB runs of the readings other than the base run's own, at its default forces.

    They depend on the base run's spec only, not on its result, so the report can
    compute them in a background process while the base run goes on."""
    from dataclasses import replace

    from comparisons.hbm.solve import run_hbm

    return {name: run_hbm(design, replace(spec, backbones=False, model_changes=changes, amplitudes_n=None))
            for name, changes in READINGS if changes}


def run_readings(design: Any, base: Any, runs: dict[str, Any] | None = None) -> list[tuple[str, Any, dict[int, float]]]:
    """HB runs of the compliance readings at the base run's forces, with each reading's
    linear contact-loss force estimate per mode.

    ``runs``: the :func:`reading_runs` of ``base.spec`` when already computed."""
    from dataclasses import replace

    from mbs_models.linear import build_linear_model

    from mbs_models.contact_loss import contact_loss_force_n

    from comparisons.hbm.solve import sensor_rows
    from comparisons.frf.spec import model_options

    if runs is None:
        runs = reading_runs(design, base.spec)
    out = []
    frf_spec = base.spec.frf_spec()
    for name, changes in READINGS:
        result = runs[name] if changes else base
        options = replace(model_options(frf_spec), **dict(changes)) if changes else model_options(frf_spec)
        model = build_linear_model(design, options)
        losses = {p.mode: contact_loss_force_n(model, p.linear_hz, sensor_rows(model, p, frf_spec.force_z_m)[0]) for p in base.plans}
        out.append((name, result, losses))
    return out


def folds_text(frequencies_hz: list[float]) -> str:
    """Fold frequencies at 0.1 Hz, with more digits where that would show two folds as one
    (a bistable sliver next to a cusp) and the width of the bistable interval then."""
    if not frequencies_hz:
        return "none"
    digits = 1
    while digits < 6 and len({round(f, digits) for f in frequencies_hz}) < len(set(frequencies_hz)):
        digits += 1
    text = ", ".join(fixed(f, digits) for f in frequencies_hz)
    if digits > 1 and len(frequencies_hz) == 2:
        text += f" (bistable over only {abs(frequencies_hz[0] - frequencies_hz[1]):.2g} Hz: next to a cusp)"
    return text


def readings_section(data: Any, files: Any) -> str:
    """Where the compliance lives changes the amplitude dependence: each reading's peak
    shift and contact loss at the same forces (the linear model is the same)."""
    rows, csv_rows = [], []
    for name, result, losses in data.readings:
        for hb in result.branches:
            br = hb.branch
            plan = next(p for p in result.plans if p.mode == hb.mode)
            shift = None if br.peak is None else br.peak.frequency_hz / plan.linear_hz - 1.0
            rows.append([name, f"f{hb.mode} ({hb.label})", number(hb.amplitude_n), percent(shift),
                         folds_text([e.frequency_hz for e in br.folds]), _open_intervals(hb),
                         number(losses[hb.mode], 3), yes_no(br.completed) + ("" if br.completed else f" ({br.message})")])
            csv_rows.append([name, hb.mode, hb.amplitude_n, shift, [e.frequency_hz for e in br.folds], hb.contact_loss_onset_hz,
                             [list(iv) for iv in hb.contact_open_intervals_hz], losses[hb.mode], br.completed])
    files.csv("readings.csv", "peak shift and contact loss per compliance reading", ["reading", "mode", "amplitude_n", "peak_shift",
              "folds_hz", "contact_loss_onset_along_path_hz", "contact_open_intervals_hz", "contact_loss_force_estimate_n",
              "completed"], csv_rows)
    return (
        "## Where the compliance lives: the amplitude dependence of each reading\n\n"
        "The calibrated thread compliance (stiffness scale κ) can sit inside the Hertz law (the preset: every contact's "
        "Hertz coefficient scaled so its tangent is κ times Hertz) or be physical Hertz contacts in series with a linear "
        "spring of stiffness κ k_H / (1 − κ) (housing, nut body, rig; `ModelOptions.compliance`). Both give the same linear "
        "model and frequencies; their nonlinearity differs. HB runs of both at the same forces:\n\n"
        + markdown_table(["reading", "mode", "F [N]", "stable peak shift", "folds [Hz]", "contact open, stable states [Hz]",
                          "linear contact-loss force [N]", "completed"], rows)
        + "\n\nA branch that turns back below the band's lower end is reported as not completed (the bistable region of "
        "that reading reaches below the band)."
    )
