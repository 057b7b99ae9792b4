"""FRF estimation and modal identification against analytic receptances and lsim simulations."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from comparisons.frf.excitation import SteppedSine, SweptSine, recommended_tail_s
from comparisons.frf.processing import FRF, first_harmonic, frf_from_records, modal_receptance, stepped_sine_point
from comparisons.frf.identification import ModeIdentificationError, identify_modes, peak_frequency_hz

F0_HZ, ZETA, FS_HZ = 182.0, 0.02, 10_000.0
# lsim's linear interpolation of the force costs (omega dt)^2 / 12 in |H|: 1.1e-3 at 182 Hz, 10 kHz
LSIM_FLOOR = (2 * np.pi * F0_HZ / FS_HZ) ** 2 / 12


def sdof_system(f0_hz=F0_HZ, zeta=ZETA, mass_kg=1.0):
    """x'' + 2 zeta w0 x' + w0^2 x = F / m, output x: receptance with modal constant 1/m."""
    w0 = 2 * np.pi * f0_hz
    return signal.StateSpace([[0, 1], [-(w0**2), -2 * zeta * w0]], [[0], [1 / mass_kg]], [[1, 0]], [[0]])


def complex_noise(rng, values, relative):
    """Complex Gaussian noise proportional to |values| (relative RMS)."""
    shape = np.shape(values)
    return values * relative * (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / math.sqrt(2)


@pytest.fixture(scope="module")
def chirp_record():
    s = SweptSine(100.0, 300.0, 0.5, 1.0, lead_in_s=0.05, tail_s=recommended_tail_s(F0_HZ, ZETA))
    t = s.sample_times_s(FS_HZ)
    force = s.force_n(t)
    _, x, _ = signal.lsim(sdof_system(), force, t)
    return t, force, x


# --------------------------------------------------------------------------- analytic reference


def test_modal_receptance_matches_state_space_and_statics():
    f = np.array([0.0, 50.0, 181.0, 182.0, 400.0])
    omega = 2 * np.pi * f
    system = sdof_system(mass_kg=2.0)  # C (i omega I - A)^-1 B of the simulated system
    h_ss = [(system.C @ np.linalg.solve(1j * w * np.eye(2) - system.A, system.B))[0, 0] for w in omega]
    np.testing.assert_allclose(modal_receptance(f, F0_HZ, ZETA, 0.5), h_ss, rtol=1e-12)
    mass, w0 = 2.0, 2 * np.pi * F0_HZ  # x / F = 1 / (k - m omega^2 + i c omega)
    direct = 1 / (mass * w0**2 - mass * omega**2 + 2j * ZETA * mass * w0 * omega)
    np.testing.assert_allclose(modal_receptance(f, F0_HZ, ZETA, 1 / mass), direct, rtol=1e-12)
    # static limit sum A_r / omega_r^2 and the two-mode sum
    h2 = modal_receptance([0.0, 300.0], [180.0, 780.0], [0.02, 0.01], [1.0, 0.6])
    assert h2[0].real == pytest.approx(1 / (2 * np.pi * 180) ** 2 + 0.6 / (2 * np.pi * 780) ** 2, rel=1e-12)
    assert h2[1] == pytest.approx(modal_receptance(300.0, 180, 0.02, 1.0) + modal_receptance(300.0, 780, 0.01, 0.6))
    with pytest.raises(ValueError, match="damping_ratio"):
        modal_receptance(f, F0_HZ, 1.2, 1.0)


# --------------------------------------------------------------------------- identification


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lscf_recovers_sdof_and_2dof_from_noisy_receptances(seed):
    rng = np.random.default_rng(seed)
    f = np.arange(0.0, 500.0 + 1e-9, 0.25)
    h = modal_receptance(f, F0_HZ, ZETA, 1.0)
    (mode,) = identify_modes(FRF(f, h + complex_noise(rng, h, 0.01), None, "analytic"), [175.0], band_hz=(100, 300))
    assert mode.method == "lscf"
    assert mode.frequency_hz == pytest.approx(F0_HZ, rel=1e-3)
    assert mode.damping_ratio == pytest.approx(ZETA, rel=0.05)

    f = np.arange(0.0, 1000.0 + 1e-9, 0.5)
    truth = ([180.0, 780.0], [0.02, 0.01])
    h = modal_receptance(f, *truth, [1.0, 0.6])
    modes = identify_modes(FRF(f, h + complex_noise(rng, h, 0.01), None, "analytic"), [175.0, 790.0], band_hz=(20, 999))
    for mode, f_r, zeta in zip(modes, *truth):
        assert mode.method == "lscf"
        assert mode.frequency_hz == pytest.approx(f_r, rel=1e-3)
        assert mode.damping_ratio == pytest.approx(zeta, rel=0.05)


def test_lscf_is_quiet_and_restores_sdypy(capfd):
    f = np.arange(0.0, 500.0, 0.25)
    identify_modes(FRF(f, modal_receptance(f, F0_HZ, ZETA, 1.0), None, "analytic"), [180.0], band_hz=(100, 300))
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    import tqdm
    from sdypy.EMA import stabilization

    assert stabilization.tqdm is tqdm.tqdm


def test_importing_the_modules_does_not_import_sdypy():
    code = "import sys, comparisons.frf.processing, comparisons.frf.excitation; print('sdypy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"


def test_sdof_fit_fallback_on_a_non_uniform_grid():
    # LSCF needs a uniform grid: a log-spaced (stepped-sine like) grid falls back to the SDOF fit
    rng = np.random.default_rng(5)
    f = np.geomspace(120.0, 260.0, 300)
    truth = ([180.0, 780.0], [0.02, 0.01])
    h = modal_receptance(f, *truth, [1.0, 0.6])
    (mode,) = identify_modes(FRF(f, h + complex_noise(rng, h, 0.01), None, "stepped-sine"), [170.0])
    assert mode.method == "sdof-fit"
    assert mode.frequency_hz == pytest.approx(180.0, rel=1e-3)
    assert mode.damping_ratio == pytest.approx(0.02, rel=0.05)
    # the fit alone, explicitly, on a uniform noisy SDOF
    f = np.arange(0.0, 500.0, 0.25)
    h = modal_receptance(f, F0_HZ, ZETA, 1.0)
    (mode,) = identify_modes(FRF(f, h + complex_noise(rng, h, 0.01), None, "analytic"), [190.0], method="sdof-fit")
    assert mode.method == "sdof-fit"
    assert mode.frequency_hz == pytest.approx(F0_HZ, rel=1e-3)
    assert mode.damping_ratio == pytest.approx(ZETA, rel=0.05)


def test_wrong_guesses_are_rejected_not_silently_moved():
    f = np.arange(0.0, 500.0, 0.25)
    frf = FRF(f, modal_receptance(f, F0_HZ, 0.01, 1.0), None, "analytic")
    # sdypy alone returns the 182 Hz pole for a 400 Hz guess (sdypy-EMA 0.31.0 without our guard)
    with pytest.raises(ModeIdentificationError, match=r"guesses_hz\[1\] = 400 Hz"):
        identify_modes(frf, [182.0, 400.0], band_hz=(50, 499))
    with pytest.raises(ModeIdentificationError, match="same mode"):
        identify_modes(frf, [180.0, 184.0], band_hz=(50, 499))
    with pytest.raises(ModeIdentificationError, match="no resonance peak"):
        identify_modes(frf, [400.0], band_hz=(50, 499), method="peak")


@pytest.mark.parametrize("zeta", [0.02, 0.10])
def test_peak_picking_bias_is_the_documented_one(zeta):
    step = 0.25 * zeta * F0_HZ  # 8 lines in the half-power band
    f = np.arange(1, int(2 * F0_HZ / step)) * step + 0.37 * step  # peak between bins
    frf = FRF(f, modal_receptance(f, F0_HZ, zeta, 1.0), None, "analytic")
    (mode,) = identify_modes(frf, [F0_HZ], method="peak")
    assert mode.method == "peak"
    # frequency: the |H| peak, f_r sqrt(1 - 2 zeta^2), i.e. biased low by about zeta^2
    assert mode.frequency_hz / F0_HZ - 1 == pytest.approx(math.sqrt(1 - 2 * zeta**2) - 1, rel=1e-6)
    assert mode.frequency_hz / F0_HZ - 1 < -0.9 * zeta**2
    # damping: exact half-power bias (~ +2 zeta^2) plus interpolation <= 0.1 (df / (zeta f))^2
    r1 = math.sqrt(1 - 2 * zeta**2 - 2 * zeta * math.sqrt(1 - zeta**2))
    r2 = math.sqrt(1 - 2 * zeta**2 + 2 * zeta * math.sqrt(1 - zeta**2))
    exact_bias = (r2 - r1) / (2 * math.sqrt(1 - 2 * zeta**2) * zeta) - 1
    assert exact_bias == pytest.approx(2 * zeta**2, rel=0.1)
    assert abs(mode.damping_ratio / zeta - 1 - exact_bias) <= 0.1 * 0.25**2
    # peak magnitude: A / (2 zeta sqrt(1 - zeta^2) omega_r^2), exact interpolation
    expected = 1 / (2 * zeta * math.sqrt(1 - zeta**2) * (2 * np.pi * F0_HZ) ** 2)
    assert mode.peak_magnitude == pytest.approx(expected, rel=1e-9)
    assert peak_frequency_hz(frf, (150, 220)) == pytest.approx(mode.frequency_hz, rel=1e-12)


# --------------------------------------------------------------------------- swept sine


@pytest.mark.parametrize("law, start, end", [("linear", 100.0, 300.0), ("linear", 300.0, 100.0), ("log", 100.0, 300.0)])
def test_chirp_ratio_recovers_receptance_and_mode(law, start, end):
    s = SweptSine(start, end, 0.5, 1.0, law=law, lead_in_s=0.05, tail_s=recommended_tail_s(F0_HZ, ZETA))
    t = s.sample_times_s(FS_HZ)
    force = s.force_n(t)
    _, x, _ = signal.lsim(sdof_system(), force, t)
    frf = frf_from_records(t, force, x, band_hz=(110.0, 290.0))
    assert frf.estimator == "ratio" and frf.coherence is None
    assert frf.frequency_hz[1] - frf.frequency_hz[0] == pytest.approx(1 / s.total_duration_s, rel=1e-3)
    near_peak = np.abs(frf.frequency_hz - F0_HZ) <= 2 * ZETA * F0_HZ
    assert np.count_nonzero(near_peak) >= 10
    expected = modal_receptance(frf.frequency_hz[near_peak], F0_HZ, ZETA, 1.0)
    error = np.abs(frf.response_per_force[near_peak] / expected - 1)
    assert error.max() < 5e-3  # brief: 2 %; measured 1.1e-3 = the lsim floor
    assert error.max() < 1.5 * LSIM_FLOOR
    (mode,) = identify_modes(frf, [175.0])
    assert mode.frequency_hz == pytest.approx(F0_HZ, rel=2e-3)
    assert mode.damping_ratio == pytest.approx(ZETA, rel=0.05)


def test_truncated_decay_biases_the_ratio(chirp_record):
    """The tail matters: the same sweep recorded without it misses the decay (so the test above can fail)."""
    t, force, x = chirp_record
    stop = int(round(0.55 * FS_HZ))  # end of the sweep
    frf = frf_from_records(t[:stop], force[:stop], x[:stop], band_hz=(150.0, 215.0))
    error = np.abs(frf.response_per_force / modal_receptance(frf.frequency_hz, F0_HZ, ZETA, 1.0) - 1)
    assert error.max() > 0.02


def test_h1_h2_coherence_on_repeated_records(chirp_record):
    t, force, x = chirp_record
    rng = np.random.default_rng(0)
    records, band = 16, (120.0, 280.0)
    clean = frf_from_records(t, force, x, band_hz=band)
    forces, responses = np.tile(force, (records, 1)), np.tile(x, (records, 1))
    # noise-free: H1 = H2 = the single-record ratio and coherence 1
    h1 = frf_from_records(t, forces, responses, band_hz=band, estimator="h1")
    h2 = frf_from_records(t, forces, responses, band_hz=band, estimator="h2")
    np.testing.assert_allclose(h1.response_per_force, clean.response_per_force, rtol=1e-10)
    np.testing.assert_allclose(h2.response_per_force, clean.response_per_force, rtol=1e-10)
    np.testing.assert_allclose(h1.coherence, 1.0, atol=1e-10)

    # expected bias factors from the noise power per bin, n sigma^2 (unnormalised rfft)
    n = t.size
    bins_hz = np.fft.rfftfreq(n, 1 / FS_HZ)
    spectrum_f = np.fft.rfft(force)[(bins_hz >= band[0]) & (bins_hz <= band[1])]
    sigma_f = 2.0 * force.std()
    input_factor = np.abs(spectrum_f) ** 2 / (np.abs(spectrum_f) ** 2 + n * sigma_f**2)

    # force (input) noise: H1 biased low by the predicted factor, H2 unbiased, coherence < 1
    noisy_f = forces + sigma_f * rng.standard_normal(forces.shape)
    h1 = frf_from_records(t, noisy_f, responses, band_hz=band, estimator="h1")
    h2 = frf_from_records(t, noisy_f, responses, band_hz=band, estimator="h2")
    ratio1 = np.abs(h1.response_per_force / clean.response_per_force)
    ratio2 = np.abs(h2.response_per_force / clean.response_per_force)
    assert np.median(ratio1) < 0.9
    assert np.median(ratio1 / input_factor) == pytest.approx(1.0, abs=0.03)
    assert np.median(ratio2) == pytest.approx(1.0, abs=0.03)
    assert np.median(h1.coherence) < 0.95
    np.testing.assert_allclose(h1.coherence, np.abs(h1.response_per_force / h2.response_per_force), rtol=1e-9)

    # response (output) noise: H1 unbiased, H2 biased high, coherence lowest off resonance
    noisy_x = responses + 2.0 * x.std() * rng.standard_normal(responses.shape)
    h1 = frf_from_records(t, forces, noisy_x, band_hz=band, estimator="h1")
    h2 = frf_from_records(t, forces, noisy_x, band_hz=band, estimator="h2")
    assert np.median(np.abs(h1.response_per_force / clean.response_per_force)) == pytest.approx(1.0, abs=0.03)
    assert np.median(np.abs(h2.response_per_force / clean.response_per_force)) > 1.3
    at_peak = np.argmin(np.abs(h1.frequency_hz - F0_HZ))
    assert h1.coherence[at_peak] > 0.9 > np.median(h1.coherence)
    assert np.all((h1.coherence >= 0) & (h1.coherence <= 1 + 1e-12))


def test_record_validation(chirp_record):
    t, force, x = chirp_record
    jittered = t.copy()
    jittered[100] += 0.3 / FS_HZ
    with pytest.raises(ValueError, match="time_s is not uniformly sampled"):
        frf_from_records(jittered, force, x)
    with pytest.raises(ValueError, match="estimator = 'welch' is not allowed"):
        frf_from_records(t, force, x, estimator="welch")
    with pytest.raises(ValueError, match="estimator 'ratio' takes one record, got 2"):
        frf_from_records(t, np.tile(force, (2, 1)), np.tile(x, (2, 1)))
    with pytest.raises(ValueError, match="must both be"):
        frf_from_records(t, force, x[:-1])
    with pytest.raises(ValueError, match=r"band_hz\[1\] = 100 is out of range"):
        frf_from_records(t, force, x, band_hz=(200, 100))
    with pytest.raises(ValueError, match="holds no FFT bin"):
        frf_from_records(t, force, x, band_hz=(6000, 7000))
    frf = frf_from_records(t, force, x, band_hz=(100, 300))
    with pytest.raises(ValueError, match=r"guesses_hz\[0\] = 50.0 is out of range"):
        identify_modes(frf, [50.0])
    with pytest.raises(ValueError, match="method = 'circle' is not allowed"):
        identify_modes(frf, [180.0], method="circle")


def test_frf_container_band_and_json(chirp_record):
    t, force, x = chirp_record
    frf = frf_from_records(t, np.tile(force, (2, 1)), np.tile(x, (2, 1)), estimator="h1")
    sub = frf.band(150.0, 200.0)
    assert sub.frequency_hz[0] >= 150.0 and sub.frequency_hz[-1] <= 200.0 and sub.estimator == "h1"
    assert sub.coherence.shape == sub.frequency_hz.shape
    np.testing.assert_array_equal(sub.magnitude, np.abs(sub.response_per_force))
    with pytest.raises(ValueError, match="holds no frequency"):
        frf.band(6000.0, 7000.0)
    with pytest.raises(ValueError):
        sub.response_per_force[0] = 0  # read-only
    data = json.loads(json.dumps(frf.to_dict(), allow_nan=False))
    assert set(data) == {"estimator", "frequency_hz", "magnitude_m_per_n", "phase_deg", "coherence"}
    i = int(np.argmin(np.abs(frf.frequency_hz - F0_HZ)))
    expected = modal_receptance(frf.frequency_hz[i], F0_HZ, ZETA, 1.0)
    assert data["magnitude_m_per_n"][i] == pytest.approx(abs(expected), rel=5e-3)
    assert data["phase_deg"][i] == pytest.approx(math.degrees(np.angle(expected)), abs=0.5)
    # non-finite values (bins without force) become null, not invalid JSON
    gap = FRF([1.0, 2.0], [np.nan, 1j], None, "ratio").to_dict()
    assert json.loads(json.dumps(gap, allow_nan=False))["magnitude_m_per_n"] == [None, 1.0]


# --------------------------------------------------------------------------- stepped sine


def test_first_harmonic_is_exact_for_any_length():
    fs, f = 10_000.0, 182.37
    t = np.arange(1234) / fs  # 22.4 periods, not whole
    y = 2.5 * np.cos(2 * np.pi * f * t - math.radians(37.0)) + 0.3
    phasor = first_harmonic(y, fs, f)
    assert abs(phasor) == pytest.approx(2.5, rel=1e-10)
    assert math.degrees(np.angle(phasor)) == pytest.approx(-37.0, abs=1e-8)
    assert abs(first_harmonic(y, fs, f, with_offset=False) - phasor) > 1e-4  # the offset leaks in without it
    with pytest.raises(ValueError, match="less than one period"):
        first_harmonic(y[:40], fs, f)
    with pytest.raises(ValueError, match="frequency_hz = 6000 is out of range"):
        first_harmonic(y, fs, 6000)


@pytest.mark.parametrize("frequency_hz", [150.0, 175.0, 182.0, 190.0, 215.0])
def test_stepped_sine_converges_to_the_receptance(frequency_hz):
    plan = SteppedSine((frequency_hz,), amplitude_n=5.0, max_blocks=12)
    t = np.arange(int(round(plan.max_dwell_s(frequency_hz) * FS_HZ))) / FS_HZ
    force = plan.force_n(t, frequency_hz)
    _, x, _ = signal.lsim(sdof_system(), force, t)  # from rest: start-up transient
    point = stepped_sine_point(t, force, x, frequency_hz, plan.periods_per_block, plan.tolerance, plan.min_blocks)
    assert point.converged and 2 <= point.blocks_used < plan.max_blocks
    expected = modal_receptance(frequency_hz, F0_HZ, ZETA, 1.0)
    assert abs(point.response_per_force / expected - 1) < 5e-3
    # the first block alone still carries the start-up transient near resonance
    if frequency_hz == 182.0:
        block = int(round(plan.periods_per_block * FS_HZ / frequency_hz))
        first = first_harmonic(x[:block], FS_HZ, frequency_hz) / first_harmonic(force[:block], FS_HZ, frequency_hz)
        assert abs(first / expected - 1) > 0.05


def test_stepped_sine_reports_non_convergence_and_short_records():
    f = 182.0
    t = np.arange(int(round(3 * 20 * FS_HZ / f))) / FS_HZ
    force = np.sin(2 * np.pi * f * t)
    _, x, _ = signal.lsim(sdof_system(), force, t)
    point = stepped_sine_point(t, force, x, f, periods_per_block=20, tolerance=1e-6)
    assert not point.converged and point.blocks_used == 3
    with pytest.raises(ValueError, match="min_blocks = 4 needs"):
        stepped_sine_point(t, force, x, f, min_blocks=4)
    with pytest.raises(ValueError, match="tolerance = 0 is out of range"):
        stepped_sine_point(t, force, x, f, tolerance=0)


def test_frf_names_the_linear_mode_it_analyses_for_a_10_m_screw():
    """Issue 24: on a 10 m screw ``prsa frf`` called the 12.8 Hz 6-node bending "mode 1"
    without a word.  Its first elastic modes (the 0.148 Hz swing, bending pairs up to
    8.5 Hz) are real (no longer zeroed as rigid-body) and damped beyond what the fit
    identifies (Rayleigh mass damping: zeta = a / 2 omega); the plan says which linear
    mode its mode 1 is, and the default design's mode 1 is the linear model's first."""
    import dataclasses

    from comparisons.frf.identification import MAX_DAMPING_RATIO
    from comparisons.frf.spec import FRFRunSpec, plan_run
    from mbs_models.parameters import PRSADesign

    long_screw = dataclasses.replace(PRSADesign(), screw_length_m=10.0)
    plans, facts = plan_run(long_screw, FRFRunSpec(modes=1))
    (plan,) = plans
    assert facts.labels[0] == "swing" and facts.modes_hz[0] < 0.3
    assert all(z >= MAX_DAMPING_RATIO for z in facts.damping_ratios[: plan.linear_mode - 1])
    assert plan.linear_mode > 1 and facts.modes_hz[plan.linear_mode - 1] == pytest.approx(plan.linear_hz)
    assert f"elastic mode {plan.linear_mode}" in plan.name
    default, _ = plan_run(PRSADesign(), FRFRunSpec())
    assert [p.linear_mode for p in default][0] == 1 and default[0].name == "mode 1" and default[1].name == "mode 2"
