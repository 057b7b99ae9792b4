"""Envelopes, backbones and jumps on a Duffing oscillator with a known backbone."""

import math

import numpy as np
import pytest

from comparisons.frf.excitation import SweptSine, sweep_rate_limit_hz_per_s
from comparisons.frf.nonlinear import backbone_points, detect_jump, fit_backbone, sweep_envelope

F0_HZ = 50.0
ZETA = 0.01
ALPHA3 = -0.1  # softening cubic term: x'' + 2 zeta w x' + w^2 (x + alpha3 x^3) = f(t)


def duffing_record(amplitude, direction, fs=2000.0):
    """Fixed-step RK4 (h = 1/fs, error ~ (w h)^4 / 120, below 1e-7 here) of the Duffing oscillator."""
    w0 = 2 * math.pi * F0_HZ
    rate = 0.5 * sweep_rate_limit_hz_per_s(F0_HZ, ZETA)
    band = (44.0, 55.0) if direction == "up" else (55.0, 44.0)
    sweep = SweptSine(band[0], band[1], abs(band[1] - band[0]) / rate, amplitude, tail_s=0.0)
    t = np.arange(0.0, sweep.total_duration_s, 1 / fs)
    h = 1 / fs
    t_half = t + 0.5 * h
    force = sweep.force_n(t)
    force_half = sweep.force_n(t_half)
    force_next = np.append(force[1:], 0.0)
    c1, k = 2 * ZETA * w0, w0**2

    def acc(x, v, f):
        return f - c1 * v - k * (x + ALPHA3 * x**3)

    x, v = 0.0, 0.0
    out = np.empty(t.size)
    for i in range(t.size):
        out[i] = x
        f0, fh, f1 = force[i], force_half[i], force_next[i]
        k1x, k1v = v, acc(x, v, f0)
        k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v, fh)
        k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v, fh)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v, f1)
        x += h * (k1x + 2 * k2x + 2 * k3x + k4x) / 6
        v += h * (k1v + 2 * k2v + 2 * k3v + k4v) / 6
    return sweep, t, force, out


def test_linear_envelope_peak_matches_resonance():
    sweep, t, f, x = duffing_record(1e-3, "up")  # tiny amplitude: linear
    env = sweep_envelope(t, f, x, sweep)
    peak_f, peak_a = env.peak()
    w0 = 2 * math.pi * F0_HZ
    assert peak_f == pytest.approx(F0_HZ * math.sqrt(1 - 2 * ZETA**2), rel=3e-3)
    assert peak_a == pytest.approx(1e-3 / (2 * ZETA * w0**2), rel=0.02)
    assert env.force_amplitude_n == pytest.approx(np.full(env.force_amplitude_n.size, 1e-3), rel=1e-3)


def test_backbone_and_jump():
    """Harmonic balance: f/f0 = 1 + 3 alpha3 A^2 / 8, i.e. c = -3 alpha3 / 8 with A_ref = 1."""
    w0 = 2 * math.pi * F0_HZ
    envelopes = []
    reports = []
    for level in (0.5, 2.0, 3.5):  # forcing in units of w0^2 * (unit amplitude)
        force = level * 2 * ZETA * w0**2 * 0.5
        pair = {}
        for direction in ("up", "down"):
            sweep, t, f, x = duffing_record(force, direction)
            pair[direction] = sweep_envelope(t, f, x, sweep)
            envelopes.append((force, pair[direction]))
        reports.append(detect_jump(pair["up"], pair["down"]))
    points = [p for p in backbone_points(envelopes) if p.direction == "down"]
    c = fit_backbone([p.frequency_hz for p in points], [p.amplitude for p in points], F0_HZ, 1.0)
    assert c == pytest.approx(-3 * ALPHA3 / 8, rel=0.1)
    assert not reports[0].detected
    assert reports[-1].detected
