"""``prsa crosscheck --drive``: the Exudyn model with torsion and motor against the linear model."""

import json

import pytest

from comparisons.cli.main import main  # noqa: E402


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_crosscheck_with_a_screw_drive_agrees_with_the_linear_model(capsys):
    """Measured (lumped:5): the same-element column within 1e-10, the axial-torsional /
    torsional mode of the motor on its coupling at 2381 Hz among the first eight; without
    --drive that mode is absent."""
    code, out, _ = run(capsys, "crosscheck", "--contacts", "lumped:5", "--n", "8", "--drive", "screw",
                       "--motor-inertia", "1e-4", "--coupling-stiffness", "1e4", "--json")
    assert code == 0
    data = json.loads(out)
    assert max(abs(x) for x in data["same_element_rel_diff"]) < 1e-6
    assert any(label in ("torsional", "axial-torsional") for label in data["labels"])
    assert data["dof"] == data["linear_dof"]  # the same DOF: torsion per node and the motor


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["crosscheck", "--drive", "nut"], "--drive nut needs the nut as a body"),
        (["crosscheck", "--motor-inertia", "1e-3"], "--motor-inertia needs --drive"),
        (["crosscheck", "--drive", "screw", "--motor-inertia", "0"], "--motor-inertia"),
    ],
)
def test_crosscheck_drive_input_errors(capsys, argv, fragment):
    code, _, err = run(capsys, *argv)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1


def test_the_physical_preset_crosschecks_at_the_assembled_preload_state(capsys):
    """``--preset physical`` (the design's bearing and housing: a load path in parallel with the
    threads) is built at ``preload_state = "assembled"``: the Exudyn contact forces are the
    share's (force error measured 6e-15) and the frequencies the linear model's (7.2e-5 on the
    reduced screw); ``--preload-state rigid-body`` sends part of the dead preload through the
    supports (force error 0.18, frequencies 0.29 % low)."""
    results = {}
    for state in ("assembled", "rigid-body"):
        code, out, _ = run(capsys, "crosscheck", "--preset", "physical", "--screw", "reduced", "--contacts", "lumped:5",
                           "--n", "6", "--preload-state", state, "--json")
        assert code == 0
        results[state] = json.loads(out)
    assert abs(results["assembled"]["preload"]["force_error"]) < 1e-9
    assert max(abs(x) for x in results["assembled"]["rel_diff"]) < 1e-3
    assert abs(results["rigid-body"]["preload"]["force_error"]) > 0.05
