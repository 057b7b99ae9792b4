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
    return save_figure(fig, path)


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
    return save_figure(fig, path)
