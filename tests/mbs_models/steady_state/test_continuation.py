"""Continuation behaviour: both directions, incomplete runs reported (never raised), branch diagnostics."""

import numpy as np
import pytest

from mbs_models.steady_state import ContinuationOptions, frequency_response
from mbs_models.steady_state.examples import (
    duffing_oscillator,
    hertz_natural_rad_s,
    hertz_oscillator,
    hertz_preload_deflection_m,
)

W0 = hertz_natural_rad_s(1.0, 1.0e10, 100.0)
DELTA0 = hertz_preload_deflection_m(1.0e10, 100.0)


def test_down_sweep_finds_the_same_folds():
    system = duffing_oscillator(1.0, 0.02, 0.1)
    up = frequency_response(system, 0.1, (0.8, 1.4), 3, stability=False)
    down = frequency_response(system, 0.1, (0.8, 1.4), 3, direction="down", stability=False)
    assert up.completed and down.completed
    assert down.omega_rad_s[0] == pytest.approx(1.4) and down.omega_rad_s[-1] == pytest.approx(0.8)
    assert sorted(f.omega_rad_s for f in down.folds) == pytest.approx(sorted(f.omega_rad_s for f in up.folds), rel=1e-8)
    assert down.peak.response_amplitude == pytest.approx(up.peak.response_amplitude, rel=1e-8)


def test_point_limit_is_reported_not_raised():
    system = duffing_oscillator(1.0, 0.02, 0.1)
    branch = frequency_response(system, 0.1, (0.8, 1.4), 3, options=ContinuationOptions(max_points=5))
    assert not branch.completed
    assert "max_points" in branch.message
    assert branch.point_count == 5
    assert branch.stop_omega_rad_s == pytest.approx(branch.omega_rad_s[-1])


def test_branch_leaving_through_the_band_start_is_reported():
    # strong softening: the resonant branch folds below the start of the band
    branch = frequency_response(hertz_oscillator("hunt-crossley"), 10.0, (0.6 * W0, 1.1 * W0), 5, stability=False)
    assert not branch.completed
    assert "past its start" in branch.message
    assert branch.stop_omega_rad_s < 0.6 * W0


def test_contact_resolution_diagnostic():
    system = hertz_oscillator("viscous")
    coarse = frequency_response(system, 3.0, (0.8 * W0, 1.05 * W0), 5, stability=False)
    fine = frequency_response(system, 3.0, (0.8 * W0, 1.05 * W0), 5, 256, stability=False)
    for branch in (coarse, fine):
        closed = branch.open_fraction == 0.0
        assert np.all(branch.closed_samples_min[closed] == branch.time_samples)
        assert np.all(branch.closed_samples_min[~closed] < branch.time_samples)
    assert fine.closed_samples_min.min() > 3 * coarse.closed_samples_min.min()
    assert fine.peak.response_amplitude == pytest.approx(coarse.peak.response_amplitude, rel=1e-3)


def test_a_corrector_that_lands_on_another_family_is_rejected():
    """r(y, lambda) = y - g(lambda) with g jumping from 0 to 3 at lambda = 0.5: on the
    hyperplane past the jump Newton converges at once to y = 3, three units away.  The
    step is rejected (ds halved) down to min_step; the path ends before the jump with
    the reason, every point on y = 0."""
    from mbs_models.steady_state.continuation import continue_path

    def fun(z, need_jacobian):
        y, lam = z
        return np.array([y - (3.0 if lam >= 0.5 else 0.0)]), np.array([[1.0, 0.0]])

    options = ContinuationOptions(initial_step=0.05, max_step=0.05, min_step=1e-4)
    path = continue_path(fun, np.array([0.0, 0.0]), np.array([[1.0, 0.0]]), 1.0, 1.0, options)
    assert not path.completed and "farther than 4 steps" in path.message
    z = np.array([p.z for p in path.points])
    assert np.all(z[:, 0] == 0.0) and 0.45 < z[-1, 1] < 0.5
    with pytest.raises(ValueError, match="max_distance_factor"):
        ContinuationOptions(max_distance_factor=0.5)
