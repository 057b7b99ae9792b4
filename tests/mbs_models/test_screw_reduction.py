"""The screw's component-mode reduction (mbs_models.screw_reduction) against the full beam."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from mbs_models.linear import build_linear_model
from mbs_models.options import EndSupport, ModelOptions
from mbs_models.screw_reduction import ZONE_LOAD_DEGREE, reduce_screw, zone_load_shapes
from tests.reduced import REDUCED

OPTIONS = ModelOptions(form="roller", screw="reduced", screw_modes=9)
CLAMPED = OPTIONS.with_(left_end=EndSupport("clamped"))


def _screw_block(options: ModelOptions) -> tuple[object, np.ndarray, np.ndarray, np.ndarray]:
    """Linear model, its free screw DOF and M_s, K_s on them (independent of the module)."""
    model = build_linear_model(REDUCED, options)
    n = model.layout.screw_dofs
    free = model.free[model.free < n]
    ix = np.ix_(free, free)
    return model, free, model.mass[:n, :n][ix], model.beam_stiffness[:n, :n][ix]


def test_kept_modes_are_the_screws_modes_and_the_basis_is_orthonormal() -> None:
    reduced = reduce_screw(REDUCED, OPTIONS, [0.0])
    _, free, m, k = _screw_block(OPTIONS)
    exact = np.sqrt(np.abs(scipy.linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, 8]))) / (2 * np.pi)
    assert reduced.normal_modes == 9 and reduced.size == 9 + reduced.static_modes
    assert reduced.static_modes == 5 * (ZONE_LOAD_DEGREE + 1) + 3
    assert np.allclose(reduced.frequencies_hz[:5], 0.0) and np.allclose(reduced.frequencies_hz[5:9], exact[5:9], rtol=1e-8)
    assert np.allclose(reduced.mass, np.eye(reduced.size), atol=1e-10)
    t = reduced.basis[free]
    assert np.allclose(t.T @ m @ t, np.eye(reduced.size), atol=1e-10)
    assert np.allclose(t.T @ k @ t, reduced.stiffness, rtol=1e-10, atol=1e-6 * np.abs(reduced.stiffness).max())


def test_static_response_to_the_corrected_loads_is_exact_and_not_to_others() -> None:
    """Clamped at z = 0 (no rigid-body modes): unit forces at the load point and zone
    loads up to ZONE_LOAD_DEGREE give the full beam's static response; a zone load of
    the next degree does not (so the check can fail)."""
    z_tip = float(REDUCED.screw_length_m)
    reduced = reduce_screw(REDUCED, CLAMPED, [z_tip])
    model, free, _, k = _screw_block(CLAMPED)
    n = model.layout.screw_dofs
    shapes = zone_load_shapes(model, model.contacts.z_m, ZONE_LOAD_DEGREE + 1)
    loads = {
        "tip force": model.point_map(z_tip)[:, :n].T @ np.array([0.3, -1.0, 2.0]),
        "zone, degree 0..2": shapes[:, : 5 * (ZONE_LOAD_DEGREE + 1)] @ np.linspace(1.0, 2.0, 5 * (ZONE_LOAD_DEGREE + 1)),
        "zone, degree 3": shapes[:, 5 * (ZONE_LOAD_DEGREE + 1) :] @ np.ones(5),
    }
    t = reduced.basis[free]
    errors = {}
    for name, f in loads.items():
        exact = np.linalg.solve(k, f[free])
        approx = t @ np.linalg.solve(reduced.stiffness, t.T @ f[free])
        errors[name] = np.max(np.abs(approx - exact)) / np.max(np.abs(exact))
    assert errors["tip force"] < 1e-9 and errors["zone, degree 0..2"] < 1e-9
    assert errors["zone, degree 3"] > 1e-4


def test_point_map_is_the_linear_models_point_map() -> None:
    """u(p) = N(z) T eta with the element's shape functions and the rigid cross-section."""
    reduced = reduce_screw(REDUCED, OPTIONS, [])
    model = build_linear_model(REDUCED, OPTIONS)
    n = model.layout.screw_dofs
    rng = np.random.default_rng(4)
    eta = rng.standard_normal(reduced.size)
    u = reduced.basis @ eta
    for z in (0.0, float(model.contacts.z_m[3]), 0.3 * float(REDUCED.screw_length_m)):  # on and between nodes
        offset = np.array([0.004, -0.007, 0.0])
        assert np.allclose(reduced.point_map(z, offset) @ eta, model.point_map(z, offset)[:, :n] @ u, rtol=1e-12, atol=1e-18)
    assert np.allclose(reduced.node_displacements(eta), u.reshape(-1, 5))


def test_added_masses_and_supports_are_in_the_component() -> None:
    """M_s holds the beam and the added masses (the linear model's screw block); a
    clamped end has no rigid-body modes and zero rows in the basis."""
    reduced = reduce_screw(REDUCED, CLAMPED, [])
    model = build_linear_model(REDUCED, CLAMPED)
    n = model.layout.screw_dofs
    assert np.allclose(reduced.dof_mass, model.mass[:n, :n])
    assert np.trace(reduced.dof_mass) > np.trace(model.beam_mass[:n, :n]) * (1 + 1e-3)
    assert np.all(reduced.frequencies_hz > 100.0)
    assert np.all(reduced.basis[:5] == 0.0)


@pytest.mark.parametrize("modes", [4, 10_000])
def test_bad_sizes_reach_the_reductions_own_check(modes: int) -> None:
    """The range depends on the mesh: [5, free screw DOF - 1]."""
    with pytest.raises(ValueError, match=r"screw_modes = .* is out of range; allowed integers \[5, 1[0-9][0-9]\]"):
        reduce_screw(REDUCED, _unchecked(modes), [])


def _unchecked(modes: int) -> ModelOptions:
    """Options with a size ModelOptions itself would refuse (to reach reduce_screw's own check)."""
    options = OPTIONS.with_()
    object.__setattr__(options, "screw_modes", modes)
    return options


def test_model_options_check_the_screw() -> None:
    with pytest.raises(ValueError, match=r"screw = 'modal' is unknown; allowed beam, reduced"):
        ModelOptions(screw="modal")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"screw_modes = 4 is out of range; allowed integers \[5, 100\]"):
        ModelOptions(screw_modes=4)
    with pytest.raises(ValueError, match="load point"):
        reduce_screw(REDUCED, OPTIONS, [-1.0])
