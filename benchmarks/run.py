"""Run the benchmarks, print their figures and write ``benchmarks/results.json``.

    python benchmarks/run.py [--quick | --tiny] [--only NAME,NAME] [--out FILE]

Benchmarks (one JSON object each, keys in docs/performance.md), every one in its
own subprocess so that its peak memory is its own (``peak_rss_mb``: the largest
resident set of the benchmark process and of any process it waited for):

* ``step_cost``: ms per time step, full model with built-in linear springs and
  with Hertz springs, and the default fidelity with Hertz springs (targets:
  Hertz <= 1.3 x linear);
* ``sim_rate``: wall seconds per simulated second at the time step for 0.5 %
  peak accuracy up to 1 kHz, per-thread and default fidelity (target: default
  >= 10 x faster);
* ``frf_default``: wall time of the default ``prsa frf --out DIR --json``
  (target: < 5 min on 2 cores), and of ``--screw beam`` (the default before the
  reduced screw) in the same benchmark;
* ``linear``: the linear FE model (``benchmarks/linear.py``);
* ``reduced_screw``: the reduced screw against the per-thread full-beam model and
  the default fidelity: speed, frequencies, small-amplitude peaks, contact loss
  (``benchmarks/reduced_screw.py``).
* ``hbm``: the harmonic balance (``benchmarks/hbm.py``): every branch of the default run
  (target <= 5 s each), the whole default ``prsa hbm`` (target <= 30 s) and its ratio to
  ``frf_default`` of the same invocation (target >= 10), and one point of the ``hbm``
  sweep job on one core (``sweep_point_wall_s``, target <= 3 s);
* ``sweep``: 40 ``modes`` points serially and on a 2-worker Dask ``LocalCluster``
  (``benchmarks/sweep.py``; target: parallel efficiency >= 0.8), and the
  scheduler's per-task overhead.

``--quick`` shortens every benchmark (fewer steps; ``prsa frf`` with one
amplitude of 1 N, up sweeps only) and is marked in the output.  The full set
took about 7 minutes on 2 cores before ``reduced_screw`` and the ``--screw beam``
run of ``frf_default`` were added; with them, 22 minutes on the 2-core machine
shared with other jobs (load 4-6, 2026-12-22: ``frf_default`` 606 s, ``reduced_screw``
442 s, ``step_cost`` 143 s, ``sim_rate`` 79 s, the rest under a minute).

``--tiny`` runs every benchmark at its smallest size through the same functions,
result types and JSON keys (few steps; the reduced design of the tests,
``benchmarks.common.TINY_DESIGN``, where a benchmark's cost is the model's, and for
the two ``prsa frf`` runs one narrow-band sweep of a design with a longer screw,
``benchmarks.nonlinear.TINY_FRF_DESIGN``; each module's docstring says what it
shrinks), in seconds each (the whole test file about a minute on 2 cores).  It is what the test
suite runs (``tests/benchmarks/``), so that no benchmark can break unnoticed.  Its
figures are no benchmark figures: every result says ``"size": "tiny"`` (and the
printout "(tiny)"), and it is written only to an explicit ``--out FILE``, never to
``benchmarks/results.json``.  The studies beside this file take ``--tiny`` too
(``convergence.py``, ``screw_convergence.py``, ``hbm_convergence.py``,
``harmonic_balance.py``; also ``linear.py`` and ``sweep.py`` run alone), each with a
``measure(size)`` function, and write their JSON files only at their full size.

Every result carries ``size`` (``full``, ``quick`` or ``tiny``) and the booleans
``quick`` and ``tiny``.  A headline figure that cannot be computed is ``null``
with its reason under ``null_reasons`` (``reduced_screw``), never silently.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

RESULTS = HERE / "results.json"
BENCHMARKS = ("step_cost", "sim_rate", "frf_default", "hbm", "linear", "sweep", "reduced_screw", "stiffness_chain",
              "tolerance")


def measure(name: str, size: str = "full") -> dict[str, Any]:
    """Run the benchmark ``name`` at ``size`` (``full``, ``quick``, ``tiny``) in this
    process and return its JSON object (what ``run_in_subprocess`` runs in a child)."""
    from benchmarks.common import benchmark_size, size_keys

    size = benchmark_size(size)  # type: ignore[arg-type]
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if name == "linear":
        from benchmarks.common import peak_rss_mb
        from benchmarks.linear import REPEATS, measure as measure_linear

        return {**measure_linear(REPEATS[size]), **size_keys(size), "peak_rss_mb": peak_rss_mb()}
    if name == "sweep":
        from benchmarks.sweep import measure as measure_sweep

        return measure_sweep(size)
    if name == "reduced_screw":
        from benchmarks.reduced_screw import reduced_screw

        return reduced_screw(size)
    if name == "stiffness_chain":
        from benchmarks.stiffness_chain import measure as measure_chain

        return measure_chain(size)
    if name == "tolerance":
        from benchmarks.tolerance import measure as measure_tolerance

        return measure_tolerance(size)
    from benchmarks import nonlinear

    if name == "hbm":
        from benchmarks import hbm

        return hbm.measure(size)
    if name == "step_cost":
        return nonlinear.step_cost(size)
    if name == "sim_rate":
        return nonlinear.sim_rate(size)
    if name == "frf_default":
        return nonlinear.frf_default(size)
    raise ValueError(f"unknown benchmark {name!r}")


def _child(name: str, size: str) -> dict[str, Any]:
    """Run one benchmark in this process and return its JSON object."""
    return measure(name, size)


def _size_flags(size: str) -> list[str]:
    return [] if size == "full" else [f"--{size}"]


def run_in_subprocess(name: str, size: str | bool = "full") -> dict[str, Any]:
    """Run the benchmark ``name`` at ``size`` in a child process (its peak memory its
    own) and return its JSON object, or ``{"error": ..., "returncode": ...}``."""
    size = ("quick" if size else "full") if isinstance(size, bool) else size
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    command = [sys.executable, str(Path(__file__).resolve()), "--child", name] + _size_flags(size)
    started = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip()[-3000:], "returncode": proc.returncode, "wall_s_total": time.perf_counter() - started}
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    result = json.loads(lines[-1])
    result["benchmark_wall_s"] = time.perf_counter() - started
    return result


def _print(name: str, r: dict[str, Any]) -> None:
    if "error" in r:
        print(f"{name}: FAILED\n{r['error']}")
        return
    q = f" ({r['size']})" if r.get("size", "full") != "full" else (" (quick)" if r.get("quick") else "")
    if name == "stiffness_chain":
        ok = "met" if r["three_body_ms"] <= r["target_three_body_ms"] else "MISSED"
        print(f"stiffness_chain{q}: three-body share {r['threads']} threads x {r['rollers']} rollers per roller with "
              f"tooth springs {r['three_body_ms']:.1f} ms (target <= {r['target_three_body_ms']:g} ms: {ok}); lumped "
              f"{r['three_body_lumped_ms']:.1f} ms; whole chain {r['chain_ms']:.1f} ms")
        ok = "met" if r["slowest_preset_eigen_solve_s"] <= r["target_eigen_solve_s"] else "MISSED"
        print("  eigen-solve per preset: " + ", ".join(f"{k} {v:.2f} s" for k, v in r["preset_eigen_solve_s"].items())
              + f" (slowest {r['slowest_preset_eigen_solve_s']:.2f} s, target <= {r['target_eigen_solve_s']:g} s: {ok})")
        return
    if name == "tolerance":
        ok = "met" if r["total_wall_s"] <= r["target_wall_s"] else "MISSED"
        ok_e = "met" if r["efficiency"] >= r["target_efficiency"] else "MISSED"
        print(f"tolerance{q}: {r['samples']} {r['class']} {r['job']} samples on {r['workers']} workers "
              f"{r['total_wall_s']:.1f} s (target <= {r['target_wall_s']:g} s: {ok}); parallel efficiency "
              f"{r['efficiency']:.2f} (median of {r['rounds']}; target >= {r['target_efficiency']:g}: {ok_e})")
        return
    if name == "step_cost":
        print(f"step_cost{q}: ms per step at h = {r['time_step_s']:g} s (marginal, contacts checked every step)")
        for key, run in r["runs"].items():
            print(f"  {key:26s} {run['ms_per_step']:7.3f} ms/step  ({run['fidelity']}, {run['implementation']}, "
                  f"{run['ode2_coordinates']} coordinates, {run['contacts']} springs, {run['newton_iterations_per_step']:.2f} Newton it./step)")
        ok = "met" if r["hertz_to_linear"] <= r["target_hertz_to_linear"] else "MISSED"
        print(f"  Hertz / linear = {r['hertz_to_linear']:.2f} (target <= {r['target_hertz_to_linear']}: {ok})")
    elif name == "sim_rate":
        rule = r["time_step_rule"]
        print(f"sim_rate{q}: h = {r['time_step_s']:.3g} s (omega h = {rule['omega_h']} at {rule['accuracy_limit_hz']:g} Hz: "
              f"generalized-alpha frequency error {100 * rule['generalized_alpha_frequency_error_at_limit']:+.3f} %, "
              f"measured {100 * rule['measured_frequency_error_at_limit']:+.3f} %; 0.5 % needs omega h <= {rule['omega_h_for_0p5_percent']:.3f})")
        print(f"  per-thread (vectorized Hertz)  {r['wall_s_per_sim_s_full']:8.1f} wall s per simulated s")
        print(f"  per-thread (symbolic connectors){r['wall_s_per_sim_s_full_connectors']:7.1f}")
        print(f"  default fidelity               {r['wall_s_per_sim_s_default']:8.1f}")
        for key, label in (("speedup_default_vs_full", "vs per-thread, same implementation"),
                           ("speedup_default_vs_full_connectors", "vs per-thread connectors (before)")):
            ok = "met" if r[key] >= r["target_speedup"] else "MISSED"
            print(f"  speed-up {label}: {r[key]:.1f}x (target >= {r['target_speedup']:g}x: {ok})")
    elif name.startswith("frf"):
        ok = "met" if r["wall_s"] < r["target_wall_s"] else "MISSED"
        print(f"{name}{q}: {r['wall_s']:.0f} s wall ({r['command']}; via {r['via']}; {r.get('workers')} workers on "
              f"{r['cpu_count']} cores; {r['sweeps']} sweeps, {r['steps']} steps, "
              f"{r['ms_per_step'] or float('nan'):.2f} ms/step; all completed: {r['all_completed']}) "
              f"target < {r['target_wall_s']:.0f} s: {ok}")
        if r.get("spec"):
            used = ", ".join(f"{w:.3g}" for w in r.get("omega_h_used", []))
            print(f"  spec: {r['spec']}; omega h used per mode: {used}")
        print(f"  summed RSS of the process tree (sampled): {r['peak_total_rss_mb']:.0f} MB")
        before = r.get("before")
        if before:
            print(f"  before (same benchmark run): {before['wall_s']:.0f} s wall ({before['command']}; {before['steps']} steps, "
                  f"{before['ms_per_step'] or float('nan'):.2f} ms/step; all completed: {before['all_completed']}); "
                  f"speed-up {r['speedup_vs_screw_beam']:.2f}x")
    elif name == "hbm":
        ok = lambda good: "met" if good else "MISSED"  # noqa: E731
        print(f"hbm{q}: H = {r['harmonics']}, {r['coordinates']} coordinates, {r['contacts']} contacts (load {r['load_average_1min']:.1f})")
        for b in r["branches"]:
            print(f"  branch f{b['mode']} ({b['label']}) at {b['amplitude_n']:g} N: {b['wall_s']:.2f} s, {b['points']} points, "
                  f"{b['folds']} folds, completed {b['completed']}")
        for b in r["backbones"]:
            print(f"  backbone f{b['mode']} ({b['label']}): {b['wall_s']:.2f} s, {b['points']} points")
        print(f"  slowest branch {r['max_branch_wall_s']:.2f} s (target <= {r['target_branch_wall_s']:g} s: "
              f"{ok(r['max_branch_wall_s'] <= r['target_branch_wall_s'])}); {r['cli_command']}: {r['cli_run_wall_s']:.1f} s "
              f"(target <= {r['target_run_wall_s']:g} s: {ok(r['cli_run_wall_s'] <= r['target_run_wall_s'])})")
        if "sweep_point_wall_s" in r:
            print(f"  one point of the hbm sweep job ({r['sweep_point_modes']} mode(s), one core): "
                  f"{r['sweep_point_wall_s']:.2f} s wall, {r['sweep_point_cpu_s']:.2f} s CPU (target <= "
                  f"{r['target_sweep_point_wall_s']:g} s: {ok(r['sweep_point_wall_s'] <= r['target_sweep_point_wall_s'])}; "
                  f"load {r['sweep_point_load_average_1min']:.1f})")
        if r.get("ratio_to_frf_default") is not None:
            print(f"  default prsa frf / default prsa hbm = {r['ratio_to_frf_default']:.1f} (same run; target >= "
                  f"{r['target_ratio_to_frf_default']:g}: {ok(r['ratio_to_frf_default'] >= r['target_ratio_to_frf_default'])})")
    elif name == "reduced_screw":
        rates = r["details"]["sim_rate"]
        print(f"reduced_screw{q}: wall s per simulated s (h = {rates['time_step_s']:.3g} s; fastest of the interleaved repetitions)")
        for tol in ("1e-06", "1e-04", "1e-03"):
            at = rates.get(tol)
            if at is None:
                continue
            print(f"  Newton relative tolerance {tol}:")
            for key in ("reduced", "full", "default"):
                print(f"    {key:8s} {at['wall_s_per_sim_s'][key]:8.2f} wall, {at['cpu_s_per_sim_s'][key]:8.2f} CPU "
                      f"({rates['ode2_coordinates'][key]} coordinates, {rates['contacts'][key]} contacts, "
                      f"{at['newton_iterations_per_step'][key]:.2f} Newton it./step)")
            for key, label in (("vs_full", "full"), ("vs_default", "default")):
                value, target = at[f"speedup_{key}"], rates["targets"][key]
                print(f"    speed-up vs {label}: {value:.1f}x wall, {at['cpu_speedup_' + key]:.1f}x CPU "
                      f"(target >= {target:g}x: {'met' if value >= target else 'MISSED'})")
        for key, target in (("max_frequency_error_pct", 0.5), ("small_amplitude_peak_error_pct", 0.5),
                            ("contact_loss_amplitude_error_pct", 2.0), ("contact_loss_onset_error_pct", 0.5)):
            value = r[key]
            ok = "n/a" if value is None else ("met" if abs(value) <= target else "MISSED")
            why = f"; not computed: {r.get('null_reasons', {}).get(key, 'no reason given')}" if value is None else ""
            print(f"  {key:34s} {'-' if value is None else format(value, '.4f')} (target <= {target}: {ok}{why})")
        loose = r["details"]["sweeps"]["newton_tolerance"]
        for tol, key, errors in ((loose["relative_tolerance"], "reduced", loose["reduced"]),
                                 (loose["relative_tolerance"], "default", loose["default"]),
                                 (loose["looser"]["relative_tolerance"], "reduced", loose["looser"]["reduced"])):
            print(f"  Newton rel. tol. {tol:g}, {key}: contact-loss amplitude error "
                  f"{errors['max_amplitude_error_pct']}, onset error {errors['max_onset_error_pct']} %")
        looser = loose["looser"]["small_amplitude_peaks"]
        print(f"  Newton rel. tol. {loose['looser']['relative_tolerance']:g}, reduced: small-amplitude peak errors "
              + ", ".join(f"mode {m}: {p['error_pct']}" for m, p in looser.items()) + " %")
    elif name == "linear":
        print(f"linear{q}: {r['dof']} DOF, eigen-solve median {r['eigen_solve_ms_median']:.1f} ms, "
              f"both parameter studies {r['both_studies_s']:.2f} s")
    elif name == "sweep":
        ok = "met" if r["efficiency"] >= r["target_efficiency"] else "MISSED"
        print(f"sweep{q}: {r['points']} {r['job']} points, serial {r['serial_wall_s']:.2f} s, {r['workers']}-worker LocalCluster "
              f"{r['parallel_wall_s']:.2f} s: efficiency {r['efficiency']:.2f} (target >= {r['target_efficiency']}: {ok}; "
              f"{r['efficiency_with_start']:.2f} counting the cluster start of {r['cluster_start_s']:.1f} s; scheduling efficiency "
              f"{r['scheduling_efficiency']:.2f}); tables equal: {r['tables_equal']}")
        print(f"  scheduler overhead {r['per_task_overhead_ms']:.2f} ms per task ({r['trivial_tasks']} empty tasks), "
              f"round trip {r['round_trip_ms']:.1f} ms; mean point {1e3 * r['mean_point_s_serial']:.0f} ms serial, "
              f"{1e3 * r['mean_point_s_parallel']:.0f} ms on a worker; load average {r['load_average_1min_before']:.2f} before, "
              f"{r['load_average_1min_after']:.2f} after (shared machine)")
    print(f"  peak RSS {r['peak_rss_mb']:.0f} MB; benchmark took {r['benchmark_wall_s']:.0f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sizes = parser.add_mutually_exclusive_group()
    sizes.add_argument("--quick", action="store_true", help="shorter runs (marked quick)")
    sizes.add_argument("--tiny", action="store_true",
                       help="the smallest runs through the same code, seconds each (marked tiny; written only to --out)")
    parser.add_argument("--only", help=f"comma-separated subset of {', '.join(BENCHMARKS)}")
    parser.add_argument("--out", type=Path, default=None, help=f"results file (default {RESULTS}; --tiny: none)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    size = "tiny" if args.tiny else "quick" if args.quick else "full"
    if args.child:
        print(json.dumps(_child(args.child, size)))
        return
    names = BENCHMARKS if not args.only else tuple(n.strip() for n in args.only.split(","))
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; known: {', '.join(BENCHMARKS)}")
    out: Path | None = args.out if args.out is not None else (None if size == "tiny" else RESULTS)
    results: dict[str, Any] = json.loads(out.read_text()) if (args.only and out is not None and out.exists()) else {}
    ran: set[str] = set()
    mark = "" if size == "full" else f" ({size})"
    for name in names:
        print(f"running {name}{mark} ...", flush=True)
        results[name] = run_in_subprocess(name, size)
        ran.add(name)
        if name == "hbm" and "frf_default" in ran and "error" not in results[name] and "error" not in results["frf_default"]:
            # the ratio only from two measurements of this invocation
            results[name]["ratio_to_frf_default"] = results["frf_default"]["wall_s"] / results[name]["cli_run_wall_s"]
        _print(name, results[name])
        if out is not None:
            out.write_text(json.dumps(results, indent=1, default=float) + "\n")
    print(f"wrote {out}" if out is not None else f"{size} size: nothing written (--out FILE keeps the results)")


if __name__ == "__main__":
    main()
