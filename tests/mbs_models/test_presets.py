"""Presets: the calibrated scalars are reproduced by re-fitting."""

import pytest

from mbs_models import PRSADesign
from mbs_models.presets import (
    CALIBRATED_EXTRA_MASS_KG,
    CALIBRATED_STIFFNESS_SCALE,
    HOUSING_AXIAL_STIFFNESS_N_PER_M,
    HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD,
    LITERAL_ADDED_MASS_KG,
    LITERAL_STIFFNESS_SCALE,
    PRESETS,
    RIG_MASS_KG,
    RIG_STIFFNESS_SCALE,
    STUDY_MODEL_HZ,
    SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M,
    SUPPORT_CALIBRATED_STIFFNESS_SCALE,
    calibrate,
    get_preset,
    study_frequencies_hz,
)


@pytest.mark.parametrize(
    "kind, expected",
    [
        ("extra-mass", (CALIBRATED_STIFFNESS_SCALE, CALIBRATED_EXTRA_MASS_KG)),
        ("end-support", (SUPPORT_CALIBRATED_STIFFNESS_SCALE, SUPPORT_CALIBRATED_LATERAL_STIFFNESS_N_PER_M)),
        ("literal", (LITERAL_STIFFNESS_SCALE, LITERAL_ADDED_MASS_KG)),
        ("rig-mass", (RIG_STIFFNESS_SCALE, RIG_MASS_KG)),
        ("nut-housing", (HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD, HOUSING_AXIAL_STIFFNESS_N_PER_M)),
    ],
)
def test_refit_reproduces_constants(kind, expected):
    assert calibrate(kind=kind) == pytest.approx(expected, rel=2e-5)


@pytest.mark.parametrize("name", ["study-calibrated", "study-calibrated-support", "study-literal", "rig-mass", "nut-housing"])
def test_calibrated_presets_hit_targets(name):
    f1, f2 = study_frequencies_hz(PRSADesign(), get_preset(name).options)
    assert (f1, f2) == pytest.approx(STUDY_MODEL_HZ, rel=1e-5)


def test_study_preset_is_pure_hertz():
    options = get_preset("study").options
    assert options.stiffness_scale == 1.0 and options.extra_mass_kg == 0.0
    assert options.left_end.kind == "free" and options.right_end.kind == "free"
    f1, f2 = study_frequencies_hz(PRSADesign(), options)
    # the described model does not give 182 / 781 Hz: by factors of more than 3 and 8 (581 / 6633 Hz;
    # the rigid-screw closed forms of test_linear bound them from above)
    assert f1 > 3 * STUDY_MODEL_HZ[0] and f2 > 8 * STUDY_MODEL_HZ[1]


def test_unknown_preset():
    with pytest.raises(ValueError, match="known: study"):
        get_preset("nope")
    assert set(PRESETS) >= {"study", "study-calibrated", "study-calibrated-support", "study-literal", "rig-mass", "nut-housing"}
    with pytest.raises(ValueError, match="calibration kind = 'magic' is unknown"):
        calibrate(kind="magic")  # type: ignore[arg-type]


def test_physical_presets_use_physical_parts():
    """The physical readings keep every mass physical (no lumped extra mass), the
    nut a body with its rotary inertia; the rig mass acts axially only."""
    from mbs_models.linear import build_linear_model, default_added_mass_kg

    design = PRSADesign()
    for name in ("rig-mass", "nut-housing"):
        options = get_preset(name).options
        assert options.nut == "rigid" and options.extra_mass_kg == 0.0
        assert default_added_mass_kg(design, options) == pytest.approx(design.roller_count * design.roller_mass_kg)
        model = build_linear_model(design, options)
        block = model.layout.nut_slice
        j_a, j_t = design.nut_inertia_kg_m2
        assert model.mass[block, block].diagonal() == pytest.approx([design.nut_mass_kg] * 3 + [j_t, j_t, j_a])
    assert get_preset("rig-mass").options.rig_coupling == "axial"
    assert get_preset("nut-housing").options.stiffness_scale == 1.0
