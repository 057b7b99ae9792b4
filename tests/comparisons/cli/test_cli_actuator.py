"""``prsa modes --drive``, ``prsa efficiency`` and ``prsa statespace``: results and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_efficiency_json(capsys):
    code, out, _ = run(capsys, "efficiency", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["forward_efficiency"] == pytest.approx(0.818, abs=1e-3)
    assert d["backdrive_efficiency"] == pytest.approx(0.818, abs=1e-3)
    assert d["friction_torque_n_m"] == pytest.approx(0.354, abs=1e-3)
    assert set(d["slip_velocity_m_s"]) == {"screw-roller", "roller-nut"}
    assert d["slip_velocity_m_s"]["roller-nut"] == 0.0
    assert d["contacts"]["screw-roller"]["regime"] == "sliding" and d["contacts"]["roller-nut"]["regime"] == "rolling"
    assert d["in_literature_band"] is True


def test_efficiency_limits(capsys):
    code, out, _ = run(capsys, "efficiency", "--friction-coefficient", "0", "--json")
    assert code == 0 and json.loads(out)["forward_efficiency"] == 1.0
    code, out, _ = run(capsys, "efficiency", "--rollers", "locked-rollers", "--friction-coefficient", "0.1",
                       "--axial-load", "1000", "--speed", "300", "--json")
    d = json.loads(out)
    assert code == 0 and d["self_locking"] is True and d["backdrive_efficiency"] == 0.0
    assert d["forward_efficiency"] == pytest.approx(0.1758, abs=1e-4)
    code, out, _ = run(capsys, "efficiency")
    assert code == 0 and "forward efficiency" in out and "screw-roller" in out


@pytest.mark.parametrize("argv, fragment", [
    (["efficiency", "--friction-coefficient", "0.6"], "allowed [0, 0.5]"),
    (["efficiency", "--friction-coefficient", "-0.1"], "allowed [0, 0.5]"),
    (["efficiency", "--friction-coefficient", "abc"], "--friction-coefficient"),
    (["efficiency", "--axial-load", "0"], "--axial-load"),
    (["efficiency", "--speed", "-5"], "--speed"),
    (["modes", "--drive", "motor"], "--drive"),
    (["modes", "--drive", "screw", "--motor-inertia", "0"], "allowed (0, 1] kg m^2"),
    (["modes", "--drive", "screw", "--motor-inertia", "-1e-4"], "allowed (0, 1] kg m^2"),
    (["modes", "--drive", "screw", "--coupling-stiffness", "0"], "allowed (0, 1e+09] N m/rad"),
    (["modes", "--motor-inertia", "1e-4"], "needs --drive; allowed --drive screw|nut"),
    (["modes", "--drive", "nut"], "--nut rigid or --nut elastic"),
    (["modes", "--drive", "screw", "--bare"], "--bare"),
    (["modes", "--drive", "screw", "--preset", "study-literal"], "spring_model"),
    (["statespace", "--inputs", "motor-torque,thrust"], "allowed motor-torque, axial-force, screw-force"),
    (["statespace", "--outputs", "nut-angle"], "allowed nut-position, motor-angle"),
    (["statespace", "--outputs", ""], "--outputs"),
    (["statespace", "--modes", "0"], "--modes"),
    (["statespace", "--modes", "100000"], "--modes"),
    (["statespace", "--out", "model.csv"], "allowed .npz, .mat"),
    (["statespace", "--motor-inertia", "0"], "--motor-inertia"),
    (["statespace", "--preset", "study"], "--nut rigid"),
])
def test_bad_input_is_one_line(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2, err
    assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert fragment in err, err


def test_modes_with_a_drive(capsys):
    code, out, _ = run(capsys, "modes", "--preset", "physical", "--drive", "screw", "--motor-inertia", "1e-4",
                       "--coupling-stiffness", "1e4", "--n", "6", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["labels"][0] == "axial-torsional" and "torsional" in d["labels"]
    assert {"torsion", "motor"} <= set(d["energy_fractions"])
    code, out, _ = run(capsys, "modes", "--n", "6", "--json")
    assert code == 0 and "torsion" not in json.loads(out)["energy_fractions"]  # the default model as before
    code, out, _ = run(capsys, "modes", "--drive", "nut", "--nut", "rigid", "--drive-end", "right", "--n", "4")
    assert code == 0 and "rigid-body" in out


def test_statespace_writes_its_file(capsys, tmp_path):
    path = tmp_path / "actuator.npz"
    code, out, _ = run(capsys, "statespace", "--modes", "3", "--out", str(path), "--json")
    assert code == 0
    d = json.loads(out)
    assert d["states"] == 6 and d["order"] == 3 and not d["full_order"]
    assert [s["name"] for s in d["inputs"]] == ["motor-torque", "axial-force"]
    assert [s["unit"] for s in d["outputs"]] == ["m", "rad"]
    assert d["check"]["max_relative_error"] < 1e-6
    assert d["reduction"]["dc_relative_error"] < 1e-12 and d["reduction"]["band_edge_hz"] > 0
    data = np.load(path)
    assert data["A"].shape == (6, 6) and list(data["output_names"]) == ["nut-position", "motor-angle"]
