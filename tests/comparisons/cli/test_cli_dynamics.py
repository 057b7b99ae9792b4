"""``prsa crosscheck``, ``prsa verify``, ``prsa frf``: JSON interfaces and input errors."""

import json

import pytest


from comparisons.cli.main import main  # noqa: E402


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_crosscheck_json(capsys):
    code, out, _ = run(capsys, "crosscheck", "--contacts", "lumped:5", "--n", "6", "--json")
    assert code == 0
    data = json.loads(out)
    keys = {"preset", "contacts", "rollers", "contact_elements", "beam_element", "dof", "linear_hz", "exudyn_hz", "rel_diff", "labels"}
    assert keys <= set(data)
    assert data["contacts"] == "lumped:5" and data["rollers"] == 11 and data["contact_elements"] == 110
    assert len(data["exudyn_hz"]) == 6 and "rigid-body" not in data["labels"]
    assert max(abs(x) for x in data["rel_diff"]) < 5e-3
    assert max(abs(x) for x in data["same_element_rel_diff"]) < 1e-5


def test_crosscheck_reduced_screw_json(capsys):
    """The reduced screw agrees with the linear model on its own (Timoshenko) element
    (measured ~1e-8 per-thread on the full design; lumped:5 here)."""
    code, out, _ = run(capsys, "crosscheck", "--contacts", "lumped:5", "--n", "6", "--screw", "reduced", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["screw"] == "reduced:9" and data["beam_element"].startswith("ObjectGenericODE2")
    assert data["dof"] == data["screw_coordinates"] + 66 < 120
    assert max(abs(x) for x in data["rel_diff"]) < 1e-4
    assert "rigid-body" not in data["labels"]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["frf", "--screw", "reduced:4"], "--screw reduced:4 is out of range; allowed reduced:R with R in [5, 100]"),
        (["frf", "--screw", "modal"], "--screw must be 'beam', 'reduced' or 'reduced:R' with R in [5, 100]"),
        (["frf", "--screw-modes", "101"], "--screw-modes = 101 is out of range; allowed [5, 100]"),
        (["crosscheck", "--screw-modes", "9"], "--screw-modes applies to --screw reduced only"),
        (["crosscheck", "--screw", "reduced:9", "--screw-modes", "11"], "disagree"),
        (["frf", "--amplitudes", "1,-2"], "--amplitudes 1,-2 is out of range"),
        (["frf", "--band", "800:100"], "--band 800:100 is out of range"),
        (["frf", "--resume"], "--resume needs --out"),
        (["frf", "--contacts", "lumped:0"], "--contacts must be"),
        (["crosscheck", "--preset", "nope"], "unknown preset"),
        (["verify", "spring"], "invalid choice"),
    ],
)
def test_bad_input_before_any_run(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1
