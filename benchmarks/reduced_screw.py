"""Benchmark of the reduced screw (``ModelOptions.screw = "reduced"``), called by ``benchmarks/run.py``.

Three models of the preset ``study-calibrated`` in roller form, vectorized Hertz contacts:

* ``full``: one contact per thread on the study mesh, beam screw (the reference);
* ``default``: today's default fidelity (15 lumped contacts, zone mesh, beam screw);
* ``reduced``: the default fidelity with the reduced screw (``DEFAULT_SCREW_MODES``).

Figures (one JSON object, keys of the issue at the top level, details under ``details``):

* ``wall_s_per_sim_s_*``: wall seconds per simulated second at ``h = 0.15 / (2 pi 1 kHz)``
  with a 20 N, 800 Hz force at the screw end (45 deg), contacts checked after every
  step and the ``simulate`` default Newton tolerance (relative 1e-6) -- the conditions
  of ``sim_rate``; marginal cost per step from two run lengths, the three models
  interleaved and repeated (``REPEATS``), the fastest repetition of each kept (the
  machine is shared: the minimum is the least disturbed one); the process CPU times,
  and all of it at the relative tolerance 1e-4, are in ``details.sim_rate``;
* ``max_frequency_error_pct``: the first 6 elastic frequencies of the Exudyn
  linearisation, reduced against full;
* ``small_amplitude_peak_error_pct``: the identified natural frequency (single-mode fit)
  of one up sweep per mode at its smallest default amplitude (0.05 x the contact-loss
  estimate), planned as ``prsa frf`` plans it (:func:`comparisons.frf.spec.plan_run`, one
  plan for all models: the reference's), run by :func:`comparisons.frf.jobs.run_job`;
* ``contact_loss_amplitude_error_pct``, ``contact_loss_onset_error_pct``: the axial mode
  at its highest default amplitude (1.0 x the contact-loss estimate, 300 N), up and
  down sweeps: first-harmonic response amplitude at the envelope peak and the
  frequency of the first contact loss, the larger error of the two directions;
* ``details.sweeps.newton_tolerance``: the same contact-loss sweeps with the relative Newton
  tolerance 1e-4 (reduced and default models) and with the reduced screw's tolerance of
  the FRF runs (``REDUCED_SCREW_NEWTON_TOLERANCE``, 1e-3; also the small-amplitude
  sweeps) against the full model at 1e-6;
* ``details.sim_rate``: the rates at the relative tolerances 1e-6 (the keys), 1e-4 and 1e-3.

``quick``: fewer repetitions and steps, and sweeps 2 x faster (``rate_factor = 2``) for
every model alike, so the comparisons stay like for like (the sweeps are shortened,
not skipped).
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import os
import time
from dataclasses import replace
from typing import Any

from benchmarks.common import (
    ACCURACY_LIMIT_HZ,
    DEFAULT_FIDELITY,
    PRESET,
    REFERENCE_FIDELITY,
    build_model,
    marginal_ms_per_step,
    peak_rss_mb,
)
from comparisons.frf.spec import REDUCED_SCREW_NEWTON_TOLERANCE
from mbs_models.options import DEFAULT_SCREW_MODES
from mbs_models.parameters import PRSADesign
from mbs_models.design_files import design_to_toml

REDUCED_FIDELITY = replace(DEFAULT_FIDELITY, screw="reduced", screw_modes=DEFAULT_SCREW_MODES)
FIDELITIES = {"reduced": REDUCED_FIDELITY, "full": REFERENCE_FIDELITY, "default": DEFAULT_FIDELITY}
REPEATS = 3
FREQUENCIES = 6
LOOSE_TOLERANCE = 1e-4
#: the reduced screw's tolerance in the FRF runs (``prsa frf``), measured here
LOOSER_TOLERANCE = REDUCED_SCREW_NEWTON_TOLERANCE


def _sine(amplitude_n: float = 20.0, frequency_hz: float = 800.0) -> Any:
    omega = 2.0 * math.pi * frequency_hz
    return lambda t: amplitude_n * math.sin(omega * t)


def sim_rates(quick: bool, tolerances: tuple[float, ...] = (1e-6, LOOSE_TOLERANCE, LOOSER_TOLERANCE)) -> dict[str, Any]:
    """Wall (and CPU) seconds per simulated second of the three models, interleaved and
    repeated, at the ``simulate`` default Newton tolerance (the keys) and at the looser one."""
    h = DEFAULT_FIDELITY.time_step_s(ACCURACY_LIMIT_HZ)
    models = {name: build_model(f, force=_sine()) for name, f in FIDELITIES.items()}
    out: dict[str, Any] = {"time_step_s": h, "targets": {"vs_full": 10.0, "vs_default": 3.0}}
    for tolerance in tolerances:
        runs: dict[str, list[dict[str, float]]] = {name: [] for name in models}
        for _ in range(2 if quick else REPEATS):
            for name, model in models.items():
                steps = ((100, 400) if quick else (200, 1400)) if name == "full" else ((200, 800) if quick else (400, 3400))
                runs[name].append(marginal_ms_per_step(model, h, steps, relative_tolerance=tolerance))
        wall = {name: min(r["ms_per_step"] for r in rs) * 1e-3 / h for name, rs in runs.items()}
        cpu = {name: min(r["cpu_ms_per_step"] for r in rs) * 1e-3 / h for name, rs in runs.items()}
        out[f"{tolerance:.0e}"] = {
            "relative_tolerance": tolerance,
            "wall_s_per_sim_s": wall,
            "cpu_s_per_sim_s": cpu,
            "speedup_vs_full": wall["full"] / wall["reduced"],
            "speedup_vs_default": wall["default"] / wall["reduced"],
            "cpu_speedup_vs_full": cpu["full"] / cpu["reduced"],
            "cpu_speedup_vs_default": cpu["default"] / cpu["reduced"],
            "repetitions_ms_per_step": {name: [r["ms_per_step"] for r in rs] for name, rs in runs.items()},
            "newton_iterations_per_step": {name: rs[-1]["newton_iterations_per_step"] for name, rs in runs.items()},
        }
    out.update(
        ode2_coordinates={name: m.ode2_size for name, m in models.items()},
        contacts={name: len(m.screw_side_contacts) + len(m.nut_side_contacts) for name, m in models.items()},
        reduced_screw_coordinates=models["reduced"].reduced_screw.size,
    )
    return out


def frequencies() -> dict[str, Any]:
    """First elastic frequencies of the Exudyn linearisations (central differences)."""
    from mbs_models.exudyn import linearized_modes

    out: dict[str, Any] = {}
    for name, fidelity in FIDELITIES.items():
        model = build_model(fidelity)
        modes = linearized_modes(model, FREQUENCIES + 2)
        out[name] = {"frequencies_hz": [float(f) for f in modes.frequencies_hz], "labels": list(modes.labels)}
    ref = out["full"]["frequencies_hz"][:FREQUENCIES]
    for name in ("reduced", "default"):
        got = out[name]["frequencies_hz"][:FREQUENCIES]
        out[name]["error_pct"] = [100.0 * (g / r - 1.0) for g, r in zip(got, ref)]
    out["labels_equal"] = out["reduced"]["labels"] == out["full"]["labels"]
    return out


def _spec(name: str, tolerance: float, rate_factor: float, directions: tuple[str, ...]) -> Any:
    from comparisons.frf.spec import FRFRunSpec

    fidelity = FIDELITIES[name]
    return FRFRunSpec(
        preset=PRESET, lumped_contacts=fidelity.lumped_contacts, screw=fidelity.screw,  # type: ignore[arg-type]
        screw_modes=fidelity.screw_modes, newton_relative_tolerance=tolerance, rate_factor=rate_factor,
        directions=directions,  # type: ignore[arg-type]
    )


def _job(task: tuple[str, float, int, float, tuple[str, ...], float]) -> dict[str, Any]:
    """One :func:`comparisons.frf.jobs.run_job` (worker process): model, tolerance, mode, amplitude."""
    from comparisons.frf.spec import plan_run
    from comparisons.frf.jobs import run_job

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    name, tolerance, mode, amplitude, directions, rate_factor = task
    design = PRSADesign()
    # one plan for every model: the reference's (per-thread linear model)
    plans, _ = plan_run(design, _spec("full", 1e-6, rate_factor, directions))
    plan = plans[mode - 1]
    started = time.perf_counter()
    result = run_job(design_to_toml(design), _spec(name, tolerance, rate_factor, directions), plan, amplitude, None)
    sweeps = result.to_dict()["sweeps"]  # a JobResult: its JSON (public keys) as prsa frf writes it
    keys = ("direction", "frequency_hz", "peak_frequency_hz", "response_amplitude_um", "contact_loss",
            "contact_loss_onset_hz", "completed", "message", "steps", "wall_s")
    return {
        "model": name, "tolerance": tolerance, "mode": mode, "amplitude_n": amplitude,
        "sweeps": [{k: s.get(k) for k in keys} for s in sweeps], "wall_s": time.perf_counter() - started,
    }


def _error_pct(value: float | None, reference: float | None) -> float | None:
    if value is None or reference is None:
        return None
    return 100.0 * (value / reference - 1.0)


def sweeps(quick: bool, workers: int = 2) -> dict[str, Any]:
    """Small-amplitude sweeps of modes 1 and 2, contact-loss sweeps of mode 2 (both directions)."""
    from comparisons.frf.spec import plan_run

    rate_factor = 2.0 if quick else 1.0
    plans, _ = plan_run(PRSADesign(), _spec("full", 1e-6, rate_factor, ("up",)))
    small = {plan.mode: min(plan.amplitudes_n) for plan in plans}
    loss_amplitude = max(plans[1].amplitudes_n)
    tasks = [(name, 1e-6, mode, small[mode], ("up",), rate_factor) for name in ("full", "reduced") for mode in (1, 2)]
    tasks += [(name, 1e-6, 2, loss_amplitude, ("up", "down"), rate_factor) for name in ("full", "reduced")]
    tasks += [(name, LOOSE_TOLERANCE, 2, loss_amplitude, ("up", "down"), rate_factor) for name in ("reduced", "default")]
    tasks += [("reduced", LOOSER_TOLERANCE, 2, loss_amplitude, ("up", "down"), rate_factor)]
    tasks += [("reduced", LOOSER_TOLERANCE, mode, small[mode], ("up",), rate_factor) for mode in (1, 2)]
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        results = list(pool.map(_job, sorted(tasks, key=lambda t: t[0] != "full")))  # the long ones first

    def find(name: str, tolerance: float, mode: int, amplitude: float) -> dict[str, Any]:
        return next(r for r in results if (r["model"], r["tolerance"], r["mode"], r["amplitude_n"]) == (name, tolerance, mode, amplitude))

    def peak_errors(tolerance: float) -> dict[str, Any]:
        peaks = {}
        for mode in (1, 2):
            ref = find("full", 1e-6, mode, small[mode])["sweeps"][0]
            got = find("reduced", tolerance, mode, small[mode])["sweeps"][0]
            peaks[str(mode)] = {
                "amplitude_n": small[mode], "full_hz": ref["frequency_hz"], "reduced_hz": got["frequency_hz"],
                "error_pct": _error_pct(got["frequency_hz"], ref["frequency_hz"]),
                "peak_full_hz": ref["peak_frequency_hz"], "peak_reduced_hz": got["peak_frequency_hz"],
                "peak_error_pct": _error_pct(got["peak_frequency_hz"], ref["peak_frequency_hz"]),
            }
        return peaks

    def loss_errors(name: str, tolerance: float) -> dict[str, Any]:
        ref = {s["direction"]: s for s in find("full", 1e-6, 2, loss_amplitude)["sweeps"]}
        got = {s["direction"]: s for s in find(name, tolerance, 2, loss_amplitude)["sweeps"]}
        out: dict[str, Any] = {}
        for d in ("up", "down"):
            r, g = ref[d], got[d]
            out[d] = {
                "amplitude_um": g["response_amplitude_um"], "amplitude_full_um": r["response_amplitude_um"],
                "amplitude_error_pct": _error_pct(g["response_amplitude_um"], r["response_amplitude_um"]),
                "peak_hz": g["peak_frequency_hz"], "peak_full_hz": r["peak_frequency_hz"],
                "peak_error_pct": _error_pct(g["peak_frequency_hz"], r["peak_frequency_hz"]),
                "onset_hz": g["contact_loss_onset_hz"], "onset_full_hz": r["contact_loss_onset_hz"],
                "onset_error_pct": _error_pct(g["contact_loss_onset_hz"], r["contact_loss_onset_hz"]),
                "completed": bool(g["completed"] and r["completed"]), "steps": g["steps"], "wall_s": g["wall_s"],
            }
        amplitude = [abs(out[d]["amplitude_error_pct"]) for d in ("up", "down") if out[d]["amplitude_error_pct"] is not None]
        out["max_amplitude_error_pct"] = max(amplitude) if len(amplitude) == 2 else None
        # the onset: in the directions where the reference loses contact; a direction where
        # only one of the two models loses contact counts as a miss (infinite error)
        onset = []
        for d in ("up", "down"):
            lost = (out[d]["onset_full_hz"] is not None, out[d]["onset_hz"] is not None)
            if lost == (True, True):
                onset.append(abs(out[d]["onset_error_pct"]))
            elif lost != (False, False):
                onset.append(math.inf)
        out["onset_directions"] = [d for d in ("up", "down") if out[d]["onset_full_hz"] is not None]
        out["max_onset_error_pct"] = max(onset) if onset else None
        return out

    return {
        "rate_factor": rate_factor,
        "small_amplitude_peaks": peak_errors(1e-6),
        "contact_loss_amplitude_n": loss_amplitude,
        "contact_loss": loss_errors("reduced", 1e-6),
        "newton_tolerance": {
            "relative_tolerance": LOOSE_TOLERANCE,
            "reduced": loss_errors("reduced", LOOSE_TOLERANCE),
            "default": loss_errors("default", LOOSE_TOLERANCE),
            "looser": {
                "relative_tolerance": LOOSER_TOLERANCE,
                "reduced": loss_errors("reduced", LOOSER_TOLERANCE),
                "small_amplitude_peaks": peak_errors(LOOSER_TOLERANCE),
            },
        },
        "jobs": results,
    }


def reduced_screw(quick: bool = False) -> dict[str, Any]:
    """The ``reduced_screw`` entry of ``benchmarks/results.json`` (module docstring)."""
    rates = sim_rates(quick)
    freqs = frequencies()
    runs = sweeps(quick)
    peaks = [abs(p["error_pct"]) for p in runs["small_amplitude_peaks"].values() if p["error_pct"] is not None]
    loss = runs["contact_loss"]
    keys = rates["1e-06"]
    return {
        "wall_s_per_sim_s_reduced": keys["wall_s_per_sim_s"]["reduced"],
        "wall_s_per_sim_s_full": keys["wall_s_per_sim_s"]["full"],
        "wall_s_per_sim_s_default": keys["wall_s_per_sim_s"]["default"],
        "max_frequency_error_pct": max(abs(e) for e in freqs["reduced"]["error_pct"]),
        "small_amplitude_peak_error_pct": max(peaks) if len(peaks) == 2 else None,
        "contact_loss_amplitude_error_pct": loss["max_amplitude_error_pct"],
        "contact_loss_onset_error_pct": loss["max_onset_error_pct"],
        "details": {"sim_rate": rates, "frequencies": freqs, "sweeps": runs, "fidelities": {k: f.label() for k, f in FIDELITIES.items()}},
        "quick": quick,
        "peak_rss_mb": peak_rss_mb(),
    }
