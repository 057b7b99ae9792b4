"""The three-body model's geometry options: the nut held at a face, the rollers' rocking.

``nut_face_distance_m`` (a nut segment between the held node and the held face) and
``roller_rocking = "free"`` (each roller's rigid rotation in its axial plane, held only by
its threads; module docstring of :mod:`contact_laws.three_body`).  The references are
independent of the solver: a series spring in closed form, equilibrium and the rocking's
moment balance recomputed from the displacements, finite differences of the deflection,
the two-bar limit, and symmetry.  Against the linear FE model: tests/mbs_models/test_chain_against_fe.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contact_laws import LOADINGS, HertzThreadLaw, LinearThreadLaw
from contact_laws.three_body import three_body_load_distribution
from mbs_models import PRSADesign
from mbs_models.load_share import nut_face_distance_m, roller_root_axial_stiffness_n, three_body_from_design

BETA = math.radians(45.0)
S = math.sin(BETA)


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


@pytest.fixture(scope="module")
def laws(design):
    meshing = design.thread_meshing()
    return (HertzThreadLaw(meshing.screw_side.stiffness_coefficient_n_per_m1p5),
            HertzThreadLaw(meshing.nut_side.stiffness_coefficient_n_per_m1p5))


def _solve(design, laws, force, loading, **kwargs):
    kwargs.setdefault("roller_axial_stiffness_n", roller_root_axial_stiffness_n(design))
    return three_body_load_distribution(
        force, design.threads_per_roller, design.thread_pitch_m, design.screw_axial_stiffness_n,
        design.nut_axial_stiffness_n, roller_count=design.roller_count, screw_side_law=laws[0],
        nut_side_law=laws[1], contact_angle_rad=BETA, loading=loading, **kwargs)


# -- the nut held at a face -------------------------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
def test_face_distance_is_a_series_nut_segment(design, laws, loading):
    """The segment carries the whole load: the thread loads are unchanged, the compliance grows
    by L / EA_n and the loaded end moves by F L / EA_n more."""
    force, length = 5000.0, 17.7e-3
    at_node = _solve(design, laws, force, loading)
    at_face = _solve(design, laws, force, loading, nut_face_distance_m=length)
    assert at_face.screw_side_normal_loads_n == pytest.approx(at_node.screw_side_normal_loads_n, rel=1e-9)
    assert at_face.nut_side_normal_loads_n == pytest.approx(at_node.nut_side_normal_loads_n, rel=1e-9)
    ea_n = design.nut_axial_stiffness_n
    assert 1.0 / at_face.axial_stiffness_n_per_m == pytest.approx(
        1.0 / at_node.axial_stiffness_n_per_m + length / ea_n, rel=1e-10)
    assert at_face.axial_displacement_m == pytest.approx(at_node.axial_displacement_m + force * length / ea_n,
                                                         rel=1e-9)
    # the held node now moves by the segment's stretch
    assert at_face.nut_displacement_m[at_face.held_nut_node] == pytest.approx(force * length / ea_n, rel=1e-9)
    assert at_face.nut_face_distance_m == length


def test_face_distance_from_the_design(design):
    """Table 1: the nut (65 mm) centred on the engaged threads (74 pitches of 0.4 mm) leaves
    17.7 mm to each face; on the line of action the nut-side contacts lie 2 r_r tan(b) = 7 mm
    further along +z: 24.7 mm from the same-side face, 10.7 mm from the opposite-side one."""
    assert nut_face_distance_m(design, "same-side") == 0.0
    assert nut_face_distance_m(design, "same-side", "face") == pytest.approx(17.7e-3, rel=1e-12)
    assert nut_face_distance_m(design, "same-side", "face", "line-of-action") == pytest.approx(24.7e-3, rel=1e-12)
    assert nut_face_distance_m(design, "opposite-side", "face", "line-of-action") == pytest.approx(10.7e-3, rel=1e-12)
    with pytest.raises(ValueError, match="nut_held_at = 'face'"):
        nut_face_distance_m(design, "same-side", "end-thread", "line-of-action")
    with pytest.raises(ValueError, match="opposed-flanks"):
        nut_face_distance_m(design, "same-side", "face", "line-of-action", "opposed-flanks")
    with pytest.raises(ValueError, match="nut_held_at"):
        nut_face_distance_m(design, "same-side", "housing")
    from dataclasses import replace
    with pytest.raises(ValueError, match="beyond the nut's end"):
        nut_face_distance_m(replace(design, nut_length_m=40e-3), "opposite-side", "face", "line-of-action")


# -- the rollers' rocking ---------------------------------------------------------------------------
def _arm(m, pitch):
    return (np.arange(m) - 0.5 * (m - 1)) * pitch / math.tan(BETA)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("opposed", [False, True])
def test_rocking_balance_and_compatibility(design, laws, loading, opposed):
    """Per roller with random gaps: every approach recomputed from the displacements and the
    rocking angles, every node in axial equilibrium, every roller in rocking equilibrium
    (``sum_j w_j s sum_f (Q^n - Q^s) = 0``), the bodies as wholes."""
    n, m, pitch = design.roller_count, design.threads_per_roller, design.thread_pitch_m
    rng = np.random.default_rng(3)
    q_mean = design.thread_normal_load_n(5000.0)
    approach = (q_mean / laws[0].coefficient_n_per_m1p5) ** (2 / 3)
    gap_s = approach * rng.uniform(-0.3, 0.6, (n, m))
    gap_n = approach * rng.uniform(-0.3, 0.6, (n, m))
    preload = design.thread_normal_preload_n if opposed else None
    force = 5000.0
    got = _solve(design, laws, force, loading, screw_side_gap_m=gap_s, nut_side_gap_m=gap_n,
                 opposed_flank_preload_n=preload, roller_rocking="free")
    assert not got.lumped and got.roller_rocking_rad is not None
    flanks = 2 if opposed else 1
    sigma = np.array([1.0, -1.0])[:flanks, None, None]
    w = _arm(m, pitch)[None, None, :]
    theta = got.roller_rocking_rad[None, :, None]
    u_s, u_r, u_n = got.screw_displacement_m, got.roller_displacement_m, got.nut_displacement_m
    e = [0.0, 0.0]
    if opposed:
        e = [(preload / law.coefficient_n_per_m1p5) ** (2 / 3) for law in laws]
    gaps = np.zeros((2, flanks, n, m))
    gaps[0, 0], gaps[1, 0] = gap_s, gap_n
    delta_s = sigma * S * (u_s[None, None, :] - u_r[None] - sigma * w * theta) + e[0] - gaps[0]
    delta_n = sigma * S * (u_r[None] + sigma * w * theta - u_n[None, None, :]) + e[1] - gaps[1]
    scale = S * np.max(np.abs(u_s))
    assert got.screw_side_approach_m == pytest.approx(delta_s, abs=1e-9 * scale)
    assert got.nut_side_approach_m == pytest.approx(delta_n, abs=1e-9 * scale)
    q_s = laws[0].coefficient_n_per_m1p5 * np.maximum(delta_s, 0.0) ** 1.5
    q_n = laws[1].coefficient_n_per_m1p5 * np.maximum(delta_n, 0.0) ** 1.5
    assert got.screw_side_normal_loads_n == pytest.approx(q_s, rel=1e-7, abs=1e-9 * q_mean)
    assert got.nut_side_normal_loads_n == pytest.approx(q_n, rel=1e-7, abs=1e-9 * q_mean)
    tol = 1e-8 * max(force, n * m * S * (preload or 0.0))
    axial_s = S * np.sum(sigma * got.screw_side_normal_loads_n, axis=0)
    axial_n = S * np.sum(sigma * got.nut_side_normal_loads_n, axis=0)
    # rollers: axial node balance (bar forces) and rocking balance
    ea_r = roller_root_axial_stiffness_n(design)
    t = ea_r / pitch * (u_r[:, :-1] - u_r[:, 1:])
    nodes = axial_s - axial_n
    nodes[:, :-1] -= t
    nodes[:, 1:] += t
    assert np.max(np.abs(nodes)) < tol
    moment = np.sum(_arm(m, pitch) * S * np.sum(got.nut_side_normal_loads_n - got.screw_side_normal_loads_n, axis=0),
                    axis=1)
    assert np.max(np.abs(moment)) < tol * pitch * m
    # the bodies as wholes
    assert abs(axial_s.sum() - force) < tol and abs(axial_n.sum() - force) < tol
    # rocking did something: the rollers tilt, and not all alike (their gaps differ)
    assert np.all(np.abs(got.roller_rocking_rad) > 0.0) and np.ptp(got.roller_rocking_rad) > 0.0


@pytest.mark.parametrize("loading", LOADINGS)
def test_rocking_lumped_equals_per_roller(design, laws, loading):
    lumped = _solve(design, laws, 5000.0, loading, roller_rocking="free")
    per_roller = _solve(design, laws, 5000.0, loading, roller_rocking="free", lumped=False)
    assert lumped.lumped and not per_roller.lumped
    assert per_roller.axial_stiffness_n_per_m == pytest.approx(lumped.axial_stiffness_n_per_m, rel=1e-9)
    assert per_roller.screw_side_normal_loads_n == pytest.approx(lumped.screw_side_normal_loads_n, rel=1e-8)
    assert per_roller.roller_rocking_rad == pytest.approx(lumped.roller_rocking_rad, rel=1e-8)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("case", ["rocking", "rocking-tooth", "rocking-opposed", "face-rocking"])
def test_tangent_with_rocking_and_face_matches_finite_differences(design, loading, case):
    kwargs = {"roller_rocking": "free"}
    if case == "rocking-tooth":
        kwargs["tooth_series"] = (8.66e7, 3.04e7)
    if case == "rocking-opposed":
        kwargs["arrangement"] = "opposed-flanks"
    if case == "face-rocking":
        kwargs.update(nut_held_at="face", nut_contacts="line-of-action")
    force, h = 5000.0, 0.5
    got = three_body_from_design(design, force, loading, **kwargs)
    up = three_body_from_design(design, force + h, loading, **kwargs).axial_displacement_m
    down = three_body_from_design(design, force - h, loading, **kwargs).axial_displacement_m
    assert got.axial_stiffness_n_per_m == pytest.approx(2 * h / (up - down), rel=1e-6)


def test_rigid_bodies_do_not_rock(design, laws):
    """Rigid screw, rollers and nut share the load uniformly; the first moment of a uniform
    share about the roller centre is zero, so the rollers stay upright (the arm is centred)."""
    rigid = three_body_load_distribution(
        5000.0, design.threads_per_roller, design.thread_pitch_m, math.inf, math.inf, math.inf,
        design.roller_count, laws[0], laws[1], BETA, roller_rocking="free")
    assert np.max(np.abs(rigid.roller_rocking_rad)) < 1e-12
    q = rigid.screw_side_normal_loads_n
    assert np.ptp(q) < 1e-9 * q.mean()


@pytest.mark.parametrize("loading", LOADINGS)
def test_two_threads_rigid_rocking_roller_is_the_two_bar_model(loading):
    """With two threads a rigid roller that rocks moves its two threads independently: it is
    the roller without a section (EA_r = 0, each thread a link), which is the two-bar model."""
    law = LinearThreadLaw(3e8)
    args = (1000.0, 2, 1e-3, 5e7, 2e8)
    rocking = three_body_load_distribution(*args, math.inf, 3, law, law, BETA, loading, roller_rocking="free")
    links = three_body_load_distribution(*args, 0.0, 3, law, law, BETA, loading)
    assert rocking.axial_stiffness_n_per_m == pytest.approx(links.axial_stiffness_n_per_m, rel=1e-10)
    assert rocking.screw_side_normal_loads_n == pytest.approx(links.screw_side_normal_loads_n, rel=1e-10)
    held = three_body_load_distribution(*args, math.inf, 3, law, law, BETA, loading)
    assert held.axial_stiffness_n_per_m > rocking.axial_stiffness_n_per_m * (1 + 1e-6)  # rocking is a freedom


def test_bad_geometry_inputs(design, laws):
    with pytest.raises(ValueError, match="roller_rocking"):
        _solve(design, laws, 5000.0, "same-side", roller_rocking="tilted")
    with pytest.raises(ValueError, match="roller_rocking = 'free' needs a roller body"):
        _solve(design, laws, 5000.0, "same-side", roller_rocking="free", roller_axial_stiffness_n=0.0)
    with pytest.raises(ValueError, match="nut_face_distance_m"):
        _solve(design, laws, 5000.0, "same-side", nut_face_distance_m=-1e-3)
