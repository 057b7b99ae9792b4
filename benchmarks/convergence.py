"""Convergence study of the FRF runs' fidelity: contact lumping, zone mesh, time step.

    python benchmarks/convergence.py [--workers 2] [--only frequencies|frf|timestep|oscillator|large] [--print]
                                     [--tiny] [--out FILE]

Criterion (issue "Speed of the nonlinear time-domain runs"): the first 6
frequencies and the small-amplitude FRF peaks stay within 0.5 % of the
per-thread, study-mesh reference.

1. **Frequencies** of the preset ``study-calibrated`` in roller form, from the
   linear model with beam theory ``"exudyn-linear"`` (the Exudyn element; the
   Exudyn linearisation equals it to ~1e-8, shown for the default and the
   reference), for N = 1, 3, 5, 15, 25 springs per roller and side and per
   thread (75), on the study mesh and on the zone mesh with nodes at the N
   contact positions (``MeshSpec(zone_groups=N)``), plus a coarse refinement.
2. **FRF peaks**: one up sweep through each of the first two modes as
   ``prsa frf`` plans it (band +-12 %, rate 2 (zeta f)^2, 6 time constants of
   tail, ``h = omega_h / (2 pi f_high)``, the mode's force direction and its
   smallest default amplitude, 0.05 x the contact-loss estimate), simulated
   with the Hertz law, the peak identified by the single-mode fit; every
   fidelity at omega_h = 0.15, against the reference at the same step.
3. **Time step**: the default fidelity at omega_h = 0.05 ... 0.3, the reference
   at 0.05 (the converged reference for the total error of the default), the
   Hertz oscillator (f0 = 905 Hz) at the same omega_h, and the generalized-alpha
   frequency error (spectral radius 0.9).

4. ``--only large`` (not in the default set): the default fidelity against the
   reference at the larger default amplitudes (0.4 x and 1.0 x the contact-loss
   estimate): envelope peak, response amplitude, contact-loss onset.

Writes ``benchmarks/convergence.json`` and prints the tables of docs/performance.md.
About 8 minutes on 2 cores (``--only large``: about 6 more).

``--tiny`` (the test suite's size, :func:`measure` ``(size="tiny")``): the same tasks and
tables on :data:`benchmarks.common.TINY_DESIGN` (lumping up to its 5 threads) with
:data:`benchmarks.common.TINY_DAMPING`, the reference and the default fidelity at
omega_h = 0.5 (not the symbolic connectors: ``step_cost`` and ``sim_rate`` run those), which
is also its one time step (so the time-step table reuses the FRF sweeps), and a more damped
oscillator (:data:`SIZES`); seconds.  Its
figures are no convergence figures: it writes only to ``--out`` (never ``convergence.json``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import math
import multiprocessing
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import (  # noqa: E402
    DEFAULT_FIDELITY,
    REFERENCE_FIDELITY,
    TINY_DAMPING,
    TINY_OMEGA_H,
    Fidelity,
    SignalHolder,
    Size,
    benchmark_size,
    build_model,
    exudyn_options,
    generalized_alpha_frequency_error,
    omega_h_for_error,
    plan_direction,
    run_small_amplitude_sweep,
    size_design,
    size_keys,
    sweep_plans,
)

OUT = Path(__file__).resolve().parent / "convergence.json"
TOLERANCE = 0.005
FREQUENCIES = 6
LUMPING = (1, 3, 5, 15, 25, None)
FRF_FIDELITIES = (
    REFERENCE_FIDELITY,
    Fidelity(5, 5, 0.15),
    Fidelity(15, 15, 0.15),
    Fidelity(25, 25, 0.15),
    Fidelity(15, None, 0.15),
)
TIME_STEPS = (0.05, 0.1, 0.15, 0.2, 0.3)


@dataclass(frozen=True)
class StudySize:
    """What the study runs at one size."""

    lumping: tuple[int | None, ...]  # contacts per roller and side (None: per thread)
    refined: tuple[int, ...]  # lumpings also on the coarse-refined zone mesh
    frf_fidelities: tuple[Fidelity, ...]  # the FRF-peak table (at frf_omega_h)
    frf_omega_h: float
    time_steps: tuple[float, ...]  # the default fidelity's omega_h; the reference at the smallest
    oscillator: dict[str, float] = field(default_factory=dict)  # HertzOscillatorSpec changes
    symbolic: bool = True  # the default fidelity's axial sweep also with symbolic connectors


_FULL = StudySize(LUMPING, (15, 25), FRF_FIDELITIES, 0.15, TIME_STEPS)
#: Per size (``quick`` is ``full``: the study has no shorter form).
SIZES: dict[str, StudySize] = {
    "full": _FULL,
    "quick": _FULL,
    "tiny": StudySize(
        (1, 3, 5, None), (3, 5), (replace(REFERENCE_FIDELITY, omega_h=TINY_OMEGA_H), Fidelity(5, 5, TINY_OMEGA_H)),
        TINY_OMEGA_H, (TINY_OMEGA_H,), {"damping_ratio": 0.03, "band_fraction": 0.15}, symbolic=False,
    ),
}


def _default(size: Size, omega_h: float) -> Fidelity:
    """The default fidelity at ``omega_h``, fitted to the design of ``size``."""
    return replace(DEFAULT_FIDELITY, omega_h=omega_h).fitted(size_design(size))


# -- 1. frequencies ---------------------------------------------------------------------
def frequency_table(size: Size = "full") -> dict[str, Any]:
    from mbs_models.linear import build_linear_model, solve_modes

    study = SIZES[size]
    design = size_design(size)

    def modes(fidelity: Fidelity) -> tuple[np.ndarray, list[str], int]:
        options = exudyn_options(fidelity, beam_theory="exudyn-linear")
        model = build_linear_model(design, options)
        result = solve_modes(model, 30)
        elastic = result.elastic[:FREQUENCIES]
        coordinates = 6 * model.mesh.node_count + 6 * design.roller_count
        return result.frequencies_hz[elastic], [result.labels[i] for i in elastic], coordinates

    reference, labels, ref_coords = modes(REFERENCE_FIDELITY)
    rows = []
    for n in study.lumping:
        meshes = [(None, 1)] if n is None else [(None, 1), (n, 1)]
        if n in study.refined:
            meshes.append((n, 2))
        for zone, refinement in meshes:
            fidelity = Fidelity(n, zone, 0.15, coarse_refinement=refinement)
            freqs, row_labels, coords = modes(fidelity)
            error = freqs / reference - 1.0
            same_modes = row_labels == labels
            rows.append(
                {
                    "lumped_contacts": n,
                    "zone_groups": zone,
                    "coarse_refinement": refinement,
                    "label": fidelity.label(),
                    "coordinates": coords,
                    "frequencies_hz": freqs.tolist(),
                    "labels": row_labels,
                    "rel_error": error.tolist(),
                    "max_abs_rel_error": float(np.max(np.abs(error))),
                    "same_mode_sequence": same_modes,
                    "passes": bool(same_modes and np.max(np.abs(error)) <= TOLERANCE),
                }
            )
    return {"reference_hz": reference.tolist(), "labels": labels, "reference_coordinates": ref_coords, "rows": rows}


def exudyn_frequencies(fidelity: Fidelity, size: Size = "full") -> dict[str, Any]:
    """Linearised Exudyn frequencies (vectorized Hertz contacts) at the preload."""
    from mbs_models.exudyn import linearized_modes

    started = time.perf_counter()
    model = build_model(fidelity, design=size_design(size))
    modes = linearized_modes(model, FREQUENCIES)
    return {
        "fidelity": asdict(fidelity),
        "frequencies_hz": modes.frequencies_hz.tolist(),
        "ode2_coordinates": model.ode2_size,
        "off_node_contacts": model.off_node_contacts,
        "wall_s": time.perf_counter() - started,
    }


# -- 2./3. sweeps -----------------------------------------------------------------------
def _model_changes(size: Size) -> dict[str, Any]:
    """``build_model`` arguments of the sweeps at ``size`` (its design; ``tiny``: its damping)."""
    return {"design": size_design(size), "damping": TINY_DAMPING if size == "tiny" else None}


def sweep_task(fidelity: Fidelity, modes: tuple[int, ...] = (1, 2), size: Size = "full") -> dict[str, Any]:
    """Both sweeps of one fidelity; the model is built once."""
    from mbs_models.exudyn import linearized_modes

    started = time.perf_counter()
    linear: list[float] = []
    sweeps = []
    coordinates = 0
    for plan in sweep_plans(fidelity.omega_h, size=size):
        if plan.mode not in modes:
            continue
        holder = SignalHolder()
        model = build_model(fidelity, force=holder, direction=plan_direction(plan), **_model_changes(size))
        coordinates = model.ode2_size
        if not linear:
            linear = linearized_modes(model, FREQUENCIES).frequencies_hz.tolist()
        sweeps.append(run_small_amplitude_sweep(model, holder, plan))
    return {
        "fidelity": asdict(fidelity),
        "label": fidelity.label(),
        "ode2_coordinates": coordinates,
        "exudyn_linear_hz": linear,
        "sweeps": sweeps,
        "wall_s": time.perf_counter() - started,
    }


def large_amplitude_task(fidelity: Fidelity, mode: int, level: int, size: Size = "full") -> dict[str, Any]:
    """One up sweep at the plan's ``level``-th default amplitude (1: 0.4 x, 2: 1.0 x the
    contact-loss estimate): tracking-filter peak (frequency, amplitude) and contact loss."""
    from comparisons.frf.nonlinear import sweep_envelope
    from mbs_models.exudyn import simulate

    started = time.perf_counter()
    plan = next(p for p in sweep_plans(fidelity.omega_h, size=size) if p.mode == mode)
    amplitude = float(sorted(plan.amplitudes_n)[level])
    holder = SignalHolder()
    model = build_model(fidelity, force=holder, direction=plan_direction(plan), **_model_changes(size))
    sweep = plan.sweep(amplitude, "up")
    holder.signal = sweep.scalar_force_function()
    record = simulate(model, sweep.total_duration_s, plan.time_step_s, output_every=plan.output_every, progress=False,
                      check_contacts_every_step=True)
    out: dict[str, Any] = {
        "fidelity": asdict(fidelity), "label": fidelity.label(), "mode": mode, "amplitude_n": amplitude,
        "completed": record.completed, "message": record.message, "steps": record.steps, "stopped_at_s": record.stopped_at_s,
        "contact_loss": record.contact_lost, "wall_s": time.perf_counter() - started,
    }
    lost = np.flatnonzero(record.min_contact_force_n <= 0.0)
    out["contact_loss_onset_hz"] = float(sweep.instantaneous_frequency_hz(np.array([record.time_s[lost[0]]]))[0]) if lost.size else None
    if record.completed:
        channel = 0 if plan.channel == "lateral" else 2
        envelope = sweep_envelope(record.time_s, record.actuation_n, record.displacement_m[:, channel], sweep)
        f_peak, a_peak = envelope.peak()
        out.update(peak_frequency_hz=f_peak, response_amplitude_um=1e6 * a_peak)
    return out


def oscillator_task(omega_h: float, size: Size = "full") -> dict[str, Any]:
    """Small-amplitude sweep of the Hertz oscillator (f0 = 905 Hz) at omega_h,
    spectral radius 0.9 (the FRF runs' integrator); single-mode fit (``tiny``: 3 %
    damping over a band of +-15 %: a quarter of the steps)."""
    from comparisons.frf.excitation import SweptSine, sweep_rate_limit_hz_per_s
    from comparisons.frf.processing import frf_from_records
    from comparisons.frf.identification import identify_modes
    from comparisons.studies.verify import HertzOscillatorSpec
    from mbs_models.exudyn import Actuation, build_hertz_oscillator, linearized_modes, simulate, solve_preload

    spec = HertzOscillatorSpec(**SIZES[size].oscillator)
    holder = SignalHolder()
    model = build_hertz_oscillator(
        spec.mass_kg, spec.stiffness_coefficient_n_per_m1p5, spec.preload_n, spec.damping_n_s_per_m,
        Actuation(holder, direction=(0.0, 0.0, 1.0)),
    )
    solve_preload(model)
    f_lin = float(linearized_modes(model, 1).frequencies_hz[0])
    low, high = spec.f0_hz * (1 - spec.band_fraction), spec.f0_hz * (1 + 0.5 * spec.band_fraction)
    rate = spec.rate_factor * sweep_rate_limit_hz_per_s(spec.f0_hz, spec.damping_ratio)
    tail = 8.0 / (spec.damping_ratio * 2 * math.pi * low)
    step = omega_h / (2 * math.pi * spec.f0_hz)  # omega h at f0 itself
    sweep = SweptSine(low, high, (high - low) / rate, spec.linear_level * spec.preload_n, tail_s=tail, taper_fraction=0.02)
    holder.signal = sweep.scalar_force_function()
    output_every = max(1, int(1.0 / (16 * high * step)))
    record = simulate(model, sweep.total_duration_s, step, output_every=output_every, progress=False,
                      relative_tolerance=1e-9, absolute_tolerance=1e-8)
    frf = frf_from_records(record.time_s, record.actuation_n, record.displacement_m[:, 2], band_hz=(low, high))
    (estimate,) = identify_modes(frf, [spec.f0_hz], band_hz=(low, high), method="sdof-fit")
    return {
        "omega_h": omega_h,
        "time_step_s": step,
        "f0_linearised_hz": f_lin,
        "f_identified_hz": estimate.frequency_hz,
        "rel_error": estimate.frequency_hz / f_lin - 1.0,
        "theory_rel_error": generalized_alpha_frequency_error(omega_h, 0.9),
        "damping_ratio": estimate.damping_ratio,
        "damping_ratio_expected": spec.damping_ratio,
        "completed": record.completed,
        "steps": record.steps,
    }


def _run(task: tuple[str, Any, Size]) -> tuple[str, Any]:
    name, argument, size = task
    if name == "exudyn_frequencies":
        return name, exudyn_frequencies(argument, size)
    if name == "sweep":
        fidelity, modes = argument
        return name, sweep_task(fidelity, modes, size)
    if name == "oscillator":
        return name, oscillator_task(argument, size)
    if name == "large":
        fidelity, mode, level = argument
        return name, large_amplitude_task(fidelity, mode, level, size)
    raise ValueError(name)


def tasks(only: str | None, size: Size = "full") -> list[tuple[str, Any, Size]]:
    study = SIZES[size]
    design = size_design(size)
    reference = REFERENCE_FIDELITY.fitted(design)
    out: list[tuple[str, Any]] = []
    if only in (None, "timestep"):
        out.append(("sweep", (replace(reference, omega_h=min(study.time_steps)), (1, 2))))  # longest first
    if only in (None, "frf"):
        out += [("sweep", (f.fitted(design), (1, 2))) for f in study.frf_fidelities]
        if study.symbolic:
            out.append(("sweep", (replace(_default(size, study.frf_omega_h), user_function="symbolic"), (2,))))
    if only in (None, "timestep"):
        out += [("sweep", (_default(size, w), (1, 2))) for w in study.time_steps if w != study.frf_omega_h]
    if only in (None, "oscillator", "timestep"):
        out += [("oscillator", w) for w in study.time_steps]
    if only in (None, "frequencies"):
        out += [("exudyn_frequencies", reference), ("exudyn_frequencies", _default(size, DEFAULT_FIDELITY.omega_h))]
    if only == "large":  # not part of the default set (about 6 minutes on 2 cores)
        out += [("large", (f, mode, level)) for f in (reference, _default(size, study.frf_omega_h))
                for mode in (1, 2) for level in (1, 2)]
    unique: list[tuple[str, Any]] = []
    for task in out:  # a time step of the FRF table is not run twice
        if task not in unique:
            unique.append(task)
    return [(name, argument, size) for name, argument in unique]


# -- report -----------------------------------------------------------------------------
def _fmt_pct(x: float) -> str:
    return f"{100 * x:+.3f}"


def print_tables(data: dict[str, Any]) -> None:
    size = benchmark_size(data.get("size", "full"))
    study = SIZES[size]
    frf_wh, ref_wh = study.frf_omega_h, min(study.time_steps)
    reference = REFERENCE_FIDELITY.fitted(size_design(size))
    default = _default(size, frf_wh)
    if size != "full":
        print(f"\n({size} size: {size_design(size).threads_per_roller} threads per roller; no convergence figures)")
    freq = data.get("frequencies")
    if freq:
        ref = freq["reference_hz"]
        print("\nFrequencies (linear model, exudyn-linear element), error against the per-thread study-mesh reference [%]")
        print("| contacts | mesh | coords | " + " | ".join(f"{f:.1f} Hz" for f in ref) + " | max | within 0.5 % |")
        print("|---|---|---|" + "---|" * len(ref) + "---|---|")
        for row in freq["rows"]:
            n = "per-thread" if row["lumped_contacts"] is None else str(row["lumped_contacts"])
            mesh = "study" if row["zone_groups"] is None else f"zone_groups={row['zone_groups']}"
            if row["coarse_refinement"] != 1:
                mesh += f", coarse x{row['coarse_refinement']}"
            errs = " | ".join(_fmt_pct(e) for e in row["rel_error"])
            note = "yes" if row["passes"] else ("no (modes reordered)" if not row["same_mode_sequence"] else "no")
            print(f"| {n} | {mesh} | {row['coordinates']} | {errs} | {100 * row['max_abs_rel_error']:.3f} | {note} |")
    for item in data.get("exudyn_frequencies", []):
        print(f"\nExudyn linearisation {item['fidelity']}: {np.round(item['frequencies_hz'], 3).tolist()} "
              f"({item['ode2_coordinates']} coordinates, {item['off_node_contacts']} contacts inside elements)")
    sweeps = data.get("sweeps", [])
    ref = next((s for s in sweeps if s["fidelity"] == asdict(replace(reference, omega_h=frf_wh))), None)
    ref05 = next((s for s in sweeps if s["fidelity"] == asdict(replace(reference, omega_h=ref_wh))), None)
    if ref:
        print(f"\nSmall-amplitude FRF peaks (up sweeps at 0.05 x the contact-loss force, single-mode fit), omega_h = {frf_wh:g}")
        print("| fidelity | coords | f1 [Hz] | err f1 [%] | f2 [Hz] | err f2 [%] | zeta1 | zeta2 | ms/step |")
        print("|---|---|---|---|---|---|---|---|---|")
        for s in sweeps:
            if s["fidelity"]["omega_h"] != frf_wh:
                continue
            by_mode = {w["mode"]: w for w in s["sweeps"]}
            cells = []
            for mode in (1, 2):
                w, r = by_mode.get(mode), {x["mode"]: x for x in ref["sweeps"]}.get(mode)
                if w and r and "frequency_hz" in w:
                    cells += [f"{w['frequency_hz']:.3f}", _fmt_pct(w["frequency_hz"] / r["frequency_hz"] - 1)]
                else:
                    cells += ["-", "-"]
            zetas = [f"{by_mode[m]['damping_ratio']:.4f}" if m in by_mode and "damping_ratio" in by_mode[m] else "-" for m in (1, 2)]
            steps = sum(w["steps"] for w in s["sweeps"])
            wall = sum(w["wall_s"] for w in s["sweeps"])
            name = s["label"] + (" (symbolic connectors)" if s["fidelity"]["user_function"] == "symbolic" else "")
            print(f"| {name} | {s['ode2_coordinates']} | " + " | ".join(cells) + f" | {' | '.join(zetas)} | {1e3 * wall / steps:.2f} |")
    if ref05:
        print(f"\nTime step: default fidelity against the reference at omega_h = {ref_wh:g} (total error of the default) [%]")
        print("| omega_h | h mode 1 [us] | h mode 2 [us] | f1 [Hz] | err f1 | f2 [Hz] | err f2 | GA error at f_high |")
        print("|---|---|---|---|---|---|---|---|")
        r = {x["mode"]: x for x in ref05["sweeps"]}
        for s in sorted((s for s in sweeps if s["fidelity"]["lumped_contacts"] == default.lumped_contacts
                         and s["fidelity"]["zone_groups"] == default.zone_groups
                         and s["fidelity"]["user_function"] == "vectorized"), key=lambda s: s["fidelity"]["omega_h"]):
            w = {x["mode"]: x for x in s["sweeps"]}
            if 1 not in w or 2 not in w:
                continue
            wh = s["fidelity"]["omega_h"]
            print(f"| {wh:g} | {1e6 * w[1]['time_step_s']:.1f} | {1e6 * w[2]['time_step_s']:.1f} | {w[1]['frequency_hz']:.3f} | "
                  f"{_fmt_pct(w[1]['frequency_hz'] / r[1]['frequency_hz'] - 1)} | {w[2]['frequency_hz']:.3f} | "
                  f"{_fmt_pct(w[2]['frequency_hz'] / r[2]['frequency_hz'] - 1)} | {_fmt_pct(generalized_alpha_frequency_error(wh))} |")
        print(f"  reference at omega_h = {ref_wh:g}: f1 = {r[1]['frequency_hz']:.3f} Hz, f2 = {r[2]['frequency_hz']:.3f} Hz")
    osc = data.get("oscillator", [])
    if osc:
        print("\nHertz oscillator (f0 = 905 Hz), identified against linearised frequency, spectral radius 0.9 [%]")
        print("| omega_h at f0 | h [us] | f identified [Hz] | error | generalized-alpha theory | zeta (1 % set) |")
        print("|---|---|---|---|---|---|")
        for o in sorted(osc, key=lambda o: o["omega_h"]):
            print(f"| {o['omega_h']:g} | {1e6 * o['time_step_s']:.2f} | {o['f_identified_hz']:.3f} | {_fmt_pct(o['rel_error'])} | "
                  f"{_fmt_pct(o['theory_rel_error'])} | {o['damping_ratio']:.5f} |")
    print(f"\nomega_h for a 0.5 % frequency error (generalized-alpha, rho 0.9): {omega_h_for_error(0.005):.3f}")
    large = data.get("large", [])
    if large:
        print(f"\nLarger amplitudes (up sweeps at 0.4 x and 1.0 x the contact-loss estimate, omega_h = {frf_wh:g})")
        print("| fidelity | mode | F [N] | completed | peak f [Hz] | amplitude [um] | contact loss from [Hz] | ms/step |")
        print("|---|---|---|---|---|---|---|---|")
        for r in sorted(large, key=lambda r: (r["mode"], r["amplitude_n"], r["label"])):
            peak = f"{r['peak_frequency_hz']:.2f}" if r.get("peak_frequency_hz") else "-"
            amp = f"{r['response_amplitude_um']:.3f}" if r.get("response_amplitude_um") else "-"
            onset = f"{r['contact_loss_onset_hz']:.1f}" if r.get("contact_loss_onset_hz") else "none"
            done = "yes" if r["completed"] else f"no ({r['message'][:40]})"
            print(f"| {r['label']} | {r['mode']} | {r['amplitude_n']:g} | {done} | {peak} | {amp} | {onset} | "
                  f"{1e3 * r['wall_s'] / max(r['steps'], 1):.2f} |")


def measure(size: Size | bool = "full", only: str | None = None, workers: int = 2,
            data: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run the study (or the part ``only``) at ``size``; ``data``: earlier results that
    ``only`` updates.  Returns what ``convergence.json`` holds."""
    size = benchmark_size(size)
    study = SIZES[size]
    data = {} if data is None else data
    started = time.perf_counter()
    if only in (None, "frequencies"):
        data["frequencies"] = frequency_table(size)
        data["exudyn_frequencies"] = []
    if only in (None, "frf", "timestep"):
        # drop results that this run recomputes
        data["sweeps"] = [s for s in data.get("sweeps", []) if only is not None and
                          not ((only == "frf" and s["fidelity"]["omega_h"] == study.frf_omega_h) or
                               (only == "timestep" and s["fidelity"]["omega_h"] != study.frf_omega_h))]
    if only in (None, "oscillator", "timestep"):
        data["oscillator"] = []
    if only == "large":
        data["large"] = []
    todo = tasks(only, size)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        for name, result in pool.map(_run, todo):
            key = {"sweep": "sweeps", "oscillator": "oscillator", "exudyn_frequencies": "exudyn_frequencies", "large": "large"}[name]
            data.setdefault(key, []).append(result)
            print(f"done: {name} {result.get('label', result.get('omega_h', ''))} ({result.get('wall_s', 0):.0f} s)", flush=True)
    data["wall_s"] = time.perf_counter() - started
    data.update(size_keys(size))
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", choices=["frequencies", "frf", "timestep", "oscillator", "large"])
    parser.add_argument("--print", action="store_true", help="only print the tables of the saved results")
    parser.add_argument("--tiny", action="store_true", help="the tiny size (seconds; written only to --out)")
    parser.add_argument("--out", type=Path, default=None, help=f"results file (default {OUT}; --tiny: none)")
    args = parser.parse_args()
    size: Size = "tiny" if args.tiny else "full"
    out = args.out if args.out is not None else (None if args.tiny else OUT)
    if args.print:
        print_tables(json.loads((out or OUT).read_text()))
        return
    earlier = json.loads(out.read_text()) if (out is not None and out.exists() and args.only) else {}
    if earlier and earlier.get("size", "full") != size:
        parser.error(f"--only would update {out}, which holds the {earlier.get('size', 'full')} size")
    data = measure(size, args.only, args.workers, earlier)
    if out is not None:
        out.write_text(json.dumps(data, indent=1))
    print_tables(data)


if __name__ == "__main__":
    main()
