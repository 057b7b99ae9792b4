"""Manufacturing errors (mbs_models.manufacturing_errors): the design field, the design file's
[errors] table, the gaps they give, and the three-body share and linear model with them."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from contact_laws.three_body import three_body_load_distribution  # noqa: F401  (the solver under test)
from mbs_models.contacts import build_contacts, model_thread_share
from mbs_models.design_files import design_from_dict, design_to_toml, load_design
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.load_share import (
    design_contact_gaps_m,
    thread_load_share,
    three_body_from_design,
)
from mbs_models.manufacturing_errors import (
    ManufacturingErrors,
    axial_deviation_gaps,
    contact_gaps_m,
    start_index,
)
from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.presets import get_preset

F = 5000.0
BASE = PRSADesign(load_share="three-body")
N, M = BASE.roller_count, BASE.threads_per_roller


def solve(errors: ManufacturingErrors, **kw):
    return three_body_from_design(replace(BASE, errors=errors), F, **kw)


@pytest.fixture(scope="module")
def nominal():
    return three_body_from_design(BASE, F)


def equilibrium_error(solved) -> float:
    """Largest force imbalance of the screw, every roller and the nut, relative to F."""
    s = solved.screw_side_roller_loads_n
    n = solved.nut_side_roller_loads_n
    screw = abs(F - s.sum())
    rollers = np.max(np.abs(s.sum(axis=1) - n.sum(axis=1)))
    nut = abs(n.sum() - F)
    return float(max(screw, rollers, nut) / F)


# -- the field and its checks ------------------------------------------------------------------
def test_default_is_zero_and_hashable():
    assert PRSADesign().errors == ManufacturingErrors()
    assert PRSADesign().errors.is_zero
    assert hash(PRSADesign(errors=ManufacturingErrors(roller_flank_offset_um=[1.0] * N)))
    assert not ManufacturingErrors(screw_lead_error_um=0.1).is_zero
    # the direction of a zero eccentricity is no error
    assert ManufacturingErrors(screw_eccentricity_angle_deg=30.0).is_zero


@pytest.mark.parametrize(("changes", "key"), [
    ({"screw_lead_error_um": 1e4}, "errors.screw_lead_error_um"),
    ({"screw_lead_error_um": math.nan}, "errors.screw_lead_error_um"),
    ({"nut_lead_error_um": "1"}, "errors.nut_lead_error_um"),
    ({"screw_eccentricity_um": -1.0}, "errors.screw_eccentricity_um"),
    ({"roller_index_error_deg": [0.0] * 10 + [45.0]}, "errors.roller_index_error_deg[10]"),
    ({"roller_pitch_error_um": [1.0, True]}, "errors.roller_pitch_error_um[1]"),
])
def test_out_of_range_names_the_key(changes, key):
    with pytest.raises(ParameterError) as info:
        ManufacturingErrors(**changes)
    assert info.value.key == key
    assert key in str(info.value) and ("allowed" in str(info.value) or "must be" in str(info.value))


@pytest.mark.parametrize(("changes", "key"), [
    ({"roller_flank_offset_um": [1.0] * 5}, "errors.roller_flank_offset_um"),
    ({"roller_pitch_error_um": [1.0] * 12}, "errors.roller_pitch_error_um"),
    ({"screw_lead_deviation_um": [0.0] * 74}, "errors.screw_lead_deviation_um"),
    ({"nut_start_offsets_um": [0.0] * 4}, "errors.nut_start_offsets_um"),
])
def test_lists_must_fit_the_design(changes, key):
    with pytest.raises(ParameterError) as info:
        PRSADesign(errors=ManufacturingErrors(**changes))
    assert info.value.key == key
    assert "allowed" in str(info.value)


def test_design_file_round_trip_and_nominal_text_unchanged(tmp_path):
    errors = ManufacturingErrors(screw_lead_error_um=2.0, roller_pitch_error_um=[0.5] * N, nut_eccentricity_um=3.0,
                                 nut_eccentricity_angle_deg=40.0, screw_start_offsets_um=[0, 1, -1, 0.5, 0])
    design = replace(BASE, errors=errors)
    text = design_to_toml(design)
    assert "[errors]" in text and "screw_lead_error_um = 2.0" in text
    assert design_from_dict(tomllib.loads(text)) == design
    path = tmp_path / "d.toml"
    path.write_text(text)
    assert load_design(path) == design
    # a design without errors is written without the table (keys and fingerprints keep their text)
    assert "[errors]" not in design_to_toml(BASE)
    assert design_from_dict(tomllib.loads(design_to_toml(BASE))) == BASE


@pytest.mark.parametrize(("table", "key"), [
    ({"errors": {"screw_lead_eror_um": 1.0}}, "errors.screw_lead_eror_um"),
    ({"errors": 3}, "errors"),
    ({"errors": {"roller_index_error_deg": [1.0, 2.0]}}, "errors.roller_index_error_deg"),
    ({"errors": {"screw_lead_error_um": 500.0}}, "errors.screw_lead_error_um"),
])
def test_design_file_errors_are_one_line_naming_the_key(table, key):
    with pytest.raises(ParameterError) as info:
        design_from_dict(table)
    assert info.value.key == key
    assert "\n" not in str(info.value)


def test_uniform_and_elastic_shares_refuse_errors():
    for share in ("uniform", "elastic"):
        design = PRSADesign(load_share=share, errors=ManufacturingErrors(screw_lead_error_um=1.0))
        with pytest.raises(ParameterError) as info:
            thread_load_share(design)
        assert info.value.key == "load_share" and "three-body" in str(info.value)


# -- the gaps --------------------------------------------------------------------------------------
def test_sign_convention_of_the_gaps():
    s = math.sin(BASE.contact_angle_rad)
    c = math.cos(BASE.contact_angle_rad)
    one = np.ones((1, 1))
    # screw flank +1 along +u: interference on the screw side, nothing on the nut side
    gs, gn = axial_deviation_gaps(one, 0.0, 0.0, BASE.contact_angle_rad, flanks=2)
    assert gs[0, 0, 0] == pytest.approx(-s) and gs[1, 0, 0] == pytest.approx(s) and np.all(gn == 0.0)
    # roller thread +1: opens its screw side, closes its nut side
    gs, gn = axial_deviation_gaps(0.0, one, 0.0, BASE.contact_angle_rad)
    assert gs[0, 0, 0] == pytest.approx(s) and gn[0, 0, 0] == pytest.approx(-s)
    # nut flank +1: opens the nut side
    gs, gn = axial_deviation_gaps(0.0, 0.0, one, BASE.contact_angle_rad)
    assert gn[0, 0, 0] == pytest.approx(s) and np.all(gs == 0.0)
    # a radial closure closes both flanks of both sides by cos(b) c / 2
    gs, gn = axial_deviation_gaps(0.0, 0.0, 0.0, BASE.contact_angle_rad, radial_closure_m=one, flanks=2)
    np.testing.assert_allclose(gs, -0.5 * c)
    np.testing.assert_allclose(gn, -0.5 * c)


def test_lead_errors_are_linear_from_the_first_engaged_thread():
    gs, gn = contact_gaps_m(ManufacturingErrors(screw_lead_error_um=3.0, nut_lead_error_um=-1.5), roller_count=N,
                            thread_count=M, pitch_m=BASE.thread_pitch_m, contact_angle_rad=BASE.contact_angle_rad,
                            screw_starts=5, nut_starts=5)
    s = math.sin(BASE.contact_angle_rad)
    ramp = np.arange(M) / (M - 1)
    np.testing.assert_allclose(gs[0], np.broadcast_to(-s * 3e-6 * ramp, (N, M)), atol=1e-18)
    np.testing.assert_allclose(gn[0], np.broadcast_to(s * -1.5e-6 * ramp, (N, M)), atol=1e-18)
    assert gs[0, 0, 0] == 0.0 and gn[0, :, 0].max() == 0.0


def test_every_roller_meets_the_starts_in_turn():
    theta = 2 * np.pi * np.arange(N) / N
    k = start_index(M, theta, 5)
    for i in range(N):
        assert set(np.unique(k[i])) == set(range(5))
        assert np.all((k[i, 1:] - k[i, :-1]) % 5 == 1)
    # the rollers sit at different phases of the 5-start helix
    assert len({int(k[i, 0]) for i in range(N)}) == 5


# -- the three-body share with errors ---------------------------------------------------------
def test_zero_errors_give_the_nominal_result_exactly(nominal):
    for errors in (ManufacturingErrors(), ManufacturingErrors(screw_eccentricity_angle_deg=10.0)):
        solved = solve(errors)
        for name in ("screw_side_normal_loads_n", "nut_side_normal_loads_n", "screw_displacement_m",
                     "roller_displacement_m"):
            np.testing.assert_array_equal(getattr(solved, name), getattr(nominal, name))
        assert solved.axial_stiffness_n_per_m == nominal.axial_stiffness_n_per_m
    share = thread_load_share(BASE, F)
    np.testing.assert_array_equal(share.screw_side_normal_loads_n, nominal.screw_side_normal_loads_n[0].mean(axis=0))
    assert design_contact_gaps_m(BASE) is None


RIGID = {
    "screw": ManufacturingErrors(screw_lead_deviation_um=[1.5] * M),
    "nut": ManufacturingErrors(nut_lead_deviation_um=[-2.0] * M),
    "rollers": ManufacturingErrors(roller_flank_offset_um=[0.7 * i - 3.0 for i in range(N)]),
    "index, N_s = N_n": ManufacturingErrors(roller_index_error_deg=[0.05 * (i - 5) for i in range(N)]),
    "screw and nut eccentric alike": ManufacturingErrors(screw_eccentricity_um=4.0, screw_eccentricity_angle_deg=20.0,
                                                         nut_eccentricity_um=4.0, nut_eccentricity_angle_deg=20.0),
}


@pytest.mark.parametrize("case", list(RIGID))
def test_a_rigid_translation_of_a_body_changes_no_thread_load(case, nominal):
    solved = solve(RIGID[case])
    scale = nominal.screw_side_normal_loads_n.max()
    for name in ("screw_side_normal_loads_n", "nut_side_normal_loads_n"):
        np.testing.assert_allclose(getattr(solved, name), getattr(nominal, name), rtol=0, atol=1e-9 * scale)
    assert solved.axial_stiffness_n_per_m == pytest.approx(nominal.axial_stiffness_n_per_m, rel=1e-9)


EQUILIBRIUM = {
    "lead and pitch": ManufacturingErrors(screw_lead_error_um=2.0, nut_lead_error_um=-1.0,
                                          roller_pitch_error_um=[0.3 * (i - 5) for i in range(N)]),
    "starts": ManufacturingErrors(screw_start_offsets_um=[0, 2, -1.5, 1, 0.5], nut_start_offsets_um=[1, 0, 0, -2, 0]),
    "eccentric screw": ManufacturingErrors(screw_eccentricity_um=3.0, screw_eccentricity_angle_deg=30.0),
    "everything": ManufacturingErrors(screw_lead_error_um=-3.0, roller_pitch_error_um=1.0, nut_eccentricity_um=2.0,
                                      screw_start_offsets_um=[0, 1, -1, 1, 0], roller_index_error_deg=[0.1] * N,
                                      screw_lead_deviation_um=[0.02 * (j % 7) for j in range(M)]),
}


@pytest.mark.parametrize("case", list(EQUILIBRIUM))
@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_every_body_is_in_equilibrium_with_errors(case, loading):
    solved = solve(EQUILIBRIUM[case], loading=loading)
    assert not solved.lumped
    assert equilibrium_error(solved) < 1e-9
    # unilateral: no contact pulls
    assert solved.screw_side_normal_loads_n.min() >= 0.0 and solved.nut_side_normal_loads_n.min() >= 0.0


def test_opposed_flanks_with_errors_hold_equilibrium():
    errors = EQUILIBRIUM["everything"]
    design = replace(BASE, errors=errors)
    solved = three_body_from_design(design, F, arrangement="opposed-flanks")
    assert solved.screw_side_normal_loads_n.shape == (2, N, M)
    assert equilibrium_error(solved) < 1e-9


def test_a_thread_pair_with_a_gap_beyond_its_approach_carries_nothing(nominal):
    i, j = 4, 10
    approach_s = nominal.screw_side_approach_m[0, i, j]
    approach_n = nominal.nut_side_approach_m[0, i, j]
    gap_s = np.zeros((N, M))
    gap_n = np.zeros((N, M))
    gap_s[i, j] = 1.05 * approach_s
    gap_n[i, j] = 1.05 * approach_n
    solved = three_body_from_design(BASE, F, screw_side_gap_m=gap_s, nut_side_gap_m=gap_n)
    assert solved.screw_side_normal_loads_n[0, i, j] == 0.0
    assert solved.nut_side_normal_loads_n[0, i, j] == 0.0
    # the total is kept, and the neighbours (same roller, next threads; same thread, other rollers) take more
    assert solved.screw_side_roller_loads_n.sum() == pytest.approx(F, rel=1e-12)
    assert solved.nut_side_roller_loads_n.sum() == pytest.approx(F, rel=1e-12)
    for a, b in ((i, j - 1), (i, j + 1), (i - 1, j), (i + 1, j)):
        assert solved.screw_side_normal_loads_n[0, a, b] > nominal.screw_side_normal_loads_n[0, a, b]
    assert equilibrium_error(solved) < 1e-9
    # the same through the design's errors: a measured screw table that opens thread j on every roller
    s = math.sin(BASE.contact_angle_rad)
    table = [0.0] * M
    table[j] = -1.05 * nominal.screw_side_approach_m[0, :, j].max() / s * 1e6
    solved = solve(ManufacturingErrors(screw_lead_deviation_um=table))
    assert np.all(solved.screw_side_normal_loads_n[0, :, j] == 0.0)
    assert solved.screw_side_thread_loads_n.sum() == pytest.approx(F, rel=1e-12)


def test_a_positive_screw_deviation_loads_a_thread_more_and_a_negative_opens_it(nominal):
    j = 30
    for sign in (1.0, -1.0):
        table = [0.0] * M
        table[j] = sign * 0.5
        solved = solve(ManufacturingErrors(screw_lead_deviation_um=table))
        more = solved.screw_side_thread_loads_n[j] > nominal.screw_side_thread_loads_n[j]
        assert more == (sign > 0)
        nut_table = [0.0] * M
        nut_table[j] = sign * 0.5
        solved = solve(ManufacturingErrors(nut_lead_deviation_um=nut_table))
        assert (solved.nut_side_thread_loads_n[j] > nominal.nut_side_thread_loads_n[j]) == (sign < 0)


def test_an_eccentric_screw_loads_the_rollers_it_approaches():
    solved = solve(ManufacturingErrors(screw_eccentricity_um=1.0, screw_eccentricity_angle_deg=0.0))
    rollers = solved.screw_side_roller_loads_n.sum(axis=1)
    assert int(np.argmax(rollers)) == 0  # roller 0 sits at azimuth 0, where the screw moved
    assert rollers.sum() == pytest.approx(F, rel=1e-12)


# -- the linear model with errors ---------------------------------------------------------------
def test_the_linear_model_takes_every_contacts_own_load():
    options = get_preset("physical").options_for(None)
    errors = ManufacturingErrors(screw_eccentricity_um=1.5, screw_start_offsets_um=[0, 1, -1, 0.5, 0])
    design = replace(BASE, errors=errors)
    share = model_thread_share(design, options)
    contacts = build_contacts(design, options)
    solved = share.three_body
    assert not solved.lumped
    layout = design.contact_layout(options.phasing, options.preload_arrangement)
    expected = solved.screw_side_normal_loads_n[layout.flank_index, layout.roller_index, layout.thread_index]
    if contacts.count == expected.size:  # per-thread contacts: one spring each
        np.testing.assert_allclose(contacts.preload_n, expected, rtol=1e-12, atol=0.0)
    assert np.any(contacts.preload_n == 0.0)  # open contacts: no preload ...
    assert np.all(contacts.screw_tangent_n_per_m[contacts.preload_n == 0.0] == 0.0)  # ... and no stiffness
    result = solve_modes(build_linear_model(design, options), 8)
    assert np.all(np.isfinite(result.frequencies_hz))


def test_rigid_translations_leave_the_modes_alone():
    options = get_preset("physical").options_for(None)
    nominal = solve_modes(build_linear_model(BASE, options), 8).frequencies_hz
    shifted = solve_modes(build_linear_model(replace(BASE, errors=RIGID["rollers"]), options), 8).frequencies_hz
    np.testing.assert_allclose(shifted, nominal, rtol=1e-8)
