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
not skipped).  ``tiny`` (the test suite's size): one repetition of a few hundred steps,
and every model and sweep on :data:`benchmarks.common.TINY_DESIGN` (the fidelities fitted
to its 5 threads) with :data:`benchmarks.common.TINY_DAMPING` (and its wider bands), the sweeps at
``omega h = 0.5`` (:data:`benchmarks.common.TINY_OMEGA_H`) and the contact-loss sweeps
at 0.85 x the estimate (:data:`benchmarks.common.TINY_LOSS_FRACTION`); the same jobs, keys
and comparisons, in seconds.

A headline figure that cannot be computed is ``null`` with the reason under
``null_reasons`` (e.g. a sweep whose single-mode fit failed, or a reference that
loses no contact), never silently.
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
    TINY_LOSS_FRACTION,
    TINY_OMEGA_H,
    Size,
    benchmark_size,
    build_model,
    marginal_ms_per_step,
    peak_rss_mb,
    size_design,
    size_keys,
    tiny_spec_changes,
)
from comparisons.frf.spec import REDUCED_SCREW_NEWTON_TOLERANCE
from mbs_models.options import DEFAULT_SCREW_MODES
from mbs_models.design_files import design_to_toml

REDUCED_FIDELITY = replace(DEFAULT_FIDELITY, screw="reduced", screw_modes=DEFAULT_SCREW_MODES)
FIDELITIES = {"reduced": REDUCED_FIDELITY, "full": REFERENCE_FIDELITY, "default": DEFAULT_FIDELITY}
REPEATS = 3
#: Per size: repetitions of the interleaved rates, and the two run lengths of the
#: full model and of the others.
RATE_RUNS: dict[str, tuple[int, tuple[int, int], tuple[int, int]]] = {
    "full": (REPEATS, (200, 1400), (400, 3400)),
    "quick": (2, (100, 400), (200, 800)),
    "tiny": (1, (10, 110), (10, 210)),
}
#: Sweep rate as a fraction of ``2 (zeta f)^2`` per size.
RATE_FACTOR = {"full": 1.0, "quick": 2.0, "tiny": 1.0}

FREQUENCIES = 6
LOOSE_TOLERANCE = 1e-4
#: the reduced screw's tolerance in the FRF runs (``prsa frf``), measured here
LOOSER_TOLERANCE = REDUCED_SCREW_NEWTON_TOLERANCE


def _sine(amplitude_n: float = 20.0, frequency_hz: float = 800.0) -> Any:
    omega = 2.0 * math.pi * frequency_hz
    return lambda t: amplitude_n * math.sin(omega * t)


def _fidelities(size: Size) -> dict[str, Any]:
    """The three models' fidelities, fitted to the design of ``size``."""
    design = size_design(size)
    return {name: f.fitted(design) for name, f in FIDELITIES.items()}


def sim_rates(size: Size | bool = "full", tolerances: tuple[float, ...] = (1e-6, LOOSE_TOLERANCE, LOOSER_TOLERANCE)) -> dict[str, Any]:
    """Wall (and CPU) seconds per simulated second of the three models, interleaved and
    repeated, at the ``simulate`` default Newton tolerance (the keys) and at the looser one."""
    size = benchmark_size(size)
    repeats, full_steps, other_steps = RATE_RUNS[size]
    h = DEFAULT_FIDELITY.time_step_s(ACCURACY_LIMIT_HZ)
    design = size_design(size)
    models = {name: build_model(f, force=_sine(), design=design) for name, f in _fidelities(size).items()}
    out: dict[str, Any] = {"time_step_s": h, "targets": {"vs_full": 10.0, "vs_default": 3.0}}
    for tolerance in tolerances:
        runs: dict[str, list[dict[str, float]]] = {name: [] for name in models}
        for _ in range(repeats):
            for name, model in models.items():
                steps = full_steps if name == "full" else other_steps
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


def frequencies(size: Size | bool = "full") -> dict[str, Any]:
    """First elastic frequencies of the Exudyn linearisations (central differences)."""
    from mbs_models.exudyn import linearized_modes

    size = benchmark_size(size)
    out: dict[str, Any] = {}
    for name, fidelity in _fidelities(size).items():
        model = build_model(fidelity, design=size_design(size))
        modes = linearized_modes(model, FREQUENCIES + 2)
        out[name] = {"frequencies_hz": [float(f) for f in modes.frequencies_hz], "labels": list(modes.labels)}
    ref = out["full"]["frequencies_hz"][:FREQUENCIES]
    for name in ("reduced", "default"):
        got = out[name]["frequencies_hz"][:FREQUENCIES]
        out[name]["error_pct"] = [100.0 * (g / r - 1.0) for g, r in zip(got, ref)]
    out["labels_equal"] = out["reduced"]["labels"] == out["full"]["labels"]
    return out


def _spec(name: str, tolerance: float, directions: tuple[str, ...], size: Size) -> Any:
    """The FRF run of model ``name`` at ``size`` (its fidelity, the size's sweep rate and,
    ``tiny``, the tiny damping)."""
    from comparisons.frf.spec import FRFRunSpec

    fidelity = _fidelities(size)[name]
    changes = {"rate_factor": RATE_FACTOR[size], **tiny_spec_changes(size)}
    if size == "tiny":
        changes["omega_h"] = TINY_OMEGA_H
    return FRFRunSpec(
        preset=PRESET, lumped_contacts=fidelity.lumped_contacts, screw=fidelity.screw,  # type: ignore[arg-type]
        screw_modes=fidelity.screw_modes, newton_relative_tolerance=tolerance,
        directions=directions, **changes,  # type: ignore[arg-type]
    )


#: The keys of a sweep that the benchmark keeps (public JSON keys of ``prsa frf``).
SWEEP_KEYS = ("direction", "frequency_hz", "peak_frequency_hz", "response_amplitude_um", "contact_loss",
              "contact_loss_onset_hz", "completed", "status", "identification", "message", "steps", "wall_s")


def _job(task: tuple[str, float, int, float, tuple[str, ...], str]) -> dict[str, Any]:
    """One :func:`comparisons.frf.jobs.run_job` (worker process): model, tolerance, mode, amplitude, directions, size."""
    from comparisons.frf.spec import plan_run
    from comparisons.frf.jobs import run_job

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    name, tolerance, mode, amplitude, directions, size = task
    size = benchmark_size(size)  # type: ignore[arg-type]
    design = size_design(size)
    # one plan for every model: the reference's (per-thread linear model)
    plans, _ = plan_run(design, _spec("full", 1e-6, directions, size))
    plan = plans[mode - 1]
    started = time.perf_counter()
    result = run_job(design_to_toml(design), _spec(name, tolerance, directions, size), plan, amplitude, None)
    sweeps = result.to_dict()["sweeps"]  # a JobResult: its JSON (public keys) as prsa frf writes it
    missing = sorted(set(SWEEP_KEYS) - set(sweeps[0])) if sweeps else ["sweeps"]
    if missing:  # a renamed key would otherwise read as a silent null
        raise KeyError(f"run_job's sweeps lack the keys {missing}")
    keys = SWEEP_KEYS
    return {
        "model": name, "tolerance": tolerance, "mode": mode, "amplitude_n": amplitude,
        "sweeps": [{k: s.get(k) for k in keys} for s in sweeps], "wall_s": time.perf_counter() - started,
    }


def _error_pct(value: float | None, reference: float | None) -> float | None:
    if value is None or not reference:
        return None
    return 100.0 * (value / reference - 1.0)


def _no_frequency(model: str, sweep: dict[str, Any]) -> str:
    """Why a sweep has no identified frequency."""
    if not sweep.get("completed"):
        return f"the {model} model's sweep stopped early ({sweep.get('message')})"
    return f"the single-mode fit of the {model} model's sweep failed ({sweep.get('identification')})"


def sweeps(size: Size | bool = "full", workers: int = 2) -> dict[str, Any]:
    """Small-amplitude sweeps of modes 1 and 2, contact-loss sweeps of mode 2 (both directions)."""
    from comparisons.frf.spec import plan_run

    size = benchmark_size(size)
    plans, _ = plan_run(size_design(size), _spec("full", 1e-6, ("up",), size))
    small = {plan.mode: min(plan.amplitudes_n) for plan in plans}
    loss_amplitude = max(plans[1].amplitudes_n)
    if size == "tiny":
        loss_amplitude = float(f"{TINY_LOSS_FRACTION * plans[1].contact_loss_force_n:.2g}")
    tasks = [(name, 1e-6, mode, small[mode], ("up",), size) for name in ("full", "reduced") for mode in (1, 2)]
    tasks += [(name, 1e-6, 2, loss_amplitude, ("up", "down"), size) for name in ("full", "reduced")]
    tasks += [(name, LOOSE_TOLERANCE, 2, loss_amplitude, ("up", "down"), size) for name in ("reduced", "default")]
    tasks += [("reduced", LOOSER_TOLERANCE, 2, loss_amplitude, ("up", "down"), size)]
    tasks += [("reduced", LOOSER_TOLERANCE, mode, small[mode], ("up",), size) for mode in (1, 2)]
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
            if peaks[str(mode)]["error_pct"] is None:
                peaks[str(mode)]["why_null"] = "; ".join(
                    _no_frequency(model, s) for model, s in (("full", ref), ("reduced", got)) if s["frequency_hz"] is None
                )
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
        why: dict[str, str] = {}
        if out["max_amplitude_error_pct"] is None:
            why["max_amplitude_error_pct"] = "; ".join(
                f"{d}: no envelope peak of the {m} model's sweep ({s['status']}: {s['message']})"
                for d in ("up", "down") for m, s in (("full", ref[d]), (name, got[d])) if s["response_amplitude_um"] is None
            )
        if out["max_onset_error_pct"] is None:
            why["max_onset_error_pct"] = (f"no contact opens in the full model's up or down sweep at {loss_amplitude:g} N "
                                          f"(nor in the {name} model's): no onset to compare")
        out["why_null"] = why
        return out

    return {
        "rate_factor": RATE_FACTOR[size],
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


def reduced_screw(size: Size | bool = "full") -> dict[str, Any]:
    """The ``reduced_screw`` entry of ``benchmarks/results.json`` (module docstring)."""
    size = benchmark_size(size)
    rates = sim_rates(size)
    freqs = frequencies(size)
    runs = sweeps(size)
    small = runs["small_amplitude_peaks"]
    peaks = [abs(p["error_pct"]) for p in small.values() if p["error_pct"] is not None]
    loss = runs["contact_loss"]
    keys = rates["1e-06"]
    out = {
        "wall_s_per_sim_s_reduced": keys["wall_s_per_sim_s"]["reduced"],
        "wall_s_per_sim_s_full": keys["wall_s_per_sim_s"]["full"],
        "wall_s_per_sim_s_default": keys["wall_s_per_sim_s"]["default"],
        "max_frequency_error_pct": max(abs(e) for e in freqs["reduced"]["error_pct"]),
        "small_amplitude_peak_error_pct": max(peaks) if len(peaks) == len(small) else None,
        "contact_loss_amplitude_error_pct": loss["max_amplitude_error_pct"],
        "contact_loss_onset_error_pct": loss["max_onset_error_pct"],
    }
    reasons = {"small_amplitude_peak_error_pct": "; ".join(f"mode {m}: {p['why_null']}" for m, p in small.items() if "why_null" in p)}
    reasons["contact_loss_amplitude_error_pct"] = loss["why_null"].get("max_amplitude_error_pct", "")
    reasons["contact_loss_onset_error_pct"] = loss["why_null"].get("max_onset_error_pct", "")
    return {
        **out,
        "null_reasons": {key: why for key, why in reasons.items() if out[key] is None},
        "details": {"sim_rate": rates, "frequencies": freqs, "sweeps": runs,
                    "fidelities": {k: f.label() for k, f in _fidelities(size).items()}},
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }
