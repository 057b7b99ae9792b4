"""The report's tolerance section: one tolerance class sampled on the design
(:mod:`comparisons.tolerance`, docs/tolerance.md).

:func:`compute_tolerance` runs ``prsa tolerance --class G3 --samples 100 --seed 0 --job
stiffness`` serially (about 15-35 ms per sample) into a temporary directory and returns its
:class:`comparisons.tolerance.run.ToleranceResult`; :func:`tolerance_section` writes
``tolerance_samples.csv`` and the tolerance package's histogram figure
(:func:`comparisons.tolerance.plots.plot_histograms`) and returns the Markdown.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from mbs_models.parameters import PRSADesign
from mbs_models.tolerance_classes import LIMIT_IN_SIGMA, SOURCE, sampled_fields

from comparisons.output.tables import markdown_table, number

#: The report's study: one class, a sample count that keeps the report within its time, seed 0.
REPORT_TOLERANCE_CLASS = "G3"
REPORT_TOLERANCE_SAMPLES = 100
REPORT_TOLERANCE_SEED = 0
REPORT_TOLERANCE_JOB = "stiffness"

#: The per-sample results of the stiffness job as the table shows them: (quantity, unit).
RESULT_ROWS = {
    "axial_stiffness_n_per_um": ("end-to-end axial stiffness (zone)", "N/µm"),
    "screw_thread_max_to_mean": ("thread load max/mean, screw side", "–"),
    "nut_thread_max_to_mean": ("thread load max/mean, nut side", "–"),
    "roller_max_to_mean": ("roller load max/mean", "–"),
    "screw_max_contact_load_n": ("largest contact normal load, screw side", "N"),
    "nut_max_contact_load_n": ("largest contact normal load, nut side", "N"),
    "screw_max_pressure_mpa": ("largest Hertz pressure, screw side", "MPa"),
    "nut_max_pressure_mpa": ("largest Hertz pressure, nut side", "MPa"),
    "max_pressure_mpa": ("largest Hertz pressure", "MPa"),
    "open_contacts": ("open loaded-flank contacts", "count"),
    "unloaded_rollers": ("rollers carrying nothing", "count"),
}


def compute_tolerance(design: PRSADesign, samples: int = REPORT_TOLERANCE_SAMPLES) -> Any:
    """The report's tolerance study of ``design`` (module docstring), serial."""
    from comparisons.tolerance.run import run_tolerance
    from comparisons.tolerance.spec import make_tolerance_spec

    spec = make_tolerance_spec(REPORT_TOLERANCE_CLASS, samples, REPORT_TOLERANCE_SEED, REPORT_TOLERANCE_JOB, base=design,
                               base_source="the report's design")
    with tempfile.TemporaryDirectory(prefix="prsa-report-tolerance-") as tmp:
        return run_tolerance(spec, Path(tmp) / "study", engine="serial", figures=False)


def tolerance_section(data: Any, files: Any) -> str:
    """The tolerance section (module docstring)."""
    from comparisons.sweeps.run import table_csv
    from comparisons.tolerance.plots import plot_histograms

    result = data.tolerance
    spec = result.spec
    tclass = spec.tolerance_class
    base = spec.base
    length_m = base.threads_per_roller * base.thread_pitch_m
    files.path("tolerance_samples.csv").write_text(table_csv(spec.columns(), result.rows()))
    files.datum("tolerance_samples.csv", f"tolerance class {tclass.name}: every sample's sampled errors [µm] and results "
                "(`prsa tolerance` samples.csv)")
    figure = ""
    if result.done:
        plot_histograms(spec, result.outcomes, result.nominal, files.path("tolerance_histograms.png"))
        figure = "\n\n" + files.figure("tolerance_histograms.png", f"tolerance class {tclass.name}: histograms of the "
                                       "per-sample results with P5 / P50 / P95 and the nominal design")
    lead = tclass.lead_limit_um(length_m)
    start = tclass.start_offset_limit_um
    counts = {"screw_lead_error_um": "1", "nut_lead_error_um": "1", "roller_pitch_error_um": f"{base.roller_count} (one per roller)",
              "screw_start_offsets_um": f"{base.screw_starts} (one per start)" if base.screw_starts > 1 else "0 (single start)",
              "nut_start_offsets_um": f"{base.nut_starts} (one per start)" if base.nut_starts > 1 else "0 (single start)"}
    limits = {"screw_lead_error_um": lead, "nut_lead_error_um": lead, "roller_pitch_error_um": lead,
              "screw_start_offsets_um": start, "nut_start_offsets_um": start}
    deviation_rows = [[f"`{name}`", counts[name], f"±{number(limits[name], 4)}", number(limits[name] / LIMIT_IN_SIGMA, 4)]
                      for name in sampled_fields()]
    table = result.percentiles()
    nominal = result.nominal or {}
    rows = []
    for column, (quantity, unit) in RESULT_ROWS.items():
        values = table.get(column)
        if values is None:
            continue
        rows.append([quantity, unit] + [number(values[k], 5) for k in ("p5", "p50", "p95")] + [number(nominal.get(column), 5)])
    worst = result.worst_sample()
    worst_text = ""
    if worst is not None:
        worst_text = (f" The worst sample (largest contact pressure) is sample {worst}: "
                      f"{number(result.outcomes[worst]['result']['max_pressure_mpa'], 5)} MPa.")
    failures = result.failures()
    failed = ("" if not failures else
              f" Failed samples: {len(failures)} (first: sample {failures[0]['sample']}, {failures[0]['error']}).")
    own = base.errors.nonzero_dict()
    return (
        f"## Manufacturing errors: tolerance class {tclass.name}\n\n"
        f"`prsa tolerance --class {tclass.name} --samples {spec.samples} --seed {spec.seed} --job {spec.job}` "
        "(docs/tolerance.md), run serially: each sample's lead and start errors drawn at random (seeded per sample), "
        "entered as per-contact gaps of the three-body load share, solved at the axial load "
        f"{number(spec.axial_load_n)} N. {result.done} of {spec.samples} samples done, {result.failed} failed."
        + failed + "\n\n"
        f"**The class** (ISO 3408-3 grade {tclass.iso_grade}): e_p = {number(tclass.e_p_um)} µm, v_300p = "
        f"{number(tclass.v_300p_um)} µm, v_2πp = {number(tclass.v_2pi_p_um)} µm. Lead deviations are limited to "
        f"v_300p L_e / 300 mm over the engaged length L_e = {number(length_m * 1e3, 4)} mm, start offsets to v_2πp / 2; "
        f"every value is normal with σ = limit / {LIMIT_IN_SIGMA:g}, truncated at the limit. Source: {SOURCE}.\n\n"
        + markdown_table(["sampled error", "values per sample", "limit [µm]", "σ [µm]"], deviation_rows)
        + ("\n\nThe design's own errors are kept in every sample: " + ", ".join(f"`{k}` = {v}" for k, v in own.items())
           + "." if own else "")
        + "\n\nPercentiles over the done samples, and the nominal design (no sampled errors):\n\n"
        + markdown_table(["quantity", "unit", "P5", "P50", "P95", "nominal"], rows)
        + f"\n\nThe open contacts are counted among the {2 * base.roller_count * base.threads_per_roller} loaded-flank "
        f"contacts ({base.roller_count} rollers × {base.threads_per_roller} threads × screw and nut side).{worst_text}"
        + figure
    )
