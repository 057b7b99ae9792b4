"""Exudyn multibody model: cross-checks with the linear model, preload, symmetry,
energy, the analytic Hertz oscillator, time integration and its failure paths.

A reduced design keeps the suite fast: 5 threads per roller on a 2 mm roller
(pitch 0.4 mm as Table 1), so the model has 28 screw nodes, 11 rollers and 110
contacts; every check runs in well under a second.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

import exudyn as exu  # noqa: E402

from mbs_models import exudyn as em  # noqa: E402
from mbs_models.beam import BeamSection, beam_element_matrices  # noqa: E402
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.options import ModelOptions  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402

from tests.reduced import MODES, REDUCED, linear_elastic_hz  # noqa: E402


@pytest.fixture(scope="module")
def roller_model() -> em.ExudynModel:
    """Reduced roller-form model (Hertz law, exudyn-linear beam), preloaded."""
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", beam_theory="exudyn-linear"))
    em.solve_preload(model)
    return model


@pytest.fixture(scope="module")
def roller_modes(roller_model: em.ExudynModel) -> em.ExudynModes:
    return em.linearized_modes(roller_model, 12)


# -- beam formulation ------------------------------------------------------------------
@pytest.mark.parametrize("length_m", [0.4e-3, 1.0e-2])
def test_exudyn_linear_element_is_exudyns_linearised_element(length_m: float) -> None:
    """One free ObjectBeamGeometricallyExact, linearised by Exudyn, mapped to the
    linear model's DOF (ux, uy, uz, rx, ry = q0, q1, q2, theta0, -theta2), equals
    beam_element_matrices(..., "exudyn-linear") to round-off."""
    import exudyn.itemInterface as eii

    design = PRSADesign()
    options = ModelOptions()
    section_exu, _ = em.screw._screw_section(design, options)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = [
        mbs.AddNode(eii.NodeRigidBodyRxyz(referenceCoordinates=[0.0, 0.0, z] + list(em.system.SCREW_REFERENCE_ROTATION)))
        for z in (0.0, length_m)
    ]
    mbs.AddObject(eii.ObjectBeamGeometricallyExact(nodeNumbers=nodes, length=length_m, sectionData=section_exu))
    mbs.Assemble()
    m_exu, k_exu, _ = mbs.ComputeLinearizedSystem(em.system._static_settings())
    pick = np.array([0, 1, 2, 3, 5, 6, 7, 8, 9, 11])
    sign = np.array([1, 1, 1, 1, -1, 1, 1, 1, 1, -1.0])
    k_exu = k_exu[np.ix_(pick, pick)] * np.outer(sign, sign)
    m_exu = m_exu[np.ix_(pick, pick)] * np.outer(sign, sign)
    section = BeamSection(design.screw_radius_m, design.screw_material)
    k_lin, m_lin = beam_element_matrices(length_m, section, "exudyn-linear")
    assert np.max(np.abs(k_exu - k_lin)) <= 1e-9 * np.max(np.abs(k_lin))
    assert np.max(np.abs(m_exu - m_lin)) <= 1e-9 * np.max(np.abs(m_lin))
    # and it is not the IIE Timoshenko element (they differ in bending; for a
    # shear-dominated 0.4 mm element both tend to EI/L + kGA L/4 on the rotations)
    k_tim, _ = beam_element_matrices(length_m, section)
    if length_m > 1e-3:
        assert abs(k_tim[4, 4] / k_lin[4, 4] - 1.0) > 1e-2


def test_rotation_matrices_follow_exudyn_rxyz() -> None:
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    angles = np.array([[0.3, -0.2, 0.5], [math.pi / 2, 0.0, math.pi / 2], [-1.0, 0.7, 2.0]])
    ours = em.rotation_matrices_rxyz(angles)
    for a, r in zip(angles, ours):
        assert np.allclose(r, RotXYZ2RotationMatrix(a), atol=1e-15)


# -- linear model vs Exudyn ------------------------------------------------------------
def test_frequencies_equal_the_linear_models_with_the_same_element(roller_modes: em.ExudynModes) -> None:
    reference = linear_elastic_hz(REDUCED, ModelOptions(form="roller", beam_theory="exudyn-linear"))
    got = roller_modes.frequencies_hz[:MODES]
    assert np.all(np.abs(got / reference - 1.0) < 1e-5), (got, reference)


def test_fast_linearisation_is_close(roller_model: em.ExudynModel) -> None:
    reference = linear_elastic_hz(REDUCED, ModelOptions(form="roller", beam_theory="exudyn-linear"))
    got = em.linearized_modes(roller_model, MODES, method="exudyn").frequencies_hz
    assert np.all(np.abs(got / reference - 1.0) < 1e-4), (got, reference)


def test_frequencies_within_one_percent_of_the_timoshenko_linear_model(roller_modes: em.ExudynModes) -> None:
    reference = linear_elastic_hz(REDUCED, ModelOptions(form="roller", beam_theory="timoshenko"))
    got = roller_modes.frequencies_hz[:MODES]
    assert np.all(np.abs(got / reference - 1.0) < 1e-2), (got, reference)
    # the elements differ: the discretisation error is visible, not zero
    assert np.max(np.abs(got / reference - 1.0)) > 1e-4


@pytest.mark.parametrize(
    "changes",
    [
        {"form": "study"},
        {"form": "roller", "nut": "rigid"},
        {"form": "roller", "stiffness_scale": 0.05, "extra_mass_kg": 0.5},
    ],
    ids=["study-form", "rigid-nut", "scaled-stiffness"],
)
@pytest.mark.parametrize("law", ["hertz", "linear"])
def test_other_forms_and_laws_agree_with_the_linear_model(changes: dict, law: str) -> None:
    options = ModelOptions(beam_theory="exudyn-linear", **changes)
    model = em.build_exudyn_model(REDUCED, options, contact_law=law)
    result = em.solve_preload(model)
    assert result.negative_eigenvalues == 0
    assert abs(result.displacement_error) < 1e-6
    got = em.linearized_modes(model, MODES).frequencies_hz
    reference = linear_elastic_hz(REDUCED, options)
    # + 1 mHz: with the scaled stiffness the reduced design (a 2 mm engaged zone) swings
    # at 5 Hz, near the finite-difference linearisation's round-off level (absolute in w^2)
    assert np.all(np.abs(got - reference) < 1e-5 * reference + 1e-3), (got, reference)


def test_lumped_contacts_on_nodes_agree_with_the_linear_model() -> None:
    """6 threads in 2 groups of 3: the group means are thread nodes."""
    design = dataclasses.replace(PRSADesign(), threads_per_roller=6, roller_length_m=2.4e-3)
    options = ModelOptions(form="roller", beam_theory="exudyn-linear", lumped_contacts=2)
    model = em.build_exudyn_model(design, options)
    assert len(model.screw_side_contacts) == 22 and model.off_node_contacts == 0
    em.solve_preload(model, check_eigenvalues=False)
    got = em.linearized_modes(model, MODES).frequencies_hz
    assert np.all(np.abs(got / linear_elastic_hz(design, options) - 1.0) < 1e-5)


def test_damping_is_rayleigh_on_the_beam_plus_viscous_contacts() -> None:
    """Linearised D (Exudyn, numerical) = a M_beam + b K_beam + sum c g g^T with
    c = 2 zeta k_t / (2 pi f_ref); carriers undamped."""
    from mbs_models.linear import _carrier_springs
    from mbs_models.options import DampingSpec

    spec = DampingSpec(rayleigh_mass_per_s=10.0, rayleigh_stiffness_s=1e-6, contact_damping_ratio=0.02)
    options = ModelOptions(form="roller", beam_theory="exudyn-linear", damping=spec)
    model = em.build_exudyn_model(REDUCED, options)
    em.solve_preload(model, check_eigenvalues=False)
    _, _, damping = model.mbs.ComputeLinearizedSystem(em.system._static_settings())
    linear = build_linear_model(REDUCED, options)
    bare = build_linear_model(REDUCED, ModelOptions(beam_theory="exudyn-linear", bare=True))
    beam_mass = np.zeros_like(linear.mass)
    beam_mass[: bare.mass.shape[0], : bare.mass.shape[0]] = bare.mass
    carriers = np.zeros_like(linear.mass)
    for i, theta in enumerate(linear.contacts.roller_angles_rad):
        sl = linear.layout.roller_slice(i)
        for g6, k in _carrier_springs(theta, REDUCED.contact_angle_rad, options):
            carriers[sl, sl] += k * np.outer(g6, g6)
    contact_stiffness = linear.stiffness - linear.beam_stiffness - carriers
    expected_linear = 10.0 * beam_mass + 1e-6 * linear.beam_stiffness + 0.04 / (2 * math.pi * 500.0) * contact_stiffness
    ex, li, sign = model.linear_dof_map()
    t = np.zeros((linear.layout.total, damping.shape[0]))
    t[li, ex] = sign
    expected = t.T @ expected_linear @ t
    free = np.setdiff1d(np.arange(damping.shape[0]), model.locked_coordinates)
    got = 0.5 * (damping + damping.T)[np.ix_(free, free)]
    assert np.max(np.abs(got - expected[np.ix_(free, free)])) < 1e-5 * np.max(np.abs(expected))


# -- preload ---------------------------------------------------------------------------
def test_preload_deflection_forces_and_eigenvalues(roller_model: em.ExudynModel) -> None:
    result = roller_model.preload
    contacts = roller_model.contacts
    assert result is not None and contacts is not None
    # secant deflections of the two sides (k_secant = k_t / 1.5), projected on the axis
    f0 = contacts.preload_n
    approach = 1.5 * f0 / contacts.screw_tangent_n_per_m + 1.5 * f0 / contacts.nut_tangent_n_per_m
    expected = float(np.mean(approach)) / math.sin(REDUCED.contact_angle_rad)
    assert abs(result.displacement_m / expected - 1.0) < 1e-4
    assert np.allclose(result.screw_side_forces_n, f0, rtol=1e-4)
    assert np.allclose(result.nut_side_forces_n, f0, rtol=1e-4)
    assert result.negative_eigenvalues == 0 and result.lowest_eigenvalue_rad2_per_s2 > 0.0
    # the preload is what the design says: axial sum of the screw-side forces
    axial = float(np.sum(result.screw_side_forces_n * contacts.normals[:, 2]))
    assert axial == pytest.approx(REDUCED.axial_preload_n, rel=1e-6)


def test_contact_forces_from_python_kinematics_match_exudyn(roller_model: em.ExudynModel) -> None:
    forces = roller_model.contact_forces_n("initial")
    objects = roller_model.screw_side_contacts + roller_model.nut_side_contacts
    normals = np.concatenate([roller_model.contacts.normals] * 2)
    roller_model.mbs.systemData.SetSystemState(
        roller_model.mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Initial),
        configuration=exu.ConfigurationType.Current,
    )
    exudyn_forces = np.array(
        [-np.dot(roller_model.mbs.GetObjectOutput(o, exu.OutputVariableType.Force), n)
         for o, n in zip(objects, normals)]
    )
    assert np.allclose(forces, exudyn_forces, rtol=1e-9)


def test_linear_springs_deflect_by_the_tangent_compliance() -> None:
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller"), contact_law="linear")
    result = em.solve_preload(model, check_eigenvalues=False)
    contacts = model.contacts
    f0 = contacts.preload_n
    expected = float(np.mean(f0 / contacts.screw_tangent_n_per_m + f0 / contacts.nut_tangent_n_per_m))
    assert result.displacement_m == pytest.approx(expected / math.sin(REDUCED.contact_angle_rad), rel=1e-6)
    assert result.newton_iterations[0] == 0


# -- symmetry --------------------------------------------------------------------------
def test_eleven_fold_symmetry_doubles_the_lateral_modes(roller_modes: em.ExudynModes) -> None:
    freqs, labels = roller_modes.frequencies_hz, roller_modes.labels
    lateral = [f for f, label in zip(freqs, labels) if label != "axial"]
    axial = [f for f, label in zip(freqs, labels) if label == "axial"]
    assert len(axial) >= 1
    pairs = np.array(lateral[: 2 * (len(lateral) // 2)]).reshape(-1, 2)
    assert pairs.shape[0] >= 4
    assert np.all(np.abs(pairs[:, 1] / pairs[:, 0] - 1.0) < 1e-6), pairs
    assert np.all(np.diff(pairs[:, 0]) / pairs[1:, 0] > 1e-3)  # distinct pairs, not a numbering artefact


# -- the analytic case: one mass on a preloaded Hertz spring --------------------------
def test_hertz_oscillator_linearised_frequency() -> None:
    mass, k, f0 = 0.5, 3.0e9, 40.0
    model = em.build_hertz_oscillator(mass, k, f0)
    result = em.solve_preload(model)
    delta0 = (f0 / k) ** (2.0 / 3.0)
    assert result.displacement_m == pytest.approx(delta0, rel=1e-9)
    analytic = math.sqrt(1.5 * f0 / (mass * delta0)) / (2.0 * math.pi)
    got = em.linearized_modes(model, 1).frequencies_hz[0]
    assert abs(got / analytic - 1.0) < 1e-5


def _oscillator_energy_error(time_step_s: float, spectral_radius: float = 1.0) -> float:
    """Largest |E(t) - E(0)| / E_vibration of a free vibration at 0.4 delta0."""
    mass, k, f0 = 1.0, 1.0e10, 100.0
    model = em.build_hertz_oscillator(mass, k, f0)
    em.solve_preload(model, check_eigenvalues=False)
    data = model.mbs.systemData
    velocity = np.array(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    velocity[2] = 0.01
    data.SetODE2Coordinates_t(velocity, configuration=exu.ConfigurationType.Initial)
    result = em.simulate(model, 0.01, time_step_s, progress=False, spectral_radius=spectral_radius,
                         relative_tolerance=1e-12, absolute_tolerance=1e-12)
    assert result.completed
    delta = (f0 / k) ** (2.0 / 3.0) + result.displacement_m[:, 2]
    energy = 0.5 * mass * result.velocity_m_per_s[:, 2] ** 2 + 0.4 * k * delta**2.5 - f0 * delta
    return float(np.max(np.abs(energy - energy[0]))) / (0.5 * mass * 0.01**2)


def test_hertz_oscillator_conserves_energy_to_second_order() -> None:
    """rho_inf = 1 is the trapezoidal rule: exact energy for a linear spring, an
    O(h^2) error for the Hertz law.  omega h = 0.11 and 0.057 (900 Hz): the
    error must fall by about 4 and stay below 2 (omega h)^2 / 48 (the measured
    constant is 1/48)."""
    coarse, fine = _oscillator_energy_error(2e-5), _oscillator_energy_error(1e-5)
    omega_h = 2 * math.pi * 904.76 * 1e-5
    assert 3.0 < coarse / fine < 5.0
    assert fine < 2.0 * omega_h**2 / 48.0
    # numerical damping is detected: rho_inf = 0.6 dissipates far more
    assert _oscillator_energy_error(2e-5, spectral_radius=0.6) > 10.0 * fine


def test_free_vibration_of_the_screw_conserves_energy(roller_model: em.ExudynModel) -> None:
    """Whole model, zero damping, rho_inf = 1: total energy (kinetic + beam and
    carrier strain energy + Hertz potential + preload potential) is conserved.
    Amplitude 0.25 um against 15 um static approach: the Hertz law is nearly
    linear, the trapezoidal rule then conserves energy to the Newton tolerance;
    measured 4e-5 of the vibration energy (h = 20 us), with rho_inf = 0.8 the
    loss is 7e-3.  Tolerance 5e-4."""
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", beam_theory="exudyn-linear"))
    em.solve_preload(model, check_eigenvalues=False)
    static = em.mechanical_energy_j(model, "initial").total
    data = model.mbs.systemData
    velocity = np.array(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    for node in model.screw_nodes:
        start = model.mbs.GetNodeODE2Index(node)
        velocity[start] = velocity[start + 2] = 1e-3
    data.SetODE2Coordinates_t(velocity, configuration=exu.ConfigurationType.Initial)
    start_energy = em.mechanical_energy_j(model, "initial").total
    vibration = start_energy - static
    assert vibration > 0.0
    energies: list[float] = []

    def record(sample: em.StepSample) -> bool:
        energies.append(em.mechanical_energy_j(model).total)
        return False

    result = em.simulate(model, 0.005, 2e-5, progress=False, spectral_radius=1.0, stop_on=record)
    assert result.completed and result.min_contact_force_n.min() > 0.0
    error = np.max(np.abs(np.array(energies) - start_energy)) / vibration
    assert error < 5e-4


# -- time integration ------------------------------------------------------------------
def test_simulation_records_outputs_and_starts_at_the_preload() -> None:
    actuation = em.Actuation(force_n=lambda t: 20.0 * math.sin(2 * math.pi * 900.0 * t))
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller"), actuation=actuation)
    result = em.simulate(model, 2e-3, 2e-5, output_every=5, progress=False)
    assert result.completed and result.steps == 100
    assert result.time_s.size == 21 and result.time_s[0] == 0.0
    assert result.time_s[-1] == pytest.approx(2e-3)
    assert np.allclose(result.displacement_m[0], 0.0)
    assert np.allclose(result.actuation_n, 20.0 * np.sin(2 * math.pi * 900.0 * result.time_s))
    assert 0.0 < np.max(np.abs(result.displacement_m[:, 2])) < 1e-6
    f0 = model.contacts.preload_n[0]
    assert np.all(np.abs(result.min_contact_force_n / f0 - 1.0) < 0.1)
    assert result.response_z_m == pytest.approx(float(model.mesh.thread_z_m[-1]))


def test_contact_loss_stops_the_run_and_keeps_the_data() -> None:
    force = lambda t: 300.0 * (t / 0.01) * math.sin(2 * math.pi * 500.0 * t)  # noqa: E731
    model = em.build_hertz_oscillator(1.0, 1.0e10, 100.0, 0.0, force)
    result = em.simulate(model, 0.01, 1e-5, progress=False, stop_on="contact-loss")
    assert not result.completed and "contact lost" in result.message
    assert result.min_contact_force_n[-1] == 0.0 and np.all(result.min_contact_force_n[:-1] > 0.0)
    assert 0.0 < result.stopped_at_s < 0.01
    assert result.time_s[-1] == pytest.approx(result.stopped_at_s)
    assert result.steps == result.time_s.size - 1


def test_a_failing_run_returns_what_was_computed() -> None:
    def force(t: float) -> float:
        if t > 2e-3:
            raise ZeroDivisionError("actuation failed")
        return 10.0 * math.sin(2 * math.pi * 500.0 * t)

    model = em.build_hertz_oscillator(1.0, 1.0e10, 100.0, 0.0, force)
    result = em.simulate(model, 5e-3, 1e-5, progress=False)
    assert not result.completed and "actuation failed" in result.message
    assert result.stopped_at_s == pytest.approx(2e-3)
    assert result.time_s.size == 201


# -- input checks and import discipline ------------------------------------------------
@pytest.mark.parametrize(
    "call, match",
    [
        (lambda m: em.simulate(m, -1.0, 1e-5), "duration_s"),
        (lambda m: em.simulate(m, 1e-3, 1e-2), "time_step_s"),
        (lambda m: em.simulate(m, 1e-3, 1e-5, output_every=0), "output_every"),
        (lambda m: em.simulate(m, 1e-3, 1e-5, spectral_radius=1.5), "spectral_radius"),
        (lambda m: em.simulate(m, 1e-3, 1e-5, stop_on="never"), "stop_on"),
        (lambda m: em.linearized_modes(m, 0), "count"),
    ],
)
def test_bad_arguments_are_rejected_before_running(call, match: str) -> None:
    model = em.build_hertz_oscillator(1.0, 1.0e10, 100.0)
    with pytest.raises(ValueError, match=match):
        call(model)


def test_bad_build_arguments() -> None:
    with pytest.raises(ValueError, match="contact_law"):
        em.build_exudyn_model(REDUCED, ModelOptions(), contact_law="cubic")
    with pytest.raises(ValueError, match="direction"):
        em.Actuation(force_n=lambda t: 0.0, direction=(0.0, 0.0, 2.0))
    with pytest.raises(ValueError, match="response_z_m"):
        em.build_exudyn_model(REDUCED, ModelOptions(), response_z_m=1.0)
    with pytest.raises(ValueError, match="mass_kg"):
        em.build_hertz_oscillator(0.0, 1e10, 100.0)


def test_only_the_exudyn_module_imports_exudyn() -> None:
    code = (
        "import sys, mbs_models, mbs_models.linear, mbs_models.presets, mbs_models.exudyn, contact_laws\n"
        "assert 'exudyn' not in sys.modules, 'exudyn imported at import time'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_no_code_outside_the_exudyn_package_imports_exudyn() -> None:
    """The package boundary: every ``import exudyn`` of the project's code is in
    ``mbs_models/exudyn/`` (scanned with the ast module, so comments don't count)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    offenders = []
    for folder in ("contact_laws", "mbs_models", "comparisons", "benchmarks"):
        for path in (root / folder).rglob("*.py"):
            if (root / "mbs_models" / "exudyn") in path.parents:
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                    [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
                )
                if any(n == "exudyn" or n.startswith("exudyn.") for n in names):
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert offenders == []


def test_hunt_crossley_needs_the_vectorized_contacts() -> None:
    from mbs_models.options import DampingSpec

    options = ModelOptions(form="roller", damping=DampingSpec(contact_damping_ratio=0.02, contact_damping_model="hunt-crossley"))
    with pytest.raises(ValueError, match="vectorized"):
        em.build_exudyn_model(REDUCED, options, user_function="symbolic")
    with pytest.raises(ValueError, match="contact_damping_model"):
        DampingSpec(contact_damping_model="coulomb")  # type: ignore[arg-type]
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    preload = em.solve_preload(model)
    assert preload.force_error < 1e-6


@pytest.mark.parametrize("screw", ["beam", "reduced"])
def test_initial_offset_from_a_linear_mode_is_a_free_vibration_of_that_mode(screw: str) -> None:
    """A linear mode shape mapped to Exudyn's coordinates (ode2_offset_from_linear: the
    beam's node coordinates, or the reduced screw's modal projection) and released
    without damping vibrates at the mode's frequency with the mode's amplitude at the
    sensor: the mapping of DOF and signs is right."""
    from mbs_models.linear import build_linear_model, solve_modes

    options = ModelOptions(form="roller", beam_theory="exudyn-linear" if screw == "beam" else "timoshenko", screw=screw)
    linear = solve_modes(build_linear_model(REDUCED, options), 20)
    axial = linear.first_of("axial")
    f = float(linear.frequencies_hz[axial])
    shape = linear.shapes[:, axial]
    z_sensor = float(linear.model.mesh.thread_z_m[-1])
    sensor = np.array([0.0, 0.0, 1.0]) @ linear.model.point_map(z_sensor)
    scale = 1e-7 / abs(sensor @ shape)  # 0.1 um at the sensor
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    em.solve_preload(model)
    offset = em.ode2_offset_from_linear(model, scale * shape, np.zeros_like(shape))
    periods = 6
    record = em.simulate(model, periods / f, 1.0 / (f * 200), progress=False, spectral_radius=1.0, initial_offset=offset)
    z = record.displacement_m[:, 2]
    assert record.completed
    assert z[0] == pytest.approx(scale * (sensor @ shape), rel=1e-6 if screw == "beam" else 1e-3)
    assert np.max(np.abs(z)) == pytest.approx(abs(z[0]), rel=0.01)
    # period from the zero crossings
    t = record.time_s
    i = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    crossings = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    assert 1.0 / np.mean(np.diff(crossings)) == pytest.approx(f, rel=2e-3)
    # the model's preloaded initial state is restored afterwards
    q, _ = em.types._state_vectors(model, "initial")
    again = em.simulate(model, 1.0 / f, 1.0 / (f * 50), progress=False)
    assert np.max(np.abs(again.displacement_m)) < 1e-15
