"""Series thread stiffness and assembly totals against closed forms."""

import math

import numpy as np
import pytest

from contact_laws import ContactValidityWarning, assembly_stiffness, contact_layout
from mbs_models import PRSADesign


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def test_series_tangent_is_derivative_of_series_deflection(design):
    meshing = design.thread_meshing()
    q = 20.0
    h = 1e-4 * q
    ddelta = (meshing.series_deflection_m(q + h) - meshing.series_deflection_m(q - h)) / (2 * h)
    assert meshing.series_tangent_stiffness_n_per_m(q) == pytest.approx(1 / ddelta, rel=1e-7)
    k_eq = meshing.series_coefficient_n_per_m1p5
    assert meshing.series_deflection_m(q) == pytest.approx((q / k_eq) ** (2 / 3), rel=1e-12)


def test_assembly_totals_closed_form(design):
    meshing = design.thread_meshing()
    layout = design.contact_layout()
    totals = assembly_stiffness(meshing, layout, design.axial_preload_n)
    n, m = design.roller_count, design.threads_per_roller
    beta = design.contact_angle_rad
    q = design.axial_preload_n / (n * m * math.sin(beta))
    k = float(meshing.series_tangent_stiffness_n_per_m(q))
    assert totals.thread_normal_loads_n == pytest.approx(np.full(n * m, q))
    assert totals.axial_stiffness_n_per_m == pytest.approx(n * m * k * math.sin(beta) ** 2, rel=1e-12)
    # n >= 3 equally spaced rollers: sum cos^2(theta) = n / 2
    assert totals.radial_stiffness_n_per_m == pytest.approx(n * m * k * math.cos(beta) ** 2 / 2, rel=1e-12)
    assert totals.matrix[1, 1] == pytest.approx(totals.matrix[0, 0], rel=1e-12)
    z = layout.thread_positions_m - layout.thread_positions_m.mean()
    r = design.screw_radius_m
    tilt = k * n / 2 * (m * r**2 * math.sin(beta) ** 2 + math.cos(beta) ** 2 * np.sum(z**2))
    assert totals.tilting_stiffness_n_m_per_rad == pytest.approx(tilt, rel=1e-12)
    # lateral-tilt coupling from the axial force components at the flank radius
    assert abs(totals.matrix[1, 3]) == pytest.approx(k * n / 2 * m * r * math.sin(beta) * math.cos(beta), rel=1e-12)
    # symmetric to round-off (entries span 1e-28 .. 1e9; compare against the largest)
    assert np.allclose(totals.matrix, totals.matrix.T, rtol=0.0, atol=1e-12 * np.abs(totals.matrix).max())
    # no torsional stiffness: normals have no tangential component
    assert abs(totals.matrix[5, 5]) < 1e-9 * totals.axial_stiffness_n_per_m


def test_rotating_the_rollers_changes_nothing(design):
    meshing = design.thread_meshing()
    a = assembly_stiffness(meshing, design.contact_layout(), 3000.0).matrix
    turned = contact_layout(11, 75, design.thread_pitch_m, design.nut_centre_m, design.screw_radius_m,
                            design.contact_angle_rad, first_roller_angle_rad=0.37)
    b = assembly_stiffness(meshing, turned, 3000.0).matrix
    assert b == pytest.approx(a, rel=1e-9, abs=1e-9 * a.max())


def test_load_share_is_normalised(design):
    meshing = design.thread_meshing()
    layout = design.contact_layout()
    share = np.linspace(0.5, 1.5, layout.points_m.shape[0])
    totals = assembly_stiffness(meshing, layout, 4000.0, load_share=share)
    axial = np.sum(totals.thread_normal_loads_n) * math.sin(design.contact_angle_rad)
    assert axial == pytest.approx(4000.0, rel=1e-12)


def test_validity_warnings(design):
    meshing = design.thread_meshing()
    flank = design.usable_flank_length_m
    assert meshing.validity_messages(design.thread_normal_preload_n, flank) == []
    with pytest.warns(ContactValidityWarning, match="flank"):
        meshing.warn_if_invalid(100.0, flank)
    messages = meshing.validity_messages(10.0, flank, pressure_limit_pa=5e8)
    assert any("peak pressure" in m for m in messages)
