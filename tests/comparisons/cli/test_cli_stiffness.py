"""``prsa stiffness``: JSON interface and input errors."""

import json

import pytest

from comparisons.cli.main import main
from mbs_models import PRSADesign

SIDE_KEYS = {"deflection_um", "semi_axes_um", "max_pressure_mpa", "secant_stiffness_n_per_um", "tangent_stiffness_n_per_um"}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_keys_and_values(capsys):
    code, out, _ = run(capsys, "stiffness", "--thread-load", "50", "--json")
    assert code == 0
    data = json.loads(out)
    assert {"contact_angle_deg", "roller_radius_mm", "thread_normal_load_n", "screw_side", "nut_side",
            "series_tangent_stiffness_n_per_um", "assembly"} <= set(data)
    assert SIDE_KEYS <= set(data["screw_side"]) and SIDE_KEYS <= set(data["nut_side"])
    assert {"axial_load_n", "axial_stiffness_n_per_um", "radial_stiffness_n_per_um"} <= set(data["assembly"])
    assert data["thread_normal_load_n"] == 50.0
    meshing = PRSADesign().thread_meshing()
    assert data["series_tangent_stiffness_n_per_um"] == pytest.approx(
        float(meshing.series_tangent_stiffness_n_per_m(50.0)) * 1e-6, rel=1e-12
    )
    assert data["assembly"]["axial_load_n"] == pytest.approx(50.0 * 825 * 2**-0.5)


def test_overrides_and_table(capsys):
    code, out, _ = run(capsys, "stiffness", "--contact-angle", "30", "--roller-radius", "3", "--json")
    data = json.loads(out)
    assert code == 0 and data["contact_angle_deg"] == pytest.approx(30) and data["roller_radius_mm"] == pytest.approx(3)
    code, out, _ = run(capsys, "stiffness")
    assert code == 0 and "series tangent stiffness" in out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--contact-angle", "95"], "--contact-angle 95 is out of range; allowed (0, 90) deg"),
        (["--roller-radius", "-2"], "--roller-radius -2 is out of range"),
        (["--thread-load", "-5"], "--thread-load = -5 is out of range"),
        (["--thread-load", "5", "--axial-load", "5"], "not allowed with"),
        (["--contact-angle", "abc"], "expected a number"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, fragment):
    code, out, err = run(capsys, "stiffness", *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert fragment in err
    assert "Traceback" not in err


def test_params_file_errors(capsys, tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("contact_angle_deg = 120\n")
    code, _, err = run(capsys, "stiffness", "--params", str(path))
    assert code == 2 and "contact_angle_deg" in err and "(0, 90) deg" in err
