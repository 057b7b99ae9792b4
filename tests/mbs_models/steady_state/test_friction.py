"""Regularised Coulomb friction at the contacts (mbs_models/steady_state/friction.py).

Model of most tests: a 2-DOF system, ``x`` tangential on a spring ``k`` (f_n = 10 Hz,
1 kg) and ``y`` normal on a preloaded Hertz contact (static force N0 = 10 N), friction
``f = -mu N(delta) x' / sqrt(x'^2 + v_e^2)`` along ``T1 = [1, 0]`` (``T2 = 0``).  The
friction force does not act on ``y``, so ``y`` stays at its static position and
``N = N0``: the ``x`` equation is the 1-DOF friction oscillator

    m x'' + c x' + k x + mu N0 x' / sqrt(x'^2 + v_e^2) = F0 cos(Omega t).

References (all independent of the solver):

* first harmonic (equivalent linearisation, Den Hartog 1931, Trans. ASME 53 APM-53-9):
  with H = 1 the HB is the describing-function balance
  ``(k - m Omega^2)^2 X^2 + (c Omega X + F1)^2 = F0^2``, ``F1 = mu N I(v_e / (Omega X))``,
  where ``I(eps) = (1/pi) int_0^2pi sin^2 / sqrt(sin^2 + eps^2)`` is the regularised
  law's describing function, in closed form with complete elliptic integrals
  (``I = (4/pi) (a E(m) - eps^2 K(m) / a)``, ``a^2 = 1 + eps^2``, ``m = 1 / a^2``) and
  ``I -> 4/pi`` (Coulomb) as ``eps -> 0``;
* the periodic orbit of the ODE by shooting (scipy DOP853 with the variational
  equations, Newton on the initial state from rest);
* energy: Coulomb's ``4 mu N X`` per cycle, the viscous ``pi c Omega X^2``, and the
  exact energy balance of the Galerkin solution (input ``pi F0 b_1`` = dissipation);
* Liouville's formula for the Floquet exponents (``sum Re lambda = -(1/T) int tr(M^-1 C_t)``)
  and the eigenvalues of the linear system in the viscous limit ``v_e >> |v|``;
* a variational integration of the linearisation written here (complex-step
  derivatives of an independent implementation of the law) for the monodromy matrix.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar
from scipy.special import ellipe, ellipk

from contact_laws import ContactLawSet
from mbs_models.steady_state import (
    ContactFriction,
    ContactSystem,
    FourierBasis,
    ViscousHertz,
    dissipated_energy_j,
    frequency_response,
    hb_residual,
    solve_periodic,
)
from mbs_models.steady_state.monodromy import monodromy_matrix
from mbs_models.steady_state.stability import floquet_stability, fold_into_strip

MASS_KG = 1.0
STIFFNESS_N_PER_M = (2.0 * math.pi * 10.0) ** 2 * MASS_KG  # f_n = 10 Hz
WN_RAD_S = math.sqrt(STIFFNESS_N_PER_M / MASS_KG)
NORMAL_N = 10.0
HERTZ_N_PER_M1P5 = 3.0e6
APPROACH0_M = (NORMAL_N / HERTZ_N_PER_M1P5) ** (2.0 / 3.0)  # static: k delta0^1.5 = N0
NORMAL_RAD_S = math.sqrt(1.5 * NORMAL_N / APPROACH0_M / MASS_KG)  # y on the Hertz tangent, 41 Hz


def two_dof(mu: float, v_e: float, zeta: float = 0.0) -> ContactSystem:
    """The module's 2-DOF model; ``zeta`` the modal damping ratio of x."""
    friction = ContactFriction(np.array([[[1.0, 0.0]], [[0.0, 0.0]]]), [mu], v_e)
    c = 2.0 * zeta * math.sqrt(STIFFNESS_N_PER_M * MASS_KG)
    return ContactSystem(MASS_KG * np.eye(2), np.diag([c, 0.0]), np.diag([STIFFNESS_N_PER_M, 0.0]), [[0.0, 1.0]],
                         [APPROACH0_M], [0.0, NORMAL_N], [1.0, 0.0], [1.0, 0.0],
                         ViscousHertz([HERTZ_N_PER_M1P5], [0.0]), friction=friction)


def describing(eps: float) -> float:
    """``I(eps) = (1/pi) int_0^2pi sin^2 t / sqrt(sin^2 t + eps^2) dt`` (module docstring)."""
    a2 = 1.0 + eps * eps
    return 4.0 / math.pi * (math.sqrt(a2) * ellipe(1.0 / a2) - eps * eps * ellipk(1.0 / a2) / math.sqrt(a2))


def first_harmonic_amplitude_closed(omega: float, force: float, mu: float, v_e: float, c: float = 0.0) -> float:
    """X of ``(k - m w^2)^2 X^2 + (c w X + mu N0 I(v_e / (w X)))^2 = F0^2`` (one root: the left side grows with X)."""
    def balance(x: float) -> float:
        return ((STIFFNESS_N_PER_M - MASS_KG * omega**2) ** 2 * x * x
                + (c * omega * x + mu * NORMAL_N * describing(v_e / (omega * x))) ** 2 - force**2)
    return brentq(balance, 1e-9, 1.0, xtol=1e-16, rtol=1e-14)


def coulomb_deficit(eps: float) -> float:
    """``1 - I(eps) / (4/pi) = (eps^2 / 2) (ln(4 / eps) - 1/2) + O(eps^4 ln eps)`` (expansion of E, K at m -> 1)."""
    return 0.5 * eps * eps * (math.log(4.0 / eps) - 0.5)


# ---------------------------------------------------------------------------------------
# 1. first harmonic: Den Hartog's equivalent linearisation


DEN_HARTOG = {"mu": 0.3, "v_e": 1e-3, "force": 5.0, "samples": 2048}  # 4 mu N / pi = 3.82 N < F0


def den_hartog_solutions():
    p = DEN_HARTOG
    system = two_dof(p["mu"], p["v_e"])
    for f_hz in (7.0, 8.5, 11.5, 13.0):  # below and above resonance (undamped: not at it)
        omega = 2.0 * math.pi * f_hz
        sol = solve_periodic(system, omega, p["force"], harmonics=1, time_samples=p["samples"])
        assert sol.converged, sol.message
        yield omega, sol.coefficient_matrix()


def test_first_harmonic_amplitude_is_den_hartogs():
    """H = 1 is the equivalent linearisation: X = sqrt(F0^2 - (4 mu N / pi)^2) / |k - m w^2|.

    Tolerance 1e-3: the regularisation lowers the describing function by
    ``d = (eps^2/2)(ln(4/eps) - 1/2)`` (eps = v_e / V <= 0.015 here, d <= 6e-4), which
    raises X by ``Fd^2 / (F0^2 - Fd^2) d`` (1.4 d); no damping on x (exact closed form).
    The sampling is resolved (eps N_t >= 11: the rectangle rule converges like
    exp(-eps N_t)), so against the regularised closed form the HB is exact to 1e-6
    (measured <= 6e-8), and the deviation from Den Hartog is the predicted 1.4 d.
    """
    p = DEN_HARTOG
    fd = 4.0 * p["mu"] * NORMAL_N / math.pi
    for omega, q in den_hartog_solutions():
        x_hb = math.hypot(q[1, 0], q[2, 0])
        x_den_hartog = math.sqrt(p["force"] ** 2 - fd**2) / abs(STIFFNESS_N_PER_M - MASS_KG * omega**2)
        x_regularised = first_harmonic_amplitude_closed(omega, p["force"], p["mu"], p["v_e"])
        eps = p["v_e"] / (omega * x_hb)
        assert eps < 0.015 and eps * p["samples"] > 10.0
        assert abs(x_hb / x_den_hartog - 1.0) < 1e-3
        assert abs(x_hb / x_regularised - 1.0) < 1e-6
        predicted = fd**2 / (p["force"] ** 2 - fd**2) * coulomb_deficit(eps)
        assert x_hb / x_den_hartog - 1.0 == pytest.approx(predicted, rel=0.02)
        assert np.max(np.abs(q[:, 1])) < 1e-15  # the normal coordinate stays static


def test_first_harmonic_phase_lags_by_the_friction_angle():
    """x = a cos + b sin: the friction lag is ``sin(phi) = b / X = F1 / F0 > 0`` (the force
    does positive work pi F0 b against friction) and ``a = (k - m w^2) X^2 / F0``; F1 the
    regularised describing function (1e-6), 4 mu N / pi within 1e-3 (as the amplitude)."""
    p = DEN_HARTOG
    for omega, q in den_hartog_solutions():
        a, b = q[1, 0], q[2, 0]
        x = math.hypot(a, b)
        f1 = p["mu"] * NORMAL_N * describing(p["v_e"] / (omega * x))
        assert b / x == pytest.approx(f1 / p["force"], rel=1e-6)
        assert a == pytest.approx((STIFFNESS_N_PER_M - MASS_KG * omega**2) * x * x / p["force"], rel=1e-6)
        assert b / x == pytest.approx(4.0 * p["mu"] * NORMAL_N / (math.pi * p["force"]), rel=1e-3)


# ---------------------------------------------------------------------------------------
# 2. a second solver: the periodic orbit of the ODE by shooting


SHOOTING = {"mu": 0.1, "v_e": 5e-3, "zeta": 0.02, "force": 5.0}


def shooting_orbit(omega: float, force: float, c: float, mu: float, v_e: float) -> np.ndarray:
    """``(x(0), x'(0))`` of the T-periodic orbit of the 1-DOF friction oscillator (module
    docstring): Newton on ``y(T) - y(0)`` with the monodromy from the variational
    equations, DOP853 (rtol 1e-10), from rest."""
    k, m, friction = STIFFNESS_N_PER_M, MASS_KG, mu * NORMAL_N
    period = 2.0 * math.pi / omega

    def rhs(t, y):
        x, v, p11, p12, p21, p22 = y
        s = math.sqrt(v * v + v_e * v_e)
        dv = -(c + friction * v_e * v_e / s**3) / m  # d(acceleration)/dv
        acc = (force * math.cos(omega * t) - c * v - k * x - friction * v / s) / m
        return [v, acc, p21, p22, -k / m * p11 + dv * p21, -k / m * p12 + dv * p22]

    y = np.zeros(2)
    for _ in range(12):
        shot = solve_ivp(rhs, (0.0, period), [y[0], y[1], 1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-10,
                         atol=1e-13)
        gap = shot.y[:2, -1] - y
        y = y - np.linalg.solve(shot.y[2:, -1].reshape(2, 2) - np.eye(2), gap)
        if np.max(np.abs(gap)) < 1e-12 * max(1e-3, float(np.max(np.abs(y)))):
            return y
    raise AssertionError("shooting did not converge")


@pytest.mark.parametrize("f_hz", [7.0, 10.0])
def test_harmonic_balance_against_shooting(f_hz):
    """H = 9 against the orbit of the ODE by shooting, off resonance (7 Hz: V / v_e = 21)
    and at resonance (10 Hz).  First harmonic (complex) within 3e-3 X and the waveform
    within 5e-3 max|x|; the H = 9 error is below the H = 5 one (measured, first harmonic
    H = 9 / H = 5: 1.2e-3 / 3.1e-3 at 7 Hz, 1.3e-4 / 2.4e-4 at 10 Hz; waveform at H = 9:
    1.4e-3, 1.3e-4; the friction force is nearly a square wave, so the truncation error
    falls slowly with H)."""
    p = SHOOTING
    system = two_dof(p["mu"], p["v_e"], p["zeta"])
    c = float(system.damping_matrix[0, 0])
    omega = 2.0 * math.pi * f_hz
    y0 = shooting_orbit(omega, p["force"], c, p["mu"], p["v_e"])
    n = 256
    times = np.arange(n) * (2.0 * math.pi / omega) / n

    def rhs(t, y):
        v = y[1]
        return [v, (p["force"] * math.cos(omega * t) - c * v - STIFFNESS_N_PER_M * y[0]
                    - p["mu"] * NORMAL_N * v / math.sqrt(v * v + p["v_e"] ** 2)) / MASS_KG]

    x_ode = solve_ivp(rhs, (0.0, times[-1]), y0, method="DOP853", rtol=1e-11, atol=1e-14, t_eval=times).y[0]
    z_ode = 2.0 / n * np.sum(x_ode * np.exp(-1j * omega * times))  # a_1 - i b_1
    errors = {}
    for harmonics in (5, 9):
        sol = solve_periodic(system, omega, p["force"], harmonics=harmonics, time_samples=1024)
        assert sol.converged, sol.message
        q = sol.coefficient_matrix()[:, 0]
        errors[harmonics] = abs(complex(q[1], -q[2]) - z_ode) / abs(z_ode)
        if harmonics == 9:
            basis = FourierBasis.build(9, n)
            x_hb = basis.synthesis @ q
            assert np.max(np.abs(x_hb - x_ode)) < 5e-3 * np.max(np.abs(x_ode))
    assert errors[9] < 3e-3
    assert errors[9] <= errors[5]


# ---------------------------------------------------------------------------------------
# 3. energy dissipated per period


def friction_energy(system: ContactSystem, harmonics: int, samples: int, q: np.ndarray, omega: float,
                    force: float) -> float:
    ev = hb_residual(system, FourierBasis.build(harmonics, samples), q.ravel(), omega, force, jacobian=False)
    return dissipated_energy_j(ev.samples.friction_force_n, ev.samples.slip_m_per_s, 2.0 * math.pi / omega)


def test_dissipated_energy_coulomb_and_viscous_limits():
    """Per period from the HB samples:

    * V >> v_e (H = 1 solutions of the Den Hartog test): ``4 mu N X`` within 1e-3 (the
      deficit d of the describing function, <= 6e-4) and exactly the regularised
      ``pi mu N X I(eps)`` (1e-8, measured <= 2e-10: the sampled integral is converged);
    * V >> v_e, H = 9 at resonance (V / v_e = 300): Coulomb's ``mu N int |v| dt`` =
      ``2 mu N (max x - min x)`` for a motion that reverses twice a period, within 1e-3;
    * V << v_e (v_e = 1 m/s, V = 3.5e-4 m/s): the viscous ``pi (mu N / v_e) w X^2``, within
      1e-6 (the correction is ``3 / (8 eps^2)`` ~ 5e-8).
    """
    p = DEN_HARTOG
    system = two_dof(p["mu"], p["v_e"])
    for omega, q in den_hartog_solutions():
        x = math.hypot(q[1, 0], q[2, 0])
        energy = friction_energy(system, 1, p["samples"], q, omega, p["force"])
        assert energy == pytest.approx(4.0 * p["mu"] * NORMAL_N * x, rel=1e-3)
        regularised = math.pi * p["mu"] * NORMAL_N * x * describing(p["v_e"] / (omega * x))
        assert energy == pytest.approx(regularised, rel=1e-8)

    s = SHOOTING
    system = two_dof(s["mu"], s["v_e"], s["zeta"])
    sol = solve_periodic(system, WN_RAD_S, s["force"], harmonics=9, time_samples=1024)
    assert sol.converged
    q = sol.coefficient_matrix()
    path = FourierBasis.build(9, 8192).synthesis @ q[:, 0]
    travel = 2.0 * (path.max() - path.min())
    assert sol.response_amplitude * WN_RAD_S / s["v_e"] > 100.0
    assert friction_energy(system, 9, 1024, q, WN_RAD_S, s["force"]) == pytest.approx(
        s["mu"] * NORMAL_N * travel, rel=1e-3)

    mu, v_e, force, omega = 0.3, 1.0, 0.01, 2.0 * math.pi * 8.0
    system = two_dof(mu, v_e)
    sol = solve_periodic(system, omega, force, harmonics=1, time_samples=64)
    assert sol.converged
    q = sol.coefficient_matrix()
    x = math.hypot(q[1, 0], q[2, 0])
    assert omega * x / v_e < 1e-3
    viscous = math.pi * (mu * NORMAL_N / v_e) * omega * x * x
    assert friction_energy(system, 1, 64, q, omega, force) == pytest.approx(viscous, rel=1e-6)


def test_energy_balance_of_the_periodic_solution():
    """The Galerkin solution balances energy exactly (the velocity lies in the trial
    space and the AFT projection is exact on it): the force's work ``pi F0 b_1`` equals
    the friction's dissipation from the samples plus the viscous ``pi c w sum h^2
    (a_h^2 + b_h^2)`` (1e-9), and the friction does dissipate (> 0)."""
    cases = [(DEN_HARTOG, 0.0, 1, DEN_HARTOG["samples"], 2.0 * math.pi * 8.5),
             (SHOOTING, SHOOTING["zeta"], 9, 1024, 2.0 * math.pi * 7.0),
             (SHOOTING, SHOOTING["zeta"], 9, 1024, WN_RAD_S)]
    for p, zeta, harmonics, samples, omega in cases:
        system = two_dof(p["mu"], p["v_e"], zeta)
        sol = solve_periodic(system, omega, p["force"], harmonics=harmonics, time_samples=samples)
        assert sol.converged
        q = sol.coefficient_matrix()
        orders = np.arange(1, harmonics + 1)
        viscous = math.pi * system.damping_matrix[0, 0] * omega * np.sum(orders**2 * (q[1::2, 0] ** 2 + q[2::2, 0] ** 2))
        friction = friction_energy(system, harmonics, samples, q, omega, p["force"])
        work = math.pi * p["force"] * q[2, 0]
        assert friction > 0.0
        assert friction + viscous == pytest.approx(work, rel=1e-9)


# ---------------------------------------------------------------------------------------
# 4. analytic derivatives: two contacts, three coordinates, one contact opening


def three_coordinate_system(law_damping: float = 0.0, friction: bool = True,
                            hertz: tuple[float, float] = (3.0e7, 2.0e7)) -> ContactSystem:
    """Coordinates (u1, u2, y); two Hertz contacts (approach mostly y), both tangent maps
    non-zero and different per contact, mu = 0.2 and 0.35, v_e = 1 cm/s."""
    mass = np.array([[1.0, 0.1, 0.0], [0.1, 1.5, 0.05], [0.0, 0.05, 0.8]])
    stiffness = np.array([[4.0e3, -5.0e2, 0.0], [-5.0e2, 6.0e3, 1.0e2], [0.0, 1.0e2, 5.0e2]])
    tangents = np.array([[[1.0, 0.0, 0.1], [0.3, 1.0, 0.0]],
                         [[0.0, 0.5, 0.05], [1.0, -0.2, 0.3]]])
    return ContactSystem(
        mass_matrix=mass, damping_matrix=1e-3 * stiffness + 0.2 * np.eye(3), stiffness_matrix=stiffness,
        gap_map=[[0.01, 0.0, 1.0], [-0.2, 0.3, 1.0]], approach0_m=[5.0e-5, 2.0e-6], static_force_n=[0.0, 0.0, 20.0],
        excitation_shape=[1.0, 0.5, 0.0], output_row=[1.0, 0.0, 0.0],
        law=ViscousHertz(list(hertz), [law_damping]),
        friction=ContactFriction(tangents, [0.2, 0.35], 1e-2) if friction else None)


def three_coordinate_motion(harmonics: int = 3, closed: bool = False) -> np.ndarray:
    """A periodic motion (2H + 1, 3), not a solution: contact 0 closed throughout, contact 1
    open over part of the period (``closed``: both closed throughout), the slip speed of
    both contacts from 0.05 v_e to 7 v_e (u2 moves with u1, so the slip nearly stops)."""
    q = np.zeros((2 * harmonics + 1, 3))
    q[0] = [0.0, 0.0, 3.0e-4 if closed else 1.0e-6]
    q[1] = [1.0e-3, 2.0e-4, 1.5e-5]
    q[2] = [-3.0e-4, -6.0e-5, 5.0e-6]
    q[3] = [1.0e-4, 2.0e-5, 2.0e-6]
    q[4] = [4.0e-5, 8.0e-6, -3.0e-6]
    q[5:] = [1.0e-5, 2.0e-6, 1.0e-5]
    return q


@pytest.mark.parametrize("law_damping", [0.0, 50.0])
def test_jacobian_and_d_omega_by_finite_differences(law_damping):
    """Central differences (h = 1e-9 m, 1e-4 rad/s) of the residual with friction minus
    the residual without: the friction part of dR/dQ and dR/dOmega, relative error
    < 1e-6 of its largest entry (measured ~1e-9; h^2 error and round-off are both far
    below).  With and without law damping (the crossing correction)."""
    harmonics, omega, force = 3, 2.0 * math.pi * 9.0, 2.0
    basis = FourierBasis.build(harmonics, 128)
    with_f, without = three_coordinate_system(law_damping), three_coordinate_system(law_damping, friction=False)
    q = three_coordinate_motion(harmonics).ravel()
    ev = hb_residual(with_f, basis, q, omega, force)
    delta = ev.samples.approach_m
    assert delta[:, 0].min() > 0.0 and delta[:, 1].min() < 0.0 < delta[:, 1].max()
    speed = np.hypot(ev.samples.slip_m_per_s[0], ev.samples.slip_m_per_s[1])
    assert np.all(speed.min(axis=0) < 0.05 * 1e-2) and np.all(speed.max(axis=0) > 7.0 * 1e-2)
    ev0 = hb_residual(without, basis, q, omega, force)
    jac_f, d_omega_f = ev.jacobian - ev0.jacobian, ev.d_omega - ev0.d_omega

    def friction_residual(x, w):
        return (hb_residual(with_f, basis, x, w, force, jacobian=False).residual
                - hb_residual(without, basis, x, w, force, jacobian=False).residual)

    h = 1e-9
    numeric = np.empty_like(jac_f)
    for i in range(q.size):
        step = np.zeros_like(q)
        step[i] = h
        numeric[:, i] = (friction_residual(q + step, omega) - friction_residual(q - step, omega)) / (2.0 * h)
    assert np.max(np.abs(numeric - jac_f)) < 1e-6 * np.max(np.abs(jac_f))
    # both parts matter: through the slip (Omega B (D x I)) and through N' (the rest)
    through_slip = omega * (ev.rate_matrix - ev0.rate_matrix) @ np.kron(basis.derivative, np.eye(3))
    assert np.max(np.abs(through_slip)) > 0.1 * np.max(np.abs(jac_f))
    assert np.max(np.abs(jac_f - through_slip)) > 0.01 * np.max(np.abs(jac_f))
    dw = 1e-4
    numeric_w = (friction_residual(q, omega + dw) - friction_residual(q, omega - dw)) / (2.0 * dw)
    assert np.max(np.abs(numeric_w - d_omega_f)) < 1e-6 * np.max(np.abs(d_omega_f))


# ---------------------------------------------------------------------------------------
# 5. stability: Hill, monodromy, closed forms


STABILITY = {"mu": 0.1, "v_e": 2e-2, "zeta": 0.02, "force": 5.0, "harmonics": 9, "samples": 1024}


def mean_friction_damping(q: np.ndarray, omega: float, mu: float, v_e: float) -> float:
    """``(1/T) int mu N v_e^2 / (v^2 + v_e^2)^1.5 dt`` on the HB motion (2^14 samples): the
    mean of d(friction)/d(x') of the 1-DOF law, written here."""
    fine = FourierBasis.build((q.shape[0] - 1) // 2, 2**14)
    v = omega * (fine.synthesis @ (fine.derivative @ q))[:, 0]
    return float(np.mean(mu * NORMAL_N * v_e**2 / (v * v + v_e * v_e) ** 1.5))


@pytest.mark.parametrize("f_hz", [7.0, 10.0, 13.0])
def test_floquet_exponents_hill_monodromy_and_liouville(f_hz):
    """The linearisation is block-triangular (friction acts on x, and depends on y only
    through N'): y keeps the exponents +-i w_y (folded), x has ``m y'' + (c + c_f(t)) y'
    + k y = 0``, whose two exponents sum to ``-(c + <c_f>) / m`` (Liouville) and, as a
    complex pair (7 and 13 Hz), have both that half as real part.

    7 and 13 Hz (V / v_e = 5 and 7): the monodromy (default N = 32, and N = 128) within
    1e-6 of the closed form (measured <= 2e-9: c_f(t) is smooth at this v_e), Hill (H = 9)
    within 2e-3 (measured 6e-4: the perturbation basis truncates c_f(t)).  At resonance
    (10 Hz, V / v_e = 74) the pair is real and splits by +-15 %, and c_f(t) has narrow
    peaks: the sums meet Liouville within 1e-6 for N = 128 (measured 1e-7), 2e-3 for
    Hill and the default N = 32 (6e-6, 4e-4); per exponent Hill agrees with N = 128
    within 1e-3 (measured 3e-5) and N = 32 within 5e-3 (1.8e-3).  Both methods keep y's
    pair on the imaginary axis (1e-9 Omega) at the folded w_y (1e-6 Omega).
    """
    p = STABILITY
    system = two_dof(p["mu"], p["v_e"], p["zeta"])
    omega = 2.0 * math.pi * f_hz
    basis = FourierBasis.build(p["harmonics"], p["samples"])
    sol = solve_periodic(system, omega, p["force"], harmonics=p["harmonics"], time_samples=p["samples"])
    assert sol.converged
    ev = hb_residual(system, basis, sol.coefficients, omega, p["force"])
    results = {
        "hill": floquet_stability(system, basis, ev, sol.coefficients, omega, method="hill"),
        "monodromy": floquet_stability(system, basis, None, sol.coefficients, omega, method="monodromy"),
        "monodromy 128": floquet_stability(system, basis, None, sol.coefficients, omega, method="monodromy",
                                           monodromy_steps=128),
    }
    c = system.damping_matrix[0, 0]
    trace = -(c + mean_friction_damping(sol.coefficient_matrix(), omega, p["mu"], p["v_e"])) / MASS_KG
    normal = fold_into_strip(np.array([1j * NORMAL_RAD_S]), omega)[0]
    resonant = f_hz == 10.0
    tolerance = {"hill": 2e-3, "monodromy": 2e-3 if resonant else 1e-6, "monodromy 128": 1e-6}
    for name, result in results.items():
        assert result.stable, name
        e = result.exponents  # by descending real part: the undamped y pair first
        assert np.all(np.abs(e[:2].real) < 1e-9 * omega), name
        assert np.allclose(np.sort(np.abs(e[:2].imag)), abs(normal.imag), rtol=0.0, atol=1e-6 * omega), name
        assert np.sum(e.real) == pytest.approx(trace, rel=tolerance[name]), name
        if not resonant:
            assert np.allclose(e[2:].real, 0.5 * trace, rtol=tolerance[name], atol=0.0), name
    if resonant:
        fine = results["monodromy 128"].exponents[2:]
        assert np.all(np.abs(fine.imag) < 1e-9 * omega) and abs(fine.real[0] - fine.real[1]) > 0.2 * abs(trace) / 2
        assert np.allclose(results["hill"].exponents.real[2:], fine.real, rtol=1e-3, atol=0.0)
        assert np.allclose(results["monodromy"].exponents.real[2:], fine.real, rtol=5e-3, atol=0.0)


def test_viscous_limit_exponents_are_the_linear_systems():
    """v_e = 1 m/s >> |v| = 1.6e-4 m/s: friction is the damper c_f = mu N / v_e (relative
    correction 3 (v / v_e)^2 / 8 < 1e-7), so the system is linear: x has ``lambda = -(c +
    c_f)/2m +- i sqrt(k/m - ((c + c_f)/2m)^2)``, y ``+-i w_y``, folded into the strip; Hill and
    the monodromy reproduce them (1e-6 Omega), and the response is the linear one (1e-6)."""
    mu, v_e, zeta, force, omega = 0.3, 1.0, 0.02, 0.01, 2.0 * math.pi * 8.0
    system = two_dof(mu, v_e, zeta)
    c = system.damping_matrix[0, 0] + mu * NORMAL_N / v_e
    basis = FourierBasis.build(3, 64)
    sol = solve_periodic(system, omega, force, harmonics=3, time_samples=64)
    assert sol.converged
    assert sol.response_amplitude == pytest.approx(
        force / math.hypot(STIFFNESS_N_PER_M - MASS_KG * omega**2, c * omega), rel=1e-6)
    sigma = c / (2.0 * MASS_KG)
    nu = math.sqrt(STIFFNESS_N_PER_M / MASS_KG - sigma**2)
    expected = fold_into_strip(np.array([-sigma + 1j * nu, -sigma - 1j * nu, 1j * NORMAL_RAD_S, -1j * NORMAL_RAD_S]),
                               omega)
    ev = hb_residual(system, basis, sol.coefficients, omega, force)
    for method in ("hill", "monodromy"):
        result = floquet_stability(system, basis, ev, sol.coefficients, omega, method=method)
        assert result.stable
        for value in expected:
            assert np.min(np.abs(result.exponents - value)) < 1e-6 * omega


def _elastic(approach, stiffness):
    """Hertz ``k <delta>_+^1.5`` for real or complex-step approaches (branch on the real part)."""
    closed = np.real(approach) > 0.0
    safe = np.where(closed, approach, 1.0)
    return np.where(closed, stiffness * safe * np.sqrt(safe), 0.0)


def test_monodromy_matrix_against_a_variational_integration():
    """Three coordinates, two contacts, both tangents, slip through 0.05 ... 7 v_e: the
    monodromy of the linearisation about a periodic motion against DOP853 (rtol 1e-10)
    on ``Phi' = A(t) Phi`` with A built here: ``M q'' = -C q' - K q - G^T F(delta) +
    sum_a T_a^T f_a`` (f_a = -mu N v_a / s the force on the body, N the Hertz force) differentiated by
    complex steps.  The contacts stay closed, so A(t) is smooth and the Magnus steps
    are of order 4: within 3e-6 of max|Phi| at N = 256 (measured 6e-7; 1e-5 at N = 128, 1.3e-4 at 64).  (Where a contact
    opens, the sqrt kink of the Hertz stiffness alone, friction or not, limits the
    monodromy to ~1e-3 at N = 256.)"""
    system = three_coordinate_system(hertz=(3.0e6, 2.0e6))
    friction = system.friction
    harmonics, omega = 3, 2.0 * math.pi * 9.0
    q = three_coordinate_motion(harmonics, closed=True)
    orders = np.arange(1, harmonics + 1)
    minv = np.linalg.inv(system.mass_matrix)
    g, t_maps, mu, v_e = system.gap_map, friction.tangent_maps, friction.coefficient[:, None], 1e-2
    hertz = system.law.stiffness_n_per_m1p5[:, None]
    step = 1e-30 * np.eye(3)

    def generalised_force(x, v):  # columns (3, n): -G^T F(delta) + sum_a T_a^T f_a (right-hand side)
        normal = _elastic(system.approach0_m[:, None] + g @ x, hertz)
        slip = np.einsum("acr,rn->acn", t_maps, v)
        speed = np.sqrt(slip[0] ** 2 + slip[1] ** 2 + v_e**2)
        tangential = -mu * normal * slip / speed
        return -g.T @ normal + t_maps[0].T @ tangential[0] + t_maps[1].T @ tangential[1]

    def a_matrix(t):
        tau = omega * t
        cos, sin = np.cos(orders * tau), np.sin(orders * tau)
        x = q[0] + cos @ q[1::2] + sin @ q[2::2]
        v = omega * (orders * cos) @ q[2::2] - omega * (orders * sin) @ q[1::2]
        dx = generalised_force(x[:, None] + 1j * step, np.repeat(v[:, None], 3, axis=1) + 0j).imag / 1e-30
        dv = generalised_force(np.repeat(x[:, None], 3, axis=1) + 0j, v[:, None] + 1j * step).imag / 1e-30
        a = np.zeros((6, 6))
        a[:3, 3:] = np.eye(3)
        a[3:, :3] = -minv @ (system.stiffness_matrix - dx)
        a[3:, 3:] = -minv @ (system.damping_matrix - dv)
        return a

    shot = solve_ivp(lambda t, y: (a_matrix(t) @ y.reshape(6, 6)).ravel(), (0.0, 2.0 * math.pi / omega),
                     np.eye(6).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    reference = shot.y[:, -1].reshape(6, 6)
    phi = monodromy_matrix(system, q, omega, harmonics, steps=256)
    assert np.max(np.abs(phi - reference)) < 3e-6 * np.max(np.abs(reference))
    # friction matters here: without it the monodromy differs at the 1e-2 level
    frictionless = monodromy_matrix(dataclasses.replace(system, friction=None), q, omega, harmonics, steps=256)
    assert np.max(np.abs(frictionless - reference)) > 1e-2 * np.max(np.abs(reference))


# ---------------------------------------------------------------------------------------
# frequency response through resonance


def test_frequency_response_peak_is_the_first_harmonic_balance():
    """H = 1 branch through resonance with 2 % modal damping: every point on the
    regularised first-harmonic closed form (1e-6; eps N_t >= 27, so the sampling is
    converged), the peak on its maximum over Omega (1e-5, the vertex of the parabola
    through three points), about ``(F0 - 4 mu N / pi) / (c w_n)`` (1e-2), below the
    frictionless ``F0 / (c w_d)``, and every point stable."""
    mu, v_e, zeta, force = 0.1, 2e-2, 0.02, 5.0
    system = two_dof(mu, v_e, zeta)
    c = system.damping_matrix[0, 0]
    branch = frequency_response(system, force, (0.8 * WN_RAD_S, 1.2 * WN_RAD_S), harmonics=1, time_samples=2048)
    assert branch.completed and np.all(branch.stable)
    for omega, amplitude in zip(branch.omega_rad_s, branch.response_amplitude):
        assert amplitude == pytest.approx(first_harmonic_amplitude_closed(omega, force, mu, v_e, c), rel=1e-6)
    best = minimize_scalar(lambda w: -first_harmonic_amplitude_closed(w, force, mu, v_e, c),
                           bracket=(0.98 * WN_RAD_S, WN_RAD_S, 1.02 * WN_RAD_S), tol=1e-10)
    assert branch.peak.response_amplitude == pytest.approx(-best.fun, rel=1e-5)
    assert branch.peak.response_amplitude == pytest.approx((force - 4.0 * mu * NORMAL_N / math.pi) / (c * WN_RAD_S),
                                                           rel=1e-2)
    assert branch.peak.response_amplitude < 0.8 * force / (c * WN_RAD_S * math.sqrt(1.0 - zeta**2))


# ---------------------------------------------------------------------------------------
# 6. bad input


TANGENTS = np.zeros((2, 1, 2))


@pytest.mark.parametrize("kwargs, name", [
    ({"coefficient": [0.6]}, "coefficient"),
    ({"coefficient": [-0.1]}, "coefficient"),
    ({"coefficient": [math.nan]}, "coefficient"),
    ({"regularisation_velocity_m_per_s": 0.0}, "regularisation_velocity_m_per_s"),
    ({"regularisation_velocity_m_per_s": math.nan}, "regularisation_velocity_m_per_s"),
    ({"regularisation_velocity_m_per_s": -1e-3}, "regularisation_velocity_m_per_s"),
    ({"regularisation_velocity_m_per_s": 2.0}, "regularisation_velocity_m_per_s"),
    ({"tangent_maps": np.zeros((1, 1, 2))}, "tangent_maps"),
    ({"tangent_maps": np.zeros((2, 2))}, "tangent_maps"),
    ({"tangent_maps": np.zeros((2, 0, 2))}, "tangent_maps"),
    ({"tangent_maps": np.full((2, 1, 2), math.inf)}, "tangent_maps"),
])
def test_bad_friction_input_is_a_one_line_error_naming_the_parameter(kwargs, name):
    args = {"tangent_maps": TANGENTS, "coefficient": [0.1], "regularisation_velocity_m_per_s": 1e-3} | kwargs
    with pytest.raises(ValueError, match=name) as info:
        ContactFriction(**args)
    assert "\n" not in str(info.value)


def test_friction_range_ends_are_allowed():
    for mu, v_e in ((0.0, 1e-9), (0.5, 1.0)):
        friction = ContactFriction(TANGENTS, mu, v_e)  # a scalar mu broadcasts over the contacts
        assert friction.coefficient.shape == (1,) and friction.regularisation_velocity_m_per_s == v_e


def test_coefficient_of_the_wrong_length_names_the_parameter():
    with pytest.raises(ValueError) as info:
        ContactFriction(np.zeros((2, 2, 3)), [0.1, 0.2, 0.3], 1e-3)
    assert "coefficient" in str(info.value)


@pytest.mark.parametrize("tangents", [np.zeros((2, 2, 2)), np.zeros((2, 1, 3))])
def test_system_with_friction_maps_of_the_wrong_shape(tangents):
    base = two_dof(0.1, 1e-3)
    with pytest.raises(ValueError, match="friction.tangent_maps") as info:
        dataclasses.replace(base, friction=ContactFriction(tangents, 0.1, 1e-3))
    assert "(2, 1, 2)" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ValueError, match="friction must be a ContactFriction"):
        dataclasses.replace(base, friction="coulomb")


# ---------------------------------------------------------------------------------------
# 7. projection, subsets, the conservative system


def test_projected_system_is_the_galerkin_projection():
    """q = B eta (B: 3 x 2, full rank): the projected system's residual, Jacobian and
    dR/dOmega are ``(I x B^T) R(B eta)``, ``(I x B^T) J (I x B)``, ``(I x B^T) dR/dOmega`` (1e-12)."""
    from mbs_models.contact_system import project_contact_system

    system = three_coordinate_system(law_damping=20.0)
    b = np.array([[1.0, 0.2], [0.1, 0.8], [0.05, 1.0]])
    projected = project_contact_system(system, b)
    assert np.array_equal(projected.friction.tangent_maps, system.friction.tangent_maps @ b)
    assert np.array_equal(projected.friction.coefficient, system.friction.coefficient)
    harmonics, omega, force = 3, 2.0 * math.pi * 9.0, 2.0
    basis = FourierBasis.build(harmonics, 128)
    eta = np.linalg.lstsq(b, three_coordinate_motion(harmonics).T, rcond=None)[0].T  # (2H + 1, 2)
    full = hb_residual(system, basis, (eta @ b.T).ravel(), omega, force)
    reduced = hb_residual(projected, basis, eta.ravel(), omega, force)
    lift = np.kron(np.eye(basis.size), b)  # Q = lift @ eta
    assert np.any(full.samples.approach_m[:, 1] < 0.0)
    assert np.abs(np.abs(full.samples.friction_force_n).max()) > 0.0
    for got, want in ((reduced.residual, lift.T @ full.residual), (reduced.jacobian, lift.T @ full.jacobian @ lift),
                      (reduced.d_omega, lift.T @ full.d_omega)):
        assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))
    assert np.allclose(reduced.samples.friction_force_n, full.samples.friction_force_n, rtol=1e-12, atol=0.0)


def test_subset_keeps_the_selected_contacts():
    """A third contact that never closes (delta0 = -1 m) carries no friction (N = 0): the
    system without it (law and friction subsets) has the same residual and Jacobian;
    boolean and index selections agree."""
    base = three_coordinate_system()
    t = base.friction.tangent_maps
    extra = np.concatenate([t, np.array([[[2.0, 1.0, 0.0]], [[0.0, 3.0, 1.0]]])], axis=1)
    friction = ContactFriction(extra, [0.2, 0.35, 0.5], 1e-2)
    full = dataclasses.replace(base, gap_map=np.vstack([base.gap_map, [0.0, 0.0, 1.0]]),
                               approach0_m=np.append(base.approach0_m, -1.0),
                               law=ViscousHertz([3.0e7, 2.0e7, 1.0e7], [0.0]), friction=friction)
    keep = np.array([True, True, False])
    by_index = friction.subset(np.array([0, 1]))
    for subset in (friction.subset(keep), by_index):
        assert np.array_equal(subset.tangent_maps, t) and np.array_equal(subset.coefficient, [0.2, 0.35])
        assert subset.regularisation_velocity_m_per_s == 1e-2
    reduced = dataclasses.replace(base, friction=friction.subset(keep))
    basis = FourierBasis.build(3, 128)
    q = three_coordinate_motion().ravel()
    a = hb_residual(full, basis, q, 50.0, 2.0)
    b = hb_residual(reduced, basis, q, 50.0, 2.0)
    assert np.array_equal(a.residual, b.residual) and np.allclose(a.jacobian, b.jacobian, rtol=0.0, atol=1e-12)
    assert np.allclose(monodromy_matrix(full, q, 50.0, 3), monodromy_matrix(reduced, q, 50.0, 3), rtol=0.0,
                       atol=1e-12)


def test_conservative_system_drops_friction():
    """``comparisons.hbm.solve.conservative`` removes C, the contact damping and the
    friction; its residual is the conservative evaluation (``include_damping=False``)
    of the system with friction, and so is its monodromy."""
    from comparisons.hbm.solve import conservative

    base = three_coordinate_system()
    system = dataclasses.replace(base, law=ContactLawSet([3.0e7, 2.0e7], [40.0, 60.0], [10.0, 1.0]))
    undamped = conservative(system)
    assert undamped.friction is None and system.friction is not None
    assert not np.any(undamped.damping_matrix) and not np.any(undamped.law.damping_n_s_per_m)
    basis = FourierBasis.build(3, 128)
    q = three_coordinate_motion().ravel()
    dropped = hb_residual(system, basis, q, 50.0, 2.0, include_damping=False)
    plain = hb_residual(undamped, basis, q, 50.0, 2.0)
    assert np.allclose(dropped.residual, plain.residual, rtol=0.0, atol=1e-12)
    assert np.allclose(dropped.jacobian, plain.jacobian, rtol=0.0, atol=1e-9)
    assert dropped.samples.friction_force_n is None
    assert np.allclose(monodromy_matrix(system, q, 50.0, 3, include_damping=False),
                       monodromy_matrix(undamped, q, 50.0, 3), rtol=0.0, atol=1e-12)


def test_replaced_tangent_maps_are_not_served_from_the_cache():
    friction = ContactFriction(np.ones((2, 1, 2)), [0.1], 1e-3)
    friction.outer(0, 0)
    doubled = dataclasses.replace(friction, tangent_maps=2.0 * np.ones((2, 1, 2)))
    assert np.array_equal(doubled.outer(0, 0), np.full((1, 4), 4.0))
