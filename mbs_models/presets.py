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

``study-literal``
    The study's text read literally (``spring_model = "study-literal"``): at every
    engaged thread node ONE spring of the study's own K_H (its deformation
    formula, the secant ``F / delta`` of screw and nut sides in series) acting
    axially and in both lateral directions on the screw axis, and "additional
    mass elements" on the engaged nodes.  The study gives neither the spring
    scale nor the mass; both are fitted to 182 / 781 Hz (two scalars).  It shows
    what the study can have computed: its K_H scaled by 0.136 and 2.29 kg of mass
    elements (the rollers and nut weigh 0.78 kg).

``rig-mass``
    A physical reading of the extra mass: the nut as a rigid body (mass and
    rotary inertia) on the nut side of the springs, held by a stiff housing; the
    stiffness scale (a support path softer than Hertz); and the moving mass of
    the rig on the screw's axial path -- exciter armature, force sensor, preload
    device -- at the screw end z = 0, coupled axially only (through a stinger:
    axially stiff, laterally compliant, so that its rotary inertia does not act
    on the screw).  Two scalars fitted: the scale and the rig mass.

``nut-housing``
    A physical reading of the compliance: physical Hertz threads (scale 1),
    physical masses, the nut as a rigid body on a housing whose axial and
    tilting stiffness are fitted to 182 / 781 Hz.  The fit needs a housing tilt
    stiffness of about 6e3 N m/rad, 50 times softer than the threads' own tilt
    stiffness -- docs/model.md discusses why no real nut housing is that soft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Literal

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
#: Fitted by ``calibrate(kind="literal")``: scale on the study's K_H, mass elements [kg].
LITERAL_STIFFNESS_SCALE = 0.136431
LITERAL_ADDED_MASS_KG = 2.29421
#: Fitted by ``calibrate(kind="rig-mass")``: stiffness scale, rig mass at z = 0 [kg].
RIG_STIFFNESS_SCALE = 0.0466476
RIG_MASS_KG = 4.22399
#: Fitted by ``calibrate(kind="nut-housing")``: housing tilt [N m/rad] and axial [N/m] stiffness.
HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD = 6041.54
HOUSING_AXIAL_STIFFNESS_N_PER_M = 3.56651e7
#: A nut housing stiff against the (calibrated) threads: the nut's mass and inertia
#: on the nut side without a housing mode in the band.
STIFF_HOUSING = {"nut": "rigid", "nut_mount_stiffness_n_per_m": 1.0e12, "nut_mount_rotational_stiffness_n_m_per_rad": 1.0e9}


@dataclass(frozen=True)
class FittedParameter:
    """A scalar of a preset fitted to a measured or published frequency.

    Attributes
    ----------
    name : str
        The ``ModelOptions`` field (or design field) that holds it.
    value : float
        In the field's SI unit.
    fitted_to : str
        What it was fitted to (e.g. "f1 = 182 Hz and f2 = 781 Hz, the study's model").
    """

    name: str
    value: float
    fitted_to: str

    def to_dict(self) -> dict[str, object]:
        return {"name": self.name, "value": self.value, "fitted_to": self.fitted_to}


#: What the study presets' scalars are fitted to.
STUDY_MODEL_TARGET = "f1 = 182 Hz and f2 = 781 Hz (the study's model frequencies)"


@dataclass(frozen=True)
class Preset:
    """A named modelling choice with its justification and the scalars it fitted."""

    name: str
    summary: str
    options: ModelOptions
    fitted: tuple[FittedParameter, ...] = ()

    def fitted_parameters(self) -> list[dict[str, object]]:
        """``fitted_parameters`` of every preset's JSON (empty for a preset with none)."""
        return [item.to_dict() for item in self.fitted]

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


CalibrationKind = Literal["extra-mass", "end-support", "literal", "rig-mass", "nut-housing"]
CALIBRATION_KINDS: tuple[str, ...] = ("extra-mass", "end-support", "literal", "rig-mass", "nut-housing")


def _calibration_options(base: ModelOptions, kind: CalibrationKind, first: float, second: float) -> ModelOptions:
    """The options of a calibration kind with its two scalars (``calibrate``)."""
    if kind == "extra-mass":
        return replace(base, stiffness_scale=first, extra_mass_kg=second)
    if kind == "end-support":
        return replace(
            base, stiffness_scale=first, left_end=EndSupport("elastic", lateral_stiffness_n_per_m=second)
        )
    if kind == "literal":
        return replace(base, spring_model="study-literal", stiffness_scale=first, added_mass_kg=second)
    if kind == "rig-mass":
        return replace(base, stiffness_scale=first, rig_mass_kg=second)
    if kind == "nut-housing":
        return replace(
            base, stiffness_scale=1.0, nut_mount_rotational_stiffness_n_m_per_rad=first, nut_housing_axial_stiffness_n_per_m=second
        )
    raise ValueError(f"calibration kind = {kind!r} is unknown; allowed {', '.join(CALIBRATION_KINDS)}")


def calibration_base(kind: CalibrationKind) -> ModelOptions:
    """The fixed part of each calibration's options (the study form with the
    default damping; ``rig-mass``: the nut as a body on a stiff housing, the rig
    mass coupled axially; ``nut-housing``: the nut as a body)."""
    study = _study_options()
    if kind == "rig-mass":
        return replace(study, rig_coupling="axial", **STIFF_HOUSING)  # type: ignore[arg-type]
    if kind == "nut-housing":
        return replace(study, nut="rigid")
    return study


def calibrate(
    design: PRSADesign | None = None,
    kind: CalibrationKind = "extra-mass",
    targets_hz: tuple[float, float] = STUDY_MODEL_HZ,
    base: ModelOptions | None = None,
) -> tuple[float, float]:
    """Fit the two calibration scalars so that (f1, f2) = ``targets_hz``.

    ``kind="extra-mass"``: (stiffness_scale, extra_mass_kg);
    ``kind="end-support"``: (stiffness_scale, lateral stiffness of an elastic
    support at the screw end z = 0 [N/m]);
    ``kind="literal"``: (scale on the study's K_H, the mass of the study's
    "additional mass elements" [kg]) with ``spring_model = "study-literal"``;
    ``kind="rig-mass"``: (stiffness_scale, rig_mass_kg) -- ``base`` says how the rig
    mass is coupled and where the nut is;
    ``kind="nut-housing"``: (rotational, axial stiffness of the nut's housing
    [N m/rad, N/m]) with physical Hertz threads (scale 1) and the nut as a body.
    Solves the two equations
    ``log(f_i / f_i,target) = 0`` in the logarithms of the scalars with Powell's
    hybrid method (``scipy.optimize.root``); each evaluation is one eigen-solve.
    """
    if kind not in CALIBRATION_KINDS:
        raise ValueError(f"calibration kind = {kind!r} is unknown; allowed {', '.join(CALIBRATION_KINDS)}")
    design = PRSADesign() if design is None else design
    base = calibration_base(kind) if base is None else base
    start = {
        "extra-mass": (0.06, 6.0),
        "end-support": (0.0115, 3.0e5),
        "literal": (0.12, 2.5),
        "rig-mass": (0.065, 7.0),
        "nut-housing": (6.0e3, 3.0e7),
    }[kind]

    def residual(x: np.ndarray) -> list[float]:
        options = _calibration_options(base, kind, math.exp(x[0]), math.exp(x[1]))
        f1, f2 = study_frequencies_hz(design, options)
        return [math.log(f1 / targets_hz[0]), math.log(f2 / targets_hz[1])]

    logs = solve_two_scalars(residual, np.log(start), f"calibration ({kind})")
    return float(math.exp(logs[0])), float(math.exp(logs[1]))


def solve_two_scalars(residual: Callable[[np.ndarray], list[float]], start: np.ndarray, what: str = "fit") -> np.ndarray:
    """Root of two equations in two unknowns: Powell's hybrid method
    (``scipy.optimize.root``), then, if it stalls (the eigenvalues' round-off of
    ~1e-9 spoils its forward-difference Jacobian), Newton's method with a
    central-difference Jacobian (step 1e-4) and step halving.  RuntimeError if
    neither brings the residual below 1e-6."""
    solution = scipy.optimize.root(residual, np.asarray(start, dtype=float), method="hybr", options={"xtol": 1e-9})
    if solution.success and np.max(np.abs(solution.fun)) <= 1e-6:
        return np.asarray(solution.x, dtype=float)
    x = np.asarray(start, dtype=float)
    r = np.asarray(residual(x))
    for _ in range(40):
        if np.max(np.abs(r)) <= 1e-9:
            break
        jac = np.empty((2, 2))
        for j in range(2):
            step = np.zeros(2)
            step[j] = 1e-4
            jac[:, j] = (np.asarray(residual(x + step)) - np.asarray(residual(x - step))) / 2e-4
        delta = np.linalg.solve(jac, -r)
        scale = 1.0
        while scale > 1e-3:
            trial = x + scale * delta
            r_trial = np.asarray(residual(trial))
            if np.max(np.abs(r_trial)) < np.max(np.abs(r)):
                x, r = trial, r_trial
                break
            scale *= 0.5
        else:
            break
    if np.max(np.abs(r)) > 1e-6:
        raise RuntimeError(f"{what} did not converge: residual {np.max(np.abs(r)):.2g} ({solution.message})")
    return x


def physical_options() -> ModelOptions:
    """The ``physical`` preset's options: no fitted scalar.

    The roller form (each roller a rigid body with its physical mass and inertia, its own
    screw-side and nut-side contacts), physical Hertz contacts (scale 1) in series with the
    closed-form tooth and ring springs, the design's supports (the screw's thrust bearing at
    z = 0, the far end free, the nut a rigid body with its own mass on its housing:
    :func:`mbs_models.supports.resolve_supports`), the default damping, and the Exudyn model
    at the assembled preloaded state (``preload_state = "assembled"``: the supports unloaded at
    the preload, as in the linear model and the harmonic balance; with ``"rigid-body"`` the
    bearing-housing loop would take part of the dead preload).
    """
    return ModelOptions(form="roller", beam_theory="timoshenko", damping=DEFAULT_DAMPING, nut="rigid",
                        tooth="closed-form", supports="design", preload_state="assembled")


#: The one support parameter of ``physical-identified`` and what it is identified from:
#: the nut housing's tilt stiffness -- the least known link (no catalogue gives the tilt
#: stiffness of a nut flange bolted to a carriage or test base; bearings have datasheets,
#: the thread contacts and teeth are computed) -- from the study's measured f1 = 195 Hz,
#: the swing of the screw about the nut, which the tilt of the nut's mount sets.
IDENTIFIED_FIELD = "nut_housing_tilt_stiffness_n_m_per_rad"
IDENTIFIED_TARGET = ("f1", 195.0)
#: Identified by :func:`identify_support` on the default design (the test re-identifies);
#: NaN: no single support parameter reaches the target (then the preset is not offered).
IDENTIFIED_VALUE = float("nan")
#: Why ``physical-identified`` is not offered on the default design (measured by
#: :func:`identify_support` over every support field's whole range; docs/stiffness_chain.md).
PHYSICAL_IDENTIFIED_UNAVAILABLE = (
    "physical-identified cannot be built for this design: no single support parameter of the physical model "
    "reaches a measured frequency of the study (f1 = 195 Hz: the lowest lateral mode stays above 300 Hz, "
    "f2 = 747 Hz: the axial mode above 3800 Hz, over the whole range of each support); the thread path itself is several times "
    "stiffer than the study's frequencies imply (docs/stiffness_chain.md); use --preset physical"
)


def swing_and_axial_hz(design: PRSADesign, options: ModelOptions, count: int = 24) -> tuple[float, float]:
    """(f1, f2) of a model with bodies for rollers and nut: the lowest mode of the screw
    moving laterally (labelled swing or lateral: the study's first mode, the screw swinging
    about the nut) and the lowest axial mode.

    With the nut as a body on its housing, modes of the nut alone (rocking, spinning on
    its mount) can lie below the swing; the study's f1 is the swing, so it is found by its
    label, not as the lowest elastic mode (:func:`study_frequencies_hz`)."""
    from .linear import build_linear_model, solve_modes

    result = solve_modes(build_linear_model(design, options), count)
    lateral = [i for i in (result.first_of("swing"), result.first_of("lateral")) if i is not None]
    axial = result.first_of("axial")
    if not lateral or axial is None:
        raise RuntimeError(f"no swing or lateral mode, or no axial mode, among the lowest {count} modes")
    return float(result.frequencies_hz[min(lateral)]), float(result.frequencies_hz[axial])


def identify_support(
    field_name: str = IDENTIFIED_FIELD,
    target: tuple[str, float] = IDENTIFIED_TARGET,
    design: PRSADesign | None = None,
    bounds: tuple[float, float] | None = None,
) -> float:
    """The value of ONE design support field that puts ``target`` = (``"f1"`` or ``"f2"``,
    frequency [Hz]; :func:`swing_and_axial_hz`) on the ``physical`` model (Brent's method on the logarithm of the
    value, each evaluation one eigen-solve).  ``bounds`` default: the field's allowed range.
    ValueError (naming the field, the frequencies at the bounds) when no value in the bounds
    gives the target: then no single value of that support can reach it.
    """
    from .parameter_ranges import RANGES
    from .supports import SUPPORT_FIELDS

    if field_name not in SUPPORT_FIELDS:
        raise ValueError(f"field = {field_name!r} is not a support field; allowed {', '.join(SUPPORT_FIELDS)}")
    which, target_hz = target
    if which not in ("f1", "f2") or not target_hz > 0.0:
        raise ValueError(f"target = {target!r}; allowed ('f1' or 'f2', frequency > 0 Hz)")
    design = PRSADesign() if design is None else design
    options = physical_options()
    low, high = bounds if bounds is not None else (RANGES[field_name].low, RANGES[field_name].high)
    low, high = low * (1.0 + 1e-9), high * (1.0 - 1e-9)  # exp(log(x)) stays inside the range
    index = 0 if which == "f1" else 1

    def residual(log_value: float) -> float:
        changed = replace(options, support_overrides=((field_name, math.exp(log_value)),))
        return math.log(swing_and_axial_hz(design, changed)[index] / target_hz)

    r_low, r_high = residual(math.log(low)), residual(math.log(high))
    if r_low * r_high > 0.0:
        f_low, f_high = target_hz * math.exp(r_low), target_hz * math.exp(r_high)
        raise ValueError(
            f"no {field_name} in [{low:.3g}, {high:.3g}] gives {which} = {target_hz:g} Hz: the physical model's "
            f"{which} runs from {f_low:.4g} to {f_high:.4g} Hz over that range"
        )
    root = scipy.optimize.brentq(residual, math.log(low), math.log(high), xtol=1e-10, rtol=1e-10)
    return float(math.exp(root))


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
        (FittedParameter("stiffness_scale", CALIBRATED_STIFFNESS_SCALE, STUDY_MODEL_TARGET),
         FittedParameter("extra_mass_kg", CALIBRATED_EXTRA_MASS_KG, STUDY_MODEL_TARGET)),
    )
    PRESETS["study-calibrated-support"] = Preset(
        "study-calibrated-support",
        "Alternative reading: the study's model with physical masses, a stiffness scale and a soft "
        "lateral support at the screw end z = 0, fitted once to 182 / 781 Hz.",
        _calibration_options(
            study, "end-support", SUPPORT_CALIBRATED_STIFFNESS_SCALE, SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M
        ),
        (FittedParameter("stiffness_scale", SUPPORT_CALIBRATED_STIFFNESS_SCALE, STUDY_MODEL_TARGET),
         FittedParameter("left_end.lateral_stiffness_n_per_m", SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M,
                         STUDY_MODEL_TARGET)),
    )
    PRESETS["study-literal"] = Preset(
        "study-literal",
        "The study's text read literally: one spring of the study's own K_H per engaged node, axially and "
        "in both lateral directions on the axis; its scale and the mass elements fitted to 182 / 781 Hz.",
        _calibration_options(calibration_base("literal"), "literal", LITERAL_STIFFNESS_SCALE, LITERAL_ADDED_MASS_KG),
        (FittedParameter("stiffness_scale", LITERAL_STIFFNESS_SCALE, STUDY_MODEL_TARGET),
         FittedParameter("added_mass_kg", LITERAL_ADDED_MASS_KG, STUDY_MODEL_TARGET)),
    )
    PRESETS["rig-mass"] = Preset(
        "rig-mass",
        "Physical masses, the nut as a body on a stiff housing, a stiffness scale and the rig's moving mass "
        "(exciter armature, force sensor, preload device) on the axial path at z = 0, fitted to 182 / 781 Hz.",
        _calibration_options(calibration_base("rig-mass"), "rig-mass", RIG_STIFFNESS_SCALE, RIG_MASS_KG),
        (FittedParameter("stiffness_scale", RIG_STIFFNESS_SCALE, STUDY_MODEL_TARGET),
         FittedParameter("rig_mass_kg", RIG_MASS_KG, STUDY_MODEL_TARGET)),
    )
    PRESETS["physical"] = Preset(
        "physical",
        "Predictive, no fitted scalar: rollers and nut as bodies with physical masses, physical Hertz contacts in "
        "series with the closed-form tooth and ring springs, the design's catalogue-typical supports.",
        physical_options(),
    )
    if math.isfinite(IDENTIFIED_VALUE):
        PRESETS["physical-identified"] = Preset(
            "physical-identified",
            f"The physical preset with ONE support parameter ({IDENTIFIED_FIELD}) identified from the study's "
            f"measured {IDENTIFIED_TARGET[0]} = {IDENTIFIED_TARGET[1]:g} Hz; the other frequency is predicted.",
            replace(physical_options(), support_overrides=((IDENTIFIED_FIELD, IDENTIFIED_VALUE),)),
            (FittedParameter(IDENTIFIED_FIELD, IDENTIFIED_VALUE,
                             f"{IDENTIFIED_TARGET[0]} = {IDENTIFIED_TARGET[1]:g} Hz (the study's experiment)"),),
        )
    PRESETS["nut-housing"] = Preset(
        "nut-housing",
        "Physical Hertz threads and masses, the nut as a body on a housing whose tilt and axial stiffness "
        "are fitted to 182 / 781 Hz.",
        _calibration_options(
            calibration_base("nut-housing"), "nut-housing", HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD, HOUSING_AXIAL_STIFFNESS_N_PER_M
        ),
        (FittedParameter("nut_mount_rotational_stiffness_n_m_per_rad", HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD,
                         STUDY_MODEL_TARGET),
         FittedParameter("nut_housing_axial_stiffness_n_per_m", HOUSING_AXIAL_STIFFNESS_N_PER_M, STUDY_MODEL_TARGET)),
    )


def get_preset(name: str) -> Preset:
    """Preset by name; ValueError listing the known names otherwise (and saying why a
    preset the issues name is not offered)."""
    try:
        return PRESETS[name]
    except KeyError:
        if name == "physical-identified" and name not in PRESETS:
            raise ValueError(PHYSICAL_IDENTIFIED_UNAVAILABLE) from None
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None


_register()
