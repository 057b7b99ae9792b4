"""The quasi-periodic analysis of comparisons/hbm/quasiperiodic.py on systems with known answers.

* the forced Van der Pol oscillator ``x'' - mu (1 - x^2) x' + x = F cos(Omega t)`` away
  from entrainment: its periodic response is unstable through a complex pair of Floquet
  multipliers (Neimark–Sacker type) and the motion settles on a torus with a second
  frequency near the self-excited one.  The prediction (the critical multiplier's angle)
  comes from an independent computation -- shooting with the monodromy matrix of the
  variational equations (scipy) -- and the self-excited amplitude from first-order
  averaging, ``r = 2 sqrt(1 - A^2 / 2)`` with the forced amplitude ``A`` (Nayfeh & Mook,
  Nonlinear Oscillations, 1979, sec. 7.4);
* closed forms for the folding of a Floquet exponent and the demodulated envelope of an
  amplitude-modulated sine.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from comparisons.hbm.quasiperiodic import (
    envelope,
    folded_frequency,
    growth_phase,
    is_complex_exponent,
    sliding_first_harmonic,
    spectral_peak_rad_s,
)

MU, FORCE, OMEGA = 0.05, 0.5, 1.6


def _van_der_pol(t, state):
    x, v = state[:2]
    out = [v, MU * (1.0 - x * x) * v - x + FORCE * math.cos(OMEGA * t)]
    if state.size > 2:  # the variational equations, Phi' = J Phi
        phi = state[2:].reshape(2, 2)
        jac = np.array([[0.0, 1.0], [-1.0 - 2.0 * MU * x * v, MU * (1.0 - x * x)]])
        out += list((jac @ phi).ravel())
    return np.asarray(out)


def _periodic_solution() -> tuple[np.ndarray, np.ndarray]:
    """(initial state, monodromy matrix) of the forced periodic solution, by shooting."""
    period = 2.0 * math.pi / OMEGA

    def flow(x0, variational=False):
        y0 = np.concatenate([x0, np.eye(2).ravel()]) if variational else np.asarray(x0)
        sol = solve_ivp(_van_der_pol, (0.0, period), y0, rtol=1e-11, atol=1e-12)
        return sol.y[:, -1]

    guess = np.array([FORCE / (1.0 - OMEGA**2), 0.0])
    x0 = fsolve(lambda x: flow(x) - x, guess, xtol=1e-12)
    end = flow(x0, variational=True)
    assert np.allclose(end[:2], x0, atol=1e-9)
    return x0, end[2:].reshape(2, 2)


@pytest.fixture(scope="module")
def torus():
    x0, monodromy = _periodic_solution()
    multipliers = np.linalg.eigvals(monodromy)
    period = 2.0 * math.pi / OMEGA
    sample = period / 32.0
    t_end = 500.0 * period
    sol = solve_ivp(_van_der_pol, (0.0, t_end), x0 + np.array([1e-2, 0.0]), rtol=1e-8, atol=1e-10,
                    t_eval=np.arange(0.0, t_end, sample), method="DOP853")
    return x0, multipliers, sol.t, sol.y[0]


def test_folded_frequency_closed_forms():
    """|Im| mod Omega folded into [0, Omega / 2]; the angle of exp(lambda T) in [0, pi] / T."""
    omega = 2.0 * math.pi * 722.75
    for im_hz in (247.4, -247.4, 722.75 - 247.4, 722.75 + 247.4, 2 * 722.75 - 247.4, 3 * 722.75 + 247.4):
        assert folded_frequency(2 * math.pi * im_hz, omega) / (2 * math.pi) == pytest.approx(247.4, rel=1e-12)
        angle = abs(np.angle(np.exp(1j * 2 * math.pi * im_hz / 722.75)))
        assert folded_frequency(2 * math.pi * im_hz, omega) == pytest.approx(angle * 722.75, rel=1e-9)
    assert is_complex_exponent(complex(30.0, 2 * math.pi * 247.4), omega)
    assert not is_complex_exponent(complex(30.0, 0.0), omega)
    assert not is_complex_exponent(complex(30.0, omega / 2), omega)  # period doubling: a real multiplier -1
    assert not is_complex_exponent(complex(30.0, omega), omega)  # a shifted copy of a real exponent


def test_sliding_first_harmonic_of_an_amplitude_modulated_sine():
    """y = (A + a cos(nu t)) cos(w t), nu << w: the demodulated amplitude's min and max are
    A -+ a (up to the leakage of the slow modulation, O((nu / w)^2))."""
    f, nu = 700.0, 2 * math.pi * 7.0
    t = np.arange(0.0, 0.5, 1.0 / (32 * f))
    y = (40e-6 + 3e-6 * np.cos(nu * t)) * np.cos(2 * math.pi * f * t) + 1e-6
    _, amplitude = sliding_first_harmonic(t, y, f)
    assert amplitude.min() == pytest.approx(37e-6, rel=2e-3)
    assert amplitude.max() == pytest.approx(43e-6, rel=2e-3)


def test_van_der_pol_periodic_solution_is_neimark_sacker_unstable(torus):
    """The shooting monodromy matrix has a complex pair outside the unit circle; the
    averaged growth rate (mu / 2)(1 - A^2 / 2) is close to its log modulus / T."""
    x0, multipliers, _, _ = torus
    period = 2.0 * math.pi / OMEGA
    exponent = np.log(multipliers[0]) / period
    assert abs(multipliers[0]) > 1.0 and abs(multipliers[0].imag) > 0.1
    assert is_complex_exponent(exponent, OMEGA)
    forced = FORCE / (OMEGA**2 - 1.0)
    assert exponent.real == pytest.approx(0.5 * MU * (1.0 - 0.5 * forced**2), rel=0.05)


def test_van_der_pol_torus_second_frequency_and_envelope(torus):
    """On the torus: the second frequency, from the spectrum folded into [0, Omega / 2],
    within 2 % of the critical multiplier's angle / T; the self-excited amplitude within
    3 % of averaging's 2 sqrt(1 - A^2 / 2); the envelope stationary over two windows; the
    growth phase's rate and frequency those of the critical exponent."""
    _, multipliers, t, x = torus
    period = 2.0 * math.pi / OMEGA
    critical = multipliers[int(np.argmax(np.abs(multipliers)))]
    predicted = folded_frequency(np.angle(critical) / period, OMEGA)
    settled = t > t[-1] - 200.0 * period
    peak = spectral_peak_rad_s(t[settled], x[settled], band_rad_s=(0.1, 0.9 * OMEGA))
    measured = folded_frequency(peak, OMEGA)
    assert measured == pytest.approx(predicted, rel=0.02)
    assert peak == pytest.approx(1.0, rel=0.01)  # the self-excited frequency itself, not its fold
    # the free component: x minus its forced first harmonic at Omega
    w = t[settled]
    basis = np.stack([np.cos(OMEGA * w), np.sin(OMEGA * w)], axis=1)
    coefficients, *_ = np.linalg.lstsq(basis, x[settled], rcond=None)
    forced = math.hypot(*coefficients)
    free = x[settled] - basis @ coefficients
    assert forced == pytest.approx(FORCE / (OMEGA**2 - 1.0), rel=0.02)
    r_averaging = 2.0 * math.sqrt(1.0 - 0.5 * forced**2)
    end = t[-1]
    last = envelope(w, free, free, OMEGA / (2 * math.pi), end - 100 * period, end)
    before = envelope(w, free, free, OMEGA / (2 * math.pi), end - 200 * period, end - 100 * period)
    assert last.lateral_rms_m * math.sqrt(2.0) == pytest.approx(r_averaging, rel=0.03)
    assert last.lateral_max_m == pytest.approx(r_averaging, rel=0.03)
    assert last.change_from(before) < 0.02
    # the growth phase of the departure from the periodic solution: the critical exponent
    # itself (rate and angle)
    x0, _, _, _ = torus
    one = solve_ivp(_van_der_pol, (0.0, period), x0, rtol=1e-10, atol=1e-12, dense_output=True)
    departure = x - one.sol(np.mod(t, period))[0]
    growth = growth_phase(t, departure, OMEGA / (2 * math.pi), last.lateral_rms_m)
    assert growth is not None and (growth.stop_s - growth.start_s) > 10 * period
    exponent = np.log(critical) / period
    assert growth.growth_rate_per_s == pytest.approx(exponent.real, rel=0.05)
    assert folded_frequency(growth.peak_rad_s, OMEGA) == pytest.approx(predicted, rel=0.02)
    # and a start that has not yet grown is not stationary
    early = envelope(t, x, x, OMEGA / (2 * math.pi), 0.0, 30 * period)
    later = envelope(t, x, x, OMEGA / (2 * math.pi), 30 * period, 60 * period)
    assert later.change_from(early) > 0.1


def test_neimark_sacker_points_and_their_choice():
    """Unstable through a complex pair only: a saddle (a real exponent > 0 beside the pair),
    a period doubling (Im = Omega / 2) and stable points are left out; the choice keeps the
    interior points with the largest growth, in frequency order."""
    from types import SimpleNamespace

    from comparisons.hbm.quasiperiodic import choose_points, neimark_sacker_points, predicted_second_frequency_hz

    f = np.array([700.0, 710.0, 716.0, 720.0, 724.0, 728.0, 733.0, 740.0])
    omega = 2 * np.pi * f
    pair = lambda re, hz: [complex(re, 2 * np.pi * hz), complex(re, -2 * np.pi * hz)]  # noqa: E731
    exponents = np.array([
        pair(-5.0, 247.0) + [-1.0, -2.0],                      # stable
        pair(20.0, 247.0) + [40.0, -2.0],                      # saddle with a complex pair too
        pair(70.0, 249.0) + [-1.0, -2.0],                      # NS (an end of the run)
        pair(60.0, 720.0 - 248.0) + [-1.0, -2.0],              # NS, a shifted copy: folds to 248
        pair(50.0, 247.0) + [-1.0, -2.0],                      # NS
        pair(30.0, 244.0) + [-1.0, -2.0],                      # NS
        pair(7.0, 237.0) + [-1.0, -2.0],                       # NS (the other end)
        [complex(15.0, np.pi * 740.0), complex(15.0, -np.pi * 740.0), -1.0, -2.0],  # period doubling
    ])
    real = exponents.real.max(axis=1)
    branch = SimpleNamespace(frequency_hz=f, branch=SimpleNamespace(
        omega_rad_s=omega, floquet_exponents=exponents, stable=real < 0.0, max_floquet_real=real))
    assert neimark_sacker_points(branch) == [2, 3, 4, 5, 6]
    assert choose_points(branch, 2) == [3, 4]
    assert choose_points(branch, 5) == [3, 4, 5]
    assert choose_points(branch, 2, interior=False) == [2, 3]
    assert predicted_second_frequency_hz(branch, 3) == pytest.approx(248.0, rel=1e-12)


def test_report_section_shows_every_point(tmp_path):
    """The report's table has one row per computed point with its envelope and second
    frequencies, the figure and the JSON are written and listed."""
    from types import SimpleNamespace

    from comparisons.hbm.quasiperiodic import Envelope, GrowthPhase, QuasiPeriodicPoint, QuasiPeriodicResult, QuasiPeriodicSettings
    from comparisons.report.quasiperiodic_sections import quasiperiodic_section
    from comparisons.report.sections import Files

    def point(f, lateral_um):
        return QuasiPeriodicPoint(
            mode=2, label="axial", amplitude_n=300.0, frequency_hz=f, hb_amplitude_m=41e-6, growth_rate_per_s=50.0,
            predicted_second_hz=247.4, envelope=Envelope(33e-6, 36.8e-6, lateral_um * 1e-6, 2 * lateral_um * 1e-6),
            window_change=0.01, torus_second_hz=229.3, lateral_peak_hz=493.4, partner_peak_hz=952.1,
            growth=GrowthPhase(0.05, 0.15, 34.0, 2 * math.pi * 475.3), periods=200, completed=True, message="completed",
            wall_s=1.0, tolerance=0.03)

    result = QuasiPeriodicResult((point(719.93, 8.1), point(722.75, 8.9)), ((2, 300.0, 716.7, 733.8),),
                                 QuasiPeriodicSettings(), 2.0)
    f = np.linspace(700.0, 750.0, 11)
    hb = SimpleNamespace(amplitude_n=300.0, frequency_hz=f, response_amplitude_m=40e-6 * np.ones_like(f),
                         branch=SimpleNamespace(stable=(f < 716.0) | (f > 734.0)))
    data = SimpleNamespace(quasiperiodic=result, hbm=SimpleNamespace(branches_of=lambda mode: [hb]))
    files = Files(tmp_path)
    text = quasiperiodic_section(data, files)
    assert "| 719.93 |" in text and "| 722.75 |" in text and "8.9" in text and "247.40" in text and "229.30" in text
    assert (tmp_path / "quasiperiodic.png").stat().st_size > 0
    assert (tmp_path / "quasiperiodic.json").stat().st_size > 0
    assert [name for name, _ in files.figures] == ["quasiperiodic.png"]
