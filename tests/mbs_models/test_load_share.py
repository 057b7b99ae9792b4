"""The load share of a design (mbs_models.load_share) and what the models take from it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mbs_models.contacts import build_contacts, contact_law_set, model_thread_share
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.load_share import three_body_from_design, thread_load_share
from mbs_models.parameters import PRSADesign
from mbs_models.presets import CALIBRATED_STIFFNESS_SCALE, get_preset


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_two_bar_share_is_the_designs_own(loading, scale):
    design = PRSADesign(load_share="elastic", loading=loading)
    share = thread_load_share(design, 4000.0, stiffness_scale=scale)
    reference = design.thread_load_distribution(4000.0, stiffness_scale=scale)
    np.testing.assert_array_equal(share.screw_side_normal_loads_n, reference.thread_normal_loads_n)
    np.testing.assert_array_equal(share.nut_side_normal_loads_n, reference.thread_normal_loads_n)
    assert not share.sides_differ
    assert share.screw_side_load_ratio_max_to_mean == reference.load_ratio_max_to_mean


def test_uniform_share():
    design = PRSADesign()
    share = thread_load_share(design)
    np.testing.assert_allclose(share.screw_side_normal_loads_n, design.thread_normal_preload_n, rtol=1e-14)


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_three_body_sides_differ_and_carry_the_load(loading):
    design = PRSADesign(load_share="three-body", loading=loading)
    share = thread_load_share(design, 5000.0)
    assert share.sides_differ
    solved = share.three_body
    assert solved.screw_side_thread_loads_n.sum() == pytest.approx(5000.0, rel=1e-9)
    assert solved.nut_side_thread_loads_n.sum() == pytest.approx(5000.0, rel=1e-9)
    # the normal loads of one roller's contacts are the axial loads over n sin(b)
    n_sin_b = design.roller_count * np.sin(design.contact_angle_rad)
    np.testing.assert_allclose(share.screw_side_normal_loads_n * n_sin_b, solved.screw_side_thread_loads_n, rtol=1e-12)
    # the screw side concentrates more at the loaded end than the nut side
    assert share.screw_side_load_ratio_max_to_mean > share.nut_side_load_ratio_max_to_mean


def test_three_body_opposed_flanks_at_no_external_load_is_uniform():
    design = PRSADesign(load_share="three-body")
    share = thread_load_share(design, 3000.0, arrangement="opposed-flanks")
    np.testing.assert_allclose(share.screw_side_normal_loads_n, design.thread_normal_load_n(3000.0), rtol=1e-9)
    np.testing.assert_allclose(share.nut_side_normal_loads_n, design.thread_normal_load_n(3000.0), rtol=1e-9)


def test_soft_series_springs_even_out_the_share():
    """Limit: a linear spring far softer than Hertz in series with every contact makes the
    thread springs equal and, against much stiffer bodies, the share uniform."""
    design = PRSADesign(loading="same-side")
    ratios = [three_body_from_design(design, 5000.0, tooth_series=k).screw_side_load_ratio_max_to_mean
              for k in (np.inf, 1e7, 1e5, 1e3)]
    assert all(a > b for a, b in zip(ratios, ratios[1:]))
    assert ratios[-1] == pytest.approx(1.0, abs=1e-3)


def test_calibrated_model_carries_the_softened_share():
    """prsa study --load-share elastic on a calibrated preset: the share of the model's own
    (scaled) thread springs, not the full-Hertz one (max / mean 1.50)."""
    design = PRSADesign(load_share="elastic")
    options = get_preset("study-calibrated").options
    share = model_thread_share(design, options)
    reference = design.thread_load_distribution(stiffness_scale=CALIBRATED_STIFFNESS_SCALE)
    np.testing.assert_array_equal(share.screw_side_normal_loads_n, reference.thread_normal_loads_n)
    assert share.screw_side_load_ratio_max_to_mean < 1.1 < design.thread_load_distribution().load_ratio_max_to_mean


def test_three_body_in_the_linear_model_and_refused_by_the_nonlinear_ones():
    design = PRSADesign(load_share="three-body")
    options = replace(get_preset("study").options, form="roller")
    contacts = build_contacts(design, options)
    assert contacts.nut_preload_n is not None
    share = thread_load_share(design)
    np.testing.assert_allclose(contacts.preload_n[:75], share.screw_side_normal_loads_n, rtol=1e-12)
    np.testing.assert_allclose(contacts.nut_preload_n[:75], share.nut_side_normal_loads_n, rtol=1e-12)
    # the nut-side tangents follow the nut-side loads
    k_n = design.thread_meshing().nut_side.tangent_stiffness_n_per_m(share.nut_side_normal_loads_n)
    np.testing.assert_allclose(contacts.nut_tangent_n_per_m[:75], k_n, rtol=1e-12)
    result = solve_modes(build_linear_model(design, options), 12)
    assert result.first_of("axial") is not None
    with pytest.raises(ValueError, match="three-body"):
        contact_law_set(contacts, options)
