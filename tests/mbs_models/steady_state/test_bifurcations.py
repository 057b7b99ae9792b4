"""Bifurcations located on branches, Hill exponents returned once, stable peaks and contact-open intervals.

Independent references: the Duffing oscillator's folds (a real multiplier +1 at the
turning point, the middle branch a saddle); the forced Van der Pol oscillator's
Neimark-Sacker points at the response amplitude sqrt(2) (first-order averaging: the
trace of the slow flow's Jacobian, mu (1 - r^2 / 2), vanishes; Guckenheimer & Holmes
1983, sec. 2.1) and the monodromy matrix of the variational equation integrated by
``solve_ivp`` (its multipliers' modulus crosses 1 where the HB locates the point, and its
angle gives the second frequency); linear systems for the exponents; a Helmholtz-Duffing
oscillator near its 1/2-subharmonic resonance (period doubling) and a symmetric two-mode
system whose antisymmetric coordinate is driven parametrically (branch points), both
against the root of det(I +- M) of a shooting monodromy matrix M from ``solve_ivp``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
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
from mbs_models.steady_state.bifurcations import Bifurcation, exponent_class, mode_shares
from mbs_models.steady_state.branch import contact_open_intervals, stable_peak
from mbs_models.steady_state.examples import duffing_oscillator
from mbs_models.steady_state.stability import fold_into_strip, select_once


# -- Hill's exponents, each once ----------------------------------------------------------------

def test_a_mode_above_the_harmonics_is_not_replaced_by_copies():
    """Modes at 1 and 10 rad/s, Omega = 1.3, H = 3: the 10 rad/s mode has no copy within
    |Im| <= Omega/2 (the nearest is 10 - 3 Omega = 6.1).  The old pick (the 4 smallest
    |Im|) returned the slow mode's exponents twice and not the fast one; now each linear
    eigenvalue's real part appears once (exponents = the linear eigenvalues, modulo i Omega)."""
    mass, stiffness = np.eye(2), np.diag([1.0, 100.0])
    damping = np.diag([0.02, 0.6])
    system = ContactSystem(mass, damping, stiffness, [[1.0, 0.0]], [0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0],
                           CubicSpring([0.0], [0.0]))
    basis = FourierBasis.build(3)
    omega = 1.3
    ev = hb_residual(system, basis, np.zeros(basis.size * 2), omega, 0.1)
    result = floquet_exponents(system, basis, ev, omega)
    assert sorted(np.round(result.exponents.real, 9)) == [-0.3, -0.3, -0.01, -0.01]
    lam = scipy.linalg.eigvals(np.block([[np.zeros((2, 2)), np.eye(2)], [-stiffness, -damping]]))
    for e in lam:
        d = result.exponents - e
        assert np.min(np.abs(d - 1j * omega * np.round(d.imag / omega))) < 1e-9
    # the naive pick of the 4 smallest |Im| (the former selection) misses the fast mode
    from mbs_models.steady_state.stability import _companion, hill_matrices

    d0, d1, _ = hill_matrices(system, basis, ev, omega)
    spectrum = scipy.linalg.eigvals(_companion(d0, d1, mass, basis.size))
    naive = spectrum[np.lexsort((-spectrum.real, np.abs(spectrum.imag)))[:4]]
    assert not np.any(np.isclose(naive.real, -0.3))
    order = np.lexsort((-spectrum.real, np.abs(spectrum.imag)))
    once = spectrum[select_once(spectrum, order, 4, omega)]
    assert sorted(np.round(once.real, 9)) == [-0.3, -0.3, -0.01, -0.01]


def _oscillators(pairs: int, damping: float, coupling: float = 0.0) -> tuple[ContactSystem, np.ndarray]:
    """``pairs`` of equal oscillators (a doubled exponent each pair, like the screw's x/y modes)."""
    r = 2 * pairs
    k = np.diag(np.repeat(np.arange(1, pairs + 1) ** 2 * 2.0, 2))
    c = damping * k + 0.02 * np.eye(r)
    g = np.zeros((1, r))
    g[0, 0] = 1.0
    system = ContactSystem(np.eye(r), c, k, g, [0.0], np.zeros(r), g[0], g[0], CubicSpring([coupling], [0.0]))
    kt = k.copy()
    kt[0, 0] += coupling
    a = np.block([[np.zeros((r, r)), np.eye(r)], [-kt, -c]])
    return system, scipy.linalg.eigvals(a)


@pytest.mark.parametrize("omega", [0.9, 1.7, 2.83, 4.0])
def test_linear_exponents_each_once_including_a_doubled_pair(omega):
    """Uncoupled equal pairs: every linear eigenvalue is a doubled exponent.  Hill's
    selection returns each family once and a doubled one twice (not taken for a copy),
    modulo i Omega, with |Im| <= Omega / 2."""
    system, expected = _oscillators(2, 0.01, coupling=0.3)
    basis = FourierBasis.build(6)
    ev = hb_residual(system, basis, np.zeros(basis.size * system.coordinate_count), omega, 0.1)
    result = floquet_exponents(system, basis, ev, omega)
    got = np.sort_complex(fold_into_strip(result.exponents, omega))
    want = np.sort_complex(fold_into_strip(expected, omega))
    assert got.size == want.size == 8
    # each expected exponent matched by one returned exponent (modulo i Omega)
    used = np.zeros(got.size, dtype=bool)
    for lam in want:
        d = got - lam
        d = np.abs(d - 1j * omega * np.round(d.imag / omega))
        d[used] = np.inf
        k = int(np.argmin(d))
        assert d[k] < 1e-8
        used[k] = True
    assert np.all(np.abs(result.exponents.imag) <= omega / 2 + 1e-9)


# -- the classes ---------------------------------------------------------------------------------

def test_exponent_classes():
    omega = 2.0
    lam = np.array([-0.1, -0.1 + 1.0j, -0.1 - 1.0j, -0.1 + 0.3j, -0.1 + 2.0j, -0.1 + 3.0j])
    assert list(exponent_class(lam, omega)) == ["real", "half", "half", "complex", "real", "half"]


def test_mode_shares_add_equal_names():
    v = np.array([[0.0, 3.0, 4.0], [0.0, 0.0, 0.0]])
    assert mode_shares(v, ["axial", "lateral", "lateral"]) == (("lateral", 1.0), ("axial", 0.0))
    b = Bifurcation("neimark-sacker", 1.0, 1.0, 0.0, 0, (0.0 + 0.25j, 0.0 - 0.25j), "gains", "on the branch",
                    (("lateral 591.8 Hz", 0.56), ("bending (2 nodes) 965.5 Hz", 0.43), ("axial", 0.01)))
    assert b.critical_motion == "lateral 591.8 Hz (56 %) + bending (2 nodes) 965.5 Hz (43 %)"
    assert b.secondary_frequency_hz == pytest.approx(0.25 / (2 * math.pi))
    assert [abs(m) for m in b.multipliers] == pytest.approx([1.0, 1.0])
    d = b.to_dict()
    assert {"type", "frequency_hz", "multipliers", "critical_motion", "secondary_frequency_hz"} <= set(d)


# -- Duffing: folds ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def duffing_branch():
    system = duffing_oscillator(1.0, 0.02, 0.1)
    return frequency_response(system, 0.08, (0.8, 1.6), 5)


def test_duffing_folds_are_folds_with_a_multiplier_one(duffing_branch):
    """Two folds (the turning points), each a real multiplier +1; the middle branch between
    them has one real unstable exponent (a saddle) and no other bifurcation appears."""
    br = duffing_branch
    assert br.completed and len(br.folds) == 2
    types = [b.type for b in br.bifurcations]
    assert types == ["fold", "fold"]
    for b, f in zip(br.bifurcations, br.folds):
        assert b.omega_rad_s == f.omega_rad_s and b.located == "turning point"
        (mu,) = b.multipliers
        assert abs(mu - 1.0) < 1e-6
        assert b.critical_motion == "coordinate 0 (100 %)"
    assert [b.direction for b in br.bifurcations] == ["gains", "loses"]
    middle = (br.arclength > br.bifurcations[0].arclength) & (br.arclength < br.bifurcations[1].arclength)
    assert np.any(middle) and not np.any(br.stable[middle])
    for lam, w in zip(br.floquet_exponents[middle], br.omega_rad_s[middle]):
        unstable = lam[lam.real > 1e-6 * w]
        assert unstable.size == 1 and exponent_class(unstable, w)[0] == "real"


def test_duffing_stable_peak_precedes_the_upper_fold(duffing_branch):
    """Hardening: the largest response (dA/ds = 0, located on the branch) lies on the stable
    upper branch just before the fold (dOmega/ds = 0); it is the stable peak, and every
    unstable response (the middle branch after the fold) is smaller."""
    br = duffing_branch
    upper = br.bifurcations[0]
    assert br.peak is not None and br.unstable_peak is not None
    assert br.peak.detail == "stable, located on the branch"
    assert br.peak.arclength < upper.arclength and br.peak.response_amplitude > upper.response_amplitude
    assert br.peak.response_amplitude > br.unstable_peak.response_amplitude
    assert br.peak.response_amplitude >= np.max(br.response_amplitude[br.stable]) - 1e-12


# -- forced Van der Pol: Neimark-Sacker ------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class VanDerPolDamping:
    """The nonlinear part of ``x'' + mu (x^2 - 1) x' + x = A cos(Omega t)``: ``F = mu x^2 x'``
    (the ``-mu x'`` sits in the damping matrix)."""

    mu: float

    def evaluate(self, delta, rate):
        x, v = np.asarray(delta, dtype=float), np.asarray(rate, dtype=float)
        return self.mu * x**2 * v, 2.0 * self.mu * x * v, self.mu * x**2


MU, FORCE = 0.1, 0.3


def _van_der_pol() -> ContactSystem:
    return ContactSystem([[1.0]], [[-MU]], [[1.0]], [[1.0]], [0.0], [0.0], [1.0], [1.0], VanDerPolDamping(MU))


@pytest.fixture(scope="module")
def van_der_pol_branch():
    return frequency_response(_van_der_pol(), FORCE, (0.6, 1.6), 7)


def _monodromy(omega: float, q: np.ndarray, harmonics: int) -> np.ndarray:
    """Monodromy matrix of the variational equation along the orbit started at the HB state (solve_ivp)."""
    qm = q.reshape(2 * harmonics + 1)
    h = np.arange(1, harmonics + 1)
    x0 = qm[0] + qm[1::2].sum()
    v0 = float(np.sum(h * omega * qm[2::2]))

    def rhs(t, y):
        x, v = y[0], y[1]
        phi = y[2:].reshape(2, 2)
        a = np.array([[0.0, 1.0], [-2 * MU * x * v - 1.0, MU * (1 - x**2)]])
        return np.concatenate([[v, FORCE * math.cos(omega * t) + MU * (1 - x**2) * v - x], (a @ phi).ravel()])

    sol = solve_ivp(rhs, (0.0, 2 * math.pi / omega), np.concatenate([[x0, v0], np.eye(2).ravel()]),
                    rtol=1e-11, atol=1e-12, method="DOP853")
    return sol.y[2:, -1].reshape(2, 2)


def test_van_der_pol_neimark_sacker_points(van_der_pol_branch):
    """Two Neimark-Sacker points bound the locked (stable) response: at amplitude sqrt(2)
    (averaging, within 0.5 %), |mu| = 1 there; time integration of the variational
    equation (independent of Hill) gives |mu| < 1 just inside and > 1 just outside, its
    zero crossing within 0.2 % of the located frequency, and its angle the second
    frequency within 2 %."""
    br = van_der_pol_branch
    ns = [b for b in br.bifurcations if b.type == "neimark-sacker"]
    assert len(ns) == 2 and [b.direction for b in ns] == ["loses", "gains"]
    assert not [b for b in br.bifurcations if b.type != "neimark-sacker"]
    harmonics = br.harmonics
    for b in ns:
        assert b.located == "on the branch"
        assert b.response_amplitude == pytest.approx(math.sqrt(2.0), rel=5e-3)
        assert [abs(m) for m in b.multipliers] == pytest.approx([1.0, 1.0], abs=1e-4)
        inside = 1.0 if b.direction == "loses" else -1.0  # the stable side, in Omega
        moduli, angles = {}, {}
        for side, factor in (("in", inside), ("out", -inside)):
            w = b.omega_rad_s * (1.0 + 0.004 * factor)
            i = int(np.argmin(np.abs(br.omega_rad_s - w) + 1e3 * (np.abs(br.response_amplitude - b.response_amplitude)
                                                                > 0.3)))
            sol = solve_periodic(_van_der_pol(), w, FORCE, harmonics, guess=br.coefficients[i])
            assert sol.converged
            mu = np.linalg.eigvals(_monodromy(w, sol.coefficients, harmonics))
            moduli[side] = (w, float(np.max(np.abs(mu))))
            angles[side] = float(np.max(np.abs(np.angle(mu))))
        assert moduli["in"][1] < 1.0 < moduli["out"][1]
        (w0, m0), (w1, m1) = moduli["in"], moduli["out"]
        crossing = w0 + (1.0 - m0) * (w1 - w0) / (m1 - m0)
        assert crossing == pytest.approx(b.omega_rad_s, rel=2e-3)
        f2_mono = 0.5 * (angles["in"] + angles["out"]) * b.omega_rad_s / (4 * math.pi**2)
        assert b.secondary_frequency_hz == pytest.approx(f2_mono, rel=2e-2)


def test_van_der_pol_stable_peak_lies_between_the_neimark_sacker_points(van_der_pol_branch):
    br = van_der_pol_branch
    lo, hi = sorted(b.omega_rad_s for b in br.bifurcations)
    assert br.peak is not None and lo <= br.peak.omega_rad_s <= hi
    assert br.unstable_peak is not None
    stable_max = float(np.max(br.response_amplitude[br.stable]))
    assert br.peak.response_amplitude >= stable_max - 1e-12


# -- peaks and intervals on synthetic branches ------------------------------------------------------

def test_stable_peak_takes_the_boundary_not_the_unstable_maximum():
    s = np.arange(5.0)
    omega = 10.0 + s
    amp = np.array([1.0, 2.0, 5.0, 3.0, 1.0])
    stable = np.array([True, True, False, True, True])
    boundary = Bifurcation("neimark-sacker", 12.6, 4.0, 2.6, 2, (), "loses", "on the branch")
    peak = stable_peak(s, omega, amp, stable, None, (boundary,))
    assert peak.response_amplitude == 4.0 and peak.omega_rad_s == 12.6
    assert stable_peak(s, omega, amp, stable, None, ()).response_amplitude == 3.0
    assert stable_peak(s, omega, amp, stable, None, (boundary,), want_stable=False).response_amplitude == 5.0
    assert stable_peak(s, omega, amp, np.ones(5, dtype=bool), None, (), want_stable=False) is None


def test_contact_open_intervals_only_on_stable_states():
    """Open on points 1..4 (crossings interpolated), unstable 2..3 with boundaries at
    s = 1.5 and 3.25; a second, overlapping stable piece on the way back."""
    s = np.arange(8.0)
    omega = np.array([10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 14.5, 13.5])
    approach = np.array([1.0, -1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
    stable = np.array([True, True, False, False, True, True, True, True])
    bounds = (Bifurcation("fold", 11.5, 1.0, 1.5, 1, (), "gains", "turning point"),
              Bifurcation("neimark-sacker", 13.25, 1.0, 3.25, 3, (), "loses", "on the branch"))
    got = contact_open_intervals(s, omega, approach, stable, bounds)
    # segment 0: open from w = 0.5: 10.5..11; segment 1: stable until the fold: 11..11.5; segment 3:
    # stable from the NS point: 13.25..14; segment 4: open until w = 0.5: 14..14.5; segment 5: open
    # from w = 0.5: 14.75..14.5; segment 6: 14.5..13.5; merged where they overlap
    assert got == (pytest.approx((10.5, 11.5)), pytest.approx((13.25, 14.75)))


# -- monodromy by shooting (solve_ivp + fsolve), independent of the harmonic balance -----------------

def _hb_state(coefficients: np.ndarray, harmonics: int, omega: float) -> np.ndarray:
    """``(q(0), q'(0))`` of the HB solution, ``q = Q_0 + sum a_h cos(h Omega t) + b_h sin(h Omega t)``."""
    qm = np.asarray(coefficients).reshape(2 * harmonics + 1, -1)
    h = np.arange(1, harmonics + 1)
    return np.concatenate([qm[0] + qm[1::2].sum(axis=0), omega * (h[:, None] * qm[2::2]).sum(axis=0)])


def _shooting_monodromy(field, tangent, omega: float, guess: np.ndarray) -> np.ndarray:
    """Monodromy matrix of the periodic orbit of ``y' = field(t, y)`` (period T = 2 pi / Omega):
    the orbit by shooting (Newton on ``y(T) - y(0) = 0`` from ``guess``, with the monodromy
    matrix of the variational equation ``Phi' = tangent(y) Phi``, both by solve_ivp)."""
    period = 2.0 * math.pi / omega
    n = guess.size

    def rhs(t, y):
        return np.concatenate([field(t, y[:n]), (tangent(y[:n]) @ y[n:].reshape(n, n)).ravel()])

    y0 = np.array(guess, dtype=float)
    for _ in range(10):
        sol = solve_ivp(rhs, (0.0, period), np.concatenate([y0, np.eye(n).ravel()]), rtol=1e-11, atol=1e-12,
                        method="DOP853")
        gap, phi = sol.y[:n, -1] - y0, sol.y[n:, -1].reshape(n, n)
        if np.max(np.abs(gap)) < 1e-10:
            return phi
        y0 = y0 - np.linalg.lstsq(phi - np.eye(n), gap, rcond=None)[0]
    raise AssertionError(f"shooting did not converge at Omega = {omega} (|y(T) - y(0)| = {np.max(np.abs(gap)):.3g})")


# -- Helmholtz-Duffing oscillator at the 1/2-subharmonic resonance: period doubling ------------------

@dataclass(frozen=True, eq=False)
class QuadraticCubicSpring:
    """``F = alpha x^2 + beta x^3`` (the linear part sits in K): the Helmholtz-Duffing restoring force."""

    alpha: float
    beta: float

    def evaluate(self, delta, rate):
        x = np.asarray(delta, dtype=float)
        return self.alpha * x**2 + self.beta * x**3, 2.0 * self.alpha * x + 3.0 * self.beta * x**2, np.zeros_like(x)


HD_ZETA, HD_ALPHA, HD_BETA, HD_FORCE = 0.01, 1.0, 0.0, 0.3


def _helmholtz_duffing() -> ContactSystem:
    """``x'' + 2 zeta x' + x + alpha x^2 + beta x^3 = A cos(Omega t)``."""
    return ContactSystem([[1.0]], [[2.0 * HD_ZETA]], [[1.0]], [[1.0]], [0.0], [0.0], [1.0], [1.0],
                         QuadraticCubicSpring(HD_ALPHA, HD_BETA))


def _helmholtz_duffing_monodromy(omega: float, guess: np.ndarray) -> np.ndarray:
    def field(t, y):
        x, v = y
        return np.array([v, HD_FORCE * math.cos(omega * t) - 2 * HD_ZETA * v - x - HD_ALPHA * x**2 - HD_BETA * x**3])

    def tangent(y):
        return np.array([[0.0, 1.0], [-1.0 - 2 * HD_ALPHA * y[0] - 3 * HD_BETA * y[0] ** 2, -2 * HD_ZETA]])

    return _shooting_monodromy(field, tangent, omega, guess)


@pytest.fixture(scope="module")
def helmholtz_duffing_branch():
    return frequency_response(_helmholtz_duffing(), HD_FORCE, (1.7, 2.3), 5)


def test_helmholtz_duffing_period_doubling_points(helmholtz_duffing_branch):
    """Near Omega = 2 the period-T response parametrically excites the free oscillation at
    Omega / 2 (the variational equation is a damped Mathieu equation, stiffness
    ``1 + 2 alpha x(t)``): a real multiplier leaves the unit circle through -1 and comes
    back.  Both points are period doublings (not folds: the path has no turning point);
    at each, the monodromy matrix of the variational equation along the shooting orbit
    (solve_ivp + fsolve, independent of Hill and of the HB solution) has a complex pair
    inside the unit circle on the stable side and a real multiplier below -1 on the
    unstable side, so ``det(I + M)`` (zero iff a multiplier is -1) changes sign within
    0.5 % of the located frequency; its root (brentq) lies within 2e-5 of it (seen:
    4e-7, the offset of the stability threshold 1e-6 Omega).  Every point's stability
    flag agrees with the monodromy's."""
    br = helmholtz_duffing_branch
    assert br.completed and br.folds == ()
    assert [b.type for b in br.bifurcations] == ["period-doubling", "period-doubling"]
    assert [b.direction for b in br.bifurcations] == ["gains", "loses"]
    harmonics = br.harmonics
    system = _helmholtz_duffing()
    for b in br.bifurcations:
        assert b.located == "on the branch"
        (mu,) = b.multipliers
        assert abs(mu + 1.0) < 1e-4
        unstable_side = 1.0 if b.direction == "gains" else -1.0  # along the path (Omega increasing)
        near = br.coefficients[int(np.argmin(np.abs(br.omega_rad_s - b.omega_rad_s)))]

        def monodromy(w):
            sol = solve_periodic(system, w, HD_FORCE, harmonics, guess=near)
            assert sol.converged
            return _helmholtz_duffing_monodromy(w, _hb_state(sol.coefficients, harmonics, w))

        w_stable, w_unstable = (b.omega_rad_s * (1.0 + 0.005 * f) for f in (-unstable_side, unstable_side))
        mu = np.linalg.eigvals(monodromy(w_stable))
        assert np.max(np.abs(mu)) < 1.0
        mu = np.linalg.eigvals(monodromy(w_unstable))
        assert np.max(np.abs(mu.imag)) < 1e-9 and np.min(mu.real) < -1.0 < np.max(mu.real)
        crossing = scipy.optimize.brentq(lambda w: np.linalg.det(np.eye(2) + monodromy(w)), w_stable, w_unstable,
                                         xtol=1e-12)
        assert crossing == pytest.approx(b.omega_rad_s, rel=2e-5)
    for w, q, stable in zip(br.omega_rad_s, br.coefficients, br.stable):
        mu = np.linalg.eigvals(_helmholtz_duffing_monodromy(float(w), _hb_state(q, harmonics, float(w))))
        assert bool(np.max(np.abs(mu)) < 1.0) == bool(stable)


# -- symmetric two-mode system: branch points (a real multiplier +1 without a turning point) ----------

BP_ZETA, BP_WX, BP_WY, BP_CUBIC, BP_FORCE = 0.01, 3.0, 1.0, 1.0, 1.8


def _symmetric_two_mode() -> ContactSystem:
    """Cubic springs on ``x + y`` and ``x - y`` (potential ``k3/4 (2 x^4 + 12 x^2 y^2 + 2 y^4)``),
    forced in x: symmetric under ``y -> -y``, so ``y = 0`` is invariant and the y variational
    equation ``y'' + 2 zeta w_y y' + (w_y^2 + 6 k3 x(t)^2) y = 0`` is a Mathieu equation
    pumped at 2 Omega (principal resonance near ``Omega = w_y``, period T)."""
    return ContactSystem(np.eye(2), np.diag([2 * BP_ZETA * BP_WX, 2 * BP_ZETA * BP_WY]), np.diag([BP_WX**2, BP_WY**2]),
                         [[1.0, 1.0], [1.0, -1.0]], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0],
                         CubicSpring([0.0, 0.0], [BP_CUBIC, BP_CUBIC]))


def _symmetric_two_mode_monodromy(omega: float, guess: np.ndarray) -> np.ndarray:
    damping = np.array([2 * BP_ZETA * BP_WX, 2 * BP_ZETA * BP_WY])
    stiffness = np.array([BP_WX**2, BP_WY**2])

    def field(t, y):
        x, v = y[:2], y[2:]
        force = BP_CUBIC * np.array([2 * x[0] ** 3 + 6 * x[0] * x[1] ** 2, 6 * x[0] ** 2 * x[1] + 2 * x[1] ** 3])
        return np.concatenate([v, [BP_FORCE * math.cos(omega * t), 0.0] - damping * v - stiffness * x - force])

    def tangent(y):
        x0, x1 = y[0], y[1]
        k_nl = BP_CUBIC * np.array([[6 * x0**2 + 6 * x1**2, 12 * x0 * x1], [12 * x0 * x1, 6 * x0**2 + 6 * x1**2]])
        return np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag(stiffness) - k_nl, -np.diag(damping)]])

    return _shooting_monodromy(field, tangent, omega, guess)


@pytest.fixture(scope="module")
def symmetric_two_mode_branch():
    return frequency_response(_symmetric_two_mode(), BP_FORCE, (0.85, 1.3), 5)


def test_symmetric_two_mode_branch_points(symmetric_two_mode_branch):
    """The symmetric (y = 0) response loses and regains stability through a real multiplier
    +1 while the path has no turning point: two branch points, not folds, critical motion
    the y coordinate.  Independently (shooting monodromy, as above): on the unstable side
    a real multiplier above +1 whose eigenvector is the y motion, on the stable side all
    inside the unit circle; the root of ``det(M - I)`` (brentq) within 2e-5 of each
    located frequency; every point's stability flag agrees with the monodromy's."""
    br = symmetric_two_mode_branch
    harmonics = br.harmonics
    assert br.completed and br.folds == ()
    assert np.all(br.coefficients.reshape(br.omega_rad_s.size, 2 * harmonics + 1, 2)[:, :, 1] == 0.0)  # y = 0
    assert [b.type for b in br.bifurcations] == ["branch-point", "branch-point"]
    assert [b.direction for b in br.bifurcations] == ["gains", "loses"]
    system = _symmetric_two_mode()
    for b in br.bifurcations:
        assert b.located == "on the branch"
        (mu,) = b.multipliers
        assert abs(mu - 1.0) < 1e-4
        assert b.critical_motion == "coordinate 1 (100 %)"
        unstable_side = 1.0 if b.direction == "gains" else -1.0
        near = br.coefficients[int(np.argmin(np.abs(br.omega_rad_s - b.omega_rad_s)))]

        def monodromy(w):
            sol = solve_periodic(system, w, BP_FORCE, harmonics, guess=near)
            assert sol.converged
            return _symmetric_two_mode_monodromy(w, _hb_state(sol.coefficients, harmonics, w))

        w_stable, w_unstable = (b.omega_rad_s * (1.0 + 0.005 * f) for f in (-unstable_side, unstable_side))
        assert np.max(np.abs(np.linalg.eigvals(monodromy(w_stable)))) < 1.0
        mu, vectors = np.linalg.eig(monodromy(w_unstable))
        k = int(np.argmax(np.abs(mu)))
        assert abs(mu[k].imag) < 1e-9 and mu[k].real > 1.0
        assert np.sum(np.abs(vectors[[1, 3], k]) ** 2) > 0.999 * np.sum(np.abs(vectors[:, k]) ** 2)  # y, y'
        crossing = scipy.optimize.brentq(lambda w: np.linalg.det(monodromy(w) - np.eye(4)), w_stable, w_unstable,
                                         xtol=1e-12)
        assert crossing == pytest.approx(b.omega_rad_s, rel=2e-5)
    for w, q, stable in zip(br.omega_rad_s, br.coefficients, br.stable):
        mu = np.linalg.eigvals(_symmetric_two_mode_monodromy(float(w), _hb_state(q, harmonics, float(w))))
        assert bool(np.max(np.abs(mu)) < 1.0) == bool(stable)
