"""Figures: mode shapes, parameter-study curves, FRFs and backbones (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs_models.linear import ModalResult  # noqa: E402

from .modes import lateral_axial_shapes  # noqa: E402
from .studies import StudyTable, study_arrays  # noqa: E402


def distinct_elastic_modes(result: ModalResult, count: int, rel_tol: float = 1e-6) -> list[int]:
    """Indices of the first ``count`` elastic modes, one of each degenerate pair."""
    out: list[int] = []
    last = None
    for i in result.elastic:
        f = result.frequencies_hz[i]
        if last is not None and abs(f - last) <= rel_tol * f:
            continue
        out.append(int(i))
        last = f
        if len(out) == count:
            break
    return out


def plot_mode_shapes(
    result: ModalResult, path: str | Path, count: int = 4, title: str = "", include: Sequence[int] = ()
) -> Path:
    """Lateral and axial displacement of the screw axis along z for the lowest modes.

    Doubled lateral modes (11-fold symmetry) are shown once.  ``include``: mode
    indices that must be shown as well (e.g. f1 and f2 of a table, which may lie
    above the lowest ``count``).  The shaded band is the engaged thread zone; each
    mode is scaled to unit maximum displacement.
    """
    modes = distinct_elastic_modes(result, count)
    modes = sorted(set(modes) | {int(i) for i in include})
    fig, axes = plt.subplots(len(modes), 1, figsize=(7.5, 1.9 * len(modes) + 0.6), sharex=True, squeeze=False)
    z_threads = result.model.mesh.thread_z_m
    for ax, i in zip(axes[:, 0], modes):
        z, lateral, axial = lateral_axial_shapes(result, i)
        scale = max(np.max(np.abs(lateral)), np.max(np.abs(axial)), 1e-300)
        ax.axvspan(z_threads[0] * 1e3, z_threads[-1] * 1e3, color="0.9", label="engaged threads")
        ax.plot(z * 1e3, lateral / scale, "-", color="C0", label="lateral")
        ax.plot(z * 1e3, axial / scale, "--", color="C3", label="axial")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylim(-1.15, 1.15)
        ax.set_ylabel("rel. displ.")
        ax.set_title(f"mode {i + 1}: {result.frequencies_hz[i]:.1f} Hz, {result.labels[i]}", fontsize=9, loc="left")
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("axial position along the screw z [mm]")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_study(tables: Sequence[StudyTable] | StudyTable, path: str | Path) -> Path:
    """f1, f2 and the stiffnesses against the studied parameter (one curve per preset).

    Three panels with linear axes (each trend spans far less than a decade): f1,
    f2, and the stiffness per thread with the assembly axial stiffness on a second
    axis.  Curves that coincide are drawn once and the legend says so.
    """
    tables = [tables] if isinstance(tables, StudyTable) else list(tables)
    fig, (ax_1, ax_2, ax_k) = plt.subplots(1, 3, figsize=(13, 4))
    markers = ("o-", "s--", "^-.", "D:")
    for n, table in enumerate(tables):
        cols = study_arrays(table)
        x = cols["value"]
        ax_1.plot(x, cols["f1_hz"], markers[n % 4], color=f"C{n}", label=table.preset)
        ax_2.plot(x, cols["f2_hz"], markers[n % 4], color=f"C{n}", label=table.preset)
    first = tables[0]
    cols = study_arrays(first)
    x = cols["value"]
    at_preload = cols["series_stiffness_n_per_m"] * 1e-6
    at_fixed = cols["series_stiffness_fixed_load_n_per_m"] * 1e-6
    if np.allclose(at_preload, at_fixed, rtol=1e-9):
        ax_k.plot(x, at_preload, "o-", color="C0",
                  label=f"per thread (at the axial preload = at Q = {first.reference_thread_load_n:.3g} N: coincide)")
    else:
        ax_k.plot(x, at_preload, "o-", color="C0", label="per thread at the axial preload")
        ax_k.plot(x, at_fixed, "^--", color="C2", label=f"per thread at Q = {first.reference_thread_load_n:.3g} N")
    ax_k.set_ylabel("series tangent stiffness per thread [N/µm]")
    ax2 = ax_k.twinx()
    ax2.plot(x, cols["axial_stiffness_n_per_m"] * 1e-6, "s:", color="C3", label="assembly axial (Hertz, right axis)")
    ax2.set_ylabel("assembly axial stiffness [N/µm]", color="C3")
    label = {"contact-angle": "contact angle β [°]", "roller-radius": "roller radius r_r [mm]"}.get(
        first.parameter, "axial preload [kN]"
    )
    for ax, what in ((ax_1, "f1, lowest elastic mode [Hz]"), (ax_2, "f2, lowest axial mode [Hz]")):
        ax.set_ylabel(what)
        ax.legend(fontsize=7)
    for ax in (ax_1, ax_2, ax_k):
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    lines = ax_k.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax_k.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=7, loc="upper left")
    fig.suptitle(f"Parameter study: {first.parameter} (linear FE model)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


#: File extensions a figure can be written as (matplotlib's Agg formats).
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def _save(fig: "plt.Figure", path: str | Path) -> Path:
    """Write the figure atomically (rendered in memory, then the project's atomic write:
    a full disk or an interrupt never leaves a truncated figure under the final name)."""
    import io

    from .checkpoints import atomic_write_bytes

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format=path.suffix.lstrip(".").lower() or "png", dpi=120)
    finally:
        plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
    return path


def annotate_reference_lines(ax: "plt.Axes", values_hz: Iterable[float], label: str, color: str = "0.4") -> None:
    """Vertical dashed lines at reference frequencies (e.g. the study's)."""
    for k, f in enumerate(values_hz):
        ax.axvline(f, color=color, ls=":", lw=1.0, label=label if k == 0 else None)


def plot_frf_run(run: "Any", path: str | Path, linear: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
                 colours: "dict[tuple[int, float], str] | None" = None) -> Path:
    """FRF magnitude and phase near each analysed mode, per amplitude (up: solid, down: dashed).

    ``linear`` maps a mode number to (frequency_hz, receptance) of the linear model
    with the same damping, drawn as a dotted black reference.  ``colours`` maps
    (mode, amplitude [N]) to a colour, so that a report draws each force in the same
    colour in every figure (default: the run's own order).
    """
    plans = list(run.plans)
    fig, axes = plt.subplots(2, len(plans), figsize=(5.6 * len(plans), 6.2), sharex="col", squeeze=False)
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
        ax_m.legend(fontsize=7)
    fig.suptitle(f"Nonlinear FRFs (FFT ratio of the sweep records, per unit force), preset {run.spec.preset}", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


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
    return _save(fig, path)
