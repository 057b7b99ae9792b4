"""Convergence of the harmonic balance on the PRSA in H, R and N_t (the defaults of ``prsa hbm``).

    python benchmarks/hbm_convergence.py [--quick | --tiny] [--out FILE]

For each analysed mode at its highest default amplitude (where the nonlinearity
acts) and at the middle one: the peak frequency and amplitude and the fold
frequencies against the number of harmonics H (R = default), the number of normal
modes R of the reduction (H = default) and the time sampling N_t.  Writes
``benchmarks/hbm_convergence.json`` and prints Markdown tables (docs/harmonic_balance.md).

Sizes (:data:`SIZES`): ``--quick`` the highest amplitude of each mode and fewer H and R;
``--tiny`` (the test suite's size, :func:`measure` ``(size="tiny")``) f1 of
:data:`benchmarks.common.TINY_DESIGN` at its highest amplitude, two values of H, R and
N_t each around H = 3, R = 4; seconds, written only to ``--out`` (never ``hbm_convergence.json``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import threadpoolctl  # noqa: E402

from benchmarks.common import Size, benchmark_size, size_design, size_keys  # noqa: E402
from comparisons.hbm.solve import DEFAULT_HARMONICS, DEFAULT_REDUCTION, HBMSpec, run_hbm  # noqa: E402
from comparisons.frf.spec import plan_run  # noqa: E402

OUT = Path(__file__).resolve().parent / "hbm_convergence.json"
#: Per size: analysed modes, amplitudes of each (``"upper"``: all but the smallest,
#: ``"highest"``), the H, R and N_t of the three tables, and the H and R each table
#: keeps fixed (``base``: the defaults of ``prsa hbm`` but at ``tiny``).
SIZES: dict[str, dict[str, Any]] = {
    "full": {"modes": (1, 2), "amplitudes": "upper", "harmonics": (3, 5, 10, 20),
             "reductions": (4, 6, 10, 16, 24, 40), "samples": (None, 256, 1024), "base": {}},
    "quick": {"modes": (1, 2), "amplitudes": "highest", "harmonics": (3, 5, 10), "reductions": (4, 10, 24),
              "samples": (None, 256, 1024), "base": {}},
    "tiny": {"modes": (1,), "amplitudes": "highest", "harmonics": (3, 4), "reductions": (4, 6), "samples": (None, 16),
             "base": {"harmonics": 3, "reduction": 4}},
}


def _row(result, mode: int, amplitude: float) -> dict:
    (branch,) = [b for b in result.branches if b.mode == mode and b.amplitude_n == amplitude]
    b = branch.branch
    return {
        "peak_hz": None if b.peak is None else b.peak.frequency_hz,
        "peak_um": None if b.peak is None else 1e6 * b.peak.response_amplitude,
        "folds_hz": [e.frequency_hz for e in b.folds],
        "onset_hz": branch.contact_loss_onset_hz,
        "completed": bool(b.completed),
        "points": int(b.omega_rad_s.size),
        "wall_s": branch.wall_s,
    }


def measure(size: Size | bool = "full") -> dict[str, Any]:
    """The three tables at ``size`` (what ``hbm_convergence.json`` holds)."""
    size = benchmark_size(size)
    sizes = SIZES[size]
    design = size_design(size)
    plans, _ = plan_run(design, HBMSpec(modes=max(sizes["modes"])).frf_spec())
    cases = [(p.mode, a) for p in plans if p.mode in sizes["modes"]
             for a in (p.amplitudes_n[1:] if sizes["amplitudes"] == "upper" else p.amplitudes_n[-1:])]
    harmonics, reductions, samples = sizes["harmonics"], sizes["reductions"], sizes["samples"]
    table: dict[str, Any] = {"harmonics": [], "reduction": [], "time_samples": []}
    with threadpoolctl.threadpool_limits(1):
        for mode, amplitude in cases:
            spec = HBMSpec(modes=mode, amplitudes_n=(amplitude,), backbones=False, **sizes["base"])
            for h in harmonics:
                r = run_hbm(design, replace(spec, harmonics=h))
                table["harmonics"].append({"mode": mode, "amplitude_n": amplitude, "harmonics": h, **_row(r, mode, amplitude)})
                print("H", mode, amplitude, h, table["harmonics"][-1], flush=True)
            for m in reductions:
                r = run_hbm(design, replace(spec, reduction=m))
                table["reduction"].append({"mode": mode, "amplitude_n": amplitude, "reduction": m, **_row(r, mode, amplitude)})
                print("R", mode, amplitude, m, table["reduction"][-1], flush=True)
            for n in samples:
                r = run_hbm(design, replace(spec, time_samples=n))
                table["time_samples"].append({"mode": mode, "amplitude_n": amplitude, "time_samples": r.branches[0].branch.time_samples,
                                              **_row(r, mode, amplitude)})
                print("Nt", mode, amplitude, n, table["time_samples"][-1], flush=True)
    table["defaults"] = {"harmonics": DEFAULT_HARMONICS, "reduction": DEFAULT_REDUCTION}
    table.update(size_keys(size))
    table["date"] = time.strftime("%Y-%m-%d")
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sizes = parser.add_mutually_exclusive_group()
    sizes.add_argument("--quick", action="store_true")
    sizes.add_argument("--tiny", action="store_true", help="the tiny size (seconds; written only to --out)")
    parser.add_argument("--out", type=Path, default=None, help=f"results file (default {OUT}; --tiny: none)")
    args = parser.parse_args()
    size: Size = "tiny" if args.tiny else "quick" if args.quick else "full"
    out = args.out if args.out is not None else (None if args.tiny else OUT)
    table = measure(size)
    if out is not None:
        out.write_text(json.dumps(table, indent=1) + "\n")
    print_tables(table)
    print(f"wrote {out}" if out is not None else "tiny size: not written (--out FILE keeps it)")


def print_tables(table: dict[str, Any]) -> None:
    """The Markdown tables of docs/harmonic_balance.md."""
    for key in ("harmonics", "reduction", "time_samples"):
        print(f"\n| mode | F [N] | {key} | peak [Hz] | peak [µm] | folds [Hz] | onset [Hz] | points | s |")
        print("|---|---|---|---|---|---|---|---|---|")
        for row in table[key]:
            folds = ", ".join(f"{f:.2f}" for f in row["folds_hz"]) or "–"
            onset = "–" if row["onset_hz"] is None else f"{row['onset_hz']:.2f}"
            peak = "–" if row["peak_hz"] is None else f"{row['peak_hz']:.3f}"
            amp = "–" if row["peak_um"] is None else f"{row['peak_um']:.3f}"
            done = "" if row["completed"] else " (did not complete)"
            print(f"| f{row['mode']} | {row['amplitude_n']:g} | {row[key]} | {peak}{done} | {amp} | {folds} | "
                  f"{onset} | {row['points']} | {row['wall_s']:.1f} |")


if __name__ == "__main__":
    main()
