"""Convergence study of the reduced screw: reduction size, zone-load degree, beam element.

    python benchmarks/screw_convergence.py [--only linear|sweeps] [--print] [--tiny] [--out FILE]

1. **Linear** (seconds): the FRF runs' model (preset ``study-calibrated``, roller form,
   15 lumped contacts on the zone mesh) with the screw replaced by its reduction
   ``u = T eta`` (:func:`mbs_models.screw_reduction.reduce_screw`, with the force point
   z = 0 and the response point), for ``screw_modes`` in :data:`MODES`, zone-load
   degree in :data:`DEGREES` (-1 = no zone loads) and the elements ``timoshenko`` and
   ``exudyn-linear``: the first 6 elastic frequencies against the per-thread,
   study-mesh full beam (the reference of the targets; Exudyn's linearisation of it
   equals the linear model on the ``exudyn-linear`` element to ~1e-8) and against the
   same fidelity unreduced (the reduction's own error), and the largest error of the
   contact approaches in the static response to an axial and a lateral force at the
   screw end.  The reduced linear model is the reduced Exudyn model's linearisation
   (tests/mbs_models/test_exudyn_reduced.py: equal to ~1e-6).
2. **Sweeps** (minutes): the axial mode at 300 N (contact loss), up and down at twice the
   default sweep rate, for the per-thread full beam and the reduced screw at several
   ``screw_modes`` (and at the default size with looser relative Newton tolerances):
   first-harmonic amplitude at the peak and contact-loss onset frequency against the
   full beam, and the CPU time per step.

Writes ``benchmarks/screw_convergence.json`` and prints the tables of docs/performance.md.

``--tiny`` (the test suite's size, :func:`measure` ``(size="tiny")``): the same tables on
:data:`benchmarks.common.TINY_DESIGN` (5 lumped contacts, its 5 threads) for 2 reduction
sizes, 2 zone-load degrees and both elements, and the sweeps of the full beam and the
reduced screw (its default size; no looser tolerances) with
:data:`benchmarks.common.TINY_DAMPING` at ``omega h = 0.5`` and 0.85 x the contact-loss
estimate; seconds, written only to ``--out`` (never ``screw_convergence.json``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import math
import multiprocessing
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import (  # noqa: E402
    TINY_LOSS_FRACTION,
    TINY_OMEGA_H,
    Size,
    benchmark_size,
    size_design,
    size_keys,
    tiny_spec_changes,
)
from mbs_models.contact_loss import contact_approach_maps  # noqa: E402
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.presets import get_preset  # noqa: E402
from mbs_models.screw_reduction import reduce_screw  # noqa: E402

OUT = Path(__file__).resolve().parent / "screw_convergence.json"
MODES = (5, 7, 9, 11, 13, 17)
DEGREES = (-1, 0, 1, 2, 3)
ELEMENTS = ("timoshenko", "exudyn-linear")
FREQUENCIES = 6
SWEEP_MODES = (5, 7, 9, 13)
#: looser relative Newton tolerances tried on the reduced screw (default size)
TOLERANCES = (1e-4, 1e-3)
RATE_FACTOR = 2.0
#: Per size: reduction sizes, zone-load degrees and lumped contacts of the linear table;
#: reduction sizes and Newton tolerances of the sweeps (``quick`` is ``full``).
SIZES: dict[str, dict[str, Any]] = {
    "full": {"modes": MODES, "degrees": DEGREES, "lumped": 15, "sweep_modes": SWEEP_MODES, "tolerances": TOLERANCES},
    "quick": {"modes": MODES, "degrees": DEGREES, "lumped": 15, "sweep_modes": SWEEP_MODES, "tolerances": TOLERANCES},
    "tiny": {"modes": (5, 9), "degrees": (-1, 2), "lumped": 5, "sweep_modes": (9,), "tolerances": ()},
}


def _options(element: str, lumped: int | None = 15) -> Any:
    return get_preset("study-calibrated").options_for("roller", beam_theory=element).at_contact_fidelity(lumped)


def _elastic_hz(mass: np.ndarray, stiffness: np.ndarray, count: int = FREQUENCIES) -> np.ndarray:
    omega2 = scipy.linalg.eigh(stiffness, mass, eigvals_only=True, subset_by_index=[0, count + 11])
    hz = np.sqrt(np.abs(omega2)) / (2.0 * math.pi)
    return hz[hz > 10.0][:count]


def _screw_basis(model: Any, basis: np.ndarray) -> np.ndarray:
    """Full DOF (all, before supports) = T_full [eta; other bodies]."""
    n = model.layout.screw_dofs
    others = model.layout.total - n
    t = np.zeros((model.layout.total, basis.shape[1] + others))
    t[:n, : basis.shape[1]] = basis
    t[n:, basis.shape[1] :] = np.eye(others)
    return t


def linear_table(size: Size = "full") -> dict[str, Any]:
    sizes = SIZES[size]
    design = size_design(size)
    reference = build_linear_model(design, _options("exudyn-linear", None))
    m_ref, k_ref = reference.reduced()
    ref_hz = _elastic_hz(m_ref, k_ref)
    rows = []
    for element in ELEMENTS:
        model = build_linear_model(design, _options(element, sizes["lumped"]))
        m, k = model.reduced()
        unreduced_hz = _elastic_hz(m, k)
        screw, nut = contact_approach_maps(model)
        gap = np.vstack([screw, nut])
        z_response = float(model.mesh.thread_z_m[-1])
        loads = [np.array([0.0, 0.0, 1.0]) @ model.point_map(0.0), np.array([1.0, 0.0, 0.0]) @ model.point_map(0.0)]
        exact = [gap[:, model.free] @ np.linalg.solve(k, f[model.free]) for f in loads]
        for degree in sizes["degrees"]:
            for modes in sizes["modes"]:
                started = time.perf_counter()
                reduced = reduce_screw(design, _options(element, sizes["lumped"]).with_(screw_modes=modes),
                                       (0.0, z_response), degree)
                t = _screw_basis(model, reduced.basis)
                m_r, k_r = t.T @ model.mass @ t, t.T @ model.stiffness @ t
                hz = _elastic_hz(0.5 * (m_r + m_r.T), 0.5 * (k_r + k_r.T))
                gap_error = 0.0
                for f, e in zip(loads, exact):
                    approach = gap @ (t @ np.linalg.solve(k_r, t.T @ f))
                    gap_error = max(gap_error, float(np.max(np.abs(approach - e)) / np.max(np.abs(e))))
                rows.append({
                    "element": element, "screw_modes": modes, "zone_degree": degree, "coordinates": reduced.size,
                    "frequencies_hz": hz.tolist(),
                    "error_pct": (100.0 * (hz / ref_hz - 1.0)).tolist(),
                    "reduction_error_pct": (100.0 * (hz / unreduced_hz - 1.0)).tolist(),
                    "static_gap_error": gap_error, "seconds": time.perf_counter() - started,
                })
        rows.append({"element": element, "screw_modes": None, "zone_degree": None, "coordinates": int(model.layout.screw_dofs),
                     "frequencies_hz": unreduced_hz.tolist(), "error_pct": (100.0 * (unreduced_hz / ref_hz - 1.0)).tolist(),
                     "reduction_error_pct": [0.0] * FREQUENCIES, "static_gap_error": 0.0})
    return {"reference_hz": ref_hz.tolist(), "rows": rows}


def _sweep_task(task: tuple[str, int, float, Size]) -> dict[str, Any]:
    """300 N axial up and down sweeps of one model (worker process)."""
    from comparisons.frf.spec import FRFRunSpec, fitted_spec, plan_run
    from comparisons.frf.jobs import run_job
    from mbs_models.design_files import design_to_toml

    screw, modes, tolerance, size = task
    design = size_design(size)
    tiny = {**tiny_spec_changes(size), "omega_h": TINY_OMEGA_H} if size == "tiny" else {}
    reference = FRFRunSpec(lumped_contacts=None, rate_factor=RATE_FACTOR, screw="beam", newton_relative_tolerance=1e-6, **tiny)
    plan = plan_run(design, reference)[0][1]
    amplitude = max(plan.amplitudes_n)
    if size == "tiny":
        amplitude = float(f"{TINY_LOSS_FRACTION * plan.contact_loss_force_n:.2g}")
    spec = reference if screw == "beam" else fitted_spec(FRFRunSpec(
        screw="reduced", screw_modes=modes, rate_factor=RATE_FACTOR, newton_relative_tolerance=tolerance, **tiny
    ), design)
    cpu = time.process_time()
    result = run_job(design_to_toml(design), spec, plan, amplitude, None)
    cpu = time.process_time() - cpu
    sweeps = result.to_dict()["sweeps"]  # a JobResult: its JSON (the public keys of prsa frf)
    steps = sum(s["steps"] for s in sweeps)
    return {
        "screw": screw, "screw_modes": modes, "tolerance": tolerance, "amplitude_n": amplitude,
        "cpu_ms_per_step": 1e3 * cpu / steps,
        "sweeps": [{k: s[k] for k in ("direction", "response_amplitude_um", "peak_frequency_hz", "contact_loss_onset_hz",
                                      "completed", "steps")} for s in sweeps],
    }


def sweep_table(workers: int = 2, size: Size = "full") -> list[dict[str, Any]]:
    sizes = SIZES[size]
    tasks = [("beam", 0, 1e-6, size)] + [("reduced", m, 1e-6, size) for m in sizes["sweep_modes"]]
    tasks += [("reduced", 9, tolerance, size) for tolerance in sizes["tolerances"]]
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        return list(pool.map(_sweep_task, tasks))


def print_tables(data: dict[str, Any]) -> None:
    linear = data.get("linear")
    if linear:
        print(f"reference (per-thread, study mesh, exudyn-linear): {', '.join(f'{f:.3f}' for f in linear['reference_hz'])} Hz")
        print("| element | screw_modes | zone degree | R | max error vs reference [%] | max reduction error [%] | swing | lateral | axial | bending | static gap error |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in linear["rows"]:
            e, red = r["error_pct"], r["reduction_error_pct"]
            print(f"| {r['element']} | {r['screw_modes'] or 'unreduced'} | {'' if r['zone_degree'] is None else r['zone_degree']} | "
                  f"{r['coordinates']} | {max(abs(x) for x in e):.4f} | {max(abs(x) for x in red):.4f} | "
                  f"{e[0]:+.4f} | {e[2]:+.4f} | {e[4]:+.4f} | {e[5]:+.4f} | {r['static_gap_error']:.1e} |")
    sweeps = data.get("sweeps")
    if sweeps:
        ref = {s["direction"]: s for s in next(r for r in sweeps if r["screw"] == "beam")["sweeps"]}
        print("| model | up amplitude [um] | error | down amplitude [um] | error | onset up / down [Hz] | onset error | CPU ms/step |")
        print("|---|---|---|---|---|---|---|---|")
        for r in sweeps:
            s = {x["direction"]: x for x in r["sweeps"]}

            def err(d: str, key: str) -> str:
                a, b = s[d][key], ref[d][key]
                return "-" if a is None or b is None else f"{100 * (a / b - 1):+.3f} %"

            onset = " / ".join("-" if s[d]["contact_loss_onset_hz"] is None else f"{s[d]['contact_loss_onset_hz']:.2f}" for d in ("up", "down"))
            label = "full beam, per-thread" if r["screw"] == "beam" else f"reduced, screw_modes = {r['screw_modes']}"
            label += f", Newton rel. tol. {r.get('tolerance', 1e-6):g}"
            print(f"| {label} | {s['up']['response_amplitude_um']:.3f} | {err('up', 'response_amplitude_um')} | "
                  f"{s['down']['response_amplitude_um']:.3f} | {err('down', 'response_amplitude_um')} | {onset} | "
                  f"{err('up', 'contact_loss_onset_hz')} / {err('down', 'contact_loss_onset_hz')} | {r['cpu_ms_per_step']:.3f} |")


def measure(size: Size | bool = "full", only: str | None = None, data: dict[str, Any] | None = None) -> dict[str, Any]:
    """The study (or the part ``only``) at ``size``; ``data``: earlier results it updates."""
    size = benchmark_size(size)
    data = {} if data is None else data
    if only in (None, "linear"):
        data["linear"] = linear_table(size)
    if only in (None, "sweeps"):
        data["sweeps"] = sweep_table(size=size)
    data.update(size_keys(size))
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("linear", "sweeps"))
    parser.add_argument("--print", action="store_true", help="reprint the tables from the JSON file")
    parser.add_argument("--tiny", action="store_true", help="the tiny size (seconds; written only to --out)")
    parser.add_argument("--out", type=Path, default=None, help=f"results file (default {OUT}; --tiny: none)")
    args = parser.parse_args()
    size: Size = "tiny" if args.tiny else "full"
    out = args.out if args.out is not None else (None if args.tiny else OUT)
    data: dict[str, Any] = json.loads(out.read_text()) if (out is not None and out.exists()) else {}
    if not args.print:
        if data.get("size", "full") != size:
            data = {}  # never mix the sizes in one file
        data = measure(size, args.only, data)
        if out is not None:
            out.write_text(json.dumps(data, indent=1) + "\n")
    print_tables(data)


if __name__ == "__main__":
    main()
