"""``prsa crosscheck``, ``prsa verify``, ``prsa frf``: JSON interfaces and input errors."""

import json

import pytest


from comparisons.cli import main  # noqa: E402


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


@pytest.mark.parametrize(
    "argv, fragment",
    [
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
