"""Measurements of the harmonic balance (mbs_models.steady_state) quoted in docs/harmonic_balance.md.

    python benchmarks/harmonic_balance.py [--only convergence|time-domain|timing] [--print] [--tiny] [--out FILE]

1. **convergence**: the Hertz oscillator (comparisons/studies/verify.py defaults, 1 % damping) at
   A = 0.03 F0, where the contact opens near the resonance: peak, upper fold and
   contact-loss onset for H = 3 ... 20 and N_t = default ... 1024, both laws, with and
   without the crossing correction, against H = 24, N_t = 4096 (corrected).
2. **time-domain**: first-harmonic amplitude of scipy ``solve_ivp`` runs (60 periods
   from the HB solution) against HB (H = 5 default and H = 12, N_t = 512) at points of
   the stable branches, both laws.
3. **timing**: wall time of one branch of the 1-DOF oscillator and of the synthetic
   R = 20 / n_c = 330 model (:func:`mbs_models.steady_state.examples.synthetic_contact_system`)
   over about 100 points, with and without Hill stability, one BLAS thread.

Writes ``benchmarks/harmonic_balance.json``; about 2-3 minutes on one core.

``--tiny`` (the test suite's size, :func:`measure` ``(size="tiny")``): the same three
sections with H = 5 at the default N_t against a coarser reference (H = 8, N_t = 256),
two points of 12 periods in the time domain, and a synthetic model of R = 5, n_c = 30
(:data:`SIZES`); seconds, written only to ``--out`` (never ``harmonic_balance.json``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.common import Size, benchmark_size, size_keys  # noqa: E402
from mbs_models.steady_state import ContinuationOptions, frequency_response, linear_modes, solve_periodic  # noqa: E402
from mbs_models.steady_state.examples import (  # noqa: E402
    hertz_natural_rad_s,
    hertz_oscillator,
    hertz_preload_deflection_m,
    synthetic_contact_system,
)

K, F0, MASS = 1.0e10, 100.0, 1.0
DELTA0 = hertz_preload_deflection_m(K, F0)
W0 = hertz_natural_rad_s(MASS, K, F0)
LEVEL = 0.03
BAND = (0.8 * W0, 1.05 * W0)
OUT = Path(__file__).with_name("harmonic_balance.json")
#: Per size (``quick`` is ``full``): the convergence reference (H, N_t), its H and N_t;
#: the time-domain points (omega / omega_0) and periods; the synthetic model (R, n_c)
#: and its (H, stability) cases.
SIZES: dict[str, dict[str, Any]] = {
    "full": {"reference": (24, 4096), "harmonics": (3, 5, 8, 12, 20), "samples": (None, 256, 1024),
             "ratios": (0.85, 0.935, 0.95, 0.965, 1.0, 1.03), "periods": 60,
             "synthetic": (20, 330), "cases": ((5, False), (5, True), (8, False))},
    "tiny": {"reference": (8, 256), "harmonics": (5,), "samples": (None,),
             "ratios": (0.85, 1.0), "periods": 12, "synthetic": (5, 30), "cases": ((3, False), (3, True))},
}
SIZES["quick"] = SIZES["full"]


def _summary(branch, seconds):
    folds = sorted(f.omega_rad_s for f in branch.folds)
    return {
        "completed": branch.completed,
        "message": branch.message,
        "points": branch.point_count,
        "seconds": round(seconds, 3),
        "peak_ratio": branch.peak.omega_rad_s / W0,
        "peak_amplitude_over_delta0": branch.peak.response_amplitude / DELTA0,
        "fold_ratios": [f / W0 for f in folds],
        "onset_ratio": None if branch.contact_loss_onset_rad_s is None else branch.contact_loss_onset_rad_s / W0,
        "harmonics": branch.harmonics,
        "time_samples": branch.time_samples,
    }


def convergence(size: Size = "full"):
    sizes = SIZES[size]
    rows = []
    for law in ("viscous", "hunt-crossley"):
        system = hertz_oscillator(law)
        start = time.perf_counter()
        ref = frequency_response(system, LEVEL * F0, BAND, *sizes["reference"], stability=False)
        reference = _summary(ref, time.perf_counter() - start)
        for harmonics in sizes["harmonics"]:
            for samples in sizes["samples"]:
                for corrected in ((True, False) if law == "viscous" else (True,)):
                    start = time.perf_counter()
                    b = frequency_response(system, LEVEL * F0, BAND, harmonics, samples, stability=False,
                                           crossing_correction=corrected)
                    row = _summary(b, time.perf_counter() - start)
                    row.update(law=law, crossing_correction=corrected)
                    row["peak_amplitude_error"] = row["peak_amplitude_over_delta0"] / reference["peak_amplitude_over_delta0"] - 1
                    row["peak_frequency_error"] = row["peak_ratio"] / reference["peak_ratio"] - 1
                    upper = min(reference["fold_ratios"])
                    row["upper_fold_error"] = (min(row["fold_ratios"], key=lambda f: abs(f - upper)) / upper - 1
                                               if row["fold_ratios"] else None)
                    row["fold_count"] = len(row["fold_ratios"])
                    rows.append(row)
        rows.append({"law": law, "reference": reference})
    return rows


def _time_domain_amplitude(law, omega, coefficients, harmonics, periods=60):
    c = 2 * 0.01 * MASS * W0
    alpha = c / F0
    q = coefficients.reshape(2 * harmonics + 1)
    orders = np.arange(1, harmonics + 1)
    x0 = q[0] + q[1::2].sum()
    v0 = omega * (orders * q[2::2]).sum()

    def rhs(t, y):
        x, v = y
        delta = DELTA0 + x
        f = 0.0
        if delta > 0.0:
            elastic = K * delta**1.5
            f = max(elastic + c * v, 0.0) if law == "viscous" else max(elastic * (1 + alpha * v), 0.0)
        return [v, (F0 + LEVEL * F0 * math.cos(omega * t) - f) / MASS]

    period = 2 * math.pi / omega
    sol = solve_ivp(rhs, (0, periods * period), [x0, v0], method="RK45", rtol=1e-9, atol=1e-7 * DELTA0,
                    max_step=period / 128, dense_output=True)
    t = (periods - 1) * period + np.linspace(0, period, 1025)[:-1]
    x = sol.sol(t)[0]
    return math.hypot(2 * np.mean(x * np.cos(omega * t)), 2 * np.mean(x * np.sin(omega * t)))


def time_domain(size: Size = "full"):
    sizes = SIZES[size]
    rows = []
    for law in ("viscous", "hunt-crossley"):
        system = hertz_oscillator(law)
        branch = frequency_response(system, LEVEL * F0, BAND, 5)
        for ratio in sizes["ratios"]:
            omega = ratio * W0
            for i in range(branch.point_count - 1):
                a, b = branch.omega_rad_s[i], branch.omega_rad_s[i + 1]
                if (a - omega) * (b - omega) > 0 or not (branch.stable[i] and branch.stable[i + 1]):
                    continue
                w = (omega - a) / (b - a)
                guess = (1 - w) * branch.coefficients[i] + w * branch.coefficients[i + 1]
                hb5 = solve_periodic(system, omega, LEVEL * F0, 5, guess=guess)
                guess12 = np.zeros(25)
                guess12[:11] = hb5.coefficients
                hb12 = solve_periodic(system, omega, LEVEL * F0, 12, 512, guess=guess12)
                start = time.perf_counter()
                simulated = _time_domain_amplitude(law, omega, hb12.coefficients, 12, sizes["periods"])
                rows.append({
                    "law": law, "omega_ratio": ratio, "open": hb5.open_fraction > 0,
                    "hb_h5_over_delta0": hb5.response_amplitude / DELTA0,
                    "hb_h12_over_delta0": hb12.response_amplitude / DELTA0,
                    "time_domain_over_delta0": simulated / DELTA0,
                    "error_h5": hb5.response_amplitude / simulated - 1,
                    "error_h12": hb12.response_amplitude / simulated - 1,
                    "ivp_seconds": round(time.perf_counter() - start, 2),
                })
    return rows


def timing(size: Size = "full"):
    sizes = SIZES[size]
    rows = []
    for law in ("viscous", "hunt-crossley"):
        system = hertz_oscillator(law)
        for stability in (False, True):
            start = time.perf_counter()
            b = frequency_response(system, LEVEL * F0, BAND, 5, stability=stability)
            rows.append({"case": "hertz-oscillator", "law": law, "R": 1, "n_c": 1, "harmonics": 5,
                         "time_samples": b.time_samples, "stability": stability, "points": b.point_count,
                         "completed": b.completed, "seconds": round(time.perf_counter() - start, 3)})
    reduction, contacts = sizes["synthetic"]
    for law in ("viscous", "hunt-crossley"):
        system = synthetic_contact_system(reduction, contacts, seed=0, law=law)
        omega, _ = linear_modes(system)
        band = (0.9 * omega[0], 1.1 * omega[0])
        for harmonics, stability in sizes["cases"]:
            options = ContinuationOptions(max_step=0.05)
            start = time.perf_counter()
            b = frequency_response(system, 300.0, band, harmonics, stability=stability, options=options)
            rows.append({"case": "synthetic", "law": law, "R": reduction, "n_c": contacts, "harmonics": harmonics,
                         "time_samples": b.time_samples, "stability": stability, "points": b.point_count,
                         "completed": b.completed, "message": b.message, "max_open_fraction": float(b.open_fraction.max()),
                         "folds": len(b.folds), "newton_iterations_total": int(b.newton_iterations.sum()),
                         "seconds": round(time.perf_counter() - start, 2)})
    return rows


SECTIONS = {"convergence": convergence, "time-domain": time_domain, "timing": timing}


def measure(size: Size | bool = "full", only: str | None = None, results: dict[str, Any] | None = None) -> dict[str, Any]:
    """The sections (or the section ``only``) at ``size``; ``results``: earlier ones it updates."""
    size = benchmark_size(size)
    results = {} if results is None else results
    with threadpool_limits(1):
        for name, run in SECTIONS.items():
            if only and name != only:
                continue
            start = time.perf_counter()
            results[name] = run(size)
            print(f"{name}: {time.perf_counter() - start:.1f} s", flush=True)
    results.update(size_keys(size))
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(SECTIONS))
    parser.add_argument("--print", action="store_true", help="print the JSON")
    parser.add_argument("--tiny", action="store_true", help="the tiny size (about a second; written only to --out)")
    parser.add_argument("--out", type=Path, default=None, help=f"results file (default {OUT}; --tiny: none)")
    args = parser.parse_args()
    size: Size = "tiny" if args.tiny else "full"
    out = args.out if args.out is not None else (None if args.tiny else OUT)
    results = json.loads(out.read_text()) if (out is not None and out.exists()) else {}
    if results.get("size", "full") != size:
        results = {}  # never mix the sizes in one file
    results = measure(size, args.only, results)
    if out is not None:
        out.write_text(json.dumps(results, indent=1, default=float) + "\n")
    if args.print:
        print(json.dumps(results, indent=1, default=float))


if __name__ == "__main__":
    main()
