"""The figure of friction's amplitude-dependent damping (``prsa hbm --friction-coefficient MU --out DIR``:
``friction.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_friction"]


def plot_friction(result: Any, path: Path) -> None:
    """Per analysed mode: the first-harmonic response of every force's branch against frequency
    (with the stuck and frictionless linear frequencies marked), and the friction's equivalent
    damping ratio against the response amplitude along each branch (the peak marked)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plans = result.plans
    fig, axes = plt.subplots(len(plans), 2, figsize=(11, 3.6 * len(plans)), squeeze=False)
    for row, plan in zip(axes, plans):
        left, right = row
        facts = (result.friction or {}).get(str(plan.mode), {})
        for k, hb in enumerate(result.branches_of(plan.mode)):
            color = f"C{k}"
            f, a = hb.frequency_hz, 1e6 * hb.response_amplitude_m
            left.plot(f, a, color=color, lw=1.5, label=f"{hb.amplitude_n:g} N")
            if hb.friction is not None and f.size:
                zeta = np.clip(hb.friction.damping_ratio, 0.0, None)
                order = np.argsort(a)
                right.plot(a[order], zeta[order], ".", color=color, ms=4, label=f"{hb.amplitude_n:g} N along the branch")
                peak = hb.branch.peak
                if peak is not None:
                    i = int(np.argmin(np.abs(f - peak.frequency_hz)))
                    right.plot(a[i], zeta[i], "o", color=color, mfc="none", ms=9)
        left.axvline(plan.linear_hz, color="0.5", ls=":", lw=1, label=f"frictionless {plan.linear_hz:.1f} Hz")
        if facts.get("stuck_linear_hz"):
            left.axvline(facts["stuck_linear_hz"], color="0.2", ls="--", lw=1,
                         label=f"every contact stuck {facts['stuck_linear_hz']:.1f} Hz")
        left.set_yscale("log")
        left.set_xlabel("frequency [Hz]")
        left.set_ylabel("first-harmonic response [µm]")
        left.set_title(f"f{plan.mode} ({plan.label}) with friction: HB branches")
        left.legend(fontsize=7)
        right.set_xscale("log")
        right.set_xlabel("first-harmonic response [µm]")
        right.set_ylabel("friction's equivalent damping ratio ζ_f [-]")
        right.set_title("amplitude-dependent damping (○: at the peak)")
        right.grid(True, which="both", alpha=0.3)
        right.legend(fontsize=7)
    law = result.spec.friction_law
    fig.suptitle(f"friction at the thread contacts: μ = {result.spec.friction_coefficient:g}, {law}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
