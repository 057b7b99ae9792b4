"""The HB residual: analytic Jacobian against finite differences, continuity of the crossing-corrected AFT."""

import numpy as np
import pytest

from mbs_models.steady_state import FourierBasis, hb_residual
from mbs_models.steady_state.examples import synthetic_contact_system


def _system(law):
    return synthetic_contact_system(coordinates=4, contacts=12, seed=1, law=law)


def _state(system, basis, amplitude_m, seed):
    """Random Q whose sampled approaches keep clear of delta = 0 (away from the kinks)."""
    rng = np.random.default_rng(seed)
    r = system.coordinate_count
    for _ in range(200):
        q = np.zeros((basis.size, r))
        q[1:] = amplitude_m * rng.normal(size=(basis.size - 1, r)) / np.arange(1, basis.size)[:, None]
        delta = system.approach0_m + (basis.synthesis @ q) @ system.gap_map.T
        if np.min(np.abs(delta)) > 1e-3 * system.approach0_m.min():
            return q.ravel(), delta
    raise AssertionError("no state clear of the kinks")


def _finite_difference_jacobian(system, basis, q, omega, force, crossing_correction):
    def residual(x, w=omega):
        return hb_residual(system, basis, x, w, force, jacobian=False, crossing_correction=crossing_correction).residual

    h = 1e-7 * max(np.abs(q).max(), 1e-12)
    columns = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        columns.append((residual(q + e) - residual(q - e)) / (2 * h))
    hw = 1e-7 * omega
    return np.array(columns).T, (residual(q, omega + hw) - residual(q, omega - hw)) / (2 * hw)


@pytest.mark.parametrize("law", ["viscous", "hunt-crossley"])
@pytest.mark.parametrize("loss", [False, True], ids=["closed", "contact-loss"])
@pytest.mark.parametrize("crossing_correction", [True, False], ids=["corrected", "sampled"])
def test_analytic_jacobian_matches_finite_differences(law, loss, crossing_correction):
    system = _system(law)
    basis = FourierBasis.build(3, 32)
    scale = system.approach0_m.mean() * (2.0 if loss else 0.05)
    q, delta = _state(system, basis, scale, seed=7 if loss else 8)
    assert (np.any(delta < 0) if loss else np.all(delta > 0))
    omega = 2 * np.pi * 1500.0
    ev = hb_residual(system, basis, q, omega, 50.0, crossing_correction=crossing_correction)
    jac_fd, d_omega_fd = _finite_difference_jacobian(system, basis, q, omega, 50.0, crossing_correction)
    scale_j = np.abs(ev.jacobian).max()
    assert np.abs(ev.jacobian - jac_fd).max() <= 1e-6 * scale_j
    assert np.abs(ev.d_omega - d_omega_fd).max() <= 1e-6 * np.abs(d_omega_fd).max()
    ev_a = hb_residual(system, basis, q, omega, 51.0, jacobian=False, crossing_correction=crossing_correction)
    assert np.allclose(ev_a.residual - ev.residual, ev.d_amplitude, rtol=1e-9, atol=1e-9)


def test_cubic_jacobian_and_exact_aft():
    """Duffing at H = 3 with N_t = 16 >= 4H + 1: AFT of x^3 equals the exact Fourier series."""
    from mbs_models.steady_state.examples import duffing_oscillator

    system = duffing_oscillator(1.0, 0.02, 0.3)
    basis = FourierBasis.build(3, 16)
    q = np.random.default_rng(2).normal(size=7)
    ev = hb_residual(system, basis, q, 1.1, 0.2)
    jac_fd, d_omega_fd = _finite_difference_jacobian(system, basis, q, 1.1, 0.2, True)
    assert np.abs(ev.jacobian - jac_fd).max() <= 1e-7 * np.abs(ev.jacobian).max()
    assert np.abs(ev.d_omega - d_omega_fd).max() <= 1e-7 * np.abs(d_omega_fd).max()
    fine = FourierBasis.build(3, 256)
    exact = hb_residual(system, fine, q, 1.1, 0.2, jacobian=False).residual
    assert np.allclose(ev.residual, exact, rtol=0, atol=1e-12 * np.abs(exact).max())


def test_crossing_correction_makes_the_residual_continuous():
    """Plain sampling of the viscous law jumps by ~2 c rate / N_t when a sample crosses delta = 0."""
    from mbs_models.steady_state.examples import hertz_oscillator

    system = hertz_oscillator("viscous")
    d0 = system.approach0_m[0]
    basis = FourierBasis.build(5, 64)
    q0 = np.zeros(11)
    q0[1], q0[4] = 1.3 * d0, 0.1 * d0
    direction = np.zeros(11)
    direction[1] = 1.0
    steps = np.linspace(0.0, 0.2 * d0, 2001)
    jumps = {}
    for corrected in (False, True):
        res = np.array([hb_residual(system, basis, q0 + s * direction, 5400.0, 1.0, jacobian=False,
                                    crossing_correction=corrected).residual for s in steps])
        diff = np.abs(np.diff(res, axis=0)).max(axis=1)
        jumps[corrected] = diff.max() / np.median(diff)
    assert jumps[False] > 5.0  # discontinuous
    assert jumps[True] < 1.5  # continuous: no difference stands out from the smooth variation


@pytest.mark.parametrize(("harmonics", "samples"), [(1, 3), (2, 5), (3, 64), (5, 11), (5, 64), (8, 128)])
def test_fourier_matrix_from_spectra_equals_the_direct_sum(harmonics, samples):
    """The solver's product-to-sum assembly (``fourier_matrix_sum``) against the direct
    sum over samples, for unshifted and +-1-sample-shifted synthesis, sparse weights,
    and N_t down to 2H + 1 (where sampled harmonics alias)."""
    from mbs_models.steady_state.aft import fourier_matrix, fourier_matrix_sum

    rng = np.random.default_rng(harmonics * 1000 + samples)
    basis = FourierBasis.build(harmonics, samples)
    coordinates, contacts = 3, 5
    gap = rng.normal(size=(contacts, coordinates))
    outer = (gap[:, :, None] * gap[:, None, :]).reshape(contacts, -1)
    terms = [(s, rng.normal(size=(samples, contacts)) * (rng.random((samples, 1)) > 0.4)) for s in (0, 1, -1)]
    direct = sum(fourier_matrix(basis.analysis, w, outer, np.roll(basis.synthesis, -s, axis=0), coordinates)
                 for s, w in terms)
    assembled = fourier_matrix_sum(basis, terms, outer, coordinates)
    np.testing.assert_allclose(assembled, direct, rtol=0, atol=1e-13 * np.max(np.abs(direct)))
    assert np.array_equal(fourier_matrix_sum(basis, [(0, np.zeros((samples, contacts))), (1, None)], outer, coordinates),
                          np.zeros_like(direct))
