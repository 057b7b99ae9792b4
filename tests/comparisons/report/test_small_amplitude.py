"""The report's small-amplitude table (set against the study's experiment): built only from
runs in the linear range, and its numbers against independent computations.

A time-domain run on the reduced design (5 threads per roller, per-thread contacts, heavier
damping, up sweeps: seconds) at a small force (0.05 x the contact-loss estimate) and at the
contact-loss force.
"""

from __future__ import annotations

import dataclasses
import re
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from comparisons.frf.runs import linear_reference, run_frf
from comparisons.frf.spec import FRFRunSpec, model_options
from comparisons.report.sections import SMALL_AMPLITUDE_FRACTION, Files, frf_section
from mbs_models.linear import build_linear_model
from mbs_models.options import DampingSpec
from tests.reduced import REDUCED

SPEC = FRFRunSpec(
    lumped_contacts=None,
    directions=("up",),
    omega_h=0.15,
    amplitude_fractions=(0.05, 1.0),
    damping=DampingSpec(rayleigh_mass_per_s=150.0, contact_damping_ratio=0.05, contact_reference_hz=300.0),
)
#: The study's numbers, copied from its text, not from the package's constants.
STUDY_MODEL = (182.0, 781.0)
STUDY_EXPERIMENT = (195.0, 747.0)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    pytest.importorskip("exudyn")
    return run_frf(REDUCED, SPEC, tmp_path_factory.mktemp("frf"), progress=False, workers=1)


def _section(run, tmp_path, quick=False) -> str:
    data = SimpleNamespace(frf=run, frf_spec=SPEC, frf_reference=linear_reference(REDUCED, SPEC, run.plans),
                           hbm=None, crosscheck=SimpleNamespace(contact_elements=0), quick=quick)
    text = frf_section(data, Files(tmp_path))
    return text[text.index("### Small amplitude"):]


def _rows(section: str) -> dict[int, list[str]]:
    out = {}
    for line in section.splitlines():
        match = re.match(r"^\| f(\d) \(", line)
        if match:
            out[int(match.group(1))] = [c.strip() for c in line.strip("|").split("|")]
    return out


def _independent_modes() -> tuple[np.ndarray, np.ndarray]:
    """The run's linear model by a dense eigen-solution of its own (not ``solve_modes``
    and its labels): frequencies [Hz] and whether the screw moves mostly axially
    (screw nodes carry ux, uy, uz, rx, ry)."""
    model = build_linear_model(REDUCED, model_options(SPEC))
    m, k = model.reduced()
    values, vectors = scipy.linalg.eigh(k, m)
    f = np.sqrt(np.clip(values, 0.0, None)) / (2 * np.pi)
    shapes = np.zeros((model.layout.total, values.size))
    shapes[model.free] = vectors
    screw = shapes[: model.layout.screw_dofs].reshape(-1, 5, values.size)
    axial = np.sum(screw[:, 2] ** 2, axis=0)
    lateral = np.sum(screw[:, 0] ** 2 + screw[:, 1] ** 2, axis=0)
    return f, axial > 4.0 * lateral


def test_the_table_uses_only_the_small_force(run, tmp_path):
    rows = _rows(_section(run, tmp_path))
    assert sorted(rows) == [1, 2]
    for plan in run.plans:
        force = float(rows[plan.mode][1])
        small = min(plan.amplitudes_n)
        assert force == pytest.approx(small) and force <= SMALL_AMPLITUDE_FRACTION * plan.contact_loss_force_n
        assert max(plan.amplitudes_n) > SMALL_AMPLITUDE_FRACTION * plan.contact_loss_force_n  # the other run is left out


def test_the_numbers_against_independent_computations(run, tmp_path):
    """linear FE: an eigenfrequency of an eigen-solution of its own, of the mode's kind
    (f2: the lowest axial one; f1 here the 248 Hz lateral mode, the swing of the short
    engaged zone being overdamped); the identified frequency (the number set against the
    study's experiment) within 1 % of it and within 0.5 % of the Exudyn linearisation
    (a nearly linear run); the deviations recomputed; the study's columns its numbers."""
    f, axial = _independent_modes()
    for mode, cells in _rows(_section(run, tmp_path)).items():
        f_id, f_exu, f_lin = float(cells[2]), float(cells[3]), float(cells[4])
        nearest = int(np.argmin(np.abs(f - f_lin)))
        assert f[nearest] == pytest.approx(f_lin, abs=0.006)
        assert axial[nearest] == (mode == 2)
        if mode == 2:
            assert f[nearest] == pytest.approx(f[(f > 1.0) & axial][0])
        assert f_id == pytest.approx(f[nearest], rel=1e-2)
        assert f_id == pytest.approx(f_exu, rel=5e-3)
        assert f_exu == pytest.approx(f[nearest], rel=5e-3)
        assert float(cells[5].rstrip(" %")) == pytest.approx(100 * (f_id / f_exu - 1), abs=2e-3)
        assert float(cells[6].rstrip(" %")) == pytest.approx(100 * (f_id / f[nearest] - 1), abs=3e-3)
        assert abs(float(cells[7].rstrip(" %"))) < 10.0  # |H| peak within 10 % of the linear receptance
        assert (float(cells[8]), float(cells[9])) == (STUDY_MODEL[mode - 1], STUDY_EXPERIMENT[mode - 1])


def test_contact_loss_runs_alone_give_no_table(run, tmp_path):
    """Only the contact-loss forces (what ``--quick`` runs): no row, and the report says so."""
    smallest = {p.mode: min(p.amplitudes_n) for p in run.plans}
    loud = dataclasses.replace(run, jobs=tuple(j for j in run.jobs if j.amplitude_n > smallest[j.mode]))
    assert {j.mode for j in loud.jobs} == {1, 2}
    section = _section(loud, tmp_path, quick=True)
    assert _rows(section) == {}
    assert "No time-domain run of this report is small-amplitude" in section
    assert "study experiment [Hz]" not in section


def test_the_frf_figure_legends_cover_no_curve(run, monkeypatch) -> None:
    """The report's frf.png: each mode's legend under its panels, none over a panel."""
    import comparisons.frf.plots as frf_plots
    from tests.comparisons.studies.legend_checks import Captured, legend_overlaps

    captured = Captured()
    monkeypatch.setattr(frf_plots, "save_figure", captured)
    frf_plots.plot_frf_run(run, "unused.png", linear_reference(REDUCED, SPEC, run.plans))
    (fig,) = captured.figures
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == len(run.plans)
    assert all("linear model" in [t.get_text() for t in legend.get_texts()] for legend in legends)
    assert legend_overlaps(fig) == []
    frf_plots.plt.close(fig)
