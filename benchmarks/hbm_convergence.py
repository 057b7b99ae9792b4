"""Convergence of the harmonic balance on the PRSA in H, R and N_t (the defaults of ``prsa hbm``).

    python benchmarks/hbm_convergence.py [--quick]

For each analysed mode at its highest default amplitude (where the nonlinearity
acts) and at the middle one: the peak frequency and amplitude and the fold
frequencies against the number of harmonics H (R = default), the number of normal
modes R of the reduction (H = default) and the time sampling N_t.  Writes
``benchmarks/hbm_convergence.json`` and prints Markdown tables (docs/harmonic_balance.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import threadpoolctl  # noqa: E402

from comparisons.hbm.solve import DEFAULT_HARMONICS, DEFAULT_REDUCTION, HBMSpec, run_hbm  # noqa: E402
from comparisons.frf.spec import plan_run  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402

OUT = Path(__file__).resolve().parent / "hbm_convergence.json"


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    design = PRSADesign()
    plans, _ = plan_run(design, HBMSpec().frf_spec())
    cases = [(p.mode, a) for p in plans for a in (p.amplitudes_n[1:] if not args.quick else p.amplitudes_n[-1:])]
    harmonics = (3, 5, 10, 20) if not args.quick else (3, 5, 10)
    reductions = (4, 6, 10, 16, 24, 40) if not args.quick else (4, 10, 24)
    samples = (None, 256, 1024)
    table: dict[str, list] = {"harmonics": [], "reduction": [], "time_samples": []}
    with threadpoolctl.threadpool_limits(1):
        for mode, amplitude in cases:
            spec = HBMSpec(modes=mode, amplitudes_n=(amplitude,), backbones=False)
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
    table["quick"] = args.quick
    table["date"] = time.strftime("%Y-%m-%d")
    OUT.write_text(json.dumps(table, indent=1) + "\n")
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
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
