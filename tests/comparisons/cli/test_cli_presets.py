"""Every preset's JSON says which scalars it fitted, and to what."""

from __future__ import annotations

import json

import pytest

from comparisons.cli.main import main
from mbs_models.presets import CALIBRATED_EXTRA_MASS_KG, CALIBRATED_STIFFNESS_SCALE


@pytest.mark.parametrize("command", [["modes"], ["study", "contact-angle"]])
def test_fitted_parameters_in_the_json(capsys, command):
    assert main([*command, "--json"]) == 0
    fitted = json.loads(capsys.readouterr().out)["fitted_parameters"]
    assert [(p["name"], p["value"]) for p in fitted] == [("stiffness_scale", CALIBRATED_STIFFNESS_SCALE),
                                                          ("extra_mass_kg", CALIBRATED_EXTRA_MASS_KG)]
    assert all("182 Hz" in p["fitted_to"] and "781 Hz" in p["fitted_to"] for p in fitted)
    assert main([*command, "--preset", "physical", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["fitted_parameters"] == []


def test_physical_identified_is_refused_with_its_reason(capsys):
    assert main(["modes", "--preset", "physical-identified"]) == 2
    err = capsys.readouterr().err
    assert "no single support parameter" in err and len(err.strip().splitlines()) == 1
