"""The validation layer: derived limits, model sizes, the rigid-body limit, and random design files."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from comparisons.cli.main import main
from mbs_models.parameter_ranges import RANGES, ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.design_files import design_from_dict
from mbs_models.presets import get_preset
from mbs_models.validation import MAX_LINEAR_DOF, check_model_size, linear_model_dof
from mbs_models.parameters import contact_angle_limit_rad, roller_radius_limit_m


def test_table_1_and_the_study_grids_are_valid():
    d = PRSADesign()
    assert math.degrees(contact_angle_limit_rad(d)) == pytest.approx(89.07, abs=0.01)
    for radius_mm in (2.5, 3.0, 3.5, 4.0, 4.5):
        d.with_roller_radius(radius_mm * 1e-3)
    for angle in (30, 35, 40, 45, 50, 55, 60):
        d.with_contact_angle(math.radians(angle))


def test_derived_limits():
    d = PRSADesign()
    assert roller_radius_limit_m(d, nut_follows=True) == pytest.approx(8.25e-3)
    assert roller_radius_limit_m(d) == pytest.approx(3.535e-3)
    with pytest.raises(ParameterError, match=r"allowed \[0.063662, 8.25\) mm") as info:
        d.with_roller_radius(10.5e-3)
    assert info.value.key == "roller_radius_m"
    with pytest.raises(ParameterError, match="positive definite"):
        d.with_contact_angle(math.radians(89.5))


def test_a_derived_limit_is_stated_for_the_key_given():
    with pytest.raises(ParameterError) as info:
        design_from_dict({"nut_radius_mm": 16})
    assert info.value.key == "nut_radius_mm" and info.value.field == "nut_radius_m"
    with pytest.raises(ParameterError) as info:
        design_from_dict({"roller_length_m": 0.3})
    assert info.value.key == "roller_length_m" and "allowed (0, 256] mm" in str(info.value)


def test_model_sizes():
    options = get_preset("study").options
    assert linear_model_dof(PRSADesign(), options) == 490
    big = dataclasses.replace(PRSADesign(), threads_per_roller=2000)
    with pytest.raises(ParameterError, match=r"threads_per_roller = 2000 is out of range; allowed \[1, 977\]"):
        check_model_size(big, options)
    check_model_size(big, get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15))
    assert linear_model_dof(dataclasses.replace(PRSADesign(), threads_per_roller=977), options) == MAX_LINEAR_DOF


def test_long_screw_has_real_low_modes_in_modes_and_study(capsys, tmp_path):
    """The rigid-body limit scales with the model: a 10 m screw's 0.6 Hz swing is a
    mode in both commands, with the same frequency."""
    import json

    path = tmp_path / "long.toml"
    path.write_text("screw_length_m = 10.0\nnut_centre_m = 5.0\n")
    assert main(["modes", "--params", str(path), "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert "rigid-body" not in modes["labels"] and modes["rigid_body_limit_hz"] < 0.5
    assert modes["rigid_body_limit_hz"] < modes["f1_hz"] < 1.0  # the 0.5-0.6 Hz swing of the 10 m screw
    assert main(["study", "contact-angle", "--params", str(path), "--json"]) == 0
    row = next(r for r in json.loads(capsys.readouterr().out)["rows"] if r["value"] == 45)
    assert row["f1_hz"] == pytest.approx(modes["f1_hz"], rel=1e-9)
    assert main(["modes", "--bare", "--json", "--n", "6"]) == 0
    bare = json.loads(capsys.readouterr().out)
    assert bare["labels"][:5] == ["rigid-body"] * 5 and bare["labels"][5] != "rigid-body"


# -- random design files: they load or give exit 2, never a traceback ---------------------------
_FIELDS = sorted(RANGES)
_KEYS = _FIELDS + [k[:-2] + "_mm" for k in _FIELDS if k.endswith("_m")] + [
    k[:-4] + "_deg" for k in _FIELDS if k.endswith("_rad")] + ["colour", "screw_material", "nut_material"]

_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.integers(min_value=-10**6, max_value=10**20),
    st.sampled_from([0, 1, 5, 11, 75, 1000, 0.001, 0.0105, 3.5, 45, 89.3, 1e-300, 1e300]),
)
_values = st.one_of(_numbers, st.booleans(), st.text(max_size=5), st.lists(_numbers, max_size=3))
_material = st.dictionaries(st.sampled_from(["youngs_modulus_pa", "poisson_ratio", "density_kg_per_m3", "hardness"]),
                            _numbers, max_size=3)


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    return "[" + ", ".join(_toml_value(v) for v in value) + "]"


@st.composite
def design_files(draw):
    keys = draw(st.lists(st.sampled_from(_KEYS), unique=True, max_size=5))
    lines, tables = [], []
    for key in keys:
        if key.endswith("_material"):
            body = draw(_material)
            tables.append(f"[{key}]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in body.items()))
        else:
            lines.append(f"{key} = {_toml_value(draw(_values))}\n")
    return "".join(lines) + "".join(tables)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.one_of(design_files(), st.binary(max_size=40).map(lambda b: b.decode("latin-1"))))
def test_random_design_files_load_or_exit_2(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("random") / "design.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text)
    import io
    from contextlib import redirect_stderr, redirect_stdout

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["stiffness", "--params", str(path), "--json"])
    assert code in (0, 2), err.getvalue()
    assert "Traceback" not in err.getvalue()
    if code == 2:
        assert len(err.getvalue().strip().splitlines()) == 1 and "--params" in err.getvalue()


def test_threads_per_roller_limit_is_the_same_in_modes_and_frf(tmp_path, capsys):
    """Issue 24: 100 000 threads per roller were refused by ``prsa modes`` and run by
    ``prsa frf`` (its lumped model fits); every command now checks the per-thread model too."""
    from mbs_models.validation import check_design_size

    big = dataclasses.replace(PRSADesign(), threads_per_roller=100_000)
    with pytest.raises(ParameterError, match="threads_per_roller"):
        check_design_size(big, get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15))
    check_design_size(PRSADesign(), get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15))
    path = tmp_path / "threads.toml"
    path.write_text("threads_per_roller = 100000\n")
    for command in (["modes"], ["frf"], ["hbm"], ["crosscheck", "--contacts", "lumped:15"]):
        assert main([*command, "--params", str(path)]) == 2, command
        assert "threads_per_roller = 100000 is out of range" in capsys.readouterr().err
