"""Every column of every sweep job's table against an independent computation at a point.

The tables are read back from ``results.csv`` of real (serial) sweeps:

* ``stiffness``: each column from closed forms on the ``contact_laws`` Hertz contacts
  (tangent ``1.5 k^(2/3) Q^(1/3)``, series pair, the rigid-screw sums over the n x m
  contacts ``n m k sin^2 b``, ``n m k cos^2 b / 2``, the tilt sum, ``p0 = 3 Q / (2 pi a b)``),
  for both Hertz methods and the load options;
* ``modes``: f1, f2 and the label from the linear FE model of the same design and preset
  (``build_linear_model`` + ``solve_modes``, ``study_frequencies_hz``, and ``prsa modes
  --json``), in both forms and with a short ``count``; the Hertz axial stiffness;
* ``frf``: one real run on the reduced design (both directions, two amplitudes): f1/f2
  from the run's roller-form linear model built here, the per-amplitude peaks, the shift,
  contact loss, jump and ``complete`` from the run's own job results; and the column
  mapping of two modes and both directions on a stand-in run result.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from comparisons.sweeps.run import read_table, run_sweep
from comparisons.sweeps.spec import parse_sweep_spec
from mbs_models import PRSADesign
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.presets import get_preset, study_frequencies_hz

ANGLES = (40.0, 45.0)


def _sweep(tmp_path: Path, data: dict[str, Any]):
    spec = parse_sweep_spec(data, tmp_path, "columns")
    result = run_sweep(spec, tmp_path / "out", engine="serial", figures=False)
    assert result.failed == 0, result.outcomes
    rows = read_table(result.table)
    assert list(rows[0]) == list(spec.columns())
    return spec, rows


def _float(cell: str) -> float | None:
    return None if cell == "" else float(cell)


# -- stiffness ------------------------------------------------------------------------------------
def _stiffness_reference(design: PRSADesign, method: str, q: float) -> dict[str, float]:
    meshing = design.thread_meshing(method)
    n, m, beta = design.roller_count, design.threads_per_roller, design.contact_angle_rad

    def tangent(contact):
        return 1.5 * contact.stiffness_coefficient_n_per_m1p5 ** (2.0 / 3.0) * q ** (1.0 / 3.0)

    ks, kn = tangent(meshing.screw_side), tangent(meshing.nut_side)
    k = ks * kn / (ks + kn)
    pitch = design.thread_pitch_m
    z = (np.arange(m) - 0.5 * (m - 1)) * pitch
    tilt = k * 0.5 * n * float(np.sum((z * math.cos(beta) - design.screw_radius_m * math.sin(beta)) ** 2))

    def pressure(contact):
        a, b = contact.semi_axes_m(q)
        return 3.0 * q / (2.0 * math.pi * a * b) * 1e-6

    return {
        "thread_normal_load_n": q,
        "series_tangent_stiffness_n_per_um": k * 1e-6,
        "axial_stiffness_n_per_um": n * m * k * math.sin(beta) ** 2 * 1e-6,
        "radial_stiffness_n_per_um": 0.5 * n * m * k * math.cos(beta) ** 2 * 1e-6,
        "tilting_stiffness_n_m_per_urad": tilt * 1e-6,
        "screw_max_pressure_mpa": pressure(meshing.screw_side),
        "nut_max_pressure_mpa": pressure(meshing.nut_side),
    }


@pytest.mark.parametrize("options", [{}, {"method": "hamrock-brewe"}, {"thread_load_n": 20.0}, {"axial_load_n": 2000.0}])
def test_stiffness_columns_against_closed_forms(tmp_path, options):
    spec, rows = _sweep(tmp_path, {"job": "stiffness", "sweep": {"contact_angle_deg": list(ANGLES)}, "stiffness": options})
    for row, point in zip(rows, spec.points):
        design = point.design
        if "thread_load_n" in options:
            q = options["thread_load_n"]
        else:
            q = options.get("axial_load_n", design.axial_preload_n) / (
                design.roller_count * design.threads_per_roller * math.sin(design.contact_angle_rad))
        reference = _stiffness_reference(design, options.get("method", "exact"), q)
        assert float(row["contact_angle_deg"]) == pytest.approx(math.degrees(design.contact_angle_rad))
        for column, value in reference.items():
            assert float(row[column]) == pytest.approx(value, rel=1e-9), column
    assert set(reference) == set(spec.kind.columns(spec.options))


def test_stiffness_method_column_differs():
    """The method option reaches the columns (Hamrock-Brewe is a few % off the exact Hertz)."""
    design = PRSADesign()
    q = design.thread_normal_preload_n
    exact, hb = _stiffness_reference(design, "exact", q), _stiffness_reference(design, "hamrock-brewe", q)
    assert exact["series_tangent_stiffness_n_per_um"] != pytest.approx(hb["series_tangent_stiffness_n_per_um"], rel=1e-4)


# -- modes ---------------------------------------------------------------------------------------
def _first_elastic_and_axial(design: PRSADesign, preset: str, form: str | None, count: int):
    options = get_preset(preset).options_for(form)
    result = solve_modes(build_linear_model(design, options), count)
    elastic = result.elastic
    axial = next((i for i, label in enumerate(result.labels) if label.startswith("axial")), None)
    return (float(result.frequencies_hz[elastic[0]]), None if axial is None else float(result.frequencies_hz[axial]),
            result.labels[int(elastic[0])], options)


@pytest.mark.parametrize("preset,form", [("study-calibrated", None), ("study", "roller"), ("rig-mass", None)])
def test_modes_columns_against_the_linear_model(tmp_path, preset, form):
    modes = {} if form is None else {"form": form}
    spec, rows = _sweep(tmp_path, {"job": "modes", "preset": preset, "sweep": {"contact_angle_deg": list(ANGLES)}, "modes": modes})
    for row, point in zip(rows, spec.points):
        design = point.design
        f1, f2, label, options = _first_elastic_and_axial(design, preset, form, 12)
        assert float(row["f1_hz"]) == pytest.approx(f1, rel=1e-9)
        assert float(row["f2_hz"]) == pytest.approx(f2, rel=1e-9)
        assert row["f1_label"] == label
        assert (float(row["f1_hz"]), float(row["f2_hz"])) == pytest.approx(study_frequencies_hz(design, options), rel=1e-6)
        meshing = design.thread_meshing()
        k = float(meshing.series_tangent_stiffness_n_per_m(design.thread_normal_preload_n))
        expected = design.roller_count * design.threads_per_roller * k * math.sin(design.contact_angle_rad) ** 2 * 1e-6
        assert float(row["axial_stiffness_n_per_um"]) == pytest.approx(expected, rel=1e-9)


def test_modes_columns_with_a_short_count(tmp_path):
    spec, rows = _sweep(tmp_path, {"job": "modes", "sweep": {"contact_angle_deg": [45.0]}, "modes": {"count": 2}})
    f1, _, _, _ = _first_elastic_and_axial(spec.points[0].design, "study-calibrated", None, 12)
    assert float(rows[0]["f1_hz"]) == pytest.approx(f1, rel=1e-6)  # another eigen-solver subset: round-off only
    assert rows[0]["f2_hz"] == ""  # not among 2 modes (docs/sweeps.md: empty)


def test_modes_columns_equal_prsa_modes_json(tmp_path, capsys):
    from comparisons.cli.main import main
    from mbs_models.design_files import save_design

    spec, rows = _sweep(tmp_path, {"job": "modes", "preset": "study", "sweep": {"contact_angle_deg": [40.0]}})
    save_design(spec.points[0].design, tmp_path / "d.toml")
    capsys.readouterr()
    assert main(["modes", "--preset", "study", "--params", str(tmp_path / "d.toml"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert float(rows[0]["f1_hz"]) == pytest.approx(data["f1_hz"], rel=1e-12)
    assert float(rows[0]["f2_hz"]) == pytest.approx(data["f2_hz"], rel=1e-12)


# -- frf -----------------------------------------------------------------------------------------
FRF_DAMPING = {"rayleigh_mass_per_s": 150.0, "contact_damping_ratio": 0.05, "contact_reference_hz": 300.0}


def test_frf_columns_against_the_run_and_its_linear_model(tmp_path, monkeypatch):
    pytest.importorskip("exudyn")
    import comparisons.frf.runs as runs
    from comparisons.frf.identification import MAX_DAMPING_RATIO
    from mbs_models.design_files import save_design
    from mbs_models.options import DampingSpec
    from mbs_models.receptance import modal_damping_ratios
    from tests.reduced import REDUCED

    captured: list[Any] = []
    real = runs.run_frf

    def capture(*args, **kwargs):
        result = real(*args, **kwargs)
        captured.append(result)
        return result

    monkeypatch.setattr(runs, "run_frf", capture)
    save_design(REDUCED, tmp_path / "reduced.toml")
    spec, rows = _sweep(tmp_path, {
        "job": "frf", "params": "reduced.toml", "sweep": {"axial_preload_n": [5000]},
        "frf": {"modes": 1, "direction": "both", "contacts": "per-thread", "amplitudes_n": [60.0, 1.0],
                "damping": FRF_DAMPING},
    })
    (row,) = rows
    (result,) = captured
    # f1, f2: the roller-form model at per-thread fidelity with the run's damping, built here
    options = get_preset("study-calibrated").options_for("roller").at_contact_fidelity(None)
    options = replace(options, damping=DampingSpec(**FRF_DAMPING))
    modal = solve_modes(build_linear_model(REDUCED, options), 16)
    zeta = modal_damping_ratios(modal)
    resonant = [int(i) for i in modal.elastic if zeta[i] < MAX_DAMPING_RATIO]
    assert float(row["f1_hz"]) == pytest.approx(modal.frequencies_hz[resonant[0]], rel=1e-9)
    axial = next(int(i) for i in modal.elastic if modal.labels[i] == "axial")
    assert float(row["f2_hz"]) == pytest.approx(modal.frequencies_hz[axial], rel=1e-9)
    meshing = REDUCED.thread_meshing()
    k = float(meshing.series_tangent_stiffness_n_per_m(REDUCED.thread_normal_preload_n))
    expected = REDUCED.roller_count * REDUCED.threads_per_roller * k * math.sin(REDUCED.contact_angle_rad) ** 2 * 1e-6
    assert float(row["axial_stiffness_n_per_um"]) == pytest.approx(expected, rel=1e-9)
    # per amplitude (in the order given) and direction: the envelope peak of that job's sweep
    peaks = {}
    for job in result.jobs:
        for sweep in job.sweeps:
            peaks[(job.amplitude_n, sweep.direction)] = sweep.peak_frequency_hz
    for k_index, amplitude in enumerate((60.0, 1.0), start=1):
        assert float(row[f"mode1_a{k_index}_n"]) == amplitude
        for d in ("up", "down"):
            assert float(row[f"mode1_a{k_index}_{d}_peak_hz"]) == pytest.approx(peaks[(amplitude, d)], rel=1e-12)
    # the shift: highest minus smallest amplitude, first direction (up)
    shift = peaks[(60.0, "up")] - peaks[(1.0, "up")]
    assert float(row["mode1_peak_shift_hz"]) == pytest.approx(shift, rel=1e-12, abs=1e-12)
    assert float(row["mode1_peak_shift_pct"]) == pytest.approx(100 * shift / peaks[(1.0, "up")], rel=1e-12, abs=1e-12)
    lost = [job.amplitude_n for job in result.jobs for s in job.sweeps if s.contact_loss]
    assert _float(row["mode1_contact_loss_n"]) == (min(lost) if lost else None)
    detected = [j["amplitude_n"] for j in result.jumps() if j["mode"] == 1 and j["detected"]]
    assert _float(row["mode1_jump_n"]) == (min(detected) if detected else None)
    assert row["complete"] == str(not result.missing)
    assert set(row) == set(spec.columns())


def test_frf_column_mapping_for_two_modes_and_both_directions(monkeypatch):
    """The row from a stand-in run result: every mode, amplitude and direction lands in its own column."""
    import comparisons.frf.runs as runs
    from comparisons.frf.results import JobResult, PreloadCheck, SweepResult
    from comparisons.frf.spec import BandPlan, LinearFacts
    from comparisons.sweeps.jobs import JOBS, _frf_options

    spec = _frf_options({"modes": 2, "direction": "both", "amplitudes_n": [5.0, 1.0, 3.0]}, "study-calibrated")

    def plan(mode, label, hz):
        return BandPlan(mode, label, "axial" if label == "axial" else "lateral", hz, 0.02, 0.9 * hz, 1.1 * hz, 1.0, 0.1,
                        1e-5, 1, (1.0, 0.0, 0.0), 10.0, spec.amplitudes_n)

    plans = (plan(1, "swing", 180.0), plan(2, "axial", 780.0))

    def peak(mode, amplitude, direction):
        return 1000.0 * mode + 10.0 * amplitude + (0.5 if direction == "down" else 0.0)

    jobs = []
    for p in plans:
        for a in spec.amplitudes_n:
            sweeps = tuple(SweepResult(
                mode=p.mode, label=p.label, direction=d, amplitude_n=a, channel=p.channel, band_hz=(p.low_hz, p.high_hz),
                completed=True, message="", stopped_at_s=1.0, steps=1, wall_s=0.0,
                contact_loss=(p.mode == 1 and a >= 3.0) or (p.mode == 2 and a >= 5.0 and d == "down"),
                contact_loss_onset_s=None, contact_loss_onset_hz=None, min_contact_force_n=0.0,
                peak_frequency_hz=peak(p.mode, a, d), response_amplitude_m=1e-6) for d in ("up", "down"))
            jobs.append(JobResult(p.mode, a, "k", 0.0, 0.0, (), (), PreloadCheck(0.0, 0.0, 0.0, 0), sweeps))
    facts = LinearFacts((180.0, 780.0), ("swing", "axial"), (0.02, 0.02), 10)

    class _Result(runs.FRFRunResult):
        def jumps(self):
            return [{"mode": 1, "amplitude_n": 1.0, "detected": False}, {"mode": 1, "amplitude_n": 3.0, "detected": True},
                    {"mode": 1, "amplitude_n": 5.0, "detected": True}, {"mode": 2, "amplitude_n": 5.0, "detected": False}]

    result = _Result(spec, plans, facts, tuple(jobs), (), 0.0, 1)
    monkeypatch.setattr(runs, "run_frf", lambda *a, **k: result)
    monkeypatch.setattr("comparisons.studies.stiffness.stiffness_summary",
                        lambda design, **_: type("S", (), {"axial_stiffness_n_per_m": 3.0e9})())
    row = JOBS["frf"].run(PRSADesign(), "study-calibrated", spec)
    assert set(row) == set(JOBS["frf"].columns(spec))
    assert (row["f1_hz"], row["f2_hz"], row["axial_stiffness_n_per_um"]) == (180.0, 780.0, 3000.0)
    for mode in (1, 2):
        for k, a in enumerate(spec.amplitudes_n, start=1):
            assert row[f"mode{mode}_a{k}_n"] == a
            for d in ("up", "down"):
                assert row[f"mode{mode}_a{k}_{d}_peak_hz"] == peak(mode, a, d)
        # highest (5 N) minus smallest (1 N) amplitude, first direction (up), whatever the order given
        assert row[f"mode{mode}_peak_shift_hz"] == pytest.approx(peak(mode, 5.0, "up") - peak(mode, 1.0, "up"))
        assert row[f"mode{mode}_peak_shift_pct"] == pytest.approx(100 * 40.0 / peak(mode, 1.0, "up"))
    assert row["mode1_contact_loss_n"] == 3.0 and row["mode2_contact_loss_n"] == 5.0
    assert row["mode1_jump_n"] == 3.0 and row["mode2_jump_n"] is None
    assert row["complete"] is True
