"""Full-size checks (minutes each): ``python -m pytest -m slow``.

* the Exudyn cross-check of the full model (one contact per thread, study mesh);
* the default ``prsa frf`` run's small-amplitude peaks against the Exudyn linearisation;
* the headline: the harmonic balance against Exudyn time-domain steady states for every
  mode and default amplitude (comparisons/hbm/check.py);
* the quasi-periodic response past the 300 N Neimark–Sacker point (comparisons/hbm/quasiperiodic.py).
"""

from __future__ import annotations

import pytest

from comparisons.studies.crosscheck import cross_check
from comparisons.hbm.solve import HBMSpec, run_hbm
from comparisons.hbm.check import CheckSettings, run_check
from comparisons.frf.spec import FRFRunSpec
from comparisons.frf.runs import run_frf
from mbs_models.parameters import PRSADesign

pytestmark = pytest.mark.slow


def test_full_model_crosscheck():
    """Per-thread contacts (1650 springs): the first 8 elastic modes of the Exudyn
    linearisation within 0.5 % of the Timoshenko linear model (Exudyn's linear beam
    element converges as h^2; measured 0.17 %) and within 1e-6 of the linear model on
    Exudyn's own element."""
    check = cross_check(PRSADesign(), lumped_contacts=None, count=8, user_function="vectorized")
    data = check.to_dict()
    assert max(abs(x) for x in data["rel_diff"]) < 5e-3
    assert max(abs(x) for x in data["same_element_rel_diff"]) < 1e-6
    assert data["preload"]["negative_eigenvalues"] == 0


def test_default_frf_run_small_amplitude(tmp_path):
    """The default prsa frf run: at the smallest amplitude, the identified natural
    frequency (corrected for the integrator's period error) within 0.5 % of the Exudyn
    linearisation of the same model, for both modes."""
    run = run_frf(PRSADesign(), FRFRunSpec(), tmp_path, workers=2)
    assert not run.missing and not run.failures
    for plan in run.plans:
        job = next(j for j in run.jobs if j.mode == plan.mode and j.amplitude_n == min(plan.amplitudes_n))
        f_exudyn = job.exudyn_frequency_hz(None if plan.mode == 1 else "axial")
        for sweep in job.sweeps:
            assert not sweep.contact_loss
            assert sweep.period_corrected_frequency_hz == pytest.approx(f_exudyn, rel=5e-3)


def test_harmonic_balance_against_the_time_domain_on_the_default_design():
    """The headline cross-check: every mode and default amplitude, 6 or more Exudyn
    steady states per branch (both sides of each fold and inside the fold region from
    each branch): stable starts within 2 % of the HB, unstable starts leave."""
    result = run_hbm(PRSADesign(), HBMSpec(backbones=False))
    check = run_check(PRSADesign(), result, CheckSettings(), workers=2)
    assert len(check.points) >= 6 * len(result.branches)
    bad = [p.to_dict() for p in check.points if p.verdict not in ("agrees", "left the unstable branch", "undecided")]
    assert not bad, bad
    assert check.max_stable_error < 0.02


def test_swing_backbone_ends_naturally():
    """Default design, swing mode: past contact loss the free periodic motions may fold back
    in amplitude, and the discretised path can close on itself into a loop; on the
    13-coordinate basis (the 5343 Hz pair kept whole) the path reaches 1.25 x the largest
    forced response first.  Whichever comes first (round-off and the basis decide), the
    backbone ends there as a result (completed, ``ended`` saying why), never as a failure,
    and keeps no repeated loop.  With the default turn_back_fraction a turned-back path keeps its modal amplitude
    within 10 % of the largest before its last point; with None the path runs on beyond."""
    import numpy as np

    from comparisons.hbm.solve import _backbone_task, conservative, solve_backbone
    from mbs_models.steady_state import backbone
    from mbs_models.steady_state.backbone import TURN_BACK_FRACTION
    from mbs_models.steady_state.continuation import closing_point

    result = run_hbm(PRSADesign(), HBMSpec(modes=1, workers=2))
    (bb,) = result.backbones
    b = bb.backbone
    assert b.completed and b.ended["reason"] in ("reached", "turned-back", "closed-on-itself"), b.message
    assert b.ended["point"] == b.omega_rad_s.size - 1
    assert bb.to_dict()["ended"] == b.ended
    top = max(result.branches, key=lambda br: br.amplitude_n)
    task = _backbone_task(result.plans[0], result.systems[1], top, result.spec)
    assert np.array_equal(solve_backbone(task).backbone.coefficients, b.coefficients)
    on = backbone(conservative(result.systems[1].system), task.mode_shape, task.response_amplitude_max_m,
                  harmonics=task.harmonics, turn_back_fraction=None)
    if b.ended["reason"] == "reached":  # the 13-coordinate basis (the 5343 Hz pair whole): no fold before the reach
        assert b.response_amplitude[-1] >= (1 - 1e-6) * task.response_amplitude_max_m
        assert np.all(b.response_amplitude[:-1] < task.response_amplitude_max_m)
        assert on.omega_rad_s.size >= b.omega_rad_s.size
    elif b.ended["reason"] == "turned-back":
        running_max = np.maximum.accumulate(b.modal_amplitude)
        assert np.all(b.modal_amplitude[:-1] >= (1 - TURN_BACK_FRACTION) * running_max[:-1])
        assert b.modal_amplitude[-1] < (1 - TURN_BACK_FRACTION) * running_max[-1]
        assert on.omega_rad_s.size > b.omega_rad_s.size
        assert np.min(on.modal_amplitude[b.omega_rad_s.size:]) < b.modal_amplitude[-1]
    else:
        closed = closing_point(b.message)
        assert closed == b.omega_rad_s.size - 1  # kept up to where the loop begins
        # the kept points are the start of the path that closed: the same points, no loop
        assert on.omega_rad_s.size >= b.omega_rad_s.size
        np.testing.assert_array_equal(on.coefficients[: closed + 1], b.coefficients)


def test_quasiperiodic_response_past_the_neimark_sacker_point_of_the_default_design():
    """The default design's 300 N axial branch is Neimark–Sacker unstable on its upper part
    (716–734 Hz in the HB).  At its three fastest-growing interior points the Exudyn time
    domain started on the periodic solution leaves it for a stationary quasi-periodic
    envelope: lateral motion of micrometres where the periodic solution has none, the
    axial first harmonic below the periodic one; the second frequency of the growth phase
    within 2 % of the critical multiplier's angle at two or more of them; on the torus the
    lateral line and its partner sum to 2 f (the combination resonance of the lateral and
    2-node bending modes, independent of the HB).  Up to 900 periods: at 727 Hz the time
    domain grows much slower than the HB's 30 /s (0.8 µm lateral RMS after 340 periods)."""
    from comparisons.hbm.quasiperiodic import QuasiPeriodicSettings, neimark_sacker_points, run_quasiperiodic

    result = run_hbm(PRSADesign(), HBMSpec(backbones=False))
    axial = [p for p in result.plans if p.channel == "axial"]
    assert axial
    (branch,) = [b for b in result.branches_of(axial[0].mode) if b.amplitude_n == max(axial[0].amplitudes_n)]
    ns = neimark_sacker_points(branch)
    assert len(ns) >= 3
    f_ns = branch.frequency_hz[ns]
    assert 710.0 < f_ns.min() and f_ns.max() < 740.0
    qp = run_quasiperiodic(PRSADesign(), result, QuasiPeriodicSettings(frequencies=3, max_periods=900),
                           amplitudes=lambda plan: [max(plan.amplitudes_n)] if plan.channel == "axial" else [], workers=2)
    assert len(qp.points) == 3
    for p in qp.points:
        assert p.completed and p.settled, p.to_dict()
        e = p.envelope
        assert e.lateral_rms_m > 1e-6  # micrometres of lateral motion: the periodic solution is left
        assert e.first_harmonic_max_m < p.hb_amplitude_m
        assert p.growth is not None and p.measured_growth_rate_per_s > 0.0
        assert p.lateral_peak_hz + p.partner_peak_hz == pytest.approx(2.0 * p.frequency_hz, rel=5e-3)
    assert sum(bool(p.second_frequency_agrees) for p in qp.points) >= 2, [p.to_dict() for p in qp.points]
