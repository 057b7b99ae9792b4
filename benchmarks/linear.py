"""Benchmark of the linear FE model: eigen-solve and parameter-study wall times.

Targets (issue "Linear finite-element eigen-model"): one 490-DOF eigen-solve well
under 50 ms; both parameter studies together under 2 s.

    python benchmarks/linear.py [--json] [--quick | --tiny]

Sizes: the model and the studies are the same at every size (they take about a
second); only the repetitions of the eigen-solve change (:data:`REPEATS`).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

from benchmarks.common import Size  # noqa: E402
from comparisons.studies.parameter_study import parameter_study  # noqa: E402
from mbs_models import PRSADesign  # noqa: E402
from mbs_models.linear import build_linear_model, solve_modes  # noqa: E402
from mbs_models.presets import get_preset  # noqa: E402

#: Repetitions of the eigen-solve per size.
REPEATS: dict[Size, int] = {"full": 20, "quick": 5, "tiny": 2}


def measure(repeats: int = REPEATS["full"]) -> dict[str, float]:
    design = PRSADesign()
    options = get_preset("study").options
    model = build_linear_model(design, options)
    solve_modes(model, 12)  # warm-up (imports, caches)
    solve, build = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        m = build_linear_model(design, options)
        t1 = time.perf_counter()
        solve_modes(m, 12)
        t2 = time.perf_counter()
        build.append(t1 - t0)
        solve.append(t2 - t1)
    t0 = time.perf_counter()
    parameter_study("contact-angle", "study-calibrated")
    parameter_study("roller-radius", "study-calibrated")
    studies = time.perf_counter() - t0
    return {
        "dof": model.dof_count,
        "eigen_solve_ms_median": 1e3 * statistics.median(solve),
        "eigen_solve_ms_max": 1e3 * max(solve),
        "assembly_ms_median": 1e3 * statistics.median(build),
        "both_studies_s": studies,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    sizes = parser.add_mutually_exclusive_group()
    sizes.add_argument("--quick", action="store_true", help=f"{REPEATS['quick']} repetitions")
    sizes.add_argument("--tiny", action="store_true", help=f"{REPEATS['tiny']} repetitions (the test suite's size)")
    args = parser.parse_args()
    result = measure(REPEATS["tiny" if args.tiny else "quick" if args.quick else "full"])
    if args.json:
        print(json.dumps(result))
    else:
        print(f"linear model: {result['dof']} DOF")
        print(f"  eigen-solve (12 modes): median {result['eigen_solve_ms_median']:.1f} ms, max {result['eigen_solve_ms_max']:.1f} ms (target < 50 ms)")
        print(f"  assembly: median {result['assembly_ms_median']:.1f} ms")
        print(f"  both parameter studies (12 designs): {result['both_studies_s']:.2f} s (target < 2 s)")


if __name__ == "__main__":
    main()
