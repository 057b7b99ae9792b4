"""Measured-FRF files (UFF 58 and CSV) and ``prsa compare``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.measured.compare import compare_measured
from comparisons.frf.processing import modal_receptance
from comparisons.measured.files import MeasuredFileError, MeasuredFRF, read_frf_file, write_frf_csv, write_uff58
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.receptance import direct_receptance
from mbs_models.parameters import PRSADesign
from comparisons.frf.spec import FRFRunSpec, model_options


def _two_modes(f: np.ndarray) -> np.ndarray:
    return modal_receptance(f, [300.0, 720.0], [0.02, 0.015], [1e-3 * (2 * np.pi * 300) ** 2 * 1e-6, 2e-7 * (2 * np.pi * 720) ** 2])


@pytest.mark.parametrize("even", [True, False])
def test_uff58_round_trip(tmp_path, even: bool) -> None:
    f = np.linspace(200.0, 900.0, 351) if even else np.geomspace(200.0, 900.0, 351)
    frf = MeasuredFRF("test FRF", f, _two_modes(f), "axial")
    path = write_uff58(tmp_path / "x.uff", [frf, MeasuredFRF("lateral", f, 2 * _two_modes(f), "lateral")])
    back = read_frf_file(path)
    assert [b.name for b in back] == ["test FRF", "lateral"] and [b.channel for b in back] == ["axial", "lateral"]
    assert np.allclose(back[0].frequency_hz, f, rtol=1e-5)  # UFF stores the abscissa to 6 digits
    assert np.allclose(back[0].response_per_force, frf.response_per_force, rtol=1e-9)


def test_a_file_written_by_pyuff_itself(tmp_path) -> None:
    """An evenly spaced FRF in millimetres per newton, written with pyuff's own helper."""
    import pyuff

    f = 100.0 + 0.5 * np.arange(1401)
    h_m = _two_modes(f)
    data = pyuff.prepare_58(func_type=4, rsp_node=7, rsp_dir=3, ref_node=3, ref_dir=3, ord_data_type=6, num_pts=f.size,
                            abscissa_spacing=1, abscissa_min=100.0, abscissa_inc=0.5, data=h_m * 1e3, x=f, id1="rig test 1",
                            abscissa_spec_data_type=18, ordinate_spec_data_type=8, orddenom_spec_data_type=13,
                            ordinate_axis_units_lab="mm", binary=0)
    path = tmp_path / "rig.uff"
    pyuff.UFF(str(path)).write_sets([data], mode="overwrite")
    (frf,) = read_frf_file(path)
    assert frf.name == "rig test 1" and frf.channel == "axial"
    assert np.allclose(frf.frequency_hz, f) and np.allclose(frf.response_per_force, h_m, rtol=1e-9)


def test_csv_round_trip_and_polar_form(tmp_path) -> None:
    f = np.linspace(100.0, 300.0, 41)
    h = _two_modes(f)
    path = write_frf_csv(tmp_path / "x.csv", [MeasuredFRF("a", f, h, "lateral")])
    (back,) = read_frf_file(path)
    assert back.channel == "lateral" and np.allclose(back.response_per_force, h, rtol=1e-12)
    polar = tmp_path / "polar.csv"
    polar.write_text("frequency_hz,magnitude_m_per_n,phase_deg\n" + "\n".join(
        f"{x},{abs(y)},{np.degrees(np.angle(y))}" for x, y in zip(f, h)))
    (p,) = read_frf_file(polar)
    assert np.allclose(p.response_per_force, h, rtol=1e-9)


@pytest.mark.parametrize(
    ("content", "name", "fragment"),
    [("frequency_hz,x\n1,2\n", "a.csv", "needs the columns"), ("frequency_hz,real_m_per_n,imag_m_per_n\n1,a,2\n", "b.csv", "line 2"),
     ("not a universal file\n", "c.uff", "no dataset 58"), ("1,2,3\n", "d.txt", "unknown file type")],
)
def test_bad_files_say_what_is_wrong(tmp_path, content: str, name: str, fragment: str) -> None:
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(MeasuredFileError, match=fragment):
        read_frf_file(path)


def test_compare_identifies_the_model_modes_in_a_model_generated_measurement(tmp_path) -> None:
    """A 'measurement' made from the model's own receptance with its modes shifted by +3 %
    (scaling the frequency axis): compare finds the model's swing and axial modes and
    identifies the measured ones 3 % higher."""
    design = PRSADesign()
    model = build_linear_model(design, model_options(FRFRunSpec()))
    z = float(model.mesh.thread_z_m[-1])
    frfs = []
    for channel, axis in (("lateral", [1.0, 0.0, 0.0]), ("axial", [0.0, 0.0, 1.0])):
        f_model = np.linspace(120.0, 900.0, 391)
        h = direct_receptance(model, f_model, np.array(axis) @ model.point_map(0.0), np.array(axis) @ model.point_map(z))
        frfs.append(MeasuredFRF(channel, f_model * 1.03, h, channel))  # type: ignore[arg-type]
    path = write_uff58(tmp_path / "m.uff", frfs)
    comparison = compare_measured(design, path)
    lateral, axial = comparison.records
    modes = solve_modes(model, 20)
    f1 = modes.frequencies_hz[modes.elastic[0]]
    swing = next(m for m in lateral.modes if m.label == "swing")
    assert swing.model_hz == pytest.approx(f1, rel=1e-6)
    assert swing.measured_hz == pytest.approx(1.03 * f1, rel=2e-3)
    (ax,) = [m for m in axial.modes if m.label == "axial"]
    assert ax.measured_hz == pytest.approx(1.03 * ax.model_hz, rel=2e-3)
    code = main(["compare", "--measured", str(path), "--json", "--out", str(tmp_path / "out")])
    assert code == 0 and (tmp_path / "out" / "compare.png").stat().st_size > 10_000
    data = json.loads((tmp_path / "out" / "compare.json").read_text())
    assert {"preset", "measured", "records"} <= set(data)


def test_compare_bad_file_exits_2(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("x\n1\n")
    assert main(["compare", "--measured", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--measured" in err and len(err.strip().splitlines()) == 1
