"""Bifurcations located on branches, Hill exponents returned once, stable peaks and contact-open intervals.

Independent references: the Duffing oscillator's folds (a real multiplier +1 at the
turning point, the middle branch a saddle); the forced Van der Pol oscillator's
Neimark-Sacker points at the response amplitude sqrt(2) (first-order averaging: the
trace of the slow flow's Jacobian, mu (1 - r^2 / 2), vanishes; Guckenheimer & Holmes
1983, sec. 2.1) and the monodromy matrix of the variational equation integrated by
``solve_ivp`` (its multipliers' modulus crosses 1 where the HB locates the point, and its
angle gives the second frequency); linear systems for the exponents.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg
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
