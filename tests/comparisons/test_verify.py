"""Analytic verification: mass on one preloaded Hertz contact through the sweep/FFT pipeline."""

import pytest


from comparisons.verify import BACKBONE_COEFFICIENT, verify_hertz_oscillator  # noqa: E402


@pytest.fixture(scope="module")
def result():
    return verify_hertz_oscillator().to_dict()


def test_public_keys(result):
    assert {"f0_expected_hz", "f0_identified_hz", "backbone_coefficient", "jump_detected"} <= set(result)


def test_small_amplitude_frequency(result):
    # closed form sqrt(1.5 F0 / (m delta0)) / 2 pi; the sweep pipeline also carries the
    # trapezoidal period error (w h)^2 / 12 = 0.04 % of the chosen step
    assert result["exudyn_linear_hz"] == pytest.approx(result["f0_expected_hz"], rel=1e-6)
    assert result["f0_identified_hz"] == pytest.approx(result["f0_expected_hz"], rel=2e-3)


def test_backbone_coefficient(result):
    assert result["backbone_coefficient"] == pytest.approx(BACKBONE_COEFFICIENT, rel=0.10)


def test_jump(result):
    assert result["jump_detected"]
    assert not result["jump_at_lowest_backbone_level"]
