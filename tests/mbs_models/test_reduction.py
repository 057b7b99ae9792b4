"""Modal and Craig-Bampton reductions against exact solutions."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.reduction import craig_bampton, modal_reduction
from tests.reduced import REDUCED


def _chain(n: int, grounded: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Spring-mass chain (unequal masses and springs), optionally grounded at one end."""
    rng = np.random.default_rng(3)
    masses = rng.uniform(0.5, 2.0, n)
    springs = rng.uniform(1e3, 5e3, n)
    k = np.zeros((n, n))
    for i in range(1, n):
        k[i - 1 : i + 1, i - 1 : i + 1] += springs[i] * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if grounded:
        k[0, 0] += springs[0]
    return np.diag(masses), k


def test_all_modes_reproduce_the_full_frequencies() -> None:
    m, k = _chain(12)
    red = modal_reduction(m, k, 12)
    exact = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)) / (2 * np.pi)
    assert np.allclose(red.frequencies_hz, exact, rtol=1e-10)
    assert np.allclose(red.mass, np.eye(12), atol=1e-10)


def test_static_correction_reproduces_the_static_response() -> None:
    m, k = _chain(30)
    f = np.zeros(30)
    f[17] = 1.0
    exact = np.linalg.solve(k, f)
    truncated = modal_reduction(m, k, 3)
    corrected = modal_reduction(m, k, 3, static_loads=f[:, None])
    approx_t = truncated.expand(np.linalg.solve(truncated.stiffness, truncated.project_load(f)))
    approx_c = corrected.expand(np.linalg.solve(corrected.stiffness, corrected.project_load(f)))
    assert np.linalg.norm(approx_t - exact) > 1e-3 * np.linalg.norm(exact)  # the truncation error is real
    assert np.allclose(approx_c, exact, rtol=1e-10, atol=1e-14 * np.abs(exact).max())
    # the kept modes stay exact (Rayleigh-Ritz on a space holding the exact eigenvectors)
    exact_hz = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, 2])) / (2 * np.pi)
    assert np.allclose(corrected.frequencies_hz[:3], exact_hz, rtol=1e-9)


def test_inertia_relief_for_a_free_structure() -> None:
    """A free chain: the corrected basis reproduces the elastic response to a
    self-equilibrated load (rigid-body motion removed), and keeps the rigid mode."""
    m, k = _chain(20, grounded=False)
    f = np.zeros(20)
    f[4], f[15] = 1.0, -1.0
    red = modal_reduction(m, k, 2, static_loads=f[:, None])
    assert red.frequencies_hz[0] == pytest.approx(0.0, abs=1e-6)
    ones = np.ones(20) / np.sqrt(np.trace(m))
    regular = k + m @ np.outer(ones, ones) @ m
    exact = np.linalg.solve(regular, f)
    exact -= ones * (ones @ m @ exact)
    elastic = red.frequencies_hz > 1e-6
    eta = np.zeros(red.size)
    eta[elastic] = (red.project_load(f)[elastic]) / np.diag(red.stiffness)[elastic]
    assert np.allclose(red.expand(eta), exact, rtol=1e-8, atol=1e-12 * np.abs(exact).max())


def test_craig_bampton_guyan_and_convergence() -> None:
    m, k = _chain(25)
    boundary = np.array([0, 12, 24])
    guyan = craig_bampton(m, k, boundary, 0)
    # Guyan: the static condensation K_bb - K_bi K_ii^-1 K_ib on the boundary
    interior = np.setdiff1d(np.arange(25), boundary)
    k_cond = k[np.ix_(boundary, boundary)] - k[np.ix_(boundary, interior)] @ np.linalg.solve(
        k[np.ix_(interior, interior)], k[np.ix_(interior, boundary)]
    )
    assert np.allclose(guyan.stiffness, k_cond, rtol=1e-10)
    exact = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)) / (2 * np.pi)
    errors = []
    for modes in (2, 6, 22):
        cb = craig_bampton(m, k, boundary, modes)
        assert np.all(cb.frequencies_hz[:3] >= exact[:3] * (1 - 1e-10))  # Rayleigh-Ritz: from above
        errors.append(float(np.max(cb.frequencies_hz[:3] / exact[:3] - 1)))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-10


def test_prsa_model_reduction_keeps_the_frequencies() -> None:
    model = build_linear_model(REDUCED, ModelOptions(form="roller"))
    m, k = model.reduced()
    full = solve_modes(model, 20)
    f = np.zeros(model.layout.total)
    f[2] = 1.0  # axial force at the screw end z = 0
    red = modal_reduction(m, k, 20, static_loads=f[model.free][:, None], damping=model.reduced_damping())
    elastic = full.frequencies_hz[full.elastic]
    reduced = red.frequencies_hz[red.frequencies_hz > 10.0]
    # the kept modes are exact eigenvectors, so their frequencies agree to the round-off of
    # the two eigen-solves (K spans ~1e4..1e13 here: the 23 Hz pair differs by ~1.4e-6)
    assert np.allclose(reduced[: elastic.size - 1], elastic[:-1], rtol=1e-5)
    assert np.allclose(reduced[2 : elastic.size - 1], elastic[2:-1], rtol=1e-8)


def test_bad_arguments() -> None:
    m, k = _chain(5)
    with pytest.raises(ValueError, match="modes"):
        modal_reduction(m, k, 0)
    with pytest.raises(ValueError, match="modes"):
        modal_reduction(m, k, 6)
    with pytest.raises(ValueError, match="stiffness"):
        modal_reduction(m, k[:4, :4], 2)
    with pytest.raises(ValueError, match="boundary"):
        craig_bampton(m, k, np.array([7]), 1)



def test_inertia_relief_with_only_the_rigid_body_modes_of_the_free_screw() -> None:
    """The free steel screw (SI units: K up to ~1e11 N/m, M down to ~1e-4 kg) with only
    its 5 rigid-body modes kept (their round-off eigenvalues are ~0.1 1/s^2): they
    must not pass as elastic and the regularised static solve must stay well
    conditioned, so the corrected basis still gives the exact elastic response
    (inertia relief) to a force at one end."""
    model = build_linear_model(PRSADesign(), ModelOptions(bare=True))  # the study mesh, 490 DOF
    m, k = model.reduced()
    f = np.zeros(m.shape[0])
    f[0], f[2] = 1.0, 0.5  # lateral and axial force at the screw end z = 0
    red = modal_reduction(m, k, 5, static_loads=f[:, None])
    rigid = scipy.linalg.eigh(k, m, subset_by_index=[0, 4])[1]
    f_e = f - m @ rigid @ (rigid.T @ f)  # the self-equilibrated part
    regular = k + 1e10 * (m @ rigid) @ (m @ rigid).T
    exact = np.linalg.solve(regular, f_e)
    exact -= rigid @ (rigid.T @ m @ exact)
    f = f_e
    elastic = red.frequencies_hz > 10.0
    assert np.count_nonzero(~elastic) == 5
    eta = np.zeros(red.size)
    eta[elastic] = red.project_load(f)[elastic] / np.diag(red.stiffness)[elastic]
    assert np.allclose(red.expand(eta), exact, rtol=1e-6, atol=1e-6 * np.abs(exact).max())
