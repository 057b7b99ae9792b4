"""``mbs_models.validation.linear_model_dof`` (the count ``check_model_size`` refuses a model on,
before allocating it) against the built linear model's DOF vector, option by option."""

from __future__ import annotations

import pytest

from mbs_models.drive import DriveTrain
from mbs_models.linear import build_linear_model
from mbs_models.options import ModelOptions
from mbs_models.validation import linear_model_dof
from tests.reduced import REDUCED

CASES = {
    "study": ModelOptions(),
    "study, rigid nut": ModelOptions(nut="rigid"),
    "roller": ModelOptions(form="roller"),
    "roller, rigid nut": ModelOptions(form="roller", nut="rigid"),
    "roller, elastic nut": ModelOptions(form="roller", nut="elastic"),
    "roller, supports = design": ModelOptions(form="roller", supports="design"),
    "elastic rollers": ModelOptions(form="roller", roller_axial="elastic"),
    "elastic rollers and nut": ModelOptions(form="roller", roller_axial="elastic", nut="elastic"),
    "elastic rollers, 3 groups": ModelOptions(form="roller", roller_axial="elastic").at_contact_fidelity(3),
    "elastic rollers, 1 group": ModelOptions(form="roller", roller_axial="elastic").at_contact_fidelity(1),
    "roller, 3 groups": ModelOptions(form="roller").at_contact_fidelity(3),
    "torsion": ModelOptions(form="roller", torsion=True),
    "drive": ModelOptions(form="roller", nut="rigid", drive=DriveTrain()),
    "bare with torsion": ModelOptions(form="roller", bare=True, torsion=True),
    "bare with a drive": ModelOptions(form="roller", bare=True, drive=DriveTrain()),
}


@pytest.mark.parametrize("name", list(CASES))
def test_counted_dof_are_the_built_models(name):
    options = CASES[name]
    assert linear_model_dof(REDUCED, options) == build_linear_model(REDUCED, options).layout.total
