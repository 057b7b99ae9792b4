"""Elastic load distribution along the threads against the shear-lag closed form."""

import math

import numpy as np
import pytest

from contact_laws import (
    LOADINGS,
    HertzThreadLaw,
    LinearThreadLaw,
    continuous_layer_loads_n,
    thread_load_distribution,
)
from mbs_models import PRSADesign


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def _bars(design):
    e = 210e9
    return e * math.pi * design.screw_radius_m**2, e * math.pi * (design.nut_outer_radius_m**2 - design.nut_radius_m**2)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("layer_factor", [1.0, 10.0])
def test_linear_limit_equals_continuous_layer(design, loading, layer_factor):
    """Linear thread springs: the discrete bars-and-springs solution equals the
    cosh distribution of two bars joined by a continuous elastic layer (Sopwith
    1948) within 1 % (the scheme is second order in lambda P: measured < 4e-4).
    layer_factor 10 makes lambda L = 4: the first thread carries 3-4x the mean."""
    ea_s, ea_n = _bars(design)
    q = design.thread_normal_preload_n
    k = layer_factor * float(design.thread_meshing().series_tangent_stiffness_n_per_m(q))
    beta, n, m, pitch = design.contact_angle_rad, design.roller_count, design.threads_per_roller, design.thread_pitch_m
    got = thread_load_distribution(5000.0, m, pitch, ea_s, ea_n, LinearThreadLaw(k), beta, n, loading)
    reference = continuous_layer_loads_n(5000.0, m, pitch, ea_s, ea_n, n * k * math.sin(beta) ** 2, loading)
    assert np.max(np.abs(got.thread_axial_loads_n / reference - 1.0)) < 0.01
    assert got.load_ratio_max_to_mean > 1.3  # genuinely non-uniform
    assert got.thread_normal_loads_n == pytest.approx(got.thread_axial_loads_n / (n * math.sin(beta)), rel=1e-14)


def test_closed_form_limits(design):
    """The closed form itself: same-side peak lambda L coth(lambda L) times the mean
    (Sopwith), opposite-side with a rigid nut the same (a = 0), and a uniform
    layer when the layer is very soft."""
    ea_s, ea_n = _bars(design)
    m, pitch = 75, 0.4e-3
    k_a = 4.0e7
    lam = math.sqrt(k_a / pitch * (1 / ea_s + 1 / ea_n))
    loads = continuous_layer_loads_n(1.0, m, pitch, ea_s, ea_n, k_a, "same-side")
    # first strip: int_0^P q dz = 1 - sinh(lam (L - P)) / sinh(lam L)
    length = m * pitch
    assert loads[0] == pytest.approx(1 - math.sinh(lam * (length - pitch)) / math.sinh(lam * length), rel=1e-12)
    rigid_nut = continuous_layer_loads_n(1.0, m, pitch, ea_s, 1e30, k_a, "opposite-side")
    assert rigid_nut == pytest.approx(continuous_layer_loads_n(1.0, m, pitch, ea_s, 1e30, k_a, "same-side"), rel=1e-9)
    soft = continuous_layer_loads_n(1.0, m, pitch, ea_s, ea_n, 1e-3, "same-side")
    assert soft == pytest.approx(np.full(m, 1 / m), rel=1e-6)


@pytest.mark.parametrize("loading", LOADINGS)
def test_rigid_screw_and_nut_share_uniformly(design, loading):
    law = HertzThreadLaw(design.thread_meshing().series_coefficient_n_per_m1p5)
    got = thread_load_distribution(
        5000.0, 75, design.thread_pitch_m, math.inf, math.inf, law, design.contact_angle_rad, 11, loading
    )
    assert got.thread_axial_loads_n == pytest.approx(np.full(75, 5000.0 / 75), rel=1e-12)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("load_n", [1000.0, 5000.0, 20000.0])
def test_hertz_loads_sum_to_the_applied_load(design, loading, load_n):
    ea_s, ea_n = _bars(design)
    law = HertzThreadLaw(design.thread_meshing().series_coefficient_n_per_m1p5)
    got = thread_load_distribution(load_n, 75, design.thread_pitch_m, ea_s, ea_n, law, design.contact_angle_rad, 11, loading)
    assert abs(got.thread_axial_loads_n.sum() / load_n - 1.0) < 1e-9
    assert np.all(got.thread_axial_loads_n > 0.0)
    # compatibility holds at the solution: each thread's load follows from its approach
    beta = design.contact_angle_rad
    from_law = 11 * math.sin(beta) * law.elastic(got.relative_displacement_m * math.sin(beta))[0]
    assert from_law == pytest.approx(got.thread_axial_loads_n, rel=1e-9)
    # the loaded end carries the most (same side: monotone)
    if loading == "same-side":
        assert np.all(np.diff(got.thread_axial_loads_n) < 0.0)


def test_design_share_and_concentration(design):
    """Default design, physical Hertz threads: the same-side loading concentrates
    more than the opposite-side one (linear theory: lambda L coth(lambda L) is the
    largest end value of q), and a softer layer (stiffness scale) evens it out."""
    from dataclasses import replace

    same = replace(design, load_share="elastic").thread_load_distribution()
    opposite = replace(design, load_share="elastic", loading="opposite-side").thread_load_distribution()
    soft = replace(design, load_share="elastic").thread_load_distribution(stiffness_scale=0.064)
    uniform = design.thread_load_distribution()
    assert uniform.load_ratio_max_to_mean == pytest.approx(1.0, abs=1e-12)
    assert same.load_ratio_max_to_mean > opposite.load_ratio_max_to_mean > 1.0
    assert 1.0 < soft.load_ratio_max_to_mean < same.load_ratio_max_to_mean


def test_bad_input(design):
    law = LinearThreadLaw(1e7)
    with pytest.raises(ValueError, match="loading = 'sideways' is unknown; allowed same-side, opposite-side"):
        thread_load_distribution(1.0, 5, 4e-4, 1e8, 1e8, law, 0.7, 11, "sideways")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"axial_load_n = 0.0 is out of range; allowed \(0, inf\)"):
        thread_load_distribution(0.0, 5, 4e-4, 1e8, 1e8, law, 0.7, 11)
    with pytest.raises(ValueError, match="screw_axial_stiffness_n"):
        thread_load_distribution(1.0, 5, 4e-4, -1.0, 1e8, law, 0.7, 11)
