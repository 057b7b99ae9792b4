"""The HB's fast assemblies equal their plain forms: the linear dynamic matrix against the
Kronecker products (bit for bit), the sparse crossing correction against a dense form (to
round-off; against the former dense code it was bit for bit, checked when it changed)."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_models.steady_state import ContactSystem, FourierBasis, ViscousHertz
from mbs_models.steady_state.aft import _TINY, _crossing_correction
from mbs_models.steady_state.residual import linear_dynamic_matrix


def _random_system(r: int = 5) -> ContactSystem:
    rng = np.random.default_rng(1)
    a = rng.normal(size=(r, r))
    k = rng.normal(size=(r, r))
    return ContactSystem(a @ a.T + r * np.eye(r), rng.normal(size=(r, r)), k + k.T, rng.normal(size=(2, r)),
                         [1e-6, 1e-6], np.zeros(r), np.ones(r), np.ones(r), ViscousHertz([1e9, 1e9], [1.0, 1.0]))


@pytest.mark.parametrize("harmonics", [1, 3, 5, 8])
@pytest.mark.parametrize("omega", [1.0, 1234.567, 4711.1])
def test_linear_dynamic_matrix_is_the_kronecker_form(harmonics, omega):
    system = _random_system()
    basis = FourierBasis.build(harmonics)
    d = basis.derivative
    m, c, k = system.mass_matrix, system.damping_matrix, system.stiffness_matrix
    undamped = np.kron(omega**2 * (d @ d), m) + np.kron(np.eye(basis.size), k)
    assert np.array_equal(linear_dynamic_matrix(system, basis, omega, include_damping=False), undamped)
    damped = undamped + np.kron(omega * d, c)
    assert np.array_equal(linear_dynamic_matrix(system, basis, omega), damped)
    # the kept kron(I, K) is not modified by a call
    assert np.array_equal(linear_dynamic_matrix(system, basis, omega, include_damping=False), undamped)


def _dense_crossing_correction(law, delta, rate):
    """The dense form (every sample and contact) the sparse one replaced."""
    closed = delta > 0.0
    closed_next = np.roll(closed, -1, axis=0)
    cross = closed != closed_next
    d0, d1 = delta, np.roll(delta, -1, axis=0)
    r0, r1 = rate, np.roll(rate, -1, axis=0)
    denominator = np.where(cross, d0 - d1, 1.0)
    theta = np.where(cross, d0 / denominator, 0.0)
    dtheta_d0 = np.where(cross, -d1 / denominator**2, 0.0)
    dtheta_d1 = np.where(cross, d0 / denominator**2, 0.0)
    r_star = np.where(cross, r0 + theta * (r1 - r0), 0.0)
    f_plus, _, c_plus = law.evaluate(np.full_like(delta, _TINY), r_star)
    f_minus, _, c_minus = law.evaluate(np.full_like(delta, -_TINY), r_star)
    jump = np.where(cross, f_plus - f_minus, 0.0)
    djump = np.where(cross, c_plus - c_minus, 0.0)
    sigma = np.where(closed_next, 1.0, -1.0)
    a, b = 0.5 * (1.0 - theta) ** 2, 0.5 * theta**2
    da, db = -(1.0 - theta), theta
    corr_self, corr_next = sigma * jump * a, -sigma * jump * b
    cs_theta = sigma * (a * djump * (r1 - r0) + jump * da)
    cn_theta = -sigma * (b * djump * (r1 - r0) + jump * db)

    def shift(x):
        return np.roll(x, 1, axis=0)

    return (corr_self + shift(corr_next),
            cs_theta * dtheta_d0 + shift(cn_theta * dtheta_d1), cs_theta * dtheta_d1, shift(cn_theta * dtheta_d0),
            sigma * a * djump * (1.0 - theta) + shift(-sigma * b * djump * theta), sigma * a * djump * theta,
            shift(-sigma * b * djump * (1.0 - theta)))


@pytest.mark.parametrize("seed", range(6))
def test_sparse_crossing_correction_equals_the_dense_one(seed):
    rng = np.random.default_rng(seed)
    law = ViscousHertz(np.full(7, 1e9), rng.uniform(0.0, 50.0, 7))
    delta = rng.normal(size=(16, 7)) * 1e-6
    rate = rng.normal(size=(16, 7)) * 1e-3
    sparse = _crossing_correction(law, delta, rate)
    dense = _dense_crossing_correction(law, delta, rate)
    assert sparse is not None
    for s, d in zip(sparse, dense):  # the reference groups some products differently: round-off only
        np.testing.assert_allclose(s, d, rtol=1e-13, atol=1e-13 * np.abs(d).max())
