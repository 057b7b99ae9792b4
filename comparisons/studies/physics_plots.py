"""Figures of the thread physics: the phased contact layout and the elastic load share.

``python -m comparisons.studies.physics_plots DIR`` writes ``phasing.png`` and
``thread_loads.png`` (the figures of docs/model.md and docs/contact.md).
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from contact_laws import LinearThreadLaw, continuous_layer_loads_n, thread_load_distribution  # noqa: E402
from mbs_models.parameters import PRSADesign

from comparisons.output.figures import save_figure  # noqa: E402


def plot_phasing(design: PRSADesign, path: str | Path, threads_shown: int = 4) -> Path:
    """Unrolled screw surface (azimuth against axial position) near the zone's low
    end: the 5-start screw flank lines ``z = z0 + N_s P theta / 2 pi (mod P)``, and the
    screw-side contacts of each roller with phasing off and helical."""
    off = design.contact_layout("off")
    on = design.contact_layout("helical")
    pitch = design.thread_pitch_m
    z0 = off.thread_positions_m[0]
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    theta = np.linspace(0.0, 2.0 * math.pi, 400)
    for k in range(0, threads_shown + design.screw_starts + 2):
        z = z0 + design.screw_starts * pitch * theta / (2.0 * math.pi) - design.screw_starts * pitch + k * pitch
        ax.plot(np.degrees(theta), (z - z0) / pitch, color="0.8", lw=0.8, zorder=0)
    for layout, marker, label in ((off, "o", "phasing off: every roller at z_j"), (on, "x", "helical: z_j + s_i")):
        keep = layout.thread_index < threads_shown
        th = np.degrees(np.mod(np.arctan2(layout.points_m[keep, 1], layout.points_m[keep, 0]), 2.0 * math.pi))
        ax.scatter(th, (layout.points_m[keep, 2] - z0) / pitch, marker=marker, s=28, label=label)
    for i, angle in enumerate(on.roller_angles_rad):
        ax.annotate(f"{on.screw_shift_m[i] * design.roller_count / pitch:+.0f}", (math.degrees(angle), -0.75),
                    ha="center", fontsize=7, color="C1")
    ax.set_xlabel("azimuth theta [deg] (rollers every 360/11 deg; numbers: shift s_i in P/11)")
    ax.set_ylabel("axial position (z - z_0) / P")
    ax.set_xlim(-8, 368)
    ax.set_ylim(-1.0, threads_shown + 0.2)
    ax.set_title(
        f"Thread phasing: the {design.screw_starts}-start screw flank (grey) reaches roller i at "
        f"s_i = P wrap({design.screw_starts} i / {design.roller_count})",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.2)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_thread_loads(design: PRSADesign, path: str | Path) -> Path:
    """Per-thread normal loads from the loaded end: the elastic share (Hertz threads,
    same-side and opposite-side loading), with the physical and the calibrated
    (kappa = 0.064) thread stiffness, and the continuous-layer closed form of the
    linearised problem."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    j = np.arange(design.threads_per_roller)
    mean = design.thread_normal_preload_n
    q = design.thread_normal_preload_n
    k_t = float(design.thread_meshing().series_tangent_stiffness_n_per_m(q))
    beta, n = design.contact_angle_rad, design.roller_count
    for loading, color in (("same-side", "C0"), ("opposite-side", "C1")):
        d = replace(design, load_share="elastic", loading=loading)
        hertz = d.thread_load_distribution()
        ax.plot(j + 1, hertz.thread_normal_loads_n / mean, "-", color=color,
                label=f"{loading}, Hertz threads (max/mean {hertz.load_ratio_max_to_mean:.2f})")
        closed = continuous_layer_loads_n(d.axial_preload_n, d.threads_per_roller, d.thread_pitch_m, d.screw_axial_stiffness_n,
                                          d.nut_axial_stiffness_n, n * k_t * math.sin(beta) ** 2, loading)  # type: ignore[arg-type]
        ax.plot(j + 1, closed / closed.mean(), ":", color=color, label=f"{loading}, continuous layer (linear)")
        discrete = thread_load_distribution(d.axial_preload_n, d.threads_per_roller, d.thread_pitch_m, d.screw_axial_stiffness_n,
                                            d.nut_axial_stiffness_n, LinearThreadLaw(k_t), beta, n, loading)  # type: ignore[arg-type]
        ax.plot(j[::6] + 1, discrete.share[::6], "o", ms=3, color=color)
        soft = d.thread_load_distribution(stiffness_scale=0.0642056)
        ax.plot(j + 1, soft.share, "--", color=color, lw=0.9,
                label=f"{loading}, threads x 0.064 (max/mean {soft.load_ratio_max_to_mean:.3f})")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("thread position from the loaded end")
    ax.set_ylabel("normal load / mean")
    ax.set_title(f"Elastic load share at {design.axial_preload_n / 1e3:g} kN (dots: discrete linear threads)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)



if __name__ == "__main__":  # pragma: no cover
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures")
    plot_phasing(PRSADesign(), out / "phasing.png")
    plot_thread_loads(PRSADesign(), out / "thread_loads.png")
    print(f"figures written to {out}")
