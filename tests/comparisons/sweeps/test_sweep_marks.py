"""Infeasible points in the sweep maps (blank, hatched, not in the colour scale), and the
angle x radius example's statement about the helix angles against the code."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from comparisons.sweeps.plots import _heat_maps, _lines, point_flags
from comparisons.sweeps.run import run_sweep
from comparisons.sweeps.spec import load_sweep_spec, parse_sweep_spec
from mbs_models.parameters import geometry_inconsistencies

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "sweeps" / "angle-radius-modes.toml"


def test_the_examples_helix_angles_follow_r_r_and_match_the_nut_only_at_3_5_mm() -> None:
    """The example says: the helix angles are recomputed from r_r at the kept pitch, the
    roller and nut helices agree only where N_n / r_n = N_r / r_r (r_r = 3.5 mm), every
    other radius warns that the rollers would migrate, and 4.5 mm rollers overlap."""
    text = EXAMPLE.read_text()
    assert "agree only where N_n / r_n = N_r / r_r" in text and "3.5 mm" in text and "would migrate axially" in text
    spec = load_sweep_spec(EXAMPLE)
    assert spec.point_count == 35
    for point in spec.points:
        d = point.design
        r_r = point.values_dict["roller_radius_mm"] * 1e-3
        p = d.thread_pitch_m
        assert d.nut_radius_m == pytest.approx(d.screw_radius_m + 2 * r_r)
        assert math.tan(d.roller_helix_angle_rad) == pytest.approx(d.roller_starts * p / (2 * math.pi * r_r))
        assert math.tan(d.nut_helix_angle_rad) == pytest.approx(d.nut_starts * p / (2 * math.pi * d.nut_radius_m))
        matched = abs(d.nut_starts / d.nut_radius_m - d.roller_starts / r_r) < 0.01 * d.roller_starts / r_r
        assert matched == (point.values_dict["roller_radius_mm"] == 3.5)
        messages = geometry_inconsistencies(d)
        assert any("would migrate axially" in m for m in messages) == (not matched), point.describe()
        overlap = 2 * (d.screw_radius_m + r_r) * math.sin(math.pi / d.roller_count) <= 2 * r_r
        assert any("overlap" in m for m in messages) == overlap == (point.values_dict["roller_radius_mm"] == 4.5)


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    spec = parse_sweep_spec({"job": "stiffness", "sweep": {"contact_angle_deg": [30, 45, 60],
                                                           "roller_radius_mm": [3.0, 3.5, 4.0, 4.5]}},
                            tmp_path_factory.mktemp("spec"))
    result = run_sweep(spec, tmp_path_factory.mktemp("grid") / "out", engine="serial", figures=False)
    return spec, result.rows()


def test_point_flags_of_the_table_rows(grid) -> None:
    spec, rows = grid
    infeasible, warned, reasons, others = point_flags(rows, spec.point_count)
    radius = np.array([r["roller_radius_mm"] for r in rows])
    assert infeasible.tolist() == (radius == 4.5).tolist()
    assert warned.tolist() == ((radius != 4.5) & (radius != 3.5)).tolist()
    assert len(reasons) == 1 and "overlap" in reasons[0] and all("migrate" in m for m in others)


def test_heat_map_blanks_and_hatches_the_infeasible_column(grid) -> None:
    """The 4.5 mm column (overlapping rollers) had the highest stiffness and set the top
    of the colour scale; now it is blank, hatched, marked, and out of the scale."""
    import matplotlib.pyplot as plt

    spec, rows = grid
    column = "axial_stiffness_n_per_um"
    fig = _heat_maps(spec, rows, [column])
    ax = fig.axes[0]
    mesh = ax.collections[0]
    values = np.array([r[column] for r in rows]).reshape(3, 4)
    shown = np.ma.masked_invalid(np.asarray(mesh.get_array(), dtype=float)).reshape(3, 4)
    assert np.ma.getmaskarray(shown)[:, 3].all() and not np.ma.getmaskarray(shown)[:, :3].any()
    assert mesh.norm.vmax == pytest.approx(values[:, :3].max()) and mesh.norm.vmax < values.max() == values[:, 3].max()
    assert np.all(values[:, 3] > values[:, :3].max(axis=1))  # the best of every row, were it drawn
    hatched = [p for p in ax.patches if p.get_hatch()]
    assert sorted(round(p.get_x() + 0.5) for p in hatched) == [3, 3, 3]
    cells = {(round(t.get_position()[1]), round(t.get_position()[0])): t.get_text() for t in ax.texts}
    assert all(cells[(i, 3)] == "infeasible" for i in range(3))
    assert all(cells[(i, j)].endswith("*") == (j != 1) for i in range(3) for j in range(3))  # 3.5 mm: no warning
    notes = [t.get_text() for t in fig.texts]
    assert any(n.startswith("infeasible designs (3 points") and "overlap" in n for n in notes)
    assert any(n.startswith("* other geometry") and "migrate" in n for n in notes)
    plt.close(fig)


def test_lines_leave_the_infeasible_point_off_the_line(tmp_path) -> None:
    import matplotlib.pyplot as plt

    spec = parse_sweep_spec({"job": "stiffness", "sweep": {"roller_radius_mm": [3.5, 4.0, 4.5]}}, tmp_path)
    rows = run_sweep(spec, tmp_path / "out", engine="serial", figures=False).rows()
    fig = _lines(spec, rows, ["axial_stiffness_n_per_um"])
    line, marker = fig.axes[0].lines[:2]
    assert np.isnan(line.get_ydata()[2]) and np.isfinite(line.get_ydata()[:2]).all()
    assert marker.get_xdata().tolist() == [4.5] and marker.get_markerfacecolor() == "white"
    plt.close(fig)
