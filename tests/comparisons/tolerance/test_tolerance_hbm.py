"""``prsa tolerance --job hbm`` and ``prsa hbm`` with manufacturing errors: the harmonic balance
of the nonlinear model at its own static equilibrium with the errors
(:mod:`mbs_models.error_equilibrium`).

The default-suite cases analyse the swing mode of the study-calibrated preset only, on
``prsa hbm``'s lumped:15 contacts (about 4 s a sample); the default per-thread two-mode study
of the physical preset (20-40 s a sample) is ``slow``.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.hbm.solve import HBMSpec, run_hbm
from comparisons.tolerance.jobs import SampleTask, hbm_columns, run_sample
from comparisons.tolerance.run import run_tolerance
from comparisons.tolerance.spec import ToleranceSpecError, make_tolerance_spec
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameters import PRSADesign

PRESET = "study-calibrated"
ERRORS = ManufacturingErrors(screw_lead_error_um=-2.0, nut_lead_error_um=1.0, roller_pitch_error_um=0.5)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """Two G5 samples of the hbm job (swing mode), serially."""
    spec = make_tolerance_spec("G5", 2, 0, "hbm", PRESET, hbm_modes=(1,), hbm_contacts=15)
    return run_tolerance(spec, tmp_path_factory.mktemp("tol") / "hbm", engine="serial", figures=False)


def test_the_hbm_job_gives_a_row_per_sample_and_percentiles(study):
    assert study.done == 2 and study.failed == 0
    header = study.table.read_text().splitlines()[0].split(",")
    assert set(hbm_columns((1,))) <= set(header) and "mode2_peak_hz" not in header
    summary = study.to_dict()
    loss = summary["percentiles"]["mode1_contact_loss_force_n"]
    assert loss["count"] == 2 and loss["p5"] <= loss["p50"] <= loss["p95"]
    assert "mode1_label" not in summary["percentiles"]  # a text column has no percentiles
    nominal = study.nominal
    for outcome in study.outcomes.values():
        row = outcome["result"]
        assert row["mode1_label"] == "swing" and row["hb_open_contacts"] == 0
        assert 0.0 < row["mode1_contact_loss_force_n"] and row["mode1_peak_um"] > 0.0
        # the errors move the static state: forces spread about the nominal ones, peaks shift
        assert (row["hb_min_contact_force_n"], row["hb_max_contact_force_n"]) != (nominal["hb_min_contact_force_n"],
                                                                                 nominal["hb_max_contact_force_n"])
        assert row["mode1_peak_hz"] != nominal["mode1_peak_hz"]
        assert abs(row["mode1_peak_hz"] / nominal["mode1_peak_hz"] - 1.0) < 0.02


def test_the_nominal_row_is_the_sweeps_hbm_job_on_the_two_bar_design(study):
    """Zero errors: the hbm job's nominal (a three-body base without errors) is the harmonic
    balance of the two-bar share, computed here by the sweep's own hbm job (its own system)."""
    from comparisons.sweeps.hbm_job import HBMJobOptions, run

    reference = run(replace(PRSADesign(), load_share="elastic"), PRESET, HBMJobOptions(modes=1))
    for name in ("peak_hz", "peak_um", "contact_loss_force_n", "contact_loss_hz", "force_n"):
        assert study.nominal[f"mode1_{name}"] == pytest.approx(reference[f"mode1_{name}"], rel=1e-9), name


def test_a_failed_equilibrium_is_a_one_line_sample_failure(monkeypatch):
    import mbs_models.error_equilibrium as ee

    def fail(*args, **kwargs):
        raise ee.ErrorEquilibriumFailure("no static equilibrium with the manufacturing errors: roller 3 carries no load")

    monkeypatch.setattr(ee, "solve_error_equilibrium", fail)
    design = PRSADesign(load_share="three-body", errors=ERRORS)
    out = run_sample(SampleTask(0, "k", "hbm", PRESET, design, (1,), 15))
    assert out["status"] == "failed" and out["error"].startswith("no static equilibrium") and "traceback" not in out


def test_hbm_modes_are_checked():
    with pytest.raises(ToleranceSpecError, match="hbm_modes"):
        make_tolerance_spec("G5", 2, 0, "hbm", hbm_modes=(3,))
    spec = make_tolerance_spec("G5", 2, 0, "hbm")
    assert spec.preset == "physical" and spec.hbm_modes == (1, 2) and spec.hbm_contacts is None  # per thread
    assert spec.to_dict()["hbm_modes"] == [1, 2] and spec.to_dict()["hbm_contacts"] is None
    with pytest.raises(ToleranceSpecError, match="--contacts applies to --job hbm only"):
        make_tolerance_spec("G5", 2, 0, "modes", hbm_contacts=15)
    with pytest.raises(ToleranceSpecError, match="allowed lumped:1 .. lumped:75 or per-thread"):
        make_tolerance_spec("G5", 2, 0, "hbm", hbm_contacts=76)
    assert make_tolerance_spec("G5", 2, 0, "hbm", hbm_contacts=15).sample(0).key != spec.sample(0).key
    # the modes are part of every sample's key (a study with other modes is another study)
    other = make_tolerance_spec("G5", 2, 0, "hbm", hbm_modes=(2,))
    assert spec.sample(0).key != other.sample(0).key


@pytest.mark.parametrize(("argv", "words"), [
    (["--job", "stiffness", "--contacts", "lumped:5"], "--contacts applies to --job hbm only"),
    (["--job", "hbm", "--contacts", "lumped:0"], "--contacts must be 'per-thread' or 'lumped:N'"),
    (["--job", "hbm", "--preset", "nope"], "unknown preset 'nope'"),
])
def test_cli_bad_hbm_input_is_one_line_and_exit_2(capsys, tmp_path, argv, words):
    code = main(["tolerance", "--class", "G5", "--samples", "2", *argv, "--out", str(tmp_path / "x")])
    _, err = capsys.readouterr()
    assert code == 2 and words in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_prsa_hbm_runs_a_design_file_with_errors(capsys, tmp_path):
    """It exited 2 before (the three-body share the errors need was refused)."""
    path = tmp_path / "errors.toml"
    path.write_text('load_share = "three-body"\n\n[errors]\nscrew_lead_error_um = -2.0\nnut_lead_error_um = 1.0\n')
    code = main(["hbm", "--params", str(path), "--modes", "1", "--amplitudes", "2", "--harmonics", "3", "--reduction", "6",
                 "--contacts", "lumped:5", "--workers", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    state = data["static_state"]
    assert state["method"] == "equilibrium" and state["nominal_load_share"] == "elastic"
    assert state["relative_residual"] <= 1e-9 and state["errors"]["screw_lead_error_um"] == -2.0
    assert state["min_contact_force_n"] != state["nominal_min_contact_force_n"]
    assert data["branches"][0]["completed"]


def test_the_default_hbm_has_no_static_state_key():
    result = run_hbm(PRSADesign(), HBMSpec(modes=1, amplitudes_n=(1.0,), backbones=False, harmonics=3, reduction=6,
                                           lumped_contacts=5))
    assert result.static_state is None and "static_state" not in result.to_dict()


def test_the_exudyn_frf_still_refuses_the_three_body_share(capsys, tmp_path):
    path = tmp_path / "tb.toml"
    path.write_text('load_share = "three-body"\n')
    code = main(["frf", "--params", str(path)])
    _, err = capsys.readouterr()
    assert code == 2 and "three-body" in err and "Traceback" not in err


@pytest.mark.slow
def test_full_size_two_mode_study_of_the_physical_preset(tmp_path):
    """Three G5 samples, both modes, the physical preset, one contact per thread (the default):
    the errors leave contacts barely closed, so the first contact opens at resonance at a
    fraction of the nominal force, as the linear estimate of the modes job says."""
    spec = make_tolerance_spec("G5", 3, 0, "hbm")
    result = run_tolerance(spec, tmp_path / "full", engine="serial", figures=True)
    assert result.done == 3
    nominal = result.nominal
    assert nominal["hb_open_contacts"] == 0 and nominal["mode2_contact_loss_force_n"] > 100.0
    for outcome in result.outcomes.values():
        row = outcome["result"]
        for m in (1, 2):
            assert 0.0 < row[f"mode{m}_contact_loss_force_n"] < 0.5 * nominal[f"mode{m}_contact_loss_force_n"]
            assert math.isfinite(row[f"mode{m}_peak_hz"])
        assert row["hb_min_contact_force_n"] < nominal["hb_min_contact_force_n"]
    assert result.histograms is not None and result.worst_figure is not None and np.isfinite(result.wall_s)


def test_helical_phasing_reads_the_lead_errors_where_the_models_contacts_are():
    """With ``phasing = "helical"`` the harmonic balance's contact rows read a lead error at
    the helix-shifted heights of the model's own contact points (the gaps differ from "off"
    by the shift, thread for thread), and a hbm sample runs on that model."""
    from mbs_models.error_equilibrium import contact_row_gaps_m, nonlinear_nominal_design
    from mbs_models.linear import build_linear_model
    from mbs_models.presets import get_preset

    design = replace(PRSADesign(), load_share="three-body", errors=ManufacturingErrors(screw_lead_error_um=-8.0))
    options = get_preset(PRESET).options_for(None)
    gaps = {}
    for phasing in ("off", "helical"):
        model = build_linear_model(nonlinear_nominal_design(design), replace(options, phasing=phasing))
        gaps[phasing] = contact_row_gaps_m(design, model)
    step = 8e-6 / (design.threads_per_roller - 1)  # the lead error per thread
    shift = gaps["helical"] - gaps["off"]
    assert np.all(np.abs(shift) <= step * (1 + 1e-9)) and np.ptp(shift) > 0.1 * step
    row = run_sample(SampleTask(0, "h", "hbm", PRESET, design, (1,), 15, "helical"))
    assert row["status"] == "done", row["error"]
    off = run_sample(SampleTask(0, "o", "hbm", PRESET, design, (1,), 15, "off"))
    assert off["status"] == "done" and row["result"]["roller_max_to_mean"] > off["result"]["roller_max_to_mean"]
