"""Flank curvatures against closed forms of classical surfaces; contact-angle convention."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from contact_laws import (
    HertzContact,
    SurfacePoint,
    ThreadGeometry,
    helical_surface_point,
    relative_curvature,
    relative_curvature_from_radii,
    roller_nut_contact,
    screw_roller_contact,
)


def test_cylinder_cone_torus():
    r = 7e-3
    cyl = helical_surface_point(r, 0.0, (1.0, 0.0), 0.0, 0.0)
    assert sorted(cyl.curvatures_per_m) == pytest.approx([0.0, 1 / r], abs=1e-9)
    beta = 0.6
    cone = helical_surface_point(r, 0.0, (np.cos(beta), np.sin(beta)), 0.0, 0.0)
    # Meusnier: circumferential normal curvature of a surface of revolution = n_r / rho
    assert sorted(cone.curvatures_per_m) == pytest.approx([0.0, np.cos(beta) / r], abs=1e-9)
    tube = 2e-3
    torus = helical_surface_point(r, 0.0, (np.cos(beta), np.sin(beta)), 1 / tube, 0.0)
    assert sorted(torus.curvatures_per_m) == pytest.approx(sorted([1 / tube, np.cos(beta) / r]), rel=1e-12)


def test_right_helicoid():
    """X = (rho cos phi, rho sin phi, c phi): principal curvatures +-c / (rho^2 + c^2)."""
    rho, lead = 4e-3, 2e-3
    c = lead / (2 * np.pi)
    helicoid = helical_surface_point(rho, 0.0, (0.0, 1.0), 0.0, lead)
    assert sorted(helicoid.curvatures_per_m) == pytest.approx([-c / (rho**2 + c**2), c / (rho**2 + c**2)], rel=1e-12)


@settings(max_examples=80, deadline=None)
@given(
    k1=st.floats(-50, 300), k2=st.floats(-50, 300), k3=st.floats(0, 300), k4=st.floats(0, 300),
    gamma=st.floats(0, np.pi),
)
def test_study_formula_equals_tensor_form(k1, k2, k3, k4, gamma):
    n = np.array([0.0, 0.0, 1.0])
    d1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    rot = np.array([[np.cos(gamma), -np.sin(gamma), 0], [np.sin(gamma), np.cos(gamma), 0], [0, 0, 1]])
    d2 = d1 @ rot.T
    first = SurfacePoint(np.zeros(3), n, np.array([k1, k2]), d1)
    second = SurfacePoint(np.zeros(3), -n, np.array([k3, k4]), d2)
    a_ref, b_ref = relative_curvature_from_radii((k1, k2), (k3, k4), gamma)
    if a_ref < -1e-6:
        with pytest.raises(ValueError):
            relative_curvature(first, second)
        return
    assume(a_ref > 1e-6)
    curv = relative_curvature(first, second)
    # near a double eigenvalue of the summed curvature tensor (e.g. k1 = k4, k2 = 0, k3 -> 0,
    # gamma = 0) the split B - A comes from the square root of a difference of nearly equal
    # numbers and keeps only sqrt(eps) of |k| (a hypothesis case differed by 8.7e-8 of 60 /m)
    split = 4.0 * np.sqrt(np.finfo(float).eps) * max(abs(k1), abs(k2), abs(k3), abs(k4))
    assert curv.a_per_m == pytest.approx(a_ref, rel=1e-9, abs=1e-9 + split)
    assert curv.b_per_m == pytest.approx(b_ref, rel=1e-9, abs=1e-9 + split)


def _geometry(beta, helix=True, **kw):
    args = dict(screw_radius_m=10.5e-3, roller_radius_m=3.5e-3, nut_radius_m=17.5e-3, contact_angle_rad=beta)
    if helix:
        args.update(
            screw_helix_angle_rad=math.radians(1.74),
            roller_helix_angle_rad=math.radians(1.04),
            nut_helix_angle_rad=math.radians(1.04),
        )
    args.update(kw)
    return ThreadGeometry(**args)


def test_default_profiles_without_helix():
    beta = math.radians(40)
    g = _geometry(beta, helix=False)
    screw, roller, curv = screw_roller_contact(g)
    # roller flank: arc centred on the roller axis -> sphere of radius r_r / cos(beta)
    assert roller.curvatures_per_m == pytest.approx([np.cos(beta) / 3.5e-3] * 2, rel=1e-12)
    assert sorted(screw.curvatures_per_m) == pytest.approx([0.0, np.cos(beta) / 10.5e-3], abs=1e-9)
    assert screw.normal == pytest.approx([np.cos(beta), 0, np.sin(beta)])
    assert roller.normal == pytest.approx(-screw.normal)
    roller2, nut, curv_n = roller_nut_contact(g)
    assert sorted(nut.curvatures_per_m) == pytest.approx([-np.cos(beta) / 17.5e-3, 0.0], abs=1e-9)
    assert nut.normal == pytest.approx(-roller2.normal)


def test_screw_nut_symmetry():
    """Screw and nut formulas differ only by the sign of the 1/r term (zero helix)."""
    beta = math.radians(45)
    g = _geometry(beta, helix=False)
    *_, s = screw_roller_contact(g)
    *_, n = roller_nut_contact(g)
    diff = (s.a_per_m + s.b_per_m) - (n.a_per_m + n.b_per_m)
    assert diff == pytest.approx(0.5 * np.cos(beta) * (1 / 10.5e-3 + 1 / 17.5e-3), rel=1e-12)
    # with flat flanks (radii -> infinity) both sides become the same roller-on-plane contact
    far = _geometry(beta, helix=False, screw_radius_m=1e4, nut_radius_m=1e4 + 7e-3)
    *_, s_far = screw_roller_contact(far)
    *_, n_far = roller_nut_contact(far)
    assert s_far.a_per_m == pytest.approx(n_far.a_per_m, rel=1e-6)
    assert s_far.b_per_m == pytest.approx(n_far.b_per_m, rel=1e-6)
    # swapping the bodies leaves the relative curvature unchanged
    screw, roller, curv = screw_roller_contact(_geometry(beta))
    swapped = relative_curvature(roller, screw)
    assert (swapped.a_per_m, swapped.b_per_m) == pytest.approx((curv.a_per_m, curv.b_per_m), rel=1e-12)


def test_helix_angles_change_little():
    beta = math.radians(45)
    *_, with_helix = screw_roller_contact(_geometry(beta))
    *_, without = screw_roller_contact(_geometry(beta, helix=False))
    assert with_helix.a_per_m == pytest.approx(without.a_per_m, rel=5e-3)
    assert with_helix.b_per_m == pytest.approx(without.b_per_m, rel=5e-3)
    assert with_helix.a_per_m != without.a_per_m


def test_contact_angle_convention_stiffness_rises():
    """beta from the radial plane: all curvatures ~ cos(beta), so k ~ cos(beta)^(-1/3) at a fixed load."""
    modulus = 115e9
    k = []
    betas = np.radians([30, 35, 40, 45, 50, 55, 60])
    for beta in betas:
        *_, curv = screw_roller_contact(_geometry(beta, helix=False))
        k.append(HertzContact.from_curvature(curv, modulus).tangent_stiffness_n_per_m(10.0))
    k = np.array(k)
    assert np.all(np.diff(k) > 0)
    assert k / k[3] == pytest.approx((np.cos(betas) / np.cos(betas[3])) ** (-1 / 3), rel=1e-10)
