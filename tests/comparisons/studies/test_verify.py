"""Analytic verification: mass on one preloaded Hertz contact, through the sweep/FFT
pipeline in the production configuration of ``prsa frf`` and by harmonic balance."""

import dataclasses
import math

import pytest

from comparisons.studies.verify import BACKBONE_COEFFICIENT, HertzOscillatorSpec, verify_hertz_oscillator
from mbs_models.integrator import generalized_alpha_frequency_error

#: two backbone levels instead of three keep the default suite shorter (same pipeline)
SPEC = dataclasses.replace(HertzOscillatorSpec(), backbone_levels=(0.004, 0.012))


@pytest.fixture(scope="module")
def result():
    return verify_hertz_oscillator(SPEC).to_dict()


def test_public_keys(result):
    assert {"f0_expected_hz", "f0_identified_hz", "backbone_coefficient", "jump_detected"} <= set(result)
    assert result["configuration"]["user_function"] == "vectorized" and result["configuration"]["omega_h"] == 0.15


def test_small_amplitude_frequency(result):
    # closed form sqrt(1.5 F0 / (m delta0)) / 2 pi; the sweep pipeline also carries the
    # integrator's period error at omega h (generalised alpha, rho = 0.9): -0.19 % here
    assert result["exudyn_linear_hz"] == pytest.approx(result["f0_expected_hz"], rel=1e-6)
    step = SPEC.omega_h / (2 * math.pi * SPEC.f0_hz * (1 + 0.5 * SPEC.band_fraction))
    expected = result["f0_expected_hz"] * (1 + generalized_alpha_frequency_error(2 * math.pi * SPEC.f0_hz * step))
    assert result["f0_identified_hz"] == pytest.approx(expected, rel=5e-4)


def test_backbone_coefficient(result):
    # harmonic balance: no sweep, no integrator -- within 3 % of the Lindstedt-Poincare 1/24
    assert result["hb_backbone_coefficient"] == pytest.approx(BACKBONE_COEFFICIENT, rel=0.03)
    # the sweeps' up/down means at the production rate: within 10 %
    assert result["backbone_coefficient"] == pytest.approx(BACKBONE_COEFFICIENT, rel=0.10)


def test_sweep_means_follow_the_harmonic_balance(result):
    """The up/down mean of the sweep peaks, corrected for the integrator's period
    error, equals the HB's steady-state peak at each backbone level within 0.2 %."""
    hb = {row["level"]: row["peak_frequency_hz"] for row in result["hb_levels"]}
    step = SPEC.omega_h / (2 * math.pi * SPEC.f0_hz * (1 + 0.5 * SPEC.band_fraction))
    for level, mean in zip(SPEC.backbone_levels, result["sweep_backbone_hz"]):
        corrected = mean / (1 + generalized_alpha_frequency_error(2 * math.pi * mean * step))
        assert corrected == pytest.approx(hb[level], rel=2e-3)


def test_jump(result):
    assert result["jump_detected"] and len(result["hb_jump_folds_hz"]) == 2
    assert not result["jump_at_lowest_backbone_level"]


def test_a_sweep_in_a_worker_process_equals_the_sweep_here():
    """The verification's sweeps are independent tasks with a fresh model each: run in a
    worker process (the default) or here (``workers=1``), the same record."""
    import numpy as np

    from comparisons.studies.verify import _run_sweep, _SweepTask, _worker_sweep
    from comparisons.runtime.workers import map_in_processes

    spec = dataclasses.replace(SPEC, damping_ratio=0.05)
    f0 = spec.f0_hz
    task = _SweepTask(spec, 0.012, "down", (0.94 * f0, 1.03 * f0), 2 * (0.05 * f0) ** 2, 0.02, 2e-5)
    here = _run_sweep(task)
    (pooled,) = map_in_processes(_worker_sweep, [task], 1)
    assert here[0].size > 400  # 0.04 s at output every 4th step of 20 us
    for a, b in zip(here, pooled):
        np.testing.assert_array_equal(a, b)
