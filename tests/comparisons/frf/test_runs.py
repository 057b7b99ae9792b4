"""Regression of the nonlinear time-domain pipeline against the linear models (reduced design).

A reduced design (5 threads per roller on a 2 mm roller, 110 contacts) keeps
each sweep to seconds.  At small amplitude the identified peak frequencies agree
with the Exudyn linearisation to 0.5 % and with the linear FE model to 1 %, and
the FRF magnitude near the peaks with the linear model's receptance to 5 %.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest


from comparisons.frf.spec import FRFRunSpec, plan_run  # noqa: E402


from comparisons.frf.runs import linear_reference, run_frf


from comparisons.frf.jobs import run_job
from mbs_models.options import DampingSpec  # noqa: E402
from mbs_models.design_files import design_to_toml  # noqa: E402
from tests.reduced import REDUCED  # noqa: E402

#: heavier damping than the default (about 5 %) keeps the sweeps short: rate ~ zeta^2
SPEC = FRFRunSpec(
    lumped_contacts=None,
    directions=("up",),
    omega_h=0.15,
    damping=DampingSpec(rayleigh_mass_per_s=150.0, contact_damping_ratio=0.05, contact_reference_hz=300.0),
)


@pytest.fixture(scope="module")
def small_amplitude():
    plans, facts = plan_run(REDUCED, SPEC)
    jobs = [run_job(design_to_toml(REDUCED), SPEC, plan, plan.amplitudes_n[0], None) for plan in plans]
    return plans, facts, jobs


def test_plan_amplitudes_and_bands(small_amplitude):
    plans, facts, _ = small_amplitude
    assert [p.mode for p in plans] == [1, 2]
    assert plans[0].channel == "lateral" and plans[1].label == "axial"
    for plan in plans:
        assert plan.low_hz < plan.linear_hz < plan.high_hz
        assert plan.amplitudes_n == pytest.approx(
            [float(f"{x * plan.contact_loss_force_n:.2g}") for x in (0.05, 0.4, 1.0)]
        )


def test_small_amplitude_regression(small_amplitude):
    plans, facts, jobs = small_amplitude
    reference = linear_reference(REDUCED, SPEC, plans, points=120)
    for plan, job in zip(plans, jobs):
        (sweep,) = job.sweeps
        assert sweep.completed and not sweep.contact_loss
        f_exudyn = job.exudyn_frequency_hz(None if plan.mode == 1 else "axial", near_hz=plan.linear_hz)
        assert sweep.natural_frequency_hz == pytest.approx(f_exudyn, rel=5e-3)
        assert sweep.natural_frequency_hz == pytest.approx(plan.linear_hz, rel=1e-2)
        assert sweep.damping_ratio == pytest.approx(plan.damping_ratio, rel=0.15)
        f_ref, h_ref = reference[plan.mode]
        f, h = sweep.frf.frequency_hz, sweep.frf.response_per_force
        near = np.abs(f - plan.linear_hz) < 2 * plan.damping_ratio * plan.linear_hz
        ratio = np.abs(h[near]) / np.interp(f[near], f_ref, np.abs(h_ref))
        assert np.all(np.abs(ratio - 1) < 0.05), ratio


def test_checkpoint_and_resume(tmp_path):
    """Each finished job is saved at once; resume reuses it instead of recomputing."""
    spec = dataclasses.replace(SPEC, modes=1, amplitudes_n=(0.05,))
    first = run_frf(REDUCED, spec, tmp_path, progress=False, workers=1)
    files = sorted(p.name for p in tmp_path.glob("mode*"))
    assert files == ["mode1_0p05N.json", "mode1_0p05N.npz"]
    saved = json.loads((tmp_path / "mode1_0p05N.json").read_text())
    assert saved["payload"]["complete"] and saved["key"]["spec_key"] == spec.key(REDUCED)
    again = run_frf(REDUCED, spec, tmp_path, resume=True, progress=False, workers=1)
    assert again.workers == 0  # nothing left to simulate
    assert again.peaks()[0]["frequency_hz"] == first.peaks()[0]["frequency_hz"]
    data = again.to_dict()
    assert {"linear_hz", "peaks"} <= set(data)
    assert {"amplitude_n", "direction", "mode", "frequency_hz", "damping_ratio", "response_amplitude_um", "contact_loss"} <= set(data["peaks"][0])


def test_bad_spec_is_rejected_before_running():
    with pytest.raises(ValueError, match="amplitudes_n"):
        FRFRunSpec(amplitudes_n=(-1.0,))
    with pytest.raises(ValueError, match="band_hz"):
        FRFRunSpec(band_hz=(300.0, 100.0))
    with pytest.raises(ValueError, match="unknown preset"):
        FRFRunSpec(preset="nope")


def test_stepped_sine_matches_sweep():
    """Stepped sine (phase-continuous dwells, steady-state blocks) finds the same mode as the sweep."""
    spec = dataclasses.replace(SPEC, method="stepped", modes=2, stepped_points=13)  # the fit needs >= 12 points
    plans, _ = plan_run(REDUCED, spec)
    plan = plans[1]
    job = run_job(design_to_toml(REDUCED), spec, plan, plan.amplitudes_n[0], None)
    (sweep,) = job.sweeps
    assert sweep.completed and sweep.points == 13
    assert sweep.steady_state_points >= 11
    assert sweep.frf.kind == "first-harmonic"
    assert sweep.natural_frequency_hz == pytest.approx(plan.linear_hz, rel=1e-2)
    assert sweep.damping_ratio == pytest.approx(plan.damping_ratio, rel=0.2)


def test_time_domain_amplitude_ceiling_is_a_plan_check():
    """Forces beyond TIME_DOMAIN_AMPLITUDE_FACTOR x the contact-loss estimate are refused
    by check_plans (before anything is simulated; the time-domain record would end before
    the sweep), naming the largest allowed force; the harmonic balance is not limited."""
    from comparisons.frf.spec import TIME_DOMAIN_AMPLITUDE_FACTOR, RunSpecError, check_plans

    plans, _ = plan_run(REDUCED, dataclasses.replace(SPEC, modes=1))
    (plan,) = plans
    largest = TIME_DOMAIN_AMPLITUDE_FACTOR * plan.contact_loss_force_n
    check_plans([dataclasses.replace(plan, amplitudes_n=(largest,))], SPEC)
    beyond = [dataclasses.replace(plan, amplitudes_n=(1.01 * largest,))]
    with pytest.raises(RunSpecError) as info:
        check_plans(beyond, dataclasses.replace(SPEC, amplitudes_n=(1.01 * largest,)))
    assert info.value.option == "--amplitudes" and f"{largest:.3g}] N" in str(info.value)
    assert "record ends before the sweep" in str(info.value)
    check_plans(beyond, dataclasses.replace(SPEC, method="stepped"), time_domain=False)


def test_model_changes_reach_the_model_and_keep_the_old_keys():
    from comparisons.frf.spec import model_options

    spec = FRFRunSpec(model_changes=(("compliance", "series"), ("phasing", "helical")))
    options = model_options(spec)
    assert options.compliance == "series" and options.phasing == "helical"
    assert model_options(FRFRunSpec()).compliance == "in-hertz"
    assert "model_changes" not in json.dumps(FRFRunSpec().to_dict()) or FRFRunSpec().to_dict()["model_changes"] == []
    assert spec.key(REDUCED) != FRFRunSpec().key(REDUCED)
    with pytest.raises(ValueError, match="model_changes may not set damping"):
        FRFRunSpec(model_changes=(("damping", DampingSpec()),))
    with pytest.raises((TypeError, ValueError)):
        FRFRunSpec(model_changes=(("colour", "red"),))
    with pytest.raises(ValueError, match="stiffness_scale < 1"):
        FRFRunSpec(preset="study", model_changes=(("compliance", "series"),))
