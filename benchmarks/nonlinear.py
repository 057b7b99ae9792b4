"""Benchmarks of the nonlinear time-domain runs (called by ``benchmarks/run.py``).

Each function returns one JSON object (see docs/performance.md for the keys).

* :func:`step_cost`: ms per time step, full model (per-thread contacts, study
  mesh, 654 ODE2 coordinates) with the built-in linear springs and with the
  Hertz springs, and the default fidelity with the Hertz springs.
* :func:`sim_rate`: wall seconds per simulated second at the time step that
  keeps peaks within 0.5 % up to 1 kHz, per-thread and default fidelity.
* :func:`frf_default`: wall time of the default ``prsa frf`` run, and of the run
  with the beam screw (the default before the reduced screw) in the same benchmark.

Sizes (:data:`benchmarks.common.SIZES`): ``quick`` runs fewer steps (``prsa frf``:
one amplitude of 1 N, up sweeps only); ``tiny`` models :data:`benchmarks.common.TINY_DESIGN`
at the fidelities fitted to its 5 threads, over :data:`STEPS` ``["tiny"]`` steps, and
runs ``prsa frf --params`` :data:`TINY_FRF_DESIGN` for one up sweep of f1 at its smallest
default amplitude, over a narrow band around it (:func:`tiny_frf_options`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from mbs_models.exudyn import integrator_frequency_error

from benchmarks.common import (
    ACCURACY_LIMIT_HZ,
    DEFAULT_FIDELITY,
    REFERENCE_FIDELITY,
    Fidelity,
    Size,
    Timer,
    benchmark_size,
    build_model,
    generalized_alpha_frequency_error,
    marginal_ms_per_step,
    omega_h_for_error,
    peak_rss_mb,
    size_design,
    size_keys,
)
from mbs_models.parameters import PRSADesign

#: Time step of the per-step cost benchmark [s] (fixed, so that runs of different versions compare).
STEP_COST_TIME_STEP_S = 2.0e-5
#: The two run lengths of a marginal cost per step, per size (``tiny``: 200 steps
#: apart, enough to keep the difference well above the timing noise of the tiny models).
STEPS: dict[str, tuple[int, int]] = {"full": (200, 2000), "quick": (100, 500), "tiny": (10, 210)}
#: The design of the tiny ``prsa frf`` runs (``prsa frf`` takes no damping, so the sweep
#: is shortened through the design): the default design with a 0.4 m screw, the nut in
#: its middle.  Same model sizes (306 / 96 coordinates, 330 contacts); its swing mode at
#: 103 Hz has 3.4 % damping from the preset's mass-proportional damping (the default
#: design's at 182 Hz: 1.9 %), and a sweep's steps go with 1 / zeta: about 4400 steps
#: over the narrow band instead of 7700 (the default run: 208 000).
TINY_FRF_DESIGN = replace(PRSADesign(), screw_length_m=0.4, nut_centre_m=0.2)


def _sine(amplitude_n: float = 20.0, frequency_hz: float = 800.0) -> Any:
    omega = 2.0 * math.pi * frequency_hz
    return lambda t: amplitude_n * math.sin(omega * t)


def _cost(fidelity: Fidelity, law: str, time_step_s: float, steps: tuple[int, int],
          design: PRSADesign | None = None) -> dict[str, Any]:
    design = PRSADesign() if design is None else design
    fidelity = fidelity.fitted(design)
    with Timer() as setup:
        model = build_model(fidelity, contact_law=law, force=_sine(), design=design)
    out = marginal_ms_per_step(model, time_step_s, steps)
    return {
        "fidelity": fidelity.label(),
        "contact_law": law,
        "implementation": fidelity.user_function if law == "hertz" else "built-in (one ObjectGenericODE2)",
        "ode2_coordinates": model.ode2_size,
        "contacts": len(model.screw_side_contacts) + len(model.nut_side_contacts),
        "setup_s": setup.seconds,
        **out,
    }


def step_cost(size: Size | bool = "full") -> dict[str, Any]:
    """ms per step, h = 2e-5 s, a 20 N / 800 Hz force at the screw end, contacts
    checked after every step (as ``prsa frf`` does); marginal cost per step."""
    size = benchmark_size(size)
    steps, design = STEPS[size], size_design(size)
    full = replace(REFERENCE_FIDELITY, omega_h=DEFAULT_FIDELITY.omega_h)
    h = STEP_COST_TIME_STEP_S
    runs = {
        "linear_full": _cost(full, "linear", h, steps, design),
        "hertz_full": _cost(full, "hertz", h, steps, design),
        "hertz_default": _cost(DEFAULT_FIDELITY, "hertz", h, steps, design),
        "hertz_full_connectors": _cost(replace(full, user_function="symbolic"), "hertz", h, (steps[0], steps[1] // 2), design),
        "hertz_default_connectors": _cost(replace(DEFAULT_FIDELITY, user_function="symbolic"), "hertz", h, steps, design),
    }
    linear, hertz = runs["linear_full"]["ms_per_step"], runs["hertz_full"]["ms_per_step"]
    return {
        "linear_ms_per_step": linear,
        "hertz_ms_per_step": hertz,
        "hertz_default_ms_per_step": runs["hertz_default"]["ms_per_step"],
        "hertz_to_linear": hertz / linear,
        "target_hertz_to_linear": 1.3,
        "hertz_connectors_ms_per_step": runs["hertz_full_connectors"]["ms_per_step"],
        "hertz_default_connectors_ms_per_step": runs["hertz_default_connectors"]["ms_per_step"],
        "time_step_s": h,
        "default_fidelity": asdict(DEFAULT_FIDELITY.fitted(design)),
        "runs": runs,
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }


def sim_rate(size: Size | bool = "full") -> dict[str, Any]:
    """Wall seconds per simulated second at ``h = omega_h / (2 pi 1 kHz)``."""
    size = benchmark_size(size)
    omega_h = DEFAULT_FIDELITY.omega_h
    h = DEFAULT_FIDELITY.time_step_s(ACCURACY_LIMIT_HZ)
    steps, design = STEPS[size], size_design(size)
    full = replace(REFERENCE_FIDELITY, omega_h=omega_h)
    runs = {
        "full": _cost(full, "hertz", h, steps, design),
        "full_connectors": _cost(replace(full, user_function="symbolic"), "hertz", h, (steps[0], steps[1] // 2), design),
        "default": _cost(DEFAULT_FIDELITY, "hertz", h, steps, design),
    }
    rate = {k: v["ms_per_step"] * 1e-3 / h for k, v in runs.items()}
    return {
        "wall_s_per_sim_s_full": rate["full"],
        "wall_s_per_sim_s_default": rate["default"],
        "time_step_s": h,
        "speedup_default_vs_full": rate["full"] / rate["default"],
        "target_speedup": 10.0,
        "wall_s_per_sim_s_full_connectors": rate["full_connectors"],
        "speedup_default_vs_full_connectors": rate["full_connectors"] / rate["default"],
        "time_step_rule": {
            "omega_h": omega_h,
            "accuracy_limit_hz": ACCURACY_LIMIT_HZ,
            "generalized_alpha_frequency_error_at_limit": generalized_alpha_frequency_error(omega_h),
            "measured_frequency_error_at_limit": integrator_frequency_error(h, ACCURACY_LIMIT_HZ),
            "omega_h_for_0p5_percent": omega_h_for_error(0.005),
            "spectral_radius": 0.9,
        },
        "runs": runs,
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }


# -- prsa frf ----------------------------------------------------------------------------
def _tree_rss_mb(pid: int) -> float:
    """Sum of VmRSS over ``pid`` and its descendants [MB] (Linux /proc)."""
    children: dict[int, list[int]] = {}
    rss: dict[int, float] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/status") as fh:
                fields = dict(line.split(":", 1) for line in fh if ":" in line)
        except OSError:
            continue
        p = int(entry)
        children.setdefault(int(fields.get("PPid", "0").strip() or 0), []).append(p)
        if "VmRSS" in fields:
            rss[p] = float(fields["VmRSS"].split()[0]) / 1024.0
    total, stack = 0.0, [pid]
    while stack:
        p = stack.pop()
        total += rss.get(p, 0.0)
        stack += children.get(p, [])
    return total


class _TreeSampler:
    """Samples the summed RSS of this process tree every 0.5 s."""

    def __init__(self) -> None:
        self.peak = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, _tree_rss_mb(os.getpid()))
            self._stop.wait(0.5)

    def __enter__(self) -> "_TreeSampler":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def _prsa() -> list[str]:
    exe = shutil.which("prsa") or str(Path(sys.executable).with_name("prsa"))
    return [exe] if Path(exe).exists() else [sys.executable, "-m", "comparisons.cli.main"]


def _summarise_run(out_dir: Path, data: dict[str, Any] | None) -> dict[str, Any]:
    """Steps and per-sweep wall times from the run's saved jobs."""
    sweeps, setup = [], 0.0
    files = sorted(set(out_dir.glob("mode*_*N.json")) | set(out_dir.glob("amplitude_*N.json")))
    for path in files:
        job = json.loads(path.read_text())
        job = job.get("payload", job)  # checkpoints wrap the job with its key and hashes
        setup += float(job.get("setup_s") or 0.0)
        for s in job.get("sweeps", []):
            sweeps.append({k: s.get(k) for k in ("amplitude_n", "mode", "direction", "steps", "wall_s", "completed", "contact_loss", "message")})
    steps = sum(s["steps"] or 0 for s in sweeps)
    wall = sum(s["wall_s"] or 0.0 for s in sweeps)
    summary: dict[str, Any] = {
        "jobs": len(files),
        "sweeps": len(sweeps),
        "steps": steps,
        "sweep_cpu_s": wall,
        "setup_cpu_s": setup,
        "ms_per_step": 1e3 * wall / steps if steps else None,
        "all_completed": all(s["completed"] for s in sweeps) if sweeps else False,
        "sweep_details": sweeps,
    }
    if data is not None:
        summary["workers"] = data.get("workers")
        summary["run_wall_s"] = data.get("wall_s")
        spec = data.get("spec", {})
        summary["spec"] = {
            k: spec.get(k)
            for k in ("lumped_contacts", "omega_h", "amplitudes_n", "directions", "modes", "screw", "screw_modes",
                      "newton_relative_tolerance")
        }
        bands = data.get("bands") or []
        summary["omega_h_used"] = [2 * math.pi * b["high_hz"] * b["time_step_s"] for b in bands if "time_step_s" in b]
    return summary


def tiny_frf_options(params: Path) -> list[str]:
    """The ``prsa frf`` options of the ``tiny`` size (``params``: where
    :data:`TINY_FRF_DESIGN` is saved): f1 only, one up sweep at its smallest default
    amplitude, over the band of 2.3 half-power half-widths ``zeta f`` on each side of the
    mode (``prsa frf`` refuses fewer than 2; 2.3 is the narrowest measured to identify a
    mode, ``comparisons.frf.spec.MIN_BAND_HALF_WIDTHS``)."""
    from comparisons.frf.spec import FRFRunSpec, plan_run

    (plan,), _ = plan_run(TINY_FRF_DESIGN, FRFRunSpec(modes=1, directions=("up",)))
    half = 2.3 * plan.damping_ratio * plan.linear_hz
    band = f"{math.floor(10 * (plan.linear_hz - half)) / 10:g}:{math.ceil(10 * (plan.linear_hz + half)) / 10:g}"
    return ["--params", str(params), "--modes", "1", "--direction", "up", "--amplitudes", f"{min(plan.amplitudes_n):g}",
            "--band", band]


def frf_default(size: Size | bool = "full") -> dict[str, Any]:
    """Wall time of ``prsa frf --out DIR --json`` (the default run: three
    amplitudes, two modes, up and down; ``--quick``: one 1 N amplitude, up;
    ``tiny``: :func:`tiny_frf_options`), and in the same benchmark the run as it
    was before the reduced screw became the default (``--screw beam``: the beam
    screw, relative Newton tolerance 1e-6) under ``before``."""
    from mbs_models.design_files import design_to_toml

    size = benchmark_size(size)
    with tempfile.TemporaryDirectory(prefix="prsa-frf-bench-params-") as folder:
        params = Path(folder) / "tiny_frf.toml"
        extra: list[str] = {"full": [], "quick": ["--direction", "up", "--amplitudes", "1"]}.get(size, [])
        if size == "tiny":
            params.write_text(design_to_toml(TINY_FRF_DESIGN))
            extra = tiny_frf_options(params)
        before = _frf_run(extra + ["--screw", "beam"], size)
        after = _frf_run(extra, size)
    for run in (before, after):  # the command as one would type it
        run["command"] = run["command"].replace(str(params), "TINY_FRF.toml")
    after["before"] = before
    after["wall_s_screw_beam"] = before["wall_s"]
    after["speedup_vs_screw_beam"] = before["wall_s"] / after["wall_s"]
    after["peak_rss_mb"] = peak_rss_mb()
    return after


def _frf_run(extra: list[str], size: Size) -> dict[str, Any]:
    """One ``prsa frf --out DIR --json [extra]`` run, timed."""
    out_dir = Path(tempfile.mkdtemp(prefix="prsa-frf-bench-"))
    try:
        via = "prsa frf (CLI)"
        with _TreeSampler() as sampler, Timer() as timer:
            proc = subprocess.run(_prsa() + ["frf", "--out", str(out_dir), "--json", *extra], capture_output=True, text=True)
            stdout, returncode = proc.stdout, proc.returncode
            if returncode != 0:
                raise RuntimeError(f"prsa frf failed ({returncode}): {proc.stderr[-2000:]}")
        data = None
        try:
            data = json.loads(stdout.strip().splitlines()[-1]) if stdout.strip() else None
        except json.JSONDecodeError:
            data = None
        return {
            "wall_s": timer.seconds,
            "target_wall_s": 300.0,
            "command": " ".join(["prsa", "frf", "--out", "DIR", "--json", *extra]),
            "via": via,
            "cpu_count": os.cpu_count(),
            **_summarise_run(out_dir, data),
            "peak_total_rss_mb": sampler.peak,
            **size_keys(size),
            "peak_rss_mb": peak_rss_mb(),
        }
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
