"""``prsa hbm`` on the PRSA: small-amplitude peaks against the linear FRF, the JSON
interface, bad input, the describing-function FRF files."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.hbm.solve import HBMSpec, run_hbm, sensor_rows
from comparisons.frf.spec import model_options, plan_run
from mbs_models.linear import build_linear_model
from mbs_models.receptance import direct_receptance
from mbs_models.design_files import design_to_toml
from tests.reduced import REDUCED


def _linear_peak(design, spec, plan) -> tuple[float, float]:
    """Peak of the full (unreduced) linear model's receptance: a fine grid around the
    mode, refined by a parabola in the three points around the maximum."""
    model = build_linear_model(design, model_options(spec))
    b, c = sensor_rows(model, plan, spec.force_z_m)
    width = 3 * plan.damping_ratio * plan.linear_hz
    f = np.linspace(plan.linear_hz - width, plan.linear_hz + width, 1201)
    h = np.abs(direct_receptance(model, f, b, c))
    i = int(np.argmax(h))
    x, y = f[i - 1 : i + 2], h[i - 1 : i + 2]
    a, bb, cc = np.polyfit(x - x[1], y, 2)
    return float(x[1] - bb / (2 * a)), float(cc - bb**2 / (4 * a))


@pytest.fixture(scope="module")
def small_amplitude():
    spec = HBMSpec(amplitudes_n=(1e-3,), backbones=False)
    return spec, run_hbm(REDUCED, spec)


def test_small_amplitude_peaks_equal_the_linear_frf(small_amplitude):
    """At 1 mN the HB branch is the linear FRF: its peak frequency within 0.05 % of the
    full linear model's receptance peak (independent: no reduction, direct solves) and
    its amplitude within 0.5 %; no fold, every point stable, no contact opens."""
    spec, result = small_amplitude
    frf_spec = spec.frf_spec()
    plans, _ = plan_run(REDUCED, frf_spec)
    for plan in plans:
        (branch,) = result.branches_of(plan.mode)
        assert branch.branch.completed and not branch.branch.folds
        assert bool(np.all(branch.branch.stable)) and float(np.max(branch.branch.open_fraction)) == 0.0
        f_peak, h_peak = _linear_peak(REDUCED, frf_spec, plan)
        peak = branch.branch.peak
        assert peak.frequency_hz == pytest.approx(f_peak, rel=5e-4)
        assert peak.response_amplitude / 1e-3 == pytest.approx(h_peak, rel=5e-3)


def test_describing_function_frf_is_the_linear_receptance_at_small_amplitude(small_amplitude):
    """The first harmonic per unit force (magnitude and phase) equals the linear
    receptance on the branch's frequencies."""
    spec, result = small_amplitude
    plans, _ = plan_run(REDUCED, spec.frf_spec())
    model = build_linear_model(REDUCED, model_options(spec.frf_spec()))
    for plan in plans:
        (branch,) = result.branches_of(plan.mode)
        system = result.systems[plan.mode].system
        h_hb = branch.first_harmonic_frf(system.output_row)
        b, c = sensor_rows(model, plan, 0.0)
        h_lin = direct_receptance(model, branch.frequency_hz, b, c)
        assert np.max(np.abs(h_hb / h_lin - 1)) < 5e-3


def test_cli_json_and_files(tmp_path, capsys):
    params = tmp_path / "reduced.toml"
    params.write_text(design_to_toml(REDUCED))
    out = tmp_path / "hbm"
    code = main(["hbm", "--params", str(params), "--modes", "1", "--amplitudes", "0.001,0.002", "--json", "--out", str(out)])
    stdout, _ = capsys.readouterr()
    assert code == 0
    data = json.loads(stdout)
    assert {"preset", "harmonics", "reduction", "linear_hz", "branches", "backbones"} <= set(data)
    assert data["harmonics"] == 5 and data["reduction"] == 10 and data["preset"] == "study-calibrated"
    branch = data["branches"][0]
    assert {"mode", "label", "amplitude_n", "points", "peak", "folds", "contact_loss_onset_hz"} <= set(branch)
    assert {"frequency_hz", "response_amplitude_um", "stable", "contact_open_fraction"} <= set(branch["points"][0])
    assert {"frequency_hz", "response_amplitude_um"} <= set(branch["peak"]) and branch["contact_loss_onset_hz"] is None
    # issue 21: the stable peak, the largest unstable one, the bifurcations, contact loss on stable states
    assert branch["unstable_peak"] is None and branch["bifurcations"] == []
    assert branch["contact_open_intervals_hz"] == [] and branch["contact_loss_onset_along_path_hz"] is None
    assert [b["amplitude_n"] for b in data["branches"]] == [0.001, 0.002]
    (backbone,) = data["backbones"]
    assert {"mode", "label", "points"} <= set(backbone) and backbone["points"]
    for name in ("hbm.json", "hbm.png", "hbm_branches.csv", "hbm_frf.csv", "hbm.uff"):
        assert (out / name).stat().st_size > 0, name
    from comparisons.measured.files import read_frf_file

    records = read_frf_file(out / "hbm.uff")
    assert len(records) == 2 and records[0].channel == "lateral"


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--harmonics", "0"], "--harmonics"),
        (["--harmonics", "65"], "--harmonics"),
        (["--reduction", "0"], "--reduction"),
        (["--reduction", "1000"], "--reduction"),
        (["--band", "300:100"], "--band"),
        (["--amplitudes", "-3"], "--amplitudes"),
        (["--modes", "3"], "--modes"),
        (["--contacts", "lumped:0"], "--contacts"),
        (["--preset", "nope"], "preset"),
    ],
)
def test_bad_input_exits_2_before_solving(capsys, argv, fragment):
    code = main(["hbm", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err


def test_a_branch_that_cannot_start_is_reported_not_raised():
    """An amplitude far beyond contact loss: the run returns the branch with
    completed=False, where it stopped and why (no exception)."""
    result = run_hbm(REDUCED, HBMSpec(modes=1, amplitudes_n=(1e4,), backbones=False))
    (branch,) = result.branches
    assert not branch.branch.completed and branch.branch.message
    assert math.isfinite(branch.branch.stop_omega_rad_s)
    assert branch.to_dict()["completed"] is False


def test_worker_processes_give_exactly_the_one_process_result():
    """Branches and backbones solved in 2 worker processes equal the one-process run
    bit for bit (each task is the same function of the same inputs), in the same order."""
    spec = HBMSpec(modes=2, harmonics=3)
    here = run_hbm(REDUCED, spec)
    pooled = run_hbm(REDUCED, replace(spec, workers=2))
    assert [(b.mode, b.amplitude_n) for b in pooled.branches] == [(b.mode, b.amplitude_n) for b in here.branches]
    assert [b.mode for b in pooled.backbones] == [b.mode for b in here.backbones] == [1, 2]
    for a, b in zip(here.branches, pooled.branches):
        np.testing.assert_array_equal(a.branch.coefficients, b.branch.coefficients)
        np.testing.assert_array_equal(a.branch.stable, b.branch.stable)
    for a, b in zip(here.backbones, pooled.backbones):
        np.testing.assert_array_equal(a.backbone.coefficients, b.backbone.coefficients)
    assert any(np.any(b.branch.open_fraction > 0) for b in here.branches)  # the nonlinear regime is exercised


def test_workers_out_of_range_exit_2(capsys):
    code = main(["hbm", "--workers", "0"])
    _, err = capsys.readouterr()
    assert code == 2 and "--workers" in err
    with pytest.raises(ValueError, match="workers"):
        HBMSpec(workers=0)


def test_text_says_no_fold_and_no_contact_loss(small_amplitude):
    _, result = small_amplitude
    text = result.to_text()
    assert "no fold" in text and "no contact opens on a stable state" in text and "no unstable point" in text
    assert "folds at none" not in text and "from none" not in text


def test_cli_compliance_series_is_the_reports_series_reading(tmp_path, capsys):
    """``prsa hbm --compliance series`` runs the report's reading "Hertz in series with a
    linear spring" (comparisons/report/hbm_sections.py ``reading_runs``): the same
    branches, point for point, at the preset's bands and default forces."""
    from comparisons.report.hbm_sections import READINGS, reading_runs

    (name, changes), = [(n, c) for n, c in READINGS if c]
    assert dict(changes) == {"compliance": "series"}
    base = HBMSpec(modes=1, harmonics=3, reduction=6)  # the report's spec, smaller
    report = reading_runs(REDUCED, base)[name]
    params = tmp_path / "reduced.toml"
    params.write_text(design_to_toml(REDUCED))
    code = main(["hbm", "--params", str(params), "--modes", "1", "--harmonics", "3", "--reduction", "6",
                 "--compliance", "series", "--workers", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    cli = json.loads(out)
    assert cli["spec"]["model_changes"] == {"compliance": "series"}
    expected = [b.to_dict() for b in report.branches]
    assert len(expected) == 3  # the preset's three default forces
    for got, want in zip(cli["branches"], expected, strict=True):
        got.pop("wall_s"), want.pop("wall_s")
        assert got == want


def test_cli_hunt_crossley_reaches_the_contact_law(tmp_path, capsys, monkeypatch):
    """``--damping-model hunt-crossley`` and ``--damping-ratio`` change the HB model's
    damping (as the docs' Hunt-Crossley run: the preset's damping with the law changed)."""
    import comparisons.hbm.solve as solve
    from mbs_models.presets import get_preset

    seen = {}
    real = solve._run_hbm

    def capture(design, spec, progress):
        seen["spec"] = spec
        raise KeyboardInterrupt

    monkeypatch.setattr(solve, "_run_hbm", capture)
    code = main(["hbm", "--modes", "1", "--damping-model", "hunt-crossley", "--damping-ratio", "0.03", "--json"])
    out, _ = capsys.readouterr()
    assert code == 130 and json.loads(out)["exit_status"] == 130 and real is not capture
    damping = dict(seen["spec"].model_changes)["damping"]
    preset = get_preset("study-calibrated").options.damping
    assert damping == replace(preset, contact_damping_model="hunt-crossley", contact_damping_ratio=0.03)


def test_a_branch_without_points_has_an_empty_frf():
    """A branch that found no start solution (prsa hbm --amplitudes 300 on the swing) exports
    no FRF points instead of failing in the reshape (it was exit 1 with --out)."""
    from types import SimpleNamespace

    from comparisons.hbm.solve import HBMBranch

    empty = SimpleNamespace(branch=SimpleNamespace(coefficients=np.zeros((0, 0)), harmonics=5), amplitude_n=300.0)
    assert HBMBranch.first_harmonic_frf(empty, np.ones(12)).shape == (0,)
    full = SimpleNamespace(branch=SimpleNamespace(coefficients=np.arange(2 * 11 * 2, dtype=float).reshape(2, 22),
                                                  harmonics=5), amplitude_n=2.0)
    h = HBMBranch.first_harmonic_frf(full, np.array([1.0, 0.0]))
    # a_1 = q[:, 1, 0], b_1 = q[:, 2, 0]: (a_1 - i b_1) / A
    np.testing.assert_allclose(h, (np.array([2.0, 24.0]) - 1j * np.array([4.0, 26.0])) / 2.0)


@pytest.fixture(scope="module")
def bistable_swing():
    """The reduced design's f1 at 23 N: two folds, and near them a complex pair of the
    lateral pair crosses the unit circle twice (about 7 s)."""
    return run_hbm(REDUCED, HBMSpec(modes=1, amplitudes_n=(23.0,), backbones=False))


def test_bifurcations_peaks_and_contact_loss_reach_the_outputs(bistable_swing):
    """Issue 21 on the PRSA: the JSON lists every bifurcation with the issue's keys, the
    critical motion named by the basis modes' labels; the peak is the largest stable
    response and the unstable one is separate; contact loss on stable states is an
    interval list; the report separates the unstable parts by their cause."""
    from comparisons.report.hbm_sections import _bifurcation_list, _unstable_ranges

    (hb,) = bistable_swing.branches
    br = hb.branch
    data = hb.to_dict()
    types = [b["type"] for b in data["bifurcations"]]
    assert types.count("fold") == 2 and len(br.folds) == 2
    labels = set(bistable_swing.systems[1].mode_labels)
    for b in data["bifurcations"]:
        assert {"type", "frequency_hz", "response_amplitude_um", "multipliers", "critical_motion"} <= set(b)
        assert b["type"] in ("fold", "branch-point", "period-doubling", "neimark-sacker")
        assert any(b["critical_motion"].startswith(label) for label in labels), b["critical_motion"]
        if b["located"] != "interpolated" and b["type"] != "fold":
            assert b["multiplier_modulus"] == pytest.approx([1.0] * len(b["multipliers"]), abs=1e-4)
    # the stable peak: no stable point above it; the unstable peak: the largest unstable point or boundary
    stable_max = float(np.max(br.response_amplitude[br.stable]))
    assert br.peak.response_amplitude >= stable_max - 1e-12
    assert data["peak"]["response_amplitude_um"] == pytest.approx(1e6 * br.peak.response_amplitude)
    assert data["unstable_peak"]["response_amplitude_um"] >= 1e6 * float(np.max(br.response_amplitude[~br.stable])) - 1e-6
    assert data["contact_open_intervals_hz"] and all(lo <= hi for lo, hi in data["contact_open_intervals_hz"])
    assert data["contact_loss_onset_along_path_hz"] == data["contact_loss_onset_hz"]
    text = bistable_swing.to_text()
    assert "peak (stable)" in text and "largest unstable" in text and "contacts open on stable states" in text
    assert "fold" in _bifurcation_list(hb) and "real μ > 1" in _unstable_ranges(hb)



@pytest.mark.slow
def test_default_300_n_axial_branch_bifurcations():
    """The default design's 300 N axial branch (issue 21): folds at the turning points, a
    Neimark-Sacker pair gained on the middle branch and lost on the upper branch, towards
    lateral motion and 2-node bending (the independent shooting check of the issue: a
    purely lateral eigenvector, lateral + 2-node bending combination resonance, end of the
    interval at 732.4 Hz in converged bases; here within 0.5 % at the default H = 5); the
    largest stable response 39-40 um at that end (the issue: 39-40 um near 732-736 Hz)."""
    from mbs_models.contact_system import contact_system, reduce_contact_system
    from mbs_models.parameters import PRSADesign
    from mbs_models.steady_state import frequency_response

    spec = HBMSpec()
    frf_spec = spec.frf_spec()
    design = PRSADesign()
    plans, _ = plan_run(design, frf_spec)
    plan = next(p for p in plans if p.label == "axial")
    model = build_linear_model(design, model_options(frf_spec))
    b, c = sensor_rows(model, plan, frf_spec.force_z_m)
    reduced = reduce_contact_system(contact_system(model, b, c), spec.reduction, model=model)
    branch = frequency_response(reduced.system, 300.0, (2 * math.pi * plan.low_hz, 2 * math.pi * plan.high_hz),
                                spec.harmonics, coordinate_labels=reduced.coordinate_names)
    kinds = [(e.type, e.direction) for e in branch.bifurcations]
    assert kinds.count(("fold", "gains")) == 1 and kinds.count(("fold", "loses")) == 1
    ns = [e for e in branch.bifurcations if e.type == "neimark-sacker"]
    assert [e.direction for e in ns] == ["gains", "loses"]
    end = ns[-1]
    assert end.frequency_hz == pytest.approx(732.4, rel=5e-3)
    assert "lateral" in end.critical_motion and "bending (2 nodes)" in end.critical_motion
    assert [abs(m) for m in end.multipliers] == pytest.approx([1.0, 1.0], abs=1e-4)
    assert 39.0e-6 <= branch.peak.response_amplitude <= 40.0e-6
    assert branch.peak.frequency_hz == pytest.approx(end.frequency_hz, abs=1e-6)
    assert branch.unstable_peak.response_amplitude > branch.peak.response_amplitude
