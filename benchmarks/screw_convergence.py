"""Convergence study of the reduced screw: reduction size, zone-load degree, beam element.

    python benchmarks/screw_convergence.py [--only linear|sweeps] [--print]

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

from mbs_models.linear import build_linear_model  # noqa: E402

from mbs_models.contact_loss import contact_approach_maps
from mbs_models.parameters import PRSADesign  # noqa: E402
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


def linear_table() -> dict[str, Any]:
    design = PRSADesign()
    reference = build_linear_model(design, _options("exudyn-linear", None))
    m_ref, k_ref = reference.reduced()
    ref_hz = _elastic_hz(m_ref, k_ref)
    rows = []
    for element in ELEMENTS:
        model = build_linear_model(design, _options(element))
        m, k = model.reduced()
        unreduced_hz = _elastic_hz(m, k)
        screw, nut = contact_approach_maps(model)
        gap = np.vstack([screw, nut])
        z_response = float(model.mesh.thread_z_m[-1])
        loads = [np.array([0.0, 0.0, 1.0]) @ model.point_map(0.0), np.array([1.0, 0.0, 0.0]) @ model.point_map(0.0)]
        exact = [gap[:, model.free] @ np.linalg.solve(k, f[model.free]) for f in loads]
        for degree in DEGREES:
            for modes in MODES:
                started = time.perf_counter()
                reduced = reduce_screw(design, _options(element).with_(screw_modes=modes), (0.0, z_response), degree)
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


def _sweep_task(task: tuple[str, int]) -> dict[str, Any]:
    """300 N axial up and down sweeps of one model (worker process)."""
    from comparisons.frf.spec import FRFRunSpec, plan_run
    from comparisons.frf.jobs import run_job
    from mbs_models.design_files import design_to_toml

    screw, modes, tolerance = task
    design = PRSADesign()
    reference = FRFRunSpec(lumped_contacts=None, rate_factor=RATE_FACTOR, screw="beam", newton_relative_tolerance=1e-6)
    plan = plan_run(design, reference)[0][1]
    amplitude = max(plan.amplitudes_n)
    spec = reference if screw == "beam" else FRFRunSpec(
        screw="reduced", screw_modes=modes, rate_factor=RATE_FACTOR, newton_relative_tolerance=tolerance
    )
    cpu = time.process_time()
    result = run_job(design_to_toml(design), spec, plan, amplitude, None)
    cpu = time.process_time() - cpu
    steps = sum(s["steps"] for s in result["sweeps"])
    return {
        "screw": screw, "screw_modes": modes, "tolerance": tolerance, "amplitude_n": amplitude,
        "cpu_ms_per_step": 1e3 * cpu / steps,
        "sweeps": [{k: s.get(k) for k in ("direction", "response_amplitude_um", "peak_frequency_hz", "contact_loss_onset_hz",
                                         "completed", "steps")} for s in result["sweeps"]],
    }


def sweep_table(workers: int = 2) -> list[dict[str, Any]]:
    tasks = [("beam", 0, 1e-6)] + [("reduced", m, 1e-6) for m in SWEEP_MODES]
    tasks += [("reduced", 9, tolerance) for tolerance in TOLERANCES]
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("linear", "sweeps"))
    parser.add_argument("--print", action="store_true", help="reprint the tables from the JSON file")
    args = parser.parse_args()
    data: dict[str, Any] = json.loads(OUT.read_text()) if OUT.exists() else {}
    if not args.print:
        if args.only in (None, "linear"):
            data["linear"] = linear_table()
        if args.only in (None, "sweeps"):
            data["sweeps"] = sweep_table()
        OUT.write_text(json.dumps(data, indent=1) + "\n")
    print_tables(data)


if __name__ == "__main__":
    main()
