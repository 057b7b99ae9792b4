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
