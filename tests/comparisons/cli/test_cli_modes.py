"""``prsa modes`` and ``prsa study``: JSON interface."""

import json

import pytest

from comparisons.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_modes_json(capsys, tmp_path):
    plot = tmp_path / "modes.png"
    code, out, _ = run(capsys, "modes", "--json", "--n", "8", "--plot", str(plot))
    assert code == 0
    data = json.loads(out)
    assert {"preset", "form", "dof", "elements", "frequencies_hz", "labels"} <= set(data)
    assert data["preset"] == "study-calibrated" and data["form"] == "study"  # the one default preset
    assert data["dof"] == 490 and data["elements"] == 97
    assert len(data["frequencies_hz"]) == 8 == len(data["labels"])
    assert plot.stat().st_size > 10_000


def test_modes_bare_lists_rigid_body_modes(capsys):
    code, out, _ = run(capsys, "modes", "--bare", "--json", "--n", "7")
    data = json.loads(out)
    assert data["labels"][:5] == ["rigid-body"] * 5 and data["frequencies_hz"][:5] == [0.0] * 5
    assert data["frequencies_hz"][5] == pytest.approx(1449.8, rel=1e-3)


def test_modes_roller_form_and_thread_stiffness(capsys):
    code, out, _ = run(capsys, "modes", "--form", "roller", "--thread-stiffness", "0.5", "--json")
    data = json.loads(out)
    assert code == 0 and data["form"] == "roller" and data["dof"] == 490 + 66


def test_study_json(capsys):
    code, out, _ = run(capsys, "study", "contact-angle", "--preset", "study-calibrated", "--json")
    data = json.loads(out)
    assert data["parameter"] == "contact-angle"
    assert [r["value"] for r in data["rows"]] == [30, 35, 40, 45, 50, 55, 60]
    assert {"value", "series_stiffness_n_per_um", "axial_stiffness_n_per_um", "f1_hz", "f2_hz", "labels"} <= set(data["rows"][0])


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["modes", "--preset", "nope"], "unknown preset"),
        (["modes", "--n", "0"], "--n = 0 is out of range"),
        (["modes", "--thread-stiffness", "-1"], "--thread-stiffness = -1 is out of range"),
        (["study", "pitch"], "invalid choice"),
    ],
)
def test_bad_input(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1
