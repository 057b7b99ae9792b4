"""New-user findings on the command line: warnings in the JSON, rollers that overlap,
``--thread-stiffness`` as given, ``--loading`` under the uniform share, errors under
``--json``, help texts, the physics and damping options of ``prsa frf`` / ``prsa hbm``."""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace

import pytest

from comparisons.cli.main import build_parser, main
from mbs_models import PRSADesign
from mbs_models.design_files import design_to_toml
from mbs_models.parameters import check_roller_spacing, roller_count_limit
from mbs_models.presets import get_preset
from tests.reduced import REDUCED


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def geometry_warnings(err: str) -> list[str]:
    prefix = "prsa: geometry warning: "
    return [line[len(prefix):] for line in err.splitlines() if line.startswith(prefix)]


@pytest.fixture(scope="module")
def warning_design(tmp_path_factory):
    """The reduced design with a nut helix angle that does not match its pitch (two
    geometry warnings, a valid design)."""
    folder = tmp_path_factory.mktemp("warn")
    (folder / "warn.toml").write_text(design_to_toml(replace(REDUCED, nut_helix_angle_rad=math.radians(1.2))))
    (folder / "plain.toml").write_text(design_to_toml(REDUCED))
    return str(folder / "warn.toml"), str(folder / "plain.toml")


# -- 1. the JSON carries the warnings stderr shows ---------------------------------------------
def test_stiffness_json_carries_the_geometry_warnings(capsys):
    code, out, err = run(capsys, "stiffness", "--roller-radius", "3", "--json")
    assert code == 0
    shown = geometry_warnings(err)
    assert shown and any("helix angle" in m for m in shown)
    data = json.loads(out)
    assert all(m in data["warnings"] for m in shown), (shown, data["warnings"])


@pytest.mark.parametrize("argv", [
    ["modes", "--n", "4"],
    ["study", "preload"],
    ["crosscheck", "--contacts", "lumped:2", "--n", "2"],
    ["hbm", "--modes", "1", "--amplitudes", "0.001", "--harmonics", "1", "--reduction", "2", "--workers", "1"],
    ["frf", "--preset", "study", "--modes", "1", "--direction", "up", "--band", "10:40", "--amplitudes", "0.1",
     "--workers", "1"],
])
def test_every_design_command_has_the_warnings_in_its_json(capsys, warning_design, argv):
    warn, plain = warning_design
    code, out, err = run(capsys, *argv, "--params", warn, "--json")
    assert code == 0, err
    shown = geometry_warnings(err)
    assert len(shown) >= 2
    data = json.loads(out)
    assert all(m in data["warnings"] for m in shown)
    code, out, err = run(capsys, *argv, "--params", plain, "--json")  # no warnings: the key is there, empty
    assert code == 0, err
    assert json.loads(out)["warnings"] == []


# -- 2. rollers that overlap are refused ------------------------------------------------------
def test_the_largest_roller_count_of_table_1():
    d = PRSADesign()
    # independent: n rollers of radius r_r fit on the circle r_s + r_r while sin(pi/n) >= r_r / (r_s + r_r)
    largest = math.floor(math.pi / math.asin(d.roller_radius_m / (d.screw_radius_m + d.roller_radius_m)))
    assert largest == 12 and roller_count_limit(d) == largest
    check_roller_spacing(replace(d, roller_count=11))
    check_roller_spacing(replace(d, roller_count=largest))
    with pytest.raises(ValueError, match=r"roller_count = 13 is out of range; allowed \[1, 12\]"):
        check_roller_spacing(replace(d, roller_count=largest + 1))


@pytest.mark.parametrize("count, code", [(11, 0), (12, 0), (13, 2), (14, 2), (40, 2)])
def test_roller_count_on_the_command_line(capsys, tmp_path, count, code):
    path = tmp_path / "rollers.toml"
    path.write_text(f"roller_count = {count}\n")
    status, out, err = run(capsys, "stiffness", "--params", str(path))
    assert status == code, err
    if code:
        assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert f"--params {path}: roller_count = {count} is out of range; allowed [1, 12]" in err


def test_an_overlapping_roller_radius_names_the_option(capsys):
    code, _, err = run(capsys, "stiffness", "--roller-radius", "4.5")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "--roller-radius 4.5 is out of range; allowed [0.063662, 4.11851] mm" in err and "overlap" in err


def test_the_studys_overlapping_row_is_still_computed_with_a_warning(capsys):
    """The study's own 4.5 mm row (11 rollers that overlap) stays a what-if row with a warning."""
    code, out, _ = run(capsys, "study", "roller-radius", "--json")
    assert code == 0
    row = next(r for r in json.loads(out)["rows"] if r["value"] == 4.5)
    assert any("overlap" in w for w in row["warnings"])


# -- 4. --thread-stiffness is used as given --------------------------------------------------------
def test_thread_stiffness_reaches_the_springs_unscaled(capsys):
    from comparisons.studies.modes import modes_report

    code, out, _ = run(capsys, "modes", "--thread-stiffness", "0.48", "--n", "4", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["thread_stiffness"] == {"source": "given", "series_tangent_n_per_um": pytest.approx(0.48, rel=1e-12),
                                        "stiffness_scale_applied": 1.0}
    report = modes_report(PRSADesign(), thread_stiffness_n_per_m=0.48e6, count=4)
    springs = report.result.model.contacts.series_tangent_n_per_m
    assert springs.min() == pytest.approx(0.48e6, rel=1e-12) and springs.max() == pytest.approx(0.48e6, rel=1e-12)


def test_the_calibrated_stiffness_given_reproduces_the_calibrated_preset(capsys):
    """Independent number: Hertz's series tangent at the preload (contact_laws) times the
    preset's stiffness scale, given as --thread-stiffness, is the preset's own model."""
    design = PRSADesign()
    scale = get_preset("study-calibrated").options.stiffness_scale
    hertz = float(design.thread_meshing().series_tangent_stiffness_n_per_m(design.thread_normal_preload_n))
    code, out, _ = run(capsys, "modes", "--thread-stiffness", repr(scale * hertz * 1e-6), "--n", "4", "--json")
    given = json.loads(out)
    code, out, _ = run(capsys, "modes", "--n", "4", "--json")
    preset = json.loads(out)
    assert given["f1_hz"] == pytest.approx(preset["f1_hz"], rel=1e-9)
    assert preset["thread_stiffness"]["source"] == "hertz"
    assert preset["thread_stiffness"]["series_tangent_n_per_um"] == pytest.approx(scale * hertz * 1e-6, rel=1e-9)
    code, out, _ = run(capsys, "modes", "--thread-stiffness", repr(hertz * 1e-6), "--n", "4", "--json")
    hertz_f1 = json.loads(out)["f1_hz"]  # unscaled Hertz springs: about 1 / sqrt(scale) higher, not the preset's
    assert hertz_f1 > 2.5 * preset["f1_hz"]


def test_thread_stiffness_with_a_series_compliance_is_refused(capsys):
    code, _, err = run(capsys, "modes", "--thread-stiffness", "1", "--compliance", "series")
    assert code == 2 and "--thread-stiffness" in err and "--compliance series" in err


# -- 5. --loading under the uniform share -------------------------------------------------------
@pytest.mark.parametrize("argv", [["stiffness"], ["modes"], ["stiffness", "--load-share", "uniform"], ["frf"], ["hbm"]])
def test_loading_without_a_share_along_the_threads_is_refused(capsys, argv):
    code, out, err = run(capsys, *argv, "--loading", "opposite-side")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--loading opposite-side has no effect" in err and "--load-share elastic" in err


def test_loading_with_the_elastic_share_runs(capsys):
    code, out, _ = run(capsys, "stiffness", "--load-share", "elastic", "--loading", "opposite-side", "--json")
    assert code == 0 and json.loads(out)["loading"] == "opposite-side"


# -- 6. errors under --json --------------------------------------------------------------------------
def test_interrupt_under_json_prints_the_error_object(capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("comparisons.studies.stiffness.stiffness_summary", interrupted)
    code, out, err = run(capsys, "stiffness", "--json")
    assert code == 130
    assert json.loads(out) == {"error": "prsa: interrupted", "exit_status": 130} and err.strip() == "prsa: interrupted"


def test_a_failure_after_the_result_is_one_object_with_both():
    from comparisons.cli.arguments import _json_object

    args = argparse.Namespace(_json_result={"branches": [1], "warnings": ["own"]}, _warnings=["own", "shown"],
                              _design_warnings=True)
    data = _json_object(args, "prsa: error: 1 of 2 branches stopped early", 3)
    assert data == {"branches": [1], "warnings": ["own", "shown"], "error": "prsa: error: 1 of 2 branches stopped early",
                    "exit_status": 3}


@pytest.mark.parametrize("argv, status", [
    (["frf", "--band", "800:100", "--json"], 2),
    (["hbm", "--harmonics", "0", "--json"], 2),
    (["sweep", "missing-spec.toml", "--json"], 2),
    (["compare", "--measured", "missing.uff", "--json"], 2),
    (["verify", "spring", "--json"], 2),
])
def test_usage_errors_under_json(capsys, argv, status):
    code, out, err = run(capsys, *argv)
    assert code == status
    assert json.loads(out) == {"error": err.strip(), "exit_status": status}


# -- 7. help texts ------------------------------------------------------------------------------------
def test_every_option_of_every_command_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    missing = [f"{name} {'/'.join(action.option_strings) or action.dest}"
               for name, p in sub.choices.items() for action in p._actions
               if not isinstance(action, argparse._HelpAction) and not action.help]
    assert missing == [] or all(m.split()[1] in ("parameter", "case", "spec") for m in missing), missing
    frf = sub.choices["frf"]
    helps = {a.option_strings[0]: a.help for a in frf._actions if a.option_strings}
    assert "swept sine" in helps["--method"] and "stepped" in helps["--method"]
    assert "upwards" in helps["--direction"]


# -- 3. large forces are refused before any simulation ------------------------------------------
def test_frf_beyond_the_time_domain_ceiling_is_refused_at_once(capsys):
    started = time.perf_counter()
    code, out, err = run(capsys, "frf", "--modes", "1", "--amplitudes", "100", "--json")
    assert time.perf_counter() - started < 30  # planning only (the run took 35-90 s before failing)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "--amplitudes: 100 N is out of range for mode 1 (swing" in err and "18] N" in err
    assert json.loads(out)["exit_status"] == 2


# -- 8. physics and damping options of frf and hbm ---------------------------------------------------
def test_frf_and_hbm_take_the_physics_and_damping_options():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name in ("frf", "hbm"):
        options = {s for a in sub.choices[name]._actions for s in a.option_strings}
        assert {"--compliance", "--phasing", "--nut", "--arrangement", "--load-share", "--preload",
                "--damping-model", "--damping-ratio"} <= options, name


def test_frf_spec_of_the_options(capsys, monkeypatch):
    """The options reach the FRF run's spec and model (captured before anything runs)."""
    captured = {}

    def stop(design, spec, workers, allow_long):
        captured["design"], captured["spec"] = design, spec
        raise KeyboardInterrupt

    monkeypatch.setattr("comparisons.frf.runs.prepare_frf_run", stop)
    code, _, _ = run(capsys, "frf", "--compliance", "series", "--damping-model", "hunt-crossley", "--damping-ratio", "0.03",
                     "--preload", "4000")
    assert code == 130
    from comparisons.frf.spec import model_options

    spec = captured["spec"]
    options = model_options(spec)
    assert options.compliance == "series" and options.damping.contact_damping_model == "hunt-crossley"
    assert options.damping.contact_damping_ratio == 0.03 and captured["design"].axial_preload_n == 4000.0
    preset = get_preset("study-calibrated").options.damping
    assert options.damping.rayleigh_mass_per_s == preset.rayleigh_mass_per_s  # the rest stays the preset's


def test_frf_refuses_the_elastic_nut(capsys):
    code, _, err = run(capsys, "frf", "--nut", "elastic")
    assert code == 2 and "--nut elastic" in err and "linear model only" in err
