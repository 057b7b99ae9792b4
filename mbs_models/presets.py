"""Named, documented modelling presets.

``study``
    The model as the study describes it: the screw as 97 Timoshenko beam elements
    (98 nodes, 490 DOF), one series screw/nut Hertz spring per thread and roller to
    ground at the flank contact point, rollers and nut as masses lumped on the 75
    engaged nodes.  Both screw ends free: the study's model names no end supports,
    only the thread springs ("a continuous beam ... supported by discrete
    springs").  Hertz tangent stiffness at the design's axial preload (5 kN, 8.6 N
    per thread; docs/parameters.md).

``study-calibrated``
    The same model with two scalars fitted once (at beta = 45 deg, r_r = 3.5 mm)
    so that it reproduces the study's model frequencies f1 = 182 Hz (lowest mode,
    the screw swinging about the nut) and f2 = 781 Hz (lowest axial mode):

    * ``stiffness_scale`` kappa on every thread contact's tangent stiffness --
      the study's frequencies imply a support path far softer than the Hertz
      contacts alone (thread bending, nut housing, preload device, rig base act in
      series with them); kappa keeps Hertz theory's dependence on beta and r_r;
    * ``extra_mass_kg``, an effective mass lumped on the engaged nodes on top of the
      rollers and nut (fixtures moving with the screw axially); it lowers the axial
      mode and leaves the swing mode almost unchanged, which fixes the ratio
      f2 / f1 that kappa alone cannot.

    The fitted values are the constants below; ``tests/mbs_models/test_presets.py``
    re-fits them.  See docs/model.md for the reasoning and what it implies.

``study-calibrated-support``
    The alternative two-scalar reading: physical masses, the stiffness scale and a
    soft lateral support at the screw end z = 0 (the rig's locking device and
    exciter attachment), fitted to the same targets.  Its swing mode is held
    mostly by the end support, so its f1 depends much less on the thread
    geometry; the two readings bracket the predictions of the parameter studies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import scipy.optimize

from .options import DampingSpec, EndSupport, Form, ModelOptions
from .parameters import PRSADesign

#: The preset every command uses unless ``--preset`` says otherwise: the reading that
#: reproduces the study's model frequencies (each command prints the preset it used).
DEFAULT_PRESET = "study-calibrated"

#: The study's model frequencies (f1 swing, f2 axial) and its experiment [Hz].
STUDY_MODEL_HZ = (182.0, 781.0)
STUDY_EXPERIMENT_HZ = (195.0, 747.0)

#: Fitted by ``calibrate(kind="extra-mass")`` on the default design (the test re-fits).
CALIBRATED_STIFFNESS_SCALE = 0.0642056
CALIBRATED_EXTRA_MASS_KG = 6.74058
#: Fitted by ``calibrate(kind="end-support")``: the alternative reading.
SUPPORT_CALIBRATED_STIFFNESS_SCALE = 0.0115342
SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M = 3.27111e5


@dataclass(frozen=True)
class Preset:
    """A named modelling choice with its justification."""

    name: str
    summary: str
    options: ModelOptions

    def options_for(self, form: Form | None = None, **changes: object) -> ModelOptions:
        """The preset's options, optionally in another form or with changes."""
        options = self.options if form is None else replace(self.options, form=form)
        return replace(options, **changes) if changes else options  # type: ignore[arg-type]


#: Default damping of every preset (docs/frf.md): structural Rayleigh damping of
#: the screw, ``a M_beam`` with ``a = 45 1/s``, and viscous contact damping of 2 % at
#: 781 Hz, ``c = 2 (0.02) k_t / (2 pi 781 Hz)``.  The study gives no damping; these
#: give both analysed modes of the calibrated preset about 2 % modal damping, a
#: typical value for preloaded screw drives, so that FRF peaks are finite.
DEFAULT_DAMPING = DampingSpec(
    rayleigh_mass_per_s=45.0, rayleigh_stiffness_s=0.0, contact_damping_ratio=0.02, contact_reference_hz=781.0
)


def _study_options() -> ModelOptions:
    return ModelOptions(form="study", beam_theory="timoshenko", damping=DEFAULT_DAMPING)


def study_frequencies_hz(design: PRSADesign, options: ModelOptions) -> tuple[float, float]:
    """(f1, f2) as the study defines them: lowest elastic mode and lowest axial mode."""
    from .linear import build_linear_model, solve_modes

    result = solve_modes(build_linear_model(design, options), 16)
    elastic = result.elastic
    axial = result.first_of("axial")
    if elastic.size == 0 or axial is None:
        raise RuntimeError("no elastic or no axial mode among the lowest 16 modes")
    return float(result.frequencies_hz[elastic[0]]), float(result.frequencies_hz[axial])


CalibrationKind = Literal["extra-mass", "end-support"]


def _calibration_options(base: ModelOptions, kind: CalibrationKind, kappa: float, second: float) -> ModelOptions:
    if kind == "extra-mass":
        return replace(base, stiffness_scale=kappa, extra_mass_kg=second)
    if kind == "end-support":
        return replace(
            base, stiffness_scale=kappa, left_end=EndSupport("elastic", lateral_stiffness_n_per_m=second)
        )
    raise ValueError(f"calibration kind must be 'extra-mass' or 'end-support', got {kind!r}")


def calibrate(
    design: PRSADesign | None = None,
    kind: CalibrationKind = "extra-mass",
    targets_hz: tuple[float, float] = STUDY_MODEL_HZ,
    base: ModelOptions | None = None,
) -> tuple[float, float]:
    """Fit the two calibration scalars so that (f1, f2) = ``targets_hz``.

    ``kind="extra-mass"``: (stiffness_scale, extra_mass_kg);
    ``kind="end-support"``: (stiffness_scale, lateral stiffness of an elastic
    support at the screw end z = 0 [N/m]).  Solves the two equations
    ``log(f_i / f_i,target) = 0`` in the logarithms of the scalars with Powell's
    hybrid method (``scipy.optimize.root``); each evaluation is one eigen-solve.
    """
    design = PRSADesign() if design is None else design
    base = _study_options() if base is None else base
    start = {"extra-mass": (0.06, 6.0), "end-support": (0.0115, 3.0e5)}[kind]

    def residual(x: np.ndarray) -> list[float]:
        options = _calibration_options(base, kind, math.exp(x[0]), math.exp(x[1]))
        f1, f2 = study_frequencies_hz(design, options)
        return [math.log(f1 / targets_hz[0]), math.log(f2 / targets_hz[1])]

    solution = scipy.optimize.root(residual, np.log(start), method="hybr", options={"xtol": 1e-9})
    if not solution.success or np.max(np.abs(solution.fun)) > 1e-6:
        raise RuntimeError(f"calibration ({kind}) did not converge: {solution.message}")
    return float(math.exp(solution.x[0])), float(math.exp(solution.x[1]))


PRESETS: dict[str, Preset] = {}


def _register() -> None:
    study = _study_options()
    PRESETS["study"] = Preset(
        "study",
        "The study's model: 97 Timoshenko elements, Hertz series springs at the 5 kN preload, "
        "rollers and nut lumped on the engaged nodes, free ends.",
        study,
    )
    PRESETS["study-calibrated"] = Preset(
        "study-calibrated",
        "The study's model with a stiffness scale and an extra lumped mass fitted once to 182 / 781 Hz.",
        _calibration_options(study, "extra-mass", CALIBRATED_STIFFNESS_SCALE, CALIBRATED_EXTRA_MASS_KG),
    )
    PRESETS["study-calibrated-support"] = Preset(
        "study-calibrated-support",
        "Alternative reading: the study's model with physical masses, a stiffness scale and a soft "
        "lateral support at the screw end z = 0, fitted once to 182 / 781 Hz.",
        _calibration_options(
            study, "end-support", SUPPORT_CALIBRATED_STIFFNESS_SCALE, SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M
        ),
    )


def get_preset(name: str) -> Preset:
    """Preset by name; ValueError listing the known names otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None


_register()
