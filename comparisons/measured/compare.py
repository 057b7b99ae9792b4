"""A measured FRF against the model (``prsa compare --measured FILE``).

For every FRF in the file (:func:`comparisons.measured.files.read_frf_file`) the model's
linear receptance is computed at the same sensor and force point as the FRF runs
(force at the screw end z = 0, response on the screw axis at the last engaged
thread, along the FRF's channel: axial Z or lateral X; :func:`comparisons.frf.runs.linear_reference`),
on the measured frequencies.  The measured peaks are identified with the same
single-mode fit as the time-domain runs (``identify_modes(..., method="sdof-fit")``
in a band of ±``band_fraction`` around each model mode that the channel sees)
and set against the model's modes.

A fit is accepted only if it found a mode in the data (:func:`fit_failure`): its
damping ratio must not sit at a bound of the fit and its frequency must lie inside
the analysed band of the measured data.  A rejected fit is reported as failed, with
the reason, and gives no measured frequency.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mbs_models.linear import build_linear_model, solve_modes

from mbs_models.receptance import direct_receptance, modal_damping_ratios
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET

from comparisons.frf.processing import FRF

from comparisons.frf.identification import MAX_DAMPING_RATIO, ModeIdentificationError, identify_modes
from comparisons.measured.files import MeasuredFRF, read_frf_file
from comparisons.frf.spec import FRFRunSpec, model_options
from comparisons.output.tables import fixed, number, percent

#: Relative modal participation below which the channel does not see a mode.
PARTICIPATION_THRESHOLD = 1e-3


#: The damping ratios the single-mode fit may end on: the lower bound of its
#: optimiser (``comparisons.frf.identification._sdof_fit``) and the largest ratio
#: ``identify_modes`` accepts.  A fit that ends on one has not resolved a mode.
FIT_DAMPING_BOUNDS = (1e-6, MAX_DAMPING_RATIO)


#: A damping ratio within this relative distance of a bound is at the bound.
BOUND_TOLERANCE = 1e-2


def fit_failure(frequency_hz: float, damping_ratio: float, band_hz: tuple[float, float]) -> str | None:
    """Why a single-mode fit did not find a mode in the data (None: accepted).

    Rejected: a damping ratio at a bound of the fit (:data:`FIT_DAMPING_BOUNDS`,
    within :data:`BOUND_TOLERANCE`), or a frequency outside ``band_hz``, the
    measured data the fit was given (an extrapolation, not a peak of the data).
    """
    reasons = []
    low, high = band_hz
    if not low <= frequency_hz <= high:
        reasons.append(f"its frequency {frequency_hz:.2f} Hz lies outside the analysed measured band {low:.1f}–{high:.1f} Hz")
    lower, upper = FIT_DAMPING_BOUNDS
    if damping_ratio <= lower * (1.0 + BOUND_TOLERANCE):
        reasons.append(f"its damping ratio {damping_ratio:.3g} is at the fit's lower bound {lower:g}")
    elif damping_ratio >= upper * (1.0 - BOUND_TOLERANCE):
        reasons.append(f"its damping ratio {damping_ratio:.3g} is at the accepted upper bound {upper:g}")
    if not reasons:
        return None
    return "the single-mode fit found no mode in the data: " + " and ".join(reasons)


@dataclass(frozen=True)
class ComparedMode:
    """One mode seen in a measured FRF and its model counterpart."""

    label: str
    model_hz: float
    model_damping_ratio: float
    measured_hz: float | None
    measured_damping_ratio: float | None
    identification: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "model_hz": self.model_hz,
            "model_damping_ratio": self.model_damping_ratio,
            "measured_hz": self.measured_hz,
            "measured_damping_ratio": self.measured_damping_ratio,
            "rel_diff": None if self.measured_hz is None else self.measured_hz / self.model_hz - 1.0,
            "identification": self.identification,
        }


@dataclass(frozen=True, eq=False)
class ComparedFRF:
    measured: MeasuredFRF
    model_response_per_force: np.ndarray
    modes: tuple[ComparedMode, ...]


@dataclass(frozen=True, eq=False)
class MeasuredComparison:
    """All FRFs of a measured file against the model."""

    preset: str
    path: str
    records: tuple[ComparedFRF, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON of ``prsa compare --json``."""
        return {
            "preset": self.preset,
            "measured": self.path,
            "records": [
                {
                    "name": r.measured.name,
                    "channel": r.measured.channel,
                    "band_hz": [float(r.measured.frequency_hz[0]), float(r.measured.frequency_hz[-1])],
                    "points": int(r.measured.frequency_hz.size),
                    "modes": [m.to_dict() for m in r.modes],
                    "magnitude_rms_log_ratio": _rms_log_ratio(r),
                }
                for r in self.records
            ],
        }

    def to_text(self) -> str:
        lines = [f"Measured FRFs of {self.path} against the linear model (preset {self.preset})"]
        for r in self.records:
            m = r.measured
            lines.append(
                f"  {m.name} ({m.channel}, {fixed(m.frequency_hz[0], 1)}–{fixed(m.frequency_hz[-1], 1)} Hz, "
                f"{m.frequency_hz.size} points): rms |log10 |H_meas / H_model|| = {number(_rms_log_ratio(r), 3)}"
            )
            for mode in r.modes:
                lines.append(
                    f"    {mode.label:<18} model {fixed(mode.model_hz, 2)} Hz (ζ {number(mode.model_damping_ratio, 3)}), "
                    + (f"measured {fixed(mode.measured_hz, 2)} Hz (ζ {number(mode.measured_damping_ratio, 3)}), "
                       f"{percent(mode.measured_hz / mode.model_hz - 1)}" if mode.measured_hz is not None
                       else "not identified, " + mode.identification.replace("failed: ", "failed (", 1)
                       + (")" if mode.identification.startswith("failed: ") else ""))
                )
        return "\n".join(lines)


def _rms_log_ratio(record: ComparedFRF) -> float:
    ratio = np.abs(record.measured.response_per_force) / np.maximum(np.abs(record.model_response_per_force), 1e-300)
    return float(np.sqrt(np.mean(np.log10(np.maximum(ratio, 1e-300)) ** 2)))


def compare_measured(
    design: PRSADesign, path: str | Path, preset: str = DEFAULT_PRESET, band_fraction: float = 0.12
) -> MeasuredComparison:
    """Read ``path`` and compare every FRF with the model (module docstring)."""
    frfs = read_frf_file(path)
    spec = FRFRunSpec(preset=preset)
    model = build_linear_model(design, model_options(spec))
    result = solve_modes(model, 24)
    zeta = modal_damping_ratios(result)
    z_sensor = float(model.mesh.thread_z_m[-1])
    records = []
    for frf in frfs:
        axis = np.array([0.0, 0.0, 1.0]) if frf.channel == "axial" else np.array([1.0, 0.0, 0.0])
        b = axis @ model.point_map(spec.force_z_m)
        c = axis @ model.point_map(z_sensor)
        h_model = direct_receptance(model, frf.frequency_hz, b, c)
        participation = np.abs((c @ result.shapes) * (b @ result.shapes))
        low, high = float(frf.frequency_hz[0]), float(frf.frequency_hz[-1])
        seen, modes = [], []
        for i in result.elastic:
            f = float(result.frequencies_hz[i])
            if not (low < f < high) or participation[i] < PARTICIPATION_THRESHOLD * participation[result.elastic].max():
                continue
            if any(abs(f - g) <= 1e-6 * f for g in seen):  # a degenerate pair: one mode for the FRF
                continue
            seen.append(f)
            band = (max(low, f * (1.0 - band_fraction)), min(high, f * (1.0 + band_fraction)))
            measured = FRF(frf.frequency_hz, frf.response_per_force, None, "measured")
            inside = frf.frequency_hz[(frf.frequency_hz >= band[0]) & (frf.frequency_hz <= band[1])]
            data_band = (float(inside[0]), float(inside[-1])) if inside.size else band
            try:
                (estimate,) = identify_modes(measured, [f], band_hz=band, method="sdof-fit")
                failure = fit_failure(estimate.frequency_hz, estimate.damping_ratio, data_band)
                if failure is None:
                    modes.append(ComparedMode(result.labels[i], f, float(zeta[i]), estimate.frequency_hz,
                                              estimate.damping_ratio, estimate.method))
                else:
                    modes.append(ComparedMode(result.labels[i], f, float(zeta[i]), None, None, f"failed: {failure}"))
            except ModeIdentificationError as error:
                modes.append(ComparedMode(result.labels[i], f, float(zeta[i]), None, None, f"failed: {error}"))
        records.append(ComparedFRF(frf, h_model, tuple(modes)))
    return MeasuredComparison(preset, str(path), tuple(records))


def plot_comparison(comparison: MeasuredComparison, path: str | Path) -> Path:
    """Measured and model FRFs (magnitude above phase, one pair per record), identified
    modes marked, failed fits said in the panel.

    The records are laid out in a grid of at most :data:`GRID_COLUMNS` columns (8
    records: 4 x 2 pairs), with one legend for all under the panels."""
    from comparisons.output.figures import save_figure
    from comparisons.studies.plots import plt

    n = len(comparison.records)
    columns, rows = grid_shape(n)
    fig = plt.figure(figsize=(4.6 * columns, 4.0 * rows + 0.9), layout="constrained")
    outer = fig.add_gridspec(rows, columns)
    for k in range(n):
        inner = outer[k // columns, k % columns].subgridspec(2, 1, height_ratios=[1.6, 1.0], hspace=0.0)
        ax_m = fig.add_subplot(inner[0])
        ax_p = fig.add_subplot(inner[1], sharex=ax_m)
        record = comparison.records[k]
        f, h = record.measured.frequency_hz, record.measured.response_per_force
        ax_m.semilogy(f, np.abs(h) * 1e6, "-", color="C0", lw=1.2)
        ax_m.semilogy(f, np.abs(record.model_response_per_force) * 1e6, "--", color="k", lw=1.2)
        ax_p.plot(f, np.degrees(np.unwrap(np.angle(h))), "-", color="C0", lw=1.2)
        ax_p.plot(f, np.degrees(np.unwrap(np.angle(record.model_response_per_force))), "--", color="k", lw=1.2)
        failed = []
        for mode in record.modes:
            ax_m.axvline(mode.model_hz, color="0.6", ls=":", lw=1)
            if mode.measured_hz is not None:
                ax_m.axvline(mode.measured_hz, color="C3", ls="-.", lw=1)
            else:
                failed.append(f"{mode.label} ({mode.model_hz:.1f} Hz): fit failed")
        if failed:
            ax_m.text(0.02, 0.03, "\n".join(failed), transform=ax_m.transAxes, fontsize=7, color="C3", ha="left",
                      va="bottom", bbox={"facecolor": "white", "edgecolor": "C3", "alpha": 0.85, "pad": 2})
        ax_m.set_title(f"{record.measured.name}\n{record.measured.channel} receptance", fontsize=8)
        ax_m.set_ylabel("|H| [µm/N]", fontsize=8)
        ax_p.set_ylabel("phase [°]", fontsize=8)
        ax_p.set_xlabel("frequency [Hz]", fontsize=8)
        ax_m.tick_params(labelbottom=False, labelsize=7)
        ax_p.tick_params(labelsize=7)
        for ax in (ax_m, ax_p):
            ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], color="C0", lw=1.2), plt.Line2D([], [], color="k", ls="--", lw=1.2),
               plt.Line2D([], [], color="0.6", ls=":", lw=1), plt.Line2D([], [], color="C3", ls="-.", lw=1)]
    labels = ["measured", f"model ({comparison.preset})", "model modes", "identified (single-mode fit)"]
    fig.suptitle("Measured FRF against the linear model", fontsize=10)
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    return save_figure(fig, path)


#: Most record columns of ``compare.png``.
GRID_COLUMNS = 4


def grid_shape(records: int) -> tuple[int, int]:
    """(columns, rows) of the record grid of :func:`plot_comparison`: at most
    :data:`GRID_COLUMNS` columns, as few rows as that allows, and the columns then
    spread evenly over the rows (5 records: 3 + 2, not 4 + 1)."""
    records = max(1, int(records))
    rows = -(-records // GRID_COLUMNS)
    return -(-records // rows), rows


def model_frfs(run: Any) -> list[MeasuredFRF]:
    """The FRF curves of a time-domain run as :class:`MeasuredFRF` records (for UFF/CSV export)."""
    out = []
    for s in run.sweeps():
        if s.frf is None:
            continue
        name = f"f{s.mode} {s.label} {s.amplitude_n:g} N {s.direction} ({s.frf.kind})"
        out.append(MeasuredFRF(name, s.frf.frequency_hz, s.frf.response_per_force, s.channel))
    return out
