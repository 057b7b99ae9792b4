"""Speed of the stiffness chain (issue: a predictive stiffness chain).

* ``three_body_ms``: the three-body share of 75 threads x 11 rollers, solved per roller
  (not lumped) with the closed-form tooth springs in series (target <= 50 ms); the median
  of ``repeats`` solves after one warm-up;
* ``three_body_fe_geometry_ms``: the same with the options that match the linear FE model
  (nut held at its face, nut-side contacts on the line of action, rollers that rock: a
  border of 11 rocking unknowns, eliminated by its Schur complement);
* ``three_body_lumped_ms``, ``chain_ms``: the lumped solve and the whole chain
  (:func:`mbs_models.stiffness_chain.stiffness_chain`, teeth off), for scale;
* ``preset_eigen_solve_s``: build plus eigen-solve of every preset's linear model (16 modes;
  target <= 1 s each), the median of ``repeats``.

``python benchmarks/run.py --only stiffness_chain``; tiny: the tests' reduced design, 2 repeats.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import replace
from typing import Any

TARGET_THREE_BODY_MS = 50.0
TARGET_EIGEN_SOLVE_S = 1.0
REPEATS = {"full": 9, "quick": 3, "tiny": 2}


def _median_s(call: Any, repeats: int) -> float:
    call()  # warm-up (imports, caches)
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def measure(size: Any = "full") -> dict[str, Any]:
    """The ``stiffness_chain`` entry of ``benchmarks/results.json``."""
    from benchmarks.common import benchmark_size, peak_rss_mb, size_design, size_keys
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.load_share import three_body_from_design
    from mbs_models.presets import PRESETS
    from mbs_models.stiffness_chain import stiffness_chain

    size = benchmark_size(size)
    repeats = REPEATS[size]
    design = size_design(size)
    toothed = replace(design, tooth_compliance="closed-form")
    three_body = _median_s(lambda: three_body_from_design(toothed, 5000.0, lumped=False), repeats)
    fe_geometry = _median_s(lambda: three_body_from_design(
        toothed, 5000.0, lumped=False, nut_held_at="face", nut_contacts="line-of-action", roller_rocking="free"), repeats)
    lumped = _median_s(lambda: three_body_from_design(design, 5000.0), repeats)
    chain = _median_s(lambda: stiffness_chain(design, 5000.0), repeats)
    eigen = {name: _median_s(lambda p=preset: solve_modes(build_linear_model(design, p.options), 16), repeats)
             for name, preset in PRESETS.items()}
    return {
        "threads": design.threads_per_roller,
        "rollers": design.roller_count,
        "repeats": repeats,
        "three_body_ms": 1e3 * three_body,
        "three_body_fe_geometry_ms": 1e3 * fe_geometry,
        "three_body_lumped_ms": 1e3 * lumped,
        "chain_ms": 1e3 * chain,
        "target_three_body_ms": TARGET_THREE_BODY_MS,
        "preset_eigen_solve_s": eigen,
        "slowest_preset_eigen_solve_s": max(eigen.values()),
        "target_eigen_solve_s": TARGET_EIGEN_SOLVE_S,
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }
