"""The contact-loss force at resonance (mbs_models.steady_state.resonance).

Independent references: the closed form of a preloaded unilateral *linear* spring
(linear until the contact opens, so the linear estimate is exact), and repeated
frequency responses at forces bracketing the located one (Hertz oscillator; the default
design in a slow test).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_models.steady_state import ContactSystem, FourierBasis, frequency_response
from mbs_models.steady_state.continuation import ContinuationOptions
from mbs_models.steady_state.examples import hertz_natural_rad_s, hertz_oscillator, hertz_preload_deflection_m
from mbs_models.steady_state.resonance import contact_loss_at_resonance, min_approach_m, peak_at_force


class UnilateralLinear:
    """``F = k <delta>_+``: a preloaded contact that is exactly linear while closed."""

    def __init__(self, stiffness_n_per_m: float) -> None:
        self.k = np.atleast_1d(float(stiffness_n_per_m))

    contact_count = 1

    def evaluate(self, delta, rate):
        delta = np.asarray(delta, dtype=float)
        return self.k * np.maximum(delta, 0.0), self.k * (delta > 0.0), np.zeros_like(delta)


K, MASS, ZETA, DELTA0 = 1.0e7, 1.0, 0.02, 1.0e-5


def unilateral_oscillator() -> ContactSystem:
    w0 = math.sqrt(K / MASS)
    return ContactSystem([[MASS]], [[2.0 * ZETA * w0 * MASS]], [[0.0]], [[1.0]], [DELTA0], [K * DELTA0], [1.0], [1.0],
                         UnilateralLinear(K))


def test_unilateral_linear_spring_gives_the_closed_form():
    # linear while closed: |x|max = F / (2 zeta sqrt(1 - zeta^2) k) at Omega = w0 sqrt(1 - 2 zeta^2),
    # so the contact opens at the peak from F = 2 zeta sqrt(1 - zeta^2) k delta0
    system = unilateral_oscillator()
    w0 = math.sqrt(K / MASS)
    exact_n = 2.0 * ZETA * math.sqrt(1.0 - ZETA**2) * K * DELTA0
    branch = frequency_response(system, 0.5 * exact_n, (0.8 * w0, 1.2 * w0))
    loss = contact_loss_at_resonance(system, branch, force_tolerance=1e-6)
    assert loss.found and loss.stable is True
    assert loss.force_n == pytest.approx(exact_n, rel=1e-6)
    assert loss.frequency_hz * 2.0 * math.pi == pytest.approx(w0 * math.sqrt(1.0 - 2.0 * ZETA**2), rel=1e-8)
    assert loss.response_amplitude_m == pytest.approx(DELTA0, rel=1e-6)
    assert loss.bracket_n[0] <= loss.force_n <= loss.bracket_n[1]
    assert loss.bracket_n[1] - loss.bracket_n[0] <= 1e-6 * loss.bracket_n[1]


def test_the_search_also_comes_down_from_a_force_already_open():
    system = unilateral_oscillator()
    w0 = math.sqrt(K / MASS)
    exact_n = 2.0 * ZETA * math.sqrt(1.0 - ZETA**2) * K * DELTA0
    branch = frequency_response(system, 1.5 * exact_n, (0.8 * w0, 1.2 * w0))
    loss = contact_loss_at_resonance(system, branch, force_tolerance=1e-5)
    assert loss.found
    assert loss.force_n == pytest.approx(exact_n, rel=1e-5)


def test_peak_followed_in_force_scales_linearly_while_closed():
    system = unilateral_oscillator()
    w0 = math.sqrt(K / MASS)
    exact_n = 2.0 * ZETA * math.sqrt(1.0 - ZETA**2) * K * DELTA0
    branch = frequency_response(system, 0.3 * exact_n, (0.8 * w0, 1.2 * w0))
    peak = peak_at_force(system, branch, 0.6 * exact_n)
    assert peak.response_amplitude_m == pytest.approx(0.6 * DELTA0, rel=1e-8)
    assert peak.min_approach_m == pytest.approx(0.4 * DELTA0, rel=1e-6)


def test_min_approach_is_the_minimum_of_the_trigonometric_polynomial():
    # one contact, delta = d0 + a cos(tau - 0.3): the minimum d0 - a, which the AFT samples miss
    system = unilateral_oscillator()
    basis = FourierBasis.build(3)
    q = np.zeros(basis.size)
    a = 4.0e-6
    q[1], q[2] = a * math.cos(0.3), a * math.sin(0.3)
    assert min_approach_m(system, basis, q) == pytest.approx(DELTA0 - a, rel=1e-8)
    sampled = float((DELTA0 + basis.synthesis @ q).min())  # what the AFT samples alone give
    assert sampled - (DELTA0 - a) > 1e3 * abs(min_approach_m(system, basis, q) - (DELTA0 - a))


def test_hertz_oscillator_against_frequency_responses_at_bracketing_forces():
    system = hertz_oscillator()
    w0 = hertz_natural_rad_s(1.0, 1.0e10, 100.0)
    delta0 = hertz_preload_deflection_m(1.0e10, 100.0)
    linear_estimate_n = 2.0 * 0.01 * math.sqrt(1.0 - 1e-4) * 1.5 * 100.0 / delta0 * delta0  # 2 zeta k_t delta0
    band = (0.8 * w0, 1.2 * w0)
    loss = contact_loss_at_resonance(system, frequency_response(system, 0.5 * linear_estimate_n, band))
    assert loss.found and loss.stable is True
    # the Hertz contact softens as it unloads: below the linear estimate
    assert 0.7 * linear_estimate_n < loss.force_n < linear_estimate_n
    near = (0.9 * w0, 1.1 * w0)
    fine = ContinuationOptions(initial_step=0.05, max_step=0.05)
    below = frequency_response(system, 0.98 * loss.force_n, near, options=fine, stability=False)
    above = frequency_response(system, 1.02 * loss.force_n, near, options=fine)
    assert below.completed and above.completed
    assert np.all(below.min_approach_m > 0.0)  # no contact opens anywhere on the branch
    opened = above.min_approach_m < 0.0
    assert np.any(opened & above.stable)  # it opens on stable states near the peak
    assert abs(above.frequency_hz[opened].mean() - loss.frequency_hz) < 0.01 * loss.frequency_hz


def test_failure_is_a_result_with_its_reason():
    system = unilateral_oscillator()
    w0 = math.sqrt(K / MASS)
    # a band that holds no peak: the largest response is at its end
    branch = frequency_response(system, 1.0, (1.3 * w0, 1.5 * w0))
    loss = contact_loss_at_resonance(system, branch)
    assert loss.force_n is None and "end of its band" in loss.message
