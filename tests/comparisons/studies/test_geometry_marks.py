"""Infeasible designs in the parameter studies (the design's own geometry warnings carried
to the table and the figure), and figures whose legends cover no curve."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import comparisons.studies.plots as study_plots
from comparisons.studies.modes import modes_report
from comparisons.studies.parameter_study import infeasible_reasons, parameter_study
from mbs_models.parameters import PRSADesign, geometry_inconsistencies
from tests.comparisons.studies.legend_checks import Captured, legend_overlaps


def _overlap(design: PRSADesign) -> bool:
    """Neighbouring roller axes closer than a roller diameter (computed here)."""
    chord = 2 * (design.screw_radius_m + design.roller_radius_m) * math.sin(math.pi / design.roller_count)
    return chord <= 2 * design.roller_radius_m


@pytest.mark.parametrize("r_mm", [2.5, 3.0, 3.5, 4.0, 4.5])
def test_infeasible_reasons_of_the_checkers_messages(r_mm: float) -> None:
    """Of the checker's messages, overlap makes a design infeasible, the helix mismatch
    (the rollers would migrate) does not."""
    design = PRSADesign().with_roller_radius(r_mm * 1e-3)
    messages = geometry_inconsistencies(design)
    bad = infeasible_reasons(messages)
    assert bool(bad) == _overlap(design) == (r_mm == 4.5)
    assert all("overlap" in m for m in bad)
    assert infeasible_reasons("; ".join(messages)) == bad  # the sweep table's joined cell
    migrate = [m for m in messages if "migrate" in m]
    assert bool(migrate) == (r_mm != 3.5) and not set(migrate) & set(bad)


def test_a_nut_that_the_rollers_cannot_touch_is_infeasible() -> None:
    design = dataclasses.replace(PRSADesign(), nut_radius_m=18.5e-3)  # 1 mm gap between rollers and nut
    bad = infeasible_reasons(geometry_inconsistencies(design))
    assert len(bad) == 1 and "r_s + 2 r_r" in bad[0]
    assert infeasible_reasons(()) == infeasible_reasons("") == ()


@pytest.fixture(scope="module")
def radius_tables():
    return [parameter_study("roller-radius", preset) for preset in ("study-calibrated", "study-calibrated-support")]


def test_roller_radius_study_rows_say_which_are_infeasible(radius_tables) -> None:
    table = radius_tables[0]
    assert [r.feasible for r in table.rows] == [not _overlap(PRSADesign().with_roller_radius(r.value * 1e-3))
                                                for r in table.rows] == [True, True, True, True, False]
    (reason,) = table.rows[-1].infeasible_reasons
    assert "11 rollers of radius 4.5 mm overlap" in reason and "8.452 mm < 2 r_r = 9 mm" in reason
    rows = table.to_dict()["rows"]
    assert [r["feasible"] for r in rows] == [True, True, True, True, False] and rows[-1]["infeasible_reasons"] == [reason]
    text = table.to_text().splitlines()
    line = next(k for k, t in enumerate(text) if t.split() and t.split()[0] == "4.5")
    assert text[line].endswith("INFEASIBLE") and any(t.strip() == f"infeasible: {reason}" for t in text[line + 1:])
    assert not any(t.endswith("INFEASIBLE") for t in text if t.split() and t.split()[0] in ("2.5", "3", "3.5", "4"))


def test_study_figure_hatches_the_infeasible_row_and_says_why(radius_tables, monkeypatch) -> None:
    captured = Captured()
    monkeypatch.setattr(study_plots, "save_figure", captured)
    study_plots.plot_study(radius_tables, "unused.png")
    (fig,) = captured.figures
    for ax in fig.axes[:3]:
        hatched = [p for p in ax.patches if p.get_hatch()]
        assert len(hatched) == 1
        x0 = hatched[0].get_x()
        x1 = x0 + hatched[0].get_width()
        assert 4.0 < x0 < 4.5 < x1 < 5.0  # the 4.5 mm row only
    notes = [t.get_text() for t in fig.texts]
    assert any(n.startswith("infeasible at 4.5 mm: 11 rollers of radius 4.5 mm overlap") for n in notes)
    assert any("would migrate axially" in n for n in notes)
    assert legend_overlaps(fig) == []
    study_plots.plt.close(fig)


def test_contact_angle_figure_has_no_infeasible_marks_and_clear_legends(monkeypatch) -> None:
    captured = Captured()
    monkeypatch.setattr(study_plots, "save_figure", captured)
    study_plots.plot_study(parameter_study("contact-angle", "study-calibrated", values=(30.0, 45.0, 60.0)), "unused.png")
    (fig,) = captured.figures
    assert not any(p.get_hatch() for ax in fig.axes for p in ax.patches)
    assert not any(t.get_text().startswith(("infeasible", "other geometry")) for t in fig.texts)
    assert legend_overlaps(fig) == []
    study_plots.plt.close(fig)


@pytest.mark.parametrize("preset", ["study", "study-calibrated"])
def test_mode_shape_legend_covers_no_curve(preset: str, monkeypatch) -> None:
    captured = Captured()
    monkeypatch.setattr(study_plots, "save_figure", captured)
    result = modes_report(PRSADesign(), preset, count=12).result
    include = [int(result.elastic[0]), int(result.first_of("axial") or result.elastic[0])]
    study_plots.plot_mode_shapes(result, "unused.png", count=4, include=include, title=f"preset {preset}")
    (fig,) = captured.figures
    assert len(fig.legends) == 1 and [t.get_text() for t in fig.legends[0].get_texts()] == ["engaged threads", "lateral", "axial"]
    assert legend_overlaps(fig) == []
    assert fig._suptitle.get_window_extent().y0 > fig.legends[0].get_window_extent().y1 - 1  # the title above the legend
    study_plots.plt.close(fig)
    assert np.isfinite(result.frequencies_hz).all()
