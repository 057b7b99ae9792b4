"""Benchmark of the harmonic balance (``prsa hbm``), called by ``benchmarks/run.py``.

* the wall time of every amplitude branch of the default run (over the default band at
  the default fidelity, with Hill stability at every point) -- target <= 5 s each;
* the wall time of the whole default ``prsa hbm --json`` through the command line
  (its default ``--workers``: all cores) -- target <= 10 s on 2 cores (issue 21; it was 30 s);
* its ratio to the default ``prsa frf`` run measured in the same ``benchmarks/run.py``
  invocation (``run.py`` fills ``ratio_to_frf_default`` when both ran) -- printed for
  reference only: the >= 10 target is retired (issue 21: its denominator moved 4.4x when the
  reduced screw became the FRF default).

* ``sweep_point_wall_s``: one design point of the ``hbm`` job of ``prsa sweep``
  (:mod:`comparisons.sweeps.hbm_job`: both modes at their default forces, Floquet
  stability at every branch point by the job's default ``stability_method =
  "monodromy"``, the contact-loss force at resonance), through the engines' task
  :func:`comparisons.sweeps.jobs.run_point` in this process, one BLAS thread -- target
  <= 3 s (:func:`measure_sweep_point`; also ``sweep_point_cpu_s``, the process time, and
  ``sweep_point_hill_wall_s``, the same point with ``stability_method = "hill"``, Hill's
  method at every point as ``prsa hbm``).

``--quick``: one mode (f2, the axial mode) only.  ``tiny``: :data:`benchmarks.common.TINY_DESIGN`,
f1 only at its highest default amplitude (a branch with folds) and its backbone, H = 3,
R = 4, in the library and through the command line (``--params`` the tiny design).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import TINY_DESIGN, Size, benchmark_size, peak_rss_mb, size_keys

TARGET_BRANCH_S = 5.0
TARGET_SWEEP_POINT_S = 3.0
TARGET_RUN_S = 10.0
TARGET_RATIO = 10.0


def _prsa() -> list[str]:
    return [sys.executable, "-m", "comparisons.cli.main"]


#: The tiny size's harmonics and reduction (the defaults: 5 and 10).
TINY_HARMONICS, TINY_REDUCTION = 3, 4


def _tiny_spec() -> Any:
    """The tiny size's run: f1 of the tiny design at its highest default amplitude."""
    from comparisons.frf.spec import plan_run
    from comparisons.hbm.solve import HBMSpec

    spec = HBMSpec(modes=1, harmonics=TINY_HARMONICS, reduction=TINY_REDUCTION)
    (plan,), _ = plan_run(TINY_DESIGN, spec.frf_spec())
    return HBMSpec(modes=1, harmonics=TINY_HARMONICS, reduction=TINY_REDUCTION, amplitudes_n=(max(plan.amplitudes_n),))


def measure_sweep_point(size: Size | bool = "full") -> dict[str, Any]:
    """One point of the ``hbm`` sweep job: the default design and options (tiny: the tiny
    design, f1 only, H = 3, R = 4), wall and process time, after one warm-up point of the
    tiny design (imports, first calls)."""
    from dataclasses import replace

    import threadpoolctl

    from comparisons.sweeps.hbm_job import HBMJobOptions
    from comparisons.sweeps.jobs import PointTask, run_point
    from mbs_models.parameters import PRSADesign

    size = benchmark_size(size)
    tiny = HBMJobOptions(modes=1, harmonics=TINY_HARMONICS, reduction=TINY_REDUCTION)
    options, design = (tiny, TINY_DESIGN) if size == "tiny" else (HBMJobOptions(), PRSADesign())
    with threadpoolctl.threadpool_limits(1):
        run_point(PointTask(0, "warm-up", "hbm", None, replace(tiny, contact_loss=False), TINY_DESIGN))
        load = os.getloadavg()[0]
        cpu = time.process_time()
        outcome = run_point(PointTask(0, "point", "hbm", None, options, design))
        cpu = time.process_time() - cpu
        hill = run_point(PointTask(0, "point", "hbm", None, replace(options, stability_method="hill"), design))
    for result in (outcome, hill):
        if result["status"] != "done":
            raise RuntimeError(f"the hbm sweep point failed: {result['error']}")
    row = outcome["result"]
    return {
        "sweep_point_wall_s": outcome["wall_s"],
        "sweep_point_cpu_s": cpu,
        "sweep_point_stability_method": options.stability_method,
        "sweep_point_hill_wall_s": hill["wall_s"],
        "target_sweep_point_wall_s": TARGET_SWEEP_POINT_S,
        "sweep_point_modes": options.modes,
        "sweep_point_contact_loss_force_n": [row.get(f"mode{m}_contact_loss_force_n") for m in range(1, options.modes + 1)],
        "sweep_point_load_average_1min": load,
    }


def measure(size: Size | bool = "full") -> dict[str, Any]:
    from comparisons.hbm.solve import HBMSpec, run_hbm
    from mbs_models.design_files import design_to_toml
    from mbs_models.parameters import PRSADesign

    import threadpoolctl

    from comparisons.runtime.workers import keep_freed_memory

    size = benchmark_size(size)
    quick = size == "quick"
    keep_freed_memory()  # as prsa's entry point does
    # one process: the branch times without a second worker beside them
    spec, design = (_tiny_spec(), TINY_DESIGN) if size == "tiny" else (HBMSpec(modes=2), PRSADesign())
    with threadpoolctl.threadpool_limits(1):
        started = time.perf_counter()
        result = run_hbm(design, spec)
        library_s = time.perf_counter() - started
    branches = [
        {"mode": b.mode, "label": b.label, "amplitude_n": b.amplitude_n, "wall_s": b.wall_s, "points": int(b.frequency_hz.size),
         "folds": len(b.branch.folds), "completed": bool(b.branch.completed)}
        for b in result.branches if not quick or b.mode == 2
    ]
    backbones = [{"mode": b.mode, "label": b.label, "wall_s": b.wall_s, "points": int(b.frequency_hz.size),
                  "completed": bool(b.backbone.completed)} for b in result.backbones]
    argv = ["hbm", "--json"] + (["--modes", "1"] if quick else [])
    with tempfile.TemporaryDirectory(prefix="prsa-hbm-bench-") as folder:
        extra: list[str] = []
        if size == "tiny":
            params = Path(folder) / "tiny.toml"
            params.write_text(design_to_toml(TINY_DESIGN))
            argv += ["--modes", "1", "--amplitudes", ",".join(f"{a:g}" for a in spec.amplitudes_n),
                     "--harmonics", str(spec.harmonics), "--reduction", str(spec.reduction)]
            extra = ["--params", str(params)]
        started = time.perf_counter()
        proc = subprocess.run(_prsa() + argv + extra, capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
        cli_s = time.perf_counter() - started
    if proc.returncode != 0:
        raise RuntimeError(f"prsa hbm failed ({proc.returncode}): {proc.stderr[-2000:]}")
    json.loads(proc.stdout)  # exactly one JSON object
    if size == "tiny":
        argv += ["--params", "TINY.toml"]
    worst = max(b["wall_s"] for b in branches)
    point = measure_sweep_point(size)
    return {
        **point,
        "branches": branches,
        "backbones": backbones,
        "max_branch_wall_s": worst,
        "target_branch_wall_s": TARGET_BRANCH_S,
        "library_run_wall_s": library_s,
        "library_run_workers": spec.workers,
        "cli_workers": os.cpu_count(),
        "cli_run_wall_s": cli_s,
        "target_run_wall_s": TARGET_RUN_S,
        "cli_command": "prsa " + " ".join(argv),
        "ratio_to_frf_default": None,
        "target_ratio_to_frf_default": TARGET_RATIO,
        "harmonics": result.spec.harmonics,
        "reduction": result.spec.reduction,
        "coordinates": result.coordinates,
        "contacts": result.contacts,
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }
