"""Floquet stability of the default design's friction peaks (elastic Coulomb, mu = 0.1), quoted in
docs/harmonic_balance.md ("Floquet stability with the elastic law").

    python benchmarks/jenkins_stability.py [--out FILE] [--points axial-120,axial-300,swing-6]

Per point: the reduced system of ``prsa hbm --friction-coefficient 0.1`` (the same code path:
:func:`comparisons.hbm.friction.with_friction`, ``friction_reduction``, the friction band),
a frequency-response branch over a narrow band around the peak (``stability=False``, H = 5,
N_t = 64 as ``prsa hbm``), the HB solution re-solved at the located peak, and
:func:`mbs_models.steady_state.jenkins_stability.jenkins_floquet` there: the multipliers on the
HB's own 64 samples, re-marched on 128 ... 512 samples, and on an HB re-solved with N_t =
256; the wall time of one evaluation (one BLAS thread); then every point of the narrow branch
by :func:`with_jenkins_stability`.  About 4 minutes on one core.  Nothing is written unless
``--out`` is given.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from comparisons.frf.spec import model_options, plan_run  # noqa: E402
from comparisons.hbm.backbones import analysed_mode_shape  # noqa: E402
from comparisons.hbm.friction import friction_reduction, stuck_linear_hz, with_friction  # noqa: E402
from comparisons.hbm.solve import HBMSpec, sensor_rows  # noqa: E402
from comparisons.hbm.static_state import (  # noqa: E402
    harmonic_balance_system,
    nonlinear_nominal_design,
)
from mbs_models.contact_system import contact_system  # noqa: E402
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402
from mbs_models.steady_state import (  # noqa: E402
    ContinuationOptions,
    frequency_response,
    solve_periodic,
)
from mbs_models.steady_state.jenkins_stability import (  # noqa: E402
    jenkins_floquet,
    with_jenkins_stability,
)

MU = 0.1
#: name -> (mode, force [N], band [Hz]): narrow bands around the peaks of
#: docs/harmonic_balance.md's friction table (1190.6, 1068.9 and 542.6 Hz).
POINTS: dict[str, tuple[int, float, tuple[float, float]]] = {
    "axial-120": (2, 120.0, (1170.0, 1210.0)),
    "axial-300": (2, 300.0, (1040.0, 1100.0)),
    "swing-6": (1, 6.0, (536.0, 549.0)),
}


def systems() -> dict[int, Any]:
    """The reduced contact systems with friction of the two analysed modes (as ``prsa hbm``)."""
    design = PRSADesign()
    spec = HBMSpec(friction_coefficient=MU)
    frf_spec = spec.frf_spec()
    plans, _ = plan_run(design, frf_spec)
    options = replace(model_options(frf_spec), **dict(spec.model_changes))
    model = build_linear_model(nonlinear_nominal_design(design, options.preload_arrangement, options.roller_axial),
                               options)
    out = {}
    for plan in plans:
        rows = sensor_rows(model, plan, frf_spec.force_z_m)
        nominal = with_friction(contact_system(model, *rows), model, MU, spec.friction_velocity_m_per_s,
                                spec.friction_law, spec.friction_stiffness_ratio)
        full, _ = harmonic_balance_system(design, model, *rows, nominal=nominal)
        reduced = friction_reduction(full, min(spec.reduction, full.coordinate_count), model)
        out[plan.mode] = {"system": reduced.system, "label": plan.label,
                          "stuck_hz": stuck_linear_hz(reduced.system, analysed_mode_shape(reduced, plan.linear_hz))}
    return out


def summary(result: Any) -> dict[str, Any]:
    vibration = result.vibration
    return {
        "max_abs_multiplier": result.max_abs_multiplier,
        "largest": [[float(m.real), float(m.imag)] for m in result.multipliers[:6]],
        "kinetic_share_of_largest": [float(x) for x in result.kinetic_share[:6]],
        "max_abs_vibration": result.max_abs_vibration,
        "largest_vibration": [[float(m.real), float(m.imag)] for m in vibration[:4]],
        "neutral_count": result.neutral_count,
        "slipping_contacts": result.slipping_contacts,
        "stable": result.stable,
        "time_samples": result.time_samples,
        "method": result.method,
    }


def measure(name: str, system: Any) -> dict[str, Any]:
    mode, force, band = POINTS[name]
    t0 = time.perf_counter()
    branch = frequency_response(system, force, (2.0 * math.pi * band[0], 2.0 * math.pi * band[1]), harmonics=5,
                                stability=False, options=ContinuationOptions(initial_step=0.02, max_step=0.5))
    branch_s = time.perf_counter() - t0
    i = int(np.argmax(branch.response_amplitude))
    peak = branch.peak
    solved = solve_periodic(system, peak.omega_rad_s, force, 5, branch.time_samples, guess=branch.coefficients[i])
    q, omega = (solved.coefficients, peak.omega_rad_s) if solved.converged else (branch.coefficients[i],
                                                                                 float(branch.omega_rad_s[i]))
    jenkins_floquet(system, q, omega, 5, branch.time_samples)  # warm
    t1 = time.perf_counter()
    repeats = 3
    for _ in range(repeats):
        own = jenkins_floquet(system, q, omega, 5, branch.time_samples)
    wall = (time.perf_counter() - t1) / repeats
    refined = {n: summary(jenkins_floquet(system, q, omega, 5, n)) for n in (128, 256, 512)}
    fine = solve_periodic(system, omega, force, 5, 256, guess=q)
    fine_result = summary(jenkins_floquet(system, fine.coefficients, omega, 5, 256)) if fine.converged else None
    t2 = time.perf_counter()
    stable_branch = with_jenkins_stability(system, branch)
    branch_stability_s = time.perf_counter() - t2
    largest = np.exp(2.0 * math.pi * stable_branch.max_floquet_real / stable_branch.omega_rad_s)
    return {
        "mode": mode, "force_n": force, "band_hz": list(band),
        "peak_hz": peak.omega_rad_s / (2.0 * math.pi), "peak_um": 1e6 * peak.response_amplitude,
        "peak_resolved": bool(solved.converged),
        "at_hb_samples": summary(own), "wall_s_per_point": wall,
        "re_marched": refined, "hb_at_256_samples": fine_result,
        "branch": {"points": branch.point_count, "solve_s": branch_s, "stability_s": branch_stability_s,
                   "all_stable": bool(np.all(stable_branch.stable)),
                   "max_abs_multiplier_range": [float(largest.min()), float(largest.max())],
                   "stable_peak_hz": stable_branch.peak.omega_rad_s / (2.0 * math.pi),
                   "stable_peak_um": 1e6 * stable_branch.peak.response_amplitude,
                   "stable_peak_detail": stable_branch.peak.detail},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--points", default=",".join(POINTS))
    args = parser.parse_args(argv)
    names = [n for n in args.points.split(",") if n]
    with threadpool_limits(1):
        built = systems()
        results = {}
        for name in names:
            results[name] = measure(name, built[POINTS[name][0]]["system"])
            print(name, json.dumps(results[name], indent=1))
    if args.out is not None:
        args.out.write_text(json.dumps({"mu": MU, "points": results}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
