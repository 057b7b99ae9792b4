"""The physical presets: no fitted scalar, and why physical-identified is not offered."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mbs_models.contacts import build_contacts
from mbs_models.parameters import PRSADesign
from mbs_models.presets import (
    PHYSICAL_IDENTIFIED_UNAVAILABLE,
    PRESETS,
    get_preset,
    identify_support,
    physical_options,
    swing_and_axial_hz,
)
from mbs_models.supports import SUPPORT_FIELDS, resolve_supports
from mbs_models.tooth_springs import tooth_springs


def test_physical_has_no_fitted_scalar_and_the_calibrated_ones_say_theirs():
    assert PRESETS["physical"].fitted_parameters() == []
    assert PRESETS["study"].fitted_parameters() == []
    names = [p["name"] for p in PRESETS["study-calibrated"].fitted_parameters()]
    assert names == ["stiffness_scale", "extra_mass_kg"]
    options = PRESETS["physical"].options
    assert options.stiffness_scale == 1.0 and options.extra_mass_kg == 0.0 and options.tooth == "closed-form"


def test_physical_model_carries_the_design_supports_and_teeth():
    design = PRSADesign()
    options = resolve_supports(design, physical_options())
    assert options.left_end.axial_stiffness_n_per_m == design.screw_bearing_axial_stiffness_n_per_m
    assert options.left_end.lateral_stiffness_n_per_m == design.screw_bearing_radial_stiffness_n_per_m
    assert options.housing_axial_stiffness_n_per_m == design.nut_housing_axial_stiffness_n_per_m
    assert options.mount_spin_stiffness_n_m_per_rad == design.nut_housing_spin_stiffness_n_m_per_rad
    contacts = build_contacts(design, physical_options())
    springs = tooth_springs(replace(design, tooth_compliance="closed-form"))
    # per-thread contacts: the tooth spring of one contact is in series with each side
    np.testing.assert_allclose(contacts.screw_linear_n_per_m, springs.screw_side_n_per_m, rtol=1e-12)
    hertz = design.thread_meshing().screw_side.tangent_stiffness_n_per_m(design.thread_normal_preload_n)
    np.testing.assert_allclose(contacts.screw_tangent_n_per_m,
                               1.0 / (1.0 / hertz + 1.0 / springs.screw_side_n_per_m), rtol=1e-12)


def test_identification_finds_a_reachable_target():
    """The identification itself works where a target is reachable: put f1 of a stiffer
    nut tilt back by identifying the tilt from the f1 it gives."""
    design = PRSADesign()
    field = "nut_housing_tilt_stiffness_n_m_per_rad"
    truth = 2.0e4
    f1, _ = swing_and_axial_hz(design, replace(physical_options(), support_overrides=((field, truth),)))
    found = identify_support(field, ("f1", f1), design, bounds=(1e2, 1e6))
    assert found == pytest.approx(truth, rel=1e-6)


def test_physical_identified_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="no single support parameter"):
        get_preset("physical-identified")
    assert "physical-identified" not in PRESETS
    with pytest.raises(ValueError, match="no nut_housing_tilt"):
        identify_support("nut_housing_tilt_stiffness_n_m_per_rad", ("f1", 195.0))


@pytest.mark.slow
@pytest.mark.parametrize("field", SUPPORT_FIELDS)
def test_no_single_support_reaches_the_studys_frequencies(field):
    """The statement of PHYSICAL_IDENTIFIED_UNAVAILABLE, support by support, over the
    field's whole range (21 values, evenly spaced in the logarithm)."""
    design = PRSADesign()
    from mbs_models.parameter_ranges import RANGES

    low, high = RANGES[field].low, RANGES[field].high
    f1s, f2s = [], []
    for value in np.geomspace(low, high, 21):
        f1, f2 = swing_and_axial_hz(design, replace(physical_options(), support_overrides=((field, float(value)),)))
        f1s.append(f1)
        f2s.append(f2)
    assert min(f1s) > 300.0 and min(f2s) > 3800.0, (field, min(f1s), min(f2s))
    assert "300 Hz" in PHYSICAL_IDENTIFIED_UNAVAILABLE and "3800 Hz" in PHYSICAL_IDENTIFIED_UNAVAILABLE
