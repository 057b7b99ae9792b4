"""The sections of ``prsa report``, each built from the typed results of one run.

Every function takes the :class:`comparisons.report.job.ReportData` and a
:class:`Files` register, writes its figures and data files through the register
(so the report lists every file it wrote and shows every figure), and returns the
section's Markdown.  No number or statement about the design, mesh, band or
amplitudes is written in by hand: each comes from the results.
"""

from __future__ import annotations

import json
import math
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mbs_models.parameters import PRSADesign

from mbs_models.design_files import design_to_toml
from mbs_models.presets import STUDY_EXPERIMENT_HZ, STUDY_MODEL_HZ, get_preset

from comparisons.output.tables import fixed, markdown_table, number, percent, scientific_percent, write_csv, yes_no


@dataclass
class Files:
    """Register of the files a report writes (path relative to the report, what it holds)."""

    root: Path
    figures: list[tuple[str, str]] = field(default_factory=list)
    data: list[tuple[str, str]] = field(default_factory=list)

    def path(self, name: str) -> Path:
        return self.root / name

    def figure(self, name: str, what: str) -> str:
        """Register a written figure; returns its Markdown image line."""
        self.figures.append((name, what))
        return f"![{what}]({name})"

    def datum(self, name: str, what: str) -> str:
        self.data.append((name, what))
        return name

    def json(self, name: str, what: str, content: Any) -> str:
        self.path(name).write_text(json.dumps(content, indent=1, allow_nan=False))
        return self.datum(name, what)

    def csv(self, name: str, what: str, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
        write_csv(self.path(name), headers, rows)
        return self.datum(name, what)


def _mode_name(label: str) -> str:
    return label


# -- design and contact ------------------------------------------------------------------
def design_section(data: Any, files: Files) -> str:
    d: PRSADesign = data.design
    files.path("design.toml").write_text(design_to_toml(d))
    files.datum("design.toml", "the design parameters of this run (SI units)")
    default = d == PRSADesign()
    rows = [
        ["screw radius r_s", fixed(d.screw_radius_m * 1e3, 2), "mm"],
        ["screw length L_s", fixed(d.screw_length_m * 1e3, 1), "mm"],
        ["roller radius r_r", fixed(d.roller_radius_m * 1e3, 2), "mm"],
        ["nut radius r_n", fixed(d.nut_radius_m * 1e3, 2), "mm"],
        ["rollers n × engaged threads m", f"{d.roller_count} × {d.threads_per_roller}", "–"],
        ["thread pitch P = L_r / m", fixed(d.thread_pitch_m * 1e3, 3), "mm"],
        ["contact angle β (from the radial plane)", fixed(math.degrees(d.contact_angle_rad), 2), "°"],
        ["axial preload", number(d.axial_preload_n), "N"],
        ["screw material E / ν / ρ", f"{number(d.screw_material.youngs_modulus_pa * 1e-9)} GPa / "
         f"{number(d.screw_material.poisson_ratio)} / {number(d.screw_material.density_kg_per_m3)} kg/m³", "–"],
    ]
    text = (
        "## Design\n\n"
        + ("The study's Table 1 (the embedded default)" if default else "A modified design (not the study's Table 1)")
        + ", completed as docs/parameters.md says; the file is `design.toml`.\n\n"
        + markdown_table(["parameter", "value", "unit"], rows)
    )
    if data.geometry_notes:
        text += "\n\n**Geometry warnings** (the design is not self-consistent):\n\n" + "\n".join(f"- {m}" for m in data.geometry_notes)
    return text


def stiffness_section(data: Any, files: Files) -> str:
    s = data.stiffness
    files.json("stiffness.json", "contact stiffness (the `prsa stiffness --json` object)", s.to_dict())
    rows = []
    for name, key in (("screw–roller", "screw"), ("roller–nut", "nut")):
        v = s.sides[key]
        rows.append([
            name, number(v["deflection_m"] * 1e6), number(v["semi_axes_m"][0] * 1e6), number(v["semi_axes_m"][1] * 1e6),
            number(v["max_pressure_pa"] * 1e-6), number(v["secant_n_per_m"] * 1e-6), number(v["tangent_n_per_m"] * 1e-6),
            number(v["curvature_ratio"]), number(v["f2"]),
        ])
    d = data.design
    text = (
        f"## Thread-contact stiffness ({s.method} Hertz)\n\n"
        f"Contact angle {fixed(math.degrees(d.contact_angle_rad), 2)}° from the radial plane; the axial load "
        f"{number(s.axial_load_n)} N shared by {d.roller_count} rollers × {d.threads_per_roller} threads is "
        f"{number(s.thread_normal_load_n)} N normal load per thread contact.\n\n"
        + markdown_table(["contact", "approach [µm]", "a [µm]", "b [µm]", "p0 [MPa]", "secant [N/µm]", "tangent [N/µm]", "B/A", "F2"], rows)
        + f"\n\nSeries tangent stiffness per thread: **{number(s.series_tangent_stiffness_n_per_m * 1e-6)} N/µm**; assembly: "
        f"axial **{number(s.axial_stiffness_n_per_m * 1e-6, 5)} N/µm**, radial {number(s.radial_stiffness_n_per_m * 1e-6, 5)} N/µm, "
        f"tilting {number(s.tilting_stiffness_n_m_per_rad * 1e-6)} N m/µrad."
    )
    if s.warnings:
        text += "\n\nContact validity warnings:\n\n" + "\n".join(f"- {m}" for m in s.warnings)
    return text


# -- linear modes ------------------------------------------------------------------------
def modes_section(data: Any, files: Files) -> str:
    from comparisons.studies.plots import plot_mode_shapes

    rows, blocks, figures = [], [], []
    for preset, report in data.modes.items():
        result = report.result
        model = result.model
        f1, f2 = report.f1_hz, report.f2_hz
        for i in result.elastic:
            rows.append([preset, int(i) + 1, float(result.frequencies_hz[i]), result.labels[i]])
        blocks.append([
            preset, model.mesh.element_count, model.dof_count, model.options.beam_theory,
            fixed(f1, 1), fixed(f2, 1),
            percent(None if f1 is None else f1 / STUDY_MODEL_HZ[0] - 1, 1), percent(None if f2 is None else f2 / STUDY_MODEL_HZ[1] - 1, 1),
            percent(None if f1 is None else f1 / STUDY_EXPERIMENT_HZ[0] - 1, 1), percent(None if f2 is None else f2 / STUDY_EXPERIMENT_HZ[1] - 1, 1),
        ])
        include = [int(result.elastic[0])] if result.elastic.size else []
        axial = result.first_of("axial")
        if axial is not None:
            include.append(int(axial))
        name = f"modes_{preset}.png"
        plot_mode_shapes(result, files.path(name), count=4, include=include, title=f"preset {preset}, {report.form} form")
        figures.append(files.figure(name, f"mode shapes, preset {preset}"))
    files.csv("modes.csv", "linear FE elastic modes of every preset", ["preset", "mode", "frequency_hz", "label"], rows)
    calibrated = data.modes["study-calibrated"]
    lowest = [[int(i) + 1, fixed(float(calibrated.result.frequencies_hz[i]), 2), calibrated.result.labels[i]]
              for i in calibrated.result.elastic[:9]]
    preset = get_preset("study-calibrated").options
    return (
        "## Linear FE modes\n\n"
        "f1 is the lowest elastic mode (for these presets the **swing**: the screw swinging about the nut), f2 the lowest "
        "**axial** mode, as the study defines them; the study reports "
        f"{STUDY_MODEL_HZ[0]:g} / {STUDY_MODEL_HZ[1]:g} Hz (model) and {STUDY_EXPERIMENT_HZ[0]:g} / {STUDY_EXPERIMENT_HZ[1]:g} Hz "
        "(experiment). Mode numbers count all modes of a model, rigid-body modes included.\n\n"
        + markdown_table(["preset", "elements", "DOF", "beam", "f1 [Hz]", "f2 [Hz]", "f1 vs model", "f2 vs model",
                          "f1 vs exp.", "f2 vs exp."], blocks)
        + f"\n\n`study-calibrated` scales every contact's tangent stiffness by {number(preset.stiffness_scale)} and lumps "
        f"{number(preset.extra_mass_kg, 3)} kg of extra mass on the engaged nodes, both fitted once to the study's model "
        "frequencies (docs/model.md). Its lowest elastic modes:\n\n"
        + markdown_table(["mode", "f [Hz]", "label"], lowest)
        + "\n\n" + "\n\n".join(figures)
    )


# -- parameter studies ----------------------------------------------------------------------
def studies_section(data: Any, files: Files) -> str:
    from comparisons.studies.plots import plot_study

    parts = []
    for parameter, tables in data.studies.items():
        name = f"study_{parameter}.png"
        plot_study(tables, files.path(name))
        base = tables[0]
        headers = [f"{parameter} [{base.unit}]", "K_H [N/µm]", "K_H(Q_ref) [N/µm]", "K_ax [N/µm]"]
        for table in tables:
            headers += [f"f1 {table.preset} [Hz]", f"f2 {table.preset} [Hz]"]
        rows, geometry, notes = [], [], []
        for k, row in enumerate(base.rows):
            line = [row.value, row.series_stiffness_n_per_m * 1e-6, row.series_stiffness_fixed_load_n_per_m * 1e-6,
                    row.axial_stiffness_n_per_m * 1e-6]
            for table in tables:
                line += [table.rows[k].f1_hz, table.rows[k].f2_hz]
            rows.append(line)
            # the design's own warnings (the same design in every preset's row)
            if row.warnings:
                notes.append(f"{len(notes) + 1}. {number(row.value)} {base.unit}: " + "; ".join(
                    ("**infeasible**: " if m in row.infeasible_reasons else "") + m for m in row.warnings))
            geometry.append(("**infeasible**" if not row.feasible else "warning" if row.warnings else "ok")
                            + (f" ({len(notes)})" if row.warnings else ""))
        files.csv(f"study_{parameter}.csv", f"{parameter} study (SI stiffness in N/µm, frequencies in Hz; feasible, "
                  "and the design's geometry and contact warnings)", headers + ["feasible", "warnings"],
                  [line + [row.feasible, "; ".join(row.warnings)] for line, row in zip(rows, base.rows)])
        f1 = [r.f1_hz for r in base.rows]
        trend = "rises" if f1[-1] > f1[0] else "falls"
        coincide = np.allclose([r.series_stiffness_n_per_m for r in base.rows],
                               [r.series_stiffness_fixed_load_n_per_m for r in base.rows], rtol=1e-9)
        note = (" K_H and K_H(Q_ref) coincide in this study (the normal load per thread does not change with the parameter)."
                if coincide else "")
        infeasible = [r for r in base.rows if not r.feasible]
        feasible = [r for r in base.rows if r.feasible]
        caveat = ""
        if infeasible:
            caveat = (" **Infeasible** (computed, but the design cannot be built): "
                      + "; ".join(f"{number(r.value)} {base.unit} ({'; '.join(r.infeasible_reasons)})" for r in infeasible) + ".")
            if len(feasible) >= 2:
                caveat += (f" Over the feasible rows, f1 goes from {fixed(feasible[0].f1_hz, 1)} to {fixed(feasible[-1].f1_hz, 1)} Hz "
                           f"({number(feasible[0].value)}–{number(feasible[-1].value)} {base.unit}).")
        table_rows = [[number(x) if isinstance(x, float) else x for x in r] + [g] for r, g in zip(rows, geometry)]
        parts.append(
            f"### {parameter}\n\n" + markdown_table(headers + ["geometry"], table_rows)
            + ("\n\nGeometry and contact warnings of the rows (the design's own checks, "
               "`mbs_models.parameters.geometry_inconsistencies`):\n\n" + "\n".join(notes) if notes else "")
            + f"\n\nWith `{base.preset}`, f1 {trend} from {fixed(f1[0], 1)} to {fixed(f1[-1], 1)} Hz over "
            f"{number(base.rows[0].value)}–{number(base.rows[-1].value)} {base.unit}.{caveat}{note}\n\n"
            + files.figure(name, f"{parameter} study" + (" (infeasible rows hatched)" if infeasible else ""))
        )
    load = next(iter(data.studies.values()))[0].reference_thread_load_n
    return (
        "## Parameter studies (predictions; the study's Tables 4 and 5 are held out)\n\n"
        "K_H: series tangent stiffness per thread at the design's axial preload; K_H(Q_ref): at the fixed normal load "
        f"{number(load)} N (the design's own load per thread); K_ax: Hertz assembly axial stiffness. Each row changes only the "
        "studied parameter and what the geometry forces (docs/model.md). 'geometry': **infeasible** marks a row whose "
        "design cannot be built (e.g. overlapping rollers; it is computed anyway), 'warning' one whose design is "
        "inconsistent but not impossible (e.g. roller and nut helix angles that differ, so that the rollers would migrate "
        "axially).\n\n"
        + "\n\n".join(parts)
    )


# -- cross-check --------------------------------------------------------------------------
def crosscheck_section(data: Any, files: Files) -> str:
    c = data.crosscheck
    files.json("crosscheck.json", "Exudyn linearisation against the linear FE model (`prsa crosscheck --json`)", c.to_dict())
    d = c.to_dict()
    rows = [[i + 1, c.labels[i], fixed(c.linear_hz[i], 3), fixed(c.exudyn_hz[i], 3), percent(d["rel_diff"][i], 4),
             scientific_percent(d["same_element_rel_diff"][i])] for i in range(len(c.labels))]
    worst = max(abs(x) for x in d["rel_diff"])
    lumping = ""
    if c.per_thread_hz is not None:
        lumping = ("\n\nLumping against one contact per thread (linear model): "
                   + ", ".join(percent(x, 3) for x in d["lumping_rel_diff"]) + ".")
    p = c.preload
    return (
        f"## Exudyn model against the linear model (preset {c.preset}, contacts {c.contacts})\n\n"
        f"Exudyn: {c.rollers} rigid rollers, {c.contact_elements} unilateral Hertz spring-dampers along fixed normals (vectorized), "
        f"{c.dof} coordinates, the screw as `{d['beam_element']}` elements; linearised at the preloaded state (static axial "
        f"displacement {fixed(p['displacement_um'], 4)} µm, contact laws {fixed(p['expected_displacement_um'], 4)} µm; "
        f"{p['negative_eigenvalues']} negative eigenvalues). Linear model: roller form, {c.linear_dof} DOF.\n\n"
        + markdown_table(["elastic mode", "label", "linear FE [Hz]", "Exudyn [Hz]", "difference", "same element"], rows)
        + f"\n\nLargest difference {percent(worst, 3)}. 'Same element': the linear model on Exudyn's own beam element "
        "(round-off agreement); the rest of the difference is Exudyn's O(h²) linear beam element against the cubic Timoshenko element."
        + lumping
    )


# -- time-domain FRFs -----------------------------------------------------------------------
def frf_section(data: Any, files: Files) -> str:
    from comparisons.hbm.plots import branch_colours
    from comparisons.frf.plots import plot_backbones, plot_frf_run

    run = data.frf
    spec = data.frf_spec
    files.json("frf.json", "the time-domain FRF run (`prsa frf --json`)", run.to_dict())
    if any(job for job in run.jobs):
        files.datum("frf_run/", "checkpoints and time records of every job (JSON + NPZ)")
    plot_frf_run(run, files.path("frf.png"), data.frf_reference, branch_colours(data.hbm) if data.hbm is not None else None)
    plot_backbones(run, files.path("backbones.png"), data.hbm)
    from comparisons.frf.jobs import CONTACT_LOSS_CAVEAT, JUMP_CAVEAT

    short = {CONTACT_LOSS_CAVEAT: "contacts opened (a)", JUMP_CAVEAT: "jump (b)"}
    peak_rows, csv_rows = [], []
    for s in sorted(run.sweeps(), key=lambda s: (s.mode, s.amplitude_n, s.direction != "up")):
        note = "" if s.completed else f"stopped: {s.message}"
        if s.caveats:
            note = "; ".join(((note,) if note else ()) + tuple(short.get(c, c) for c in s.caveats))
        peak_rows.append([f"f{s.mode} ({s.label})", number(s.amplitude_n), s.direction, fixed(s.natural_frequency_hz, 2),
                          fixed(s.period_corrected_frequency_hz, 2), number(s.damping_ratio), fixed(s.peak_frequency_hz, 2),
                          number(s.response_amplitude_um), yes_no(s.contact_loss), note or "–"])
        csv_rows.append([s.mode, s.label, s.amplitude_n, s.direction, s.natural_frequency_hz, s.damping_ratio,
                         s.peak_frequency_hz, s.response_amplitude_um, s.contact_loss, s.contact_loss_onset_hz, note])
    files.csv("peaks.csv", "identified and peak frequencies of every sweep",
              ["mode", "label", "amplitude_n", "direction", "natural_frequency_hz", "damping_ratio", "peak_frequency_hz",
               "response_amplitude_um", "contact_loss", "contact_loss_onset_hz", "note"], csv_rows)
    amplitudes = ("the given amplitudes " + ", ".join(number(a) for a in spec.amplitudes_n) + " N"
                  if spec.amplitudes_n else
                  "per mode " + ", ".join(number(f) for f in spec.amplitude_fractions) + " × the linear estimate of the force at which "
                  "the first thread contact opens")
    plans = "\n".join(
        f"- f{p.mode} ({p.label}): linear {fixed(p.linear_hz, 2)} Hz, ζ {number(p.damping_ratio)}, band "
        f"{fixed(p.low_hz, 1)}–{fixed(p.high_hz, 1)} Hz, force along {tuple(round(x, 3) for x in p.force_direction)} at "
        f"z = {number(1e3 * spec.force_z_m)} mm, amplitudes {', '.join(number(a) for a in p.amplitudes_n)} N (contact loss "
        f"estimated from {number(p.contact_loss_force_n, 3)} N), time step {number(p.time_step_s * 1e6, 3)} µs"
        for p in run.plans
    )
    jumps = [j for j in run.jumps() if j["detected"]]
    onset = run.contact_loss_onset_n()
    band = f"±{number(100 * spec.band_fraction)} % around each mode" if spec.band_hz is None else \
        f"{number(spec.band_hz[0])}–{number(spec.band_hz[1])} Hz"
    return (
        f"## Nonlinear FRFs (Exudyn time domain, preset {spec.preset}, {data.crosscheck.contact_elements} contacts)\n\n"
        f"Linear sine sweeps {' and '.join(spec.directions)} through {band} at {number(spec.rate_factor)} × the rate limit "
        f"2 (ζ f)², ω h = {number(spec.omega_h)}, free decay of {number(spec.tail_time_constants)} time constants recorded. "
        "Per sweep: the whole-record FFT-ratio FRF with a single-mode fit (natural frequency, damping), the tracking-filter "
        "envelope (peak frequency and first-harmonic response amplitude), and contact loss (any thread contact force "
        f"reaching 0). Amplitudes: {amplitudes}. Response on the screw axis at the last engaged thread. Screw: "
        + (f"reduced by component modes ({spec.screw_modes} normal modes + static corrections, docs/exudyn.md)"
           if getattr(spec, "screw", "beam") == "reduced" else "geometrically exact beam elements") + ".\n\n"
        + plans + "\n\n"
        + markdown_table(["mode", "F [N]", "sweep", "f identified [Hz]", "corrected [Hz]", "ζ", "f peak [Hz]", "A [µm]",
                          "contact loss", "note"], peak_rows)
        + "\n\n'corrected': the identified natural frequency corrected for the integrator's period error at the run's step "
        "(mbs_models.integrator). (a) " + CONTACT_LOSS_CAVEAT + ". (b) " + JUMP_CAVEAT + "."
        + "\n\nJumps (up and down sweeps part beyond the small-amplitude split): "
        + (", ".join(f"f{j['mode']} at {number(j['amplitude_n'])} N (peaks {fixed(j['up_peak_hz'], 1)} / {fixed(j['down_peak_hz'], 1)} Hz)"
                     for j in jumps) if jumps else "none")
        + ". Contact loss from: " + ", ".join(f"f{m}: {'–' if v is None else number(v) + ' N'}" for m, v in onset.items())
        + (". Incomplete jobs: " + ", ".join(f"f{m} at {number(a)} N" for m, a in run.missing) if run.missing else "")
        + ".\n\n" + files.figure("frf.png", "time-domain FRFs") + "\n\n" + files.figure("backbones.png", "sweep backbones")
        + "\n\n" + small_amplitude_text(data)
    )


#: A time-domain run is small-amplitude (linear) if its force is at most this fraction of
#: its mode's linear contact-loss force estimate, every sweep completed and no thread
#: contact opened.  The report's small level is 0.05 (``REPORT_AMPLITUDE_FRACTIONS``):
#: on the default design the harmonic balance there moves the peaks by 0.03-0.05 %,
#: against 0.3-0.7 % at the 0.4 level and 1.7-8.7 % at the contact-loss level.
SMALL_AMPLITUDE_FRACTION = 0.1


def small_amplitude_job(run: Any, plan: Any) -> Any | None:
    """The smallest-force job of ``plan``'s mode that is small-amplitude
    (:data:`SMALL_AMPLITUDE_FRACTION`), or None when the run has none."""
    for job in sorted((j for j in run.jobs if j.mode == plan.mode), key=lambda j: j.amplitude_n):
        sweeps = [s for s in run.sweeps(plan.mode) if s.amplitude_n == job.amplitude_n]
        if (job.amplitude_n <= SMALL_AMPLITUDE_FRACTION * plan.contact_loss_force_n and sweeps
                and all(s.completed and not s.contact_loss and not s.caveats for s in sweeps)):
            return job
    return None


def _small_amplitude_rows(data: Any) -> list[list[Any]]:
    run = data.frf
    rows = []
    for plan in run.plans:
        job = small_amplitude_job(run, plan)
        if job is None:
            continue
        sweeps = [s for s in job.sweeps if s.natural_frequency_hz is not None]
        if not sweeps:
            continue
        f_id = float(np.mean([s.natural_frequency_hz for s in sweeps]))
        f_exu = job.exudyn_frequency_hz(None if plan.mode == 1 else "axial", near_hz=plan.linear_hz)
        ratio = None
        first = sweeps[0]
        if first.frf is not None and plan.mode in data.frf_reference:
            f_ref, h_ref = data.frf_reference[plan.mode]
            h = first.frf.response_per_force
            k = int(np.argmax(np.abs(h)))
            ratio = float(np.abs(h[k]) / np.interp(first.frf.frequency_hz[k], f_ref, np.abs(h_ref))) - 1.0
        rows.append([f"f{plan.mode} ({plan.label})", number(job.amplitude_n), fixed(f_id, 2), fixed(f_exu, 2),
                     fixed(plan.linear_hz, 2), percent(None if f_exu is None else f_id / f_exu - 1, 3),
                     percent(f_id / plan.linear_hz - 1, 3), percent(ratio),
                     number(STUDY_MODEL_HZ[plan.mode - 1]), number(STUDY_EXPERIMENT_HZ[plan.mode - 1])])
    return rows


def small_amplitude_text(data: Any) -> str:
    """The small-amplitude subsection: the table of the runs that are small-amplitude,
    and what the run lacks (no contact-loss run is shown as a small-amplitude result)."""
    run = data.frf
    rows = _small_amplitude_rows(data)
    shown = {int(r[0][1]) for r in rows}
    missing = [p for p in run.plans if p.mode not in shown]
    criterion = (f"a force of at most {number(SMALL_AMPLITUDE_FRACTION)} × the mode's linear contact-loss estimate, "
                 "every sweep completed and no thread contact opened")
    lack = ""
    if missing:
        forces = "; ".join(
            f"f{p.mode} ({p.label}) at " + (", ".join(f"{number(j.amplitude_n)} N" for j in sorted(
                (j for j in run.jobs if j.mode == p.mode), key=lambda j: j.amplitude_n)) or "no finished force")
            + f" (contact-loss estimate {number(p.contact_loss_force_n, 3)} N)" for p in missing)
        lack = (("No" if not rows else "For " + ", ".join(f"f{p.mode}" for p in missing) + " no")
                + f" time-domain run of this report is small-amplitude: {forces}. These sweeps are not in the linear range, "
                "so their identified frequencies are not set against the linear models or the study's experiment. The "
                "linear-range frequencies of the model are the linear FE modes and the harmonic balance at its smallest "
                "force, above" + (" (`prsa report` without `--quick` runs the small forces too)" if data.quick else "") + ".")
    table = ""
    if rows:
        table = markdown_table(["mode", "F [N]", "f identified [Hz]", "Exudyn linearised [Hz]", "linear FE [Hz]",
                                "vs Exudyn lin.", "vs linear FE", "\\|H\\| peak vs linear FE", "study model [Hz]",
                                "study experiment [Hz]"], rows) + "\n\n"
    return ("### Small amplitude against the linear models and the study\n\n"
            f"Small-amplitude (linear) runs only: {criterion}.\n\n" + table + lack).rstrip()


# -- verification ---------------------------------------------------------------------------
def verification_section(data: Any, files: Files) -> str:
    v = data.verification
    d = v.to_dict()
    files.json("verify_hertz_oscillator.json", "the Hertz-oscillator verification (`prsa verify hertz-oscillator --json`)", d)
    rows = [
        ["f0 from the sweep FRF [Hz]", fixed(d["f0_identified_hz"], 3), fixed(d["f0_expected_hz"], 3), percent(d["f0_error"], 3)],
        ["f0, Exudyn linearisation [Hz]", fixed(d["exudyn_linear_hz"], 3), fixed(d["f0_expected_hz"], 3),
         percent(d["exudyn_linear_hz"] / d["f0_expected_hz"] - 1, 4)],
        ["backbone c in f/f0 = 1 − c (A/δ0)², sweeps", number(d["backbone_coefficient"]), number(1 / 24), percent(d["backbone_coefficient_error"], 1)],
        ["backbone c, harmonic balance (NNM)", number(d["hb_backbone_coefficient"]), number(1 / 24), percent(d["hb_backbone_coefficient_error"], 1)],
        ["jump at the highest level", yes_no(d["jump_detected"]), "yes", "–"],
        ["HB folds at the jump level [Hz]", ", ".join(fixed(f, 1) for f in d["hb_jump_folds_hz"]) or "none", "two", "–"],
    ]
    c = d["configuration"]
    return (
        "## Analytic verification: a mass on one preloaded Hertz contact\n\n"
        f"The sweep/FFT pipeline in the production configuration of `prsa frf` ({c['user_function']} contacts, spectral radius "
        f"{number(c['spectral_radius'])}, Newton {number(c['relative_tolerance'])} / {number(c['absolute_tolerance'])} N, "
        f"ω h = {number(c['omega_h'])}, the rate 2 (ζ f)² × {number(c['rate_factor'])}; it differs in its narrower band and one "
        "degree of freedom, comparisons/studies/verify.py), and the same oscillator by harmonic balance. The sweep's f0 carries the "
        "integrator's period error at ω h; the sweeps' backbone coefficient their rate bias, which the HB does not have.\n\n"
        + markdown_table(["quantity", "computed", "closed form", "error"], rows)
    )


# -- the whole report -------------------------------------------------------------------------
def _numbered(number_: int, text: str) -> str:
    """``## Title`` -> ``## <n>. Title`` (sections are numbered in the order shown)."""
    return text.replace("## ", f"## {number_}. ", 1) if text.startswith("## ") else text


def render(data: Any, out: Path, command: str) -> Path:
    files = Files(out)
    sections = [
        design_section(data, files),
        stiffness_section(data, files),
    ]
    if data.chain is not None:
        from comparisons.report.chain_sections import chain_section

        sections.append(chain_section(data, files))
    sections += [
        modes_section(data, files),
        studies_section(data, files),
        crosscheck_section(data, files),
    ]
    if data.hbm is not None:
        from comparisons.report.hbm_sections import hbm_section

        text = hbm_section(data, files)
        if getattr(data, "predictive", None) is not None:
            from comparisons.report.predictive_sections import predictive_section

            text += "\n\n" + predictive_section(data, files)
        sections.append(text)
    if getattr(data, "quasiperiodic", None) is not None:
        from comparisons.report.quasiperiodic_sections import quasiperiodic_section

        sections.append(quasiperiodic_section(data, files))
    sections.append(frf_section(data, files))
    if data.readings is not None:
        from comparisons.report.hbm_sections import readings_section

        sections.append(readings_section(data, files))
    if data.tolerance is not None:
        from comparisons.report.tolerance_sections import tolerance_section

        sections.append(tolerance_section(data, files))
    if data.actuator is not None:
        from comparisons.report.actuator_sections import actuator_section

        sections.append(actuator_section(data, files))
    if data.verification is not None:
        sections.append(verification_section(data, files))
    timings = ", ".join(f"{k} {v:.0f} s" for k, v in data.timings_s.items() if k != "total")
    total = data.timings_s.get("total")
    header = (
        "# PRSA dynamics report\n\n"
        f"Computed by `{command}`" + (f" in {total:.0f} s" if total is not None else "") + f" on {platform.machine()} ({timings})."
    )
    listing = (
        "## Files\n\nFigures:\n\n" + "\n".join(f"- `{name}`: {what}" for name, what in files.figures)
        + "\n\nData:\n\n" + "\n".join(f"- `{name}`: {what}" for name, what in files.data)
    )
    sections = [_numbered(k, text) for k, text in enumerate(sections, start=1)]
    path = out / "report.md"
    path.write_text(header + "\n\n" + "\n\n".join(sections) + "\n\n" + listing + "\n")
    return path
