"""Elastic Coulomb friction (Jenkins element) in the harmonic balance: the describing
function against Caughey's closed form, the dissipation, the analytic Jacobian, a time
integration as a second solver, the refusal of Floquet stability, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_models.steady_state import (
    ContactSystem,
    FourierBasis,
    ViscousHertz,
    dissipated_energy_j,
    hb_residual,
)
from mbs_models.steady_state.elastic_friction import ElasticCoulombFriction
from mbs_models.steady_state.frequency_response import (
    frequency_response,
    solve_periodic,
)
from mbs_models.steady_state.monodromy import monodromy_matrix
from mbs_models.steady_state.stability import floquet_stability

MASS, STIFFNESS = 1.0, (2.0 * math.pi * 10.0) ** 2
NORMAL, HERTZ = 10.0, 1e9
MU, K_T = 0.1, 5000.0  # slip limit 1 N, slip displacement x_s = 0.2 mm


def _system(damping: float = 0.0, mu: float = MU, k_t: float = K_T, passes: int = 2) -> ContactSystem:
    """x tangential (spring k, a Jenkins element), y normal (a preloaded Hertz contact that
    stays static: the friction does not act on it, so N = NORMAL throughout)."""
    delta0 = (NORMAL / HERTZ) ** (2.0 / 3.0)
    friction = ElasticCoulombFriction(np.array([[[1.0, 0.0]], [[0.0, 0.0]]]), [mu], [k_t], passes)
    return ContactSystem(np.eye(2) * MASS, np.diag([damping, 0.0]), np.diag([STIFFNESS, 0.0]), [[0.0, 1.0]],
                         [delta0], [0.0, NORMAL], [1.0, 0.0], [1.0, 0.0], ViscousHertz([HERTZ], [0.0]),
                         friction=friction)


def caughey(amplitude_m: float) -> tuple[float, float]:
    """First-harmonic (cos, sin) coefficients of the Jenkins force for ``x = X cos(tau)``
    (Caughey 1960, *J. Appl. Mech.* 27:640, bilinear hysteresis with zero post-yield
    stiffness): ``a = k_t X (beta - sin(2 beta) / 2) / pi``, ``b = -4 F_s (1 - x_s / X) / pi``,
    ``cos(beta) = 1 - 2 x_s / X``; a spring ``k_t X`` while ``X <= x_s``."""
    f_s = MU * NORMAL
    x_s = f_s / K_T
    if amplitude_m <= x_s:
        return K_T * amplitude_m, 0.0
    beta = math.acos(1.0 - 2.0 * x_s / amplitude_m)
    return (K_T * amplitude_m * (beta - 0.5 * math.sin(2.0 * beta)) / math.pi,
            -4.0 * f_s * (1.0 - x_s / amplitude_m) / math.pi)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0, 5.0, 50.0])
def test_describing_function_is_caughey_closed_form(ratio):
    system = _system()
    basis = FourierBasis.build(3, 4096)
    x_amp = ratio * MU * NORMAL / K_T
    q = np.zeros((basis.size, 2))
    q[1, 0] = x_amp
    omega = 1.0
    ev = hb_residual(system, basis, q.ravel(), omega, 0.0, jacobian=False)
    force = ev.residual.reshape(basis.size, 2)[:, 0] - (STIFFNESS - MASS * omega**2) * q[:, 0]
    a, b = caughey(x_amp)
    scale = MU * NORMAL
    # 4096 samples: the stick/slip switch is located to one sample, an error ~ (2 pi / N_t)^2 of F_s
    assert force[1] == pytest.approx(a, abs=1e-5 * scale)
    assert force[2] == pytest.approx(b, abs=1e-5 * scale)
    # dissipation per period: the loop's area 4 F_s (X - x_s) (0 in stick)
    samples = ev.samples
    expected = 4.0 * scale * max(x_amp - scale / K_T, 0.0)
    assert dissipated_energy_j(samples.friction_force_n, samples.slip_m_per_s, 2.0 * math.pi / omega) == pytest.approx(
        expected, abs=2e-3 * scale * x_amp)


def test_more_passes_do_not_change_a_slipping_contact():
    """A contact that slips forgets its start: the periodic state after 2 passes equals 6's."""
    basis = FourierBasis.build(3, 256)
    q = np.zeros((basis.size, 2))
    q[1, 0], q[2, 0], q[3, 0] = 1e-3, 4e-4, 2e-4
    two = hb_residual(_system(passes=2), basis, q.ravel(), 1.0, 0.0, jacobian=False).residual
    six = hb_residual(_system(passes=6), basis, q.ravel(), 1.0, 0.0, jacobian=False).residual
    np.testing.assert_allclose(two, six, rtol=0.0, atol=1e-12)


def test_analytic_jacobian_against_finite_differences():
    """Two contacts, three coordinates, both tangents non-zero (a two-dimensional slip
    path), the normal force varying over the period and one contact opening: the
    AFT Jacobian of the Jenkins element (return map differentiated exactly) against central
    differences."""
    rng = np.random.default_rng(3)
    gap = np.array([[0.0, 0.3, 1.0], [0.2, 1.0, -0.1]])
    delta0 = np.array([2e-6, 1e-7])
    tangents = np.array([[[1.0, 0.2, 0.0], [0.1, 0.0, 0.7]], [[0.0, 1.0, 0.3], [0.9, 0.1, 0.0]]])
    friction = ElasticCoulombFriction(tangents, [0.2, 0.3], [1e7, 2e6])
    system = ContactSystem(np.diag([1.0, 2.0, 1.5]), np.eye(3) * 0.1, np.diag([1e5, 2e5, 3e5]), gap, delta0,
                           [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], ViscousHertz([1e9, 1e9], [0.0, 0.0]),
                           friction=friction)
    basis = FourierBasis.build(3, 64)
    q = rng.normal(size=basis.size * 3) * 2e-7
    q[:3] = 0.0  # about the preload: contact 2 (0.1 µm) opens over part of the period
    omega = 40.0
    ev = hb_residual(system, basis, q, omega, 1.0)
    assert np.any(ev.samples.approach_m[:, 1] <= 0.0) and np.any(ev.samples.approach_m[:, 1] > 0.0)
    normal = system.law.evaluate(ev.samples.approach_m, np.zeros_like(ev.samples.approach_m))[0]
    size = np.hypot(*ev.samples.friction_force_n)
    at_limit = np.isclose(size, friction.coefficient * normal, rtol=1e-12, atol=1e-15)
    assert np.any(at_limit[:, 0]) and np.any(~at_limit[:, 0])  # contact 1 sticks and slips
    numeric = np.zeros_like(ev.jacobian)
    h = 1e-13
    for i in range(q.size):
        up, down = q.copy(), q.copy()
        up[i] += h
        down[i] -= h
        numeric[:, i] = (hb_residual(system, basis, up, omega, 1.0, jacobian=False).residual
                         - hb_residual(system, basis, down, omega, 1.0, jacobian=False).residual) / (2.0 * h)
    assert np.abs(numeric - ev.jacobian).max() <= 1e-6 * np.abs(ev.jacobian).max()
    # rate-independent: dR/dOmega has no friction part
    without = ContactSystem(system.mass_matrix, system.damping_matrix, system.stiffness_matrix, gap, delta0,
                            [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], system.law)
    np.testing.assert_allclose(ev.d_omega, hb_residual(without, basis, q, omega, 1.0).d_omega, rtol=1e-12, atol=0.0)


def _time_domain_first_harmonic(frequency_hz: float, force_n: float, damping: float) -> complex:
    """The same 1-DOF oscillator with the Jenkins element integrated in time (semi-implicit
    Euler with the return map per step, 4000 steps a period, 150 periods); the first
    harmonic of x over the last 10 periods, ``x = Re(X exp(i w t))``."""
    omega = 2.0 * math.pi * frequency_hz
    steps = 4000
    dt = 2.0 * math.pi / omega / steps
    x = v = 0.0
    f = 0.0
    f_s = MU * NORMAL
    keep = np.empty(10 * steps)
    total = 150 * steps
    t = 0.0
    for n in range(total):
        a = (force_n * math.cos(omega * t) - STIFFNESS * x - damping * v - f) / MASS
        v += dt * a
        dx = dt * v
        x += dx
        f = min(max(f + K_T * dx, -f_s), f_s)
        t += dt
        if n >= total - 10 * steps:
            keep[n - (total - 10 * steps)] = x
    tt = dt * np.arange(total - 10 * steps + 1, total + 1)
    return complex(2.0 * np.mean(keep * np.cos(omega * tt)), -2.0 * np.mean(keep * np.sin(omega * tt)))


@pytest.mark.parametrize("frequency_hz", [9.0, 11.0])
def test_harmonic_balance_against_time_integration(frequency_hz):
    """A second solver: the HB (H = 9) periodic response against a long time integration of the
    same oscillator (damping ratio 2 %, forcing well above the slip limit)."""
    damping = 2.0 * 0.02 * math.sqrt(STIFFNESS * MASS)
    system = _system(damping=damping)
    force = 3.0
    solution = solve_periodic(system, 2.0 * math.pi * frequency_hz, force, harmonics=9, time_samples=512)
    assert solution.converged
    q = solution.coefficients.reshape(19, 2)
    hb = complex(q[1, 0], -q[2, 0])
    reference = _time_domain_first_harmonic(frequency_hz, force, damping)
    assert abs(hb - reference) <= 1e-2 * abs(reference)


def test_floquet_stability_is_refused_and_branches_run_without_it():
    system = _system(damping=1.0)
    basis = FourierBasis.build(3)
    q = np.zeros(basis.size * 2)
    with pytest.raises(ValueError, match="elastic-Coulomb"):
        monodromy_matrix(system, q, 60.0, 3)
    with pytest.raises(ValueError, match="elastic-Coulomb"):
        floquet_stability(system, basis, hb_residual(system, basis, q, 60.0, 1.0), q, 60.0)
    with pytest.raises(ValueError, match="stability = False"):
        frequency_response(system, 2.0, (2 * math.pi * 8, 2 * math.pi * 12), harmonics=3)
    branch = frequency_response(system, 2.0, (2 * math.pi * 8, 2 * math.pi * 12), harmonics=3, stability=False)
    assert branch.completed and not branch.stability_computed and branch.peak is not None


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"tangential_stiffness_n_per_m": [0.0]}, "tangential_stiffness_n_per_m"),
        ({"tangential_stiffness_n_per_m": [1.0, 2.0]}, "tangential_stiffness_n_per_m"),
        ({"coefficient": [0.6]}, "coefficient"),
        ({"coefficient": [0.1, 0.2]}, "coefficient"),
        ({"passes": 1}, "passes"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, fragment):
    values = {"tangent_maps": np.ones((2, 1, 2)), "coefficient": [0.1], "tangential_stiffness_n_per_m": [1e5]}
    values.update(kwargs)
    with pytest.raises(ValueError, match=fragment):
        ElasticCoulombFriction(**values)


def test_the_jacobian_cache_does_not_grow():
    """One product per (tangent, row) pair: 20 Jacobians leave 6 entries (a cache keyed on
    fresh views grew by 4 arrays per call, 2 GB in a default run)."""
    rng = np.random.default_rng(0)
    friction = ElasticCoulombFriction(rng.normal(size=(2, 50, 6)), 0.1, 1e6)
    system = ContactSystem(np.eye(6), np.eye(6), np.eye(6) * 1e4, rng.normal(size=(50, 6)), np.full(50, 1e-6),
                           np.zeros(6), np.ones(6), np.ones(6), ViscousHertz(np.full(50, 1e9), np.zeros(50)),
                           friction=friction)
    basis = FourierBasis.build(3)
    for seed in range(20):
        hb_residual(system, basis, np.random.default_rng(seed).normal(size=basis.size * 6) * 1e-7, 10.0, 1.0)
    assert len(system.friction._cache) == 6
