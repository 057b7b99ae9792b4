"""Parameter studies: physical trends of the linear model (predictions, not the study's tables)."""

import numpy as np
import pytest

from comparisons.studies.parameter_study import parameter_study, study_arrays


@pytest.fixture(scope="module")
def angle():
    return study_arrays(parameter_study("contact-angle", "study-calibrated"))


@pytest.fixture(scope="module")
def radius():
    return study_arrays(parameter_study("roller-radius", "study-calibrated"))


def test_contact_angle_trends(angle):
    assert angle["value"].tolist() == [30, 35, 40, 45, 50, 55, 60]
    # at a fixed normal load the thread stiffness rises as cos(beta)^(-1/3) (docs/contact.md)
    assert np.all(np.diff(angle["series_stiffness_fixed_load_n_per_m"]) > 0)
    # the assembly's axial stiffness and the axial mode rise with beta
    assert np.all(np.diff(angle["axial_stiffness_n_per_m"]) > 0)
    assert np.all(np.diff(angle["f2_hz"]) > 0)
    # the calibrated model reproduces the study at the fitting point
    assert angle["f1_hz"][3] == pytest.approx(182.0, rel=1e-4)
    assert angle["f2_hz"][3] == pytest.approx(781.0, rel=1e-4)


def test_roller_radius_diminishing_returns(radius):
    k = radius["series_stiffness_n_per_m"]
    assert np.all(np.diff(k) > 0)
    assert np.all(np.diff(k, 2) < 0)  # concave: the increase diminishes


def test_json_rows():
    table = parameter_study("roller-radius", "study", values=(3.5,))
    row = table.to_dict()["rows"][0]
    assert {"value", "series_stiffness_n_per_um", "axial_stiffness_n_per_um", "f1_hz", "f2_hz", "labels"} <= set(row)
    assert row["value"] == 3.5
    assert row["labels"][0] == "swing"
