"""Preloaded Hertz oscillator: backbone coefficient 1/24, forced response with contact loss, time integration.

    m x'' + c x' + k (delta0 + x)_+^1.5 = F0 + A cos(Omega t)

defaults of comparisons/studies/verify.py: m = 1 kg, k = 1e10 N/m^1.5, F0 = 100 N (delta0 = 4.64 um,
f0 = 904.8 Hz), c = 2 zeta m w0 with zeta = 1 %, all damping in the contact law.
Backbone (Lindstedt-Poincare, comparisons/frf/nonlinear.py): f / f0 = 1 - (A / delta0)^2 / 24.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mbs_models.steady_state import backbone, frequency_response, solve_periodic
from mbs_models.steady_state.examples import hertz_natural_rad_s, hertz_oscillator, hertz_preload_deflection_m

K, F0, MASS = 1.0e10, 100.0, 1.0
DELTA0 = hertz_preload_deflection_m(K, F0)
W0 = hertz_natural_rad_s(MASS, K, F0)
LEVEL = 0.03  # A / F0: contacts open near the resonance (linear estimate A/delta0 = 1)
BAND = (0.8 * W0, 1.05 * W0)


def test_backbone_coefficient_is_one_over_24():
    bb = backbone(hertz_oscillator("viscous"), 0, 0.5 * DELTA0, harmonics=5)
    assert bb.completed, bb.message
    assert bb.linear_omega_rad_s == pytest.approx(W0, rel=1e-10)
    ratio = bb.response_amplitude / DELTA0
    small = ratio <= 0.3
    assert small.sum() >= 5
    x, y = ratio[small] ** 2, 1.0 - bb.frequency_ratio[small]
    coefficient = float(np.sum(x * y) / np.sum(x * x))
    assert coefficient == pytest.approx(1.0 / 24.0, rel=0.03)
    assert np.abs(bb.epmc_damping).max() < 1e-6 * W0  # conservative: no artificial damping needed
    assert not bb.open_fraction.any()


def test_backbone_passes_contact_loss():
    bb = backbone(hertz_oscillator("hunt-crossley"), 0, 1.5 * DELTA0, harmonics=8)
    assert bb.completed, bb.message
    assert bb.open_fraction[-1] == 1.0 and bb.open_fraction[0] == 0.0
    assert np.all(np.diff(bb.omega_rad_s) < 0)  # softening throughout
    assert bb.frequency_ratio[-1] < 0.9


@pytest.fixture(scope="module")
def branches():
    return {law: frequency_response(hertz_oscillator(law), LEVEL * F0, BAND, harmonics=5)
            for law in ("viscous", "hunt-crossley")}


@pytest.mark.parametrize("law", ["viscous", "hunt-crossley"])
def test_forced_response_with_contact_loss_converges(branches, law):
    branch = branches[law]
    assert branch.completed, branch.message
    assert branch.omega_rad_s[-1] == pytest.approx(BAND[1])
    assert branch.residual_norm.max() <= 1e-8
    assert branch.open_fraction.max() == 1.0
    onset = branch.contact_loss_onset
    assert onset is not None and BAND[0] < onset.omega_rad_s < W0
    i = onset.segment
    assert np.all(branch.open_fraction[: i + 1] == 0.0)
    assert branch.open_fraction[i + 1] > 0.0
    assert min(branch.omega_rad_s[i : i + 2]) <= onset.omega_rad_s <= max(branch.omega_rad_s[i : i + 2])
    # at the onset the smallest approach is zero: check with a solve there
    solution = solve_periodic(hertz_oscillator(law), onset.omega_rad_s, LEVEL * F0, 5,
                              guess=0.5 * (branch.coefficients[i] + branch.coefficients[i + 1]))
    assert abs(solution.min_approach_m) < 0.02 * DELTA0
    # softening with a jump: two folds, unstable between them
    assert len(branch.folds) == 2
    assert len(branch.stability_changes) == 2
    assert branch.peak.omega_rad_s < 0.95 * W0 and branch.peak.response_amplitude > DELTA0


def test_the_two_laws_agree_before_contact_loss(branches):
    visc, hc = branches["viscous"], branches["hunt-crossley"]
    for b in (visc, hc):
        assert b.omega_rad_s[1] < 0.85 * W0
    w = 0.85 * W0
    amps = [np.interp(w, b.omega_rad_s[:5], b.response_amplitude[:5]) for b in (visc, hc)]
    assert amps[0] == pytest.approx(amps[1], rel=1e-3)


def _force(law_name, delta, rate, c, alpha):
    if delta <= 0.0:
        return 0.0
    elastic = K * delta**1.5
    if law_name == "viscous":
        return max(elastic + c * rate, 0.0)
    return max(elastic * (1.0 + alpha * rate), 0.0)


def _stable_solutions(branch, system, omega):
    out = []
    for i in range(branch.point_count - 1):
        w0, w1 = branch.omega_rad_s[i], branch.omega_rad_s[i + 1]
        if (w0 - omega) * (w1 - omega) <= 0 and branch.stable[i] and branch.stable[i + 1]:
            t = (omega - w0) / (w1 - w0)
            guess = (1 - t) * branch.coefficients[i] + t * branch.coefficients[i + 1]
            solution = solve_periodic(system, omega, branch.force_amplitude_n, branch.harmonics, guess=guess)
            assert solution.converged
            out.append(solution)
    return out


@pytest.mark.parametrize("law", ["viscous", "hunt-crossley"])
def test_time_integration_lands_on_the_stable_branches(branches, law):
    branch = branches[law]
    system = hertz_oscillator(law)
    c = 2 * 0.01 * MASS * W0
    alpha = c / F0
    checked = 0
    for ratio in (0.935, 0.95):  # upper branch open, lower branch closed (both laws)
        omega = ratio * W0
        solutions = _stable_solutions(branch, system, omega)
        assert len(solutions) == 2  # bistable: lower and upper branch
        period = 2 * math.pi / omega
        for solution in solutions:
            q = solution.coefficient_matrix()[:, 0]
            orders = np.arange(1, branch.harmonics + 1)
            x0 = q[0] + q[1::2].sum()
            v0 = omega * (orders * q[2::2]).sum()

            def rhs(t, y):
                x, v = y
                f = _force(law, DELTA0 + x, v, c, alpha)
                return [v, (F0 + LEVEL * F0 * math.cos(omega * t) - f) / MASS]

            periods = 60
            sol = solve_ivp(rhs, (0, periods * period), [x0, v0], method="RK45", rtol=1e-8, atol=1e-6 * DELTA0,
                            max_step=period / 64, dense_output=True)
            assert sol.success
            t = (periods - 1) * period + np.linspace(0, period, 513)[:-1]
            x = sol.sol(t)[0]
            amplitude = math.hypot(2 * np.mean(x * np.cos(omega * t)), 2 * np.mean(x * np.sin(omega * t)))
            assert amplitude == pytest.approx(solution.response_amplitude, rel=0.02)
            checked += solution.open_fraction > 0
    assert checked == 2  # the two upper-branch solutions lose contact
