"""``prsa tolerance``: the study on the sweep engine (serial, a process pool, a 2-worker Dask
LocalCluster), reproducible samples, resume, the table, percentiles and figures, the modes
job, failures with their reason, the command line, and the error-source comparison."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from comparisons.cli.main import main
from comparisons.tolerance.run import run_tolerance
from comparisons.tolerance.sources import compare_error_sources, comparison_text
from comparisons.tolerance.spec import ToleranceSpecError, make_tolerance_spec
from mbs_models.design_files import design_to_toml
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameters import PRSADesign


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """A serial 30-sample G3 study (seed 5), run once."""
    spec = make_tolerance_spec("G3", 30, 5)
    return run_tolerance(spec, tmp_path_factory.mktemp("tol") / "serial", engine="serial")


# -- reproducibility ------------------------------------------------------------------------
def test_same_seed_gives_a_byte_identical_table(serial, tmp_path):
    again = run_tolerance(make_tolerance_spec("G3", 30, 5), tmp_path / "again", engine="serial", figures=False)
    assert again.table.read_bytes() == serial.table.read_bytes()
    other = run_tolerance(make_tolerance_spec("G3", 30, 6), tmp_path / "other", engine="serial", figures=False)
    assert other.table.read_bytes() != serial.table.read_bytes()
    # a sample does not depend on how many are drawn
    fewer = make_tolerance_spec("G3", 10, 5)
    assert [s.design for s in fewer.sample_list] == [s.design for s in serial.spec.sample_list[:10]]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_process_pool_of_one_or_two_workers_gives_the_serial_table(serial, tmp_path, workers):
    result = run_tolerance(make_tolerance_spec("G3", 30, 5), tmp_path / f"w{workers}", engine="processes",
                           workers=workers, figures=False)
    assert result.samples_per_task > 1  # the samples travel in batches
    assert result.done == 30
    assert result.table.read_bytes() == serial.table.read_bytes()


def test_a_dask_local_cluster_of_two_workers_gives_the_serial_table(serial, tmp_path):
    pytest.importorskip("distributed")
    result = run_tolerance(make_tolerance_spec("G3", 30, 5), tmp_path / "dask", engine="dask", workers=2, figures=False)
    assert result.engine == "dask" and result.workers == 2
    assert result.table.read_bytes() == serial.table.read_bytes()


def test_resume_reuses_what_verifies_and_recomputes_the_rest(serial, tmp_path):
    spec = make_tolerance_spec("G3", 30, 5)
    out = tmp_path / "study"
    run_tolerance(spec, out, engine="serial", figures=False)
    (out / "points" / "00003.json").unlink()
    (out / "points" / "00004.json").write_text("{garbage")
    with pytest.raises(ToleranceSpecError) as info:
        run_tolerance(spec, out, engine="serial", figures=False)
    assert info.value.key == "--out" and "holds a study already" in str(info.value)
    resumed = run_tolerance(spec, out, engine="serial", figures=False, resume=True)
    assert (resumed.reused, resumed.computed) == (28, 2)
    assert [i for i, _ in resumed.invalid] == [4]
    assert resumed.table.read_bytes() == serial.table.read_bytes()
    with pytest.raises(ToleranceSpecError) as info:
        run_tolerance(make_tolerance_spec("G3", 30, 6), out, engine="serial", figures=False, resume=True)
    assert info.value.key == "--resume" and "seed" in str(info.value)


# -- the outputs ------------------------------------------------------------------------------
def test_table_summary_and_figures(serial):
    out = serial.out_dir
    header = serial.table.read_text().splitlines()[0].split(",")
    assert header[0] == "sample" and "screw_lead_error_um" in header and "roller_pitch_error_um_r10" in header
    assert "screw_start_offset_um_k4" in header and "axial_stiffness_n_per_um" in header and header[-2:] == ["status", "error"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["class"] == "G3" and summary["seed"] == 5 and summary["samples"] == 30
    assert summary["done"] == 30 and summary["failed"] == 0
    for column in ("axial_stiffness_n_per_um", "screw_thread_max_to_mean", "roller_max_to_mean", "max_pressure_mpa"):
        p = summary["percentiles"][column]
        assert p["p5"] <= p["p50"] <= p["p95"] and p["count"] == 30
    # errors lower the stiffness and spread the load over the rollers, against the nominal design
    assert summary["percentiles"]["axial_stiffness_n_per_um"]["p95"] < summary["nominal"]["axial_stiffness_n_per_um"]
    assert summary["nominal"]["roller_max_to_mean"] == pytest.approx(1.0, abs=1e-12)
    assert summary["percentiles"]["roller_max_to_mean"]["p5"] > 1.0
    assert isinstance(summary["worst_sample"], int)
    for name in ("histograms.png", "worst_sample.png"):
        assert (out / name).stat().st_size > 10_000
    assert "P50" in serial.to_text()


def test_the_modes_job_gives_frequencies_and_contact_loss(tmp_path):
    result = run_tolerance(make_tolerance_spec("G1", 2, 0, "modes"), tmp_path / "modes", engine="serial", figures=False)
    assert result.done == 2
    nominal = result.nominal
    for outcome in result.outcomes.values():
        row = outcome["result"]
        assert row["f1_label"] == "swing"
        assert 0.9 * nominal["f1_hz"] < row["f1_hz"] <= nominal["f1_hz"] * 1.001
        assert 0.9 * nominal["f2_hz"] < row["f2_hz"] <= nominal["f2_hz"] * 1.001
        assert 0.0 < row["mode1_contact_loss_n"] <= row["mode1_contact_loss_1pct_n"]
        assert 0.0 < row["mode2_contact_loss_n"] <= row["mode2_contact_loss_1pct_n"]
        # errors make the first contact open earlier than on the nominal design
        assert row["mode2_contact_loss_n"] < nominal["mode2_contact_loss_n"]


def test_errors_that_unload_a_roller_fail_the_modes_sample_with_the_reason(tmp_path):
    base = PRSADesign(errors=ManufacturingErrors(screw_eccentricity_um=10.0))
    stiffness = run_tolerance(make_tolerance_spec("G0", 2, 0, "stiffness", base=base), tmp_path / "s", engine="serial",
                              figures=False)
    assert stiffness.done == 2 and all(o["result"]["unloaded_rollers"] > 0 for o in stiffness.outcomes.values())
    modes = run_tolerance(make_tolerance_spec("G0", 2, 0, "modes", base=base), tmp_path / "m", engine="serial",
                          figures=False)
    assert modes.failed == 2
    for outcome in modes.outcomes.values():
        assert "carries no load" in outcome["error"] and "\n" not in outcome["error"]
        assert "Traceback" not in outcome["error"]
    assert "carries no load" in modes.table.read_text()


# -- the command line -------------------------------------------------------------------------
def test_cli_lists_the_classes(capsys):
    code, out, _ = run(capsys, "tolerance", "--classes", "--json")
    data = json.loads(out)
    assert code == 0 and [c["name"] for c in data["classes"]] == ["G0", "G1", "G3", "G5"]
    assert {"name", "v_300p_um", "v_2pi_p_um", "lead_deviation_limit_um"} <= set(data["classes"][0])
    code, out, _ = run(capsys, "tolerance", "--classes")
    assert code == 0 and "G5" in out and "v_300p" in out


@pytest.mark.parametrize(("argv", "words"), [
    (["--class", "C5", "--samples", "3"], "'C5' is not a tolerance class; allowed: G0, G1, G3, G5"),
    (["--class", "G5", "--samples", "-3"], "--samples = -3 is out of range; allowed [1, 100000]"),
    (["--class", "G5", "--samples", "0"], "--samples = 0 is out of range"),
    (["--class", "G5", "--samples", "2", "--seed", "-1"], "--seed = -1 is out of range"),
    (["--samples", "2"], "--class required"),
    (["--class", "G5", "--samples", "2", "--preset", "physical"], "--preset applies to --job modes and --job hbm only"),
    (["--class", "G5", "--samples", "2", "--job", "modes", "--preset", "nope"], "unknown preset 'nope'"),
])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, words):
    code, _, err = run(capsys, "tolerance", *argv, "--out", tmp_path / "x")
    assert code == 2
    assert words in err and "Traceback" not in err
    assert len([line for line in err.splitlines() if line.startswith(("prsa: error", "prsa tolerance"))]) == 1
    assert not (tmp_path / "x" / "samples.csv").exists()


def test_cli_runs_a_study_and_every_sample_failing_is_exit_3(capsys, tmp_path):
    code, out, err = run(capsys, "tolerance", "--class", "G1", "--samples", "4", "--seed", "3", "--out", tmp_path / "ok",
                         "--workers", "1", "--json")
    data = json.loads(out)
    assert code == 0 and data["done"] == 4 and data["class"] == "G1" and data["seed"] == 3
    assert set(data["percentiles"]["axial_stiffness_n_per_um"]) >= {"p5", "p50", "p95"}
    params = tmp_path / "ecc.toml"
    params.write_text("load_share = 'three-body'\n[errors]\nscrew_eccentricity_um = 10.0\n")
    code, out, err = run(capsys, "tolerance", "--params", params, "--class", "G0", "--samples", "2", "--job", "modes",
                         "--out", tmp_path / "bad", "--workers", "1")
    assert code == 3
    assert "every sample of the tolerance study failed" in err and "carries no load" in err
    assert "Traceback" not in err


def test_stiffness_reports_the_share_with_the_files_errors(capsys, tmp_path):
    params = tmp_path / "errors.toml"
    params.write_text("[errors]\nscrew_lead_error_um = -2.0\nroller_pitch_error_um = 1.0\n"
                      "screw_start_offsets_um = [0.0, 1.0, -1.0, 0.5, 0.0]\n")
    code, out, err = run(capsys, "stiffness", "--params", params, "--load-share", "three-body", "--json")
    assert code == 0
    with_errors = json.loads(out)
    code, out, _ = run(capsys, "stiffness", "--load-share", "three-body", "--json")
    nominal = json.loads(out)
    assert "per_roller" in with_errors and "per_roller" not in nominal
    assert with_errors["screw_side_load_ratio_max_to_mean"] != pytest.approx(nominal["screw_side_load_ratio_max_to_mean"])
    # without the three-body share the errors are refused, not silently dropped
    code, _, err = run(capsys, "stiffness", "--params", params)
    assert code == 2 and "load_share" in err and "three-body" in err and "Traceback" not in err


# -- Fu et al.: which source moves the load -------------------------------------------------------
def test_error_source_comparison():
    result = compare_error_sources(size_um=2.0, samples=4, seed=1)
    for source in ("screw", "nut"):  # shared by every roller: the rollers stay equal
        assert result["random"][source]["roller_max_to_mean"]["p95"] == pytest.approx(1.0, abs=1e-9)
        for case in result["deterministic"][source].values():
            assert case["roller_max_to_mean"] == pytest.approx(1.0, abs=1e-9)
    assert result["random"]["roller"]["roller_max_to_mean"]["p50"] > 1.0
    assert "| screw | +2 µm |" in comparison_text(result)


def test_the_study_keeps_the_designs_own_errors():
    base = PRSADesign(errors=ManufacturingErrors(nut_lead_error_um=1.0))
    spec = make_tolerance_spec("G1", 2, 0, base=base)
    sample = spec.sample_list[0]
    assert sample.design.errors.nut_lead_error_um == pytest.approx(1.0 + sample.errors.nut_lead_error_um)
    assert sample.design.load_share == "three-body"
    assert spec.to_dict()["design_errors"] == {"nut_lead_error_um": 1.0}
    assert "[errors]" in design_to_toml(replace(sample.design))


def test_a_held_lock_refuses_before_the_directory_is_read(tmp_path, monkeypatch):
    """Two runs into one directory: the second is refused by the lock before it reads the
    directory's state (it once read the state first and locked after, so two --resume runs
    could both plan the same samples)."""
    import subprocess
    import sys

    from comparisons.runtime.checkpoints import DirectoryLockedError
    from comparisons.sweeps.store import SweepStore

    out = tmp_path / "held"
    out.mkdir()
    opened = []
    original = SweepStore.open
    monkeypatch.setattr(SweepStore, "open", lambda self, *a, **k: opened.append(1) or original(self, *a, **k))
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time\n"
        "from comparisons.runtime.checkpoints import LOCK_NAME, directory_lock\n"
        f"with directory_lock({str(out)!r}, LOCK_NAME, '--out'):\n"
        "    print('held', flush=True); time.sleep(60)\n")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(DirectoryLockedError):
            run_tolerance(make_tolerance_spec("G3", 2, 5), out, engine="serial", figures=False, resume=True)
    finally:
        holder.kill()
        holder.wait()
    assert opened == []


# -- helical phasing ------------------------------------------------------------------------
def test_helical_phasing_is_kept_in_the_study_and_off_keeps_the_old_keys(tmp_path):
    off = make_tolerance_spec("G3", 4, 5)
    helical = make_tolerance_spec("G3", 4, 5, phasing="helical")
    assert off.to_dict()["phasing"] == "off" and helical.to_dict()["phasing"] == "helical"
    # "off" leaves the sample keys and the fingerprint as they were before the option existed
    assert "phasing" not in off.options_dict()
    assert [s.key for s in off.sample_list] != [s.key for s in helical.sample_list]
    assert off.fingerprint != helical.fingerprint
    # the same errors, read at other heights: a lead error moves load between the rollers
    design = replace(PRSADesign(), load_share="three-body",
                     errors=ManufacturingErrors(screw_lead_error_um=-8.0))
    from comparisons.tolerance.jobs import stiffness_row

    assert stiffness_row(design)["roller_max_to_mean"] == pytest.approx(1.0, abs=1e-12)
    assert stiffness_row(design, "helical")["roller_max_to_mean"] > 1.01
    result = run_tolerance(helical, tmp_path / "h", engine="serial", figures=False)
    assert result.done == 4 and result.to_dict()["phasing"] == "helical"
    assert "helical phasing" in result.to_text()


def test_unknown_phasing_is_refused_before_any_work(capsys, tmp_path):
    with pytest.raises(ToleranceSpecError, match="--phasing"):
        make_tolerance_spec("G3", 2, 0, phasing="spiral")
    code, out, err = run(capsys, "tolerance", "--class", "G3", "--samples", "2", "--phasing", "spiral",
                         "--out", tmp_path / "x")
    assert code == 2 and "--phasing" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()
