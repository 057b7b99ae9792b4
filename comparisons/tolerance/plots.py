"""Figures of a tolerance study (matplotlib, Agg): the histograms of the results and the load
of every roller and thread in the worst sample.

* ``histograms.png``: one panel per numeric result (stiffness, max/mean per thread and per
  roller, largest pressure, open contacts; with ``modes`` f1, f2 and both contact-loss
  forces of each mode), the P5 / P50 / P95 lines and the nominal design's value;
* ``worst_sample.png``: the sample with the largest contact pressure, solved again here (a
  few milliseconds): the normal load of every loaded-flank contact, screw side and nut side,
  as roller x thread maps; the thread loads (summed over the rollers) and the roller loads
  against the nominal design's.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from comparisons.output.figures import save_figure
from comparisons.tolerance.spec import ToleranceSpec

_LABELS = {
    "axial_stiffness_n_per_um": "end-to-end axial stiffness [N/µm]",
    "screw_thread_max_to_mean": "thread load max/mean, screw side",
    "nut_thread_max_to_mean": "thread load max/mean, nut side",
    "roller_max_to_mean": "roller load max/mean",
    "screw_max_contact_load_n": "largest contact load, screw side [N]",
    "nut_max_contact_load_n": "largest contact load, nut side [N]",
    "screw_max_pressure_mpa": "largest pressure, screw side [MPa]",
    "nut_max_pressure_mpa": "largest pressure, nut side [MPa]",
    "max_pressure_mpa": "largest contact pressure [MPa]",
    "open_contacts": "open contacts (of 2 n m)",
    "unloaded_rollers": "rollers carrying nothing",
    "f1_hz": "f1, lowest elastic mode [Hz]",
    "f2_hz": "f2, lowest axial mode [Hz]",
    "mode1_contact_loss_n": "mode 1: first contact opens at [N]",
    "mode1_contact_loss_1pct_n": "mode 1: contacts with 1 % of the preload open at [N]",
    "mode2_contact_loss_n": "mode 2: first contact opens at [N]",
    "mode2_contact_loss_1pct_n": "mode 2: contacts with 1 % of the preload open at [N]",
    "mode1_peak_hz": "HB mode 1: peak frequency [Hz]",
    "mode1_peak_um": "HB mode 1: peak amplitude [µm]",
    "mode1_contact_loss_force_n": "HB mode 1: contact-loss force at resonance [N]",
    "mode2_peak_hz": "HB mode 2: peak frequency [Hz]",
    "mode2_peak_um": "HB mode 2: peak amplitude [µm]",
    "mode2_contact_loss_force_n": "HB mode 2: contact-loss force at resonance [N]",
    "hb_min_contact_force_n": "HB static state: smallest contact force [N]",
}
#: The panels of the histogram figure, in order (those the job has).
_PANELS = ("axial_stiffness_n_per_um", "screw_thread_max_to_mean", "nut_thread_max_to_mean", "roller_max_to_mean",
           "max_pressure_mpa", "open_contacts", "f1_hz", "f2_hz", "mode1_contact_loss_n", "mode1_contact_loss_1pct_n",
           "mode2_contact_loss_n", "mode2_contact_loss_1pct_n", "mode1_peak_hz", "mode1_peak_um",
           "mode1_contact_loss_force_n", "mode2_peak_hz", "mode2_peak_um", "mode2_contact_loss_force_n",
           "hb_min_contact_force_n")


def plot_histograms(spec: ToleranceSpec, outcomes: Mapping[int, Mapping[str, Any]], nominal: Mapping[str, Any] | None,
                    path: str | Path) -> Path:
    """The histogram figure (module docstring)."""
    columns = [c for c in _PANELS if c in spec.result_columns()]
    done = [o["result"] for _, o in sorted(outcomes.items()) if o["status"] == "done"]
    cols = 3
    rows = -(-len(columns) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.1 * rows), squeeze=False)
    for ax, column in zip(axes.ravel(), columns):
        values = np.array([r[column] for r in done if r.get(column) is not None], dtype=float)
        ax.set_xlabel(_LABELS.get(column, column), fontsize=9)
        if values.size == 0:
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
            continue
        bins = min(40, max(5, int(np.sqrt(values.size))))
        if np.ptp(values) == 0.0:
            bins = 1
        ax.hist(values, bins=bins, color="0.7", edgecolor="0.35")
        for p, style, label in ((5, ":", "P5 / P95"), (50, "-", "P50"), (95, ":", None)):
            ax.axvline(np.percentile(values, p), color="C0", ls=style, lw=1.2, label=label)
        ref = None if nominal is None else nominal.get(column)
        if ref is not None:
            ax.axvline(float(ref), color="C3", lw=1.5, label="nominal")
        ax.tick_params(labelsize=8)
    for ax in axes.ravel()[len(columns):]:
        ax.set_visible(False)
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    if unique:
        fig.legend(unique.values(), unique.keys(), loc="upper right", fontsize=8)
    c = spec.tolerance_class
    fig.suptitle(f"tolerance class {c.name} (ISO 3408-3 grade {c.iso_grade}): {len(done)} of {spec.samples} samples, "
                 f"seed {spec.seed}, job {spec.job}" + (f" ({spec.preset})" if spec.preset else "")
                 + f", {spec.axial_load_n:g} N", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return save_figure(fig, path)


def _solve(spec: ToleranceSpec, design: Any) -> Any:
    if spec.job == "modes":
        from comparisons.tolerance.jobs import model_share

        return model_share(design, spec.preset or "physical")[1]
    from mbs_models.load_share import three_body_from_design

    return three_body_from_design(design, design.axial_preload_n)


def plot_worst_sample(spec: ToleranceSpec, index: int, path: str | Path) -> tuple[Path | None, str | None]:
    """The worst-sample figure (module docstring); (path, None), or (None, why not)."""
    sample = spec.sample(index)
    try:
        solved = _solve(spec, sample.design)
        nominal = _solve(spec, spec.base)
    except Exception as exc:  # the figure is a view: a failed solve is said, not raised
        return None, f"worst-sample figure not drawn: {type(exc).__name__}: {exc}"
    q_s = solved.screw_side_normal_loads_n[0]
    q_n = solved.nut_side_normal_loads_n[0]
    top = float(max(q_s.max(), q_n.max()))
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5))
    for ax, q, side in ((axes[0, 0], q_s, "screw side"), (axes[0, 1], q_n, "nut side")):
        image = ax.imshow(q, aspect="auto", origin="lower", cmap="viridis", vmin=0.0, vmax=top, interpolation="nearest")
        open_ = np.argwhere(q <= 0.0)
        if open_.size:
            ax.plot(open_[:, 1], open_[:, 0], "rx", ms=3, label=f"open ({len(open_)})")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel("thread j (0 = loaded end)")
        ax.set_ylabel("roller i")
        ax.set_title(f"normal load per contact, {side} [N]", fontsize=10)
        fig.colorbar(image, ax=ax)
    ax = axes[1, 0]
    j = np.arange(q_s.shape[1])
    ax.plot(j, solved.screw_side_thread_loads_n, "C0-", label="screw side")
    ax.plot(j, solved.nut_side_thread_loads_n, "C1-", label="nut side")
    ax.plot(j, nominal.screw_side_thread_loads_n, "C0:", label="screw side, nominal")
    ax.plot(j, nominal.nut_side_thread_loads_n, "C1:", label="nut side, nominal")
    ax.set_xlabel("thread j (0 = loaded end)")
    ax.set_ylabel("axial load per thread, all rollers [N]")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    rollers = solved.screw_side_roller_loads_n.sum(axis=1)
    ax.bar(np.arange(rollers.size), rollers, color="C2", label="this sample")
    ax.axhline(float(nominal.screw_side_roller_loads_n.sum(axis=1).mean()), color="C3", lw=1.5, label="nominal")
    ax.set_xlabel("roller i")
    ax.set_ylabel("axial load of the roller [N]")
    ax.legend(fontsize=8)
    c = spec.tolerance_class
    fig.suptitle(f"worst sample {index} of class {c.name}, seed {spec.seed} (largest contact pressure): "
                 f"thread max/mean {solved.screw_side_load_ratio_max_to_mean:.3g} (screw), "
                 f"{solved.nut_side_load_ratio_max_to_mean:.3g} (nut), roller max/mean "
                 f"{rollers.max() / rollers.mean():.3g}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return save_figure(fig, path), None
