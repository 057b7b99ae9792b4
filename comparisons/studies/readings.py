"""The readings of the study side by side: calibrations, their sensitivity, and the
parameter studies of every reading (the numbers of docs/model.md).

``python -m comparisons.studies.readings [--quick]`` prints the Markdown tables.

* :func:`calibration_sensitivity`: the local sensitivity of a calibration's two
  scalars x to its two targets f, ``S = d ln x / d ln f = J^-1`` with
  ``J = d ln f / d ln x`` by central differences at the fit;
* :func:`calibration_scenarios`: refits under changed assumptions (the study's
  experiment as targets, another preload, where the rig mass or the end support
  sits, how the nut or the rig mass is held);
* :func:`reading_studies`: f1 and f2 of every preset over the contact-angle and
  roller-radius grids (predictions; the study's Tables 4 and 5 are held out).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mbs_models.options import ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.presets import (
    STIFF_HOUSING,
    STUDY_EXPERIMENT_HZ,
    STUDY_MODEL_HZ,
    CalibrationKind,
    _calibration_options,
    calibrate,
    calibration_base,
    solve_two_scalars,
    study_frequencies_hz,
)

from comparisons.studies.parameter_study import parameter_study, study_arrays

#: The calibrated presets and the calibration each one was fitted with.
CALIBRATED_PRESETS: dict[str, CalibrationKind] = {
    "study-calibrated": "extra-mass",
    "study-calibrated-support": "end-support",
    "study-literal": "literal",
    "rig-mass": "rig-mass",
    "nut-housing": "nut-housing",
}
#: Names of each calibration's two scalars (SI units).
SCALARS: dict[str, tuple[str, str]] = {
    "extra-mass": ("stiffness_scale", "extra_mass_kg"),
    "end-support": ("stiffness_scale", "end_lateral_stiffness_n_per_m"),
    "literal": ("study_kh_scale", "mass_elements_kg"),
    "rig-mass": ("stiffness_scale", "rig_mass_kg"),
    "nut-housing": ("housing_tilt_n_m_per_rad", "housing_axial_n_per_m"),
}


def calibration_sensitivity(
    kind: CalibrationKind, scalars: tuple[float, float], design: PRSADesign | None = None, step: float = 1e-3
) -> np.ndarray:
    """``S[i, j] = d ln x_i / d ln f_j`` at the fit (x: the two scalars; f: f1, f2).

    A 1 % error of target j moves scalar i by ``S[i, j]`` %.
    """
    design = PRSADesign() if design is None else design
    base = calibration_base(kind)
    jac = np.zeros((2, 2))
    for j in range(2):
        logs = []
        for sign in (1.0, -1.0):
            x = list(scalars)
            x[j] *= math.exp(sign * step)
            f = study_frequencies_hz(design, _calibration_options(base, kind, x[0], x[1]))
            logs.append(np.log(f))
        jac[:, j] = (logs[0] - logs[1]) / (2.0 * step)
    return np.linalg.inv(jac)


@dataclass(frozen=True)
class Scenario:
    """A refit under a changed assumption (``mirror_support``: the end support at
    z = L instead of z = 0)."""

    label: str
    design_changes: dict[str, Any]
    option_changes: dict[str, Any]
    targets_hz: tuple[float, float] = STUDY_MODEL_HZ
    mirror_support: bool = False


def _scenarios(kind: CalibrationKind) -> list[Scenario]:
    common = [
        Scenario("the study's experiment 195 / 747 Hz as targets", {}, {}, STUDY_EXPERIMENT_HZ),
        Scenario("preload 2.5 kN", {"axial_preload_n": 2500.0}, {}),
        Scenario("preload 10 kN", {"axial_preload_n": 10000.0}, {}),
        Scenario("elastic load share (same side)", {"load_share": "elastic"}, {}),
    ]
    specific = {
        "extra-mass": [Scenario("the nut as a body on a stiff housing", {}, dict(STIFF_HOUSING))],
        "end-support": [Scenario("the support at z = L instead of z = 0", {}, {}, mirror_support=True)],
        "literal": [],
        "rig-mass": [
            Scenario("the nut lumped on the screw (ground)", {}, {"nut": "ground"}),
            Scenario(
                "housing 100x softer (1e10 N/m, 1e7 N m/rad)",
                {},
                {"nut_mount_stiffness_n_per_m": 1e10, "nut_mount_rotational_stiffness_n_m_per_rad": 1e7},
            ),
            Scenario("rig mass rigidly attached, radius of gyration 20 mm", {}, {"rig_coupling": "rigid", "rig_radius_of_gyration_m": 0.02}),
        ],
        "nut-housing": [Scenario("lateral housing stiffness 1e8 instead of 1e9 N/m", {}, {"nut_mount_stiffness_n_per_m": 1e8})],
    }
    return common + specific[kind]


def _scenario_options(base: ModelOptions, kind: CalibrationKind, x: tuple[float, float], mirror: bool) -> ModelOptions:
    options = _calibration_options(base, kind, x[0], x[1])
    return replace(options, left_end=options.right_end, right_end=options.left_end) if mirror else options


def _fit(design: PRSADesign, kind: CalibrationKind, scenario: Scenario, start: tuple[float, float]) -> tuple[float, float]:
    """``calibrate`` under a scenario (:func:`mbs_models.presets.solve_two_scalars` on the logarithms)."""
    base = replace(calibration_base(kind), **scenario.option_changes)
    targets = scenario.targets_hz

    def residual(logs: np.ndarray) -> list[float]:
        options = _scenario_options(base, kind, (math.exp(logs[0]), math.exp(logs[1])), scenario.mirror_support)
        f1, f2 = study_frequencies_hz(design, options)
        return [math.log(f1 / targets[0]), math.log(f2 / targets[1])]

    logs = solve_two_scalars(residual, np.log(start), "no fit")
    return float(math.exp(logs[0])), float(math.exp(logs[1]))


def calibration_scenarios(kind: CalibrationKind, design: PRSADesign | None = None) -> list[dict[str, Any]]:
    """Refit the calibration under each scenario: rows with (f1, f2) at the
    reference scalars, the refitted scalars (None and the reason if there is no fit)."""
    design = PRSADesign() if design is None else design
    reference = calibrate(design, kind)
    rows = []
    for scenario in _scenarios(kind):
        d = replace(design, **scenario.design_changes)
        base = replace(calibration_base(kind), **scenario.option_changes)
        row: dict[str, Any] = {"scenario": scenario.label}
        row["unrefitted_hz"] = study_frequencies_hz(d, _scenario_options(base, kind, reference, scenario.mirror_support))
        try:
            row["scalars"] = _fit(d, kind, scenario, reference)
        except RuntimeError as error:
            row["scalars"], row["error"] = None, str(error)
        rows.append(row)
    return rows


def reading_studies(presets: tuple[str, ...] = ("study",) + tuple(CALIBRATED_PRESETS)) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """f1, f2 (and the stiffness columns) of every preset over both study grids."""
    return {
        parameter: {preset: study_arrays(parameter_study(parameter, preset)) for preset in presets}  # type: ignore[arg-type]
        for parameter in ("contact-angle", "roller-radius")
    }


def _markdown(quick: bool) -> str:
    lines = ["## Calibrations", "", "| preset | scalar 1 | scalar 2 | S = d ln x / d ln (f1, f2) |", "|---|---|---|---|"]
    for preset, kind in CALIBRATED_PRESETS.items():
        x = calibrate(kind=kind)
        s = calibration_sensitivity(kind, x)
        names = SCALARS[kind]
        lines.append(
            f"| {preset} | {names[0]} = {x[0]:.4g} | {names[1]} = {x[1]:.4g} | "
            f"[[{s[0, 0]:+.2f}, {s[0, 1]:+.2f}], [{s[1, 0]:+.2f}, {s[1, 1]:+.2f}]] |"
        )
    if not quick:
        for preset, kind in CALIBRATED_PRESETS.items():
            lines += ["", f"### {preset} ({kind}): refits", "", "| scenario | f1, f2 unrefitted [Hz] | refit |", "|---|---|---|"]
            names = SCALARS[kind]
            for row in calibration_scenarios(kind):
                f1, f2 = row["unrefitted_hz"]
                fit = "no fit" if row["scalars"] is None else f"{names[0]} = {row['scalars'][0]:.4g}, {names[1]} = {row['scalars'][1]:.4g}"
                lines.append(f"| {row['scenario']} | {f1:.1f}, {f2:.1f} | {fit} |")
    studies = reading_studies()
    for parameter, tables in studies.items():
        unit = "deg" if parameter == "contact-angle" else "mm"
        presets = list(tables)
        values = tables[presets[0]]["value"]
        lines += ["", f"## {parameter} [{unit}]: f1 / f2 [Hz]", "", "| value | " + " | ".join(presets) + " |", "|---" * (len(presets) + 1) + "|"]
        for i, v in enumerate(values):
            cells = [f"{tables[p]['f1_hz'][i]:.1f} / {tables[p]['f2_hz'][i]:.1f}" for p in presets]
            lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:  # pragma: no cover - a documentation script
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="no scenario refits")
    args = parser.parse_args()
    print(_markdown(args.quick))


if __name__ == "__main__":  # pragma: no cover
    main()
