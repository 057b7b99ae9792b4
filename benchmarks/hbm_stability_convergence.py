"""Convergence of the stability boundary (the Neimark-Sacker points) against the reduction size.

    python benchmarks/hbm_stability_convergence.py [--reductions 6,10,16,24,32,48] [--harmonics 8,12] [--out FILE]

The default design's 300 N axial branch (f2, the default ``prsa hbm`` band, H = 5)
loses stability through a complex pair of Floquet multipliers (Neimark-Sacker): it
gains it on the middle branch and loses it again on the upper branch (its end bounds
the largest stable response).  The peaks converge with a few modes
(``benchmarks/hbm_convergence.py``); the stability boundary needs more.  For every
reduction size R (pairs kept whole, :func:`mbs_models.contact_system.reduce_contact_system`)
the whole branch is computed as ``prsa hbm`` does and its located bifurcations
(:mod:`mbs_models.steady_state.bifurcations`) are listed; first, as a reference of what
the cut of a pair does, R = 10 with the 5343 Hz pair cut (the former default, 12
coordinates); last, H = 8 and 12 at R = 10.

Prints a Markdown table (docs/harmonic_balance.md) and writes
``benchmarks/hbm_stability_convergence.json``.  Minutes on a quiet core (the Hill
eigenproblem grows as (22 R)^3).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import threadpoolctl  # noqa: E402

from comparisons.frf.spec import model_options, plan_run  # noqa: E402
from comparisons.hbm.solve import DEFAULT_HARMONICS, HBMSpec, sensor_rows  # noqa: E402
from mbs_models.contact_system import (  # noqa: E402
    ReducedContactSystem,
    contact_system,
    project_contact_system,
    reduce_contact_system,
    tangent_matrices,
)
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402
from mbs_models.reduction import modal_reduction  # noqa: E402
from mbs_models.steady_state import frequency_response  # noqa: E402

OUT = Path(__file__).resolve().parent / "hbm_stability_convergence.json"
AMPLITUDE_N = 300.0
MODE = 2
TOLERANCE = 1e-6  # the stability tolerance of frequency_response (relative to Omega)
DEFAULT_REDUCTIONS = (6, 10, 16, 24, 32, 48)


def _setup() -> tuple[Any, Any, Any]:
    spec = HBMSpec()
    frf_spec = spec.frf_spec()
    design = PRSADesign()
    plans, _ = plan_run(design, frf_spec)
    model = build_linear_model(design, model_options(frf_spec))
    plan = next(p for p in plans if p.mode == MODE)
    b, c = sensor_rows(model, plan, frf_spec.force_z_m)
    return model, plan, contact_system(model, b, c)


def _cut_pair(full: Any, modes: int) -> ReducedContactSystem:
    """The former reduction: exactly ``modes`` modes (a pair may be cut) + 2 static corrections."""
    k_t, c_t = tangent_matrices(full)
    loads = np.stack([full.excitation_shape, full.output_row], axis=1)
    reduction = modal_reduction(full.mass_matrix, k_t, modes, static_loads=loads, damping=c_t)
    return ReducedContactSystem(project_contact_system(full, reduction.basis), reduction, modes)


def _row(name: str, reduced: ReducedContactSystem, band: tuple[float, float], harmonics: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    branch = frequency_response(reduced.system, AMPLITUDE_N, band, harmonics,
                                coordinate_labels=reduced.coordinate_names)
    ns = [b for b in branch.bifurcations if b.type == "neimark-sacker"]
    peak = branch.peak
    return {
        "reduction": name, "harmonics": harmonics, "normal_modes": reduced.reduction.normal_modes,
        "coordinates": reduced.system.coordinate_count, "completed": bool(branch.completed),
        "folds_hz": [b.frequency_hz for b in branch.bifurcations if b.type == "fold"],
        "ns_gained_hz": [b.frequency_hz for b in ns if b.direction == "gains"],
        "ns_lost_hz": [b.frequency_hz for b in ns if b.direction == "loses"],
        "ns_secondary_hz": [b.secondary_frequency_hz for b in ns],
        "ns_motion": [b.critical_motion for b in ns],
        "other": [(b.type, b.frequency_hz) for b in branch.bifurcations if b.type not in ("fold", "neimark-sacker")],
        "stable_peak_hz": None if peak is None else peak.frequency_hz,
        "stable_peak_um": None if peak is None else 1e6 * peak.response_amplitude,
        "wall_s": time.perf_counter() - t0,
    }


def measure(reductions: tuple[int, ...] = DEFAULT_REDUCTIONS, harmonics: tuple[int, ...] = (),
            out_path: Path | None = None) -> dict[str, Any]:
    """Rows: the former cut-pair default, every R at H = 5, then every H of ``harmonics`` at R = 10."""
    model, plan, full = _setup()
    band = (2 * math.pi * plan.low_hz, 2 * math.pi * plan.high_hz)
    out: dict[str, Any] = {"amplitude_n": AMPLITUDE_N, "mode": MODE, "band_hz": [plan.low_hz, plan.high_hz], "rows": []}
    cases: list[tuple[str, ReducedContactSystem, int]] = [("10, 5343 Hz pair cut (former default)", _cut_pair(full, 10),
                                                           DEFAULT_HARMONICS)]
    cases += [(str(r), reduce_contact_system(full, r, model=model), DEFAULT_HARMONICS) for r in reductions]
    cases += [("10", reduce_contact_system(full, 10, model=model), h) for h in harmonics]
    for name, reduced, h in cases:
        row = _row(name, reduced, band, h)
        out["rows"].append(row)
        print(_row_text(row), flush=True)
        if out_path is not None:  # after every row: a long run keeps what it measured
            out_path.write_text(json.dumps(out, indent=1))
    return out


def _row_text(row: dict[str, Any]) -> str:
    def f(values: Any) -> str:
        values = values if isinstance(values, list) else [values]
        return ", ".join("–" if v is None else f"{v:.2f}" for v in values) or "–"

    return (f"| {row['reduction']} | {row['harmonics']} | {row['coordinates']} | {f(row['folds_hz'])} | "
            f"{f(row['ns_gained_hz'])} | {f(row['ns_lost_hz'])} | {f(row['stable_peak_hz'])} | {f(row['stable_peak_um'])} | "
            f"{row['wall_s']:.0f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reductions", default=",".join(str(r) for r in DEFAULT_REDUCTIONS))
    parser.add_argument("--harmonics", default="8,12", help="H values at R = 10 (empty: none)")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    reductions = tuple(int(r) for r in args.reductions.split(",") if r)
    harmonics = tuple(int(h) for h in args.harmonics.split(",") if h)
    print("| R (normal modes asked) | H | coordinates | folds [Hz] | NS gained [Hz] | NS lost [Hz] | stable peak [Hz] | "
          "stable peak [µm] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    with threadpoolctl.threadpool_limits(1):
        result = measure(reductions, harmonics, args.out)
    args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
