"""Hill's method: linear systems (exponents = eigenvalues), instability, and a monodromy-matrix reference."""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from mbs_models.steady_state import (
    ContactSystem,
    CubicSpring,
    FourierBasis,
    floquet_exponents,
    hb_residual,
    solve_periodic,
)
from mbs_models.steady_state.examples import duffing_oscillator

MASS = np.diag([1.0, 2.0])
STIFFNESS = np.array([[5.0, -1.0], [-1.0, 3.0]])


def _linear_system(damping):
    # a linear 'contact' (k1 = 0.5 along q0 - q1) so that the law's Jacobian enters Delta0
    return ContactSystem(MASS, damping, STIFFNESS, [[1.0, -1.0]], [0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0],
                         CubicSpring([0.5], [0.0]))


def _eigenvalues(damping):
    k = STIFFNESS + 0.5 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(MASS, k), -np.linalg.solve(MASS, damping)]])
    return np.sort_complex(scipy.linalg.eigvals(a))


@pytest.mark.parametrize("sorting,omega", [("imaginary", 6.0), ("symmetry", 6.0), ("symmetry", 1.3)])
def test_linear_exponents_are_the_eigenvalues(sorting, omega):
    damping = 0.02 * STIFFNESS + 0.01 * MASS
    system = _linear_system(damping)
    basis = FourierBasis.build(6)
    solution = solve_periodic(system, omega, 0.3, 6)
    assert solution.converged
    ev = hb_residual(system, basis, solution.coefficients, omega, 0.3)
    result = floquet_exponents(system, basis, ev, omega, sorting=sorting)
    expected = _eigenvalues(damping)  # -zeta w +- i w_d
    assert np.abs(np.sort_complex(result.exponents) - expected).max() < 1e-6
    assert result.stable
    assert np.allclose(np.abs(result.multipliers), np.exp(result.exponents.real * 2 * np.pi / omega), rtol=1e-12)


def test_imaginary_sorting_returns_exponents_modulo_i_omega():
    """With w_d > Omega / 2 the smallest-|Im| criterion returns lambda - i Omega: same real part."""
    damping = 0.02 * STIFFNESS + 0.01 * MASS
    system = _linear_system(damping)
    basis = FourierBasis.build(6)
    omega = 1.3
    ev = hb_residual(system, basis, np.zeros(basis.size * 2), omega, 0.3)
    result = floquet_exponents(system, basis, ev, omega, sorting="imaginary")
    expected = _eigenvalues(damping)
    assert np.allclose(np.sort(result.exponents.real), np.sort(expected.real), atol=1e-9)
    assert np.all(np.abs(result.exponents.imag) <= omega / 2 + 1e-9)
    # the selected ones are copies: lambda - i k Omega for an integer k
    for lam in result.exponents:
        shifts = (expected - lam) / (1j * omega)
        assert np.min(np.abs(shifts - np.round(shifts.real))) < 1e-6


def test_negative_damping_is_flagged_unstable():
    damping = -0.02 * STIFFNESS
    system = _linear_system(damping)
    basis = FourierBasis.build(4)
    ev = hb_residual(system, basis, np.zeros(basis.size * 2), 6.0, 0.3)
    result = floquet_exponents(system, basis, ev, 6.0)
    assert not result.stable
    assert result.max_real == pytest.approx(_eigenvalues(damping).real.max(), rel=1e-6)


def _monodromy_exponent(system_params, coefficients, omega, harmonics):
    """max Re of the Floquet exponents from the variational equation along the HB orbit."""
    w0, zeta, gamma = system_params
    period = 2 * math.pi / omega
    orders = np.arange(1, harmonics + 1)

    def x_of(t):
        return coefficients[0] + np.cos(orders * omega * t) @ coefficients[1::2] + np.sin(orders * omega * t) @ coefficients[2::2]

    def rhs(t, y):
        phi = y.reshape(2, 2)
        a = np.array([[0.0, 1.0], [-(w0**2 + 3 * gamma * x_of(t) ** 2), -2 * zeta * w0]])
        return (a @ phi).ravel()

    sol = solve_ivp(rhs, (0, period), np.eye(2).ravel(), rtol=1e-11, atol=1e-12, method="DOP853")
    multipliers = np.linalg.eigvals(sol.y[:, -1].reshape(2, 2))
    return float(np.max(np.log(np.abs(multipliers)) / period))


@pytest.mark.parametrize("guess_amplitude,stable", [(0.41, True), (1.70, False), (1.93, True)])
def test_duffing_exponents_match_the_monodromy_matrix(guess_amplitude, stable):
    """Omega = 1.12: three solutions, a = 0.406, 1.698 (middle), 1.933 (closed form, H = 1)."""
    params = (1.0, 0.02, 0.1)
    system = duffing_oscillator(*params)
    omega, force, harmonics = 1.12, 0.1, 7
    # single-harmonic closed form: a1 = (k_eff - W^2) a^2 / A, b1 = 2 zeta w0 W a^2 / A
    w0, zeta, gamma = params
    a = guess_amplitude
    guess = np.zeros(2 * harmonics + 1)
    guess[1] = (w0**2 + 0.75 * gamma * a**2 - omega**2) * a**2 / force
    guess[2] = 2 * zeta * w0 * omega * a**2 / force
    solution = solve_periodic(system, omega, force, harmonics, guess=guess)
    assert solution.converged
    basis = FourierBasis.build(harmonics)
    ev = hb_residual(system, basis, solution.coefficients, omega, force)
    result = floquet_exponents(system, basis, ev, omega)
    reference = _monodromy_exponent(params, solution.coefficients, omega, harmonics)
    assert solution.response_amplitude == pytest.approx(guess_amplitude, rel=0.03)
    assert result.stable is stable
    assert result.max_real == pytest.approx(reference, abs=1e-9)
