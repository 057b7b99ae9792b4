"""Bad arguments raise ValueError naming the parameter and its allowed range."""

import numpy as np
import pytest

from mbs_models.steady_state import (
    ContactSystem,
    ContinuationOptions,
    CubicSpring,
    FourierBasis,
    backbone,
    frequency_response,
    solve_periodic,
)
from mbs_models.steady_state.examples import duffing_oscillator


@pytest.fixture(scope="module")
def system():
    return duffing_oscillator()


@pytest.mark.parametrize("harmonics", [0, 65, -1, 2.5, True])
def test_harmonics(system, harmonics):
    with pytest.raises(ValueError, match=r"harmonics.*(\[1, 64\]|integer)"):
        frequency_response(system, 0.1, (0.5, 1.5), harmonics=harmonics)


@pytest.mark.parametrize("samples", [6, 2**14 + 1])
def test_time_samples(system, samples):
    with pytest.raises(ValueError, match=r"time_samples.*\[7, 16384\]"):
        frequency_response(system, 0.1, (0.5, 1.5), harmonics=3, time_samples=samples)
    with pytest.raises(ValueError, match="time_samples"):
        FourierBasis.build(3, samples)


@pytest.mark.parametrize("band", [(0.0, 1.0), (1.5, 0.5), (1.0, 1.0), (0.5, np.inf), (np.nan, 1.0), "x"])
def test_band(system, band):
    with pytest.raises(ValueError, match="band_rad_s"):
        frequency_response(system, 0.1, band)


@pytest.mark.parametrize("amplitude", [0.0, -1.0, np.inf, np.nan])
def test_amplitudes(system, amplitude):
    with pytest.raises(ValueError, match=r"force_amplitude_n.*\(0, inf\)"):
        frequency_response(system, amplitude, (0.5, 1.5))
    with pytest.raises(ValueError, match="response_amplitude_max"):
        backbone(system, 0, amplitude)


def test_other_arguments(system):
    with pytest.raises(ValueError, match="direction"):
        frequency_response(system, 0.1, (0.5, 1.5), direction="sideways")
    with pytest.raises(ValueError, match="sorting"):
        frequency_response(system, 0.1, (0.5, 1.5), sorting="largest")
    with pytest.raises(ValueError, match="omega_rad_s"):
        solve_periodic(system, -1.0, 0.1)
    with pytest.raises(ValueError, match="guess"):
        solve_periodic(system, 1.0, 0.1, 3, guess=np.zeros(3))
    with pytest.raises(ValueError, match="mode"):
        backbone(system, 3, 1.0)
    with pytest.raises(ValueError, match="initial_step"):
        ContinuationOptions(initial_step=1.0, max_step=0.1)
    with pytest.raises(ValueError, match="min_step"):
        ContinuationOptions(min_step=-1.0)


def _matrices(r=2, n_c=3):
    return dict(mass_matrix=np.eye(r), damping_matrix=np.zeros((r, r)), stiffness_matrix=np.eye(r),
                gap_map=np.ones((n_c, r)), approach0_m=np.zeros(n_c), static_force_n=np.zeros(r),
                excitation_shape=np.ones(r), output_row=np.ones(r), law=CubicSpring(np.zeros(n_c), np.zeros(n_c)))


@pytest.mark.parametrize("name,value", [
    ("damping_matrix", np.zeros((3, 3))),
    ("stiffness_matrix", np.zeros(2)),
    ("gap_map", np.ones((3, 4))),
    ("approach0_m", np.zeros(4)),
    ("static_force_n", np.zeros(3)),
    ("excitation_shape", np.zeros(5)),
    ("output_row", np.ones(1)),
    ("mass_matrix", np.ones((2, 3))),
    ("stiffness_matrix", np.full((2, 2), np.nan)),
])
def test_matrix_shapes(name, value):
    kwargs = _matrices()
    kwargs[name] = value
    with pytest.raises(ValueError, match=name):
        ContactSystem(**kwargs)


def test_law_size_and_mass():
    kwargs = _matrices()
    kwargs["law"] = CubicSpring(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="law has 2 contacts"):
        ContactSystem(**kwargs)
    kwargs = _matrices()
    kwargs["mass_matrix"] = -np.eye(2)
    with pytest.raises(ValueError, match="mass_matrix"):
        ContactSystem(**kwargs)
    kwargs = _matrices()
    kwargs["excitation_shape"] = np.zeros(2)
    with pytest.raises(ValueError, match="excitation_shape"):
        ContactSystem(**kwargs)


def test_backbone_turn_back_fraction_out_of_range():
    from mbs_models.steady_state.examples import hertz_oscillator

    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError, match="turn_back_fraction"):
            backbone(hertz_oscillator("viscous"), 0, 1e-6, turn_back_fraction=bad)
