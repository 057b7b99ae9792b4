"""The report's stiffness-chain, tolerance and actuator sections: present in ``prsa report
--quick`` on Table 1, their files written, and their numbers against independent
computations of the same quantities (the underlying functions called here directly, the
sums, percentiles and closed forms done here).
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest

from comparisons.cli.main import main
from mbs_models.parameters import PRSADesign

DESIGN = PRSADesign()
#: The study's measured frequencies, copied from its text (not the package's constants).
STUDY_EXPERIMENT = (195.0, 747.0)
NEW_FILES = ("stiffness_chain.json", "stiffness_chain.png", "tolerance_samples.csv", "tolerance_histograms.png",
             "actuator.json", "actuator_bode.png")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"
    assert main(["report", "--quick", "--out", str(out)]) == 0
    return out, (out / "report.md").read_text()


def _section(text: str, title: str) -> str:
    start = text.index(title)
    end = text.find("\n## ", start)
    return text[start:end]


def _row(section: str, first_cell: str) -> list[str]:
    match = re.search(rf"^\| {re.escape(first_cell)} \|(.*)\|$", section, flags=re.M)
    assert match, first_cell
    return [c.strip() for c in match.group(1).split("|")]


def _value(cell: str) -> float:
    """The first number of a cell (``**2141.3**``, ``1.699 (+13.2 %)``, ``90.5 %``)."""
    match = re.search(r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?", cell.replace("*", ""))
    assert match, cell
    return float(match.group(0))


def _series(*k: float) -> float:
    return 1.0 / sum(0.0 if math.isinf(x) else 1.0 / x for x in k)


# -- presence, order and files -----------------------------------------------------------------
def test_sections_present_in_order_with_their_files(report):
    out, text = report
    titles = ["Thread-contact stiffness", "Stiffness chain (threads to supports)", "Linear FE modes",
              "Manufacturing errors: tolerance class G3", "In the actuator: motor, lead and efficiency", "## Files"]
    positions = [text.find(t) for t in titles]
    assert all(p >= 0 for p in positions), [t for t, p in zip(titles, positions) if p < 0]
    assert positions == sorted(positions)
    listing = text[text.index("## Files"):]
    listed = set(re.findall(r"^- `([^`]+)`", listing, flags=re.M))
    images = set(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text))
    for name in NEW_FILES:
        assert name in listed and (out / name).stat().st_size > 0, name
        if name.endswith(".png"):
            assert name in images and (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the timing line names the new parts
    assert "stiffness chain" in text.splitlines()[2] and "tolerance study" in text.splitlines()[2]


# -- 1. stiffness chain ----------------------------------------------------------------------------
def test_chain_table_against_its_links_and_sums(report):
    from mbs_models.load_share import three_body_from_design
    from mbs_models.stiffness_chain import stiffness_chain

    out, text = report
    section = _section(text, "Stiffness chain (threads to supports)")
    saved = json.loads((out / "stiffness_chain.json").read_text())
    load = DESIGN.axial_preload_n
    for column, design in ((2, DESIGN), (3, replace(DESIGN, tooth_compliance="closed-form"))):
        chain = stiffness_chain(design, load)
        zone_links, series_links = [], []
        for link in chain.links:
            cells = _row(section, f"`{link.name}`")
            assert cells[0] == ("yes" if link.load_dependent else "no") and cells[1] == ("yes" if link.in_series else "no")
            if math.isinf(link.stiffness_n_per_m):
                assert cells[column] == "rigid"
            else:
                assert _value(cells[column]) == pytest.approx(link.stiffness_n_per_m * 1e-6, rel=6e-5), link.name
            (series_links if link.in_series else zone_links).append(link.stiffness_n_per_m)
        # a few links from the design's own data
        area = math.pi * DESIGN.screw_radius_m**2
        length = DESIGN.threads_per_roller * DESIGN.thread_pitch_m
        assert chain.link("screw_body").stiffness_n_per_m == pytest.approx(
            DESIGN.screw_material.youngs_modulus_pa * area / length, rel=1e-12)
        assert chain.link("screw_support").stiffness_n_per_m == DESIGN.screw_bearing_axial_stiffness_n_per_m
        zone = three_body_from_design(design, load).axial_stiffness_n_per_m
        catalogue = _series(*zone_links)
        total = _series(zone, *series_links)
        assert _value(_row(section, "**zone (solved three-body)**")[column]) == pytest.approx(zone * 1e-6, rel=6e-5)
        assert _value(_row(section, "catalogue series sum of the zone's links")[column]) == pytest.approx(
            catalogue * 1e-6, rel=6e-5)
        assert _value(_row(section, "**total** (zone in series with the series links)")[column]) == pytest.approx(
            total * 1e-6, rel=6e-5)
        key = "chain" if column == 2 else "closed_form_teeth_chain"
        assert saved[key]["total"] == pytest.approx(total * 1e-6, rel=1e-9)
        assert saved[key]["zone_n_per_um"] == pytest.approx(zone * 1e-6, rel=1e-9)
    # the numbers docs/stiffness_chain.md quotes for Table 1
    assert _value(_row(section, "**total** (zone in series with the series links)")[2]) == pytest.approx(226.2, abs=0.05)
    assert _value(_row(section, "**zone (solved three-body)**")[3]) == pytest.approx(1723.9, abs=0.05)


def test_chain_load_shares_against_the_solved_loads(report):
    from mbs_models.load_share import thread_load_share

    out, text = report
    section = _section(text, "Stiffness chain (threads to supports)")
    for name, share in (("two-bar (`elastic`)", "elastic"), ("three-body", "three-body")):
        solved = thread_load_share(replace(DESIGN, load_share=share), DESIGN.axial_preload_n)
        screw, nut = solved.screw_side_normal_loads_n, solved.nut_side_normal_loads_n
        cells = _row(section, name)
        assert _value(cells[0]) == pytest.approx(np.max(screw) / np.mean(screw), rel=6e-5)
        assert _value(cells[1]) == pytest.approx(np.max(nut) / np.mean(nut), rel=6e-5)
    # docs/stiffness_chain.md: 1.5005 / 1.5005 and 1.6990 / 1.2732 at 5 kN
    assert _value(_row(section, "three-body")[0]) == pytest.approx(1.6990, abs=1e-4)
    assert _value(_row(section, "three-body")[1]) == pytest.approx(1.2732, abs=1e-4)
    saved = json.loads((out / "stiffness_chain.json").read_text())["load_share"]
    assert saved["three_body"]["nut_side_max_to_mean"] == pytest.approx(_value(_row(section, "three-body")[1]), rel=6e-5)


def test_chain_physical_preset_against_the_experiment(report):
    from mbs_models.presets import PHYSICAL_IDENTIFIED_UNAVAILABLE, get_preset, swing_and_axial_hz

    out, text = report
    section = _section(text, "Stiffness chain (threads to supports)")
    f1, f2 = swing_and_axial_hz(DESIGN, get_preset("physical").options)
    stated = re.search(r"f1 = ([\d.]+) Hz.*f2 = ([\d.]+) Hz.*: ([-+][\d.]+) % and ([-+][\d.]+) %", section)
    assert stated
    assert float(stated.group(1)) == pytest.approx(f1, rel=6e-5) and float(stated.group(2)) == pytest.approx(f2, rel=6e-5)
    assert float(stated.group(3)) == pytest.approx(100 * (f1 / STUDY_EXPERIMENT[0] - 1), abs=0.051)
    assert float(stated.group(4)) == pytest.approx(100 * (f2 / STUDY_EXPERIMENT[1] - 1), abs=0.051)
    assert "measured 195 / 747 Hz" in section
    assert "`physical-identified`" in section and "no single support parameter" in section
    assert "no single support parameter" in PHYSICAL_IDENTIFIED_UNAVAILABLE
    saved = json.loads((out / "stiffness_chain.json").read_text())["physical_preset"]
    assert saved["f1_hz"] == pytest.approx(f1, rel=1e-9) and saved["f2_hz"] == pytest.approx(f2, rel=1e-9)


# -- 2. tolerance -----------------------------------------------------------------------------------
def _independent_tolerance_samples(count: int = 100) -> list[dict[str, float]]:
    """Each sample drawn and solved here: the class's seeded errors, the three-body share
    with them as gaps, its stiffness, load ratios and largest pressure."""
    from mbs_models.load_share import three_body_from_design
    from mbs_models.tolerance_classes import get_tolerance_class, sample_errors

    g3 = get_tolerance_class("G3")
    base = replace(DESIGN, load_share="three-body")
    meshing = base.thread_meshing()
    out = []
    for k in range(count):
        errors = sample_errors(g3, seed=0, index=k, roller_count=base.roller_count, thread_count=base.threads_per_roller,
                               pitch_m=base.thread_pitch_m, screw_starts=base.screw_starts, nut_starts=base.nut_starts)
        solved = three_body_from_design(replace(base, errors=errors), base.axial_preload_n)
        q_s, q_n = solved.screw_side_normal_loads_n[0], solved.nut_side_normal_loads_n[0]
        thread_s, thread_n = q_s.sum(axis=0), q_n.sum(axis=0)
        roller = q_s.sum(axis=1)
        out.append({
            "axial_stiffness_n_per_um": solved.axial_stiffness_n_per_m * 1e-6,
            "screw_thread_max_to_mean": thread_s.max() / thread_s.mean(),
            "nut_thread_max_to_mean": thread_n.max() / thread_n.mean(),
            "roller_max_to_mean": roller.max() / roller.mean(),
            "max_pressure_mpa": 1e-6 * max(float(meshing.screw_side.max_pressure_pa(q_s.max())),
                                           float(meshing.nut_side.max_pressure_pa(q_n.max()))),
            "open_contacts": float(np.sum(q_s <= 0.0) + np.sum(q_n <= 0.0)),
        })
    return out


def test_tolerance_percentiles_against_samples_solved_here(report):
    out, text = report
    section = _section(text, "Manufacturing errors: tolerance class G3")
    assert "100 of 100 samples done, 0 failed" in section
    samples = _independent_tolerance_samples()
    for quantity, column in (("end-to-end axial stiffness (zone)", "axial_stiffness_n_per_um"),
                             ("thread load max/mean, screw side", "screw_thread_max_to_mean"),
                             ("thread load max/mean, nut side", "nut_thread_max_to_mean"),
                             ("roller load max/mean", "roller_max_to_mean"),
                             ("largest Hertz pressure", "max_pressure_mpa"),
                             ("open loaded-flank contacts", "open_contacts")):
        values = np.array([s[column] for s in samples])
        cells = _row(section, quantity)
        for cell, p in zip(cells[1:4], (5, 50, 95)):
            expected = float(np.percentile(values, p))
            assert _value(cell) == pytest.approx(expected, rel=6e-5, abs=1e-9), (quantity, p)
    # the nominal column: the design without errors
    from mbs_models.load_share import three_body_from_design

    nominal = three_body_from_design(replace(DESIGN, load_share="three-body"), DESIGN.axial_preload_n)
    assert _value(_row(section, "end-to-end axial stiffness (zone)")[4]) == pytest.approx(
        nominal.axial_stiffness_n_per_m * 1e-6, rel=6e-5)
    # the sample table: 100 rows, the sampled errors and the results of each
    rows = list(csv.DictReader((out / "tolerance_samples.csv").open()))
    assert [int(r["sample"]) for r in rows] == list(range(100))
    assert all(r["status"] == "done" for r in rows)
    for row, mine in zip(rows, samples):
        assert float(row["axial_stiffness_n_per_um"]) == pytest.approx(mine["axial_stiffness_n_per_um"], rel=1e-9)
    assert {"screw_lead_error_um", "nut_lead_error_um", "roller_pitch_error_um_r10", "screw_start_offset_um_k4"} <= set(rows[0])


def test_tolerance_class_deviations(report):
    """G3 (ISO 3408-3 grade 3): v_300p = 12 µm over 300 mm, scaled to the 30 mm engaged length
    (1.2 µm), v_2πp = 6 µm, half of it per start; sigma = limit / 3."""
    _, text = report
    section = _section(text, "Manufacturing errors: tolerance class G3")
    engaged_mm = 1e3 * DESIGN.threads_per_roller * DESIGN.thread_pitch_m
    lead = 12.0 * engaged_mm / 300.0
    for name, limit, count in (("`screw_lead_error_um`", lead, "1"), ("`nut_lead_error_um`", lead, "1"),
                               ("`roller_pitch_error_um`", lead, f"{DESIGN.roller_count} (one per roller)"),
                               ("`screw_start_offsets_um`", 3.0, f"{DESIGN.screw_starts} (one per start)"),
                               ("`nut_start_offsets_um`", 3.0, f"{DESIGN.nut_starts} (one per start)")):
        cells = _row(section, name)
        assert cells[0] == count
        assert _value(cells[1]) == pytest.approx(limit) and cells[1].startswith("±")
        assert _value(cells[2]) == pytest.approx(limit / 3.0)
    assert "e_p = 12 µm, v_300p = 12 µm, v_2πp = 6 µm" in section


# -- 3. actuator ---------------------------------------------------------------------------------------
def _eigenfrequencies_hz(model) -> np.ndarray:
    import scipy.linalg

    m, k = model.reduced()
    values = scipy.linalg.eigh(k, m, eigvals_only=True)
    return np.sqrt(np.clip(values, 0.0, None)) / (2 * math.pi)


def test_actuator_axial_modes_against_the_model_and_the_two_mass_system(report):
    from contact_laws.chain import series_stiffness_n_per_m
    from mbs_models.beam import BeamSection
    from mbs_models.drive import DriveTrain, two_mass_frequencies_hz
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.presets import get_preset
    from mbs_models.stiffness_chain import stiffness_chain

    out, text = report
    section = _section(text, "In the actuator: motor, lead and efficiency")
    assert "**`physical` preset**" in section
    preset = get_preset("physical")
    h = 2e-3 / (2 * math.pi)  # Table 1's lead: 5 starts x 0.4 mm
    j_screw = DESIGN.screw_material.density_kg_per_m3 * math.pi * DESIGN.screw_radius_m**4 * DESIGN.screw_length_m / 2
    chain = stiffness_chain(replace(DESIGN, tooth_compliance="closed-form"))
    z = DESIGN.nut_centre_m
    k_axial = _series(series_stiffness_n_per_m(chain.link("hertz_threads").stiffness_n_per_m,
                                               chain.link("teeth").stiffness_n_per_m),
                      DESIGN.screw_axial_stiffness_n / z, 750e6, 1000e6)
    k_torsion = _series(1e4, BeamSection(DESIGN.screw_radius_m, DESIGN.screw_material).torsional_stiffness_n_m2 / z)
    for first, inertia in (("none (no drive: torsion locked)", None), ("1e-05", 1e-5), ("0.0001", 1e-4), ("0.001", 1e-3)):
        options = preset.options_for(None, **({} if inertia is None else {"drive": DriveTrain("screw", inertia, 1e4)}))
        model = build_linear_model(DESIGN, options)
        result = solve_modes(model, 16)
        index = result.first_of("axial")
        cells = _row(section, first)
        f = _value(cells[1])
        assert f == pytest.approx(float(result.frequencies_hz[index]), rel=6e-5)
        assert cells[2] == result.labels[index]
        # it is an eigenfrequency of the model (a dense solution of its own)
        assert np.min(np.abs(_eigenfrequencies_hz(model) / f - 1)) < 6e-5
        if inertia is None:
            assert cells[2] == "axial" and cells[4] == "–"
            continue
        assert cells[2] == "axial-torsional"
        assert _value(cells[0]) == pytest.approx(inertia / h**2, rel=6e-4)  # J (2 pi / l)^2
        closed = two_mass_frequencies_hz(inertia / h**2, j_screw / h**2, k_torsion / h**2, k_axial)[0]
        assert _value(cells[4]) == pytest.approx(closed, rel=6e-5)
        assert abs(f / closed - 1) < 0.02  # the closed form's limit holds to about 1 %
    # docs/actuator.md: 64.5 Hz axial-torsional with the default motor, 4879 Hz axial locked
    assert _value(_row(section, "0.0001")[1]) == pytest.approx(64.5, abs=0.05)
    assert _value(_row(section, "none (no drive: torsion locked)")[1]) == pytest.approx(4878.8, abs=0.1)
    saved = json.loads((out / "actuator.json").read_text())
    assert saved["preset"] == "physical" and len(saved["axial_modes"]) == 4


def test_actuator_efficiency_against_prsa_efficiency(report):
    from comparisons.studies.efficiency import efficiency_report

    _, text = report
    section = _section(text, "In the actuator: motor, lead and efficiency")
    for mu in (0.05, 0.1, 0.15):
        r = efficiency_report(DESIGN, DESIGN.axial_preload_n, mu, 1000.0).result
        cells = _row(section, f"{mu:g}")
        assert _value(cells[0]) == pytest.approx(100 * r.forward_efficiency, abs=0.051)
        assert _value(cells[1]) == pytest.approx(100 * r.backdrive_efficiency, abs=0.051)
        assert _value(cells[3]) == pytest.approx(r.forward.screw_torque_n_m, rel=6e-4)
        assert _value(cells[4]) == pytest.approx(DESIGN.axial_preload_n * 2e-3 / (2 * math.pi), rel=6e-4)  # F l / 2 pi
        assert _value(cells[5]) == pytest.approx(r.forward.screw_torque_n_m - r.ideal_torque_n_m, rel=6e-4)
    # docs/actuator.md: 81.8 % forward and back at mu = 0.1
    assert _row(section, "0.1")[0] == "81.8 %" and _row(section, "0.1")[1] == "81.8 %"


def test_actuator_bode_against_the_fe_receptance(report):
    from mbs_models.drive import DriveTrain
    from mbs_models.linear import build_linear_model
    from mbs_models.presets import get_preset
    from mbs_models.receptance import direct_receptance
    from mbs_models.statespace import signal_map

    out, text = report
    bode = json.loads((out / "actuator.json").read_text())["bode"]
    assert bode["input"] == "motor-torque" and bode["output"] == "nut-position"
    model = build_linear_model(DESIGN, get_preset("physical").options_for(None, drive=DriveTrain("screw", 1e-4, 1e4)))
    f = np.array(bode["frequency_hz"])
    magnitude = np.array(bode["magnitude_m_per_n_m"])
    picks = np.array([0, 120, 197, 260, 330, 420, f.size - 1])
    fe = direct_receptance(model, f[picks], signal_map(model, "motor-torque"), signal_map(model, "nut-position"))
    np.testing.assert_allclose(magnitude[picks], np.abs(fe), rtol=1e-3)
    # static: the thread force T / h carried by the nut's housing (1000 N/µm)
    assert bode["dc_m_per_n_m"] == pytest.approx(-1.0 / (2e-3 / (2 * math.pi) * 1e9), rel=1e-6)
    # the lowest pole is the axial-torsional mode
    assert bode["lowest_pole_hz"] == pytest.approx(np.min(_eigenfrequencies_hz(model)[_eigenfrequencies_hz(model) > 1.0]),
                                                   rel=1e-3)
    section = _section(text, "In the actuator: motor, lead and efficiency")
    stated = float(re.search(r"largest relative error is ([\d.e+-]+)\.", section).group(1))
    assert stated == pytest.approx(bode["max_relative_error_vs_fe_receptance"], rel=0.06) and stated < 1e-3


# -- the background process ---------------------------------------------------------------------------
def test_background_tasks_equal_the_in_process_ones():
    """In the full report the tolerance study and the actuator run in the report's background
    process (spawned, pickled results): the same results as in this process, with wall times."""
    from comparisons.report.actuator_sections import compute_actuator
    from comparisons.report.job import _background_timed, _start_in_background, _with_wall_time
    from comparisons.report.tolerance_sections import compute_tolerance
    from comparisons.runtime.workers import terminate

    here_tolerance = compute_tolerance(DESIGN, 6)
    here_actuator = compute_actuator(DESIGN)
    pool, (tolerance_future, actuator_future) = _start_in_background(
        (_background_timed, (compute_tolerance, DESIGN, 6)), (_background_timed, (compute_actuator, DESIGN)))
    try:
        (there_tolerance, wall_tolerance), (there_actuator, wall_actuator) = (
            _with_wall_time(tolerance_future), _with_wall_time(actuator_future))
    finally:
        terminate(pool)
    assert wall_tolerance > 0.0 and wall_actuator > 0.0
    assert there_tolerance.rows() == here_tolerance.rows() and there_tolerance.done == 6
    assert len(there_actuator.rows) == len(here_actuator.rows) == 4
    for a, b in zip(there_actuator.rows, here_actuator.rows):
        assert a.label == b.label and a.frequency_hz == pytest.approx(b.frequency_hz, rel=1e-10)
        assert a.closed_form_hz == (None if b.closed_form_hz is None else pytest.approx(b.closed_form_hz, rel=1e-12))
    np.testing.assert_allclose(there_actuator.bode_response, here_actuator.bode_response, rtol=1e-9)
