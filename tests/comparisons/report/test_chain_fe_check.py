"""The stiffness-chain section's check against the linear FE model (comparisons/report/chain_sections.py).

The section's rows against the chain and an FE static solve done here (the test module
tests/mbs_models/test_chain_against_fe.py's own FE helper, which builds and solves the FE
separately from :func:`mbs_models.stiffness_chain.fe_static_axial_stiffness_n_per_m`), and
the issue's 0.5 % for the chain with the FE's options.  Without running ``prsa report``.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest

from comparisons.report.chain_sections import _fe_text, compute_chain
from mbs_models.parameters import PRSADesign
from mbs_models.stiffness_chain import stiffness_chain
from tests.mbs_models.test_chain_against_fe import _fe_axial_stiffness


@pytest.fixture(scope="module")
def chain_report():
    return compute_chain(PRSADesign())


def test_fe_rows_against_the_chain_and_an_own_fe_solve(chain_report):
    design = PRSADesign()
    load = design.axial_preload_n
    rows = {row.loading: row for row in chain_report.fe_check}
    assert set(rows) == {"same-side", "opposite-side"} and chain_report.fe_note is None
    for loading, row in rows.items():
        loaded = replace(design, loading=loading)
        fe_design = replace(loaded, load_share="three-body", axial_preload_n=load)
        own_fe, _, _ = _fe_axial_stiffness(fe_design)
        assert row.linear_fe_n_per_m == pytest.approx(own_fe, rel=1e-10)
        assert row.chain_default_n_per_m == pytest.approx(stiffness_chain(loaded, load).zone_n_per_m, rel=1e-12)
        matched = stiffness_chain(loaded, load, nut_held_at="face", nut_contacts="line-of-action",
                                  roller_rocking="free", roller_axial_stiffness_n=math.inf).zone_n_per_m
        assert row.chain_fe_geometry_n_per_m == pytest.approx(matched, rel=1e-12)
        assert abs(row.chain_fe_geometry_n_per_m / row.linear_fe_n_per_m - 1.0) < 5e-3  # the 0.5 %
    text = _fe_text(chain_report)
    for loading, row in rows.items():
        cells = re.search(rf"^\| {loading} \|(.*)\|$", text, flags=re.M).group(1).split("|")
        assert float(cells[2]) == pytest.approx(row.linear_fe_n_per_m * 1e-6, rel=6e-5)
        stated = float(cells[3].replace("%", "").strip())
        assert stated == pytest.approx(100 * (row.chain_fe_geometry_n_per_m / row.linear_fe_n_per_m - 1.0), abs=0.006)
    saved = chain_report.to_dict()["against_linear_fe"]
    assert [r["loading"] for r in saved["rows"]] == ["same-side", "opposite-side"]
    assert saved["fe_geometry_options"]["roller_axial_stiffness_n"] is None  # inf: rigid, JSON-safe


def test_fe_check_says_why_it_cannot_be_done():
    """A nut too short for the nut-side contacts on the line of action: a note, no rows beyond."""
    design = replace(PRSADesign(), nut_length_m=40e-3)
    report = compute_chain(design)
    assert report.fe_note is not None and "beyond the nut's end" in report.fe_note
    assert "could not be completed" in _fe_text(report)
