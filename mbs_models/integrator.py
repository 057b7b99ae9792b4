"""The time integrator's own error: the frequency error of Exudyn's generalized-alpha scheme.

Pure numpy (no Exudyn): the scheme's amplification matrix for ``x'' + omega^2 x = 0``
gives the numerical frequency of an undamped oscillator at ``omega h``; the time-domain
runs use it to correct identified natural frequencies for the integrator's period
error (:func:`period_corrected_frequency_hz`).
"""

from __future__ import annotations

import math

import numpy as np


def generalized_alpha_frequency_error(omega_h: float, spectral_radius: float = 0.9) -> float:
    """Relative frequency error ``omega_numerical / omega - 1`` of Exudyn's
    generalized-alpha scheme (Arnold & Bruls 2007: alpha_m = (2 rho - 1) / (rho + 1),
    alpha_f = rho / (rho + 1), gamma = 1/2 + alpha_f - alpha_m,
    beta = (gamma + 1/2)^2 / 4) for ``x'' + omega^2 x = 0``: the phase of the
    principal eigenvalue of the amplification matrix per step.  For rho = 1
    (trapezoidal rule) it is ``(2 / (omega h)) atan(omega h / 2) - 1 ~ -(omega h)^2 / 12``."""
    rho, h = spectral_radius, omega_h
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma = 0.5 + af - am
    beta = 0.25 * (gamma + 0.5) ** 2
    # unknowns at n+1: q, v, a (algorithmic acceleration), qdd (true acceleration); omega = 1
    lhs = np.array([[1, 0, -h * h * beta, 0], [0, 1, -h * gamma, 0], [0, 0, 1 - am, -(1 - af)], [1, 0, 0, 1]], float)
    rhs = np.array([[1, h, h * h * (0.5 - beta), 0], [0, 1, h * (1 - gamma), 0], [0, 0, -am, af], [0, 0, 0, 0]], float)
    values = np.linalg.eigvals(np.linalg.solve(lhs, rhs))
    values = values[np.abs(values.imag) > 1e-14]
    principal = values[np.argmax(np.abs(values))]
    return float(abs(np.angle(principal)) / h - 1.0)


def period_corrected_frequency_hz(observed_hz: float, time_step_s: float, spectral_radius: float = 0.9) -> float:
    """The natural frequency whose numerical image at step h is ``observed_hz``.

    The scheme reproduces a mode of frequency f at ``f (1 + e(2 pi f h))``; solving
    ``f (1 + e(2 pi f h)) = f_obs`` by fixed-point iteration (e is small and smooth).
    """
    f = float(observed_hz)
    for _ in range(8):
        f = observed_hz / (1.0 + generalized_alpha_frequency_error(2.0 * math.pi * f * time_step_s, spectral_radius))
    return f
