"""Figures of the time-domain FRF runs: FRF magnitude and phase per mode and amplitude
against the linear FRF, and the backbones (matplotlib, Agg).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from comparisons.output.figures import save_figure  # noqa: E402



def annotate_reference_lines(ax: "plt.Axes", values_hz: Iterable[float], label: str, color: str = "0.4") -> None:
    """Vertical dashed lines at reference frequencies (e.g. the study's)."""
    for k, f in enumerate(values_hz):
        ax.axvline(f, color=color, ls=":", lw=1.0, label=label if k == 0 else None)


def plot_frf_run(run: "Any", path: str | Path, linear: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
                 colours: "dict[tuple[int, float], str] | None" = None) -> Path:
    """FRF magnitude and phase near each analysed mode, per amplitude (up: solid, down: dashed).

    Each mode's legend sits under its phase panel, outside the data.

    ``linear`` maps a mode number to (frequency_hz, receptance) of the linear model
    with the same damping, drawn as a dotted black reference.  ``colours`` maps
    (mode, amplitude [N]) to a colour, so that a report draws each force in the same
    colour in every figure (default: the run's own order).
    """
    plans = list(run.plans)
    fig, axes = plt.subplots(2, len(plans), figsize=(5.6 * len(plans), 7.0), sharex="col", squeeze=False)
    for col, plan in enumerate(plans):
        ax_m, ax_p = axes[0, col], axes[1, col]
        jobs = sorted((j for j in run.jobs if j.mode == plan.mode), key=lambda j: j.amplitude_n)
        for k, job in enumerate(jobs):
            colour = (colours or {}).get((plan.mode, job.amplitude_n), f"C{k}")
            for sweep in job.sweeps:
                if sweep.frf is None:
                    continue
                f, h = sweep.frf.frequency_hz, sweep.frf.response_per_force
                style = "-" if sweep.direction == "up" else "--"
                label = f"{job.amplitude_n:g} N {sweep.direction}" + (" (contacts opened: FFT ratio, not an FRF)" if sweep.contact_loss else "")
                ax_m.semilogy(f, np.abs(h) * 1e6, style, color=colour, lw=1.1, label=label)
                ax_p.plot(f, np.degrees(np.unwrap(np.angle(h))), style, color=colour, lw=1.1)
        if linear and plan.mode in linear:
            f, h = linear[plan.mode]
            ax_m.semilogy(f, np.abs(h) * 1e6, ":", color="k", lw=1.4, label="linear model")
            ax_p.plot(f, np.degrees(np.unwrap(np.angle(h))), ":", color="k", lw=1.4)
        ax_m.set_title(f"f{plan.mode} ({plan.label}), {plan.channel} response (linear {plan.linear_hz:.1f} Hz)", fontsize=9)
        ax_m.set_ylabel("|H| [µm/N]")
        ax_p.set_ylabel("phase [deg]")
        ax_p.set_xlabel("frequency [Hz]")
        for ax in (ax_m, ax_p):
            ax.grid(alpha=0.3)
            ax.axvline(plan.linear_hz, color="0.6", lw=0.8, ls="-.")
        handles, labels = ax_m.get_legend_handles_labels()
        ax_p.legend(handles, labels, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    fig.suptitle(f"Nonlinear FRFs (FFT ratio of the sweep records, per unit force), preset {run.spec.preset}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_backbones(run: "Any", path: str | Path, hbm: "Any | None" = None) -> Path:
    """Peak frequency against the response amplitude (the backbone) for each analysed mode.

    Up- and down-sweep envelope peaks are shown separately; a finite sweep rate
    moves them in opposite directions, so their mean (black) is the backbone
    estimate -- except where the up and down sweeps jumped onto different branches,
    whose mean lies on neither (not averaged, said in the legend).  Crosses mark
    sweeps in which a thread contact opened.
    """
    plans = list(run.plans)
    fig, axes = plt.subplots(1, len(plans), figsize=(5.4 * len(plans), 5.2), squeeze=False)
    for col, plan in enumerate(plans):
        ax = axes[0, col]
        mine = [s for s in run.sweeps(plan.mode) if s.peak_frequency_hz is not None]
        for direction, marker, color in (("up", "^", "C0"), ("down", "v", "C1")):
            pts = sorted((s for s in mine if s.direction == direction), key=lambda s: s.amplitude_n)
            if pts:
                ax.plot([s.response_amplitude_um for s in pts], [s.peak_frequency_hz for s in pts],
                        marker, color=color, alpha=0.7, label=f"{direction}-sweep peak")
        jumped = {j["amplitude_n"] for j in run.jumps() if j["mode"] == plan.mode and j["detected"]}
        means = []
        for amplitude in sorted({s.amplitude_n for s in mine}):
            both = [s for s in mine if s.amplitude_n == amplitude]
            if len(both) == 2 and amplitude not in jumped:  # never a point between two branches
                means.append((np.mean([s.response_amplitude_um for s in both]), np.mean([s.peak_frequency_hz for s in both])))
        if means:
            ax.plot(*zip(*means), "D-", color="k", label="sweep backbone (up/down mean)")
        for amplitude in sorted(jumped):
            ax.plot([], [], " ", label=f"{amplitude:g} N: jump (up, down not averaged)")
        for s in mine:
            if s.contact_loss:
                ax.plot(s.response_amplitude_um, s.peak_frequency_hz, "x", color="C3", ms=10, mew=2)
        if hbm is not None:
            for bb in hbm.backbones:
                if bb.mode == plan.mode and bb.frequency_hz.size:
                    ax.plot(1e6 * bb.backbone.response_amplitude, bb.frequency_hz, "-", color="C2", lw=1.5,
                            label="HB backbone (NNM)")
        ax.axhline(plan.linear_hz, color="0.4", ls=":", label=f"linear {plan.linear_hz:.1f} Hz")
        ax.plot([], [], "x", color="C3", ms=8, mew=2, label="contact loss")
        ax.set_xlabel(f"response amplitude at the peak ({plan.channel}) [µm]")
        ax.set_ylabel("peak frequency [Hz]")
        ax.set_title(f"f{plan.mode} ({plan.label})", fontsize=9)
        ax.set_xlim(left=0.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.suptitle(f"Backbones (tracking-filter envelope peaks), preset {run.spec.preset}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
