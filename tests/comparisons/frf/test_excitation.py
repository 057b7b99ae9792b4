"""Swept and stepped sine excitation: sweep laws, phase continuity, record layout, validation."""

import math

import numpy as np
import pytest
from scipy import signal

from comparisons.frf.excitation import (
    SteppedSine,
    SweptSine,
    minimum_sweep_duration_s,
    recommended_tail_s,
    sweep_rate_limit_hz_per_s,
)

LAWS_AND_DIRECTIONS = [("linear", 100.0, 300.0), ("linear", 300.0, 100.0), ("log", 100.0, 300.0), ("log", 300.0, 100.0)]


def sweep(law="linear", start=100.0, end=300.0, **kwargs):
    options = dict(sweep_duration_s=0.5, amplitude_n=2.0, law=law, lead_in_s=0.05, tail_s=0.2) | kwargs
    return SweptSine(start, end, **options)


@pytest.mark.parametrize("law, start, end", LAWS_AND_DIRECTIONS)
def test_instantaneous_frequency_is_the_derivative_of_the_phase(law, start, end):
    s = sweep(law, start, end)
    t = np.linspace(s.lead_in_s + 1e-4, s.lead_in_s + s.sweep_duration_s - 1e-4, 200_001)
    numerical_hz = np.gradient(s.phase_rad(t), t) / (2 * np.pi)
    np.testing.assert_allclose(s.instantaneous_frequency_hz(t)[1:-1], numerical_hz[1:-1], rtol=1e-7)
    # end points and the law's midpoint: arithmetic mean (linear) or geometric mean (log)
    start_s, end_s = s.lead_in_s, s.lead_in_s + s.sweep_duration_s
    f = s.instantaneous_frequency_hz([start_s, 0.5 * (start_s + end_s), end_s])
    middle = 0.5 * (start + end) if law == "linear" else math.sqrt(start * end)
    np.testing.assert_allclose(f, [start, middle, end], rtol=1e-12)
    # up-sweeps rise, down-sweeps fall, monotonically
    assert np.all(np.sign(np.diff(s.instantaneous_frequency_hz(t))) == np.sign(end - start))


@pytest.mark.parametrize("law, start, end", LAWS_AND_DIRECTIONS)
def test_force_matches_scipy_chirp(law, start, end):
    s = sweep(law, start, end)
    fs = 20_000.0
    t = s.sample_times_s(fs)
    inside = (t >= s.lead_in_s) & (t <= s.lead_in_s + s.sweep_duration_s)
    method = "linear" if law == "linear" else "logarithmic"
    reference = s.amplitude_n * signal.chirp(t[inside] - s.lead_in_s, f0=start, t1=s.sweep_duration_s, f1=end,
                                             method=method, phi=-90)
    np.testing.assert_allclose(s.force_n(t)[inside], reference, atol=1e-9 * s.amplitude_n)


@pytest.mark.parametrize("law, start, end", LAWS_AND_DIRECTIONS)
def test_cycle_count_and_continuity(law, start, end):
    s = sweep(law, start, end)
    t = s.sample_times_s(200_000.0)
    force = s.force_n(t)
    cycles = (0.5 * (start + end) * s.sweep_duration_s if law == "linear"
              else s.sweep_duration_s * (end - start) / math.log(end / start))
    crossings = np.count_nonzero(np.diff(np.signbit(force[force != 0])))
    assert abs(crossings - 2 * cycles) <= 2
    # no phase jump inside the sweep: sample-to-sample change bounded by the slope at the highest
    # frequency (the untapered force may still switch off with a step at the end of the sweep)
    inside = (t >= s.lead_in_s) & (t <= s.lead_in_s + s.sweep_duration_s)
    step = np.max(np.abs(np.diff(force[inside])))
    assert step <= 2 * np.pi * max(start, end) * s.amplitude_n / 200_000.0 * 1.01
    assert np.max(np.abs(force)) <= s.amplitude_n


def test_lead_in_and_tail_are_zero():
    s = sweep(lead_in_s=0.1, tail_s=0.3)
    assert s.total_duration_s == pytest.approx(0.9)
    t = s.sample_times_s(10_000.0)
    assert t.size == 9000 and t[-1] < s.total_duration_s
    force, frequency = s.force_n(t), s.instantaneous_frequency_hz(t)
    before, after = t < 0.1, t > 0.6
    assert np.all(force[before] == 0) and np.all(force[after] == 0)
    assert np.all(frequency[before] == 0) and np.all(frequency[after] == 0)
    during = ~before & ~after
    assert np.sqrt(np.mean(force[during] ** 2)) == pytest.approx(s.amplitude_n / math.sqrt(2), rel=0.01)
    assert s.sweep_rate_hz_per_s == pytest.approx(400.0)
    assert SweptSine(300, 100, 0.5, 1.0, tail_s=0).sweep_rate_hz_per_s == pytest.approx(-400.0)


def test_taper_is_a_tukey_window():
    s = sweep(taper_fraction=0.1)
    n = 5001
    t = s.lead_in_s + np.linspace(0.0, s.sweep_duration_s, n)
    np.testing.assert_allclose(s.envelope(t), signal.windows.tukey(n, alpha=0.2), atol=1e-12)
    untapered = sweep()
    np.testing.assert_allclose(s.force_n(t)[n // 2], untapered.force_n(t)[n // 2])
    assert s.force_n(s.lead_in_s + s.sweep_duration_s) == 0.0


def test_tail_and_sweep_rate_rules():
    # tau = 1/(zeta omega): 10 tau of the 182 Hz / 2 % mode used throughout docs/frf.md
    assert recommended_tail_s(182.0, 0.02) == pytest.approx(0.437239, rel=1e-5)
    assert recommended_tail_s(182.0, 0.02, time_constants=5) == pytest.approx(0.218619, rel=1e-5)
    # 2 (zeta f)^2; notes: 182 Hz, 1 %, 100-300 Hz -> about 30 s
    assert sweep_rate_limit_hz_per_s(182.0, 0.01) == pytest.approx(6.6248, rel=1e-6)
    assert minimum_sweep_duration_s((100.0, 300.0), 182.0, 0.01) == pytest.approx(30.190, rel=1e-4)
    assert minimum_sweep_duration_s((300.0, 100.0), 182.0, 0.01) == pytest.approx(30.190, rel=1e-4)
    assert minimum_sweep_duration_s((100.0, 1000.0), 182.0, 0.01, law="log") == pytest.approx(
        182.0 * math.log(10.0) / 6.6248, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(start_hz=0.0), "start_hz = 0.0 is out of range; allowed (0, inf) Hz"),
        (dict(end_hz=-5.0), "end_hz = -5.0 is out of range"),
        (dict(end_hz=100.0), "end_hz = 100.0 must differ from start_hz"),
        (dict(sweep_duration_s=0.0), "sweep_duration_s = 0.0 is out of range"),
        (dict(amplitude_n=-1.0), "amplitude_n = -1.0 is out of range"),
        (dict(law="exp"), "law = 'exp' is not allowed; allowed ('linear', 'log')"),
        (dict(lead_in_s=-0.1), "lead_in_s = -0.1 is out of range; allowed [0, inf) s"),
        (dict(tail_s=float("nan")), "tail_s = nan is out of range"),
        (dict(taper_fraction=0.6), "taper_fraction = 0.6 is out of range; allowed [0, 0.5]"),
        (dict(start_hz="abc"), "start_hz must be a number"),
    ],
)
def test_swept_sine_validation_names_the_parameter(kwargs, fragment):
    options = dict(start_hz=100.0, end_hz=300.0, sweep_duration_s=1.0, amplitude_n=1.0, tail_s=0.5) | kwargs
    with pytest.raises(ValueError) as info:
        SweptSine(**options)
    assert fragment in str(info.value)


def test_tail_must_be_chosen_and_sampling_must_resolve_the_sweep():
    with pytest.raises(TypeError, match="tail_s"):
        SweptSine(100.0, 300.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"sample_rate_hz = 500.0 is out of range; allowed \(> 2 x 300 Hz"):
        sweep().sample_times_s(500.0)
    with pytest.raises(ValueError, match="damping_ratio = 1.5 is out of range; allowed"):
        recommended_tail_s(100.0, 1.5)
    with pytest.raises(ValueError, match="frequency_hz = -1 is out of range"):
        sweep_rate_limit_hz_per_s(-1, 0.01)
    with pytest.raises(ValueError, match="law = 'cubic' is not allowed"):
        minimum_sweep_duration_s((100, 200), 150, 0.01, law="cubic")
    with pytest.raises(ValueError, match="band_hz"):
        minimum_sweep_duration_s((100, 100), 150, 0.01)


def test_stepped_sine_plan_and_force():
    plan = SteppedSine([150, 182.5, 200], amplitude_n=3.0)
    assert plan.frequencies_hz == (150.0, 182.5, 200.0)
    assert (plan.periods_per_block, plan.tolerance, plan.min_blocks) == (20, 1e-3, 2)
    assert plan.block_duration_s(200.0) == pytest.approx(0.1)
    assert plan.max_dwell_s(200.0) == pytest.approx(plan.max_blocks * 0.1)
    t = np.arange(1000) / 10_000.0
    np.testing.assert_allclose(plan.force_n(t, 182.5), 3.0 * np.sin(2 * np.pi * 182.5 * t))
    # a quarter period after t = 0 the force peaks
    assert plan.force_n(1 / (4 * 182.5), 182.5) == pytest.approx(3.0)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(frequencies_hz=()), "frequencies_hz is empty"),
        (dict(frequencies_hz=(100.0, -5.0)), "frequencies_hz[1] = -5.0 is out of range; allowed (0, inf) Hz"),
        (dict(amplitude_n=0.0), "amplitude_n = 0.0 is out of range"),
        (dict(periods_per_block=0), "periods_per_block = 0 is out of range; allowed integers [1, inf]"),
        (dict(periods_per_block=2.5), "periods_per_block must be an integer"),
        (dict(tolerance=1.0), "tolerance = 1.0 is out of range; allowed (0, 1)"),
        (dict(min_blocks=1), "min_blocks = 1 is out of range; allowed integers [2, inf]"),
        (dict(max_blocks=3, min_blocks=4), "max_blocks = 3 is out of range; allowed integers [4, inf]"),
    ],
)
def test_stepped_sine_validation_names_the_parameter(kwargs, fragment):
    options = dict(frequencies_hz=(100.0, 200.0), amplitude_n=1.0) | kwargs
    with pytest.raises(ValueError) as info:
        SteppedSine(**options)
    assert fragment in str(info.value)
    with pytest.raises(ValueError, match="frequency_hz = 0 is out of range"):
        SteppedSine((100.0,), 1.0).force_n(0.0, 0)


@pytest.mark.parametrize("law", ["linear", "log"])
def test_scalar_force_function_matches_vectorised(law):
    sweep = SweptSine(300.0, 120.0, 0.7, 3.5, law, lead_in_s=0.05, tail_s=0.1, taper_fraction=0.1)
    t = np.linspace(0.0, sweep.total_duration_s, 2001)
    f = sweep.scalar_force_function()
    assert np.array([f(x) for x in t]) == pytest.approx(sweep.force_n(t), rel=1e-12, abs=1e-12)
