"""Fold curves in two parameters and the cusp, on the Duffing oscillator, against the closed form.

    x'' + 2 zeta w0 x' + w0^2 x + gamma x^3 = F cos(Omega t)

One-harmonic balance (x = a cos(Omega t) + b sin(Omega t), u = a^2 + b^2, sigma = w0^2 -
Omega^2, kappa = 3 gamma / 4, c = 2 zeta w0; Nayfeh & Mook 1979, sec. 4.1; Kovacic &
Brennan 2011, ch. 4):

    G(u, Omega) = u [(sigma + kappa u)^2 + c^2 Omega^2] - F^2 = 0.

The folds in Omega at fixed F are where dG/du = 0:

    3 kappa^2 u^2 + 4 kappa sigma u + sigma^2 + c^2 Omega^2 = 0,
    u_+- = (-2 sigma +- sqrt(sigma^2 - 3 c^2 Omega^2)) / (3 kappa),

and F_+-(Omega)^2 = u_+- [(sigma + kappa u_+-)^2 + c^2 Omega^2] is the fold locus.  The two
roots meet (the cusp) where sigma^2 = 3 c^2 Omega^2 (sigma < 0 for hardening):

    Omega_c = (sqrt(3) c + sqrt(3 c^2 + 4 w0^2)) / 2,   u_c = 2 sqrt(3) c Omega_c / (3 kappa),
    F_c^2 = 8 sqrt(3) c^3 Omega_c^3 / (9 kappa).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mbs_models.steady_state import frequency_response
from mbs_models.steady_state.examples import duffing_oscillator
from mbs_models.steady_state.tracking import ParameterFamily, amplitude_family, fold_curve

W0, ZETA, GAMMA = 1.0, 0.02, 0.1
BAND = (0.8, 2.0)


def cusp_closed_form(zeta=ZETA, w0=W0, gamma=GAMMA):
    """(F_c, Omega_c) of the one-harmonic balance (module docstring)."""
    c, kappa = 2.0 * zeta * w0, 0.75 * gamma
    omega = (math.sqrt(3.0) * c + math.sqrt(3.0 * c * c + 4.0 * w0 * w0)) / 2.0
    return math.sqrt(8.0 * math.sqrt(3.0) * c**3 * omega**3 / (9.0 * kappa)), omega


def fold_forces(omega, zeta=ZETA, w0=W0, gamma=GAMMA):
    """F_+-(Omega) of the closed-form fold locus (empty below the cusp frequency)."""
    c, kappa = 2.0 * zeta * w0, 0.75 * gamma
    sigma = w0**2 - omega**2
    disc = sigma**2 - 3.0 * c * c * omega**2
    if disc < 0.0:
        return []
    us = [(-2.0 * sigma + s * math.sqrt(disc)) / (3.0 * kappa) for s in (1.0, -1.0)]
    return [math.sqrt(u * ((sigma + kappa * u) ** 2 + c * c * omega**2)) for u in us if u > 0.0]


@pytest.fixture(scope="module")
def one_harmonic():
    f_c, _ = cusp_closed_form()
    return fold_curve(amplitude_family(duffing_oscillator(W0, ZETA, GAMMA)), BAND, (0.5 * f_c, 4.0 * f_c), harmonics=1)


def test_cusp_equals_the_closed_form(one_harmonic):
    """The cusp of the H = 1 fold curve: force and frequency within 1e-6 of the closed
    form (the brief asks 1 %; the one-harmonic balance is the closed form's own model)."""
    f_c, w_c = cusp_closed_form()
    cusp = one_harmonic.cusp
    assert cusp is not None and one_harmonic.completed
    assert cusp.parameter == pytest.approx(f_c, rel=1e-6)
    assert cusp.omega_rad_s == pytest.approx(w_c, rel=1e-6)
    # the cusp amplitude is sqrt(u_c)
    c, kappa = 2.0 * ZETA * W0, 0.75 * GAMMA
    assert cusp.response_amplitude == pytest.approx(math.sqrt(2.0 * math.sqrt(3.0) * c * w_c / (3.0 * kappa)), rel=1e-5)


def test_fold_curve_points_lie_on_the_closed_form_locus(one_harmonic):
    """Every tracked (F, Omega) is on the closed-form fold locus F_+(Omega) or F_-(Omega) within 1e-6,
    both folds are covered (the curve goes down one, through the cusp, up the other) and it
    ends at the top of the range."""
    pts = one_harmonic.points
    assert len(pts) >= 20
    errors = []
    for p in pts:
        forces = fold_forces(p.omega_rad_s)
        assert forces, f"no closed-form fold at {p.omega_rad_s}"
        errors.append(min(abs(f - p.parameter) / p.parameter for f in forces))
    assert max(errors) < 1e-6
    f_c, _ = cusp_closed_form()
    assert pts[0].parameter == pytest.approx(4.0 * f_c) and pts[-1].parameter == pytest.approx(4.0 * f_c)
    # at the top both closed-form folds are reached: the upper (jump-down) and the lower (jump-up) one
    top_low, top_high = sorted([pts[0].omega_rad_s, pts[-1].omega_rad_s])
    expected = sorted(brentq(lambda w, k=k: fold_forces(w)[k] - 4.0 * f_c, 1.036, 1.9) for k in (0, 1))
    assert top_low == pytest.approx(expected[0], rel=1e-5) and top_high == pytest.approx(expected[1], rel=1e-5)


def test_fold_curve_agrees_with_the_folds_of_a_branch(one_harmonic):
    """Second solver: a frequency-response branch at a force inside the range has its two
    folds (refined on the branch) where the fold curve crosses that force."""
    f_c, _ = cusp_closed_form()
    force = 2.0 * f_c
    branch = frequency_response(duffing_oscillator(W0, ZETA, GAMMA), force, BAND, harmonics=1, stability=False)
    assert len(branch.folds) == 2
    p = one_harmonic.parameter
    w = one_harmonic.omega_rad_s
    crossings = []
    for i in range(p.size - 1):
        if (p[i] - force) * (p[i + 1] - force) < 0.0:
            t = (force - p[i]) / (p[i + 1] - p[i])
            crossings.append(w[i] + t * (w[i + 1] - w[i]))
    assert len(crossings) == 2
    for fold, crossing in zip(sorted(f.omega_rad_s for f in branch.folds), sorted(crossings)):
        assert crossing == pytest.approx(fold, rel=2e-3)  # linear interpolation between curve points


def test_more_harmonics_move_the_cusp_little():
    """H = 3 (the third harmonic of the cubic term): the cusp force moves by less than 1 %
    from the one-harmonic closed form (measured -0.18 %, frequency -0.004 %)."""
    f_c, w_c = cusp_closed_form()
    curve = fold_curve(amplitude_family(duffing_oscillator(W0, ZETA, GAMMA)), BAND, (0.5 * f_c, 4.0 * f_c), harmonics=3)
    assert curve.cusp is not None
    assert curve.cusp.parameter == pytest.approx(f_c, rel=1e-2)
    assert curve.cusp.parameter != pytest.approx(f_c, rel=1e-5)  # the higher harmonics do move it
    assert curve.cusp.omega_rad_s == pytest.approx(w_c, rel=1e-3)


def test_a_parameter_inside_the_jacobian_started_from_the_low_end():
    """p = the damping ratio at a fixed force (J depends on p; the branch folds at the
    low end only, so the curve starts there and turns at the largest damping that is
    still bistable): the cusp damping solves F_c(zeta) = F of the closed form."""
    force = 0.05
    family = ParameterFamily("damping ratio", "", lambda z: duffing_oscillator(W0, z, GAMMA), lambda z: force)
    curve = fold_curve(family, BAND, (0.01, 0.05), harmonics=1)
    expected = brentq(lambda z: cusp_closed_form(zeta=z)[0] - force, 0.005, 0.1)
    assert curve.cusp is not None and curve.completed
    assert curve.cusp.parameter == pytest.approx(expected, rel=1e-6)
    assert curve.points[0].parameter == pytest.approx(0.01)


def test_no_fold_in_the_range_is_a_result():
    """A range entirely below the cusp: no fold at either end, no curve, no cusp, completed."""
    f_c, _ = cusp_closed_form()
    curve = fold_curve(amplitude_family(duffing_oscillator(W0, ZETA, GAMMA)), BAND, (0.2 * f_c, 0.8 * f_c), harmonics=1)
    assert curve.points == () and curve.cusp is None and curve.completed
    assert "no fold" in curve.message


def test_bad_range_is_refused():
    with pytest.raises(ValueError, match="parameter_range"):
        fold_curve(amplitude_family(duffing_oscillator()), BAND, (1.0, 0.5), harmonics=1)
    with pytest.raises(ValueError, match="band_rad_s"):
        fold_curve(amplitude_family(duffing_oscillator()), (2.0, 1.0), (0.1, 0.5), harmonics=1)


def test_points_are_finite(one_harmonic):
    assert np.all(np.isfinite(one_harmonic.parameter)) and np.all(np.isfinite(one_harmonic.omega_rad_s))
