"""Figure of the quasi-periodic response past a Neimark–Sacker point
(:mod:`comparisons.hbm.quasiperiodic`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from comparisons.output.figures import plt, save_figure

#: Unstable HB points: the colour :mod:`comparisons.hbm.plots` gives them.
_UNSTABLE_COLOUR = "#ff00ff"


def plot_quasiperiodic(hbm: Any, quasiperiodic: Any, path: str | Path) -> Path:
    """Per branch with computed points, over its Neimark–Sacker-unstable range (±25 %
    of it beside): top, the periodic HB first-harmonic amplitude (stable solid,
    unstable dashed in the unstable colour) and the time domain's envelope of the
    demodulated first harmonic (a bar from min to max, the HB amplitude it started from
    ○); bottom, the lateral amplitude ``sqrt(x^2 + y^2)`` of the time domain, RMS and max
    (µm; the periodic branch has none)."""
    keys = sorted({(p.mode, p.amplitude_n) for p in quasiperiodic.points})
    fig, axes = plt.subplots(2, max(len(keys), 1), figsize=(6.4 * max(len(keys), 1), 6.4), squeeze=False, sharex="col")
    for col, (mode, amplitude) in enumerate(keys):
        top, bottom = axes[0, col], axes[1, col]
        points = sorted((p for p in quasiperiodic.points if (p.mode, p.amplitude_n) == (mode, amplitude)),
                        key=lambda p: p.frequency_hz)
        interval = [(lo, hi) for m, a, lo, hi in quasiperiodic.intervals_hz if (m, a) == (mode, amplitude)]
        lo, hi = interval[0] if interval else (points[0].frequency_hz, points[-1].frequency_hz)
        margin = 0.25 * max(hi - lo, 1.0)
        for hb in hbm.branches_of(mode):
            if hb.amplitude_n != amplitude:
                continue
            f, a, stable = hb.frequency_hz, 1e6 * hb.response_amplitude_m, hb.branch.stable
            shown = (f >= lo - margin) & (f <= hi + margin)
            for k in range(f.size - 1):
                if shown[k] or shown[k + 1]:
                    both = bool(stable[k] and stable[k + 1])
                    top.plot(f[k : k + 2], a[k : k + 2], color="C0" if both else _UNSTABLE_COLOUR,
                             linestyle="-" if both else (0, (5, 3)), linewidth=1.5)
        top.plot([], [], color="C0", label="periodic HB, stable")
        top.plot([], [], color=_UNSTABLE_COLOUR, linestyle=(0, (5, 3)), label="periodic HB, unstable")
        done = [p for p in points if p.envelope is not None]
        f = np.array([p.frequency_hz for p in done])
        if done:
            low = np.array([1e6 * p.envelope.first_harmonic_min_m for p in done])
            high = np.array([1e6 * p.envelope.first_harmonic_max_m for p in done])
            top.vlines(f, low, high, color="k", linewidth=3, label="time domain: envelope of the first harmonic")
            top.plot(f, [1e6 * p.hb_amplitude_m for p in done], "o", mfc="none", color="k", label="its HB start")
            bottom.plot(f, [1e6 * p.envelope.lateral_rms_m for p in done], "s-", color="C2", label="lateral RMS")
            bottom.plot(f, [1e6 * p.envelope.lateral_max_m for p in done], "^--", color="C3", label="lateral max")
        bottom.axvspan(lo, hi, color=_UNSTABLE_COLOUR, alpha=0.08, label="HB Neimark–Sacker-unstable points")
        top.axvspan(lo, hi, color=_UNSTABLE_COLOUR, alpha=0.08)
        top.set_title(f"f{mode}, {amplitude:g} N: past the Neimark–Sacker point")
        top.set_ylabel("first-harmonic amplitude [µm]")
        bottom.set_ylabel("lateral amplitude [µm]")
        bottom.set_xlabel("excitation frequency [Hz]")
        bottom.set_xlim(lo - margin, hi + margin)
        bottom.set_ylim(bottom=0.0)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right", framealpha=0.8)
    fig.tight_layout()
    return save_figure(fig, path)
