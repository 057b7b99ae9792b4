"""Contact laws (values, analytic derivatives, damping mapping) and the Fourier basis."""

import numpy as np
import pytest

from mbs_models.steady_state import (
    CubicSpring,
    FourierBasis,
    HuntCrossleyHertz,
    ViscousHertz,
    default_time_samples,
    hunt_crossley_alpha_s_per_m,
)

K = 1.0e10
DELTA0 = (100.0 / K) ** (2.0 / 3.0)


def _laws():
    return [
        CubicSpring([2.0, 3.0, 1.0], [5e12, -1e12, 0.0]),
        ViscousHertz([K, 2 * K, 0.5 * K], [120.0, 50.0, 0.0]),
        HuntCrossleyHertz([K, 2 * K, 0.5 * K], [0.9, 2.0, 0.0]),
    ]


@pytest.mark.parametrize("law", _laws(), ids=["cubic", "viscous", "hunt-crossley"])
def test_derivatives_match_finite_differences(law):
    rng = np.random.default_rng(3)
    delta = rng.uniform(-1.0, 2.0, (40, 3)) * DELTA0
    rate = rng.uniform(-0.05, 0.05, (40, 3))
    force, k, c = law.evaluate(delta, rate)
    assert force.shape == k.shape == c.shape == (40, 3)
    hd, hr = 1e-7 * DELTA0, 1e-7
    fd_k = (law.evaluate(delta + hd, rate)[0] - law.evaluate(delta - hd, rate)[0]) / (2 * hd)
    fd_c = (law.evaluate(delta, rate + hr)[0] - law.evaluate(delta, rate - hr)[0]) / (2 * hr)
    # away from the kinks (delta = 0, clip of the force at 0)
    smooth = (np.abs(delta) > 1e-3 * DELTA0) & (np.abs(force) > 1e-3)
    if not isinstance(law, CubicSpring):
        smooth |= delta < -1e-3 * DELTA0
    assert np.allclose(k[smooth], fd_k[smooth], rtol=1e-5, atol=1e-6 * np.abs(k).max())
    assert np.allclose(c[smooth], fd_c[smooth], rtol=1e-5, atol=1e-6 * max(np.abs(c).max(), 1.0))


def test_viscous_hertz_is_the_exudyn_law():
    law = ViscousHertz([K], [100.0])
    delta = np.array([[-1e-7], [0.0], [1e-6], [1e-6], [1e-6]])
    rate = np.array([[1.0], [1.0], [0.0], [0.01], [-10.0]])
    force, _, _ = law.evaluate(delta, rate)
    expected = np.where(delta > 0, np.maximum(K * np.maximum(delta, 0) ** 1.5 + 100.0 * rate, 0.0), 0.0)
    assert np.allclose(force, expected, rtol=1e-14, atol=0.0)
    assert force[0, 0] == 0.0 and force[1, 0] == 0.0  # open: no force even when closing fast
    assert force[4, 0] == 0.0  # clipped: never tensile


def test_hunt_crossley_matches_viscous_damping_at_the_preload():
    c = 113.7
    law = HuntCrossleyHertz.matching_viscous([K], [c], [DELTA0])
    assert law.alpha_s_per_m[0] == pytest.approx(c / (K * DELTA0**1.5))
    assert hunt_crossley_alpha_s_per_m([c], [K], [DELTA0])[0] == pytest.approx(c / 100.0, rel=1e-12)
    _, _, damping = law.evaluate(np.array([[DELTA0]]), np.array([[0.0]]))
    assert damping[0, 0] == pytest.approx(c, rel=1e-12)
    # continuous at delta = 0 even when closing fast
    force, _, _ = law.evaluate(np.array([[1e-15], [-1e-15]]), np.array([[5.0], [5.0]]))
    assert force[0, 0] < 1e-9 and force[1, 0] == 0.0


def test_law_arguments_are_checked():
    with pytest.raises(ValueError, match="stiffness_n_per_m1p5"):
        ViscousHertz([-1.0], [1.0])
    with pytest.raises(ValueError, match="damping_n_s_per_m"):
        ViscousHertz([K], [-1.0])
    with pytest.raises(ValueError, match="alpha_s_per_m"):
        HuntCrossleyHertz([K], [np.nan])
    with pytest.raises(ValueError, match="one length"):
        ViscousHertz([K, K], [1.0, 1.0, 1.0])


def test_fourier_basis():
    basis = FourierBasis.build(4, 32)
    assert np.allclose(basis.analysis @ basis.synthesis, np.eye(9), atol=1e-13)
    tau = basis.time_rad
    coefficients = np.random.default_rng(0).normal(size=9)
    signal = basis.synthesis @ coefficients
    h = np.arange(1, 5)
    expected = coefficients[0] + np.cos(np.outer(tau, h)) @ coefficients[1::2] + np.sin(np.outer(tau, h)) @ coefficients[2::2]
    assert np.allclose(signal, expected)
    derivative = -np.sin(np.outer(tau, h)) @ (h * coefficients[1::2]) + np.cos(np.outer(tau, h)) @ (h * coefficients[2::2])
    assert np.allclose(basis.synthesis @ (basis.derivative @ coefficients), derivative)
    assert [default_time_samples(h) for h in (1, 3, 5, 10, 64)] == [16, 32, 64, 128, 1024]
    assert FourierBasis.build(5).time_samples == 64
