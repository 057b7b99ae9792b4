"""The elastic load share under every option that reaches it, against independent numbers.

Paths: ``contact_laws.thread_load_distribution`` itself, ``PRSADesign.thread_load_distribution``
with a stiffness scale, the model's per-contact preloads (``mbs_models.contacts.build_contacts``:
stiffness scale, user thread stiffness, lumping, both forms), every preset's scale, the
study-literal springs and ``prsa stiffness`` (physical threads).  References:

* exact scaling laws of the two-bar equations (no solver internals):
  - threads scaled by kappa (Hertz coefficient x kappa^1.5, or a linear spring x kappa) share
    the load exactly as unscaled threads on bars of rigidity ``EA / kappa``;
  - a Hertz share at load ``s F`` on bars ``EA s^(1/3)`` is the share at F on bars ``EA``;
* the linear limit: with the calibrated scale the share is nearly uniform, and the Hertz
  share must match the two-bar share of ``LinearThreadLaw(kappa k_t)`` (k_t the series
  Hertz tangent at the mean load) and Sopwith's continuous-layer closed form;
* the series coefficient of two Hertz contacts, ``(k_s^-2/3 + k_n^-2/3)^-3/2``;
* symmetry of the opposite-side share for equal bars; the numbers README.md states.

Each test fails when a stiffness scale is ignored or applied twice (checked inside).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from contact_laws.load_distribution import (
    HertzThreadLaw,
    LinearThreadLaw,
    continuous_layer_loads_n,
    thread_load_distribution,
)
from mbs_models import PRSADesign
from mbs_models.contacts import build_contacts, study_literal_springs
from mbs_models.mesh import thread_groups
from mbs_models.options import ModelOptions
from mbs_models.presets import CALIBRATED_STIFFNESS_SCALE, PRESETS

LOADINGS = ("same-side", "opposite-side")
KAPPA = CALIBRATED_STIFFNESS_SCALE


def _design(loading: str = "same-side", **changes) -> PRSADesign:
    return PRSADesign(load_share="elastic", loading=loading, **changes)


def _series_coefficient(design: PRSADesign) -> float:
    """Two Hertz contacts in series: delta = (Q/k_s)^(2/3) + (Q/k_n)^(2/3) = (Q/k)^(2/3)."""
    meshing = design.thread_meshing()
    ks = meshing.screw_side.stiffness_coefficient_n_per_m1p5
    kn = meshing.nut_side.stiffness_coefficient_n_per_m1p5
    return (ks ** (-2.0 / 3.0) + kn ** (-2.0 / 3.0)) ** -1.5


def _reference_share(design: PRSADesign, kappa: float, load: float | None = None) -> np.ndarray:
    """Per-thread normal loads of physical Hertz threads on bars EA / kappa (the scaling law)."""
    return thread_load_distribution(
        design.axial_preload_n if load is None else load, design.threads_per_roller, design.thread_pitch_m,
        design.screw_axial_stiffness_n / kappa, design.nut_axial_stiffness_n / kappa,
        HertzThreadLaw(_series_coefficient(design)), design.contact_angle_rad, design.roller_count, design.loading,
    ).thread_normal_loads_n


def _not_uniform(loads: np.ndarray) -> float:
    return float(np.max(np.abs(loads / loads.mean() - 1.0)))


def test_series_coefficient_closed_form():
    design = PRSADesign()
    assert design.thread_meshing().series_coefficient_n_per_m1p5 == pytest.approx(_series_coefficient(design), rel=1e-12)


# -- scaling laws of the two-bar problem ------------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("kappa", [KAPPA, 0.25, 3.0])
def test_scaled_hertz_threads_equal_unscaled_threads_on_bars_divided_by_kappa(loading, kappa):
    d = _design(loading)
    args = (d.axial_preload_n, 75, d.thread_pitch_m)
    coefficient = _series_coefficient(d)
    scaled = thread_load_distribution(*args, d.screw_axial_stiffness_n, d.nut_axial_stiffness_n,
                                      HertzThreadLaw(coefficient * kappa**1.5), d.contact_angle_rad, 11, loading)
    bars = thread_load_distribution(*args, d.screw_axial_stiffness_n / kappa, d.nut_axial_stiffness_n / kappa,
                                    HertzThreadLaw(coefficient), d.contact_angle_rad, 11, loading)
    assert scaled.thread_axial_loads_n == pytest.approx(bars.thread_axial_loads_n, rel=1e-9)
    # the approaches scale by 1/kappa (the tangent at a load scales by kappa)
    assert scaled.relative_displacement_m == pytest.approx(bars.relative_displacement_m / kappa, rel=1e-9)
    physical = thread_load_distribution(*args, d.screw_axial_stiffness_n, d.nut_axial_stiffness_n,
                                        HertzThreadLaw(coefficient), d.contact_angle_rad, 11, loading)
    assert np.max(np.abs(scaled.thread_axial_loads_n - physical.thread_axial_loads_n)) > 1e-3 * d.axial_preload_n / 75


@pytest.mark.parametrize("loading", LOADINGS)
def test_scaled_linear_threads_equal_bars_divided_by_kappa_and_the_share_is_load_independent(loading):
    d = _design(loading)
    k = 5.0e6
    kappa = 0.3

    def share(law, load, ea_factor=1.0):
        return thread_load_distribution(load, 75, d.thread_pitch_m, d.screw_axial_stiffness_n * ea_factor,
                                        d.nut_axial_stiffness_n * ea_factor, law, d.contact_angle_rad, 11, loading)

    a = share(LinearThreadLaw(kappa * k), 5000.0)
    b = share(LinearThreadLaw(k), 5000.0, 1.0 / kappa)
    assert a.thread_axial_loads_n == pytest.approx(b.thread_axial_loads_n, rel=1e-9)
    c = share(LinearThreadLaw(kappa * k), 1234.0)
    assert c.share == pytest.approx(a.share, rel=1e-9)


@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("s", [0.2, 8.0])
def test_hertz_share_load_scaling_law(loading, s):
    """Loads s T and approaches s^(2/3) w solve the equations with bars EA s^(1/3)."""
    d = _design(loading)
    law = HertzThreadLaw(_series_coefficient(d))

    def run(load, factor):
        return thread_load_distribution(load, 75, d.thread_pitch_m, d.screw_axial_stiffness_n * factor,
                                        d.nut_axial_stiffness_n * factor, law, d.contact_angle_rad, 11, loading)

    base = run(5000.0, 1.0)
    scaled = run(5000.0 * s, s ** (1.0 / 3.0))
    assert scaled.share == pytest.approx(base.share, rel=1e-9)
    assert scaled.relative_displacement_m == pytest.approx(s ** (2.0 / 3.0) * base.relative_displacement_m, rel=1e-9)


def test_opposite_side_share_is_symmetric_for_equal_bars():
    d = _design("opposite-side")
    ea = d.screw_axial_stiffness_n
    r = thread_load_distribution(5000.0, 75, d.thread_pitch_m, ea, ea, HertzThreadLaw(_series_coefficient(d)),
                                 d.contact_angle_rad, 11, "opposite-side")
    assert r.thread_axial_loads_n == pytest.approx(r.thread_axial_loads_n[::-1], rel=1e-9)
    assert _not_uniform(r.thread_axial_loads_n) > 0.05


# -- the design's share with a stiffness scale -------------------------------------------------
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("kappa", [1.0, KAPPA, 0.5])
def test_design_share_with_a_stiffness_scale_is_the_bar_scaling_reference(loading, kappa):
    d = _design(loading)
    got = d.thread_load_distribution(stiffness_scale=kappa).thread_normal_loads_n
    assert got == pytest.approx(_reference_share(d, kappa), rel=1e-8)
    if kappa != 1.0:  # ignored, or applied twice, gives another share
        for wrong in (1.0, kappa**2):
            assert np.max(np.abs(got - _reference_share(d, wrong))) > 1e-3 * got.mean()


@pytest.mark.parametrize("loading", LOADINGS)
def test_calibrated_share_is_the_linear_two_bar_share_of_kappa_kt(loading):
    """Near-uniform share: the Hertz threads act as their tangent kappa k_t at the mean load."""
    d = _design(loading)
    q_mean = d.thread_normal_preload_n
    kt = float(d.thread_meshing().series_tangent_stiffness_n_per_m(q_mean))
    # tangent of F = k delta^1.5 at Q: 1.5 k^(2/3) Q^(1/3) (independent of the meshing's method)
    assert kt == pytest.approx(1.5 * _series_coefficient(d) ** (2.0 / 3.0) * q_mean ** (1.0 / 3.0), rel=1e-9)
    hertz = d.thread_load_distribution(stiffness_scale=KAPPA).share
    linear = thread_load_distribution(d.axial_preload_n, 75, d.thread_pitch_m, d.screw_axial_stiffness_n,
                                      d.nut_axial_stiffness_n, LinearThreadLaw(KAPPA * kt), d.contact_angle_rad, 11,
                                      loading).share
    layer = continuous_layer_loads_n(d.axial_preload_n, 75, d.thread_pitch_m, d.screw_axial_stiffness_n,
                                     d.nut_axial_stiffness_n, 11 * math.sin(d.contact_angle_rad) ** 2 * KAPPA * kt, loading)
    deviation = float(np.max(np.abs(linear - 1.0)))
    assert 0.01 < deviation < 0.05
    assert np.max(np.abs(hertz - linear)) < 0.01 * deviation
    assert np.max(np.abs(hertz - layer / layer.mean())) < 0.01 * deviation


@pytest.mark.parametrize("loading,physical,calibrated", [("same-side", 1.50, 1.03), ("opposite-side", 1.34, 1.02)])
def test_readme_concentrations(loading, physical, calibrated):
    """README: 1.50x (same side) / 1.34x (opposite side) the mean on the first thread with
    physical Hertz, about 1.03x with the calibrated threads."""
    d = _design(loading)
    assert d.thread_load_distribution().load_ratio_max_to_mean == pytest.approx(physical, abs=0.005)
    assert d.thread_load_distribution(stiffness_scale=KAPPA).load_ratio_max_to_mean == pytest.approx(calibrated, abs=0.01)


def test_uniform_share_ignores_the_scale():
    d = PRSADesign()
    for kappa in (1.0, KAPPA):
        loads = d.thread_load_distribution(stiffness_scale=kappa).thread_normal_loads_n
        assert loads == pytest.approx(np.full(75, d.axial_preload_n / (11 * 75 * math.sin(d.contact_angle_rad))), rel=1e-14)


# -- the model's per-contact preloads -------------------------------------------------------------
@pytest.mark.parametrize("form", ["study", "roller"])
@pytest.mark.parametrize("loading", LOADINGS)
@pytest.mark.parametrize("lumped", [None, 15])
def test_model_preloads_are_the_scaled_share(form, loading, lumped):
    d = _design(loading)
    options = ModelOptions(form=form, stiffness_scale=KAPPA, lumped_contacts=lumped)
    contacts = build_contacts(d, options)
    q = _reference_share(d, KAPPA)
    groups = thread_groups(75, lumped)
    expected = np.array([q[g].sum() for g in groups])
    for roller in range(11):
        mine = contacts.roller_index == roller
        assert contacts.preload_n[mine] == pytest.approx(expected, rel=1e-8)
    # the tangents: kappa times the physical Hertz tangent at each thread's load, summed per group
    ks = d.thread_meshing().screw_side.tangent_stiffness_n_per_m(q)
    expected_ks = KAPPA * np.array([np.sum(ks[g]) for g in groups])
    assert contacts.screw_tangent_n_per_m[contacts.roller_index == 0] == pytest.approx(expected_ks, rel=1e-8)


def test_model_preloads_with_a_user_thread_stiffness():
    """A user series stiffness k_u scales the threads by f = k_u / k_t(Q_mean) (times kappa):
    the share is that of physical threads on bars EA / (kappa f)."""
    d = _design("same-side")
    kt = float(d.thread_meshing().series_tangent_stiffness_n_per_m(d.thread_normal_preload_n))
    user = 3.0 * kt
    kappa = 0.5
    contacts = build_contacts(d, ModelOptions(thread_stiffness_n_per_m=user, stiffness_scale=kappa))
    q = _reference_share(d, kappa * user / kt)
    assert contacts.preload_n[contacts.roller_index == 0] == pytest.approx(q, rel=1e-8)
    assert np.max(np.abs(q - _reference_share(d, kappa))) > 1e-3 * q.mean()


class _HertzWithLinearSpring:
    """Hertz pair in series with a linear spring: delta(Q) = (Q / k)^(2/3) + Q / k_L,
    inverted by Newton's method on Q (written here, independent of the package's law)."""

    def __init__(self, coefficient: float, linear: float) -> None:
        self.k, self.kl = coefficient, linear

    def elastic(self, approach_m):
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        q = np.minimum(self.k * delta**1.5, self.kl * delta)  # a bracket from below of the root
        for _ in range(100):
            d = (np.maximum(q, 1e-300) / self.k) ** (2.0 / 3.0) + q / self.kl
            slope = (2.0 / 3.0) * np.maximum(q, 1e-300) ** (-1.0 / 3.0) * self.k ** (-2.0 / 3.0) + 1.0 / self.kl
            q = np.maximum(q - (d - delta) / slope, 0.0)
        slope = (2.0 / 3.0) * np.maximum(q, 1e-300) ** (-1.0 / 3.0) * self.k ** (-2.0 / 3.0) + 1.0 / self.kl
        return q, 1.0 / slope


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_shares_with_its_own_scale(name):
    """Every preset's thread springs share the preload on their own stiffness scale (and,
    with tooth and ring springs in series, on the Hertz + linear-spring law)."""
    from mbs_models.tooth_springs import tooth_springs

    preset = PRESETS[name]
    d = _design("same-side")
    options = preset.options
    kappa = options.stiffness_scale
    tooth = getattr(options, "tooth", "design")  # a preset's own tooth springs override the design's
    teeth = tooth_springs(d if tooth == "design" else replace(d, tooth_compliance=tooth))
    if teeth.model != "off":
        if kappa != 1.0:
            pytest.skip("a stiffness scale with tooth springs in series: no independent reading of the scale")
        pair = 1.0 / (1.0 / teeth.screw_side_n_per_m + 1.0 / teeth.nut_side_n_per_m)
        law = _HertzWithLinearSpring(_series_coefficient(d), pair)
        q = thread_load_distribution(d.axial_preload_n, 75, d.thread_pitch_m, d.screw_axial_stiffness_n,
                                     d.nut_axial_stiffness_n, law, d.contact_angle_rad, 11, d.loading).thread_normal_loads_n
        assert np.max(np.abs(q - _reference_share(d, 1.0))) > 1e-3 * q.mean()  # the springs matter
    else:
        q = _reference_share(d, kappa)
    if options.spring_model == "study-literal":
        from contact_laws import study_deflection_m

        meshing = d.thread_meshing()
        z = np.arange(75.0)
        _, k = study_literal_springs(d, options, z)
        beta = d.contact_angle_rad
        reference = q / (study_deflection_m(meshing.screw_side, q, beta) + study_deflection_m(meshing.nut_side, q, beta))
        assert k == pytest.approx(kappa * reference, rel=1e-8)
        return
    contacts = build_contacts(d, options)
    assert contacts.preload_n[contacts.roller_index == 0] == pytest.approx(q, rel=1e-8)


def test_prsa_stiffness_elastic_share_uses_the_physical_threads():
    from comparisons.studies.stiffness import stiffness_summary

    for loading in LOADINGS:
        d = _design(loading)
        summary = stiffness_summary(d)
        assert summary.thread_loads_n == pytest.approx(_reference_share(d, 1.0), rel=1e-8)
        # at another load: the load enters the share (Hertz: not load-independent)
        other = stiffness_summary(d, axial_load_n=500.0)
        assert other.thread_loads_n == pytest.approx(_reference_share(d, 1.0, 500.0), rel=1e-8)


def test_changed_bars_move_the_design_share():
    """The share follows the design's bars (screw radius and nut wall), not fixed numbers."""
    d = _design("same-side")
    thick = replace(d, nut_outer_radius_m=40e-3)
    a = d.thread_load_distribution().load_ratio_max_to_mean
    b = thick.thread_load_distribution().load_ratio_max_to_mean
    assert b < a
    assert thick.thread_load_distribution().thread_normal_loads_n == pytest.approx(_reference_share(thick, 1.0), rel=1e-8)
