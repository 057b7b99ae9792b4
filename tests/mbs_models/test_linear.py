"""Linear FE model: study mesh, support stiffness, rigid-screw closed forms, symmetry, modal FRF."""

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from contact_laws import Material, assembly_stiffness
from mbs_models import PRSADesign
from mbs_models.linear import build_linear_model, default_added_mass_kg, solve_modes
from mbs_models.receptance import direct_receptance, modal_damping_ratios, modal_receptance
from mbs_models.contact_loss import rigid_screw_support_matrix
from mbs_models.mesh import MeshSpec, screw_mesh
from mbs_models.options import DampingSpec, ModelOptions


@pytest.fixture(scope="module")
def design():
    return PRSADesign()


def test_study_mesh(design):
    mesh = screw_mesh(design)
    assert mesh.element_count == 97 and mesh.node_count == 98
    model = build_linear_model(design)
    assert model.dof_count == 490
    # nodes 13..87 (1-based) one per engaged thread, one pitch apart
    assert mesh.node_z_m[12:87] == pytest.approx(mesh.thread_z_m, abs=1e-12)
    assert np.diff(mesh.node_z_m[12:87]) == pytest.approx(np.full(74, 0.4e-3))
    assert mesh.node_z_m[0] == 0.0 and mesh.node_z_m[-1] == pytest.approx(0.256)


@pytest.mark.parametrize("form", ["study", "roller"])
def test_support_matrix_equals_contact_laws(design, form):
    model = build_linear_model(design, ModelOptions(form=form))
    reference = assembly_stiffness(design.thread_meshing(), design.contact_layout(), design.axial_preload_n).matrix
    assert rigid_screw_support_matrix(model) == pytest.approx(reference[:5, :5], rel=1e-9, abs=1e-9 * reference.max())


def _rigid_basis(model):
    """Rigid-body motions (ux, uy, uz, rx, ry) of the screw about the zone centre, as DOF vectors."""
    zc = model.design.nut_centre_m
    basis = np.zeros((model.layout.total, 5))
    for i, z in enumerate(model.mesh.node_z_m):
        arm = z - zc
        basis[5 * i + 0, [0, 4]] = [1.0, arm]  # ux = u_x + ry (z - zc)
        basis[5 * i + 1, [1, 3]] = [1.0, -arm]  # uy = u_y - rx (z - zc)
        basis[5 * i + 2, 2] = 1.0
        basis[5 * i + 3, 3] = 1.0
        basis[5 * i + 4, 4] = 1.0
    return basis


def test_rigid_screw_on_springs_closed_form(design):
    """A rigid screw on the thread springs: axial and coupled lateral/rocking frequencies.

    Closed form: the support matrix of contact_laws and the rigid-body mass
    (m, offset of the centre of mass from the zone centre, inertia of a rod plus the
    rotary inertia of its sections), solved as 1 x 1 and 2 x 2 problems.  The FE
    model restricted to rigid screw motion (Ritz projection) must give exactly these,
    and the flexible FE frequencies approach them from below as the screw stiffens.
    """
    model = build_linear_model(design, ModelOptions(added_mass_kg=0.0))
    k = assembly_stiffness(design.thread_meshing(), design.contact_layout(), design.axial_preload_n).matrix
    m = design.screw_mass_kg
    length = design.screw_length_m
    offset = length / 2 - design.nut_centre_m
    inertia = m * length**2 / 12 + m * offset**2 + m * design.screw_radius_m**2 / 4
    axial = math.sqrt(k[2, 2] / m) / (2 * math.pi)
    kk = np.array([[k[0, 0], k[0, 4]], [k[4, 0], k[4, 4]]])
    mm = np.array([[m, m * offset], [m * offset, inertia]])
    pair = np.sqrt(scipy.linalg.eigh(kk, mm, eigvals_only=True)) / (2 * math.pi)
    expected = np.sort([pair[0], pair[0], pair[1], pair[1], axial])

    basis = _rigid_basis(model)
    ritz = np.sqrt(scipy.linalg.eigh(basis.T @ model.stiffness @ basis, basis.T @ model.mass @ basis, eigvals_only=True))
    assert ritz / (2 * math.pi) == pytest.approx(expected, rel=1e-9)

    lowest = []
    fixed_springs = ModelOptions(added_mass_kg=0.0, thread_stiffness_n_per_m=float(model.contacts.series_tangent_n_per_m[0]))
    for factor in (1.0, 3.0, 9.0):  # stiffer screw, same thread springs
        stiffer = replace(design, screw_material=Material(210e9 * factor, 0.3, 7850.0))
        lowest.append(solve_modes(build_linear_model(stiffer, fixed_springs), 1).frequencies_hz[0])
    assert lowest[0] < lowest[1] < lowest[2] < pair[0]
    assert abs(lowest[2] / pair[0] - 1) < abs(lowest[1] / pair[0] - 1) < abs(lowest[0] / pair[0] - 1)


def test_doubled_modes_and_roller_phase(design):
    a = solve_modes(build_linear_model(design, ModelOptions(form="roller")), 12)
    turned = solve_modes(build_linear_model(replace(design, first_roller_angle_rad=0.3), ModelOptions(form="roller")), 12)
    assert turned.frequencies_hz == pytest.approx(a.frequencies_hz, rel=1e-7)
    lateral = [i for i, l in enumerate(a.labels) if l != "axial"]
    f = a.frequencies_hz
    for i in lateral[::2][:4]:  # lateral modes come in equal pairs (x and y)
        assert f[i + 1] == pytest.approx(f[i], rel=1e-7)


def test_roller_form_close_to_study_form(design):
    study = solve_modes(build_linear_model(design, ModelOptions(form="study")), 6)
    roller = solve_modes(build_linear_model(design, ModelOptions(form="roller")), 6)
    # the roller form adds roller dynamics and moves roller mass off the screw: a few percent
    assert roller.frequencies_hz[0] == pytest.approx(study.frequencies_hz[0], rel=0.01)  # measured 0.2-0.6 % (docs/exudyn.md)
    assert default_added_mass_kg(design, ModelOptions(form="roller")) == pytest.approx(design.nut_mass_kg)


def test_modal_receptance_equals_direct_solution(design):
    """Modal superposition with Rayleigh damping C = a M + b K equals the direct solution
    of (K - w^2 M + i w C) x = f (zeta_r = a / (2 w_r) + b w_r / 2)."""
    options = ModelOptions(
        mesh=MeshSpec(left_elements=3, right_elements=3, zone_elements=4),
        lumped_contacts=4,
    )
    model = build_linear_model(design, options)
    result = solve_modes(model, model.dof_count)
    b = np.array([0.0, 0.0, 1.0]) @ model.point_map(0.02)
    c = np.array([1.0, 0.0, 0.0]) @ model.point_map(design.nut_centre_m, np.array([design.screw_radius_m, 0.0]))
    c = c + np.array([0.0, 0.0, 1.0]) @ model.point_map(0.2)
    a_coef, b_coef = 20.0, 1e-6
    w_r = 2 * math.pi * result.frequencies_hz
    zeta = np.where(w_r > 0, a_coef / (2 * np.where(w_r > 0, w_r, 1)) + b_coef * w_r / 2, 0)
    freqs = np.array([150.0, 700.0, 2500.0])
    modal = modal_receptance(result, freqs, b, c, damping_ratio=zeta)
    m_red, k_red = model.reduced()
    c_red = a_coef * m_red + b_coef * k_red
    for f, h in zip(freqs, modal):
        w = 2 * math.pi * f
        x = np.linalg.solve(k_red - w**2 * m_red + 1j * w * c_red, b[model.free])
        assert h == pytest.approx(c[model.free] @ x, rel=1e-8)


def test_model_damping_modal_approximation(design):
    """The model's damping (Rayleigh on the beam + contact dampers) is nearly proportional:
    the modal (diagonal) approximation matches the direct solution near the peaks."""
    options = ModelOptions(damping=DampingSpec(rayleigh_mass_per_s=40.0, rayleigh_stiffness_s=5e-6, contact_damping_ratio=0.01))
    model = build_linear_model(design, options)
    result = solve_modes(model, 60)
    b = np.array([1.0, 0.0, 1.0]) / math.sqrt(2) @ model.point_map(0.0)
    c = np.array([1.0, 0.0, 0.0]) @ model.point_map(0.0)
    f1 = result.frequencies_hz[0]
    freqs = np.array([0.98 * f1, f1, 1.02 * f1])
    modal = modal_receptance(result, freqs, b, c)
    direct = direct_receptance(model, freqs, b, c)
    assert np.abs(modal) == pytest.approx(np.abs(direct), rel=0.02)
    zeta = modal_damping_ratios(result)
    assert 0 < zeta[0] < 0.2


def test_lumped_contacts_preserve_totals(design):
    model = build_linear_model(design, ModelOptions(lumped_contacts=5))
    assert model.contacts.count == 55
    reference = assembly_stiffness(design.thread_meshing(), design.contact_layout(), design.axial_preload_n).matrix
    lumped = rigid_screw_support_matrix(model)
    assert lumped[2, 2] == pytest.approx(reference[2, 2], rel=1e-12)
    assert lumped[0, 0] == pytest.approx(reference[0, 0], rel=1e-12)
    assert lumped[3, 3] < reference[3, 3]  # lumping loses part of the tilt stiffness


def test_user_thread_stiffness(design):
    model = build_linear_model(design, ModelOptions(thread_stiffness_n_per_m=2e6))
    assert model.contacts.series_tangent_n_per_m == pytest.approx(np.full(825, 2e6))
    roller = build_linear_model(design, ModelOptions(form="roller", thread_stiffness_n_per_m=2e6))
    assert roller.contacts.series_tangent_n_per_m == pytest.approx(np.full(825, 2e6))


def test_contact_loss_force_against_the_single_mode_closed_form():
    """``contact_loss_force_n`` at a resonance against an independent computation: the
    single-mode (modal) closed form.  At the natural frequency w_r of a lightly damped,
    well separated mode the response is ``x = phi (phi^T b) F / (i 2 zeta w_r^2)`` (mass-
    normalised phi), so a contact j opens at ``F = delta0_j 2 zeta w_r^2 / |g_j phi| |phi^T b|``
    (for a degenerate pair, the sum over the pair).  The other modes add a few per cent
    off resonance (1 % allowed); a factor-two error (e.g. a doubled estimate) fails."""
    from mbs_models.contact_system import preload_approach_m
    from mbs_models.contacts import contact_law_set
    from mbs_models.contact_loss import contact_approach_maps, contact_loss_force_n
    from mbs_models.receptance import modal_damping_ratios
    from mbs_models.presets import get_preset

    options = get_preset("study-calibrated").options_for("roller").at_contact_fidelity(15)
    model = build_linear_model(PRSADesign(), options)
    modes = solve_modes(model, 16)
    zeta = modal_damping_ratios(modes)
    screw, nut = contact_approach_maps(model)
    gaps = np.vstack([screw, nut])
    delta0 = preload_approach_m(contact_law_set(model.contacts, options))
    for index, direction in ((modes.first_of("axial"), [0.0, 0.0, 1.0]), (int(modes.elastic[0]), [1.0, 0.0, 0.0])):
        f = float(modes.frequencies_hz[index])
        pair = [i for i in modes.elastic if abs(modes.frequencies_hz[i] / f - 1.0) < 1e-6]
        b = np.array(direction) @ model.point_map(0.0)
        w = 2 * np.pi * f
        x = sum(modes.shapes[:, i] * (modes.shapes[:, i] @ b) / (2 * zeta[i] * w**2) for i in pair)
        closed_form = float(np.min(delta0 / np.abs(gaps @ x)))
        estimate = contact_loss_force_n(model, f, b)
        print(f"contact loss at {f:.2f} Hz: {estimate:.4g} N, single-mode closed form {closed_form:.4g} N")
        assert estimate == pytest.approx(closed_form, rel=0.01)  # measured: equal to 4 digits


def test_soft_thread_springs_give_sqrt_k_contact_modes_not_a_solver_failure():
    """Below the CLI's floor the Python API still answers: the swing pair of Table 1 is
    spring-dominated, so its frequency scales as sqrt(k) (the 1e3 N/m result scaled to
    1 N/m); the low-mode refinement once raised LinAlgError on its dependent subspace there."""
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.options import ModelOptions
    from mbs_models.parameters import PRSADesign

    design = PRSADesign()
    stiff = solve_modes(build_linear_model(design, ModelOptions(thread_stiffness_n_per_m=1e3)), 4)
    soft = solve_modes(build_linear_model(design, ModelOptions(thread_stiffness_n_per_m=1.0)), 4)
    assert soft.labels[0] == "swing" and soft.labels[1] == "swing"
    assert soft.frequencies_hz[:2] == pytest.approx(stiff.frequencies_hz[:2] / np.sqrt(1e3), rel=1e-3)
