"""The ``hbm`` job of ``prsa sweep`` (comparisons/sweeps/hbm_job.py)."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from comparisons.sweeps import hbm_job
from comparisons.sweeps.jobs import JOBS, PointTask, SweepSpecError, run_point
from comparisons.sweeps.spec import parse_sweep_spec
from mbs_models.parameters import PRSADesign

#: The reduced design of the tests (benchmarks.common.TINY_DESIGN): fewer threads, short rollers.
TINY = replace(PRSADesign(), threads_per_roller=5, roller_length_m=2e-3)


def test_registered_with_columns_per_mode():
    kind = JOBS["hbm"]
    options = kind.parse_options({}, None)
    assert options == hbm_job.HBMJobOptions()
    columns = kind.columns(options)
    assert len(columns) == 2 * len(hbm_job._MODE_COLUMNS) and len(set(columns)) == len(columns)
    assert "mode2_contact_loss_force_n" in columns and "mode1_ns_low_hz" in columns
    assert kind.map_columns(replace(options, modes=1)) == ("mode1_contact_loss_force_n", "mode1_peak_hz")


@pytest.mark.parametrize("table, key", [
    ({"modes": 3}, "hbm.modes"),
    ({"harmonics": 0}, "hbm.harmonics"),
    ({"force_fraction": -1.0}, "hbm.force_fraction"),
    ({"force_tolerance": 0.9}, "hbm.force_tolerance"),
    ({"contact_loss": "yes"}, "hbm.contact_loss"),
    ({"stability_method": "shooting"}, "hbm.stability_method"),
    ({"band_hz": [1, 2]}, "hbm.band_hz"),
])
def test_bad_options_name_the_key(table, key):
    with pytest.raises(SweepSpecError) as info:
        parse_sweep_spec({"job": "hbm", "sweep": {"contact_angle_deg": [40, 50]}, "hbm": table})
    assert info.value.key == key
    assert key in str(info.value) and "\n" not in str(info.value)


def _fake_branch(omega, exponents, stable=None):
    n = len(omega)
    return SimpleNamespace(omega_rad_s=np.asarray(omega, float), floquet_exponents=np.asarray(exponents, complex),
                           stability_computed=True, point_count=n,
                           stable=np.ones(n, bool) if stable is None else np.asarray(stable))


def test_neimark_sacker_interval_from_the_complex_pair_only():
    w = 2.0 * math.pi * np.array([100.0, 101.0, 102.0, 103.0, 104.0, 105.0])
    # a complex pair crosses at 100.5 Hz (margin -1 -> +1) and back at 103.75 Hz (+3 -> -1);
    # the last point is unstable through a real exponent (a saddle): not counted
    pair = [-1.0, 1.0, 2.0, 3.0, -1.0, 5.0]
    real = [-5.0, -5.0, -5.0, -5.0, -5.0, 4.0]
    exponents = [[p + 30j, p - 30j, r] for p, r in zip(pair, real)]
    low, high = hbm_job.neimark_sacker_interval(_fake_branch(w, exponents), tolerance=0.0)
    assert low == pytest.approx(100.5) and high == pytest.approx(103.75)
    # a located Neimark-Sacker point in the bracketing segment replaces the interpolated end
    located = _fake_branch(w, exponents)
    located.bifurcations = [SimpleNamespace(type="neimark-sacker", frequency_hz=100.2)]
    assert hbm_job.neimark_sacker_interval(located, tolerance=0.0)[0] == pytest.approx(100.2)
    stable = [[-1.0 + 30j, -1.0 - 30j, -5.0]] * 6
    assert hbm_job.neimark_sacker_interval(_fake_branch(w, stable), tolerance=0.0) is None


def test_a_branch_without_solution_fails_the_point_with_its_reason(monkeypatch):
    def no_solution(task):
        empty = SimpleNamespace(point_count=0, completed=False, message="no start solution: planted")
        return SimpleNamespace(branch=empty)

    monkeypatch.setattr("comparisons.hbm.solve.solve_branch", no_solution)
    options = hbm_job.HBMJobOptions(modes=1, harmonics=3, reduction=4)
    outcome = run_point(PointTask(0, "k", "hbm", None, options, TINY))
    assert outcome["status"] == "failed"
    assert outcome["error"].startswith("RuntimeError: f1 (")
    assert "no start solution: planted" in outcome["error"]


def test_one_point_of_the_reduced_design():
    options = hbm_job.HBMJobOptions(modes=1, harmonics=3, reduction=4)
    outcome = run_point(PointTask(0, "k", "hbm", None, options, TINY))
    assert outcome["status"] == "done", outcome.get("error")
    row = outcome["result"]
    assert set(JOBS["hbm"].columns(options)) <= set(row)
    assert row["mode1_label"] in ("swing", "lateral", "axial")
    assert row["mode1_peak_hz"] is not None and abs(row["mode1_peak_hz"] / row["mode1_linear_hz"] - 1.0) < 0.1
    loss = row["mode1_contact_loss_force_n"]
    # the default force is the linear contact-loss estimate (rounded); the Hertz contact
    # softens as it unloads, so the nonlinear force at resonance lies below the estimate
    assert loss is not None and 0.5 * row["mode1_contact_loss_linear_n"] < loss < row["mode1_contact_loss_linear_n"]
    assert row["mode1_contact_loss_stable"] in (True, False)


@pytest.mark.slow
def test_default_design_against_frequency_responses_at_bracketing_forces():
    """The axial mode of the default design: no contact opens on the branch at 2 % below the
    located force, one opens on stable states at 2 % above it (independent HB runs)."""
    from comparisons.frf.spec import model_options, plan_run
    from comparisons.hbm.solve import HBMSpec, sensor_rows
    from mbs_models.contact_system import contact_system, reduce_contact_system
    from mbs_models.linear import build_linear_model
    from mbs_models.steady_state import frequency_response
    from mbs_models.steady_state.continuation import ContinuationOptions

    design = PRSADesign()
    row = hbm_job.run(design, None, hbm_job.HBMJobOptions())
    force = row["mode2_contact_loss_force_n"]
    assert force is not None and row["mode2_contact_loss_stable"] is True
    spec = HBMSpec(modes=2).frf_spec()
    plans, _ = plan_run(design, spec)
    plan = plans[1]
    model = build_linear_model(design, model_options(spec))
    b, c = sensor_rows(model, plan, spec.force_z_m)
    reduced = reduce_contact_system(contact_system(model, b, c), 10).system
    band = (2.0 * math.pi * plan.low_hz, 2.0 * math.pi * plan.high_hz)
    fine = ContinuationOptions(max_step=0.03)
    below = frequency_response(reduced, 0.98 * force, band, options=fine)
    above = frequency_response(reduced, 1.02 * force, band, options=fine)
    assert below.completed and above.completed
    assert not np.any((below.min_approach_m < 0.0) & below.stable)
    opened = (above.min_approach_m < 0.0) & above.stable
    assert np.any(opened)
    assert np.all(np.abs(above.frequency_hz[opened] - row["mode2_contact_loss_hz"]) < 10.0)


def test_a_sweep_of_the_hbm_job_writes_its_table_and_resumes(tmp_path):
    from comparisons.sweeps.run import read_table, run_sweep

    spec = parse_sweep_spec({
        "job": "hbm",
        "design": {"threads_per_roller": 5, "roller_length_mm": 2.0},  # the tiny design
        "sweep": {"contact_angle_deg": [45]},
        "hbm": {"modes": 1, "harmonics": 3, "reduction": 4},
    })
    first = run_sweep(spec, tmp_path / "s", engine="serial", figures=False)
    assert first.done == 1 and first.failed == 0
    (row,) = read_table(first.table)
    assert row["status"] == "done" and float(row["mode1_contact_loss_force_n"]) > 0.0
    again = run_sweep(spec, tmp_path / "s", engine="serial", resume=True, figures=False)
    assert again.to_dict()["reused"] == 1 and again.table.read_text() == first.table.read_text()


def test_the_map_marks_contact_loss_found_on_an_unstable_peak():
    """A contact-loss force found on an unstable peak is marked on the map ("u"); other
    columns and stable or failed points are not."""
    from comparisons.sweeps.plots import _unstable_contact_loss

    rows = [
        {"point": 0, "status": "done", "mode2_contact_loss_force_n": 140.2, "mode2_contact_loss_stable": False},
        {"point": 1, "status": "done", "mode2_contact_loss_force_n": 269.8, "mode2_contact_loss_stable": True},
        {"point": 2, "status": "failed", "mode2_contact_loss_stable": False},
        {"point": 3, "status": "done", "mode2_contact_loss_force_n": 100.7, "mode2_contact_loss_stable": "False"},
    ]
    assert _unstable_contact_loss(rows, "mode2_contact_loss_force_n", 4).tolist() == [True, False, False, True]
    assert not _unstable_contact_loss(rows, "mode2_peak_hz", 4).any()
