"""``prsa report --quick`` on a small non-default design: sections, figures, data files,
and the design values it states are the file's."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from comparisons.cli.main import main
from mbs_models.design_files import load_design

DESIGN = """\
threads_per_roller = 5
roller_length_mm = 2.0
contact_angle_deg = 40.0
axial_preload_n = 4000.0
"""

SECTIONS = (
    "Design", "Thread-contact stiffness", "Linear FE modes", "Parameter studies", "Exudyn model against the linear model",
    "Steady-state nonlinear FRFs (harmonic balance)", "Nonlinear FRFs (Exudyn time domain", "Files",
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    params = root / "small.toml"
    params.write_text(DESIGN)
    out = root / "out"
    out.mkdir()
    (out / "stale.png").write_bytes(b"an older run's figure")  # must not survive: no mixing of runs
    assert main(["report", "--quick", "--params", str(params), "--out", str(out)]) == 0
    return out, (out / "report.md").read_text(), load_design(params)


def test_sections_in_order(report):
    _, text, _ = report
    positions = [text.find("## Files" if s == "Files" else ". " + s) for s in SECTIONS]
    assert all(p >= 0 for p in positions), [s for s, p in zip(SECTIONS, positions) if p < 0]
    assert positions == sorted(positions)
    numbers = [int(n) for n in re.findall(r"^## (\d+)\. ", text, flags=re.M)]
    assert numbers == list(range(1, len(numbers) + 1))


def test_every_figure_and_data_file_is_listed_and_exists(report):
    out, text, _ = report
    listing = text[text.index("## Files"):]
    listed = set(re.findall(r"^- `([^`]+)`", listing, flags=re.M))
    images = set(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text))
    assert images and images <= listed
    for name in listed:
        assert (out / name.rstrip("/")).exists(), name
    pngs = {p.name for p in out.glob("*.png")}
    assert pngs == images  # no orphan figures, no figure missing
    for name in ("design.toml", "stiffness.json", "modes.csv", "crosscheck.json", "frf.json", "peaks.csv", "hbm.json"):
        assert name in listed
    assert not (out / "stale.png").exists()


def test_the_design_values_stated_are_the_files(report):
    out, text, design = report
    assert "A modified design (not the study's Table 1)" in text
    row = lambda name: re.search(rf"^\| {re.escape(name)} \| ([^|]+) \|", text, flags=re.M).group(1).strip()  # noqa: E731
    assert float(row("contact angle β (from the radial plane)")) == pytest.approx(math.degrees(design.contact_angle_rad))
    assert float(row("axial preload")) == pytest.approx(design.axial_preload_n)
    assert row("rollers n × engaged threads m") == f"{design.roller_count} × {design.threads_per_roller}"
    assert float(row("roller radius r_r")) == pytest.approx(1e3 * design.roller_radius_m)
    assert float(row("thread pitch P = L_r / m")) == pytest.approx(1e3 * design.thread_pitch_m)
    assert load_design(out / "design.toml") == design
    # the mesh stated is this design's (not the study's 97 elements / 490 DOF)
    assert "| study | 27 | 140 | timoshenko |" in text


def test_formatting(report):
    _, text, _ = report
    assert "-0.0 %" not in text and "-0.00 %" not in text
    assert not re.search(r"\b(True|False)\b", text)
    assert " um" not in text and "+-" not in text


def test_background_readings_equal_the_in_process_ones() -> None:
    """The report computes the compliance readings' HB runs in its background process
    (spawned, pickled results): the same branches as in this process, and the task's
    own wall time is reported."""
    from comparisons.hbm.solve import HBMSpec
    from comparisons.report.hbm_sections import reading_runs
    from comparisons.report.job import _background_readings, _start_in_background, _with_wall_time
    from comparisons.runtime.workers import terminate
    from tests.reduced import REDUCED

    spec = HBMSpec(modes=1, amplitudes_n=(1e-3,))
    here = reading_runs(REDUCED, spec)
    pool, (future,) = _start_in_background((_background_readings, (REDUCED, spec)))
    try:
        there, wall_s = _with_wall_time(future)
    finally:
        terminate(pool)
    assert wall_s > 0.0
    assert set(there) == set(here) == {"Hertz in series with a linear spring"}
    for name in here:
        a, b = here[name].branches, there[name].branches
        assert len(a) == len(b) and len(a) >= 1
        for x, y in zip(a, b):
            assert x.branch.completed and y.branch.completed
            np.testing.assert_allclose(y.branch.response_amplitude, x.branch.response_amplitude, rtol=1e-12)
            np.testing.assert_allclose(y.frequency_hz, x.frequency_hz, rtol=1e-12)


# -- the numbers set against the study's experiment, against independent computations -------
#: The study's numbers, copied from its text (the reference study: model 182 / 781 Hz,
#: experiment 195 / 747 Hz), not from the package's constants.
STUDY_MODEL = (182.0, 781.0)
STUDY_EXPERIMENT = (195.0, 747.0)


def _table_row(text: str, first_cell: str) -> list[str]:
    match = re.search(rf"^\| {re.escape(first_cell)} \|(.*)\|$", text, flags=re.M)
    assert match, first_cell
    return [first_cell] + [c.strip() for c in match.group(1).split("|")]


def _percent(cell: str) -> float:
    return float(cell.replace("%", "").replace("+", "").strip())


def _independent_f1_f2(design, preset: str) -> tuple[float, float]:
    """f1 (lowest elastic) and f2 (lowest mode whose screw motion is mostly axial) of the
    preset's linear model, by a dense eigen-solution of its own (not ``solve_modes`` and
    its energy labels): screw nodes carry (ux, uy, uz, rx, ry)."""
    import scipy.linalg

    from mbs_models.linear import build_linear_model
    from mbs_models.presets import get_preset

    model = build_linear_model(design, get_preset(preset).options)
    m, k = model.reduced()
    values, vectors = scipy.linalg.eigh(k, m)
    f = np.sqrt(np.clip(values, 0.0, None)) / (2 * np.pi)
    shapes = np.zeros((model.layout.total, values.size))
    shapes[model.free] = vectors
    screw = shapes[: model.layout.screw_dofs].reshape(-1, 5, values.size)
    axial = np.sum(screw[:, 2] ** 2, axis=0)
    lateral = np.sum(screw[:, 0] ** 2 + screw[:, 1] ** 2, axis=0)
    elastic = f > 1.0  # rigid-body modes are at round-off (well below 1 Hz)
    f1 = float(f[elastic][0])
    f2 = float(f[elastic & (axial > 4.0 * lateral)][0])
    return f1, f2


def test_modes_table_against_the_study_experiment_is_independent(report):
    """The modes table's f1, f2 and their deviations from the study's model and experiment,
    against an eigen-solution of their own and the study's numbers from its text."""
    _, text, design = report
    section = text[text.index("Linear FE modes"):text.index("Parameter studies")]
    for preset in ("study", "study-calibrated", "study-calibrated-support"):
        cells = _table_row(section, preset)
        f1, f2 = _independent_f1_f2(design, preset)
        assert float(cells[4]) == pytest.approx(f1, abs=0.051)
        assert float(cells[5]) == pytest.approx(f2, abs=0.051)
        for cell, value, study in ((cells[6], f1, STUDY_MODEL[0]), (cells[7], f2, STUDY_MODEL[1]),
                                   (cells[8], f1, STUDY_EXPERIMENT[0]), (cells[9], f2, STUDY_EXPERIMENT[1])):
            assert _percent(cell) == pytest.approx(100 * (value / study - 1), abs=0.051), (preset, cell)
    assert f"{STUDY_EXPERIMENT[0]:g} / {STUDY_EXPERIMENT[1]:g} Hz (experiment)" in section


def test_quick_report_sets_no_contact_loss_run_against_the_experiment(report):
    """``--quick`` runs only the contact-loss force of each mode: the small-amplitude table
    is not built from those runs, and the report says there is none."""
    _, text, _ = report
    section = text[text.index("### Small amplitude"):text.index("## Files")]
    assert "No time-domain run of this report is small-amplitude" in section
    assert "study experiment [Hz]" not in section and "f identified" not in section
    assert "contact-loss estimate" in section


def test_roller_radius_study_marks_the_infeasible_rows(report):
    """The 4.5 mm row (11 rollers overlap: 2 (r_s + r_r) sin(pi / n) < 2 r_r) is marked
    infeasible in the table, the notes and the CSV; the others are not."""
    out, text, design = report
    section = text[text.index("### roller-radius"):text.index("Exudyn model against")]
    for value in ("2.5", "3", "3.5", "4", "4.5"):
        r_r = float(value) * 1e-3
        overlap = 2 * (design.screw_radius_m + r_r) * math.sin(math.pi / design.roller_count) <= 2 * r_r
        geometry = _table_row(section, value)[-1]
        assert geometry.startswith("**infeasible**") == overlap, (value, geometry)
    assert "**infeasible**: 11 rollers of radius 4.5 mm overlap" in section
    assert "Over the feasible rows" in section
    import csv

    rows = list(csv.DictReader((out / "study_roller-radius.csv").open()))
    assert [r["feasible"] for r in rows] == ["True", "True", "True", "True", "False"]
    assert "overlap" in rows[-1]["warnings"]


def test_modes_table_of_table_1_against_the_study_experiment(tmp_path):
    """The same check on the study's own design (Table 1), the run the README quotes:
    the modes section rendered from ``modes_report``, against an eigen-solution of its own."""
    from types import SimpleNamespace

    from comparisons.report.job import MODE_PRESETS
    from comparisons.report.sections import Files, modes_section
    from comparisons.studies.modes import modes_report
    from mbs_models.parameters import PRSADesign

    design = PRSADesign()
    data = SimpleNamespace(modes={p: modes_report(design, p, count=12) for p in MODE_PRESETS})
    section = modes_section(data, Files(tmp_path))
    for preset in MODE_PRESETS:
        cells = _table_row(section, preset)
        f1, f2 = _independent_f1_f2(design, preset)
        assert (float(cells[4]), float(cells[5])) == (pytest.approx(f1, abs=0.051), pytest.approx(f2, abs=0.051))
        assert _percent(cells[8]) == pytest.approx(100 * (f1 / STUDY_EXPERIMENT[0] - 1), abs=0.051)
        assert _percent(cells[9]) == pytest.approx(100 * (f2 / STUDY_EXPERIMENT[1] - 1), abs=0.051)
    calibrated = _table_row(section, "study-calibrated")
    assert (calibrated[8], calibrated[9]) == ("-6.7 %", "+4.6 %")  # 182 / 195 - 1, 781 / 747 - 1
