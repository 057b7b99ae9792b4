"""Calibration sensitivity of the readings (comparisons.studies.readings)."""

import numpy as np

from comparisons.studies.readings import calibration_sensitivity
from mbs_models.presets import HOUSING_AXIAL_STIFFNESS_N_PER_M, HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD


def test_housing_sensitivity_is_that_of_two_decoupled_springs():
    """nut-housing: f1 is the swing on the housing's tilt spring, f2 the axial mode on
    its axial spring; the two are uncoupled (without phasing), and f ~ sqrt(k) in
    series with the much stiffer Hertz threads: d ln k / d ln f is 2 (a little more,
    because the threads' compliance is in series) on the diagonal and 0 off it."""
    s = calibration_sensitivity("nut-housing", (HOUSING_ROTATIONAL_STIFFNESS_N_M_PER_RAD, HOUSING_AXIAL_STIFFNESS_N_PER_M))
    assert abs(s[0, 1]) < 1e-4 and abs(s[1, 0]) < 1e-4  # finite differences of eigenvalues (round-off ~1e-9)
    assert 2.0 < s[0, 0] < 2.3 and 2.0 < s[1, 1] < 2.1
    assert np.all(np.isfinite(s))
