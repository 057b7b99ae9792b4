"""Figures of the harmonic balance: branches per amplitude, backbones, and the time-domain check."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from comparisons.output.figures import save_figure

from comparisons.studies.plots import plt


def _segments(x: np.ndarray, y: np.ndarray, stable: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """Consecutive runs of equal stability (a point shared at each change, so lines join)."""
    out = []
    start = 0
    for i in range(1, x.size + 1):
        if i == x.size or stable[i] != stable[start]:
            stop = min(i + 1, x.size)
            out.append((x[start:stop], y[start:stop], bool(stable[start])))
            start = i
    return out


_UNSTABLE = (0, (5, 3))
#: Unstable branch parts: one colour that no other curve of the figure has (the
#: branches take C0, C1, ... and their sweep envelopes the same; the backbone is black).
UNSTABLE_COLOUR = "#ff00ff"
#: Markers of the located bifurcations other than folds (x).
_BIFURCATION_MARKERS = {"neimark-sacker": "D", "period-doubling": "s", "branch-point": "P"}
_SWEEP_UP = (0, (1, 1.5))
_SWEEP_DOWN = (0, (6, 2, 1, 2))


def branch_colours(result: Any) -> dict[tuple[int, float], str]:
    """The colour of every (mode, amplitude [N]) in :func:`plot_hbm` (for the other figures)."""
    return {(hb.mode, hb.amplitude_n): f"C{k}" for plan in result.plans for k, hb in enumerate(result.branches_of(plan.mode))}


def plot_hbm(result: Any, path: str | Path, check: Any | None = None, frf_run: Any | None = None) -> Path:
    """Per analysed mode: the HB branches of every amplitude (stable solid in the
    amplitude's colour, unstable dashed in :data:`UNSTABLE_COLOUR`, folds ×,
    Neimark-Sacker points ◇, period doublings □, branch points +; the frequency
    intervals where a contact opens on a stable state as bars along the bottom), the
    backbone (black), and where given the time-domain steady states of the check (○
    started on a stable point, □ started on an unstable one) and the sweep envelopes of a
    time-domain FRF run (thin and pale: up dotted, down dash-dotted)."""
    plans = list(result.plans)
    fig, axes = plt.subplots(1, len(plans), figsize=(6.4 * len(plans), 6.0), squeeze=False)
    for col, plan in enumerate(plans):
        ax = axes[0, col]
        colours = branch_colours(result)
        kinds: set[str] = set()
        any_open = False
        for k, hb in enumerate(result.branches_of(plan.mode)):
            color = colours[(hb.mode, hb.amplitude_n)]
            f, a = hb.frequency_hz, 1e6 * hb.response_amplitude_m
            known = hb.branch.stability_computed  # not computed (friction): drawn solid, as not known unstable
            for xs, ys, stable in _segments(f, a, hb.branch.stable if known else np.ones(f.size, dtype=bool)):
                ax.plot(xs, ys, ls="-" if stable else _UNSTABLE, color=color if stable else UNSTABLE_COLOUR, lw=1.6)
            ax.plot([], [], "-", color=color, label=f"{hb.amplitude_n:g} N")
            for fold in hb.branch.folds:
                ax.plot(fold.frequency_hz, 1e6 * fold.response_amplitude, "x", color=color, ms=9, mew=2)
            for event in hb.branch.bifurcations:
                if event.type in _BIFURCATION_MARKERS:
                    kinds.add(event.type)
                    ax.plot(event.frequency_hz, 1e6 * event.response_amplitude, _BIFURCATION_MARKERS[event.type],
                            mfc="none", mec=color, ms=8, mew=1.6)
            for lo, hi in hb.contact_open_intervals_hz:
                any_open = True
                ax.plot([lo, hi], [0.03 + 0.025 * k] * 2, "-", color=color, lw=4, solid_capstyle="butt",
                        transform=ax.get_xaxis_transform())
            if frf_run is not None:
                for sweep in frf_run.sweeps(plan.mode):
                    if sweep.amplitude_n == hb.amplitude_n and sweep.envelope is not None:
                        env = sweep.envelope
                        lo, hi = sweep.band_hz
                        inner = (env.frequency_hz > lo + 0.03 * (hi - lo)) & (env.frequency_hz < hi - 0.03 * (hi - lo))
                        style = _SWEEP_UP if sweep.direction == "up" else _SWEEP_DOWN  # (the force tapers at the band ends)
                        ax.plot(env.frequency_hz[inner], 1e6 * env.amplitude[inner], ls=style, color=color, lw=0.8, alpha=0.6)
        for bb in result.backbones:
            if bb.mode == plan.mode and bb.frequency_hz.size:
                ax.plot(bb.frequency_hz, 1e6 * bb.backbone.response_amplitude, "-", color="k", lw=1.1, label="backbone")
        if check is not None:
            for point in check.points_of(plan.mode):
                marker = "o" if point.started_stable else "s"
                ax.plot(point.frequency_hz, 1e6 * point.time_domain_amplitude_m, marker, mfc="none", mec="k", ms=7)
            ax.plot([], [], "o", mfc="none", mec="k", label="Exudyn, started stable")
            if any(not p.started_stable for p in check.points_of(plan.mode)):
                ax.plot([], [], "s", mfc="none", mec="k", label="Exudyn, started unstable")
        ax.plot([], [], ls=_UNSTABLE, color=UNSTABLE_COLOUR, lw=1.6, label="unstable (Hill)")
        ax.plot([], [], "x", color="0.4", mew=2, label="fold")
        for kind in sorted(kinds):
            ax.plot([], [], _BIFURCATION_MARKERS[kind], mfc="none", mec="0.4", mew=1.6, label=kind)
        if any_open:
            ax.plot([], [], "-", color="0.4", lw=4, label="contact open (stable states)")
        if frf_run is not None:
            ax.plot([], [], ls=_SWEEP_UP, color="0.4", lw=0.8, label="sweep envelope up")
            ax.plot([], [], ls=_SWEEP_DOWN, color="0.4", lw=0.8, label="sweep envelope down")
        ax.axvline(plan.linear_hz, color="0.6", lw=0.8, ls="-.")
        ax.set_yscale("log")
        bands = [hb.branch.band_rad_s for hb in result.branches_of(plan.mode)]  # friction widens them
        ax.set_xlim(min([plan.low_hz] + [b[0] / (2.0 * np.pi) for b in bands]),
                    max([plan.high_hz] + [b[1] / (2.0 * np.pi) for b in bands]))
        ax.set_xlabel("excitation frequency [Hz]")
        ax.set_ylabel(f"first-harmonic response, {plan.channel} [µm]")
        ax.set_title(f"f{plan.mode} ({plan.label}): linear {plan.linear_hz:.1f} Hz", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, frameon=False)
    fig.suptitle(f"Harmonic balance (H = {result.spec.harmonics}, {result.coordinates} coordinates), preset {result.spec.preset}",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_check_errors(check: Any, path: str | Path) -> Path:
    """Relative difference of the Exudyn steady states started on stable HB points from
    that branch; the unstable starts (which must leave) are counted in the title and
    drawn in the branch figure, where their end state can be read."""
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    for k, mode in enumerate(sorted({p.mode for p in check.points})):
        pts = [p for p in check.points_of(mode) if p.started_stable and p.rel_error is not None]
        ax.plot([p.frequency_hz / p.linear_hz for p in pts], [100.0 * p.rel_error for p in pts], "o", color=f"C{k}",
                label=f"f{mode} ({pts[0].label})" if pts else f"f{mode}")
    ax.axhspan(-100.0 * check.tolerance, 100.0 * check.tolerance, color="0.9", label=f"±{100 * check.tolerance:g} %")
    ax.axhline(0.0, color="0.5", lw=0.7)
    unstable = [p for p in check.points if not p.started_stable]
    left = sum(1 for p in unstable if p.verdict == "left the unstable branch")
    title = "Exudyn steady states started on stable HB points"
    if unstable:
        title += f"; {left} of {len(unstable)} unstable starts left (□ in hbm.png)"
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("excitation frequency / linear frequency")
    ax.set_ylabel("time domain vs HB [%]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def branch_rows(result: Any) -> Sequence[Sequence[Any]]:
    """CSV rows of every branch point."""
    rows = []
    for hb in result.branches:
        b = hb.branch
        for f, a, s, o in zip(hb.frequency_hz, b.response_amplitude, b.stable, b.open_fraction):
            rows.append([hb.mode, hb.label, hb.amplitude_n, float(f), 1e6 * float(a), bool(s), float(o)])
    return rows
