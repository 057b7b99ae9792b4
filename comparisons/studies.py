"""Design parameter studies: contact angle and roller radius (``prsa study``).

Each row keeps every other parameter fixed except what the geometry forces
(:meth:`mbs_models.parameters.PRSADesign.with_roller_radius`: nut radius, roller and
nut helix angles, roller mass and inertia, nut mass).  The preset's calibration
scalars stay at their fitted values.  The loads follow the design's *axial*
preload, so the normal load per thread is ``F / (n m sin b)`` and changes with b.
These results are predictions; the study's Tables 4 and 5 are held out.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from contact_laws import assembly_stiffness
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.parameters import PRSADesign, geometry_inconsistencies
from mbs_models.presets import get_preset

StudyParameter = Literal["contact-angle", "roller-radius"]

#: Study grids (the study's own values): contact angle [deg], roller radius [mm].
CONTACT_ANGLES_DEG = (30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
ROLLER_RADII_MM = (2.5, 3.0, 3.5, 4.0, 4.5)


@dataclass(frozen=True)
class StudyRow:
    """One design of a parameter study (SI values)."""

    value: float
    thread_normal_load_n: float
    series_stiffness_n_per_m: float
    series_stiffness_fixed_load_n_per_m: float
    axial_stiffness_n_per_m: float
    model_axial_stiffness_n_per_m: float
    f1_hz: float
    f2_hz: float | None
    labels: tuple[str, ...]
    frequencies_hz: tuple[float, ...]
    warnings: tuple[str, ...]
    rigid_body_limit_hz: float | None = None


@dataclass(frozen=True)
class StudyTable:
    """A parameter study: one row per value."""

    parameter: StudyParameter
    unit: str
    preset: str
    rows: tuple[StudyRow, ...]
    reference_thread_load_n: float

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa study --json`` (public keys)."""
        return {
            "parameter": self.parameter,
            "unit": self.unit,
            "preset": self.preset,
            "reference_thread_load_n": self.reference_thread_load_n,
            "rows": [
                {
                    "value": r.value,
                    "series_stiffness_n_per_um": r.series_stiffness_n_per_m * 1e-6,
                    "axial_stiffness_n_per_um": r.axial_stiffness_n_per_m * 1e-6,
                    "f1_hz": r.f1_hz,
                    "f2_hz": r.f2_hz,
                    "labels": list(r.labels),
                    "thread_normal_load_n": r.thread_normal_load_n,
                    "series_stiffness_fixed_load_n_per_um": r.series_stiffness_fixed_load_n_per_m * 1e-6,
                    "model_axial_stiffness_n_per_um": r.model_axial_stiffness_n_per_m * 1e-6,
                    "frequencies_hz": list(r.frequencies_hz),
                    "warnings": list(r.warnings),
                    "rigid_body_limit_hz": r.rigid_body_limit_hz,
                }
                for r in self.rows
            ],
        }

    def to_text(self) -> str:
        header = (
            f"PRSA parameter study: {self.parameter} [{self.unit}], preset {self.preset}\n"
            f"  K_H: series tangent stiffness per thread at the axial preload; K_H(Q_ref): at the fixed "
            f"normal load {self.reference_thread_load_n:.3g} N; K_ax: Hertz assembly axial stiffness; "
            f"f1: lowest mode above the rigid-body limit (round-off level, "
            f"{max((r.rigid_body_limit_hz or 0.0) for r in self.rows) if self.rows else 0.0:.3g} Hz)\n\n"
            f"  {'value':>6} {'Q [N]':>7} {'K_H [N/um]':>11} {'K_H(Q_ref)':>11} {'K_ax [N/um]':>12}"
            f" {'f1 [Hz]':>9} {'f2 [Hz]':>9}  mode 1 / mode of f2"
        )
        lines = [header]
        for r in self.rows:
            f2 = f"{r.f2_hz:9.1f}" if r.f2_hz is not None else f"{'-':>9}"
            axial_label = "axial" if r.f2_hz is not None else "-"
            lines.append(
                f"  {r.value:>6.4g} {r.thread_normal_load_n:>7.3g} {r.series_stiffness_n_per_m * 1e-6:>11.4g}"
                f" {r.series_stiffness_fixed_load_n_per_m * 1e-6:>11.4g} {r.axial_stiffness_n_per_m * 1e-6:>12.5g}"
                f" {r.f1_hz:>9.1f} {f2}  {r.labels[0]} / {axial_label}"
            )
            for message in r.warnings:
                lines.append(f"         warning: {message}")
        return "\n".join(lines)


def _design_for(base: PRSADesign, parameter: StudyParameter, value: float) -> PRSADesign:
    if parameter == "contact-angle":
        return base.with_contact_angle(math.radians(value))
    if parameter == "roller-radius":
        return base.with_roller_radius(value * 1e-3)
    raise ValueError(f"parameter must be 'contact-angle' or 'roller-radius', got {parameter!r}")


def parameter_study(
    parameter: StudyParameter,
    preset: str = "study",
    design: PRSADesign | None = None,
    values: tuple[float, ...] | None = None,
    mode_count: int = 12,
) -> StudyTable:
    """Run a parameter study on the linear model of ``preset``.

    Parameters
    ----------
    parameter : {"contact-angle", "roller-radius"}
    preset : str
    design : PRSADesign, optional
        Base design (default: Table 1).
    values : tuple of float, optional
        Values in degrees (contact angle) or millimetres (roller radius); default:
        the study's grid.
    """
    base = PRSADesign() if design is None else design
    if values is None:
        values = CONTACT_ANGLES_DEG if parameter == "contact-angle" else ROLLER_RADII_MM
    options = get_preset(preset).options
    reference_load = base.thread_normal_preload_n
    rows = []
    for value in values:
        d = _design_for(base, parameter, float(value))
        meshing = d.thread_meshing()
        q = d.thread_normal_preload_n
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            messages = geometry_inconsistencies(d) + meshing.validity_messages(q, d.usable_flank_length_m)
        totals = assembly_stiffness(meshing, d.contact_layout(), d.axial_preload_n)
        result = solve_modes(build_linear_model(d, options), mode_count)
        elastic = result.elastic
        if elastic.size == 0:
            raise RuntimeError(
                f"{parameter} = {value:g}: no elastic mode among the lowest {mode_count} modes "
                f"(all below the rigid-body limit {result.rigid_body_limit_hz:.3g} Hz)"
            )
        axial = result.first_of("axial")
        rows.append(
            StudyRow(
                value=float(value),
                thread_normal_load_n=q,
                series_stiffness_n_per_m=float(meshing.series_tangent_stiffness_n_per_m(q)),
                series_stiffness_fixed_load_n_per_m=float(meshing.series_tangent_stiffness_n_per_m(reference_load)),
                axial_stiffness_n_per_m=totals.axial_stiffness_n_per_m,
                model_axial_stiffness_n_per_m=totals.axial_stiffness_n_per_m * options.stiffness_scale,
                f1_hz=float(result.frequencies_hz[elastic[0]]),
                f2_hz=None if axial is None else float(result.frequencies_hz[axial]),
                labels=tuple(result.labels[i] for i in elastic),
                frequencies_hz=tuple(float(result.frequencies_hz[i]) for i in elastic),
                warnings=tuple(messages),
                rigid_body_limit_hz=result.rigid_body_limit_hz,
            )
        )
    unit = "deg" if parameter == "contact-angle" else "mm"
    return StudyTable(parameter, unit, preset, tuple(rows), reference_load)


def study_arrays(table: StudyTable) -> dict[str, np.ndarray]:
    """Columns of a study as arrays (for plots and fits)."""
    return {
        "value": np.array([r.value for r in table.rows]),
        "series_stiffness_n_per_m": np.array([r.series_stiffness_n_per_m for r in table.rows]),
        "series_stiffness_fixed_load_n_per_m": np.array([r.series_stiffness_fixed_load_n_per_m for r in table.rows]),
        "axial_stiffness_n_per_m": np.array([r.axial_stiffness_n_per_m for r in table.rows]),
        "f1_hz": np.array([r.f1_hz for r in table.rows]),
        "f2_hz": np.array([np.nan if r.f2_hz is None else r.f2_hz for r in table.rows]),
    }
