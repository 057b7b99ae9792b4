"""Contact sets that cannot hold the assembly (issue 24): the zero-stiffness rigid motions of
a model against a direct eigen-solve, the refusal with the smallest count, and every
command that takes ``--contacts`` refusing ``lumped:1`` before work."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from comparisons.cli.main import main
from mbs_models.contact_set_check import contact_set_refusal, rigid_body_count
from mbs_models.rigid_motions import zero_stiffness_motion_count
from mbs_models.linear import build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET, get_preset


def _options(form: str, lumped: int | None):
    return get_preset(DEFAULT_PRESET).options_for(form).at_contact_fidelity(lumped)


def _zero_eigenvalues(model) -> int:
    """Second method: the eigenvalues of the whole model far below its lowest elastic one
    (the lumped models' elastic modes start at 1e6 rad^2/s^2, their zeros are < 1e-3)."""
    m, k = model.reduced()
    values = scipy.linalg.eigh(k, m, eigvals_only=True)
    return int(np.count_nonzero(np.abs(values) < 1.0))


@pytest.mark.parametrize("form, lumped", [("roller", 1), ("roller", 2), ("study", 1), ("study", 3)])
def test_rigid_level_count_matches_the_eigenvalues_of_the_whole_model(form, lumped):
    model = build_linear_model(PRSADesign(), _options(form, lumped))
    assert zero_stiffness_motion_count(model) == _zero_eigenvalues(model)


def test_one_contact_per_roller_leaves_the_tilts_free():
    """lumped:1: every roller's contacts at one axial position; the 11 rollers and the
    screw's two tilts about the nut move no contact (13), where two groups hold all."""
    design = PRSADesign()
    assert rigid_body_count(design, _options("roller", 1)) == design.roller_count + 2
    assert rigid_body_count(design, _options("roller", 2)) == 0
    assert rigid_body_count(design, _options("roller", None)) == 0
    assert rigid_body_count(design, _options("study", 1)) == 2  # study form: the screw's tilts only


def test_the_free_bare_screw_has_five_rigid_body_motions():
    """Free-free beam without torsion: three translations and two tilts."""
    options = get_preset(DEFAULT_PRESET).options_for("study").as_bare()
    assert zero_stiffness_motion_count(build_linear_model(PRSADesign(), options)) == 5


def test_refusal_names_the_smallest_count_that_holds():
    design = PRSADesign()
    message = contact_set_refusal(design, _options("roller", 1))
    assert message is not None and "--contacts lumped:1" in message
    assert "allowed lumped:2 .. lumped:75 or per-thread" in message
    assert contact_set_refusal(design, _options("roller", 2)) is None
    assert contact_set_refusal(design, _options("roller", None)) is None
    # two threads per roller: lumped:1 refused, and lumped:2 is per-thread
    two = dataclasses.replace(design, threads_per_roller=2)
    assert "allowed per-thread" in (contact_set_refusal(two, _options("roller", 1)) or "")


@pytest.mark.parametrize("command", [["crosscheck", "--n", "2", "--json"], ["hbm"], ["frf"]])
def test_every_command_with_contacts_refuses_lumped_1_before_work(command, capsys):
    assert main([*command, "--contacts", "lumped:1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot hold the preloaded assembly" in err and "lumped:2" in err


@pytest.mark.parametrize("end", ["pinned", "clamped"])
def test_fixed_supports_remove_their_rigid_motions(end):
    """A pinned or clamped screw end removes the screw's tilts from the free motions
    (the rigid motions admitted are those vanishing on the fixed DOF)."""
    from mbs_models.options import EndSupport

    options = dataclasses.replace(_options("roller", 1), left_end=EndSupport(end))
    model = build_linear_model(PRSADesign(), options)
    assert zero_stiffness_motion_count(model) == _zero_eigenvalues(model) == PRSADesign().roller_count
