"""Design parameter studies: contact angle, roller radius and axial preload (``prsa study``).

Each row keeps every other parameter fixed except what the geometry forces
(:meth:`mbs_models.parameters.PRSADesign.with_roller_radius`: nut radius, roller and
nut helix angles, roller mass and inertia, nut mass).  The preset's calibration
scalars stay at their fitted values.  The loads follow the design's *axial*
preload, so the normal load per thread is ``F / (n m sin b)`` (its mean, with an
elastic load share) and changes with b.  The preload study varies the axial
preload over 1-20 kN.  These results are predictions; the study's Tables 4 and 5
are held out.

The assembly stiffness of each row uses the design's load share
(``PRSADesign.load_share``): the physical Hertz threads with the uniform or the
elastic share of screw and nut bars.

Each row carries the design's own geometry and contact-validity warnings
(:func:`mbs_models.parameters.geometry_inconsistencies`).  Those that say the design
cannot be built as specified (:func:`infeasible_reasons`: overlapping rollers,
rollers that cannot touch the nut) make the row *infeasible*: it is still computed,
and the tables and figures mark it.  The others (e.g. roller and nut helix angles
that differ off r_r = 3.5 mm with the study's starts) are caveats.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Any, Literal, Sequence

import numpy as np

from contact_laws import assembly_stiffness
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.contact_loss import rigid_screw_support_matrix
from mbs_models.contacts import model_thread_share
from mbs_models.parameters import PRSADesign, geometry_inconsistencies
from mbs_models.presets import DEFAULT_PRESET, get_preset

StudyParameter = Literal["contact-angle", "roller-radius", "preload"]

#: Fragments of the geometry warnings (:func:`mbs_models.parameters.geometry_inconsistencies`)
#: that make a design impossible to build as specified, not only inconsistent:
#: neighbouring rollers overlap, or the nut's pitch radius is not r_s + 2 r_r (the
#: rollers cannot touch screw and nut at once).  tests/comparisons/studies check them
#: against the messages the checker writes.
INFEASIBLE_FRAGMENTS = (" overlap: ", "differs from r_s + 2 r_r")


def infeasible_reasons(messages: Sequence[str] | str | None) -> tuple[str, ...]:
    """The warnings among ``messages`` that make a design infeasible (:data:`INFEASIBLE_FRAGMENTS`).

    ``messages``: the warnings of one design, as a sequence or as the "; "-joined
    ``warnings`` cell of a sweep table.
    """
    if not messages:
        return ()
    items = messages.split("; ") if isinstance(messages, str) else list(messages)
    return tuple(m for m in items if any(fragment in m for fragment in INFEASIBLE_FRAGMENTS))

#: Study grids (the study's own values): contact angle [deg], roller radius [mm];
#: and the axial preloads of the preload study [kN] (the study gives none).
CONTACT_ANGLES_DEG = (30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
ROLLER_RADII_MM = (2.5, 3.0, 3.5, 4.0, 4.5)
PRELOADS_KN = (1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0)
#: Unit of each study's values.
STUDY_UNITS = {"contact-angle": "deg", "roller-radius": "mm", "preload": "kN"}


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
    load_ratio_max_to_mean: float = 1.0
    f1_axial_energy_fraction: float = 0.0
    rigid_body_limit_hz: float | None = None

    @property
    def infeasible_reasons(self) -> tuple[str, ...]:
        """The warnings that make this row's design infeasible (:func:`infeasible_reasons`)."""
        return infeasible_reasons(self.warnings)

    @property
    def feasible(self) -> bool:
        return not self.infeasible_reasons


@dataclass(frozen=True)
class StudyTable:
    """A parameter study: one row per value."""

    parameter: StudyParameter
    unit: str
    preset: str
    rows: tuple[StudyRow, ...]
    reference_thread_load_n: float
    load_share: str = "uniform"
    loading: str = "same-side"

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa study --json`` (public keys)."""
        return {
            "parameter": self.parameter,
            "unit": self.unit,
            "preset": self.preset,
            "fitted_parameters": get_preset(self.preset).fitted_parameters(),
            "load_share": self.load_share,
            "loading": self.loading,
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
                    "load_ratio_max_to_mean": r.load_ratio_max_to_mean,
                    "f1_axial_energy_fraction": r.f1_axial_energy_fraction,
                    "warnings": list(r.warnings),
                    "feasible": r.feasible,
                    "infeasible_reasons": list(r.infeasible_reasons),
                    "rigid_body_limit_hz": r.rigid_body_limit_hz,
                }
                for r in self.rows
            ],
        }

    def to_text(self) -> str:
        header = (
            f"PRSA parameter study: {self.parameter} [{self.unit}], preset {self.preset}, "
            f"load share {self.load_share}" + (f" ({self.loading})" if self.load_share == "elastic" else "") + "\n"
            f"  K_H: series tangent stiffness per thread at the axial preload; K_H(Q_ref): at the fixed "
            f"normal load {self.reference_thread_load_n:.3g} N; K_ax: Hertz assembly axial stiffness; "
            f"f1: lowest elastic mode (the rigid-body modes are the rigid motions the supports leave free, "
            f"below the round-off level "
            f"{max((r.rigid_body_limit_hz or 0.0) for r in self.rows) if self.rows else 0.0:.3g} Hz)\n"
            + ("  INFEASIBLE: the row is computed, but its design cannot be built (the reason follows the row)\n"
               if any(not r.feasible for r in self.rows) else "")
            + "\n"
            f"  {'value':>6} {'Q [N]':>7} {'K_H [N/µm]':>11} {'K_H(Q_ref)':>11} {'K_ax [N/µm]':>12}"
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
                + ("" if r.feasible else "  INFEASIBLE")
            )
            for message in r.warnings:
                kind = "infeasible" if message in r.infeasible_reasons else "warning"
                lines.append(f"         {kind}: {message}")
        return "\n".join(lines)


def _design_for(base: PRSADesign, parameter: StudyParameter, value: float) -> PRSADesign:
    if parameter == "contact-angle":
        return base.with_contact_angle(math.radians(value))
    if parameter == "roller-radius":
        return base.with_roller_radius(value * 1e-3)
    if parameter == "preload":
        if not value > 0.0:
            raise ValueError(f"preload = {value!r} kN is out of range; allowed (0, inf) kN")
        return replace(base, axial_preload_n=value * 1e3)
    raise ValueError(f"parameter must be one of {', '.join(STUDY_UNITS)}, got {parameter!r}")


def parameter_study(
    parameter: StudyParameter,
    preset: str = DEFAULT_PRESET,
    design: PRSADesign | None = None,
    values: tuple[float, ...] | None = None,
    mode_count: int = 12,
    changes: dict[str, Any] | None = None,
) -> StudyTable:
    """Run a parameter study on the linear model of ``preset``.

    Parameters
    ----------
    parameter : {"contact-angle", "roller-radius", "preload"}
    preset : str
    design : PRSADesign, optional
        Base design (default: Table 1); its ``load_share`` and ``loading`` select
        the uniform or elastic share.
    values : tuple of float, optional
        Values in degrees (contact angle), millimetres (roller radius) or kN
        (preload); default: the study's grid, :data:`PRELOADS_KN`.
    changes : dict, optional
        Changes of the preset's :class:`~mbs_models.options.ModelOptions`
        (phasing, compliance, nut, ...).
    """
    base = PRSADesign() if design is None else design
    if values is None:
        values = {"contact-angle": CONTACT_ANGLES_DEG, "roller-radius": ROLLER_RADII_MM, "preload": PRELOADS_KN}[parameter]
    options = get_preset(preset).options_for(**(changes or {}))
    reference_load = base.thread_normal_preload_n
    rows = []
    for value in values:
        d = _design_for(base, parameter, float(value))
        meshing = d.thread_meshing()
        q = d.thread_normal_preload_n
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            messages = geometry_inconsistencies(d) + meshing.validity_messages(q, d.usable_flank_length_m)
        # the share the model's contacts carry (its stiffness scale applied) and its flanks
        share = model_thread_share(d, options)
        layout = d.contact_layout(arrangement=options.preload_arrangement)
        mean = float(np.mean(share.screw_side_normal_loads_n))
        nut_share = share.nut_side_normal_loads_n / mean if share.sides_differ else None
        totals = assembly_stiffness(meshing, layout, d.axial_preload_n,
                                    (share.screw_side_normal_loads_n / mean)[layout.thread_index],
                                    None if nut_share is None else nut_share[layout.thread_index])
        model = build_linear_model(d, options)
        result = solve_modes(model, mode_count)
        elastic = result.elastic
        if elastic.size == 0:
            raise RuntimeError(
                f"{parameter} = {value:g}: no elastic mode among the lowest {mode_count} modes "
                f"(all rigid-body modes: {result.rigid_body_count} rigid motion(s) free, below the round-off "
                f"level {result.rigid_body_limit_hz:.3g} Hz)"
            )
        axial = result.first_of("axial")
        rows.append(
            StudyRow(
                value=float(value),
                thread_normal_load_n=q,
                series_stiffness_n_per_m=float(meshing.series_tangent_stiffness_n_per_m(q)),
                series_stiffness_fixed_load_n_per_m=float(meshing.series_tangent_stiffness_n_per_m(reference_load)),
                axial_stiffness_n_per_m=totals.axial_stiffness_n_per_m,
                model_axial_stiffness_n_per_m=float(rigid_screw_support_matrix(model)[2, 2]),
                f1_hz=float(result.frequencies_hz[elastic[0]]),
                f2_hz=None if axial is None else float(result.frequencies_hz[axial]),
                labels=tuple(result.labels[i] for i in elastic),
                frequencies_hz=tuple(float(result.frequencies_hz[i]) for i in elastic),
                warnings=tuple(messages),
                load_ratio_max_to_mean=share.screw_side_load_ratio_max_to_mean,
                f1_axial_energy_fraction=float(result.energy["axial"][elastic[0]]),
                rigid_body_limit_hz=result.rigid_body_limit_hz,
            )
        )
    return StudyTable(parameter, STUDY_UNITS[parameter], preset, tuple(rows), reference_load, base.load_share, base.loading)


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
