"""Contact kinematics, friction and efficiency of the roller screw against closed forms."""

from __future__ import annotations

import math
import numpy as np
import pytest

from contact_laws.friction import (
    classic_screw_efficiency,
    efficiency,
    helicoid_contact,
    regime,
    roller_screw_kinematics,
    traction_fraction,
)
from mbs_models.drive import thread_leads_m
from mbs_models.parameters import PRSADesign

DESIGN = PRSADesign()


def run(design: PRSADesign, mu: float, rollers: str = "planetary", load: float = 5000.0, speed: float = 100.0):
    meshing = design.thread_meshing()
    directions = tuple((np.array(c.direction_a), np.array(c.direction_b))
                       for c in (meshing.screw_curvature, meshing.nut_curvature))
    return efficiency(design.thread_geometry(), thread_leads_m(design), meshing.screw_side, meshing.nut_side,
                      directions, design.roller_count * design.threads_per_roller, load, mu, speed, rollers)


def test_contacts_satisfy_both_helicoid_conditions():
    """n . (e_z x a) = -h n_z for both bodies at the contact point (module docstring (H))."""
    g = DESIGN.thread_geometry()
    l_s, l_r, l_n = thread_leads_m(DESIGN)
    big_r = g.screw_radius_m + g.roller_radius_m
    ez = np.array([0.0, 0.0, 1.0])
    centre = np.array([big_r, 0.0, 0.0])
    for radius, lead in ((g.screw_radius_m, l_s), (g.nut_radius_m, l_n)):
        c = helicoid_contact(radius, lead, g.roller_radius_m, l_r, big_r, g.contact_angle_rad)
        n, p = c.normal, c.point_m
        assert n @ np.cross(ez, p) == pytest.approx(-lead / (2 * math.pi) * n[2], abs=1e-15)
        assert n @ np.cross(ez, p - centre) == pytest.approx(-l_r / (2 * math.pi) * n[2], abs=1e-15)
        assert np.linalg.norm(p[:2]) == pytest.approx(radius)
    screw = helicoid_contact(g.screw_radius_m, l_s, g.roller_radius_m, l_r, big_r, g.contact_angle_rad)
    nut = helicoid_contact(g.nut_radius_m, l_n, g.roller_radius_m, l_r, big_r, g.contact_angle_rad)
    assert math.degrees(screw.offset_rad) == pytest.approx(0.695, abs=1e-3)  # off the line of centres
    assert abs(nut.offset_rad) < 1e-12  # equal roller and nut helix angles: on it
    # first order: n_t = -n_z (h_A - h_r) / R
    h_s, h_r = l_s / (2 * math.pi), l_r / (2 * math.pi)
    assert screw.normal[1] / screw.normal[2] == pytest.approx(-(h_s - h_r) / big_r, rel=1e-3)


def test_planetary_kinematics():
    """The screw advances h_s w_s, the rollers stay with the nut, the roller-nut contact
    rolls and the screw-roller contact slides along the flank at h_s w_s / cos(beta)."""
    w = 100.0
    k = roller_screw_kinematics(DESIGN.thread_geometry(), thread_leads_m(DESIGN), w)
    h_s = thread_leads_m(DESIGN)[0] / (2 * math.pi)
    assert k.screw_axial_velocity_m_s == pytest.approx(h_s * w, rel=1e-12)
    assert abs(k.roller_axial_velocity_m_s) < 1e-15
    r_s, r_r = DESIGN.screw_radius_m, DESIGN.roller_radius_m
    assert k.carrier_rate_rad_s == pytest.approx(w * r_s / (2 * (r_s + r_r)))
    assert not k.nut_side.slips and k.nut_side.slip_speed_m_s == 0.0
    beta = DESIGN.contact_angle_rad
    assert k.screw_side.slip_speed_m_s == pytest.approx(h_s * w / math.cos(beta), rel=2e-3)
    flank = np.array([-math.sin(beta), 0.0, math.cos(beta)])
    assert abs(k.screw_side.slip_velocity_m_s @ flank) / k.screw_side.slip_speed_m_s == pytest.approx(1.0, abs=1e-3)
    for c in k.contacts:  # no contact opens or closes
        assert abs(c.slip_velocity_m_s @ c.contact.normal) < 1e-15
    assert k.screw_side.slide_roll_ratio == pytest.approx(0.0686, abs=2e-4)


@pytest.mark.parametrize("rollers", ["planetary", "locked-rollers"])
def test_frictionless_is_ideal(rollers):
    r = run(DESIGN, 0.0, rollers)
    assert r.forward_efficiency == 1.0 and r.backdrive_efficiency == 1.0
    assert r.friction_torque_n_m == pytest.approx(0.0, abs=1e-12)
    assert r.forward.screw_torque_n_m == pytest.approx(5000.0 * 2e-3 / (2 * math.pi), rel=1e-12)


@pytest.mark.parametrize("mu", [0.01, 0.05, 0.1, 0.3, 0.5])
@pytest.mark.parametrize("beta_deg", [30.0, 45.0, 60.0])
def test_locked_rollers_are_the_classic_sliding_screw(mu, beta_deg):
    """Rollers locked in the nut: eta = tan(l) / tan(l + rho'), back-drive tan(l - rho') /
    tan(l) (0: self-locking), tan(rho') = mu cos(l) / n_z, to round-off."""
    design = DESIGN.with_contact_angle(math.radians(beta_deg))
    r = run(design, mu, "locked-rollers")
    lam = math.atan(thread_leads_m(design)[0] / (2 * math.pi * design.screw_radius_m))
    n_z = r.forward.contacts[0].kinematics.contact.normal[2]
    assert r.forward_efficiency == pytest.approx(classic_screw_efficiency(lam, mu, n_z), rel=1e-12)
    assert r.backdrive_efficiency == pytest.approx(classic_screw_efficiency(lam, mu, n_z, backdrive=True), abs=1e-12)
    assert r.backdrive.self_locking == (math.atan(mu * math.cos(lam) / n_z) >= lam)
    # n_z of the first-order contact normal against the exact flank helicoid's: mu' = mu / cos(theta_n)
    exact = math.sin(design.contact_angle_rad) / math.sqrt(1 + (math.sin(design.contact_angle_rad) * math.tan(lam)) ** 2)
    assert n_z == pytest.approx(exact, rel=2e-4)


def test_planetary_efficiency_and_the_literature_band():
    """Sliding along the flank at the screw-roller contact, rolling at the nut: at 45 deg
    eta = (1 - mu) / (1 + mu) forward and back (first order in the helix); the 75-90 % of
    the literature for mu from 0.053 to 0.143."""
    for mu in (0.02, 0.1, 0.2):
        r = run(DESIGN, mu)
        assert r.forward_efficiency == pytest.approx((1 - mu) / (1 + mu), abs=5e-4)
        assert r.backdrive_efficiency == pytest.approx((1 - mu) / (1 + mu), abs=5e-4)
        assert [c.regime for c in r.forward.contacts] == ["sliding", "rolling"]
    assert 0.75 < run(DESIGN, 0.14).forward_efficiency < run(DESIGN, 0.055).forward_efficiency < 0.90
    assert run(DESIGN, 0.15).forward_efficiency < 0.75 < 0.90 < run(DESIGN, 0.05).forward_efficiency
    # other contact angles: forward and back-drive differ
    r30 = run(DESIGN.with_contact_angle(math.radians(30.0)), 0.1)
    assert r30.forward_efficiency != pytest.approx(r30.backdrive_efficiency, abs=1e-3)


def test_power_balance_and_speed():
    """T w = F v + sum mu Q |v_slip| forward; the efficiencies do not depend on speed."""
    slow, fast = run(DESIGN, 0.1, speed=10.0), run(DESIGN, 0.1, speed=1000.0)
    assert slow.forward_efficiency == pytest.approx(fast.forward_efficiency, rel=1e-12)
    w = 1000.0
    v = thread_leads_m(DESIGN)[0] / (2 * math.pi) * w
    assert fast.forward.screw_torque_n_m * w == pytest.approx(5000.0 * v + fast.forward.dissipation_w, rel=1e-12)
    screw = fast.forward.contacts[0]
    assert fast.forward.dissipation_w == pytest.approx(
        DESIGN.roller_count * DESIGN.threads_per_roller * screw.friction_force_n * screw.kinematics.slip_speed_m_s)


def test_rolling_micro_slip_and_sliding():
    """Carter's traction 1 - (1 - xi/xi_sat)^2 below saturation, full sliding above; the
    saturation creepage mu a / R (0.0015 at mu = 0.1 on the screw side, against the
    slide-to-roll ratio 0.069: sliding)."""
    assert traction_fraction(0.0, 0.01) == 0.0
    assert traction_fraction(0.005, 0.01) == pytest.approx(0.75)
    assert traction_fraction(0.02, 0.01) == 1.0
    first, fifth = run(DESIGN, 0.1), run(DESIGN, 0.5)
    xi = first.forward.contacts[0].saturation_creepage
    assert xi == pytest.approx(0.00152, rel=0.01)
    assert fifth.forward.contacts[0].saturation_creepage == pytest.approx(5 * xi, rel=1e-9)
    k = first.forward.contacts[0].kinematics
    assert regime(k, 2 * k.slide_roll_ratio) == "micro-slip" and regime(k, 0.5 * k.slide_roll_ratio) == "sliding"
    assert regime(first.forward.contacts[1].kinematics, xi) == "rolling"


@pytest.mark.parametrize("kwargs, fragment", [
    ({"mu": -0.01}, "allowed [0, 0.5]"),
    ({"mu": 0.51}, "allowed [0, 0.5]"),
    ({"mu": 0.1, "load": 0.0}, "axial_load_n"),
    ({"mu": 0.1, "speed": -1.0}, "screw_speed_rad_s"),
    ({"mu": 0.1, "rollers": "caged"}, "allowed planetary, locked-rollers"),
])
def test_bad_input(kwargs, fragment):
    with pytest.raises(ValueError) as info:
        run(DESIGN, **kwargs)
    assert fragment in str(info.value)
