"""Benchmarks of the nonlinear time-domain runs (called by ``benchmarks/run.py``).

Each function returns one JSON object (see docs/performance.md for the keys).

* :func:`step_cost`: ms per time step, full model (per-thread contacts, study
  mesh, 654 ODE2 coordinates) with the built-in linear springs and with the
  Hertz springs, and the default fidelity with the Hertz springs.
* :func:`sim_rate`: wall seconds per simulated second at the time step that
  keeps peaks within 0.5 % up to 1 kHz, per-thread and default fidelity.
* :func:`frf_default`: wall time of the default ``prsa frf`` run, and of the run
  with the beam screw (the default before the reduced screw) in the same benchmark.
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
    Timer,
    build_model,
    generalized_alpha_frequency_error,
    marginal_ms_per_step,
    omega_h_for_error,
    peak_rss_mb,
)

#: Time step of the per-step cost benchmark [s] (fixed, so that runs of different versions compare).
STEP_COST_TIME_STEP_S = 2.0e-5


def _sine(amplitude_n: float = 20.0, frequency_hz: float = 800.0) -> Any:
    omega = 2.0 * math.pi * frequency_hz
    return lambda t: amplitude_n * math.sin(omega * t)


def _cost(fidelity: Fidelity, law: str, time_step_s: float, steps: tuple[int, int]) -> dict[str, Any]:
    with Timer() as setup:
        model = build_model(fidelity, contact_law=law, force=_sine())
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


def step_cost(quick: bool = False) -> dict[str, Any]:
    """ms per step, h = 2e-5 s, a 20 N / 800 Hz force at the screw end, contacts
    checked after every step (as ``prsa frf`` does); marginal cost per step."""
    steps = (100, 500) if quick else (200, 2000)
    full = replace(REFERENCE_FIDELITY, omega_h=DEFAULT_FIDELITY.omega_h)
    h = STEP_COST_TIME_STEP_S
    runs = {
        "linear_full": _cost(full, "linear", h, steps),
        "hertz_full": _cost(full, "hertz", h, steps),
        "hertz_default": _cost(DEFAULT_FIDELITY, "hertz", h, steps),
        "hertz_full_connectors": _cost(replace(full, user_function="symbolic"), "hertz", h, (steps[0], steps[1] // 2)),
        "hertz_default_connectors": _cost(replace(DEFAULT_FIDELITY, user_function="symbolic"), "hertz", h, steps),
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
        "default_fidelity": asdict(DEFAULT_FIDELITY),
        "runs": runs,
        "quick": quick,
        "peak_rss_mb": peak_rss_mb(),
    }


def sim_rate(quick: bool = False) -> dict[str, Any]:
    """Wall seconds per simulated second at ``h = omega_h / (2 pi 1 kHz)``."""
    omega_h = DEFAULT_FIDELITY.omega_h
    h = DEFAULT_FIDELITY.time_step_s(ACCURACY_LIMIT_HZ)
    steps = (100, 500) if quick else (200, 2000)
    full = replace(REFERENCE_FIDELITY, omega_h=omega_h)
    runs = {
        "full": _cost(full, "hertz", h, steps),
        "full_connectors": _cost(replace(full, user_function="symbolic"), "hertz", h, (steps[0], steps[1] // 2)),
        "default": _cost(DEFAULT_FIDELITY, "hertz", h, steps),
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
        "quick": quick,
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


def frf_default(quick: bool = False) -> dict[str, Any]:
    """Wall time of ``prsa frf --out DIR --json`` (the default run: three
    amplitudes, two modes, up and down; ``--quick``: one 1 N amplitude, up), and in
    the same benchmark the run as it was before the reduced screw became the
    default (``--screw beam``: the beam screw, relative Newton tolerance 1e-6)
    under ``before``."""
    extra = ["--direction", "up", "--amplitudes", "1"] if quick else []
    before = _frf_run(extra + ["--screw", "beam"], quick)
    after = _frf_run(extra, quick)
    after["before"] = before
    after["wall_s_screw_beam"] = before["wall_s"]
    after["speedup_vs_screw_beam"] = before["wall_s"] / after["wall_s"]
    after["peak_rss_mb"] = peak_rss_mb()
    return after


def _frf_run(extra: list[str], quick: bool) -> dict[str, Any]:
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
            "quick": quick,
            "peak_rss_mb": peak_rss_mb(),
        }
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
