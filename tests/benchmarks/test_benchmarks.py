"""Every benchmark at its tiny size, in the default test suite, so that none can rot unnoticed.

The tiny size (``python benchmarks/run.py --tiny``, ``benchmarks.common.SIZES``) runs the
same functions, result types and JSON keys as the full benchmarks, on the tests' reduced
design where the model sets the cost, in seconds.  Each test calls one benchmark's
measuring function in this process (the spawned worker pools and ``prsa`` commands of a
benchmark run as they do in the full run), checks that it returns its documented keys
with finite numbers (positive where physical) and no ``error``, and prints it through
``run.py``'s printout where ``run.py`` runs it.  ``linear`` goes through ``run.py``'s
child process, the path every ``run.py`` benchmark takes.  The figures themselves are no
benchmark figures and are not checked against targets.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

import pytest

from benchmarks import run

TINY = "tiny"


def _number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def _at(result: dict[str, Any], key: str) -> Any:
    """``result[a][b]`` for ``key = "a.b"``."""
    value: Any = result
    for part in key.split("."):
        assert isinstance(value, dict) and part in value, f"missing key {key!r} (at {part!r})"
        value = value[part]
    return value


def check(result: dict[str, Any], positive: tuple[str, ...] = (), finite: tuple[str, ...] = (),
          true: tuple[str, ...] = (), marked: bool = True) -> None:
    """No ``error``; the tiny size marked (``marked``); the keys present, finite, > 0 or true."""
    assert "error" not in result, result.get("error")
    if marked:
        assert result["size"] == TINY and result["tiny"] is True and result["quick"] is False
    for key in positive:
        value = _at(result, key)
        assert _number(value) and value > 0, f"{key} = {value!r}: not a finite positive number"
    for key in finite:
        value = _at(result, key)
        assert _number(value), f"{key} = {value!r}: not a finite number"
    for key in true:
        assert _at(result, key) is True, f"{key} = {_at(result, key)!r}"


def printed(name: str, result: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> str:
    """``run.py``'s printout of the result (it indexes the keys it prints)."""
    run._print(name, {**result, "benchmark_wall_s": 0.0})
    out = capsys.readouterr().out
    assert "FAILED" not in out and f"{name} ({TINY})" in out
    return out


# -- benchmarks/run.py ------------------------------------------------------------------
def test_step_cost(capsys):
    from benchmarks import nonlinear

    r = nonlinear.step_cost(TINY)
    check(r, positive=("linear_ms_per_step", "hertz_ms_per_step", "hertz_default_ms_per_step", "hertz_to_linear",
                       "hertz_connectors_ms_per_step", "hertz_default_connectors_ms_per_step", "time_step_s", "peak_rss_mb"))
    assert set(r["runs"]) == {"linear_full", "hertz_full", "hertz_default", "hertz_full_connectors", "hertz_default_connectors"}
    for one in r["runs"].values():
        check(one, positive=("ms_per_step", "cpu_ms_per_step", "ms_per_step_with_setup", "newton_iterations_per_step",
                             "ode2_coordinates", "contacts", "setup_s"), marked=False)
    printed("step_cost", r, capsys)


def test_sim_rate(capsys):
    from benchmarks import nonlinear

    r = nonlinear.sim_rate(TINY)
    check(r, positive=("wall_s_per_sim_s_full", "wall_s_per_sim_s_default", "wall_s_per_sim_s_full_connectors",
                       "speedup_default_vs_full", "speedup_default_vs_full_connectors", "time_step_s",
                       "time_step_rule.omega_h_for_0p5_percent", "peak_rss_mb"),
          finite=("time_step_rule.generalized_alpha_frequency_error_at_limit", "time_step_rule.measured_frequency_error_at_limit"))
    printed("sim_rate", r, capsys)


def test_frf_default(capsys):
    """The default ``prsa frf`` and ``--screw beam`` through the command line (at this
    size one narrow-band sweep each, of a design with a longer screw: ``--params``)."""
    from benchmarks import nonlinear

    r = nonlinear.frf_default(TINY)
    keys = ("wall_s", "run_wall_s", "steps", "sweeps", "jobs", "ms_per_step", "sweep_cpu_s", "workers", "peak_total_rss_mb")
    check(r, positive=keys + ("wall_s_screw_beam", "speedup_vs_screw_beam", "peak_rss_mb"), true=("all_completed",))
    check(r["before"], positive=keys, true=("all_completed",))  # --screw beam
    assert r["spec"]["screw"] == "reduced" and r["before"]["spec"]["screw"] == "beam"
    assert "--params TINY_FRF.toml" in r["command"] and r["before"]["command"].endswith("--screw beam")
    assert r["omega_h_used"] and all(_number(w) and w > 0 for w in r["omega_h_used"])
    printed("frf_default", r, capsys)


def test_hbm(capsys):
    from benchmarks import hbm

    r = hbm.measure(TINY)
    check(r, positive=("max_branch_wall_s", "library_run_wall_s", "cli_run_wall_s", "harmonics", "reduction",
                       "coordinates", "contacts", "cli_workers", "peak_rss_mb", "sweep_point_wall_s",
                       "sweep_point_cpu_s"))
    assert r["sweep_point_contact_loss_force_n"][0] > 0  # the sweep point found its contact-loss force
    assert r["branches"] and r["backbones"]
    for item in r["branches"] + r["backbones"]:
        assert item["completed"] is True and item["points"] > 0 and _number(item["wall_s"]) and item["wall_s"] > 0
    assert any(b["folds"] > 0 for b in r["branches"])  # the tiny branch passes a fold
    assert "--params" in r["cli_command"]
    printed("hbm", r, capsys)


def test_linear_through_run_py_child(capsys):
    """Through ``run.py``'s child process, as ``run.py`` runs every benchmark."""
    r = run.run_in_subprocess("linear", TINY)
    check(r, positive=("dof", "eigen_solve_ms_median", "eigen_solve_ms_max", "assembly_ms_median", "both_studies_s",
                       "peak_rss_mb", "benchmark_wall_s"))
    run._print("linear", r)
    assert "linear (tiny)" in capsys.readouterr().out


def test_sweep(capsys):
    from benchmarks import sweep

    r = sweep.measure(TINY)
    check(r, positive=("points", "workers", "serial_wall_s", "parallel_wall_s", "efficiency", "cluster_start_s",
                       "efficiency_with_start", "scheduling_efficiency", "points_per_task", "mean_point_s_serial",
                       "mean_point_s_parallel", "per_task_overhead_ms", "round_trip_ms", "peak_rss_mb"),
          true=("tables_equal", "all_done"))
    printed("sweep", r, capsys)


def test_reduced_screw(capsys):
    """Its sweeps go through :func:`comparisons.frf.jobs.run_job` and read its typed
    result; every headline figure is a number at this size (no null, no reason needed)."""
    from benchmarks import reduced_screw

    r = reduced_screw.reduced_screw(TINY)
    check(r, positive=("wall_s_per_sim_s_reduced", "wall_s_per_sim_s_full", "wall_s_per_sim_s_default", "peak_rss_mb"),
          finite=("max_frequency_error_pct", "small_amplitude_peak_error_pct", "contact_loss_amplitude_error_pct",
                  "contact_loss_onset_error_pct"))
    assert r["null_reasons"] == {}
    details = r["details"]
    for tolerance in ("1e-06", "1e-04", "1e-03"):
        at = details["sim_rate"][tolerance]
        for key in ("reduced", "full", "default"):
            assert _number(at["wall_s_per_sim_s"][key]) and at["wall_s_per_sim_s"][key] > 0
    sweeps = details["sweeps"]
    assert len(sweeps["jobs"]) == 11 and all(s["completed"] for job in sweeps["jobs"] for s in job["sweeps"])
    for mode, peak in sweeps["small_amplitude_peaks"].items():
        assert _number(peak["full_hz"]) and _number(peak["reduced_hz"]) and _number(peak["error_pct"]), (mode, peak)
    assert sweeps["contact_loss"]["onset_directions"] == ["up", "down"]  # contacts open both ways at this size
    for variant in (sweeps["newton_tolerance"]["reduced"], sweeps["newton_tolerance"]["default"],
                    sweeps["newton_tolerance"]["looser"]["reduced"]):
        assert _number(variant["max_amplitude_error_pct"]) and _number(variant["max_onset_error_pct"])
    printed("reduced_screw", r, capsys)


# -- the studies beside run.py ----------------------------------------------------------
def test_convergence(capsys):
    from benchmarks import convergence

    data = convergence.measure(TINY)
    check(data, positive=("wall_s",))
    rows = data["frequencies"]["rows"]
    assert rows and all(all(_number(e) for e in row["rel_error"]) for row in rows)
    assert any(row["coarse_refinement"] == 2 for row in rows)
    assert len(data["exudyn_frequencies"]) == 2
    assert all(all(_number(f) and f > 0 for f in item["frequencies_hz"]) for item in data["exudyn_frequencies"])
    assert {(s["fidelity"]["lumped_contacts"], s["fidelity"]["omega_h"]) for s in data["sweeps"]} == {(None, 0.5), (5, 0.5)}
    for task in data["sweeps"]:
        for s in task["sweeps"]:
            assert s["completed"] and _number(s["frequency_hz"]) and s["frequency_hz"] > 0 and s["damping_ratio"] > 0
    for o in data["oscillator"]:
        assert o["completed"] and _number(o["rel_error"]) and o["f_identified_hz"] > 0
    convergence.print_tables(data)
    out = capsys.readouterr().out
    assert "Small-amplitude FRF peaks" in out and "Time step" in out and "Hertz oscillator" in out


def test_screw_convergence(capsys):
    from benchmarks import screw_convergence

    data = screw_convergence.measure(TINY)
    check(data)
    rows = data["linear"]["rows"]
    assert {r["element"] for r in rows} == {"timoshenko", "exudyn-linear"}
    for row in rows:
        assert all(_number(e) for e in row["error_pct"] + row["reduction_error_pct"]) and _number(row["static_gap_error"])
    assert [r["screw"] for r in data["sweeps"]] == ["beam", "reduced"]
    for task in data["sweeps"]:
        assert _number(task["cpu_ms_per_step"]) and task["cpu_ms_per_step"] > 0
        assert [s["direction"] for s in task["sweeps"]] == ["up", "down"]
        for s in task["sweeps"]:
            assert s["completed"] and _number(s["response_amplitude_um"]) and s["response_amplitude_um"] > 0
    screw_convergence.print_tables(data)
    assert "reduced, screw_modes = 9" in capsys.readouterr().out


def test_hbm_convergence(capsys):
    from benchmarks import hbm_convergence

    table = hbm_convergence.measure(TINY)
    check(table)
    for key in ("harmonics", "reduction", "time_samples"):
        assert len(table[key]) == 2
        for row in table[key]:
            assert row["completed"] and _number(row["peak_hz"]) and row["peak_hz"] > 0 and row["peak_um"] > 0
            assert row["folds_hz"] and _number(row["onset_hz"])
    hbm_convergence.print_tables(table)
    assert "| f1 | " in capsys.readouterr().out


def test_harmonic_balance():
    from benchmarks import harmonic_balance

    data = harmonic_balance.measure(TINY)
    check(data)
    convergence = [r for r in data["convergence"] if "reference" not in r]
    assert {r["law"] for r in convergence} == {"viscous", "hunt-crossley"}
    for row in convergence:
        assert row["completed"] and _number(row["peak_amplitude_error"]) and _number(row["upper_fold_error"])
    assert data["time-domain"]
    for row in data["time-domain"]:
        assert _number(row["error_h5"]) and _number(row["error_h12"]) and row["time_domain_over_delta0"] > 0
    assert {(r["case"], r["stability"]) for r in data["timing"]} == {
        (case, stability) for case in ("hertz-oscillator", "synthetic") for stability in (False, True)
    }
    assert all(r["completed"] and r["seconds"] > 0 for r in data["timing"])


def test_stiffness_chain(capsys):
    from benchmarks.stiffness_chain import measure

    result = measure(TINY)
    check(result, positive=("three_body_ms", "three_body_lumped_ms", "chain_ms", "slowest_preset_eigen_solve_s"))
    assert set(result["preset_eigen_solve_s"]) >= {"study", "study-calibrated", "physical"}
    printed("stiffness_chain", result, capsys)


def test_tolerance(capsys):
    from benchmarks.tolerance import measure

    result = measure(TINY)
    check(result, positive=("total_wall_s", "serial_wall_s", "parallel_wall_s", "efficiency"),
          true=("tables_equal", "all_done"))
    printed("tolerance", result, capsys)
