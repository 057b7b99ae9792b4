"""Duffing oscillator against the closed-form first-harmonic relation, Hill stability and time integration.

    x'' + 2 zeta w0 x' + w0^2 x + gamma x^3 = A cos(Omega t)

First-harmonic balance (x = a cos(Omega t + phi)):
    [(w0^2 - W^2) a + 3/4 gamma a^3]^2 + (2 zeta w0 W a)^2 = A^2,
solved for W^2 = w0^2 + 3/4 gamma a^2 - p with
    p = 2 zeta^2 w0^2 -+ sqrt(D),   D = 4 zeta^4 w0^4 - 4 zeta^2 w0^2 (w0^2 + 3/4 gamma a^2) + A^2 / a^2;
the folds are the stationary points of W(a) on the two sheets.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from mbs_models.steady_state import frequency_response
from mbs_models.steady_state.examples import duffing_oscillator

W0, ZETA, GAMMA, FORCE = 1.0, 0.02, 0.1, 0.1
BAND = (0.8, 1.4)


def closed_form_residual(omega, amplitude):
    """``sqrt([...]^2 + (...)^2) - A`` of the first-harmonic relation."""
    a, w = amplitude, omega
    return np.sqrt(((W0**2 - w**2) * a + 0.75 * GAMMA * a**3) ** 2 + (2 * ZETA * W0 * w * a) ** 2) - FORCE


def closed_form_folds():
    """Fold frequencies: stationary points of W(a) on both sheets of the relation."""
    def discriminant(a):
        return 4 * ZETA**4 * W0**4 - 4 * ZETA**2 * W0**2 * (W0**2 + 0.75 * GAMMA * a**2) + FORCE**2 / a**2

    def w_squared(a, sheet):
        return W0**2 + 0.75 * GAMMA * a**2 - 2 * ZETA**2 * W0**2 - sheet * np.sqrt(discriminant(a))

    def slope(a, sheet):
        d_disc = -6 * ZETA**2 * W0**2 * GAMMA * a - 2 * FORCE**2 / a**3
        return 1.5 * GAMMA * a - sheet * d_disc / (2 * np.sqrt(discriminant(a)))

    a_max = brentq(discriminant, 0.1, 100.0)  # the peak: both sheets meet
    folds = []
    for sheet in (1.0, -1.0):
        grid = np.linspace(0.05, a_max * (1 - 1e-9), 4000)
        values = slope(grid, sheet)
        for i in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:])):
            a = brentq(slope, grid[i], grid[i + 1], args=(sheet,))
            folds.append((math.sqrt(w_squared(a, sheet)), a))
    return sorted(folds)


@pytest.fixture(scope="module")
def branches():
    system = duffing_oscillator(W0, ZETA, GAMMA)
    return {h: frequency_response(system, FORCE, BAND, harmonics=h) for h in (1, 5)}


def test_single_harmonic_branch_is_the_closed_form(branches):
    branch = branches[1]
    assert branch.completed, branch.message
    assert branch.omega_rad_s[0] == pytest.approx(BAND[0]) and branch.omega_rad_s[-1] == pytest.approx(BAND[1])
    error = np.abs(closed_form_residual(branch.omega_rad_s, branch.response_amplitude)) / FORCE
    assert error.max() < 1e-8


def test_more_harmonics_stay_close(branches):
    branch = branches[5]
    assert branch.completed, branch.message
    error = np.abs(closed_form_residual(branch.omega_rad_s, branch.response_amplitude)) / FORCE
    assert 1e-6 < error.max() < 0.03  # higher harmonics change it, a little
    assert branch.peak.response_amplitude == pytest.approx(branches[1].peak.response_amplitude, rel=0.01)


def test_folds_match_the_closed_form(branches):
    (w_low, a_low), (w_high, a_high) = closed_form_folds()
    for h, tolerance in ((1, 1e-6), (5, 2e-3)):
        folds = sorted(branches[h].folds, key=lambda e: e.omega_rad_s)
        assert len(folds) == 2
        assert folds[0].omega_rad_s == pytest.approx(w_low, rel=tolerance)
        assert folds[1].omega_rad_s == pytest.approx(w_high, rel=tolerance)
        assert folds[0].response_amplitude == pytest.approx(a_low, rel=max(tolerance, 1e-5) * 10)
        assert folds[1].response_amplitude == pytest.approx(a_high, rel=max(tolerance, 1e-5) * 10)


def test_hill_middle_branch_unstable_outer_branches_stable(branches):
    for branch in branches.values():
        folds = sorted(branch.folds, key=lambda e: e.arclength)
        s = branch.arclength
        margin = 0.02
        middle = (s > folds[0].arclength + margin) & (s < folds[1].arclength - margin)
        outer = (s < folds[0].arclength - margin) | (s > folds[1].arclength + margin)
        assert middle.sum() >= 3 and outer.sum() >= 10
        assert not branch.stable[middle].any()
        assert branch.stable[outer].all()
        assert np.all(branch.max_floquet_real[middle] > 0.0)
        # the stability changes are the folds (one real multiplier passes +1)
        changes = sorted(e.omega_rad_s for e in branch.stability_changes)
        assert changes == pytest.approx(sorted(f.omega_rad_s for f in branch.folds), rel=1e-12)
        assert all("at the fold" in e.detail for e in branch.stability_changes)


def test_peak_matches_the_closed_form(branches):
    """Peak where both sheets meet (D = 0): a_max from D(a) = 0, W from the relation."""
    def discriminant(a):
        return 4 * ZETA**4 * W0**4 - 4 * ZETA**2 * W0**2 * (W0**2 + 0.75 * GAMMA * a**2) + FORCE**2 / a**2

    a_max = brentq(discriminant, 0.1, 100.0)
    w_peak = math.sqrt(W0**2 + 0.75 * GAMMA * a_max**2 - 2 * ZETA**2 * W0**2)
    peak = branches[1].peak
    assert peak.response_amplitude == pytest.approx(a_max, rel=1e-8)
    assert peak.omega_rad_s == pytest.approx(w_peak, rel=1e-8)


def _harmonic_solution_at(branch, omega, stable):
    """Q of the stable/unstable point closest to omega on the branch, per branch piece."""
    candidates = [i for i in range(branch.point_count - 1)
                  if (branch.omega_rad_s[i] - omega) * (branch.omega_rad_s[i + 1] - omega) <= 0
                  and branch.stable[i] == stable and branch.stable[i + 1] == stable]
    out = []
    for i in candidates:
        w = (omega - branch.omega_rad_s[i]) / (branch.omega_rad_s[i + 1] - branch.omega_rad_s[i])
        out.append((1 - w) * branch.coefficients[i] + w * branch.coefficients[i + 1])
    return out


def test_time_integration_settles_on_both_stable_branches(branches):
    branch = branches[5]
    (w_low, _), (w_high, _) = closed_form_folds()
    omega = 0.5 * (w_low + w_high)
    stable_points = _harmonic_solution_at(branch, omega, True)
    assert len(stable_points) == 2  # lower and upper stable branch
    period = 2 * math.pi / omega

    def rhs(t, y):
        x, v = y
        return [v, FORCE * math.cos(omega * t) - 2 * ZETA * W0 * v - W0**2 * x - GAMMA * x**3]

    amplitudes = []
    for q in stable_points:
        # HB amplitude at omega from the interpolated coefficients, then the exact HB value by a local solve
        from mbs_models.steady_state import solve_periodic

        solution = solve_periodic(duffing_oscillator(W0, ZETA, GAMMA), omega, FORCE, branch.harmonics, guess=q)
        assert solution.converged
        c = solution.coefficient_matrix()[:, 0]
        orders = np.arange(1, branch.harmonics + 1)
        x0 = c[0] + c[1::2].sum()
        v0 = omega * (orders * c[2::2]).sum()
        periods = 120
        sol = solve_ivp(rhs, (0, periods * period), [1.05 * x0, 0.95 * v0], rtol=1e-9, atol=1e-11,
                        dense_output=True, method="DOP853")
        t = (periods - 1) * period + np.linspace(0, period, 257)[:-1]
        x = sol.sol(t)[0]
        a1 = 2 * np.mean(x * np.cos(omega * t))
        b1 = 2 * np.mean(x * np.sin(omega * t))
        amplitudes.append((math.hypot(a1, b1), solution.response_amplitude))
    low, high = sorted(amplitudes)
    assert high[1] > 2 * low[1]  # two distinct stable solutions
    for simulated, harmonic in amplitudes:
        assert simulated == pytest.approx(harmonic, rel=0.01)
