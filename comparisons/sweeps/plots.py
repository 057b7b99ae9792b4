"""Maps of a sweep (matplotlib, Agg): lines for one swept parameter, heat maps for two.

One panel per mapped quantity of the job (:attr:`comparisons.sweeps.jobs.JobKind.map_columns`):
f1, f2 and the Hertz axial stiffness, and for the FRF job the peak shift at the
highest amplitude.  Failed points are gaps (lines) or blank cells (heat maps).
A grid of three or more parameters is not drawn (the table has it all).

Points whose design is infeasible (their ``warnings`` name a reason of
:func:`comparisons.studies.parameter_study.infeasible_reasons`, e.g. overlapping
rollers) are left out of the lines and the colour scale: hatched cells (heat maps)
or open red markers off the line (lines), the reason written under the figure.
Points with other warnings (e.g. roller and nut helix angles that differ) keep
their value, marked ``*``.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from comparisons.studies.parameter_study import infeasible_reasons  # noqa: E402

if TYPE_CHECKING:
    from comparisons.sweeps.spec import SweepSpec

log = logging.getLogger(__name__)

_LABELS = {
    "f1_hz": "f1, lowest elastic mode [Hz]",
    "f2_hz": "f2, lowest axial mode [Hz]",
    "axial_stiffness_n_per_um": "Hertz axial stiffness [N/µm]",
    "series_tangent_stiffness_n_per_um": "series stiffness per thread [N/µm]",
}
_UNITS = (("_deg", "deg"), ("_rad", "rad"), ("_mm", "mm"), ("_m", "m"), ("_n", "N"))


def quantity_label(column: str) -> str:
    """Axis or colour-bar label of a result column."""
    if column in _LABELS:
        return _LABELS[column]
    for suffix, text in (("_contact_loss_force_n", "contact-loss force at resonance [N]"), ("_peak_hz", "peak frequency [Hz]")):
        if column.startswith("mode") and column.endswith(suffix):  # the hbm job's maps
            return f"{column.split('_', 1)[0].replace('mode', 'mode ')} {text}"
    if column.endswith("_peak_shift_pct"):
        mode = column.split("_", 1)[0].replace("mode", "mode ")
        return f"{mode} peak shift [%]\n(highest vs smallest force)"
    return column


def parameter_label(name: str) -> str:
    """``contact_angle_deg`` -> ``contact angle [deg]``."""
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return f"{name[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return name.replace("_", " ")


def _column(rows: Sequence[dict[str, Any]], column: str, count: int) -> np.ndarray:
    values = np.full(count, np.nan)
    for row in rows:
        value = row.get(column)
        if row.get("status") == "done" and isinstance(value, (int, float)) and not isinstance(value, bool):
            values[row["point"]] = float(value)
    return values


def point_flags(rows: Sequence[dict[str, Any]], count: int) -> tuple[np.ndarray, np.ndarray, list[str], list[str]]:
    """Per point: infeasible (bool), other warnings only (bool), and the distinct
    infeasibility reasons and other warnings of the sweep (in point order)."""
    infeasible = np.zeros(count, dtype=bool)
    warned = np.zeros(count, dtype=bool)
    reasons: list[str] = []
    others: list[str] = []
    for row in rows:
        cell = row.get("warnings") or ""
        messages = cell.split("; ") if isinstance(cell, str) else list(cell)
        messages = [m for m in messages if m]
        bad = infeasible_reasons(messages)
        rest = [m for m in messages if m not in bad]
        point = row["point"]
        infeasible[point] = bool(bad)
        warned[point] = bool(rest) and not bad
        reasons += [m for m in bad if m not in reasons]
        others += [m for m in rest if m not in others]
    return infeasible, warned, reasons, others


def _notes(infeasible: np.ndarray, warned: np.ndarray, reasons: list[str], others: list[str], hatched: bool) -> list[str]:
    notes = []
    if infeasible.any():
        shown = "; ".join(reasons[:2]) + (f"; and {len(reasons) - 2} more" if len(reasons) > 2 else "")
        where = "hatched, left out of the colour scale" if hatched else "open red markers, off the line"
        notes.append(f"infeasible designs ({int(infeasible.sum())} points, {where}): {shown}")
    if warned.any():
        notes.append(f"* other geometry or contact warnings ({int(warned.sum())} points, the table's warnings column), "
                     f"e.g. {others[0]}")
    return notes


def _add_notes(fig: Any, notes: list[str]) -> None:
    """Lay the figure out leaving room for the notes under it, then write them."""
    height = fig.get_figheight()
    line_in = 0.2
    fig.tight_layout(rect=(0.0, (line_in * len(notes) + 0.05) / height if notes else 0.0, 1.0, 1.0))
    for k, note in enumerate(notes):
        fig.text(0.01, (line_in * (len(notes) - 1 - k) + 0.06) / height, note, fontsize=7.5, ha="left", va="bottom",
                 color="C3" if note.startswith("infeasible") else "0.25")


def plot_sweep(spec: "SweepSpec", rows: Sequence[dict[str, Any]], path: str | Path) -> Path | None:
    """Write the sweep's maps to ``path`` (PNG); None when there is nothing to draw.

    One swept parameter (or zipped lists, drawn against the first): lines.  Two
    parameters on a grid: heat maps with the values in the cells (for up to 12 x
    12 cells).  Three or more: no figure.  Infeasible points are marked, not drawn
    as values (module docstring).
    """
    columns = [c for c in spec.kind.map_columns(spec.options) if not np.all(np.isnan(_column(rows, c, spec.point_count)))]
    if not columns:
        return None
    if spec.combine == "zip" or len(spec.axes) == 1:
        fig = _lines(spec, rows, columns)
    elif len(spec.axes) == 2:
        fig = _heat_maps(spec, rows, columns)
    else:
        log.info("no maps for a grid of %d parameters; the table has every point", len(spec.axes))
        return None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _title(spec: "SweepSpec") -> str:
    preset = f", preset {spec.preset}" if spec.preset else ""
    return f"Sweep {spec.name}: job {spec.job}{preset}"


def _lines(spec: "SweepSpec", rows: Sequence[dict[str, Any]], columns: list[str]) -> Any:
    axis = spec.axes[0]
    x = np.asarray(axis.values, dtype=float)
    infeasible, warned, reasons, others = point_flags(rows, spec.point_count)
    fig, axes = plt.subplots(1, len(columns), figsize=(4.2 * len(columns), 3.6 + 0.2 * (infeasible.any() + warned.any())),
                             squeeze=False)
    for ax, column in zip(axes[0], columns):
        y = _column(rows, column, spec.point_count)
        ax.plot(x, np.where(infeasible, np.nan, y), "o-", color="C0")
        if infeasible.any():
            ax.plot(x[infeasible], y[infeasible], "o", color="C3", markerfacecolor="white", mew=1.5)
        if warned.any():
            ax.plot(x[warned], y[warned], "*", color="0.2", ms=5, ls="none")
        ax.set_xlabel(parameter_label(axis.name))
        ax.set_ylabel(quantity_label(column), fontsize=9)
        ax.grid(alpha=0.3)
    others_ = [a.name for a in spec.axes[1:]]
    suffix = f" (zipped with {', '.join(others_)})" if others_ else ""
    fig.suptitle(_title(spec) + suffix, fontsize=10)
    _add_notes(fig, _notes(infeasible, warned, reasons, others, hatched=False))
    return fig


def _heat_maps(spec: "SweepSpec", rows: Sequence[dict[str, Any]], columns: list[str]) -> Any:
    from matplotlib.patches import Rectangle

    a0, a1 = spec.axes
    n0, n1 = len(a0.values), len(a1.values)
    infeasible, warned, reasons, others = point_flags(rows, spec.point_count)
    bad, flagged = infeasible.reshape(n0, n1), warned.reshape(n0, n1)  # point = i0 * n1 + i1
    fig, axes = plt.subplots(1, len(columns), figsize=(4.8 * len(columns), 4.2 + 0.2 * (infeasible.any() + warned.any())),
                             squeeze=False)
    marked_unstable = False
    for ax, column in zip(axes[0], columns):
        values = _column(rows, column, spec.point_count).reshape(n0, n1)
        grid = np.where(bad, np.nan, values)  # infeasible designs set no colour
        unstable = _unstable_contact_loss(rows, column, spec.point_count).reshape(n0, n1)
        marked_unstable |= bool(np.any(unstable & np.isfinite(grid)))
        image = ax.pcolormesh(np.arange(n1 + 1) - 0.5, np.arange(n0 + 1) - 0.5, np.ma.masked_invalid(grid), cmap="viridis", shading="flat")
        fig.colorbar(image, ax=ax, shrink=0.9).set_label(quantity_label(column), fontsize=8)
        for i, j in zip(*np.nonzero(bad)):
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, facecolor="white", edgecolor="C3", hatch="///", lw=0.0))
        ax.set_xticks(range(n1), [f"{v:g}" for v in a1.values], rotation=45 if n1 > 6 else 0, fontsize=8)
        ax.set_yticks(range(n0), [f"{v:g}" for v in a0.values], fontsize=8)
        ax.set_xlabel(parameter_label(a1.name))
        ax.set_ylabel(parameter_label(a0.name))
        if n0 <= 12 and n1 <= 12:
            finite = grid[np.isfinite(grid)]
            middle = 0.5 * (finite.min() + finite.max()) if finite.size else 0.0
            for i in range(n0):
                for j in range(n1):
                    if bad[i, j]:
                        ax.text(j, i, "infeasible", ha="center", va="center", fontsize=6.5, color="C3",
                                bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0})
                    elif np.isfinite(grid[i, j]):
                        ax.text(j, i, f"{grid[i, j]:.4g}" + ("*" if flagged[i, j] else "") + (" u" if unstable[i, j] else ""),
                                ha="center", va="center", fontsize=7, color="black" if grid[i, j] > middle else "white")
        ax.set_title(quantity_label(column), fontsize=9)
    fig.suptitle(_title(spec), fontsize=10)
    notes = _notes(infeasible, warned, reasons, others, hatched=True)
    if marked_unstable:
        notes.append("u: the contact opens first on an unstable peak at that force (Hill); the motion there is not "
                     "the periodic one the force refers to (docs/sweeps.md, hbm)")
    _add_notes(fig, notes)
    return fig


def _unstable_contact_loss(rows: Sequence[dict[str, Any]], column: str, count: int) -> np.ndarray:
    """Per point: the ``hbm`` job's contact-loss force of ``column`` was found on an unstable
    peak (its ``..._contact_loss_stable`` column is false); all False for other columns."""
    marks = np.zeros(count, dtype=bool)
    if not column.endswith("_contact_loss_force_n"):
        return marks
    companion = column[: -len("_contact_loss_force_n")] + "_contact_loss_stable"
    for row in rows:
        if row.get("status") == "done" and row.get(companion) in (False, "False", "false"):
            marks[row["point"]] = True
    return marks
