"""Stability verdicts at and near their thresholds, against independent references.

Hill's method (:mod:`mbs_models.steady_state.stability`) calls a periodic solution
stable iff ``max Re lambda < tolerance * Omega`` (default 1e-6; docs/harmonic_balance.md:
the tolerance keeps undamped exponents, Re = 0, and round-off from being flagged
unstable).  The references here do not use the Hill matrices:

* a damped linear oscillator: multipliers ``|mu| = exp(-zeta w0 T)``, T = 2 pi / Omega;
* an undamped one: multipliers on the unit circle, verdict *stable* (as documented),
  with a margin of many orders of magnitude below the threshold (round-off cannot flip it);
* a linear oscillator with a known growth rate sigma just below / above ``tol Omega``,
  and a branch whose verdict must flip exactly at ``Omega = sigma / tol`` (also with a
  non-default ``stability_tolerance``: the option must reach the verdict);
* the Duffing oscillator's branch: every point's verdict against the closed-form
  saddle criterion of the first-harmonic relation, ``d(A^2)/d(a^2) < 0`` on the middle branch;
* a Mathieu-type parametric resonance (a coordinate whose stiffness is modulated at
  2 Omega by a driven one): the Hill exponent against the monodromy matrix of the
  variational equation from ``solve_ivp``, both sortings;
* the other verdicts of the package: the time-domain check's
  :class:`comparisons.hbm.check.CheckPoint` verdict, its periods rule, the
  stable-response lookup, and the Hertz oscillator's mode label.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mbs_models.steady_state import (
    ContactSystem,
    CubicSpring,
    FourierBasis,
    floquet_exponents,
    frequency_response,
    hb_residual,
    solve_periodic,
)
from mbs_models.steady_state.examples import duffing_oscillator

TOL = 1e-6  # the documented default threshold (relative to Omega)


def _oscillator(mass: float, damping: float, stiffness: float) -> ContactSystem:
    """A linear 1-DOF oscillator (a zero cubic 'contact' so the law path is exercised)."""
    return ContactSystem([[mass]], [[damping]], [[stiffness]], [[1.0]], [0.0], [0.0], [1.0], [1.0],
                         CubicSpring([0.0], [0.0]))


def _floquet(system: ContactSystem, omega: float, harmonics: int = 5, sorting: str = "imaginary",
             tolerance: float = TOL, amplitude: float = 0.3):
    basis = FourierBasis.build(harmonics)
    solution = solve_periodic(system, omega, amplitude, harmonics)
    assert solution.converged
    ev = hb_residual(system, basis, solution.coefficients, omega, amplitude)
    return floquet_exponents(system, basis, ev, omega, sorting=sorting, tolerance=tolerance)


# -- linear references ------------------------------------------------------------------
@pytest.mark.parametrize("sorting", ["imaginary", "symmetry"])
@pytest.mark.parametrize("zeta", [0.001, 0.02, 0.3])
def test_damped_oscillator_multipliers_are_exp_minus_zeta_w0_t(sorting, zeta):
    m, w0, omega = 2.0, 3.0, 2.2
    system = _oscillator(m, 2.0 * zeta * w0 * m, m * w0**2)
    result = _floquet(system, omega, sorting=sorting)
    period = 2.0 * math.pi / omega
    assert np.abs(result.multipliers) == pytest.approx(np.full(2, math.exp(-zeta * w0 * period)), rel=1e-9)
    assert result.max_real == pytest.approx(-zeta * w0, rel=1e-9)
    assert result.stable
    # the imaginary parts: +-w_d modulo Omega
    wd = w0 * math.sqrt(1.0 - zeta**2)
    shifts = (np.sort(result.exponents.imag)[:, None] - np.array([-wd, wd])[None, :]) / omega
    assert np.min(np.abs(shifts - np.round(shifts)), axis=1).max() < 1e-8


@pytest.mark.parametrize("sorting", ["imaginary", "symmetry"])
@pytest.mark.parametrize("omega,harmonics", [(0.7, 3), (2.2, 5), (5.9, 9), (11.0, 15)])
def test_undamped_oscillator_is_on_the_unit_circle_and_stable_by_a_wide_margin(sorting, omega, harmonics):
    """Re lambda = 0 exactly: the documented verdict is *stable*; round-off must stay
    far below the threshold tol Omega (here: below 1e-4 of it)."""
    system = _oscillator(1.5, 0.0, 1.5 * 9.0)
    result = _floquet(system, omega, harmonics, sorting)
    assert np.abs(result.multipliers) == pytest.approx(np.ones(2), abs=1e-9)
    assert abs(result.max_real) < 1e-4 * TOL * omega
    assert result.stable


def test_undamped_two_dof_and_nonlinear_conservative_orbit_are_marginal_and_stable():
    """A conservative Duffing orbit (no damping, no forcing phase lag): a Floquet pair at
    +1 (the phase of the autonomous-like direction is neutral) -- on the circle, stable."""
    system = duffing_oscillator(1.0, 0.0, 0.1)
    result = _floquet(system, 0.6, harmonics=7, amplitude=0.05)
    assert np.abs(result.multipliers) == pytest.approx(np.ones(2), abs=1e-7)
    assert abs(result.max_real) < 1e-2 * TOL * 0.6
    assert result.stable


@pytest.mark.parametrize("factor,stable", [(0.99, True), (1.01, False), (0.5, True), (2.0, False)])
def test_growth_rate_at_the_threshold(factor, stable):
    """Negative damping c = -2 sigma m gives Re lambda = sigma exactly; sigma = factor tol Omega."""
    m, w0, omega = 1.0, 3.0, 2.0
    sigma = factor * TOL * omega
    result = _floquet(_oscillator(m, -2.0 * sigma * m, m * w0**2), omega)
    assert result.max_real == pytest.approx(sigma, rel=1e-4)
    assert result.stable is stable


@pytest.mark.parametrize("tolerance", [1e-6, 1e-3])
def test_branch_verdict_flips_exactly_where_sigma_equals_tol_omega(tolerance):
    """A growth rate sigma fixed, Omega swept: stable iff Omega > sigma / tol.  The
    located stability change must sit at Omega* = sigma / tol (the margin is linear in
    Omega), for the default and for a non-default ``stability_tolerance``."""
    m, w0 = 1.0, 3.0
    crossing = 2.0
    sigma = tolerance * crossing
    system = _oscillator(m, -2.0 * sigma * m, m * w0**2)
    branch = frequency_response(system, 0.05, (1.2, 2.6), harmonics=3, stability_tolerance=tolerance)
    assert branch.completed
    expected = branch.omega_rad_s > crossing
    assert np.array_equal(branch.stable, expected)
    assert branch.max_floquet_real == pytest.approx(np.full(branch.point_count, sigma), rel=1e-4)
    (change,) = branch.stability_changes
    assert change.omega_rad_s == pytest.approx(crossing, rel=1e-6)
    assert change.detail == "unstable -> stable"


def test_floquet_tolerance_argument_moves_the_verdict():
    """The same exponents, two thresholds: the verdict follows the argument (not a constant)."""
    m, w0, omega = 1.0, 3.0, 2.0
    sigma = 1e-4 * omega
    system = _oscillator(m, -2.0 * sigma * m, m * w0**2)
    assert _floquet(system, omega, tolerance=1e-3).stable
    assert not _floquet(system, omega, tolerance=1e-5).stable
    assert not _floquet(system, omega, tolerance=0.0).stable


# -- Duffing: the middle branch, closed form ----------------------------------------------------
W0, ZETA, GAMMA, FORCE = 1.0, 0.02, 0.1, 0.1


def _duffing_slope(omega: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
    """d(A^2)/d(a^2) of the first-harmonic relation at fixed Omega (closed form):
    A^2 = a^2 [(w0^2 - W^2 + 3/4 g a^2)^2 + (2 z w0 W)^2]; negative on the middle branch."""
    u = amplitude**2
    p = W0**2 - omega**2
    return (p + 0.75 * GAMMA * u) ** 2 + (2 * ZETA * W0 * omega) ** 2 + 1.5 * GAMMA * u * (p + 0.75 * GAMMA * u)


@pytest.fixture(scope="module")
def duffing_branch():
    return frequency_response(duffing_oscillator(W0, ZETA, GAMMA), FORCE, (0.8, 1.4), harmonics=1)


def test_duffing_verdicts_follow_the_closed_form_saddle_criterion(duffing_branch):
    branch = duffing_branch
    assert branch.completed and len(branch.folds) == 2
    slope = _duffing_slope(branch.omega_rad_s, branch.response_amplitude)
    clear = np.abs(slope) > 1e-3 * np.max(np.abs(slope))  # away from the folds themselves
    assert np.count_nonzero(~branch.stable[clear]) > 3  # the middle branch is sampled
    assert np.array_equal(branch.stable[clear], slope[clear] > 0.0)


def test_duffing_stability_changes_are_the_folds(duffing_branch):
    branch = duffing_branch
    assert len(branch.stability_changes) == 2
    fold_omegas = sorted(f.omega_rad_s for f in branch.folds)
    change_omegas = sorted(c.omega_rad_s for c in branch.stability_changes)
    assert change_omegas == pytest.approx(fold_omegas, rel=1e-12)
    assert all("at the fold" in c.detail for c in branch.stability_changes)
    # at the fold the closed-form slope vanishes
    for fold in branch.folds:
        s = _duffing_slope(np.array([fold.omega_rad_s]), np.array([fold.response_amplitude]))[0]
        scale = (2 * ZETA * W0 * fold.omega_rad_s) ** 2
        assert abs(s) < 0.05 * scale


# -- Mathieu-type parametric resonance -------------------------------------------------------
def _parametric_system(w1: float, zeta: float = 0.002, gamma: float = 0.05) -> ContactSystem:
    """q0 driven (w0 = 1), q1 with stiffness w1^2 + 6 g q0(t)^2 (two cubic contacts q0 +- q1)."""
    return ContactSystem(
        np.eye(2), np.diag([2 * zeta * 1.0, 2 * zeta * w1]), np.diag([1.0, w1**2]), [[1.0, 1.0], [1.0, -1.0]],
        [0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0], CubicSpring([0.0, 0.0], [gamma, gamma]),
    )


def _q1_monodromy_exponent(w1: float, zeta: float, gamma: float, q0: np.ndarray, omega: float, harmonics: int) -> float:
    """max Re of the q1 variational equation q1'' + 2 z w1 q1' + (w1^2 + 6 g q0(t)^2) q1 = 0."""
    orders = np.arange(1, harmonics + 1)

    def x0(t: float) -> float:
        return float(q0[0] + np.cos(orders * omega * t) @ q0[1::2] + np.sin(orders * omega * t) @ q0[2::2])

    def rhs(t, y):
        phi = y.reshape(2, 2)
        a = np.array([[0.0, 1.0], [-(w1**2 + 6 * gamma * x0(t) ** 2), -2 * zeta * w1]])
        return (a @ phi).ravel()

    period = 2 * math.pi / omega
    sol = solve_ivp(rhs, (0, period), np.eye(2).ravel(), rtol=1e-11, atol=1e-12, method="DOP853")
    multipliers = np.linalg.eigvals(sol.y[:, -1].reshape(2, 2))
    return float(np.max(np.log(np.abs(multipliers)) / period))


@pytest.mark.parametrize("sorting", ["imaginary", "symmetry"])
@pytest.mark.parametrize("w1,unstable", [(0.5, True), (0.55, True), (0.3, False), (0.7, False)])
def test_parametric_resonance_against_the_monodromy_matrix(sorting, w1, unstable):
    """Omega = 0.6: q0 ~ a cos(Omega t) (a = 0.86) modulates q1's stiffness at 2 Omega,
    w1^2 + 3 g a^2 (1 + cos 2 Omega t); with sqrt(w1^2 + 3 g a^2) near Omega (w1 = 0.5,
    0.55) q1 is inside the principal Mathieu tongue (unstable, |Im lambda| = Omega/2),
    far from it (w1 = 0.3, 0.7) outside: only the damping -zeta w1 remains."""
    zeta, gamma, omega, harmonics, force = 0.002, 0.05, 0.6, 8, 0.6
    system = _parametric_system(w1, zeta, gamma)
    basis = FourierBasis.build(harmonics)
    solution = solve_periodic(system, omega, force, harmonics)
    assert solution.converged
    q = solution.coefficients.reshape(basis.size, 2)
    assert np.max(np.abs(q[:, 1])) < 1e-12  # q1 = 0 on the periodic solution
    ev = hb_residual(system, basis, solution.coefficients, omega, force)
    result = floquet_exponents(system, basis, ev, omega, sorting=sorting)
    reference = _q1_monodromy_exponent(w1, zeta, gamma, q[:, 0], omega, harmonics)
    assert (reference > 1e-3) is unstable  # the reference itself is clearly on the expected side
    if not unstable:
        assert reference == pytest.approx(-zeta * w1, rel=1e-6)
    assert result.max_real == pytest.approx(reference, abs=1e-8)
    assert result.stable is (not unstable)


# -- the other verdicts of the package ------------------------------------------------------
def _check_point(**changes):
    from comparisons.hbm.check import CheckPoint

    values = dict(mode=1, label="swing", amplitude_n=1.0, frequency_hz=100.0, linear_hz=100.0, started_stable=True,
                  hb_amplitude_m=1.0e-6, stable_hb_amplitudes_m=(1.0e-6,), time_domain_amplitude_m=1.0e-6,
                  window_change=0.0, contact_lost=False, hb_open_fraction=0.0, completed=True, message="",
                  wall_s=0.0, tolerance=0.02, settle_tolerance=0.005)
    values.update(changes)
    return CheckPoint(**values)


def test_time_domain_check_verdicts_at_their_tolerances():
    hb = 1.0e-6
    # stable start: |moved| <= tolerance agrees (the boundary itself agrees), beyond it disagrees
    assert _check_point(time_domain_amplitude_m=hb * (1 + 0.0199)).verdict == "agrees"
    assert _check_point(time_domain_amplitude_m=hb * (1 - 0.0199)).verdict == "agrees"
    assert _check_point(time_domain_amplitude_m=hb * (1 + 0.0201)).verdict == "disagrees"
    assert _check_point(time_domain_amplitude_m=hb * (1 - 0.0201)).verdict == "disagrees"
    # settling: |window change| <= settle_tolerance
    assert _check_point(window_change=0.0049).verdict == "agrees"
    assert _check_point(window_change=-0.0049).verdict == "agrees"
    assert _check_point(window_change=0.0051).verdict == "not settled"
    assert _check_point(window_change=None).verdict == "not settled"
    # unstable start: it must leave (moved beyond tolerance, or off-channel growth > 10)
    unstable = dict(started_stable=False)
    assert _check_point(**unstable, time_domain_amplitude_m=hb * 1.0201).verdict == "left the unstable branch"
    assert _check_point(**unstable, time_domain_amplitude_m=hb * 0.9799).verdict == "left the unstable branch"
    assert _check_point(**unstable, time_domain_amplitude_m=hb * 1.0199).verdict == "disagrees"
    assert _check_point(**unstable, off_channel_growth=10.0).verdict == "disagrees"
    assert _check_point(**unstable, off_channel_growth=10.001).verdict == "left the unstable branch"
    assert _check_point(**unstable, decidable=False).verdict == "undecided"
    # failures
    assert _check_point(completed=False).verdict == "failed"
    assert _check_point(time_domain_amplitude_m=None).verdict == "failed"


def test_check_passes_only_with_the_allowed_verdicts():
    from comparisons.hbm.check import CheckSettings, HBMCheck

    good = (_check_point(), _check_point(started_stable=False, time_domain_amplitude_m=2e-6),
            _check_point(started_stable=False, decidable=False))
    assert HBMCheck(good, CheckSettings(), 0.0, 1).passed
    for bad in (_check_point(time_domain_amplitude_m=1.1e-6), _check_point(window_change=0.1),
                _check_point(started_stable=False), _check_point(completed=False)):
        assert not HBMCheck(good + (bad,), CheckSettings(), 0.0, 1).passed
    assert not HBMCheck((), CheckSettings(), 0.0, 1).passed


@pytest.mark.parametrize("rate", [0.0, -3.0, 0.5, 5.0, 50.0, 5000.0])
def test_unstable_periods_rule_closed_form(rate):
    """Periods for a seed to grow to half the response: ln(0.5 / seed) / sigma * f + 2 measure,
    within [30, max_unstable_periods]; no growth (sigma <= 0) runs the maximum."""
    from comparisons.hbm.check import CheckSettings

    settings = CheckSettings()
    f = 200.0
    got = settings.unstable_periods_for(rate, f)
    if rate <= 0.0:
        assert got == settings.max_unstable_periods
        return
    need = math.log(0.5 / settings.seed) / rate * f + 2 * settings.measure_periods
    assert got == pytest.approx(min(settings.max_unstable_periods, max(need, 30.0)))


def test_stable_response_lookup_skips_segments_touching_an_unstable_point():
    from comparisons.hbm.solve import HBMBranch

    class _B:  # the fields stable_response_at reads
        omega_rad_s = 2 * math.pi * np.array([1.0, 2.0, 3.0, 2.5, 2.0, 1.5, 2.0, 3.0])
        response_amplitude = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
        stable = np.array([True, True, True, False, False, True, True, True])

    hb = HBMBranch(1, "swing", 1.0, _B(), 0.0)  # type: ignore[arg-type]
    # at 2.25 Hz: the first rising segment (2 -> 3 Hz: 2.25) and the last one (2 -> 3 Hz: 7.25);
    # the unstable middle (3 -> 2.5 -> 2 Hz) and the segment from an unstable point are skipped
    assert hb.stable_response_at(2.25) == pytest.approx([2.25, 7.25])
    assert hb.stable_response_at(1.75) == pytest.approx([1.75, 6.5])


def test_hertz_oscillator_label_verdict_at_the_rigid_limit():
    """The one-mode label of the Exudyn oscillator: unstable at or below -limit,
    rigid-body inside (-limit, limit), oscillator at or above it."""
    from mbs_models.exudyn.linearize import _label

    class _Model:
        mesh = None

    limit = 0.5
    assert _label(_Model(), np.zeros(1), -0.5, np.eye(1), limit) == "unstable"
    assert _label(_Model(), np.zeros(1), -0.4999, np.eye(1), limit) == "rigid-body"
    assert _label(_Model(), np.zeros(1), 0.4999, np.eye(1), limit) == "rigid-body"
    assert _label(_Model(), np.zeros(1), 0.5, np.eye(1), limit) == "oscillator"


def test_static_equilibrium_verdict_of_the_linearisation():
    """``linear_modes``: a negative tangent eigenvalue is an unstable equilibrium, returned as
    omega = -sqrt(|lambda|) (closed form for a 2-DOF diagonal system: k/m = -4 and +9)."""
    from mbs_models.steady_state import linear_modes

    system = ContactSystem(np.diag([1.0, 2.0]), np.zeros((2, 2)), np.diag([-4.0, 18.0]), [[1.0, 0.0]], [0.0],
                           [0.0, 0.0], [1.0, 0.0], [1.0, 0.0], CubicSpring([0.0], [0.0]))
    omega, shapes = linear_modes(system)
    assert omega == pytest.approx([-2.0, 3.0], rel=1e-12)
    assert np.abs(shapes.T @ np.diag([1.0, 2.0]) @ shapes) == pytest.approx(np.eye(2), abs=1e-12)
