"""Figures of the linear studies: mode shapes and parameter-study curves (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from comparisons.output.figures import save_figure  # noqa: E402
from comparisons.studies.modes import lateral_axial_shapes  # noqa: E402
from comparisons.studies.parameter_study import StudyTable, study_arrays  # noqa: E402
from mbs_models.linear import ModalResult  # noqa: E402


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
    fig, axes = plt.subplots(len(modes), 1, figsize=(7.5, 1.9 * len(modes) + 0.8), sharex=True, squeeze=False)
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
    axes[-1, 0].set_xlabel("axial position along the screw z [mm]")
    # the title, then one legend in a band of its own above the panels: it covers no curve
    # (laid out first, so that the layout leaves the band free for them)
    height = fig.get_figheight()
    band_in = 0.62 if title else 0.32
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - band_in / height))
    if title:
        fig.suptitle(title, fontsize=10, y=1.0 - 0.06 / height, va="top")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0 - (band_in - 0.3) / height), ncol=3,
               fontsize=8, frameon=False)
    return save_figure(fig, path)


def _below(ax: plt.Axes, handles: Sequence, labels: Sequence[str], ncol: int = 1, offset: float = -0.2) -> None:
    """A legend under ``ax``, outside the data."""
    ax.legend(handles, labels, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, offset), ncol=ncol, frameon=False)


def _value_text(value: float, unit: str) -> str:
    return f"{value:g} {unit}"


def plot_study(tables: Sequence[StudyTable] | StudyTable, path: str | Path) -> Path:
    """f1, f2 and the stiffnesses against the studied parameter (one curve per preset).

    Three panels with linear axes (each trend spans far less than a decade): f1,
    f2, and the stiffness per thread with the assembly axial stiffness on a second
    axis.  Curves that coincide are drawn once and the legend says so.  The legends
    sit under the panels (none covers a curve).  Rows whose design is infeasible
    (:attr:`StudyRow.infeasible_reasons`, e.g. overlapping rollers) are hatched,
    their points drawn open, and the reason is written under the figure; rows with
    other geometry warnings are named there too.
    """
    tables = [tables] if isinstance(tables, StudyTable) else list(tables)
    first = tables[0]
    x_all = study_arrays(first)["value"]
    infeasible = np.array([not r.feasible for r in first.rows], dtype=bool)
    fig, (ax_1, ax_2, ax_k) = plt.subplots(1, 3, figsize=(13, 5.0))
    markers = ("o", "s", "^", "D")
    styles = ("-", "--", "-.", ":")

    def curve(ax: plt.Axes, x: np.ndarray, y: np.ndarray, n: int, color: str, label: str) -> None:
        ax.plot(x, y, styles[n % 4], marker=markers[n % 4], color=color, label=label)
        if infeasible.any():  # the infeasible points open (white), over the filled marker
            ax.plot(x[infeasible], y[infeasible], markers[n % 4], color=color, markerfacecolor="white", ls="none")

    for n, table in enumerate(tables):
        cols = study_arrays(table)
        x = cols["value"]
        curve(ax_1, x, cols["f1_hz"], n, f"C{n}", table.preset)
        curve(ax_2, x, cols["f2_hz"], n, f"C{n}", table.preset)
    cols = study_arrays(first)
    at_preload = cols["series_stiffness_n_per_m"] * 1e-6
    at_fixed = cols["series_stiffness_fixed_load_n_per_m"] * 1e-6
    if np.allclose(at_preload, at_fixed, rtol=1e-9):
        curve(ax_k, x_all, at_preload, 0, "C0",
              f"per thread (at the axial preload = at Q = {first.reference_thread_load_n:.3g} N: coincide)")
    else:
        curve(ax_k, x_all, at_preload, 0, "C0", "per thread at the axial preload")
        curve(ax_k, x_all, at_fixed, 2, "C2", f"per thread at Q = {first.reference_thread_load_n:.3g} N")
    ax_k.set_ylabel("series tangent stiffness per thread [N/µm]")
    ax2 = ax_k.twinx()
    curve(ax2, x_all, cols["axial_stiffness_n_per_m"] * 1e-6, 3, "C3", "assembly axial (Hertz, right axis)")
    ax2.set_ylabel("assembly axial stiffness [N/µm]", color="C3")
    label = {"contact-angle": "contact angle β [°]", "roller-radius": "roller radius r_r [mm]"}.get(
        first.parameter, "axial preload [kN]"
    )
    hatch_handle = None
    if infeasible.any():
        spacing = float(np.min(np.diff(np.sort(x_all)))) if x_all.size > 1 else 1.0
        for ax in (ax_1, ax_2, ax_k):
            for value in x_all[infeasible]:
                hatch_handle = ax.axvspan(value - 0.3 * spacing, value + 0.3 * spacing, facecolor="none", edgecolor="0.55",
                                          hatch="///", lw=0.0, zorder=0)
    for ax, what in ((ax_1, "f1, lowest elastic mode [Hz]"), (ax_2, "f2, lowest axial mode [Hz]")):
        ax.set_ylabel(what)
        handles, labels = ax.get_legend_handles_labels()
        if hatch_handle is not None:
            handles, labels = handles + [hatch_handle], labels + ["infeasible design (open points)"]
        _below(ax, handles, labels)
    for ax in (ax_1, ax_2, ax_k):
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    lines = ax_k.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    _below(ax_k, lines[0] + lines2[0], lines[1] + lines2[1])
    notes = []
    for row in first.rows:
        for reason in row.infeasible_reasons:
            notes.append(f"infeasible at {_value_text(row.value, first.unit)}: {reason}")
    others = [(row, [m for m in row.warnings if m not in row.infeasible_reasons]) for row in first.rows]
    others = [(row, messages) for row, messages in others if messages]
    if others:
        row, messages = others[0]
        notes.append(f"other geometry or contact warnings at {', '.join(_value_text(r.value, first.unit) for r, _ in others)} "
                     f"(listed with the table), e.g. at {_value_text(row.value, first.unit)}: {messages[0]}")
    fig.suptitle(f"Parameter study: {first.parameter} (linear FE model)", fontsize=10)
    line_in = 0.2
    height = fig.get_figheight()
    fig.tight_layout(rect=(0.0, (line_in * len(notes) + 0.05) / height if notes else 0.0, 1.0, 1.0))
    for k, note in enumerate(notes):
        fig.text(0.01, (line_in * (len(notes) - 1 - k) + 0.08) / height, note, fontsize=7.5, ha="left", va="bottom",
                 color="C3" if note.startswith("infeasible") else "0.25")
    return save_figure(fig, path)
