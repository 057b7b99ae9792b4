"""Design parameters: Table 1 defaults, TOML round trip, validation, geometry checks."""

import math

import pytest

from contact_laws import Material
from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign, geometry_inconsistencies
from mbs_models.design_files import design_from_dict, load_design, save_design


def test_defaults_are_table_1():
    d = PRSADesign()
    table = {
        "screw_radius_m": 10.5e-3, "screw_length_m": 256e-3, "screw_starts": 5,
        "nut_radius_m": 17.5e-3, "nut_length_m": 65e-3, "nut_starts": 5, "nut_outer_radius_m": 27e-3,
        "roller_radius_m": 3.5e-3, "roller_length_m": 30e-3, "roller_count": 11,
        "threads_per_roller": 75, "roller_starts": 1,
    }
    for key, value in table.items():
        assert getattr(d, key) == pytest.approx(value)
    assert math.degrees(d.screw_helix_angle_rad) == pytest.approx(1.74)
    assert math.degrees(d.nut_helix_angle_rad) == pytest.approx(1.04)
    assert math.degrees(d.roller_helix_angle_rad) == pytest.approx(1.04)
    assert math.degrees(d.contact_angle_rad) == pytest.approx(45.0)
    for mat in (d.screw_material, d.roller_material, d.nut_material):
        assert mat.youngs_modulus_pa == 210e9 and mat.poisson_ratio == 0.3
    assert d.thread_pitch_m == pytest.approx(0.4e-3)
    assert geometry_inconsistencies(d) == []


def test_toml_round_trip(tmp_path):
    d = PRSADesign(axial_preload_n=1234.5, roller_material=Material(200e9, 0.29, 7800.0), roller_profile_radius_m=6e-3)
    path = tmp_path / "design.toml"
    save_design(d, path)
    assert load_design(path) == d


def test_unit_aliases_and_nested_tables(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text("contact_angle_deg = 40\nroller_radius_mm = 3.5\n[nut_material]\npoisson_ratio = 0.28\n")
    d = load_design(path)
    assert d.contact_angle_rad == pytest.approx(math.radians(40))
    assert d.nut_material.poisson_ratio == 0.28
    assert d.nut_material.youngs_modulus_pa == 210e9


@pytest.mark.parametrize(
    "data, key, text",
    [
        ({"colour": 3}, "colour", "unknown parameter"),
        ({"screw_starts": 2.5}, "screw_starts", "must be an integer"),
        ({"screw_radius_m": "big"}, "screw_radius_m", "must be a number"),
        ({"contact_angle_deg": 95}, "contact_angle_deg", "allowed (0, 90) deg"),
        ({"roller_radius_m": -1e-3}, "roller_radius_m", "allowed (0, 10000] mm"),
        ({"screw_material": {"poisson_ratio": 0.7}}, "screw_material.poisson_ratio", "allowed (-1, 0.5)"),
        ({"screw_material": {"hardness": 60}}, "screw_material.hardness", "unknown parameter"),
        ({"contact_angle_deg": 45, "contact_angle_rad": 0.7}, "contact_angle_rad", "given twice"),
        ({"nut_outer_radius_mm": 15}, "nut_outer_radius_mm", "must exceed"),
        ({"nut_centre_m": 0.25}, "nut_centre_m", "off the screw"),
        ({"roller_radius_mm": 10.5}, "roller_radius_mm", "allowed (0, 3.535] mm"),
        ({"nut_radius_mm": 16}, "nut_radius_mm", "allowed [17.4307, 27) mm"),
        ({"screw_length_mm": 20}, "screw_length_mm", "allowed [30, 10000] mm"),
        ({"contact_angle_deg": 89.3}, "contact_angle_deg", "allowed (0, 89.07] deg"),
        ({"axial_preload_n": 1e-300}, "axial_preload_n", "allowed [0.001, 1e+08] N"),
        ({"screw_material": {"youngs_modulus_pa": 1.0}}, "screw_material.youngs_modulus_pa", "allowed [0.1, 2000] GPa"),
        ({"roller_count": True}, "roller_count", "must be an integer"),
    ],
)
def test_rejections_name_key_and_range(data, key, text):
    with pytest.raises(ParameterError) as info:
        design_from_dict(data)
    assert info.value.key == key
    assert text in str(info.value)


def test_bad_toml_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("screw_radius_m = = 3")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_design(path)
    with pytest.raises(ParameterError, match="not found"):
        load_design(tmp_path / "missing.toml")


def test_geometry_inconsistencies_are_named():
    d = design_from_dict({"nut_radius_mm": 18.5})
    messages = geometry_inconsistencies(d)
    assert any("r_s + 2 r_r" in m for m in messages)
    assert any("nut helix angle" in m for m in messages)
    wide = PRSADesign().with_roller_radius(4.5e-3)
    assert any("overlap" in m for m in geometry_inconsistencies(wide))


def test_with_roller_radius_keeps_pitch():
    d = PRSADesign().with_roller_radius(3.0e-3)
    assert d.nut_radius_m == pytest.approx(10.5e-3 + 6e-3)
    assert not any("pitch" in m and "roller" in m for m in geometry_inconsistencies(d))
    assert d.roller_mass_kg == pytest.approx(PRSADesign().roller_mass_kg * (3 / 3.5) ** 2)
