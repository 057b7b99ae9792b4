"""The report's "Nonlinear consequences of the predictive preset" (issue 20, item 7): its
run is ``prsa hbm --preset physical`` at the top default force of each mode, and its table,
CSV and text are the branches' numbers (fake HB results here: no solve)."""

from __future__ import annotations

import csv
import re
from concurrent.futures import Future
from dataclasses import fields, replace
from types import SimpleNamespace

import pytest

from contact_laws.chain import ChainLink, StiffnessChain

from comparisons.hbm.solve import HBMSpec
from comparisons.report.predictive_sections import (PREDICTIVE_PRESET, PredictiveRun, compute_predictive, failed_run,
                                                    predictive_section, predictive_spec)
from comparisons.report.sections import Files


# -- fakes -------------------------------------------------------------------------------------
def _branch(mode, label, amplitude, peak_hz, folds=(), others=(), intervals=(), onset=None, completed=True,
            message="reached the end of the range"):
    events = [SimpleNamespace(type="fold", frequency_hz=f) for f in folds] + [
        SimpleNamespace(type=t, frequency_hz=f) for t, f in others]
    branch = SimpleNamespace(peak=None if peak_hz is None else SimpleNamespace(frequency_hz=peak_hz),
                             folds=[e for e in events if e.type == "fold"], bifurcations=events, completed=completed,
                             message=message)
    return SimpleNamespace(mode=mode, label=label, amplitude_n=amplitude, branch=branch,
                           contact_open_intervals_hz=list(intervals), contact_loss_onset_hz=onset)


class _Result:
    def __init__(self, preset, plans, branches):
        self.spec = SimpleNamespace(preset=preset)
        self.plans = plans
        self.branches = branches

    def branches_of(self, mode):
        return sorted((b for b in self.branches if b.mode == mode), key=lambda b: b.amplitude_n)


def _plan(mode, label, linear_hz, loss_n):
    return SimpleNamespace(mode=mode, label=label, linear_hz=linear_hz, contact_loss_force_n=loss_n)


CALIBRATED = _Result("study-calibrated", [_plan(1, "swing", 180.0, 6.2), _plan(2, "axial", 800.0, 310.0)], [
    _branch(1, "swing", 0.31, 179.99),  # a lower force: not shown
    _branch(1, "swing", 6.2, 176.4, intervals=[(175.5, 178.3)], onset=175.5),
    _branch(2, "axial", 310.0, 752.0, folds=(770.4, 730.2), others=(("neimark-sacker", 760.1),),
            intervals=[(752.5, 771.0)], onset=758.0),
    _branch(2, "axial", 16.0, 799.9),
])
PHYSICAL = _Result(PREDICTIVE_PRESET, [_plan(1, "swing", 650.0, 420.0), _plan(2, "axial", 4900.0, 350.0)], [
    _branch(1, "swing", 420.0, 649.0, intervals=[(648.0, 650.5)], onset=648.0),
    _branch(2, "axial", 350.0, 4898.0, onset=4890.0, completed=False, message="turned back below the band"),
])
#: a closed-form-teeth chain with made-up links [N/m]
CHAIN = StiffnessChain(5000.0, (
    ChainLink("hertz_threads", 3.0e9, True, False, ""), ChainLink("teeth", 9.0e9, False, False, ""),
    ChainLink("screw_shaft", 6.0e8, False, True, ""), ChainLink("screw_support", 7.5e8, False, True, ""),
    ChainLink("nut_support", 1.0e9, False, True, ""),
), 1.7e9, "three-body")


def _data(result=PHYSICAL, error=None, chain=CHAIN):
    run = PredictiveRun(predictive_spec(HBMSpec()), result, error, 11.6)
    return SimpleNamespace(hbm=CALIBRATED, predictive=run, chain=SimpleNamespace(closed_form_chain=chain))


def _cells(text, preset, mode):
    match = re.search(rf"^\| {preset} \| {re.escape(mode)} \|(.*)\|$", text, flags=re.M)
    assert match, (preset, mode)
    return [c.strip() for c in match.group(1).split("|")]


# -- the run -----------------------------------------------------------------------------------
def test_the_run_is_prsa_hbm_preset_physical_at_the_top_default_force(monkeypatch):
    """The spec is the one ``prsa hbm --preset physical`` passes to run_hbm (captured here),
    but for the backbones, the workers and the forces: its plans hold only each mode's top
    default force of the full run's plans."""
    import comparisons.hbm.solve as solve
    from comparisons.cli.main import main
    from comparisons.frf.spec import fitted_spec, plan_run
    from comparisons.report.job import report_spec
    from mbs_models.parameters import PRSADesign

    captured = {}

    class Captured(BaseException):
        pass

    def fake_run(design, spec, progress=None):
        captured["spec"] = spec
        raise Captured

    monkeypatch.setattr(solve, "run_hbm", fake_run)
    with pytest.raises(Captured):
        main(["hbm", "--preset", "physical", "--json", "--workers", "1"])
    cli = captured["spec"]
    fitted = fitted_spec(report_spec(), PRSADesign())
    ours = predictive_spec(HBMSpec(preset=fitted.preset, lumped_contacts=fitted.lumped_contacts))
    assert ours.preset == cli.preset == "physical" and not ours.backbones and ours.workers == 1
    for f in fields(HBMSpec):
        if f.name not in ("backbones", "workers"):
            assert getattr(ours, f.name) == getattr(cli, f.name), f.name
    assert ours.frf_spec() == replace(cli.frf_spec(), amplitude_fractions=(1.0,))
    full, _ = plan_run(PRSADesign(), cli.frf_spec())
    top, _ = plan_run(PRSADesign(), ours.frf_spec())
    assert len(full) == len(top) == 2
    for a, b in zip(full, top):
        assert len(a.amplitudes_n) == 3 and b.amplitudes_n == (max(a.amplitudes_n),)
        assert replace(b, amplitudes_n=a.amplitudes_n) == a  # band, force, sensor, estimate: the same plan


def test_a_failing_run_is_returned_not_raised(monkeypatch):
    import comparisons.hbm.solve as solve

    def fail(design, spec, progress=None):
        raise RuntimeError("no start solution")

    monkeypatch.setattr(solve, "run_hbm", fail)
    run = compute_predictive(None, HBMSpec())
    assert run.result is None and run.error == "RuntimeError: no start solution" and run.spec.preset == PREDICTIVE_PRESET


def test_a_dead_background_task_becomes_a_failed_section():
    from comparisons.report.job import _with_wall_time_or

    dead, done = Future(), Future()
    dead.set_exception(OSError("the worker process died"))
    done.set_result(("result", 2.5))
    failed = lambda exc: failed_run(HBMSpec(), exc)  # noqa: E731
    run, wall_s = _with_wall_time_or(dead, failed)
    assert run.result is None and run.error == "OSError: the worker process died" and wall_s == 0.0
    assert _with_wall_time_or(done, failed) == ("result", 2.5)


# -- the section ---------------------------------------------------------------------------------
def _expected_shift(peak, linear):
    return f"{peak - linear:.1f} Hz ({100 * (peak / linear - 1):+.2f} %)"


def test_table_rows_are_each_modes_top_force_branch(tmp_path):
    text = predictive_section(_data(), Files(tmp_path))
    assert text.startswith("### Nonlinear consequences of the predictive preset")
    assert "computed in 12 s" in text  # the run's own wall time
    row = _cells(text, "study-calibrated", "f2 (axial)")
    assert row == ["800.00", "310", "752.00", _expected_shift(752.0, 800.0), "770.4, 730.2", "752.5–771.0", "758.0", "yes"]
    row = _cells(text, "study-calibrated", "f1 (swing)")
    assert row == ["180.00", "6.2", "176.40", _expected_shift(176.4, 180.0), "none", "175.5–178.3", "175.5", "yes"]
    row = _cells(text, "physical", "f1 (swing)")
    assert row == ["650.00", "420", "649.00", _expected_shift(649.0, 650.0), "none", "648.0–650.5", "648.0", "yes"]
    row = _cells(text, "physical", "f2 (axial)")
    assert row[4:] == ["none", "none", "4890.0", "no (turned back below the band)"]
    assert len(re.findall(r"^\| (study-calibrated|physical) \|", text, flags=re.M)) == 4  # the lower forces left out
    assert "study-calibrated f2: NS 760.1" in text and "`physical` has none" in text


def test_the_link_paragraph_is_computed_from_the_chain_and_the_shifts(tmp_path):
    text = predictive_section(_data(), Files(tmp_path))
    paragraph = text[text.index("**Which link makes the difference"):]
    series = 1.0 / (1.0 / 1.7e9 + 1.0 / 6.0e8 + 1.0 / 7.5e8 + 1.0 / 1.0e9)
    share = series / 3.0e9
    assert f"hold {100 * share:.1f} % of the path's compliance" in paragraph
    assert f"the whole axial path {series * 1e-6:.4g} N/µm" in paragraph
    axial = (4898.0 / 4900.0 - 1) / (752.0 / 800.0 - 1)
    swing = (649.0 / 650.0 - 1) / (176.4 / 180.0 - 1)
    assert f"f1 (swing) {100 * (649 / 650 - 1):+.2f} % against {100 * (176.4 / 180 - 1):+.2f} % (1/{1 / swing:.0f})" in paragraph
    assert f"f2 (axial) {100 * (4898 / 4900 - 1):+.2f} % against {100 * (752 / 800 - 1):+.2f} % (1/{1 / axial:.0f})" in paragraph
    assert "at the contact-loss estimates 350 and 310 N" in paragraph
    assert axial < share and f"ratio of the shifts (1/{1 / axial:.0f}) is smaller still than" in paragraph
    # without a chain the paragraph keeps the shifts and drops the share
    text = predictive_section(_data(chain=None), Files(tmp_path))
    assert "of the path's compliance" not in text and "f2 (axial)" in text[text.index("**Which link"):]


def test_csv_holds_the_raw_numbers(tmp_path):
    files = Files(tmp_path)
    predictive_section(_data(), files)
    assert ("predictive_preset.csv" in [name for name, _ in files.data])
    with (tmp_path / "predictive_preset.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["preset"], int(r["mode"])) for r in rows] == [("study-calibrated", 1), ("study-calibrated", 2),
                                                                ("physical", 1), ("physical", 2)]
    axial = rows[1]
    assert float(axial["amplitude_n"]) == 310.0 and float(axial["stable_peak_hz"]) == 752.0
    assert float(axial["peak_shift"]) == pytest.approx(752.0 / 800.0 - 1, rel=1e-12)
    assert axial["folds_hz"] == "[770.4, 730.2]" and float(axial["contact_loss_onset_along_path_hz"]) == 758.0
    assert float(axial["contact_loss_force_estimate_n"]) == 310.0
    assert rows[3]["completed"] == "False"


def test_a_failed_run_says_so_and_keeps_the_calibrated_rows(tmp_path):
    files = Files(tmp_path)
    text = predictive_section(_data(result=None, error="RuntimeError: no start solution"), files)
    assert "**This part failed**" in text and "RuntimeError: no start solution" in text
    assert _cells(text, "study-calibrated", "f2 (axial)")[2] == "752.00"
    assert not re.search(r"^\| physical \|", text, flags=re.M) and "Which link" not in text
    with (tmp_path / "predictive_preset.csv").open() as fh:
        assert [r["preset"] for r in csv.DictReader(fh)] == ["study-calibrated"] * 2
