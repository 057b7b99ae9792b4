"""Contact layout: thread phasing and the opposed-flank arrangement, against closed forms."""

import math

import numpy as np
import pytest

from contact_laws import assembly_stiffness, thread_phase_shift_m
from mbs_models import PRSADesign


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def test_phasing_off_keeps_every_roller_at_the_thread_positions(design):
    layout = design.contact_layout()
    z = layout.points_m[:, 2].reshape(design.roller_count, design.threads_per_roller)
    assert np.array_equal(z, np.broadcast_to(layout.thread_positions_m, z.shape))


def test_helical_phase_lies_on_the_screw_helix(design):
    """Each roller's contacts lie on the 5-start screw flank z = z0 + N_s P theta / 2 pi (mod P)
    within its own length (|shift| <= P/2); for N_s = 5, n = 11 the shifts are every
    multiple of P/11 once (gcd(5, 11) = 1)."""
    layout = design.contact_layout("helical")
    pitch, starts = design.thread_pitch_m, design.screw_starts
    theta = np.arctan2(layout.points_m[:, 1], layout.points_m[:, 0])
    z = layout.points_m[:, 2]
    residue = (z - layout.thread_positions_m[0] - starts * pitch * theta / (2 * math.pi)) / pitch
    assert np.allclose(residue - np.round(residue), 0.0, atol=1e-9)
    steps = np.round(layout.screw_shift_m / (pitch / design.roller_count)).astype(int)
    assert sorted(steps) == list(range(-5, 6))
    assert np.allclose(layout.screw_shift_m, steps * pitch / design.roller_count, atol=1e-15)
    assert np.all(np.abs(layout.screw_shift_m) <= pitch / 2)
    # Table 1 has N_n = N_s: the nut helix has the same phase at every roller
    assert np.array_equal(layout.nut_shift_m, layout.screw_shift_m)
    assert thread_phase_shift_m(np.array([2 * math.pi]), 11, pitch) == pytest.approx([0.0], abs=1e-18)


def test_phasing_keeps_the_translational_symmetry_and_couples_axial_tilt(design):
    """The 11-fold symmetry survives in everything that does not depend on the axial
    positions (the translational block: K_xx = K_yy, no x-y or lateral-axial
    coupling, K_zz unchanged).  The tilt terms depend on the shifts s_i: closed
    forms from k g g^T with g = [n; (p - c) x n]:
    K_z,rx = -k m sin b cos b sum sin(theta_i) s_i,  K_z,ry = k m sin b cos b sum cos(theta_i) s_i
    (the latter 0 for Table 1, whose shifts are odd in theta)."""
    meshing = design.thread_meshing()
    off = assembly_stiffness(meshing, design.contact_layout(), design.axial_preload_n)
    on_layout = design.contact_layout("helical")
    on = assembly_stiffness(meshing, on_layout, design.axial_preload_n)
    big = off.matrix[2, 2]
    assert on.matrix[:3, :3] == pytest.approx(off.matrix[:3, :3], rel=1e-12, abs=1e-12 * big)
    assert on.matrix[0, 0] == pytest.approx(on.matrix[1, 1], rel=1e-12)
    assert abs(on.matrix[0, 1]) < 1e-12 * big and abs(on.matrix[0, 2]) < 1e-12 * big
    k = float(on.contact_stiffness_n_per_m[0])
    m, beta = design.threads_per_roller, design.contact_angle_rad
    theta, shift = on_layout.roller_angles_rad, on_layout.screw_shift_m
    sc = math.sin(beta) * math.cos(beta)
    expected_x = -k * m * sc * np.sum(np.sin(theta) * shift)
    expected_y = k * m * sc * np.sum(np.cos(theta) * shift)
    assert on.matrix[2, 3] == pytest.approx(expected_x, rel=1e-9)
    # s_-i = -s_i: the coupling about y vanishes (to the round-off of the entries)
    assert abs(on.matrix[2, 4] - expected_y) < 1e-8 * abs(expected_x)
    assert abs(expected_x) + abs(expected_y) > 1e-6 * math.sqrt(big * on.matrix[3, 3])  # a real coupling
    assert abs(off.matrix[2, 3]) < 1e-12 * math.sqrt(big * off.matrix[3, 3])


def test_opposed_flanks_double_the_stiffness_and_cancel_the_lateral_tilt_coupling(design):
    """Opposed flanks at the same points with mirrored normals, both at the preload:
    every diagonal term of k g g^T doubles except the tilt term from the axial
    components, and the lateral-tilt coupling n k m r sin b cos b / 2 of one flank
    cancels against the other's."""
    meshing = design.thread_meshing()
    single = assembly_stiffness(meshing, design.contact_layout(), design.axial_preload_n)
    opposed_layout = design.contact_layout(arrangement="opposed-flanks")
    assert opposed_layout.points_m.shape[0] == 2 * 825
    opposed = assembly_stiffness(meshing, opposed_layout, design.axial_preload_n)
    assert opposed.thread_normal_loads_n == pytest.approx(np.full(1650, design.thread_normal_preload_n), rel=1e-12)
    for i in range(3):
        assert opposed.matrix[i, i] == pytest.approx(2 * single.matrix[i, i], rel=1e-12)
    assert abs(single.matrix[1, 3]) > 0.0
    assert abs(opposed.matrix[1, 3]) < 1e-12 * abs(single.matrix[1, 3])
    n, m, r, beta = 11, 75, design.screw_radius_m, design.contact_angle_rad
    k = float(single.contact_stiffness_n_per_m[0])
    z = opposed_layout.thread_positions_m - opposed_layout.thread_positions_m.mean()
    # tilt: each flank n k / 2 [m r^2 sin^2 b + cos^2 b sum z^2]; the cross term r sin b z cos b sums to 0
    tilt = 2 * k * n / 2 * (m * r**2 * math.sin(beta) ** 2 + math.cos(beta) ** 2 * np.sum(z**2))
    assert opposed.tilting_stiffness_n_m_per_rad == pytest.approx(tilt, rel=1e-12)


def test_unknown_names(design):
    with pytest.raises(ValueError, match="phasing = 'spiral' is unknown; allowed off, helical"):
        design.contact_layout("spiral")
    with pytest.raises(ValueError, match="arrangement = 'both' is unknown; allowed single-flank, opposed-flanks"):
        design.contact_layout(arrangement="both")
