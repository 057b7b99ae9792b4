"""The vectorized Hertz contacts of the Exudyn model (``user_function="vectorized"``):
all contacts in one ObjectGenericODE2 with a numpy force function and an
analytic Jacobian.  It must be the same model as the per-connector one: the
same preload, the same linearisation (= the linear model's), the same time
response, energy conservation; and the lumped-contact zone mesh must put every
contact on a node.  Reduced design as in test_exudyn_model.py (seconds).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import exudyn as exu  # noqa: E402

from mbs_models import exudyn as em  # noqa: E402
from mbs_models.mesh import MeshSpec  # noqa: E402
from mbs_models.options import DampingSpec, ModelOptions  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402

from tests.reduced import MODES, REDUCED, linear_elastic_hz  # noqa: E402


@pytest.mark.parametrize(
    "changes",
    [{"form": "roller"}, {"form": "study"}, {"form": "roller", "nut": "rigid"}],
    ids=["roller", "study-form", "rigid-nut"],
)
def test_vectorized_preload_and_frequencies_equal_the_linear_model(changes: dict) -> None:
    options = ModelOptions(beam_theory="exudyn-linear", **changes)
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    assert model._vectorized is not None and len(set(model.screw_side_contacts)) == 1
    result = em.solve_preload(model)
    assert result.negative_eigenvalues == 0
    assert abs(result.displacement_error) < 1e-6 and result.force_error < 1e-6
    got = em.linearized_modes(model, MODES).frequencies_hz
    assert np.all(np.abs(got / linear_elastic_hz(REDUCED, options) - 1.0) < 1e-5)


def test_analytic_jacobian_equals_finite_differences() -> None:
    spec = DampingSpec(rayleigh_mass_per_s=10.0, contact_damping_ratio=0.02)
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", damping=spec), user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    vc = model._vectorized
    q, v = em.types._state_vectors(model, "initial")
    q, v = q[vc.system_index], v[vc.system_index] + 1e-4
    rng = np.random.default_rng(1)
    dq = 1e-9 * rng.standard_normal(q.size)
    f_q = vc.force_function(None, 0.0, 0, list(q + dq), list(v)) - vc.force_function(None, 0.0, 0, list(q - dq), list(v))
    dv = 1e-6 * rng.standard_normal(v.size)
    f_v = vc.force_function(None, 0.0, 0, list(q), list(v + dv)) - vc.force_function(None, 0.0, 0, list(q), list(v - dv))
    jq = vc.jacobian_matrix(q, v, 1.0, 0.0)
    jv = vc.jacobian_matrix(q, v, 0.0, 1.0)
    assert jq.nnz > 0 and np.all(jq.data != 0.0)
    # the Jacobian is that of the left-hand side: -d(force)/dq
    assert np.allclose(jq @ (2 * dq), -f_q, rtol=1e-5, atol=1e-6 * np.max(np.abs(f_q)))
    assert np.allclose(jv @ (2 * dv), -f_v, rtol=1e-6, atol=1e-6 * np.max(np.abs(f_v)))
    # and Exudyn accepts it (the container a time step uses)
    assert vc.jacobian_function(None, 0.0, 0, list(q), list(v), 1.0, 1e-3) is not None


def test_time_response_equals_the_connector_model() -> None:
    """The same forced response as the symbolic connectors (exact kinematics), to
    the Newton tolerance; contact forces agree at every output."""
    actuation = em.Actuation(force_n=lambda t: 20.0 * math.sin(2 * math.pi * 900.0 * t))
    options = ModelOptions(form="roller", damping=DampingSpec(rayleigh_mass_per_s=45.0, contact_damping_ratio=0.02))
    results = {}
    for kind in ("symbolic", "vectorized"):
        model = em.build_exudyn_model(REDUCED, options, actuation=actuation, user_function=kind)
        results[kind] = em.simulate(model, 2e-3, 2e-5, progress=False)
        assert results[kind].completed
    a, b = results["symbolic"].displacement_m, results["vectorized"].displacement_m
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))  # measured 5e-8
    fa, fb = results["symbolic"].min_contact_force_n, results["vectorized"].min_contact_force_n
    assert np.allclose(fa, fb, rtol=1e-6)


def test_vectorized_free_vibration_conserves_energy() -> None:
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", beam_theory="exudyn-linear"), user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    static = em.mechanical_energy_j(model, "initial").total
    data = model.mbs.systemData
    velocity = np.array(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    for node in model.screw_nodes:
        start = model.mbs.GetNodeODE2Index(node)
        velocity[start] = velocity[start + 2] = 1e-3
    data.SetODE2Coordinates_t(velocity, configuration=exu.ConfigurationType.Initial)
    start_energy = em.mechanical_energy_j(model, "initial").total
    energies: list[float] = []

    def record(sample: em.StepSample) -> bool:
        energies.append(em.mechanical_energy_j(model).total)
        return False

    result = em.simulate(model, 0.005, 2e-5, progress=False, spectral_radius=1.0, stop_on=record)
    assert result.completed and result.min_contact_force_n.min() > 0.0
    assert np.max(np.abs(np.array(energies) - start_energy)) / (start_energy - static) < 5e-4


def test_vectorized_oscillator_and_contact_loss() -> None:
    mass, k, f0 = 0.5, 3.0e9, 40.0
    model = em.build_hertz_oscillator(mass, k, f0, user_function="vectorized")
    result = em.solve_preload(model)
    delta0 = (f0 / k) ** (2.0 / 3.0)
    assert result.displacement_m == pytest.approx(delta0, rel=1e-9)
    analytic = math.sqrt(1.5 * f0 / (mass * delta0)) / (2.0 * math.pi)
    assert abs(em.linearized_modes(model, 1).frequencies_hz[0] / analytic - 1.0) < 1e-5
    force = lambda t: 300.0 * (t / 0.01) * math.sin(2 * math.pi * 500.0 * t)  # noqa: E731
    model = em.build_hertz_oscillator(1.0, 1.0e10, 100.0, 0.0, force, user_function="vectorized")
    run = em.simulate(model, 0.01, 1e-5, progress=False, stop_on="contact-loss")
    assert not run.completed and "contact lost" in run.message and run.min_contact_force_n[-1] == 0.0


def test_zone_mesh_with_lumped_contacts_has_no_contact_inside_an_element() -> None:
    design = dataclasses.replace(PRSADesign(), threads_per_roller=9, roller_length_m=3.6e-3)
    options = ModelOptions(form="roller", beam_theory="exudyn-linear", lumped_contacts=3, mesh=MeshSpec(zone_groups=3))
    model = em.build_exudyn_model(design, options, user_function="vectorized")
    assert model.off_node_contacts == 0 and len(model.mesh.node_z_m) == 12 + 11 + 3 + 2
    em.solve_preload(model, check_eigenvalues=False)
    got = em.linearized_modes(model, MODES).frequencies_hz
    assert np.all(np.abs(got / linear_elastic_hz(design, options) - 1.0) < 1e-5)


def test_bad_user_function() -> None:
    with pytest.raises(ValueError, match="user_function"):
        em.build_exudyn_model(REDUCED, ModelOptions(), user_function="numba")


@pytest.mark.parametrize("screw", ["beam", "reduced"])
def test_fast_viscous_law_equals_the_contact_law_set(screw: str) -> None:
    """The vectorized contacts' own evaluation of the default law (viscous, no series
    compliance; sparse G for the beam, dense for the reduced screw) equals
    ContactLawSet.force_n, also for open contacts and pulling damping forces."""
    spec = DampingSpec(contact_damping_ratio=0.05)
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", damping=spec, screw=screw), user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    vc = model._vectorized
    assert vc._viscous_hertz and isinstance(vc._g, np.ndarray) == (screw == "reduced")
    q, _ = em.types._state_vectors(model, "initial")
    q = q[vc.system_index]
    rng = np.random.default_rng(2)
    delta0 = vc.approaches_m(q)
    for scale in (0.1, 3.0):  # mostly closed; many contacts open
        dq = rng.standard_normal(q.size)
        dq *= scale * float(np.max(delta0)) / float(np.max(np.abs(vc.gap_map @ dq)))
        v = rng.standard_normal(q.size)  # approach rates up to 20 delta0 omega_ref: damping forces ~ F0
        v *= 20.0 * 2.0 * np.pi * 500.0 * float(np.max(delta0)) / float(np.max(np.abs(vc.gap_map @ v)))
        delta, rate = vc.interference_m + vc.gap_map @ (q + dq), vc.gap_map @ v
        expected = vc.hertz.force_n(delta, rate)
        assert np.any((delta > 0.0) & (expected == 0.0))  # pulling damping forces are clipped
        assert np.any(delta <= 0.0) or scale < 1.0
        assert np.allclose(vc.forces_n(q + dq, v), expected, rtol=1e-12, atol=1e-12 * float(np.max(expected)))
