"""``prsa compare``: a fit that found no mode is reported as failed, and the figure of many
records is a grid, on the project's own ``hbm.uff`` (``prsa hbm --out DIR`` writes it)."""

from __future__ import annotations

import json

import pytest

import comparisons.output.figures as figures
from comparisons.cli.main import main
from comparisons.measured.compare import FIT_DAMPING_BOUNDS, compare_measured, fit_failure, grid_shape, plot_comparison
from mbs_models.parameters import PRSADesign
from tests.comparisons.studies.legend_checks import Captured, legend_overlaps


def test_fit_failure_names_the_reason() -> None:
    assert fit_failure(785.0, 0.02, (700.0, 880.0)) is None
    outside = fit_failure(680.23, 0.02, (716.5, 879.5))
    assert outside is not None and "680.23 Hz lies outside the analysed measured band 716.5–879.5 Hz" in outside
    low = fit_failure(785.0, FIT_DAMPING_BOUNDS[0], (700.0, 880.0))
    assert low is not None and "at the fit's lower bound" in low
    high = fit_failure(785.0, 0.999 * FIT_DAMPING_BOUNDS[1], (700.0, 880.0))
    assert high is not None and "upper bound" in high
    both = fit_failure(680.23, 1e-6, (716.5, 879.5))
    assert both is not None and "outside" in both and "lower bound" in both


@pytest.mark.parametrize(("records", "shape"), [(1, (1, 1)), (2, (2, 1)), (4, (4, 1)), (5, (3, 2)), (8, (4, 2)),
                                                (9, (3, 3)), (12, (4, 3)), (13, (4, 4))])
def test_grid_shape(records: int, shape: tuple[int, int]) -> None:
    assert grid_shape(records) == shape


@pytest.fixture(scope="module")
def hbm_uff(tmp_path_factory):
    out = tmp_path_factory.mktemp("hbm")
    assert main(["hbm", "--out", str(out)]) == 0
    return out / "hbm.uff"


def test_no_failed_fit_is_presented_as_a_result(hbm_uff) -> None:
    """Every identified frequency lies inside its record's data with a damping ratio off
    the fit's bounds; the 300 N axial branch beyond its fold (whose fit ended at the lower
    damping bound, below the data) is reported as failed, with the reason."""
    comparison = compare_measured(PRSADesign(), hbm_uff)
    assert len(comparison.records) == 8
    failed = []
    for record in comparison.records:
        f = record.measured.frequency_hz
        for mode in record.modes:
            if mode.measured_hz is None:
                assert mode.identification.startswith("failed: ")
                failed.append((record.measured.name, mode.identification))
                continue
            assert f[0] <= mode.measured_hz <= f[-1], (record.measured.name, mode.measured_hz)
            lower, upper = FIT_DAMPING_BOUNDS
            assert lower * 1.01 < mode.measured_damping_ratio < upper * 0.99, (record.measured.name, mode.measured_damping_ratio)
    assert any("300 N" in name and "found no mode in the data" in why for name, why in failed), failed
    # the small forces are identified near the model (nearly linear branches)
    swing = next(r for r in comparison.records if r.measured.name.startswith("f1 swing 0.3 N"))
    (mode,) = swing.modes
    assert mode.measured_hz == pytest.approx(mode.model_hz, rel=1e-3)
    text = comparison.to_text()
    assert "not identified, failed (the single-mode fit found no mode in the data" in text
    assert "ζ 1e-06" not in text


def test_compare_json_and_a_grid_figure(hbm_uff, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    assert main(["compare", "--measured", str(hbm_uff), "--json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    for record in data["records"]:
        for mode in record["modes"]:
            if mode["identification"].startswith("failed"):
                assert mode["measured_hz"] is None and mode["measured_damping_ratio"] is None and mode["rel_diff"] is None
    from PIL import Image

    width, height = Image.open(out / "compare.png").size
    assert width <= 2400 and height <= 1400 and width / height < 2.5  # 4 x 2 records, not one 5760 x 720 strip


def test_compare_figure_legend_covers_no_panel(hbm_uff, monkeypatch) -> None:
    captured = Captured()
    monkeypatch.setattr(figures, "save_figure", captured)
    plot_comparison(compare_measured(PRSADesign(), hbm_uff), "unused.png")
    (fig,) = captured.figures
    assert len(fig.legends) == 1 and not any(ax.get_legend() for ax in fig.axes)
    assert legend_overlaps(fig) == []
    assert any("fit failed" in t.get_text() for ax in fig.axes for t in ax.texts)
    figures.plt.close(fig)
