"""Time-domain check of the harmonic balance with elastic-Coulomb friction
(:mod:`comparisons.hbm.friction_check`): the HB's first harmonic against a Newmark
integration of the same reduced system started from the HB state.

Tolerances (measured; prewarped Newmark unless said otherwise):

* stuck contacts (linear but for the Hertz law), reduced design at 1 N: the first
  harmonic agrees to 2e-9 in amplitude and 4e-8 rad in phase (64 and 128 steps); asserted
  1e-6.  (Without prewarping 1.9e-2 at 64 steps, 4.4e-3 at 128: the period error on the
  flank of the stuck resonance.)
* slipping contacts, reduced design, axial, 55 N, at 481 Hz (8 % of the normal force
  sliding), H = 3, N_t = 32: time domain - HB = -1.70e-3 in amplitude, +3.8e-3 rad in
  phase at 128 steps (-1.44e-3 at 64, -1.95e-3 at 256 steps).  That is the HB's own error:
  a refined HB at the same frequency (H = 12, N_t = 512) is -1.93e-3 and +4.3e-3 rad off
  the branch's, and along the branch the N_t = 32 HB has a sawtooth of up to 6.6e-3 in
  amplitude (1.4e-2 rad) where the sliding fraction jumps between samples (480.12 Hz);
  asserted 1e-2 and 2e-2 rad.  Against the HB re-solved with H = 6, N_t = 128: -6e-5 and
  -8e-4 rad at 128 steps; the time domain's step error (64 to 256 steps) is 3e-4, the
  refined HB's truncation (to H = 12) 3e-4: asserted 1e-3 and 3e-3 rad.
* default design, axial, 120 N, H = 5, N_t = 64 (slow test), at the branch's largest
  response (1190.4 Hz, 13 % sliding): time domain - HB = -9.8e-4 in amplitude, +1.7e-3 rad
  (256 steps; -1.08e-3, +2.0e-3 at 512): the HB's N_t = 64 sawtooth, -9.9e-4 and +1.8e-3 rad
  against N_t = 256 here and up to -1.3e-3, +1.8e-3 rad along the branch; asserted 2e-3 and
  3e-3 rad.  Against the HB re-solved with N_t = 256: 3e-6 and -7e-5 rad; the H = 5
  truncation (H = 10 or 20, N_t = 1024) 1.2e-4 to 1.8e-4 and 2.4e-4 to 3.4e-4 rad, the step error (256 to 512)
  1e-4 and 2.7e-4 rad: asserted 4e-4 and 1e-3 rad.  From rest it settles on the same first
  harmonic to 1e-7 (asserted 1e-4; away from the peak the two may differ by up to 8e-4:
  the slider states of contacts that stick remember the start, a family of periodic states).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.hbm.friction_check import first_harmonic, hb_start_state, integrate_periodic
from comparisons.hbm.solve import HBMSpec, run_hbm
from mbs_models.steady_state import FourierBasis
from mbs_models.steady_state.frequency_response import solve_periodic
from tests.reduced import REDUCED


@pytest.fixture(scope="module")
def slipping():
    """The reduced design's axial mode at 55 N with mu = 0.1, H = 3, on the band where its
    contacts start to slip (below 477 Hz every contact sticks; at 481 Hz 8 % of the normal
    force slides); ~8 s."""
    spec = HBMSpec(modes=2, amplitudes_n=(55.0,), harmonics=3, band_hz=(474.0, 481.0), backbones=False,
                   friction_coefficient=0.1)
    result = run_hbm(REDUCED, spec)
    hb = result.branches[-1]
    assert hb.mode == 2 and hb.branch.completed
    return result.systems[2].system, hb


def test_the_start_state_is_the_hb_solution_at_time_zero(slipping):
    system, hb = slipping
    i = int(np.argmax(hb.friction.sliding_fraction))
    basis = FourierBasis.build(hb.branch.harmonics, hb.branch.time_samples)
    q = hb.branch.coefficients[i].reshape(basis.size, -1)
    q0, v0, f0 = hb_start_state(system, basis, q.ravel(), hb.branch.omega_rad_s[i], hb.amplitude_n)
    np.testing.assert_allclose(q0, q[0] + q[1::2].sum(axis=0), rtol=1e-13)
    orders = np.arange(1, basis.harmonics + 1)[:, None]
    np.testing.assert_allclose(v0, hb.branch.omega_rad_s[i] * (orders * q[2::2]).sum(axis=0), rtol=1e-13)
    assert f0.shape == (2, system.contact_count) and np.any(f0 != 0.0)
    limit = system.friction.coefficient * system.contact_forces(q0)[0]  # the slider is within its disc
    assert np.all(np.hypot(*f0) <= limit * (1.0 + 1e-12) + 1e-12)


def test_first_harmonic_is_the_fourier_projection():
    n = 64
    tau = 2.0 * np.pi * np.arange(3 * n) / n
    a, b = first_harmonic(0.3 + 1.5 * np.cos(tau) - 0.7 * np.sin(tau) + 0.2 * np.cos(3 * tau), n)
    np.testing.assert_allclose(a, 1.5, rtol=1e-13)
    np.testing.assert_allclose(b, -0.7, rtol=1e-13)


def test_stuck_contacts_agree_with_the_hb_to_the_integrators_accuracy(slipping):
    """At 1 N nothing slips: a linear system, whose first harmonic the prewarped rule
    integrates exactly (the HB is exact too); 20 periods from the HB state."""
    system, hb = slipping
    omega = hb.branch.omega_rad_s[0]
    solution = solve_periodic(system, omega, 1.0, 3)
    assert solution.converged
    out = integrate_periodic(system, omega, 1.0, solution.coefficients, 3, 20, 64)
    assert out["sliding_fraction"] == 0.0
    assert abs(out["relative_difference"]) < 1e-6
    assert abs(out["phase_rad"] - out["hb_phase_rad"]) < 1e-6


def test_slipping_contacts_agree_with_the_hb_and_the_state_attracts(slipping):
    """At the band's end (481 Hz, 8 % of the normal force sliding) the time domain settles
    on the HB's first harmonic within the HB's own error (module docstring: the N_t = 32
    sawtooth and H = 3), on a refined HB (H = 6, N_t = 128) at the same frequency within
    the time domain's step error, and stays there."""
    system, hb = slipping
    i = hb.branch.omega_rad_s.size - 1
    omega = hb.branch.omega_rad_s[i]
    assert omega == pytest.approx(2.0 * math.pi * 481.0, rel=1e-12)
    assert hb.friction.sliding_fraction[i] > 0.05
    out = integrate_periodic(system, omega, hb.amplitude_n, hb.branch.coefficients[i], hb.branch.harmonics, 40, 128,
                             time_samples=hb.branch.time_samples)
    assert out["hb_amplitude_m"] == pytest.approx(hb.response_amplitude_m[i], rel=1e-12)
    assert out["sliding_fraction"] > 0.03  # the time domain slides too
    assert abs(out["relative_difference"]) < 1e-2
    assert abs(out["phase_rad"] - out["hb_phase_rad"]) < 2e-2
    history = out["amplitude_history_m"]
    assert np.ptp(history[-10:]) < 1e-5 * out["hb_amplitude_m"]  # settled: no drift
    assert out["friction_force_n"].shape == (2, 128, system.contact_count)
    # the refined HB at the same frequency, from the branch's solution
    r = system.coordinate_count
    guess = np.zeros((13, r))
    guess[:7] = hb.branch.coefficients[i].reshape(7, r)
    refined = solve_periodic(system, omega, hb.amplitude_n, 6, 128, guess=guess.ravel())
    assert refined.converged
    q = refined.coefficients.reshape(13, r)
    a, b = system.output_row @ q[1], system.output_row @ q[2]
    assert out["amplitude_m"] == pytest.approx(math.hypot(a, b), rel=1e-3)
    assert abs(out["phase_rad"] - math.atan2(-b, a)) < 3e-3


def test_the_consistent_tangent_gives_the_same_steps(slipping, monkeypatch):
    """Newton with the consistent tangent from the first iteration (the fallback of a
    stalled modified Newton) converges in fewer iterations to the same motion."""
    import comparisons.hbm.friction_check as check

    system, hb = slipping
    i = hb.branch.omega_rad_s.size - 1
    args = (system, hb.branch.omega_rad_s[i], hb.amplitude_n, hb.branch.coefficients[i], 3, 5, 64)
    modified = integrate_periodic(*args, time_samples=hb.branch.time_samples)
    monkeypatch.setattr(check, "MODIFIED_ITERATIONS", 0)
    full = integrate_periodic(*args, time_samples=hb.branch.time_samples)
    assert full["consistent_tangent_steps"] == 5 * 64 and modified["consistent_tangent_steps"] == 0
    assert full["newton_iterations_max"] <= 4 < modified["newton_iterations_max"]
    np.testing.assert_allclose(full["output_m"], modified["output_m"], rtol=0, atol=1e-7 * modified["hb_amplitude_m"])


def test_bad_input_is_refused(slipping):
    system, hb = slipping
    omega, q = hb.branch.omega_rad_s[0], hb.branch.coefficients[0]
    with pytest.raises(ValueError, match="steps_per_period"):
        integrate_periodic(system, omega, 1.0, q, 3, 10, 4)
    with pytest.raises(ValueError, match="fit_periods"):
        integrate_periodic(system, omega, 1.0, q, 3, 2, 64, fit_periods=5)
    with pytest.raises(ValueError, match="omega_rad_s"):
        integrate_periodic(system, -1.0, 1.0, q, 3, 10, 64)


@pytest.mark.slow
def test_default_design_axial_peak_at_120_n_is_attracting():
    """The default design's axial mode at 120 N (mu = 0.1), at its HB peak: the time domain
    from the HB state and from rest settle on the same first harmonic, on the HB's within
    its N_t = 64 sawtooth, and on the HB re-solved with N_t = 256 within the H = 5
    truncation and the step error (module docstring; about 1.5 min)."""
    from mbs_models.parameters import PRSADesign

    spec = HBMSpec(modes=2, amplitudes_n=(120.0,), backbones=False, friction_coefficient=0.1)
    result = run_hbm(PRSADesign(), spec)
    hb = result.branches[-1]
    system = result.systems[2].system
    i = int(np.argmax(hb.response_amplitude_m))
    omega = hb.branch.omega_rad_s[i]
    assert hb.mode == 2 and hb.friction.sliding_fraction[i] > 0.1
    args = (system, omega, hb.amplitude_n, hb.branch.coefficients[i], hb.branch.harmonics, 60, 256)
    runs = [integrate_periodic(*args, time_samples=hb.branch.time_samples, start_scale=scale) for scale in (1.0, 0.0)]
    r = system.coordinate_count
    refined = solve_periodic(system, omega, hb.amplitude_n, 5, 256, guess=hb.branch.coefficients[i])
    assert refined.converged
    q = refined.coefficients.reshape(11, r)
    a, b = system.output_row @ q[1], system.output_row @ q[2]
    for out in runs:  # from the HB state, and from rest (the static state, no tangential force)
        assert abs(out["relative_difference"]) < 2e-3
        assert abs(out["phase_rad"] - out["hb_phase_rad"]) < 3e-3
        assert out["amplitude_m"] == pytest.approx(math.hypot(a, b), rel=4e-4)
        assert abs(out["phase_rad"] - math.atan2(-b, a)) < 1e-3
        assert np.ptp(out["amplitude_history_m"][-20:]) < 1e-5 * out["hb_amplitude_m"]  # settled, no drift
    assert runs[1]["amplitude_m"] == pytest.approx(runs[0]["amplitude_m"], rel=1e-4)
