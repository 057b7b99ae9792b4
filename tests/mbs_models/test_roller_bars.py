"""Axially elastic rollers of the linear model (``ModelOptions.roller_axial = "elastic"``,
:mod:`mbs_models.roller_bars`) against the three-body load distribution, an independent solver
(:func:`contact_laws.three_body.three_body_load_distribution`: its own bars and Newton).

* the static axial response dF/du of the FE with elastic rollers, linearised at the three-body
  share, equals the three-body model's to round-off where the two have the same geometry (as in
  ``tests/mbs_models/test_chain_against_fe.py``: the nut as long as the engaged threads, a bar
  with a node per thread, held at the end thread, the nut-side contacts at their threads);
* the FE's own nonlinear static equilibrium under the axial load (Hertz contacts from zero
  approach, Newton on the full model) carries the three-body share contact by contact: the
  state the harmonic balance starts from is the model's own equilibrium;
* the bar's mass is the roller's, and as ``EA_r`` grows the rollers become the rigid ones.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mbs_models import linear
from mbs_models.contact_loss import contact_approach_maps
from mbs_models.contacts import build_contacts
from mbs_models.load_share import three_body_from_design
from mbs_models.options import ModelOptions
from mbs_models.parameters import PRSADesign
from tests.mbs_models.test_chain_against_fe import _hertz_tangents  # the three-body tangents per contact

LOAD_N = 5000.0


def _aligned_design(loading: str) -> PRSADesign:
    """Table 1, three-body share at 5 kN, the nut as long as the engaged threads, (m - 1) P."""
    design = replace(PRSADesign(), load_share="three-body", loading=loading, axial_preload_n=LOAD_N)
    return replace(design, nut_length_m=(design.threads_per_roller - 1) * design.thread_pitch_m)


def _model(design: PRSADesign, roller_axial: str, tangents=None) -> linear.LinearModel:
    """The FE with the three-body model's geometry: a nut bar of m - 1 elements (a node per
    thread), the nut-side contact points at their threads' axial positions; ``tangents``
    (screw side, nut side) in place of the share's."""
    options = ModelOptions(form="roller", nut="elastic", roller_axial=roller_axial)

    def contacts(des, opts):
        built = build_contacts(des, opts)
        nut_points = built.nut_points_m.copy()
        nut_points[:, 2] = built.screw_points_m[:, 2]
        changes = {"nut_points_m": nut_points}
        if tangents is not None:
            changes.update(screw_tangent_n_per_m=tangents[0], nut_tangent_n_per_m=tangents[1])
        return replace(built, **changes)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(linear, "build_contacts", contacts)
        patch.setattr(linear, "NUT_BAR_ELEMENTS", design.threads_per_roller - 1)
        return linear.build_linear_model(design, options)


def _held_free(model: linear.LinearModel) -> np.ndarray:
    """Free DOF with the nut's supported face held (its axial DOF removed)."""
    return np.setdiff1d(model.free, [model.layout.nut_slice.start + 2])


def _locked_rocking(model: linear.LinearModel, free: np.ndarray) -> np.ndarray:
    """``u = T q`` on ``free`` with each roller's rotation about its tangential axis e_t locked
    (rotations about e_r and the roller axis kept; test_chain_against_fe)."""
    transform = np.eye(model.layout.total)[:, free]
    drop, columns = [], []
    for i, theta in enumerate(model.contacts.roller_angles_rad):
        start = model.layout.roller_slice(i).start
        drop += [start + 3, start + 4]
        column = np.zeros(model.layout.total)
        column[start + 3], column[start + 4] = math.cos(theta), math.sin(theta)
        columns.append(column)
    return np.hstack([transform[:, ~np.isin(free, drop)], np.array(columns).T])


def _fe_stiffness(model: linear.LinearModel, lock_rocking: bool) -> float:
    """dF/du for a unit axial force on the screw axis at the first engaged thread."""
    free = _held_free(model)
    transform = _locked_rocking(model, free) if lock_rocking else np.eye(model.layout.total)[:, free]
    load = model.point_map(model.mesh.thread_z_m[0])[2]
    q = np.linalg.solve(transform.T @ model.stiffness @ transform, transform.T @ load)
    return 1.0 / float(load @ (transform @ q))


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_fe_with_elastic_rollers_is_the_three_body_model(loading):
    """The three-body model's geometry (nut held at the end thread, contacts at the threads,
    rocking held): dF/du of the FE with elastic rollers at the three-body tangents equals the
    three-body model's with its elastic rollers (measured 4e-13); rigid FE rollers at the same
    tangents are stiffer."""
    design = _aligned_design(loading)
    chain = three_body_from_design(design, LOAD_N)
    tangents = _hertz_tangents(design, chain)
    elastic = _model(design, "elastic", tangents)
    assert elastic.layout.roller_bar_dofs == design.threads_per_roller - 1
    assert _fe_stiffness(elastic, lock_rocking=True) == pytest.approx(chain.axial_stiffness_n_per_m, rel=1e-9)
    rigid = _fe_stiffness(_model(design, "rigid", tangents), lock_rocking=True)
    assert rigid / chain.axial_stiffness_n_per_m - 1.0 > 1e-5


@pytest.mark.slow  # about 20 s each: a 324-element nut makes the contact assembly dense
@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_fe_with_elastic_rollers_is_the_three_body_model_in_the_fe_geometry(loading):
    """The FE's own geometry (nut held at its face, nut-side contacts on the line of action,
    rollers free to rock; the three-body options ``FE_GEOMETRY``), a 162-pitch nut with 324
    elements putting a node at every nut-side contact: equal to round-off (measured 1e-12 and
    7e-13)."""
    from mbs_models.stiffness_chain import FE_GEOMETRY

    design = replace(PRSADesign(), load_share="three-body", loading=loading, axial_preload_n=LOAD_N)
    design = replace(design, nut_length_m=(design.threads_per_roller - 1 + 88) * design.thread_pitch_m)
    chain = three_body_from_design(design, LOAD_N, **{**FE_GEOMETRY, "roller_axial_stiffness_n": None})
    tangents = _hertz_tangents(design, chain)

    def contacts(des, opts):
        return replace(build_contacts(des, opts), screw_tangent_n_per_m=tangents[0], nut_tangent_n_per_m=tangents[1])

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(linear, "build_contacts", contacts)
        patch.setattr(linear, "NUT_BAR_ELEMENTS", 324)
        model = linear.build_linear_model(design, ModelOptions(form="roller", nut="elastic", roller_axial="elastic"))
    assert _fe_stiffness(model, lock_rocking=False) == pytest.approx(chain.axial_stiffness_n_per_m, rel=1e-9)


def _static_equilibrium(model: linear.LinearModel, design: PRSADesign) -> tuple[np.ndarray, np.ndarray]:
    """The FE's own nonlinear static state under ``LOAD_N`` on the screw axis at the first
    engaged thread, the nut's face held, the rollers' rocking locked: Newton on ``K_s u + G^T F(G u) = f`` with every contact
    the physical Hertz law ``k delta^1.5`` from zero approach (no gaps: the nominal design).
    Returns the (screw-side, nut-side) contact forces [N]."""
    meshing = design.thread_meshing()
    with pytest.MonkeyPatch.context() as patch:  # the maps rebuild the nut body: the model's bar
        patch.setattr(linear, "NUT_BAR_ELEMENTS", design.threads_per_roller - 1)
        screw_rows, nut_rows = contact_approach_maps(model)
    g = np.vstack([screw_rows, nut_rows])
    contacts = model.contacts
    k = np.concatenate([np.full(contacts.count, meshing.screw_side.stiffness_coefficient_n_per_m1p5),
                        np.full(contacts.count, meshing.nut_side.stiffness_coefficient_n_per_m1p5)])
    k_t = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
    k_s = model.stiffness - g.T @ (k_t[:, None] * g)  # everything but the contacts
    transform = _locked_rocking(model, _held_free(model))  # the three-body rollers do not rock
    g, k_s = g @ transform, transform.T @ k_s @ transform
    f = transform.T @ model.point_map(model.mesh.thread_z_m[0])[2] * LOAD_N
    u = np.linalg.solve(k_s + g.T @ (k_t[:, None] * g), f)  # the linear state at the share's tangents
    for _ in range(50):
        delta = g @ u
        force = k * np.maximum(delta, 0.0) ** 1.5
        tangent = 1.5 * k * np.sqrt(np.maximum(delta, 0.0))
        residual = k_s @ u + g.T @ force - f
        if np.linalg.norm(residual) <= 1e-11 * LOAD_N:
            break
        u -= np.linalg.solve(k_s + g.T @ (tangent[:, None] * g), residual)
    else:  # pragma: no cover - a failure message, not a result
        raise AssertionError(f"Newton did not converge: residual {np.linalg.norm(residual):.3g} N")
    force = k * np.maximum(g @ u, 0.0) ** 1.5
    return force[: contacts.count], force[contacts.count :]


def test_the_three_body_share_is_the_fe_equilibrium_with_elastic_rollers():
    """The nonlinear FE with elastic rollers, solved for its own static state from zero approach,
    carries the three-body share at every contact, screw side and nut side (measured 3e-10 of
    the largest force); with rigid FE rollers its state is the three-body model's with rigid
    rollers instead, whose screw-side loads differ by percent from the elastic share's."""
    design = _aligned_design("same-side")
    chain = three_body_from_design(design, LOAD_N)
    screw, nut = _static_equilibrium(_model(design, "elastic"), design)
    expected_screw = chain.screw_side_normal_loads_n[0].ravel()
    expected_nut = chain.nut_side_normal_loads_n[0].ravel()
    scale = float(expected_screw.max())
    assert np.max(np.abs(screw - expected_screw)) < 1e-7 * scale
    assert np.max(np.abs(nut - expected_nut)) < 1e-7 * scale
    assert np.max(np.abs(expected_screw - expected_nut)) > 1e-2 * scale  # the sides do differ

    rigid_chain = three_body_from_design(design, LOAD_N, roller_axial_stiffness_n=math.inf)
    screw_r, nut_r = _static_equilibrium(_model(design, "rigid"), design)
    assert np.max(np.abs(screw_r - rigid_chain.screw_side_normal_loads_n[0].ravel())) < 1e-7 * scale
    assert np.max(np.abs(screw_r - expected_screw)) > 1e-2 * scale


def test_bar_mass_is_the_roller_mass_and_stiff_bars_are_rigid_rollers():
    """Each roller's axial mass (uz and its bar together, a rigid axial motion) is
    ``roller_mass_kg``; the root section's bars soften the modes (none gets stiffer), and with
    100 times the root section's EA the frequencies approach the rigid-roller model's at the
    rate 1 / EA_r (the error 100 times smaller)."""
    from mbs_models import load_share
    from mbs_models.linear import solve_modes

    design = PRSADesign()
    elastic = linear.build_linear_model(design, ModelOptions(form="roller", nut="rigid", roller_axial="elastic"))
    layout = elastic.layout
    for i in (0, 5):
        rigid_axial = np.zeros(layout.total)
        rigid_axial[layout.roller_slice(i).start + 2] = 1.0
        assert float(rigid_axial @ elastic.mass @ rigid_axial) == pytest.approx(design.roller_mass_kg, rel=1e-12)
        bar = layout.roller_bar_slice(i)
        assert bar.stop - bar.start == design.threads_per_roller - 1
    rigid = linear.build_linear_model(design, ModelOptions(form="roller", nut="rigid"))
    f_rigid = solve_modes(rigid, 10).frequencies_hz
    f_elastic = solve_modes(elastic, 10).frequencies_hz
    assert np.all(f_elastic <= f_rigid * (1.0 + 1e-9))
    base = load_share.roller_root_axial_stiffness_n(design)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(load_share, "roller_root_axial_stiffness_n", lambda d: 100.0 * base)
        stiff = linear.build_linear_model(design, ModelOptions(form="roller", nut="rigid", roller_axial="elastic"))
    error_root = np.max(np.abs(f_elastic / f_rigid - 1.0))  # measured 3.5e-4 (the lateral pair)
    error_stiff = np.max(np.abs(solve_modes(stiff, 10).frequencies_hz / f_rigid - 1.0))  # measured 3.6e-6
    assert 1e-5 < error_root < 1e-2
    assert 0.005 * error_root < error_stiff < 0.02 * error_root  # the rigid limit, at the rate 1 / EA_r


def test_roller_axial_option_is_checked():
    """``roller_axial`` names its allowed values; ``elastic`` needs the roller form."""
    with pytest.raises(ValueError, match="roller_axial = 'bendy' is unknown; allowed rigid, elastic"):
        ModelOptions(form="roller", roller_axial="bendy")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="allowed form: roller"):
        ModelOptions(form="study", roller_axial="elastic")
    assert ModelOptions(form="roller", roller_axial="elastic").as_bare().roller_axial == "rigid"
