"""Floquet stability with Jenkins friction (:mod:`mbs_models.steady_state.jenkins_stability`).

Independent references and the tolerances (measured, docs/harmonic_balance.md "Floquet
stability with the elastic law"):

* **Frictionless limit** (mu = 0: every contact slides with a zero limit): the multipliers
  are :func:`monodromy_matrix`'s with ``steps = N_t`` (the same Magnus steps and saltation)
  plus zeros, to round-off (1e-11).  k_t -> 0 (1e-5 N/m against 1e5 N/m): the same to
  1e-8, and 2 neutral multipliers per stuck contact.
* **Every contact stuck**: a linear damped oscillator with the spring k_t, whose
  multipliers are ``exp(lambda T)`` in closed form (the exponential steps are exact for
  constant coefficients: 1e-12), plus 2 neutral ones.
* **One slipping oscillator** (X = 2.7 x_s, zeta = 0.05) against the finite-difference
  monodromy of an event-driven integration of the ODE with the slider (scipy DOP853,
  1e-12, stick/slip switches located as events): the structural pair within ``10 / N_t``
  relative (measured 3.9e-2, 1.3e-2, 7e-4, 7e-3, 3.8e-3, 9e-4, 9e-5 at N_t = 128 ...
  8192: first order but irregular, the switches falling anywhere between samples); the
  slider's multiplier across the slip direction against its closed form
  ``exp(-k_t S / (mu N))`` (S the slip distance per period) with a regular first-order
  error, ``(error) N_t = 0.057`` from N_t = 128 to 8192.
* **A coordinate across the slip** (z along t_2, z = 0 on the orbit) against the continuous
  linearised two-dimensional element: 0.4200 / 0.1689 / 0.0149 at N_t = 1024 against 0.4188
  / 0.1677 / 0.0144 (without the implicit step's coupling 0.461 / 0.242).
* **Slow**: the finite-difference period map of an independent nonlinear march (Newmark's
  average acceleration, the return map at every step, :class:`NewmarkMarch`): a 2-DOF
  system with a varying normal force and two-dimensional slip (4096 steps) within 6e-4; the
  PRSA's reduced design at 481 Hz (256 steps): the quasi-static slider mode (0.99995) within
  3e-6, the largest vibration magnitudes within 8e-4.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from mbs_models.steady_state import ContactSystem, FourierBasis, ViscousHertz
from mbs_models.steady_state.elastic_friction import ElasticCoulombFriction
from mbs_models.steady_state.frequency_response import (
    frequency_response,
    solve_periodic,
)
from mbs_models.steady_state.friction import ContactFriction, along_tangents
from mbs_models.steady_state.jenkins_stability import (
    ARNOLDI_EXTRA,
    VIBRATION_SHARE,
    jenkins_floquet,
    periodic_slider_state,
    with_jenkins_stability,
)
from mbs_models.steady_state.monodromy import monodromy_matrix

MASS, STIFFNESS, ZETA = 1.0, (2.0 * math.pi * 10.0) ** 2, 0.05
DAMPING = 2.0 * ZETA * math.sqrt(STIFFNESS * MASS)
NORMAL, HERTZ, MU, K_T = 10.0, 1e9, 0.1, 5000.0
F_S = MU * NORMAL  # slip limit 1 N
X_S = F_S / K_T  # slip displacement 0.2 mm
FORCE, OMEGA = 1.2, 2.0 * math.pi * 13.0  # X = 2.66 x_s
PERIOD = 2.0 * math.pi / OMEGA


def oscillator(mu: float = MU, k_t: float = K_T) -> ContactSystem:
    """One coordinate x with a spring, a damper and a Jenkins element along t_1 (t_2 has no
    slip); the contact's normal force is constant (a zero gap map: N = NORMAL)."""
    friction = ElasticCoulombFriction(np.array([[[1.0]], [[0.0]]]), [mu], [k_t])
    return ContactSystem([[MASS]], [[DAMPING]], [[STIFFNESS]], [[0.0]], [(NORMAL / HERTZ) ** (2.0 / 3.0)], [0.0],
                         [1.0], [1.0], ViscousHertz([HERTZ], [0.0]), friction=friction)


def three_dof(mu: list[float] | None, k_t: list[float] | None = None) -> tuple[ContactSystem, np.ndarray, float, int]:
    """Two contacts with damped Hertz laws, the second opening over part of the period
    (a force jump: saltation), two-dimensional slip paths; an orbit (not an HB solution:
    the linearisation is about any periodic q*).  ``mu`` None: no friction."""
    gap = np.array([[0.0, 0.3, 1.0], [0.2, 1.0, -0.1]])
    tangents = np.array([[[1.0, 0.2, 0.0], [0.1, 0.0, 0.7]], [[0.0, 1.0, 0.3], [0.9, 0.1, 0.0]]])
    friction = None if mu is None else ElasticCoulombFriction(tangents, mu, [1e7, 2e6] if k_t is None else k_t)
    system = ContactSystem(np.diag([1.0, 2.0, 1.5]), np.eye(3) * 0.1, np.diag([1e5, 2e5, 3e5]), gap, [2e-6, 1e-7],
                           [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], ViscousHertz([1e9, 1e9], [30.0, 30.0]),
                           friction=friction)
    q = np.random.default_rng(3).normal(size=(7, 3)) * 2e-7
    q[0] = 0.0
    return system, q, 40.0, 3


def _events(mode: int) -> tuple:
    """The switches out of stick (``|f| = mu N``) or out of slip (``x'`` reverses)."""
    def up(t: float, y: np.ndarray) -> float:
        return y[2] - F_S

    def down(t: float, y: np.ndarray) -> float:
        return y[2] + F_S

    def reverse(t: float, y: np.ndarray) -> float:
        return y[1]

    up.terminal = down.terminal = reverse.terminal = True
    up.direction, down.direction, reverse.direction = 1, -1, -mode
    return (up, down) if mode == 0 else (reverse,)


class SlidingOscillator:
    """The ODE ``m x'' + c x' + k x + f = A cos(Omega t)`` with the Jenkins slider integrated
    event by event: stick ``f' = k_t x'`` until ``|f| = mu N``, slip ``f = +-mu N`` until
    ``x'`` changes sign (N constant).  With ``transverse = (m_z, c_z, k_z)`` it carries the
    fundamental matrix of a second coordinate z along t_2 (z = 0 on the orbit) and its slider
    force g, linearised: ``m_z z'' + c_z z' + k_z z + g = 0``, ``g' = k_t z'`` in stick and
    ``g' = k_t z' - (k_t |x'| / (mu N)) g`` in slip (the slider follows the slip along t_1,
    so it relaxes the force across it: the continuous Jenkins element in two dimensions)."""

    def __init__(self, force: float = FORCE, omega: float = OMEGA,
                 transverse: tuple[float, float, float] | None = None) -> None:
        self.force, self.omega, self.transverse = force, omega, transverse

    def _rates(self, mode: int):
        def rates(t: float, y: np.ndarray) -> np.ndarray:
            f = y[2] if mode == 0 else mode * F_S
            acceleration = (self.force * math.cos(self.omega * t) - DAMPING * y[1] - STIFFNESS * y[0] - f) / MASS
            out = np.zeros_like(y)
            out[:3] = y[1], acceleration, K_T * y[1] if mode == 0 else 0.0
            if self.transverse is not None:
                m_z, c_z, k_z = self.transverse
                z, w, g = y[3:].reshape(3, 3)
                relax = 0.0 if mode == 0 else K_T * abs(y[1]) / F_S
                out[3:] = np.concatenate([w, (-c_z * w - k_z * z - g) / m_z, K_T * w - relax * g])
            return out
        return rates

    def run(self, y: np.ndarray, t0: float, t1: float, mode: int) -> tuple[np.ndarray, int, float]:
        """State and mode (0 stick, +-1 slip) at t1, and the slip distance on the way."""
        y, t, slipped = np.array(y, dtype=float), t0, 0.0
        while t < t1:
            events = _events(mode)
            sol = solve_ivp(self._rates(mode), (t, t1), y, method="DOP853", rtol=1e-12, atol=1e-15, events=events)
            if mode != 0:
                slipped += abs(sol.y[0, -1] - y[0])
            y, t = sol.y[:, -1].copy(), float(sol.t[-1])
            if sol.status == 1:
                if mode == 0:
                    mode = 1 if sol.t_events[0].size else -1
                    y[2] = mode * F_S
                else:
                    mode = 0
        return y, mode, slipped


@pytest.fixture(scope="module")
def slipping_reference():
    """The HB solution (H = 12, N_t = 1024), the ODE's periodic state, its slip distance and
    its finite-difference monodromy over a period started in a stick phase (~3 s)."""
    from comparisons.hbm.friction_check import hb_start_state

    system = oscillator()
    harmonics, samples = 12, 1024
    solution = solve_periodic(system, OMEGA, FORCE, harmonics, samples)
    assert solution.converged
    q0, v0, f0 = hb_start_state(system, FourierBasis.build(harmonics, samples), solution.coefficients, OMEGA, FORCE)
    ode = SlidingOscillator()
    y, mode = np.array([q0[0], v0[0], f0[0, 0]]), 0 if abs(f0[0, 0]) < F_S else int(np.sign(f0[0, 0]))
    for p in range(30):  # zeta = 0.05: settled to 1e-10
        y, mode, slipped = ode.run(y, p * PERIOD, (p + 1) * PERIOD, mode)
    # a start in a stick phase, where the state (x, x', f) is free in all three directions
    t, best = 30 * PERIOD, None
    for j in range(1, 32):
        y, mode, _ = ode.run(y, t, t + PERIOD / 32, mode)
        t += PERIOD / 32
        if mode == 0 and (best is None or abs(y[2]) < abs(best[1][2])):
            best = (t, y.copy())
    start, state = best
    amplitude = math.hypot(*solution.coefficients[1:3])
    steps = np.array([1e-7 * amplitude, 1e-7 * amplitude * OMEGA, 1e-7 * F_S])
    monodromy = np.zeros((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = steps[j]
        monodromy[:, j] = (ode.run(state + e, start, start + PERIOD, 0)[0]
                           - ode.run(state - e, start, start + PERIOD, 0)[0]) / (2.0 * steps[j])
    multipliers = np.linalg.eigvals(monodromy)
    return (system, solution.coefficients, harmonics, multipliers[np.argsort(-np.abs(multipliers))], slipped,
            (start, state))


def test_the_slider_state_is_the_return_map_of_the_harmonic_balance():
    system, q, _, harmonics = three_dof([0.2, 0.3])
    basis = FourierBasis.build(harmonics, 64)
    samples = basis.synthesis @ q
    delta = system.approach0_m + samples @ system.gap_map.T
    normal = system.law.evaluate(delta, np.zeros_like(delta))[0]
    slip = along_tangents(system.friction.tangent_maps, samples)
    force, _, sliding = system.friction.march(slip, normal)
    mine, trial, mine_sliding, limit = periodic_slider_state(system.friction, slip, normal)
    np.testing.assert_array_equal(mine, force)
    np.testing.assert_array_equal(mine_sliding, sliding)
    assert np.any(sliding[:, 0]) and np.any(~sliding[:, 0])  # contact 1 sticks and slips
    size = np.hypot(*trial)
    assert np.all(size[sliding] > limit[sliding]) and np.all(size[~sliding] <= limit[~sliding])


@pytest.mark.parametrize("case", ["none", "mu = 0"])
def test_without_friction_it_is_the_monodromy_matrix(case):
    """The same Magnus steps, law samples and saltation impulses (contact 2 opens, its
    viscous force jumps): the multipliers of :func:`monodromy_matrix` with steps = N_t;
    with mu = 0 every contact slides with a zero limit and its sliders give zeros."""
    system, q, omega, harmonics = three_dof(None if case == "none" else [0.0, 0.0])
    delta = system.approach0_m + (FourierBasis.build(harmonics, 64).synthesis @ q) @ system.gap_map.T
    assert np.any(delta[:, 1] <= 0.0) and np.any(delta[:, 1] > 0.0)
    result = jenkins_floquet(system, q, omega, harmonics, 64)
    free = dataclasses.replace(system, friction=None)
    expected = scipy.linalg.eigvals(monodromy_matrix(free, q, omega, harmonics, 64))
    expected = expected[np.argsort(-np.abs(expected))]
    assert result.neutral_count == 0
    assert result.multipliers.size == 6 + (0 if system.friction is None else 4)
    np.testing.assert_allclose(np.sort_complex(result.multipliers[:6]), np.sort_complex(expected), rtol=0, atol=1e-11)
    np.testing.assert_allclose(result.multipliers[6:], 0.0, atol=1e-12)
    assert result.stable == bool(np.abs(expected[0]) < 1.0)


def test_a_vanishing_tangential_stiffness_gives_the_frictionless_multipliers_and_neutral_ones():
    """k_t = 1e-5 N/m: contact 1 sticks throughout (2 neutral multipliers, its springs
    shift the multipliers by about ``k_t / K omega T`` = 4e-9); contact 2 slides wherever it
    is open (a zero limit: its sliders forget)."""
    system, q, omega, harmonics = three_dof([0.2, 0.3], [1e-5, 1e-5])
    result = jenkins_floquet(system, q, omega, harmonics, 64)
    free = dataclasses.replace(system, friction=None)
    expected = scipy.linalg.eigvals(monodromy_matrix(free, q, omega, harmonics, 64))
    assert result.neutral_count == 2 and result.slipping_contacts == 1 and result.state_size == 10
    np.testing.assert_allclose(np.sort_complex(result.multipliers[:6]), np.sort_complex(expected), rtol=0, atol=1e-8)
    np.testing.assert_allclose(result.multipliers[6:], 0.0, atol=1e-12)


def test_a_stuck_oscillator_has_the_closed_form_multipliers_and_two_neutral_ones():
    """X = x_s / 2: the contact never slips; the linear oscillator with k + k_t has
    ``exp(lambda T)``, ``lambda = -zeta_s w_s +- i w_s sqrt(1 - zeta_s^2)``."""
    system = oscillator()
    q = np.zeros((7, 1))
    q[1, 0], q[2, 0], q[3, 0] = 0.4 * X_S, 0.2 * X_S, 0.05 * X_S
    result = jenkins_floquet(system, q, OMEGA, 3, 64)
    w_s = math.sqrt((STIFFNESS + K_T) / MASS)
    zeta_s = DAMPING / (2.0 * MASS * w_s)
    lam = -zeta_s * w_s + 1j * w_s * math.sqrt(1.0 - zeta_s**2)
    expected = np.exp(np.array([lam, lam.conjugate()]) * PERIOD)
    assert result.neutral_count == 2 and result.slipping_contacts == 0 and result.multipliers.size == 2
    np.testing.assert_allclose(np.sort_complex(result.multipliers), np.sort_complex(expected), rtol=0, atol=1e-12)
    assert result.stable and result.max_abs_multiplier == pytest.approx(math.exp(-zeta_s * w_s * PERIOD), rel=1e-12)
    np.testing.assert_allclose(result.kinetic_share, 0.5, atol=0.1)  # vibrations


def test_a_slipping_oscillator_against_the_event_driven_integration(slipping_reference):
    """The structural pair within 10 / N_t (module docstring); the ODE's third multiplier is
    0 (a slip erases the slider's perturbation along the slip), as the t_1 slider's here;
    the t_2 slider keeps ``exp(-k_t S / (mu N))``."""
    system, q, harmonics, reference, slipped, _ = slipping_reference
    result = jenkins_floquet(system, q, OMEGA, harmonics, 1024)
    assert result.neutral_count == 0 and result.slipping_contacts == 1 and result.multipliers.size == 4
    pair = result.multipliers[:2]
    assert np.max(np.abs(np.sort_complex(pair) - np.sort_complex(reference[:2]))) < 10.0 / 1024 * abs(reference[0])
    assert abs(reference[2]) < 1e-5 and abs(result.multipliers[3]) < 1e-12
    assert result.multipliers[2].real == pytest.approx(math.exp(-K_T * slipped / F_S), rel=0.1)
    assert np.all(result.kinetic_share[:2] > VIBRATION_SHARE)
    assert result.kinetic_share[2] == 0.0 and list(result.vibration) == list(pair)
    assert result.stable and result.max_abs_vibration == result.max_abs_multiplier


def test_the_slider_across_the_slip_direction_against_the_continuous_two_dimensional_element(slipping_reference):
    """A second coordinate z along t_2, unforced (z = 0 on the orbit): its three multipliers
    (z, z', the t_2 slider, coupled through the stick spring and the relaxation in slip:
    the implicit step's ``K_L``) against the fundamental matrix of the continuous linearised
    element (:class:`SlidingOscillator`), within 10 / N_t; the x part is unchanged."""
    system, q, harmonics, reference, _, (start, state) = slipping_reference
    m_z, k_z = 1.0, (2.0 * math.pi * 7.0) ** 2
    c_z = 2.0 * 0.03 * math.sqrt(k_z * m_z)
    friction = ElasticCoulombFriction(np.array([[[1.0, 0.0]], [[0.0, 1.0]]]), [MU], [K_T])
    two = ContactSystem(np.diag([MASS, m_z]), np.diag([DAMPING, c_z]), np.diag([STIFFNESS, k_z]), [[0.0, 0.0]],
                        system.approach0_m, [0.0, 0.0], [1.0, 0.0], [1.0, 0.0], system.law, friction=friction)
    coefficients = np.zeros((2 * harmonics + 1, 2))
    coefficients[:, 0] = np.asarray(q).ravel()
    ode = SlidingOscillator(transverse=(m_z, c_z, k_z))
    end, _, _ = ode.run(np.concatenate([state, np.eye(3).ravel()]), start, start + PERIOD, 0)
    expected = np.linalg.eigvals(end[3:].reshape(3, 3))
    expected = expected[np.argsort(-np.abs(expected))]
    result = jenkins_floquet(two, coefficients, OMEGA, harmonics, 1024)
    assert result.neutral_count == 0 and result.multipliers.size == 6
    structure = result.multipliers[np.abs(result.multipliers) > 1e-12]
    x_pair = [m for m in structure if np.min(np.abs(m - reference[:2])) < 10.0 / 1024 * abs(reference[0])]
    rest = np.array([m for m in structure if m not in x_pair])
    assert len(x_pair) == 2 and rest.size == 3
    np.testing.assert_allclose(np.sort_complex(rest), np.sort_complex(expected), rtol=0,
                               atol=10.0 / 1024 * abs(expected[0]))


def test_the_multipliers_converge_with_the_time_samples(slipping_reference):
    """First order in 1 / N_t: the slider's multiplier regularly, the structural pair
    irregularly (within 10 / N_t) but to 1e-3 at N_t = 4096."""
    system, q, harmonics, reference, slipped, _ = slipping_reference
    closed = math.exp(-K_T * slipped / F_S)
    errors = {}
    for n in (256, 1024, 4096):
        result = jenkins_floquet(system, q, OMEGA, harmonics, n)
        errors[n] = abs(result.multipliers[2].real - closed) / closed
        pair = np.sort_complex(result.multipliers[:2])
        assert np.max(np.abs(pair - np.sort_complex(reference[:2]))) < 10.0 / n * abs(reference[0])
    assert errors[4096] < 0.02
    assert errors[256] * 256 == pytest.approx(errors[4096] * 4096, rel=0.15)  # error * N_t constant
    assert np.max(np.abs(np.sort_complex(result.multipliers[:2]) - np.sort_complex(reference[:2]))) < 1e-3


def test_a_branch_gets_its_stability_and_its_stable_peak():
    """A short branch of the slipping oscillator solved without stability, then every
    point by :func:`jenkins_floquet`: all stable here (zeta = 0.05), the peak is the
    stable peak, the text of the branch says so."""
    system = oscillator()
    branch = frequency_response(system, FORCE, (2.0 * math.pi * 12.0, 2.0 * math.pi * 14.0), harmonics=3,
                                time_samples=64, stability=False)
    assert branch.completed and not branch.stability_computed
    seen = []
    stable = with_jenkins_stability(system, branch, progress=lambda i, r: seen.append(r.max_abs_multiplier))
    assert stable.stability_computed and np.all(stable.stable) and len(seen) == branch.point_count
    assert stable.floquet_exponents.shape == (branch.point_count, 2)
    np.testing.assert_allclose(stable.max_floquet_real, np.log(seen) * branch.omega_rad_s / (2.0 * math.pi))
    assert stable.peak.response_amplitude == pytest.approx(branch.peak.response_amplitude, rel=1e-12)
    assert stable.unstable_peak is None and stable.stability_changes == ()
    with pytest.raises(ValueError, match="stability = False"):
        with_jenkins_stability(system, stable)


def test_arnoldi_gives_the_largest_multipliers_of_the_dense_solver():
    """A random modal model (R = 8, 40 contacts with random two-dimensional tangent maps) on
    an orbit where about half the contacts slip: the ``2R + ARNOLDI_EXTRA`` largest
    multipliers of the march as an operator equal the dense ones."""
    from mbs_models.steady_state.examples import synthetic_contact_system

    base = synthetic_contact_system(8, 40, seed=1)
    rng = np.random.default_rng(4)
    maps = rng.normal(size=(2, 40, 8))
    maps /= np.linalg.norm(maps, axis=2, keepdims=True)
    normal = base.law.evaluate(base.approach0_m[None], np.zeros((1, 40)))[1][0]
    system = dataclasses.replace(base, friction=ElasticCoulombFriction(maps, 0.1, 0.8 * normal))
    q = np.zeros((7, 8))
    q[1:] = rng.normal(size=(6, 8)) * 2e-7 / np.arange(1, 7)[:, None]
    omega = 2.0 * math.pi * 500.0
    dense = jenkins_floquet(system, q, omega, 3, 64, solver="dense")
    arnoldi = jenkins_floquet(system, q, omega, 3, 64, solver="arnoldi")
    assert 10 <= dense.slipping_contacts < 40 and dense.neutral_count == 2 * (40 - dense.slipping_contacts)
    count = arnoldi.multipliers.size
    assert count == 16 + ARNOLDI_EXTRA and dense.multipliers.size == 16 + 2 * dense.slipping_contacts
    np.testing.assert_allclose(np.abs(arnoldi.multipliers), np.abs(dense.multipliers[:count]), rtol=0, atol=1e-9)
    assert arnoldi.stable == dense.stable and "Arnoldi" in arnoldi.method


def test_the_prsa_reduced_design_stuck_is_the_monodromy_with_the_stuck_springs():
    """The reduced design's axial system with friction (mu = 0.1, ``prsa hbm``'s reduction),
    on its 1 N stuck linear response about the static state: every contact sticks, so the
    multipliers are those of :func:`monodromy_matrix` with ``K + sum_a T_a^T k_t T_a`` and no
    friction (1e-10), with 2 neutral ones per contact (220)."""
    from comparisons.frf.spec import model_options, plan_run
    from comparisons.hbm.friction import friction_reduction, with_friction
    from comparisons.hbm.solve import HBMSpec, sensor_rows
    from comparisons.hbm.static_state import harmonic_balance_system
    from mbs_models.contact_system import contact_system
    from mbs_models.linear import build_linear_model
    from mbs_models.steady_state import linearise
    from tests.reduced import REDUCED

    spec = HBMSpec(friction_coefficient=0.1)
    plans, _ = plan_run(REDUCED, spec.frf_spec())
    model = build_linear_model(REDUCED, model_options(spec.frf_spec()))
    rows = sensor_rows(model, plans[-1], spec.frf_spec().force_z_m)
    nominal = with_friction(contact_system(model, *rows), model, 0.1, spec.friction_velocity_m_per_s)
    full, _ = harmonic_balance_system(REDUCED, model, *rows, nominal=nominal)
    system = friction_reduction(full, spec.reduction, model).system
    maps, k_t = system.friction.tangent_maps, system.friction.tangential_stiffness_n_per_m
    springs = sum(maps[a].T @ (k_t[:, None] * maps[a]) for a in range(2))
    linear = linearise(system)
    omega = 2.0 * math.pi * 470.0
    response = np.linalg.solve(linear.stiffness_matrix + springs - omega**2 * system.mass_matrix
                               + 1j * omega * linear.damping_matrix, system.excitation_shape.astype(complex))
    q = np.zeros((7, system.coordinate_count))
    q[0], q[1], q[2] = linear.static_q, response.real, -response.imag
    result = jenkins_floquet(system, q, omega, 3, 32)
    assert result.neutral_count == 2 * system.contact_count and result.slipping_contacts == 0
    stuck = dataclasses.replace(system, stiffness_matrix=system.stiffness_matrix + springs, friction=None)
    expected = scipy.linalg.eigvals(monodromy_matrix(stuck, q, omega, 3, 32))
    np.testing.assert_allclose(np.sort_complex(result.multipliers), np.sort_complex(expected), rtol=0, atol=1e-10)
    assert result.stable and result.max_abs_multiplier < 1.0


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"solver": "qr"}, "solver"),
    ({"time_samples": 4}, "time_samples"),
    ({"tolerance": -1.0}, "tolerance"),
    ({"samples_per_step": 0}, "samples_per_step"),
])
def test_bad_input_names_the_parameter(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        jenkins_floquet(oscillator(), np.zeros(7), OMEGA, 3, **kwargs)


def test_the_regularised_law_is_refused():
    system = dataclasses.replace(oscillator(), friction=ContactFriction(np.array([[[1.0]], [[0.0]]]), [0.1], 1e-4))
    with pytest.raises(ValueError, match="regularised"):
        jenkins_floquet(system, np.zeros(7), OMEGA, 3)


class NewmarkMarch:
    """An independent nonlinear march of a :class:`ContactSystem` with Jenkins friction, for
    finite-difference period maps: Newmark's average acceleration (trapezoidal) with
    ``steps`` steps a period, the return map at every step (implicit, as
    :mod:`comparisons.hbm.friction_check`), copies of the state marched together (axis 0),
    Newton with the first copy's consistent tangent."""

    def __init__(self, system: ContactSystem, omega: float, amplitude: float, steps: int) -> None:
        self.system, self.omega, self.amplitude, self.steps = system, omega, amplitude, steps
        friction = system.friction
        self.maps, self.mu, self.k_t = friction.tangent_maps, friction.coefficient, friction.tangential_stiffness_n_per_m
        self.dt = 2.0 * math.pi / omega / steps
        self.a0, self.a1 = 4.0 / self.dt**2, 2.0 / self.dt
        rows = (system.gap_map, self.maps[0], self.maps[1])
        self.outer = {(i, j): (rows[i][:, :, None] * rows[j][:, None, :]).reshape(rows[0].shape[0], -1)
                      for i in range(3) for j in range(3)}

    def _external(self, k: int) -> np.ndarray:
        s = self.system
        return s.static_force_n + s.excitation_shape * (self.amplitude * math.cos(2.0 * math.pi * k / self.steps))

    def _forces(self, q, v, f_old, s_old):
        s = self.system
        delta = s.approach0_m + q @ s.gap_map.T
        both, k_both, r_both = s.law.evaluate(np.concatenate([delta, delta]),
                                              np.concatenate([v @ s.gap_map.T, np.zeros_like(delta)]))
        copies = delta.shape[0]
        force, k_d, k_r = both[:copies], k_both[:copies], r_both[:copies]
        normal, k_n = both[copies:], k_both[copies:]
        trial = f_old + self.k_t * (np.einsum("anr,cr->can", self.maps, q) - s_old)
        size = np.hypot(trial[:, 0], trial[:, 1])
        limit = self.mu * np.maximum(normal, 0.0)
        slides = size > limit
        f = trial * np.where(slides, limit / np.where(slides, size, 1.0), 1.0)[:, None]
        generalised = force @ s.gap_map + f[:, 0] @ self.maps[0] + f[:, 1] @ self.maps[1]
        return generalised, f, (k_d[0], k_r[0], k_n[0], trial[0], size[0], limit[0], slides[0])

    def _tangent(self, parts) -> np.ndarray:
        s, r = self.system, self.system.coordinate_count
        k_d, k_r, k_n, trial, size, limit, slides = parts
        jacobian = self.a0 * s.mass_matrix + self.a1 * s.damping_matrix + s.stiffness_matrix
        jacobian = jacobian + ((k_d + self.a1 * k_r) @ self.outer[(0, 0)]).reshape(r, r)
        u = trial / np.where(size > 0.0, size, 1.0)
        ratio = np.where(slides, limit / np.where(slides, size, 1.0), 1.0)
        for i in range(2):
            for j in range(2):
                weight = self.k_t * ratio * ((i == j) - np.where(slides, u[i] * u[j], 0.0))
                jacobian = jacobian + (weight @ self.outer[(1 + i, 1 + j)]).reshape(r, r)
            weight = np.where(slides & (limit > 0.0), self.mu * k_n * u[i], 0.0)
            jacobian = jacobian + (weight @ self.outer[(1 + i, 0)]).reshape(r, r)
        return jacobian

    def period(self, q, v, f):
        """One period from ``t = 0`` for the copies ``q, v`` (C, R), ``f`` (C, 2, n_c): the
        state after it and the contacts that slid (in the first copy)."""
        s = self.system
        force = s.law.evaluate(s.approach0_m + q @ s.gap_map.T, v @ s.gap_map.T)[0]
        generalised = force @ s.gap_map + f[:, 0] @ self.maps[0] + f[:, 1] @ self.maps[1]  # f: the state
        acc = np.linalg.solve(s.mass_matrix, (self._external(0) - v @ s.damping_matrix.T - q @ s.stiffness_matrix.T
                                              - generalised).T).T
        slid = np.zeros(s.contact_count, dtype=bool)
        scale = float(np.abs(q).max())
        for k in range(self.steps):
            s_old = np.einsum("anr,cr->can", self.maps, q)
            q_new = q + self.dt * v + 0.25 * self.dt**2 * acc
            for iteration in range(40):
                v_new = self.a1 * (q_new - q) - v
                acc_new = self.a0 * (q_new - q) - (4.0 / self.dt) * v - acc
                generalised, f_new, parts = self._forces(q_new, v_new, f, s_old)
                residual = (acc_new @ s.mass_matrix.T + v_new @ s.damping_matrix.T + q_new @ s.stiffness_matrix.T
                            + generalised - self._external(k + 1))
                if iteration % 3 == 0:
                    factor = scipy.linalg.lu_factor(self._tangent(parts))
                step = scipy.linalg.lu_solve(factor, residual.T).T
                q_new = q_new - step
                if np.abs(step).max() <= 1e-13 * scale:
                    break
            v_new = self.a1 * (q_new - q) - v
            acc = self.a0 * (q_new - q) - (4.0 / self.dt) * v - acc
            _, f_new, parts = self._forces(q_new, v_new, f, s_old)
            slid |= parts[6]
            q, v, f = q_new, v_new, f_new
        return q, v, f, slid

    def multipliers(self, q, v, f, relative: float = 1e-6, stiffness: np.ndarray | None = None):
        """Eigenvalues of the central-difference period map about ``(q, v, f)`` (one copy),
        by descending magnitude; the contacts stuck over the period are perturbed without a
        slider offset (``df = k_t T dq``), so their neutral multipliers are left out.  With
        ``stiffness`` (R, R) also the eigenvectors' kinetic shares (as
        :attr:`JenkinsFloquet.kinetic_share`)."""
        _, _, _, slid = self.period(q[None], v[None], f[None])
        stuck, tracked = ~slid, np.flatnonzero(slid)
        r, n = self.system.coordinate_count, 2 * self.system.coordinate_count + 2 * tracked.size
        size_q = relative * float(np.abs(q).max())
        steps = np.concatenate([np.full(r, size_q), np.full(r, size_q * self.omega),
                                np.full(2 * tracked.size, relative * float(np.abs(f).max()))])
        qq, vv, ff = (np.repeat(x[None], 2 * n, axis=0) for x in (q, v, f))
        for j in range(n):
            for copy, sign in ((2 * j, 1.0), (2 * j + 1, -1.0)):
                e = sign * steps[j]
                if j < r:
                    qq[copy, j] += e
                    ff[copy][:, stuck] += self.k_t[stuck] * self.maps[:, stuck, j] * e
                elif j < 2 * r:
                    vv[copy, j - r] += e
                else:
                    a, i = divmod(j - 2 * r, tracked.size)
                    ff[copy, a, tracked[i]] += e
        q2, v2, f2, _ = self.period(qq, vv, ff)
        out = np.concatenate([q2, v2, f2[:, 0][:, tracked], f2[:, 1][:, tracked]], axis=1)
        monodromy = ((out[0::2] - out[1::2]) / (2.0 * steps[:, None])).T
        values, vectors = np.linalg.eig(monodromy)
        order = np.argsort(-np.abs(values))
        if stiffness is None:
            return values[order]
        vectors = vectors[:, order]
        kinetic = np.abs(np.einsum("ik,ij,jk->k", vectors[r : 2 * r].conj(), self.system.mass_matrix,
                                   vectors[r : 2 * r]))
        potential = np.abs(np.einsum("ik,ij,jk->k", vectors[:r].conj(), stiffness, vectors[:r]))
        sliders = (np.abs(vectors[2 * r :]) ** 2 / np.tile(self.k_t[tracked], 2)[:, None]).sum(axis=0)
        return values[order], kinetic / (kinetic + potential + sliders)


@pytest.mark.slow
def test_normal_coupling_and_two_dimensional_slip_against_a_newmark_period_map():
    """Two coordinates: x along t_1, y the contact's normal (N varies by about 10 %: the slip
    force's ``mu u dN`` term) and along t_2 (a two-dimensional slip path); the HB solution
    (H = 12, N_t = 512) against the finite-difference period map of the Newmark march
    (4096 steps, its trapezoidal phase error about 3e-4 here) from the HB state settled for
    3 periods: the largest pair within 1.5e-3 (measured 6e-4; about 1.5 min)."""
    from comparisons.hbm.friction_check import hb_start_state

    delta0 = (NORMAL / 1e7) ** (2.0 / 3.0)
    friction = ElasticCoulombFriction(np.array([[[1.0, 0.0]], [[0.0, 0.4]]]), [MU], [K_T])
    system = ContactSystem(np.eye(2), np.diag([0.5, 0.8]), np.diag([STIFFNESS, (2.0 * math.pi * 30.0) ** 2]),
                           [[0.0, 1.0]], [delta0], [0.0, 0.0], [1.0, 1.0], [1.0, 0.0], ViscousHertz([1e7], [0.0]),
                           friction=friction)
    omega, force, harmonics = 2.0 * math.pi * 12.0, 1.5, 12
    solution = solve_periodic(system, omega, force, harmonics, 512)
    assert solution.converged
    result = jenkins_floquet(system, solution.coefficients, omega, harmonics, 512)
    assert result.slipping_contacts == 1 and result.neutral_count == 0
    march = NewmarkMarch(system, omega, force, 4096)
    q, v, f = (x[None] for x in hb_start_state(system, FourierBasis.build(harmonics, 512), solution.coefficients,
                                               omega, force))
    for _ in range(3):
        q, v, f, _ = march.period(q, v, f)
    reference = march.multipliers(q[0], v[0], f[0])
    assert np.max(np.abs(np.sort_complex(result.multipliers[:2]) - np.sort_complex(reference[:2]))) < 1.5e-3
    assert abs(result.multipliers[4]) < 1e-12 and abs(reference[4]) < 1e-5


@pytest.mark.slow
def test_prsa_reduced_design_against_a_newmark_period_map():
    """The reduced design's axial mode at 55 N, mu = 0.1, H = 3, N_t = 32, at 481 Hz (8 % of
    the normal force sliding, 55 of the 110 contacts slip at some sample): the
    finite-difference period map of the Newmark march (256 steps a period, settled 10
    periods from the HB state).  The largest multipliers are quasi-static (a slider's
    memory across its slip: 1 - 5e-5), then vibrations; mine on the HB's own 32 samples
    against the reference: the quasi-static one within 2e-5, the three largest vibration
    magnitudes within 2e-3 (measured 7e-4; the phases of the stiff modes are Newmark's
    to ``(omega h)^2 / 12 omega T``: 0.4 rad at 5.3 kHz, so magnitudes are compared); ~1 min."""
    from comparisons.hbm.friction_check import hb_start_state
    from comparisons.hbm.solve import HBMSpec, run_hbm
    from tests.reduced import REDUCED

    spec = HBMSpec(modes=2, amplitudes_n=(55.0,), harmonics=3, band_hz=(474.0, 481.0), backbones=False,
                   friction_coefficient=0.1)
    result = run_hbm(REDUCED, spec)
    hb, system = result.branches[-1], result.systems[2].system
    i = hb.branch.omega_rad_s.size - 1
    omega, q = float(hb.branch.omega_rad_s[i]), hb.branch.coefficients[i]
    mine = jenkins_floquet(system, q, omega, 3, hb.branch.time_samples)
    assert mine.stable and mine.slipping_contacts > 40 and mine.neutral_count == 2 * (110 - mine.slipping_contacts)
    march = NewmarkMarch(system, omega, hb.amplitude_n, 256)
    state = tuple(x[None] for x in hb_start_state(system, FourierBasis.build(3, hb.branch.time_samples), q, omega,
                                                  hb.amplitude_n))
    for _ in range(10):
        *state, _ = march.period(*state)
    from mbs_models.steady_state.jenkins_stability import _step_data

    stiffness = _step_data(system, q.reshape(7, -1), omega, 3, hb.branch.time_samples, 8, True).stiffness
    reference, share = march.multipliers(*(x[0] for x in state), stiffness=stiffness)
    assert abs(abs(reference[0]) - mine.max_abs_multiplier) < 2e-5
    assert mine.kinetic_share[0] < VIBRATION_SHARE and share[0] < VIBRATION_SHARE  # quasi-static
    assert 1.0 - mine.max_abs_multiplier < 1e-3
    vibration, expected = np.abs(mine.vibration[:3]), np.abs(reference[share >= VIBRATION_SHARE][:3])
    assert np.all(vibration > 0.9)
    np.testing.assert_allclose(vibration, expected, rtol=0, atol=2e-3)
