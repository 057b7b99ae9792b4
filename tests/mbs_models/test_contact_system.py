"""The PRSA contact system (full and reduced) against the linear model it comes from."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_models.contact_system import contact_system, receptance, reduce_contact_system, tangent_matrices
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.receptance import direct_receptance
from mbs_models.presets import get_preset
from tests.reduced import REDUCED


@pytest.fixture(scope="module")
def setup():
    options = get_preset("study-calibrated").options_for("roller")
    model = build_linear_model(REDUCED, options)
    b = np.array([0.0, 0.0, 1.0]) @ model.point_map(0.0)
    c = np.array([0.0, 0.0, 1.0]) @ model.point_map(float(model.mesh.thread_z_m[-1]))
    return model, b, c, contact_system(model, b, c)


def test_linearisation_is_the_linear_model(setup):
    model, b, c, system = setup
    m, k = model.reduced()
    k_t, c_t = tangent_matrices(system)
    assert np.allclose(k_t, k, rtol=0, atol=1e-9 * np.abs(k).max())
    assert np.allclose(c_t, model.reduced_damping(), rtol=0, atol=1e-9 * np.abs(model.reduced_damping()).max())
    f = np.linspace(100.0, 400.0, 7)
    assert np.allclose(receptance(system, f), direct_receptance(model, f, b, c), rtol=1e-9)


def test_preload_is_in_balance(setup):
    _, _, _, system = setup
    force = system.law.force_n(system.approach0_m)
    assert np.allclose(force, system.law.preload_n, rtol=1e-12)
    residual = system.gap_map.T @ force - system.static_force_n
    assert np.max(np.abs(residual)) <= 1e-12 * np.max(np.abs(system.static_force_n))
    assert system.contact_count == 2 * model_contacts(setup)


def model_contacts(setup) -> int:
    return setup[0].contacts.count


def test_reduction_converges_to_the_full_receptance(setup):
    model, b, c, system = setup
    full = solve_modes(model, 30)
    f1 = float(full.frequencies_hz[full.elastic[0]])
    axial = float(full.frequencies_hz[full.first_of("axial")])
    f = np.array([0.9 * axial, axial, 1.1 * axial])
    exact = receptance(system, f)
    errors = []
    for modes in (4, 10, 20):
        reduced = reduce_contact_system(system, modes)
        errors.append(float(np.max(np.abs(receptance(reduced.system, f) / exact - 1.0))))
    assert errors[-1] < 1e-3 and errors[-1] < errors[0]
    reduced = reduce_contact_system(system, 12)
    # + 1 mHz: f1 is the reduced design's 5 Hz swing (a 2 mm engaged zone), close to the
    # eigenvalues' round-off level, which is absolute in w^2 (mbs_models.labels)
    assert np.any(np.isclose(reduced.reduction.frequencies_hz, f1, rtol=1e-6, atol=1e-3))


def test_static_correction_makes_the_static_response_exact(setup):
    _, _, _, system = setup
    exact = receptance(system, np.array([0.0]))[0]
    plain = receptance(reduce_contact_system(system, 3, static_corrections=False).system, np.array([0.0]))[0]
    corrected = receptance(reduce_contact_system(system, 3).system, np.array([0.0]))[0]
    assert abs(plain / exact - 1) > 1e-6
    assert corrected == pytest.approx(exact, rel=1e-8)


def test_a_degenerate_pair_is_kept_whole(setup):
    """Issue 21: a cut between the two modes of an x/y pair keeps the partner too (the
    full model's own eigenvalues say where the pairs are), and the basis modes are named
    by the model's labeller (the same labels as ``solve_modes``)."""
    from mbs_models.contact_system import whole_cluster_count

    assert whole_cluster_count(np.array([1.0, 2.0, 2.0, 3.0]), 2) == 3
    assert whole_cluster_count(np.array([1.0, 2.0, 2.0, 2.0, 3.0]), 2) == 4
    assert whole_cluster_count(np.array([1.0, 2.0, 2.1]), 2) == 2
    assert whole_cluster_count(np.array([1.0, 2.0]), 2) == 2
    model, _, _, system = setup
    modes = solve_modes(model, 20)
    f = modes.frequencies_hz
    # modes k-1, k: a pair (above the 5 Hz swing, whose eigenvalues sit near round-off)
    cut = next(k for k in range(1, 19) if f[k] > 50.0 and abs(f[k] - f[k - 1]) <= 1e-8 * f[k])
    reduced = reduce_contact_system(system, cut, model=model)  # asks for the first of the pair only
    assert reduced.requested_modes == cut and reduced.reduction.normal_modes == cut + 1
    kept = reduced.reduction.frequencies_hz[: cut + 1]
    assert np.allclose(np.sort(kept), f[: cut + 1], rtol=1e-6, atol=1e-3)
    # the labels of the kept normal modes are those of the full model's modes
    labels = reduced.mode_labels[: cut + 1]
    assert sorted(labels) == sorted(modes.labels[: cut + 1])
    assert len(reduced.coordinate_names) == reduced.system.coordinate_count
