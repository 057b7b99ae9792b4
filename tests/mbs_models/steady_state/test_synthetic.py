"""Robustness on a synthetic reduced contact model with high-frequency modes in the basis and contact loss."""

import pytest

from mbs_models.steady_state import ContinuationOptions, frequency_response, linear_modes
from mbs_models.steady_state.examples import synthetic_contact_system


@pytest.mark.parametrize("law", ["viscous", "hunt-crossley"])
def test_branch_with_contact_loss_completes(law):
    # 8 modal coordinates from 300 Hz to 6 kHz, 60 preloaded Hertz contacts
    system = synthetic_contact_system(coordinates=8, contacts=60, seed=4, law=law)
    omega, _ = linear_modes(system)
    band = (0.85 * omega[0], 1.15 * omega[0])
    branch = frequency_response(system, 20.0, band, harmonics=5,
                                options=ContinuationOptions(max_points=400))
    assert branch.completed, branch.message
    assert branch.omega_rad_s[-1] == pytest.approx(band[1])
    assert branch.open_fraction.max() >= 0.1  # some contacts open during part of the period
    assert branch.contact_loss_onset is not None
    assert branch.residual_norm.max() <= 1e-8
    assert branch.stable[0] and branch.stable[-1]
    # the linear response away from the resonance: the branch starts on the linearised solution
    assert branch.open_fraction[0] == 0.0
