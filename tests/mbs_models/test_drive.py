"""The drive train: torsion through the lead, the motor and its coupling in the linear model.

The default model is today's (no new DOF, no new energy group); the new DOF follow from
the helicoid identity; the axial-torsional mode matches the closed-form two-mass system
in the limit where it applies (docs/actuator.md, "Verification").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_models.beam import BeamSection
from mbs_models.drive import (
    DriveTrain,
    lead_parameter_m,
    reflected_mass_kg,
    screw_polar_inertia_kg_m2,
    thread_leads_m,
    two_mass_frequencies_hz,
)
from mbs_models.linear import build_linear_model, default_added_mass_kg, solve_modes, torsion_label
from mbs_models.options import EndSupport, ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.presets import get_preset

DESIGN = PRSADesign()
H = lead_parameter_m(thread_leads_m(DESIGN)[0])
J_SCREW = screw_polar_inertia_kg_m2(DESIGN)


def axial_thread_stiffness(model) -> float:
    c = model.contacts
    return float(np.sum(c.series_tangent_n_per_m * c.normals[:, 2] ** 2))


def first_labelled(result, prefix: str) -> int:
    return next(i for i, label in enumerate(result.labels) if label.startswith(prefix))


# -- design data and closed forms ---------------------------------------------------------------
@pytest.mark.parametrize("field, value, fragment", [
    ("motor_inertia_kg_m2", 0.0, "allowed (0, 1] kg m^2"),
    ("motor_inertia_kg_m2", -1e-4, "allowed (0, 1] kg m^2"),
    ("motor_inertia_kg_m2", math.nan, "allowed (0, 1]"),
    ("coupling_stiffness_n_m_per_rad", 0.0, "allowed (0, 1e+09] N m/rad"),
    ("coupling_stiffness_n_m_per_rad", -5.0, "allowed (0, 1e+09] N m/rad"),
    ("screw_lock_stiffness_n_m_per_rad", 0.0, "allowed (0, 1e+09]"),
    ("driven", "carrier", "allowed screw, nut"),
    ("end", "middle", "allowed left, right"),
])
def test_bad_drive_data_is_refused_naming_the_field(field, value, fragment):
    with pytest.raises(ValueError) as info:
        DriveTrain(**{field: value})
    assert f"drive.{field.split('_kg')[0].split('_n_m')[0]}" in str(info.value) and fragment in str(info.value)


def test_the_issue_numbers():
    """1e-4 kg m^2 through 5 mm is about 158 kg; the screw's own 3.8e-5 kg m^2 through its
    2 mm lead about 380 kg, some 540 times its mass."""
    assert reflected_mass_kg(1e-4, 5e-3) == pytest.approx(157.9, abs=0.1)
    assert thread_leads_m(DESIGN) == pytest.approx((2e-3, 0.4e-3, 2e-3))
    assert J_SCREW == pytest.approx(3.84e-5, rel=0.01)
    m_eq = reflected_mass_kg(J_SCREW, 2e-3)
    assert m_eq == pytest.approx(380, rel=0.01)
    assert m_eq / DESIGN.screw_mass_kg == pytest.approx(540, rel=0.01)


def test_two_mass_closed_form():
    low, high = two_mass_frequencies_hz(2.0, 3.0, 600.0)  # free-free: 0 and sqrt(k (1/m1 + 1/m2))
    assert low == 0.0 and high == pytest.approx(math.sqrt(600.0 * (1 / 2 + 1 / 3)) / (2 * math.pi))
    low, high = two_mass_frequencies_hz(1.0, 1.0, 1.0, 1.0)
    assert (2 * math.pi * low) ** 2 == pytest.approx((3 - math.sqrt(5)) / 2)


# -- the default model is unchanged ---------------------------------------------------------------
@pytest.mark.parametrize("form", ["study", "roller"])
def test_without_torsion_nothing_is_added(form):
    model = build_linear_model(DESIGN, ModelOptions(form=form))
    assert model.layout.torsion_nodes == 0 and model.layout.motor_index is None
    assert model.dof_count == (490 if form == "study" else 490 + 66)
    assert set(solve_modes(model, 4).energy) == {"lateral", "axial", "rotation", "rollers", "nut"}
    assert not ModelOptions().has_torsion


def test_torsion_only_adds_its_block():
    """With torsion the old DOF keep their matrices except through the lead terms: the
    translational-and-tilt block of the stiffness is today's."""
    options = get_preset("study-calibrated").options
    base = build_linear_model(DESIGN, options)
    torsion = build_linear_model(DESIGN, options.with_(torsion=True))
    n = base.layout.total
    assert torsion.layout.total == n + base.mesh.node_count
    assert np.array_equal(torsion.stiffness[:n, :n], base.stiffness) and np.array_equal(torsion.mass[:n, :n], base.mass)


# -- torsion alone --------------------------------------------------------------------------------
def test_bare_screw_torsion_against_the_free_free_shaft():
    """f_1 = (1 / 2 L) sqrt(G / rho) for the free screw (consistent-mass elements: +0.06 %)."""
    result = solve_modes(build_linear_model(DESIGN, ModelOptions(bare=True, torsion=True)), 12)
    i = first_labelled(result, "torsional")
    material = DESIGN.screw_material
    closed = math.sqrt(material.shear_modulus_pa / material.density_kg_per_m3) / (2 * DESIGN.screw_length_m)
    assert result.frequencies_hz[i] == pytest.approx(closed, rel=1e-3)
    assert result.labels.count("rigid-body") == 6  # five as before plus the rotation about the axis


def test_the_helical_motion_is_free():
    """A screw free at both ends may roll through the held nut: u = h phi (the helicoid
    identity) is a rigid-body mode, and it is exactly that motion."""
    model = build_linear_model(DESIGN, get_preset("study").options.with_(torsion=True))
    result = solve_modes(model, 3)
    assert result.labels[0] == "rigid-body"
    shape = result.shapes[:, 0]
    t = model.layout.torsion_slice
    uz = shape[2: model.layout.screw_dofs: 5]
    phi = shape[t]
    assert np.max(np.abs(uz)) > 0.0
    assert np.allclose(uz, H * phi, rtol=1e-6, atol=1e-9 * np.max(np.abs(uz)))


# -- the axial-torsional mode against the two-mass system ---------------------------------------------
@pytest.mark.parametrize("form, extra_kg, motor, coupling, tolerance", [
    ("study", 6.7, 1e-4, 1e4, 0.2),     # the calibrated preset with the default drive: -0.13 %
    ("study", 400.0, 1e-5, 1e6, 0.05),  # axial mass comparable to the reflected inertia: -0.016 %
    ("study", 400.0, 1e-4, 1e4, 0.15),  # -0.10 %
    ("roller", 400.0, 1e-5, 1e6, 0.05),  # -0.019 %
])
def test_screw_rolling_through_the_nut_is_the_two_mass_system(form, extra_kg, motor, coupling, tolerance):
    """The screw free axially (the study's free ends) rolls through the held nut: the axial
    mass of screw and lumped masses against the motor and screw inertia through the lead,
    on the threads' axial stiffness, ``w^2 = K (1/m + h^2 / (J_m + J_s))`` -- within 0.5 %
    (measured: the tolerances in %), where the locked-torsion model is 36 % off."""
    options = get_preset("study-calibrated").options_for(form, extra_mass_kg=extra_kg,
                                                         drive=DriveTrain("screw", motor, coupling))
    model = build_linear_model(DESIGN, options)
    result = solve_modes(model, 16)
    m_axial = DESIGN.screw_mass_kg + default_added_mass_kg(DESIGN, options)
    closed = two_mass_frequencies_hz((motor + J_SCREW) / H**2, m_axial, axial_thread_stiffness(model))[1]
    f = result.frequencies_hz[first_labelled(result, "axial")]
    assert abs(f / closed - 1) * 100 < tolerance
    if extra_kg == 400.0 and motor == 1e-5:
        assert result.labels[first_labelled(result, "axial")] == "axial-torsional"
        locked = math.sqrt(axial_thread_stiffness(model) / m_axial) / (2 * math.pi)
        assert f / locked - 1 > 0.3  # the rotation matters: +36 %


@pytest.mark.parametrize("scale, tolerance", [(0.0642, 0.6), (0.01, 0.15), (0.002, 0.03)])
def test_screw_held_axially_is_the_two_mass_system_in_its_limit(scale, tolerance):
    """The screw pinned axially at the driven end: motor and screw inertia through the lead
    on the coupling (in series with the shaft's torsion to the nut) and the threads (in
    series with the shaft's axial compliance to the nut).  The thread zone's own
    distribution along the elastic screw is left out of the closed form; the error falls
    with the thread stiffness (0.49 %, 0.10 %, 0.02 %)."""
    motor, coupling = 1e-4, 1e3
    options = get_preset("study-calibrated").options_for(None, stiffness_scale=scale, left_end=EndSupport("pinned"),
                                                         drive=DriveTrain("screw", motor, coupling))
    model = build_linear_model(DESIGN, options)
    result = solve_modes(model, 4)
    z = DESIGN.nut_centre_m
    torsion = BeamSection(DESIGN.screw_radius_m, DESIGN.screw_material).torsional_stiffness_n_m2 / z
    k12 = 1 / (1 / coupling + 1 / torsion)
    k2 = 1 / (1 / axial_thread_stiffness(model) + z / DESIGN.screw_axial_stiffness_n)
    closed = two_mass_frequencies_hz(motor / H**2, J_SCREW / H**2, k12 / H**2, k2)[0]
    assert result.labels[0] == "axial-torsional"
    assert abs(result.frequencies_hz[0] / closed - 1) * 100 < tolerance


def test_driven_nut():
    """A driven nut turns in its bearing; the screw, held against rotation, translates: the
    motor and nut inertia through the lead against the screw's axial mass (-0.07 %)."""
    motor = 1e-5
    options = get_preset("study-calibrated").options_for(None, nut="rigid", extra_mass_kg=400.0,
                                                         drive=DriveTrain("nut", motor, 1e6))
    model = build_linear_model(DESIGN, options)
    result = solve_modes(model, 12)
    k = 1 / (1 / axial_thread_stiffness(model) + 1 / options.housing_axial_stiffness_n_per_m)
    m_axial = DESIGN.screw_mass_kg + default_added_mass_kg(DESIGN, options)
    closed = two_mass_frequencies_hz((motor + DESIGN.nut_inertia_kg_m2[0]) / H**2, m_axial, k)[1]
    assert result.frequencies_hz[first_labelled(result, "axial")] == pytest.approx(closed, rel=2e-3)
    with pytest.raises(ValueError, match="needs the nut as a body"):
        build_linear_model(DESIGN, get_preset("study-calibrated").options.with_(drive=DriveTrain("nut")))


def test_coupling_mode_is_torsional_and_study_literal_is_refused():
    options = get_preset("physical").options_for(None, drive=DriveTrain())
    result = solve_modes(build_linear_model(DESIGN, options), 6)
    assert result.labels[0] == "axial-torsional"  # the motor on the threads and bearing through the lead
    assert "torsional" in result.labels  # the motor against the screw on the coupling
    assert {"torsion", "motor"} <= set(result.energy)
    with pytest.raises(ValueError, match="spring_model = 'flank'"):
        get_preset("study-literal").options.with_(drive=DriveTrain())


def test_torsion_label_rules():
    base = {"lateral": 0.0, "rotation": 0.0, "rollers": 0.0, "nut": 0.0, "motor": 0.0}
    assert torsion_label({**base, "axial": 0.5, "torsion": 0.5}) == "axial-torsional"
    assert torsion_label({**base, "axial": 0.02, "torsion": 0.98}, 0.9) == "torsional"
    assert torsion_label({**base, "axial": 0.02, "torsion": 0.98}, 0.1) == "axial-torsional"
    assert torsion_label({**base, "axial": 0.95, "torsion": 0.05}) is None
    assert torsion_label({**base, "lateral": 0.9, "axial": 0.05, "torsion": 0.05}) is None


def test_model_size_counts_the_torsion_dofs_and_exudyn_refuses_them():
    """The size check before building counts what the builder makes, and the Exudyn model
    refuses the torsion where it does not have it (the connectors; instead of silently dropping it)."""
    from dataclasses import replace as _replace

    from mbs_models.drive import DriveTrain
    from mbs_models.exudyn import build_exudyn_model
    from mbs_models.linear import build_linear_model
    from mbs_models.parameters import PRSADesign
    from mbs_models.presets import physical_options
    from mbs_models.validation import linear_model_dof

    design = PRSADesign()
    for options in (physical_options(), _replace(physical_options(), torsion=True),
                    _replace(physical_options(), drive=DriveTrain())):
        assert linear_model_dof(design, options) == build_linear_model(design, options).layout.total
    with pytest.raises(ValueError, match="torsion and drive need user_function = 'vectorized'"):
        build_exudyn_model(design, _replace(physical_options(), torsion=True))  # the connectors lack the lead
