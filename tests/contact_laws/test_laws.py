"""Unilateral Hertz law with preload and damping."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contact_laws import HertzLaw, hertz_force_n, preload_deflection_m, series_stiffness_coefficient

K = 1.0e10  # N/m^1.5


def test_unilateral_and_vectorised():
    u = np.linspace(-2e-6, 2e-6, 9)
    f = hertz_force_n(u, K)
    assert f.shape == u.shape
    assert np.all(f[u <= 0] == 0.0)
    assert f[-1] == pytest.approx(K * (2e-6) ** 1.5)
    law = HertzLaw.from_preload(K, 100.0, damping="viscous", viscous_damping_n_s_per_m=1e3)
    # separated contact: no force even when closing fast; never tensile
    far = -2 * law.preload_deflection_m
    assert law.force_n(far, 10.0) == 0.0
    assert np.all(law.force_n(np.array([0.0, -0.99 * law.preload_deflection_m]), -1e3) >= 0.0)


def test_preload_and_tangent():
    law = HertzLaw.from_preload(K, 100.0)
    assert law.preload_n == pytest.approx(100.0, rel=1e-12)
    assert law.preload_deflection_m == pytest.approx((100.0 / K) ** (2 / 3), rel=1e-12)
    h = 1e-4 * law.preload_deflection_m
    numeric = (law.force_n(h) - law.force_n(-h)) / (2 * h)
    assert law.tangent_stiffness_at_preload_n_per_m == pytest.approx(numeric, rel=1e-7)
    assert law.tangent_stiffness_at_preload_n_per_m == pytest.approx(1.5 * 100.0 / law.preload_deflection_m)


def test_hunt_crossley_equivalent_damping():
    law = HertzLaw.from_preload(K, 50.0, damping="hunt-crossley", hunt_crossley_alpha_s_per_m=0.2)
    v = 1e-4
    numeric = (law.force_n(0.0, v) - law.force_n(0.0, -v)) / (2 * v)
    assert law.equivalent_viscous_damping_n_s_per_m == pytest.approx(numeric, rel=1e-9)


@settings(max_examples=50, deadline=None)
@given(k1=st.floats(1e8, 1e12), k2=st.floats(1e8, 1e12), q=st.floats(1e-2, 1e4))
def test_series_coefficient(k1, k2, q):
    k = series_stiffness_coefficient(k1, k2)
    assert (q / k) ** (2 / 3) == pytest.approx((q / k1) ** (2 / 3) + (q / k2) ** (2 / 3), rel=1e-10)


def test_bad_input():
    with pytest.raises(ValueError, match="damping"):
        HertzLaw(K, damping="coulomb")
    with pytest.raises(ValueError, match="stiffness_coefficient"):
        preload_deflection_m(-1.0, 1.0)


# -- the vectorised law of the dynamic models -------------------------------------------
from contact_laws import ContactLawSet, series_hertz_approach_m  # noqa: E402


def _law_set(model: str, series: float | None = None) -> ContactLawSet:
    return ContactLawSet(
        stiffness_coefficient_n_per_m1p5=np.array([1e10, 3e10, 5e9]),
        damping_n_s_per_m=np.array([50.0, 20.0, 0.0]),
        preload_n=np.array([100.0, 40.0, 10.0]),
        damping_model=model,  # type: ignore[arg-type]
        series_stiffness_n_per_m=None if series is None else np.full(3, series),
    )


@pytest.mark.parametrize("model", ["viscous", "hunt-crossley"])
@pytest.mark.parametrize("series", [None, 2e7])
def test_law_set_derivatives_match_finite_differences(model: str, series: float | None) -> None:
    law = _law_set(model, series)
    rng = np.random.default_rng(1)
    delta = rng.uniform(0.5e-6, 5e-6, size=(20, 3))
    rate = rng.uniform(-2e-3, 2e-3, size=(20, 3))
    force, d_delta, d_rate = law.evaluate(delta, rate)
    h, hv = 1e-12, 1e-9
    fd_delta = (law.force_n(delta + h, rate) - law.force_n(delta - h, rate)) / (2 * h)
    fd_rate = (law.force_n(delta, rate + hv) - law.force_n(delta, rate - hv)) / (2 * hv)
    on = force > 0
    assert np.allclose(d_delta[on], fd_delta[on], rtol=1e-5)
    assert np.allclose(d_rate[on], fd_rate[on], rtol=1e-5, atol=1e-9)


def test_law_set_unilateral_and_the_two_damping_models_at_closing() -> None:
    viscous, hunt = _law_set("viscous"), _law_set("hunt-crossley")
    tiny = np.full(3, 1e-15)
    closing = np.full(3, 1e-2)
    # viscous: the force jumps to c delta' when a contact closes; Hunt-Crossley: it vanishes with delta
    assert viscous.force_n(tiny, closing)[0] == pytest.approx(50.0 * 1e-2, rel=1e-6)
    assert hunt.force_n(tiny, closing)[0] < 1e-9
    # open contacts carry nothing, and no contact pulls
    assert np.all(viscous.force_n(-tiny, closing) == 0.0)
    assert np.all(hunt.force_n(np.full(3, 1e-6), np.full(3, -1e3))[:2] == 0.0)  # (the third is undamped)


def test_hunt_crossley_has_the_viscous_small_amplitude_damping_at_the_preload() -> None:
    law = _law_set("hunt-crossley")
    delta0 = (law.preload_n / law.stiffness_coefficient_n_per_m1p5) ** (2 / 3)
    force, _, d_rate = law.evaluate(delta0, np.zeros(3))
    assert np.allclose(force, law.preload_n, rtol=1e-12)
    assert np.allclose(d_rate, law.damping_n_s_per_m, rtol=1e-12)


def test_series_compliance_closed_form() -> None:
    """delta = d_H + F / k_L with F = k d_H^1.5; the tangent is the series tangent."""
    k, k_l = 1e10, 3e6
    delta = np.geomspace(1e-9, 1e-3, 13)
    d_h = series_hertz_approach_m(delta, np.full(13, k), np.full(13, k_l))
    force = k * d_h**1.5
    assert np.allclose(d_h + force / k_l, delta, rtol=1e-12)
    law = ContactLawSet(np.full(13, k), 0.0, 1.0, series_stiffness_n_per_m=np.full(13, k_l))
    f, tangent = law.elastic(delta)
    assert np.allclose(f, force, rtol=1e-12)
    assert np.allclose(tangent, 1 / (1 / (1.5 * k * np.sqrt(d_h)) + 1 / k_l), rtol=1e-12)
    # the stored energy is the integral of the force
    one = ContactLawSet(np.array([k]), 0.0, 1.0, series_stiffness_n_per_m=np.array([k_l]))
    fine = np.linspace(1e-6, 1e-5, 2001)[:, None]
    e = one.potential_j(fine)[:, 0]
    mid = 0.5 * (fine[1:] + fine[:-1])
    assert np.allclose(np.diff(e) / np.diff(fine[:, 0]), one.force_n(mid)[:, 0], rtol=1e-4)


def test_law_set_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="damping_model"):
        ContactLawSet(np.ones(2), 0.0, 1.0, damping_model="coulomb")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="stiffness_coefficient"):
        ContactLawSet(np.array([1.0, -1.0]), 0.0, 1.0)
    with pytest.raises(ValueError, match="series_stiffness"):
        ContactLawSet(np.ones(2), 0.0, 1.0, series_stiffness_n_per_m=np.zeros(2))
