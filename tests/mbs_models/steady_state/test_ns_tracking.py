"""Neimark-Sacker points followed as points (:mod:`mbs_models.steady_state.ns_tracking`) on the
forced Van der Pol oscillator, against the closed form of first-order averaging and against
the repeated-branch method.

    x'' + mu (x^2 - 1) x' + x = A cos(Omega t)

First-order averaging (x = a cos Omega t + b sin Omega t, r^2 = a^2 + b^2, rho = r^2 / 4,
s = (Omega^2 - 1) / (2 Omega); Guckenheimer & Holmes 1983, sec. 2.1; Holmes & Rand 1978):
the slow flow ``a' = mu/2 (1 - rho) a - s b``, ``b' = s a + mu/2 (1 - rho) b + A / (2 Omega)``
has the Jacobian with trace ``mu (1 - r^2 / 2)`` and determinant
``mu^2/4 (1 - rho)(1 - 3 rho) + s^2``.  Its Hopf points (the periodic response's
Neimark-Sacker points) are where the trace vanishes, r^2 = 2, with determinant > 0:

    A_NS(Omega)^2 = 2 (Omega^2 - 1)^2 + mu^2 Omega^2 / 2,    |Omega^2 - 1| > mu Omega / 2,

and the curve ends where the
determinant vanishes (a Bogdanov-Takens point: the pair becomes real) at
``|Omega^2 - 1| = mu Omega / 2``, ``A_BT = mu Omega_BT``.  The harmonic balance with
H = 5 and Hill's exponents is not the averaged model: the two agree to O(mu); at mu = 0.1
the measured differences are below 0.35 % on the curve and 1 % at its ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from mbs_models.steady_state import ContactSystem
from mbs_models.steady_state.ns_tracking import NSTrackOptions, critical_pair, neimark_sacker_curve
from mbs_models.steady_state.tracking import amplitude_family, neimark_sacker_points

MU = 0.1
BAND = (1.0 - 6 * MU, 1.0 + 6 * MU)
RANGE = (0.05, 0.4)


@dataclass(frozen=True, eq=False)
class VanDerPolDamping:
    """``F = mu x^2 x'`` (the ``-mu x'`` sits in the damping matrix)."""

    mu: float

    def evaluate(self, delta, rate):
        x, v = np.asarray(delta, dtype=float), np.asarray(rate, dtype=float)
        return self.mu * x**2 * v, 2.0 * self.mu * x * v, self.mu * x**2


def van_der_pol(mu: float = MU) -> ContactSystem:
    return ContactSystem([[1.0]], [[-mu]], [[1.0]], [[1.0]], [0.0], [0.0], [1.0], [1.0], VanDerPolDamping(mu))


def averaged_ns_force(omega: float, mu: float = MU) -> float:
    return math.sqrt(2.0 * (omega**2 - 1.0) ** 2 + mu**2 * omega**2 / 2.0)


def bogdanov_takens(mu: float = MU) -> list[tuple[float, float]]:
    """(A_BT, Omega_BT) below and above resonance."""
    out = []
    for sign in (1.0, -1.0):
        w = -sign * mu / 4.0 + math.sqrt(mu * mu / 16.0 + 1.0)
        out.append((mu * w, w))
    return out


@pytest.fixture(scope="module")
def curve():
    return neimark_sacker_curve(amplitude_family(van_der_pol()), BAND, RANGE, harmonics=5)


def _pieces(c):
    out, start = [], 0
    for size in c.pieces:
        out.append(c.points[start : start + size])
        start += size
    return out


def test_ns_curve_lies_on_the_averaged_closed_form(curve):
    """Two pieces, one each side of resonance, from the two NS points of the A = 0.4 branch down
    to where the pair becomes real; every point at A_NS(Omega) within 0.5 %, the second
    the response amplitude at r = sqrt(2) within 1 %."""
    assert curve.completed, curve.message
    below, above = _pieces(curve)
    assert len(below) >= 10 and len(above) >= 10
    assert below[0].parameter == pytest.approx(RANGE[1]) and above[0].parameter == pytest.approx(RANGE[1])
    assert all(p.omega_rad_s < 1.0 for p in below) and all(p.omega_rad_s > 1.0 for p in above)
    errors = [abs(p.parameter / averaged_ns_force(p.omega_rad_s) - 1.0) for p in curve.points]
    assert max(errors) < 5e-3
    for p in curve.points:
        assert p.response_amplitude == pytest.approx(math.sqrt(2.0), rel=1e-2)  # r^2 = 2 on the NS curve
    assert curve.message.count("becomes real") == 2


def test_the_curve_ends_at_the_bogdanov_takens_points(curve):
    """Both pieces end where the pair becomes real, at the averaged BT points within 1.5 %
    (force) and 0.2 % (frequency); the onset is the lower one (the smallest force with an NS point)."""
    below, above = _pieces(curve)
    (a_low, w_low), (a_high, w_high) = bogdanov_takens()
    assert below[-1].parameter == pytest.approx(a_low, rel=1.5e-2)
    assert below[-1].omega_rad_s == pytest.approx(w_low, rel=2e-3)
    assert above[-1].parameter == pytest.approx(a_high, rel=1.5e-2)
    assert above[-1].omega_rad_s == pytest.approx(w_high, rel=2e-3)
    assert curve.cusp is not None
    assert curve.cusp.parameter <= min(p.parameter for p in curve.points)
    assert curve.cusp.parameter == pytest.approx(a_low, rel=1.5e-2)
    # the second frequency tends to zero there
    assert below[-1].secondary_frequency_hz < 0.1 * below[0].secondary_frequency_hz


def test_the_curve_agrees_with_the_repeated_branch_method(curve):
    """Second solver: the NS points located on the branches at A = 0.2 and 0.3
    (:func:`.tracking.neimark_sacker_points`, regula falsi on the branch) are where the
    curve crosses those forces, within 2e-5 in Omega (the curve interpolated quadratically)."""
    grid = neimark_sacker_points(amplitude_family(van_der_pol()), BAND, np.array([0.2, 0.3]), harmonics=5)
    for force in (0.2, 0.3):
        on_branch = sorted(p.omega_rad_s for p in grid.points if p.parameter == force)
        assert len(on_branch) == 2
        crossings = []
        for piece in _pieces(curve):
            p = np.array([x.parameter for x in piece])
            w = np.array([x.omega_rad_s for x in piece])
            i = int(np.flatnonzero((p[:-1] - force) * (p[1:] - force) <= 0.0)[0])
            j = slice(max(i - 1, 0), max(i - 1, 0) + 3)
            crossings.append(float(np.polyval(np.polyfit(p[j], w[j], 2), force)))
        for branch_w, curve_w in zip(on_branch, sorted(crossings)):
            assert curve_w == pytest.approx(branch_w, rel=2e-5)


def test_one_side_of_resonance_and_a_range_below_the_bogdanov_takens_point():
    """A band above resonance only, H = 3, a range that starts below the upper BT point: one
    piece from the top, ending where the pair becomes real; the onset is that end (within 2 %
    of the averaged A_BT)."""
    c = neimark_sacker_curve(amplitude_family(van_der_pol()), (1.0, 1.6), (0.05, 0.3), harmonics=3)
    assert len(c.pieces) == 1 and c.cusp is not None
    (_, _), (a_high, _) = bogdanov_takens()
    assert c.cusp.parameter == pytest.approx(a_high, rel=2e-2)


def test_no_neimark_sacker_point_in_the_range_is_a_result():
    """Forces below both BT points: no NS point on any searched branch: no points, no onset, completed."""
    c = neimark_sacker_curve(amplitude_family(van_der_pol()), BAND, (0.02, 0.06), harmonics=3, search_points=2)
    assert c.points == () and c.cusp is None and c.completed
    assert "no Neimark-Sacker point" in c.message


def test_critical_pair_follows_the_pair_and_says_when_it_is_real():
    omega = 1.0
    lam = np.array([-0.1 + 0.3j, -0.1 - 0.3j, 0.01 + 0.1j, 0.01 - 0.1j, -0.5 + 0.0j])
    e, kind = critical_pair(lam, omega, 0.0 + 0.12j, 0.05)
    assert kind == "complex" and e == pytest.approx(0.01 + 0.1j)
    e, kind = critical_pair(np.array([0.02 + 0.0j, -0.02 + 0.0j, -1 + 0.4j]), omega, 0.0 + 0.01j, 0.05)
    assert kind == "real" and e.real == pytest.approx(0.02)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="parameter_range"):
        neimark_sacker_curve(amplitude_family(van_der_pol()), BAND, (0.4, 0.1))
    with pytest.raises(ValueError, match="band_rad_s"):
        neimark_sacker_curve(amplitude_family(van_der_pol()), (2.0, 1.0), RANGE)
    with pytest.raises(ValueError, match="initial_step"):
        NSTrackOptions(initial_step=10.0)


def test_a_start_that_an_earlier_piece_crossed_is_recognised() -> None:
    """A curve that turns in p comes back through a second start at the same p between two of
    its points: the second start is reached (so it is not followed again as a duplicate piece);
    a start away from the curve, or at another p, is not."""
    from types import SimpleNamespace

    from mbs_models.steady_state.ns_tracking import _reached

    piece = [SimpleNamespace(u=u, v=v) for u, v in [(0.50, 0.5), (0.52, 0.2), (0.55, 0.1), (0.58, 0.2), (0.60, 0.6)]]
    assert _reached(piece, 0.5, 0.50)  # a point of the piece
    assert _reached(piece, 0.5, 0.5945)  # between (0.58, 0.2) and (0.60, 0.6): u = 0.595 at v = 0.5
    assert not _reached(piece, 0.5, 0.575)
    assert not _reached(piece, 0.05, 0.55)  # below the piece's lowest p
