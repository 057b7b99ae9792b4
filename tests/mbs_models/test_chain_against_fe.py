"""The stiffness chain's zone stiffness against the static axial response of the linear FE model.

Verification item of the issue "A predictive stiffness chain".  The chain's zone stiffness is
``three_body_from_design(design, F).axial_stiffness_n_per_m``: dF/du between the screw at the
first engaged thread (where F enters) and the nut's held node.  The FE reference is
``build_linear_model`` in the roller form with ``nut = "elastic"``, whose contact springs carry
the tangents of the design's load share at the design's preload (``load_share = "three-body"``:
the same solution the chain's number comes from).  A unit axial force goes on the screw axis at
the first engaged thread, the nut's supported face is held (its axial DOF is removed from the
free set, the limit of a very stiff housing), K u = f is solved on the free DOF and
dF/du = 1 / u.

What separates the two models, and what the tests below do with it:

* **the nut outside the engaged zone**: the FE nut is a 65 mm bar held at its face, 17.7 mm
  from the first (same side) or last (opposite side) engaged thread; the three-body nut ends,
  and is held, at the end thread.  This segment carries all of F: a series spring
  EA_n / 17.7 mm = 15.8 kN/um that the chain's zone (and its links) does not have;
* **the nut-side contact positions**: the FE puts each nut-side contact on the screw-side
  contact's line of action, 2 r_r tan(b) = 7 mm towards +z (120.2 ... 149.8 mm; the rollers
  end at 143 mm); the three-body puts it at the thread.  With a uniform bar this is a series
  spring EA_n / 7 mm, softening on the same side (loads further from the held face) and
  stiffening on the opposite side;
* **the nut's discretisation**: 13 linear elements with interpolated contacts against a node
  per thread (about 0.01 %);
* **the roller's rocking**: an FE roller is a rigid body whose tilt about its tangential
  axis (a radial rocking in its axial plane) only the threads hold; a three-body roller rocks
  only with ``roller_rocking = "free"`` (default ``"held"``); the older tests lock the FE's
  rocking by a constraint;
* **the roller's axial elasticity**: FE rollers are rigid; the chain's rollers are bars of
  their root section.  ``roller_axial_stiffness_n = inf`` makes the three-body rollers rigid;
* the housing spring (a series spring on the held face's single DOF, the chain's separate
  ``nut_support`` link), the lateral and radial DOF (not excited: 11 equal rollers evenly
  spaced decouple the axial response exactly) and the screw section (both E pi r_s^2) need
  nothing.

Where the physics is the same (rigid rollers without rocking, the nut a bar with a node per
thread over the engaged threads, held at the end thread, contacts at the threads, the same
per-contact tangents) the FE and the three-body agree to round-off (measured 4e-13).
The chain's own number differs from that FE at the chain's own tangents by its rollers'
elasticity alone: the FE is 0.29 % (same side) and 1.16 % (opposite side) stiffer at 5 kN.
The FE as built (face held) is 16.4 % (same side) and 9.9 % (opposite side) softer than the
chain at 5 kN: the nut outside the zone with the 7 mm contact shift takes 16.0 % (same side)
and 7.6 % (opposite side; the hand formula below holds within 0.05 %), the rollers' rocking
0.8 % and 3.7 %, their elasticity -0.3 % and -1.2 %.

The chain's options that put the FE's physics into the chain (``nut_held_at = "face"``,
``nut_contacts = "line-of-action"``, ``roller_rocking = "free"``, with rigid rollers as the
FE's) meet the issue's 0.5 %: against the FE as built, +0.04 % / +0.25 % (5 kN) and +0.07 % /
+0.37 % (20 kN), same / opposite side; at the chain's own tangents the rest (0.05-0.06 %) is
the FE's 13-element nut, and with a nut whose bar has a node at every contact the two agree
to 1e-12 (the last tests below).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mbs_models import linear
from mbs_models.contacts import build_contacts
from mbs_models.load_share import three_body_from_design
from mbs_models.options import ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.stiffness_chain import stiffness_chain


def _design(loading: str, load_n: float) -> PRSADesign:
    """Table 1 with the three-body share (the FE's tangents then come from the chain's own
    solution), loaded by ``load_n``, the preload at which the FE takes its tangents."""
    return replace(PRSADesign(), load_share="three-body", loading=loading, axial_preload_n=load_n)


def _hertz_tangents(design: PRSADesign, solved) -> tuple[np.ndarray, np.ndarray]:
    """Per-contact tangents (screw side, nut side) of a three-body solution, in the FE's
    contact order (roller, thread): ``1.5 k sqrt(delta)`` at the solved approaches."""
    meshing = design.thread_meshing()
    k_s = meshing.screw_side.stiffness_coefficient_n_per_m1p5
    k_n = meshing.nut_side.stiffness_coefficient_n_per_m1p5
    d_s = np.maximum(solved.screw_side_approach_m[0], 0.0).ravel()
    d_n = np.maximum(solved.nut_side_approach_m[0], 0.0).ravel()
    return 1.5 * k_s * np.sqrt(d_s), 1.5 * k_n * np.sqrt(d_n)


def _fe_axial_stiffness(
    design: PRSADesign,
    *,
    lock_rocking: bool = False,
    nut_contacts_at_threads: bool = False,
    engaged_nut_per_thread: bool = False,
    engaged_nut: bool = False,
    tangents: tuple[np.ndarray, np.ndarray] | None = None,
    housing_n_per_m: float | None = None,
    nut_bar_elements: int | None = None,
) -> tuple[float, np.ndarray, linear.LinearModel]:
    """dF/du of the linear FE model (roller form, elastic nut) for a unit axial force on the
    screw axis at the first engaged thread; returns (stiffness, full displacement, model).

    ``housing_n_per_m = None`` holds the nut's supported face (its axial DOF removed from
    the free set); a value keeps the face on a housing spring of that stiffness.

    The closer-physics variants, none of which is an option of the model:

    * ``lock_rocking``: each roller's rotation about its tangential axis e_t is constrained
      to 0 (its rotations restricted to e_r and the roller axis; exact, u = T q);
    * ``nut_contacts_at_threads``: the nut-side contact points at their thread's axial
      position (the screw side's), not 7 mm along the line of action (``build_contacts``
      wrapped; with the rocking locked the contact radius is immaterial);
    * ``engaged_nut``: the design's nut as long as the engaged threads, (m - 1) P, centred
      like them, so its bar ends (and is held) at the end thread as in the three-body model;
      ``engaged_nut_per_thread`` also gives that bar m - 1 elements, a node per thread
      (``NUT_BAR_ELEMENTS`` patched in ``mbs_models.linear``);
    * ``tangents``: the per-contact tangents (screw side, nut side) in place of the share's;
    * ``nut_bar_elements``: the nut bar's element count (``NUT_BAR_ELEMENTS`` patched).
    """
    m = design.threads_per_roller
    if engaged_nut or engaged_nut_per_thread:
        design = replace(design, nut_length_m=(m - 1) * design.thread_pitch_m)
    options = ModelOptions(form="roller", nut="elastic")
    if housing_n_per_m is not None:
        options = options.with_(nut_housing_axial_stiffness_n_per_m=housing_n_per_m)

    def contacts(des: PRSADesign, opts: ModelOptions):
        built = build_contacts(des, opts)
        changes: dict[str, np.ndarray] = {}
        if nut_contacts_at_threads:
            nut_points = built.nut_points_m.copy()
            nut_points[:, 2] = built.screw_points_m[:, 2]
            changes["nut_points_m"] = nut_points
        if tangents is not None:
            changes["screw_tangent_n_per_m"], changes["nut_tangent_n_per_m"] = tangents
        return replace(built, **changes) if changes else built

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(linear, "build_contacts", contacts)
        if engaged_nut_per_thread:
            patch.setattr(linear, "NUT_BAR_ELEMENTS", m - 1)
        elif nut_bar_elements is not None:
            patch.setattr(linear, "NUT_BAR_ELEMENTS", nut_bar_elements)
        model = linear.build_linear_model(design, options)
    # the variants took effect
    if tangents is not None:
        assert np.array_equal(model.contacts.screw_tangent_n_per_m, tangents[0])
        assert np.array_equal(model.contacts.nut_tangent_n_per_m, tangents[1])
    if nut_contacts_at_threads:
        assert np.array_equal(model.contacts.nut_points_m[:, 2], model.contacts.z_m)
    if engaged_nut_per_thread:
        assert model.layout.nut_bar_dofs == m - 1
    layout = model.layout
    free = model.free
    if housing_n_per_m is None:
        free = np.setdiff1d(free, [layout.nut_slice.start + 2])  # the supported face's uz
    transform = np.eye(layout.total)[:, free]
    if lock_rocking:
        drop = []
        columns = []
        for i, theta in enumerate(model.contacts.roller_angles_rad):
            start = layout.roller_slice(i).start
            drop += [start + 3, start + 4]  # rx, ry
            column = np.zeros(layout.total)
            column[start + 3], column[start + 4] = math.cos(theta), math.sin(theta)  # rotation about e_r
            columns.append(column)
        keep = ~np.isin(free, drop)
        transform = np.hstack([transform[:, keep], np.array(columns).T])
    load = model.point_map(model.mesh.thread_z_m[0])[2]  # axial, screw axis, first engaged thread
    stiffness = transform.T @ model.stiffness @ transform
    q = np.linalg.solve(stiffness, transform.T @ load)
    u = transform @ q
    return 1.0 / float(load @ u), u, model


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_fe_contacts_carry_the_chain_tangents(loading):
    """With the three-body share, ``build_contacts`` gives every contact the tangent that the
    chain's solution has there: the FE is linearised about the chain's own state."""
    design = _design(loading, 5000.0)
    chain = three_body_from_design(design, 5000.0)
    contacts = build_contacts(design, ModelOptions(form="roller", nut="elastic"))
    assert contacts.nut_preload_n is not None  # the sides' loads differ: the three-body share
    screw, nut = _hertz_tangents(design, chain)
    np.testing.assert_allclose(contacts.screw_tangent_n_per_m, screw, rtol=1e-12)
    np.testing.assert_allclose(contacts.nut_tangent_n_per_m, nut, rtol=1e-12)


@pytest.mark.parametrize(
    ("loading", "load_n"),
    [("same-side", 5000.0), ("opposite-side", 5000.0), ("same-side", 20000.0), ("opposite-side", 20000.0)],
)
def test_fe_equals_the_three_body_chain_where_the_physics_is_the_same(loading, load_n):
    """Rigid rollers without rocking, the nut a bar with a node per thread over the engaged
    threads held at the end thread, contacts at the threads, the tangents of the three-body
    solution with rigid rollers: the FE's static axial response is the chain's dF/du."""
    design = _design(loading, load_n)
    rigid = three_body_from_design(design, load_n, roller_axial_stiffness_n=math.inf)
    k_fe, u, model = _fe_axial_stiffness(
        design, lock_rocking=True, nut_contacts_at_threads=True, engaged_nut_per_thread=True,
        tangents=_hertz_tangents(design, rigid),
    )
    assert k_fe == pytest.approx(rigid.axial_stiffness_n_per_m, rel=1e-9)  # measured 4e-13
    # the lateral and radial DOF are not excited: the screw's lateral displacements and
    # bending rotations vanish against its axial displacement
    screw = u[: model.layout.screw_dofs].reshape(-1, 5)
    assert np.max(np.abs(screw[:, [0, 1]])) < 1e-9 * np.max(np.abs(screw[:, 2]))
    assert np.max(np.abs(screw[:, [3, 4]])) * design.screw_radius_m < 1e-9 * np.max(np.abs(screw[:, 2]))


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_what_separates_the_fe_as_built_from_the_chain(loading):
    """Every difference between the FE as built and the chain, each against a closed form or a
    bound that needs no tuning (numbers at 5 kN in the module docstring)."""
    load = 5000.0
    design = _design(loading, load)
    chain = three_body_from_design(design, load).axial_stiffness_n_per_m
    held, _, _ = _fe_axial_stiffness(design)
    # the housing: a spring on the held face's one DOF, exactly in series
    k_housing = 1.0e9
    on_housing, _, _ = _fe_axial_stiffness(design, housing_n_per_m=k_housing)
    assert on_housing == pytest.approx(1.0 / (1.0 / held + 1.0 / k_housing), rel=1e-9)

    # the FE at the chain's own tangents with every FE-side difference removed: the chain
    # differs from it only by the rollers' axial elasticity, a constraint the FE adds
    # (rigid rollers), so the FE is stiffer
    matched, _, _ = _fe_axial_stiffness(
        design, lock_rocking=True, nut_contacts_at_threads=True, engaged_nut_per_thread=True)
    assert chain < matched

    # the nut's discretisation: 13 elements against a node per thread, same nut
    coarse, _, _ = _fe_axial_stiffness(design, lock_rocking=True, nut_contacts_at_threads=True,
                                       engaged_nut=True)
    assert coarse == pytest.approx(matched, rel=5e-4)  # measured +0.011 %

    # the nut outside the engaged zone and the 7 mm shift of the nut-side contacts: for a
    # uniform bar both are a series spring EA_n / L, L = 17.7 mm + 7 mm (same side: the loads
    # sit further from the held face) or 17.7 mm - 7 mm (opposite side); the rest is the
    # 13-element bar of the full nut
    outside = 0.5 * (design.nut_length_m - (design.threads_per_roller - 1) * design.thread_pitch_m)
    shift = 2.0 * design.roller_radius_m * math.tan(design.contact_angle_rad)
    assert outside == pytest.approx(17.7e-3, rel=1e-9) and shift == pytest.approx(7.0e-3, rel=1e-9)
    length = outside + shift if loading == "same-side" else outside - shift
    full_nut, _, _ = _fe_axial_stiffness(design, lock_rocking=True)
    assert full_nut == pytest.approx(1.0 / (1.0 / matched + length / design.nut_axial_stiffness_n), rel=1e-3)
    # (measured +0.045 % same side, +0.050 % opposite side)

    # the rollers' rocking: a freedom the FE has and the three-body model has not, so the FE
    # with it is softer, both on the matched nut and as built
    rocking, _, _ = _fe_axial_stiffness(design, nut_contacts_at_threads=True,
                                        engaged_nut_per_thread=True)
    assert rocking < matched
    assert held < full_nut


# -- the chain with the FE's geometry (nut held at its face, contacts on the line of action,
# -- rollers that rock) ---------------------------------------------------------------------------
FE_GEOMETRY = {"nut_held_at": "face", "nut_contacts": "line-of-action", "roller_rocking": "free"}


@pytest.mark.parametrize(
    ("loading", "rocking"),
    [("same-side", "free"), ("opposite-side", "free"),
     pytest.param("same-side", "held", marks=pytest.mark.slow),  # about 4 s each (a 324-element nut)
     pytest.param("opposite-side", "held", marks=pytest.mark.slow)],
)
def test_fe_geometry_options_are_the_fe_physics_exactly(loading, rocking):
    """The chain's options ``nut_held_at = "face"``, ``nut_contacts = "line-of-action"`` and
    ``roller_rocking`` against the FE as built (full nut held at its face, nut-side contacts
    7 mm along the line of action, rollers free to rock, or with the rocking locked), rigid
    rollers in both, the FE at the chain's tangents.  A nut of 162 pitches (64.8 mm) with 324
    bar elements puts every nut-side contact on an FE node, so the FE's nut bar is the chain's
    exactly: equal to round-off (measured 1e-12)."""
    load = 5000.0
    design = _design(loading, load)
    m, pitch = design.threads_per_roller, design.thread_pitch_m
    design = replace(design, nut_length_m=(m - 1 + 88) * pitch)
    chain = three_body_from_design(design, load, roller_axial_stiffness_n=math.inf,
                                   **{**FE_GEOMETRY, "roller_rocking": rocking})
    k_fe, _, _ = _fe_axial_stiffness(design, tangents=_hertz_tangents(design, chain), nut_bar_elements=324,
                                     lock_rocking=rocking == "held")
    assert chain.axial_stiffness_n_per_m == pytest.approx(k_fe, rel=1e-9)


@pytest.mark.parametrize(
    ("loading", "load_n"),
    [("same-side", 5000.0), ("opposite-side", 5000.0), ("same-side", 20000.0), ("opposite-side", 20000.0)],
)
def test_chain_with_the_fe_options_equals_the_fe_as_built(loading, load_n):
    """The issue's check: the chain's end-to-end stiffness with the options that match the FE as
    built (nut to its held face, nut-side contacts on the line of action, rocking rollers,
    rigid rollers) against the FE as built (its 13-element nut, its own tangents: those of the
    design's default three-body share) within 0.5 % (measured +0.04 %, +0.25 % at 5 kN and
    +0.07 %, +0.37 % at 20 kN, same / opposite side).  The default chain is 11-27 % stiffer."""
    design = _design(loading, load_n)
    k_fe, _, _ = _fe_axial_stiffness(design)
    matched = stiffness_chain(design, load_n, **FE_GEOMETRY, roller_axial_stiffness_n=math.inf)
    assert matched.zone_n_per_m == pytest.approx(k_fe, rel=5e-3)
    assert not matched.link("nut_to_face").in_series  # inside the solved zone, not counted twice
    default = stiffness_chain(design, load_n)
    assert abs(default.zone_n_per_m / k_fe - 1.0) > 0.05
    # what is left at the chain's own tangents is the FE's 13-element nut (interpolated
    # contacts; 0.046-0.064 %, gone with the aligned nut above)
    own, _, _ = _fe_axial_stiffness(design, tangents=_hertz_tangents(design, three_body_from_design(
        design, load_n, roller_axial_stiffness_n=math.inf, **FE_GEOMETRY)))
    assert matched.zone_n_per_m == pytest.approx(own, rel=1e-3)


@pytest.mark.parametrize("rocking", ["free", "held"])
def test_rocking_with_opposed_flanks_is_the_fe_physics(rocking):
    """Opposed flanks under 3 kN on the preload (the flanks carry unequal loads, so the rocking
    is excited): the three-body rollers' rocking against the FE's, rigid nut and rigid rollers
    in both, the FE at the chain's tangents.  With opposed flanks the FE's carrier does not hold
    the roller's translation along e_r, a freedom the three-body model has not (+1.1e-4 in
    dF/du): it is locked here (a stiff spring), and the two agree to round-off (measured 5e-13)."""
    from contact_laws.load_distribution import HertzThreadLaw
    from contact_laws.three_body import three_body_load_distribution

    design = replace(PRSADesign(), load_share="three-body")
    meshing = design.thread_meshing()
    laws = (HertzThreadLaw(meshing.screw_side.stiffness_coefficient_n_per_m1p5),
            HertzThreadLaw(meshing.nut_side.stiffness_coefficient_n_per_m1p5))
    chain = three_body_load_distribution(
        3000.0, design.threads_per_roller, design.thread_pitch_m, design.screw_axial_stiffness_n, math.inf, math.inf,
        design.roller_count, laws[0], laws[1], design.contact_angle_rad, "same-side",
        opposed_flank_preload_n=design.thread_normal_preload_n, roller_rocking=rocking)
    tangents = tuple(1.5 * law.coefficient_n_per_m1p5 * np.sqrt(np.maximum(approach, 0.0)).ravel()
                     for law, approach in zip(laws, (chain.screw_side_approach_m, chain.nut_side_approach_m)))

    def contacts(des: PRSADesign, opts: ModelOptions):  # (flank, roller, thread): the chain's order
        return replace(build_contacts(des, opts), screw_tangent_n_per_m=tangents[0], nut_tangent_n_per_m=tangents[1])

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(linear, "build_contacts", contacts)
        model = linear.build_linear_model(design, ModelOptions(form="roller", nut="rigid",
                                                               preload_arrangement="opposed-flanks"))
    layout, stiffness = model.layout, model.stiffness.copy()
    lock = 1e18  # N/m and N m/rad: rigid against the contacts' ~1e9
    for i, theta in enumerate(model.contacts.roller_angles_rad):
        start = layout.roller_slice(i).start
        directions = [(start, start + 1)] + ([(start + 3, start + 4)] if rocking == "held" else [])
        for a, b in directions:  # translation along e_r; rotation about e_t (rocking held)
            g = np.zeros(layout.total)
            g[a], g[b] = (math.cos(theta), math.sin(theta)) if a == start else (-math.sin(theta), math.cos(theta))
            stiffness += lock * np.outer(g, g)
    free = np.setdiff1d(model.free, [layout.nut_slice.start + 2])  # the nut held axially
    force = model.point_map(model.mesh.thread_z_m[0])[2][free]
    k_fe = 1.0 / float(force @ np.linalg.solve(stiffness[np.ix_(free, free)], force))
    assert chain.axial_stiffness_n_per_m == pytest.approx(k_fe, rel=1e-9)
    if rocking == "free":
        assert np.max(np.abs(chain.roller_rocking_rad)) > 0.0
