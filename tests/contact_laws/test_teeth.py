"""Thread-tooth compliance: Yamamoto's closed forms, the Lamé ring terms, the 2-D FE check.

Every expected number comes from an independent closed form (a quadrature of the
defining integral, the Euler-Bernoulli cantilever, the Lamé stress solution, Hertz's
half-space displacement) or from the independent FE model; nothing is pinned to the
module's own output.  The FE tests take about 10 s; the Fourier (3-D) tooth model is
marked slow.
"""

from __future__ import annotations

import functools
import importlib.util
import math

import numpy as np
import pytest
import scipy.integrate

from contact_laws import ContactLawSet
from contact_laws.materials import Material
from contact_laws.teeth import (
    DEFAULT_EFFECTIVE_WIDTH_PITCHES,
    ToothProfile,
    bending_compliance_m2_per_n,
    effective_width_m,
    lame_bore_displacement_m,
    root_rotation_compliance_m2_per_n,
    root_translation_compliance_m2_per_n,
    shear_compliance_m2_per_n,
    solid_cylinder_displacement_m,
    yamamoto_tooth_compliance,
)
from contact_laws.tooth_fe import (
    clamp_sensitivity,
    halfspace_hertz_compliance_fe,
    mesh_convergence,
    tooth_compliance_fe,
    tooth_contact_fe,
)
from mbs_models.parameters import PRSADesign
from mbs_models.tooth_springs import (
    contact_tooth_compliance_terms_m_per_n,
    radial_ring_compliance,
    tooth_profiles,
    tooth_series_stiffness,
)

STEEL = Material(210e9, 0.3, 7850.0)
#: relative comparisons only: pytest.approx's default absolute tolerance (1e-12) would
#: accept any compliance of the size of a tooth's (1e-12 m^2/N) whatever its value
def approx(expected, rel: float = 1e-9):
    return pytest.approx(expected, rel=rel, abs=0.0)
E, NU = STEEL.youngs_modulus_pa, STEEL.poisson_ratio
E_PLANE = E / (1.0 - NU**2)
G = E / (2.0 * (1.0 + NU))


@functools.cache
def _design() -> PRSADesign:
    return PRSADesign()


@functools.cache
def _profiles() -> dict[str, ToothProfile]:
    return tooth_profiles(_design())


def _profile(**changes: float) -> ToothProfile:
    base = {"body": "screw", "pitch_m": 0.4e-3, "contact_angle_rad": math.radians(45.0),
            "root_thickness_m": 0.375e-3, "load_thickness_m": 0.2e-3, "crest_thickness_m": 0.05e-3,
            "pitch_radius_m": 10.5e-3, "effective_width_m": 1e-3, "contacts_per_turn": 11,
            "load_patch_length_m": 0.13e-3, "load_patch_width_m": 0.11e-3}
    base.update(changes)
    return ToothProfile(**base)


# ------------------------------------------------------------------ closed forms: independent checks
@pytest.mark.parametrize("beta_deg", [45.0, 60.0, 75.0])
def test_bending_term_is_the_unit_load_integral_of_the_tapered_cantilever(beta_deg: float) -> None:
    phi = math.radians(90.0 - beta_deg)
    a, b = 0.375e-3, 0.2e-3
    c = (a - b) / (2.0 * math.tan(phi))
    e_arm = 0.5 * b * math.tan(phi)  # the radial component W tan(phi) acts b/2 off the centre line

    def integrand(y: float) -> float:
        t = a - 2.0 * y * math.tan(phi)
        moment = (c - y) - e_arm  # per unit W
        return moment * (c - y) / (E_PLANE * t**3 / 12.0)

    expected, _ = scipy.integrate.quad(integrand, 0.0, c, epsabs=0.0, epsrel=1e-12)
    assert bending_compliance_m2_per_n(a, b, phi, E, NU) == approx(expected, rel=1e-9)


def test_bending_term_of_a_slender_rectangular_tooth_is_the_euler_bernoulli_cantilever() -> None:
    # flank half-angle -> 0: a rectangular tooth of thickness a loaded at height c, whose
    # tip deflection is W c^3 / (3 E' I) with I = a^3 / 12 per unit width
    a, c, phi = 0.3e-3, 1.2e-3, 1e-5
    b = a - 2.0 * c * math.tan(phi)
    cantilever = c**3 / (3.0 * E_PLANE * a**3 / 12.0)
    assert bending_compliance_m2_per_n(a, b, phi, E, NU) == approx(cantilever, rel=1e-3)
    # and the shear term tends to Timoshenko's 6/5 c / (G a)
    assert shear_compliance_m2_per_n(a, b, phi, E, NU) == approx(1.2 * c / (G * a), rel=1e-3)


@pytest.mark.parametrize("beta_deg", [45.0, 60.0])
def test_shear_term_is_the_integral_of_the_section_shear(beta_deg: float) -> None:
    phi = math.radians(90.0 - beta_deg)
    a, b = 0.375e-3, 0.2e-3
    c = (a - b) / (2.0 * math.tan(phi))
    expected, _ = scipy.integrate.quad(lambda y: 1.2 / (G * (a - 2.0 * y * math.tan(phi))), 0.0, c, epsrel=1e-12)
    assert shear_compliance_m2_per_n(a, b, phi, E, NU) == approx(expected, rel=1e-9)


@pytest.mark.parametrize("root_over_pitch", [0.5, 15.0 / 16.0, 1.0])
def test_root_translation_is_the_half_plane_shear_displacement_one_pitch_away(root_over_pitch: float) -> None:
    # Johnson (1985) eq. 2.19b: u_x(x) = -(2 (1 - nu^2) / (pi E)) int q ln|x - s| ds + C
    p = 0.4e-3
    a = root_over_pitch * p
    q = 1.0 / a  # uniform shear traction of unit line load

    def kernel(s: float) -> float:
        return math.log(abs(p - s)) - math.log(abs(s))

    integral, _ = scipy.integrate.quad(kernel, -0.5 * a, 0.5 * a, points=[0.0], epsrel=1e-12, limit=200)
    expected = 2.0 * (1.0 - NU**2) / (math.pi * E) * q * integral
    assert root_translation_compliance_m2_per_n(a, p, E, NU) == approx(expected, rel=1e-8)


def test_root_rotation_term_uses_the_moment_of_the_flank_force_about_the_root_centre() -> None:
    beta = math.radians(45.0)
    phi = 0.5 * math.pi - beta
    a, b = 0.375e-3, 0.2e-3
    c = (a - b) / (2.0 * math.tan(phi))
    # statics: unit axial load, normal force along -(cos phi, sin phi) at the flank point (b/2, c)
    force = -np.array([1.0, math.tan(phi)])
    point = np.array([0.5 * b, c])
    moment = point[0] * force[1] - point[1] * force[0]  # M_z > 0 turns the tooth towards -x
    theta = 12.0 * (1.0 - NU**2) * moment / (math.pi * E * a**2)  # Yamamoto's root compliance
    assert root_rotation_compliance_m2_per_n(a, b, phi, E, NU) == approx(theta * c, rel=1e-12)
    # the 90 deg tooth's load line passes the root on the far side of the centre: negative
    assert moment < 0.0


def test_profile_geometry_of_the_default_design() -> None:
    prof = _profiles()["screw"]
    p = 0.4e-3
    assert prof.pitch_m == approx(p)
    assert prof.flank_half_angle_rad == approx(math.radians(45.0))
    # trapezoid with 45 deg flanks: heights are half the thickness changes
    assert prof.load_height_m == approx(0.5 * (15.0 / 16.0 - 0.5) * p)
    assert prof.tooth_height_m == approx(0.5 * (15.0 / 16.0 - 1.0 / 8.0) * p)
    assert prof.root_gap_m == approx(p / 16.0)
    # the Hertz ellipse at the preload fits on the flank
    assert 0.0 < prof.load_patch_length_m < prof.flank_length_m
    assert {k: v.contacts_per_turn for k, v in _profiles().items()} == {"screw": 11, "roller": 1, "nut": 11}


def test_effective_width_is_capped_by_the_thread_length_per_contact() -> None:
    p = 0.4e-3
    assert effective_width_m(p, 10.5e-3, 11, 3.0) == approx(3.0 * p)
    assert effective_width_m(p, 1e-3, 11, 100.0) == approx(2.0 * math.pi * 1e-3 / 11)


# ------------------------------------------------------------------ Lamé ring terms
def test_lame_bore_displacement_matches_the_stress_solution() -> None:
    p, ri, ro = 3.0e6, 17.5e-3, 27e-3
    # sigma_r = A - B/r^2, sigma_t = A + B/r^2 with sigma_r(ri) = -p, sigma_r(ro) = 0
    big_a = p * ri**2 / (ro**2 - ri**2)
    big_b = p * ri**2 * ro**2 / (ro**2 - ri**2)
    sigma_t, sigma_r = big_a + big_b / ri**2, big_a - big_b / ri**2
    expected = ri * (sigma_t - NU * sigma_r) / E  # plane stress: u = r eps_theta
    assert lame_bore_displacement_m(p, ri, ro, STEEL) == approx(expected, rel=1e-12)
    # thin-walled limit: u = p r^2 / (E t)
    t = 1e-5
    assert lame_bore_displacement_m(p, ri, ri + t, STEEL) == approx(p * (ri + 0.5 * t) ** 2 / (E * t), rel=1e-3)


def test_solid_cylinder_under_external_pressure() -> None:
    p, r = 2.0e6, 10.5e-3
    # sigma_r = sigma_theta = -p everywhere: eps_theta = -p (1 - nu) / E
    assert solid_cylinder_displacement_m(p, r, STEEL) == approx(-p * (1.0 - NU) * r / E, rel=1e-12)


@pytest.mark.parametrize("body", ["screw", "nut"])
def test_ring_axial_compliance_from_the_contact_forces(body: str) -> None:
    d = _design()
    beta, pitch, n = d.contact_angle_rad, d.thread_pitch_m, d.roller_count
    axial = 1.0  # axial load of every contact at one thread position [N]
    radial = axial / math.tan(beta)  # Q cos(beta) with Q = axial / sin(beta)
    radius = d.nut_radius_m if body == "nut" else d.screw_radius_m
    pressure = n * radial / (2.0 * math.pi * radius * pitch)
    if body == "nut":
        u = lame_bore_displacement_m(pressure, radius, d.nut_outer_radius_m, d.nut_material)
    else:
        u = -solid_cylinder_displacement_m(pressure, radius, d.screw_material)
    # a radial displacement u of the flank opens it axially by u cot(beta)
    expected = u / math.tan(beta) / axial
    assert radial_ring_compliance(d, body).axial_compliance_m_per_n == approx(expected, rel=1e-12)


# ------------------------------------------------------------------ series stiffness
def test_series_stiffness_composes_the_bodies_and_projects_on_the_normal() -> None:
    d = _design()
    ts = tooth_series_stiffness(d)
    prof = _profiles()
    s2 = math.sin(d.contact_angle_rad) ** 2
    tooth = {b: yamamoto_tooth_compliance(prof[b], STEEL).total_m2_per_n / prof[b].effective_width_m for b in prof}
    screw_side = tooth["screw"] + tooth["roller"] + radial_ring_compliance(d, "screw").axial_compliance_m_per_n
    nut_side = tooth["nut"] + tooth["roller"] + radial_ring_compliance(d, "nut").axial_compliance_m_per_n
    assert ts.screw_side_axial_compliance_m_per_n == approx(screw_side, rel=1e-12)
    assert ts.nut_side_axial_compliance_m_per_n == approx(nut_side, rel=1e-12)
    assert ts.screw_side_stiffness_n_per_m == approx(1.0 / (screw_side * s2), rel=1e-12)
    assert ts.nut_side_stiffness_n_per_m == approx(1.0 / (nut_side * s2), rel=1e-12)
    assert ts.screw_side_axial_stiffness_n_per_m == approx(1.0 / screw_side, rel=1e-12)
    assert sum(ts.terms_m_per_n().values()) == approx(
        screw_side + nut_side - tooth["roller"], rel=1e-12)  # the roller tooth counted once in the terms


def test_normal_terms_add_up_to_the_side_stiffnesses() -> None:
    d = _design()
    ts = tooth_series_stiffness(d)
    terms = contact_tooth_compliance_terms_m_per_n(d)
    s2 = math.sin(d.contact_angle_rad) ** 2
    assert terms["nut_ring"] == approx(radial_ring_compliance(d, "nut").axial_compliance_m_per_n * s2)
    screw = terms["screw_tooth"] + terms["roller_tooth"] + terms["screw_ring"]
    nut = terms["nut_tooth"] + terms["roller_tooth"] + terms["nut_ring"]
    assert 1.0 / screw == approx(ts.screw_side_stiffness_n_per_m)
    assert 1.0 / nut == approx(ts.nut_side_stiffness_n_per_m)


def test_tooth_off_is_infinitely_stiff() -> None:
    ts = tooth_series_stiffness(_design(), tooth="off")
    assert ts.screw_side_stiffness_n_per_m == math.inf and ts.nut_side_stiffness_n_per_m == math.inf
    assert ts.screw_side_axial_compliance_m_per_n == 0.0 and ts.terms_m_per_n() == {}


def test_series_stiffness_softens_the_hertz_contact_law() -> None:
    # the linear spring goes in series with the Hertz law: tangent 1 / (1 / k_H + 1 / k_L)
    d = _design()
    meshing = d.thread_meshing()
    q = d.thread_normal_preload_n
    k_lin = tooth_series_stiffness(d).screw_side_stiffness_n_per_m
    k_hertz = float(meshing.screw_side.tangent_stiffness_n_per_m(q))
    coefficient = meshing.screw_side.stiffness_coefficient_n_per_m1p5
    law = ContactLawSet(np.array([coefficient]), np.zeros(1), np.array([q]), series_stiffness_n_per_m=np.array([k_lin]))
    # approach at which the series pair carries q: Hertz part (q / k)^(2/3) plus q / k_lin
    approach = (q / coefficient) ** (2.0 / 3.0) + q / k_lin
    force, tangent = law.elastic(np.array([approach]))
    assert force[0] == approx(q, rel=1e-9)
    assert tangent[0] == approx(1.0 / (1.0 / k_hertz + 1.0 / k_lin), rel=1e-9)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"root_thickness_m": 0.41e-3}, "root_thickness_m"),
        ({"load_thickness_m": 0.38e-3}, "load_thickness_m"),
        ({"crest_thickness_m": 0.2e-3}, "crest_thickness_m"),
        ({"pitch_m": 0.0}, "pitch_m"),
        ({"pitch_m": -1e-3}, "pitch_m"),
        ({"effective_width_m": 0.0}, "effective_width_m"),
        ({"effective_width_m": 1.0}, "effective_width_m"),
        ({"contact_angle_rad": 0.5 * math.pi}, "contact_angle_rad"),
        ({"contact_angle_rad": 0.0}, "contact_angle_rad"),
        ({"pitch_radius_m": 0.1e-3}, "pitch_radius_m"),
        ({"load_patch_length_m": -1e-6}, "load_patch_length_m"),
        ({"body": "carrier"}, "body"),
    ],
)
def test_bad_profiles_are_rejected_naming_the_parameter(changes: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name) as info:
        _profile(**changes)
    assert "allowed" in str(info.value)


@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"pitch_line_thickness_fraction": 1.0}, "pitch_line_thickness_fraction"),
        ({"root_gap_fraction": 0.6}, "root_gap_fraction"),
        ({"crest_flat_fraction": 0.01}, "crest_flat_fraction"),  # below the root gap: crest hits the root
        ({"crest_flat_fraction": 0.5}, "crest_flat_fraction"),
        ({"effective_width_pitches": -1.0}, "effective_width_pitches"),
    ],
)
def test_bad_profile_options_are_rejected_naming_the_option(options: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        tooth_profiles(_design(), **options)


def test_unknown_tooth_model_is_rejected() -> None:
    with pytest.raises(ValueError, match="tooth = 'fe' is unknown; allowed off, closed-form"):
        tooth_series_stiffness(_design(), tooth="fe")


# ------------------------------------------------------------------ FE (scikit-fem, the test extra)
needs_skfem = pytest.mark.skipif(importlib.util.find_spec("skfem") is None, reason="scikit-fem is not installed")


@functools.cache
def _line_load_fe(profile: ToothProfile, refinements: int):
    return tooth_compliance_fe(profile, STEEL, refinements=refinements, load_patch_length_m=0.0)


def _geometry_only(profile: ToothProfile) -> ToothProfile:
    """The plane problem does not see radius, width or patch: share FE runs between bodies."""
    return _profile(pitch_m=profile.pitch_m, contact_angle_rad=profile.contact_angle_rad,
                    root_thickness_m=profile.root_thickness_m, load_thickness_m=profile.load_thickness_m,
                    crest_thickness_m=profile.crest_thickness_m)


@needs_skfem
@pytest.mark.parametrize("body", ["screw", "roller", "nut"])
def test_closed_form_matches_the_fe_within_ten_percent(body: str) -> None:
    # line load at the contact line: the closed form's idealisation (docs/teeth.md)
    prof = _profiles()[body]
    closed = yamamoto_tooth_compliance(prof, STEEL).total_m2_per_n
    fe = _line_load_fe(_geometry_only(prof), 2).compliance_m2_per_n
    assert abs(closed / fe - 1.0) < 0.10


@needs_skfem
def test_fe_compliance_converges_under_mesh_refinement() -> None:
    prof = _geometry_only(_profiles()["screw"])
    values = np.array([_line_load_fe(prof, r).compliance_m2_per_n for r in (0, 1, 2)])
    steps = np.abs(np.diff(values))
    assert steps[1] < 0.5 * steps[0]  # successive differences shrink
    assert steps[1] / values[-1] < 2e-3
    # and the public helper reports the same sequence
    conv = mesh_convergence(prof, STEEL, refinements=(0, 1), load_patch_length_m=0.0)
    assert conv.compliances_m2_per_n == approx(values[:2], rel=1e-12)


@needs_skfem
def test_slender_tooth_closed_form_matches_the_fe_closely() -> None:
    # beta = 70 deg: flank half-angle 20 deg, a taller tooth where beam theory holds better
    prof = _profile(contact_angle_rad=math.radians(70.0), crest_thickness_m=0.1e-3, load_patch_length_m=0.0)
    closed = yamamoto_tooth_compliance(prof, STEEL).total_m2_per_n
    fe = _line_load_fe(prof, 1).compliance_m2_per_n
    assert abs(closed / fe - 1.0) < 0.06


@needs_skfem
def test_fe_measure_does_not_depend_on_the_far_clamp() -> None:
    prof = _geometry_only(_profiles()["screw"])
    runs = clamp_sensitivity(prof, STEEL, (10.0, 20.0), refinements=0, load_patch_length_m=0.0)
    assert runs[10.0].compliance_m2_per_n == approx(runs[20.0].compliance_m2_per_n, rel=0.01)


@needs_skfem
def test_fourier_model_reproduces_hertz_on_the_half_space() -> None:
    # p = p0 sqrt(1 - r^2/a^2) on a half-space: u = pi p0 (2 a^2 - r^2) / (4 a E'), whose
    # work-conjugate mean is int p u dA / F^2 = (3/5) / (a E')
    a = 60e-6
    fe = halfspace_hertz_compliance_fe(STEEL, a, a, refinements=0, wavenumber_count=32)
    assert fe == approx(0.6 / (a * E_PLANE), rel=0.02)


@needs_skfem
def test_fe_rejects_bad_options() -> None:
    prof = _profiles()["screw"]
    with pytest.raises(ValueError, match="refinements"):
        tooth_compliance_fe(prof, STEEL, refinements=-1)
    with pytest.raises(ValueError, match="load_patch_length_m"):
        tooth_compliance_fe(prof, STEEL, load_patch_length_m=1.0)
    with pytest.raises(ValueError, match="block_half_width_pitches"):
        tooth_compliance_fe(prof, STEEL, block_half_width_pitches=1.0)


@needs_skfem
@pytest.mark.slow
def test_default_effective_width_reproduces_the_3d_excess_compliance() -> None:
    # the closed form divided by the default width equals the tooth's 3-D excess normal
    # compliance over the half-space (docs/teeth.md) at the preload's Hertz ellipse
    prof = _profiles()["screw"]
    res = tooth_contact_fe(prof, STEEL, refinements=1, wavenumber_count=32)
    closed = yamamoto_tooth_compliance(prof, STEEL).total_m2_per_n
    width = res.effective_width_m(closed, prof.contact_angle_rad)
    assert width == approx(DEFAULT_EFFECTIVE_WIDTH_PITCHES * prof.pitch_m, rel=0.05)
    # the tooth is more compliant than the half-space Hertz theory assumes
    assert res.excess_normal_compliance_m_per_n > 0.0
