"""Floquet multipliers from the monodromy matrix (mbs_models/steady_state/monodromy.py).

References: Mathieu's transition curves (series in q, Abramowitz & Stegun 20.2.25), a
variational shooting by scipy's DOP853, Hill's method with the perturbation basis and the
AFT sampling refined on the same HB solution, and Hill's method on the same branches.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from mbs_models.steady_state import FourierBasis, frequency_response, hb_residual
from mbs_models.steady_state.bifurcations import unstable_counts
from mbs_models.steady_state.examples import (
    duffing_oscillator,
    hertz_natural_rad_s,
    hertz_oscillator,
    synthetic_contact_system,
)
from mbs_models.steady_state.monodromy import (
    batched_expm,
    linear_periodic_monodromy,
    monodromy_exponents,
    monodromy_matrix,
)
from mbs_models.steady_state.stability import floquet_exponents, floquet_stability


def _padded(coefficients: np.ndarray, harmonics: int, more: int, coordinates: int) -> np.ndarray:
    """The same periodic solution written in a basis of ``more`` harmonics (zeros above H)."""
    q = np.zeros((2 * more + 1, coordinates))
    q[: 2 * harmonics + 1] = np.asarray(coefficients).reshape(2 * harmonics + 1, coordinates)
    return q.ravel()


def _refined_hill(system, coefficients, omega, force, harmonics, more=10, samples=2048):
    """Hill's exponents of the same solution with H' = ``more`` harmonics and N_t = ``samples``."""
    basis = FourierBasis.build(more, samples)
    q = _padded(coefficients, harmonics, more, system.coordinate_count)
    return floquet_exponents(system, basis, hb_residual(system, basis, q, omega, force), omega).exponents


def test_batched_expm_against_scipy():
    rng = np.random.default_rng(3)
    for size, scale in ((1, 1.0), (2, 1e-3), (2, 40.0), (7, 0.05), (7, 3.0), (12, 25.0)):
        stack = rng.normal(size=(9, size, size)) * scale
        reference = np.array([scipy.linalg.expm(a) for a in stack])
        norm = np.abs(reference).max(axis=(1, 2), keepdims=True)
        assert np.max(np.abs(batched_expm(stack) - reference) / norm) < 1e-11


def test_constant_coefficients_give_the_exponential_of_the_period():
    mass = np.array([[2.0, 0.3], [0.3, 1.0]])
    stiffness = np.array([[50.0, -8.0], [-8.0, 20.0]])
    damping = np.array([[0.4, 0.0], [0.0, 0.1]])
    period = 0.7
    phi = linear_periodic_monodromy(mass, lambda t: np.broadcast_to(stiffness, (t.size, 2, 2)),
                                    lambda t: np.broadcast_to(damping, (t.size, 2, 2)), period, steps=4,
                                    samples_per_step=1)
    minv = np.linalg.inv(mass)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ stiffness, -minv @ damping]])
    assert np.allclose(phi, scipy.linalg.expm(a * period), rtol=0.0, atol=1e-11)


def _mathieu_trace(a: float, q: float, steps: int = 64, samples: int = 8) -> float:
    """trace Phi of x'' + (a - 2 q cos 2t) x = 0 over its period pi."""
    phi = linear_periodic_monodromy(np.eye(1), lambda t: (a - 2.0 * q * np.cos(2.0 * t))[:, None, None],
                                    lambda t: np.zeros((t.size, 1, 1)), math.pi, steps, samples)
    return float(np.trace(phi))


def test_mathieu_transition_curves_against_the_series():
    q = 0.1
    b1 = 1.0 - q - q**2 / 8 + q**3 / 64 - q**4 / 1536  # A&S 20.2.25, next terms O(q^5) ~ 3e-10
    a1 = 1.0 + q - q**2 / 8 - q**3 / 64 - q**4 / 1536
    a0 = -q**2 / 2 + 7 * q**4 / 128  # next term O(q^6) ~ 1.3e-8
    lower = brentq(lambda a: _mathieu_trace(a, q) + 2.0, 0.85, 0.95, xtol=1e-14)
    upper = brentq(lambda a: _mathieu_trace(a, q) + 2.0, 1.05, 1.15, xtol=1e-14)
    first = brentq(lambda a: _mathieu_trace(a, q) - 2.0, -0.05, 0.05, xtol=1e-14)
    assert abs(lower - b1) < 1e-7 and abs(upper - a1) < 1e-7 and abs(first - a0) < 1e-7
    # inside the first tongue a multiplier lies below -1; between the curves the motion is stable
    assert _mathieu_trace(1.0, q) < -2.0 < _mathieu_trace(0.5, q) < 2.0
    assert _mathieu_trace(-0.01, q) > 2.0
    # fourth order in the step (Magnus): halving h cuts the boundary error by about 16
    coarse = brentq(lambda a: _mathieu_trace(a, q, 16, 8) + 2.0, 0.85, 0.95, xtol=1e-14)
    fine = brentq(lambda a: _mathieu_trace(a, q, 32, 8) + 2.0, 0.85, 0.95, xtol=1e-14)
    assert abs(coarse - b1) > 8.0 * abs(fine - b1)


@pytest.fixture(scope="module")
def duffing():
    system = duffing_oscillator(1.0, 0.02, 0.1)
    return system, {method: frequency_response(system, 0.1, (0.8, 1.4), harmonics=5, stability_method=method)
                    for method in ("hill", "monodromy")}


def test_duffing_monodromy_matrix_against_variational_shooting(duffing):
    system, branches = duffing
    branch = branches["hill"]
    i = int(np.argmax(branch.response_amplitude))
    q = branch.coefficients[i].reshape(11, 1)
    omega = float(branch.omega_rad_s[i])
    orders = np.arange(1, 6)

    def rhs(t, y):
        x = q[0, 0] + q[1::2, 0] @ np.cos(orders * omega * t) + q[2::2, 0] @ np.sin(orders * omega * t)
        a = np.array([[0.0, 1.0], [-(1.0 + 0.3 * x * x), -0.04]])
        return (a @ y.reshape(2, 2)).ravel()

    shot = solve_ivp(rhs, (0.0, 2.0 * math.pi / omega), np.eye(2).ravel(), method="DOP853", rtol=1e-12, atol=1e-14)
    reference = shot.y[:, -1].reshape(2, 2)
    phi = monodromy_matrix(system, branch.coefficients[i], omega, 5, steps=64, samples_per_step=8)
    assert np.max(np.abs(phi - reference)) < 1e-5 * np.max(np.abs(reference))


def test_duffing_folds_by_monodromy_as_by_hill(duffing):
    _, branches = duffing
    hill, mono = branches["hill"], branches["monodromy"]
    assert np.array_equal(hill.stable, mono.stable) and np.count_nonzero(~mono.stable) > 0
    assert np.max(np.abs(hill.max_floquet_real - mono.max_floquet_real)) < 1e-4
    assert [(b.type, b.direction) for b in mono.bifurcations] == [(b.type, b.direction) for b in hill.bifurcations]
    assert [b.type for b in mono.bifurcations] == ["fold", "fold"]
    for b_hill, b_mono in zip(hill.bifurcations, mono.bifurcations):
        assert b_mono.frequency_hz == pytest.approx(b_hill.frequency_hz, rel=1e-9)
        # a real multiplier at +1 at the turning point
        assert abs(b_mono.exponents[0]) < 1e-4 * b_mono.omega_rad_s


def test_saltation_of_an_impacting_hertz_contact():
    """A viscous Hertz contact that opens: the force jumps by c r when it closes.  The monodromy
    with the saltation impulse agrees with Hill's method refined on the same solution (H' = 20,
    N_t = 4096); without it the leading exponent is off by several per cent."""
    system = hertz_oscillator("viscous", damping_ratio=0.05)
    w0 = hertz_natural_rad_s(1.0, 1.0e10, 100.0)
    branch = frequency_response(system, 40.0, (0.6 * w0, 1.2 * w0), harmonics=8, stability=False)
    opened = np.flatnonzero(branch.min_approach_m < 0.0)
    assert opened.size >= 4
    without_errors = []
    for i in opened[:: max(1, opened.size // 4)]:
        q, omega = branch.coefficients[i], float(branch.omega_rad_s[i])
        reference = _refined_hill(system, q, omega, 40.0, 8, more=20, samples=4096).real.max()
        with_jump = monodromy_exponents(system, q, omega, 8, 128, samples_per_step=8).real.max()
        without = monodromy_exponents(system, q, omega, 8, 128, samples_per_step=8, saltation=False).real.max()
        assert abs(with_jump - reference) < 0.01 * abs(reference)
        without_errors.append(abs(without - reference) / abs(reference))
    assert max(without_errors) > 0.05


def test_synthetic_contact_system_against_refined_hill():
    """Four modes on 24 Hertz contacts, up to 2/3 of them open.  Per point, against Hill's
    method refined on the same solution (H' = 10, N_t = 2048): the monodromy at N = 128
    within 2.5 /s (5e-4 Omega); the default one (N = 32) within 2e-3 Omega and with the same
    classes of unstable exponents (real / -1 / complex) wherever the reference is 10 /s or
    more clear of the boundary."""
    system = synthetic_contact_system(coordinates=4, contacts=24, seed=1)
    branch = frequency_response(system, 20.0, (2.0 * math.pi * 767.0, 2.0 * math.pi * 1037.5), harmonics=5,
                                stability_method="monodromy")
    assert branch.completed and branch.open_fraction.max() > 0.5
    compared = 0
    for i in range(branch.point_count):
        q, omega = branch.coefficients[i], float(branch.omega_rad_s[i])
        reference = _refined_hill(system, q, omega, 20.0, 5)
        fine = monodromy_exponents(system, q, omega, 5, 128, samples_per_step=8)
        assert abs(fine.real.max() - reference.real.max()) < 2.5
        assert abs(branch.max_floquet_real[i] - reference.real.max()) < 2e-3 * omega
        if abs(reference.real.max()) >= 10.0:
            assert unstable_counts(branch.floquet_exponents[i], omega, 1e-6) == unstable_counts(reference, omega, 1e-6)
            compared += 1
    assert compared >= 40 and np.count_nonzero(~branch.stable) >= 10
    assert {b.type for b in branch.bifurcations} == {"fold"}


def test_bad_method_and_steps_are_one_line_errors():
    system = duffing_oscillator()
    with pytest.raises(ValueError, match="stability_method = 'shooting' is not allowed") as info:
        frequency_response(system, 0.1, (0.8, 1.4), stability_method="shooting")
    assert "\n" not in str(info.value)
    basis = FourierBasis.build(3)
    q = np.zeros(basis.size)
    with pytest.raises(ValueError, match="steps"):
        floquet_stability(system, basis, None, q, 1.0, method="monodromy", monodromy_steps=2)
    with pytest.raises(ValueError, match="evaluation"):
        floquet_stability(system, basis, None, q, 1.0, method="hill")


@pytest.mark.slow
def test_default_branches_every_hill_bifurcation_found_by_monodromy():
    """The default design's 6 N swing and 300 N axial branches (the hbm sweep job's): every
    bifurcation Hill's method finds, the monodromy finds with its type and direction, within
    1 Hz; the one that moves (the upper Neimark-Sacker point, 734.72 -> 734.10 Hz) is within
    0.25 Hz of the monodromy converged in N and m, and there Hill's own exponent moves to the
    monodromy's when its AFT sampling is refined (N_t 64 -> 1024)."""
    from comparisons.frf.spec import model_options, plan_run
    from comparisons.hbm.solve import HBMSpec, sensor_rows
    from mbs_models.contact_system import contact_system, reduce_contact_system
    from mbs_models.linear import build_linear_model
    from mbs_models.parameters import PRSADesign

    design = PRSADesign()
    spec = HBMSpec(modes=2).frf_spec()
    plans, _ = plan_run(design, spec)
    model = build_linear_model(design, model_options(spec))
    found = {}
    for plan in plans:
        b, c = sensor_rows(model, plan, spec.force_z_m)
        reduced = reduce_contact_system(contact_system(model, b, c), 10).system
        band = (2.0 * math.pi * plan.low_hz, 2.0 * math.pi * plan.high_hz)
        force = plan.amplitudes_n[-1]
        hill = frequency_response(reduced, force, band, harmonics=5, stability_method="hill")
        mono = frequency_response(reduced, force, band, harmonics=5, stability_method="monodromy")
        assert hill.completed and mono.completed
        assert len(mono.bifurcations) == len(hill.bifurcations)
        for bh, bm in zip(sorted(hill.bifurcations, key=lambda e: e.arclength),
                          sorted(mono.bifurcations, key=lambda e: e.arclength)):
            assert (bm.type, bm.direction) == (bh.type, bh.direction)
            assert abs(bm.frequency_hz - bh.frequency_hz) < 1.0
        found[plan.label] = (reduced, force, band, hill, mono)
    assert not found["swing"][3].bifurcations
    reduced, force, band, hill, mono = found["axial"]
    assert sorted(b.type for b in hill.bifurcations) == ["fold", "fold", "neimark-sacker", "neimark-sacker"]
    converged = frequency_response(reduced, force, band, harmonics=5, stability_method="monodromy",
                                   monodromy_steps=128, monodromy_samples_per_step=16)
    upper = max((b for b in mono.bifurcations if b.type == "neimark-sacker"), key=lambda b: b.response_amplitude)
    upper_converged = max((b for b in converged.bifurcations if b.type == "neimark-sacker"),
                          key=lambda b: b.response_amplitude)
    assert abs(upper.frequency_hz - upper_converged.frequency_hz) < 0.25
    # the point next to it (733.8 Hz): Hill with N_t = 1024 on the same solution against the monodromy
    i = int(np.argmin(np.abs(hill.frequency_hz - upper_converged.frequency_hz)))
    q, omega = hill.coefficients[i], float(hill.omega_rad_s[i])
    refined = floquet_exponents(reduced, FourierBasis.build(5, 1024), hb_residual(reduced, FourierBasis.build(5, 1024),
                                                                                   q, omega, force), omega).max_real
    fine = monodromy_exponents(reduced, q, omega, 5, 256, samples_per_step=8).real.max()
    assert abs(refined - fine) < 0.1 < abs(hill.max_floquet_real[i] - fine)
