"""Axially elastic rollers in the Exudyn model (``ModelOptions.roller_axial = "elastic"``,
:mod:`mbs_models.exudyn.roller_bars`) against the linear model's (:mod:`mbs_models.roller_bars`).

Reduced design (tests/reduced.py, 5 threads per roller: 4 relative axial coordinates per
roller) with the three-body share, whose screw-side and nut-side thread loads differ:

* Exudyn's own linearisation at its preloaded state is the linear FE with elastic rollers:
  the stiffness and mass matrices on the linear model's DOF (through ``linear_dof_map``, the
  bars' coordinates included) and the frequencies to the rigid-roller cross-check's tolerance
  (tests/mbs_models/test_exudyn_vectorized.py, test_exudyn_physics.py: 1e-5); the reduced
  screw's equal the linear model's on the same basis (test_exudyn_reduced.py: 2e-6);
* the preloaded static state carries the three-body share on each side, contact by contact;
* bars 1000 times softer make the elastic rollers differ from rigid ones by far more than the
  cross-check's error, and Exudyn still follows the linear model;
* the same with torsion and a drive, lumped thread groups and opposed flanks;
* a free vibration conserves the energy (the bar objects' mass and stiffness in the time
  integration);
* only the vectorized Hertz contacts take elastic rollers; rigid rollers build no bars.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

import exudyn as exu  # noqa: E402

from mbs_models import exudyn as em  # noqa: E402
from mbs_models import load_share  # noqa: E402
from mbs_models.contacts import build_contacts, nonlinear_model_refusal  # noqa: E402
from mbs_models.drive import DriveTrain  # noqa: E402
from mbs_models.exudyn.tangent import _linearize  # noqa: E402
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.mesh import MeshSpec  # noqa: E402
from mbs_models.options import ModelOptions  # noqa: E402
from mbs_models.validation import exudyn_coordinates  # noqa: E402
from tests.reduced import MODES, REDUCED, linear_elastic_hz  # noqa: E402

THREE_BODY = dataclasses.replace(REDUCED, load_share="three-body")
ELASTIC = ModelOptions(form="roller", beam_theory="exudyn-linear", roller_axial="elastic")


def _preloaded(design, options: ModelOptions) -> em.ExudynModel:
    model = em.build_exudyn_model(design, options, user_function="vectorized")
    em.solve_preload(model)
    return model


@pytest.fixture(scope="module")
def beam_model() -> em.ExudynModel:
    return _preloaded(THREE_BODY, ELASTIC.with_(nut="rigid"))


def test_the_bars_are_the_linear_models(beam_model) -> None:
    """One ``NodeGenericODE2`` of ``nodes - 1`` coordinates per roller, the linear model's
    bar DOF; the linearised K (central differences, measured 1.3e-8 of its largest entry)
    and M (round-off) on the linear model's DOF are its matrices."""
    options = ELASTIC.with_(nut="rigid")
    linear = build_linear_model(THREE_BODY, options)
    bars = beam_model.roller_bars
    assert bars is not None and len(bars.nodes) == THREE_BODY.roller_count
    assert bars.bars.dofs_per_roller == linear.layout.roller_bar_dofs == THREE_BODY.threads_per_roller - 1
    assert beam_model.ode2_size == exudyn_coordinates(THREE_BODY, options.with_(roller_axial="rigid")) + (
        THREE_BODY.roller_count * linear.layout.roller_bar_dofs)
    m, k, free = _linearize(beam_model)
    ex, li, sign = beam_model.linear_dof_map()
    assert sorted(li) == list(range(linear.layout.total))
    t = np.zeros((linear.layout.total, beam_model.ode2_size))
    t[li, ex] = sign
    expected_k = (t.T @ linear.stiffness @ t)[np.ix_(free, free)]
    expected_m = (t.T @ linear.mass @ t)[np.ix_(free, free)]
    assert np.max(np.abs(k - expected_k)) < 1e-7 * np.max(np.abs(expected_k))
    assert np.max(np.abs(m - expected_m)) < 1e-12 * np.max(np.abs(expected_m))


def test_preloaded_state_carries_the_three_body_share_on_each_side(beam_model) -> None:
    """At the preloaded state (the whole approach as interference, the share's G^T F0 as the
    dead preload) every contact carries its side's share force (measured 3e-15); the sides do
    differ."""
    contacts = build_contacts(THREE_BODY, ELASTIC)
    assert contacts.nut_preload_n is not None
    scale = float(contacts.preload_n.max())
    assert np.max(np.abs(contacts.preload_n - contacts.nut_preload_n)) > 1e-3 * scale
    result = beam_model.preload
    assert result is not None and result.negative_eigenvalues == 0
    assert result.expected_displacement_m == 0.0 and abs(result.displacement_error) < 1e-9
    assert np.max(np.abs(result.screw_side_forces_n - contacts.preload_n)) < 1e-9 * scale
    assert np.max(np.abs(result.nut_side_forces_n - contacts.nut_preload_n)) < 1e-9 * scale
    assert result.force_error < 1e-9  # against each side's own preload


@pytest.mark.parametrize("nut", ["ground", "rigid"])
def test_linearised_frequencies_equal_the_linear_model(beam_model, nut: str) -> None:
    """Measured: the swing pair 4e-6 (as with rigid rollers, 3e-6), the others <= 3e-9."""
    options = ELASTIC.with_(nut=nut)
    model = beam_model if nut == "rigid" else _preloaded(THREE_BODY, options)
    got = em.linearized_modes(model, MODES)
    reference = linear_elastic_hz(THREE_BODY, options)
    assert np.all(np.abs(got.frequencies_hz / reference - 1.0) < 1e-5)


def test_the_reduced_screw_is_the_linear_model_on_its_basis() -> None:
    """The reduced screw with elastic rollers: Exudyn's K and M are the linear model's with
    its screw DOF replaced by ``T eta`` (the bars' DOF kept; measured 4e-13 and 1e-16), and so
    are the frequencies (test_exudyn_reduced.py's check, 2e-6), but for the swing pair at
    22 Hz: its eigenvalue is 1e-13 of the bars' axial modes' (2 MHz), so the eigensolver's
    round-off moves it by up to ~1e-5 with the BLAS summation order (measured 3e-6 and 1e-5
    in two runs; with rigid rollers 5e-8)."""
    model = _preloaded(THREE_BODY, ELASTIC.with_(screw="reduced"))
    assert model.preload.force_error < 1e-9
    linear = build_linear_model(THREE_BODY, ELASTIC)
    screw, mbs = model.reduced_screw, model.mbs
    n = linear.layout.screw_dofs
    t = np.zeros((linear.layout.total, screw.size + linear.layout.total - n))
    t[:n, : screw.size] = screw.basis
    t[n:, screw.size :] = np.eye(linear.layout.total - n)
    k_basis, m_basis = t.T @ linear.stiffness @ t, t.T @ linear.mass @ t
    # Exudyn's coordinates in the order of t's columns: modal, rollers, bars (no nut, no torsion)
    order = list(model.screw_modal_index())
    order += [mbs.GetNodeODE2Index(node) + j for node in model.roller_nodes for j in range(6)]
    order += [mbs.GetNodeODE2Index(node) + j for node in model.roller_bars.nodes
              for j in range(model.roller_bars.bars.dofs_per_roller)]
    m, k, free = _linearize(model)
    assert free.size == model.ode2_size == len(order)
    position = np.argsort(free)[np.searchsorted(free, order, sorter=np.argsort(free))]
    assert np.max(np.abs(k[np.ix_(position, position)] - k_basis)) < 1e-11 * np.max(np.abs(k_basis))
    assert np.max(np.abs(m[np.ix_(position, position)] - m_basis)) < 1e-14 * np.max(np.abs(m_basis))
    omega2 = scipy.linalg.eigh(k_basis, m_basis, eigvals_only=True)
    hz = np.sqrt(np.abs(omega2)) / (2 * np.pi)
    expected = hz[hz > 10.0][:MODES]
    error = np.abs(em.linearized_modes(model, MODES).frequencies_hz / expected - 1.0)
    assert np.all(error[:2] < 5e-5) and np.all(error[2:] < 2e-6), error


def test_soft_bars_move_the_modes_and_exudyn_follows() -> None:
    """With EA_r / 1000 the elastic rollers' frequencies leave the rigid rollers' by up to 5e-5
    (the axial and 3-node bending modes), ten times the cross-check's error and more: the
    Exudyn model follows the linear model with elastic rollers (measured <= 3.5e-6)."""
    base = load_share.roller_root_axial_stiffness_n
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(load_share, "roller_root_axial_stiffness_n", lambda design: 1e-3 * base(design))
        got = em.linearized_modes(_preloaded(THREE_BODY, ELASTIC), MODES).frequencies_hz
        elastic = linear_elastic_hz(THREE_BODY, ELASTIC)
        rigid = linear_elastic_hz(dataclasses.replace(REDUCED, load_share="elastic"), ELASTIC.with_(roller_axial="rigid"))
    assert np.max(np.abs(elastic / rigid - 1.0)) > 3e-5
    assert np.all(np.abs(got / elastic - 1.0) < 1e-5)
    axial = slice(6, None)  # axial and 3-node bending: the bars' modes, error ~1e-9
    assert np.all(np.abs(got[axial] / elastic[axial] - 1.0) < 0.01 * np.abs(elastic[axial] / rigid[axial] - 1.0))


@pytest.mark.parametrize(
    "changes",
    [{"drive": DriveTrain(), "supports": "design"}, {"lumped_contacts": 3, "mesh": MeshSpec(zone_groups=3)},
     {"preload_arrangement": "opposed-flanks"}],
    ids=["screw-drive", "lumped-3", "opposed-flanks"],
)
def test_elastic_rollers_with_other_options(changes: dict) -> None:
    """Torsion and a drive (the lead coupling on the rollers' spin), lumped thread groups (a bar
    node per group), opposed flanks (both flanks of a thread on its node): the share on each
    side at the preloaded state and the linear model's frequencies (measured <= 3.4e-6)."""
    options = ELASTIC.with_(**changes)
    model = _preloaded(THREE_BODY, options)
    linear = build_linear_model(THREE_BODY, options)
    assert model.roller_bars.bars.dofs_per_roller == linear.layout.roller_bar_dofs
    assert model.preload.force_error < 1e-9 and model.preload.negative_eigenvalues == 0
    got = em.linearized_modes(model, MODES).frequencies_hz
    assert np.all(np.abs(got / linear_elastic_hz(THREE_BODY, options) - 1.0) < 1e-5)


def test_free_vibration_conserves_the_energy() -> None:
    """No damping, rho_inf = 1 (test_exudyn_vectorized.py's check): kinetic + structural
    (the bars' strain in it) + Hertz + the preload's potential (the rollers' dead loads in it)."""
    model = _preloaded(THREE_BODY, ELASTIC)
    static = em.mechanical_energy_j(model, "initial").total
    data = model.mbs.systemData
    velocity = np.array(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    for node in model.screw_nodes:
        start = model.mbs.GetNodeODE2Index(node)
        velocity[start] = velocity[start + 2] = 1e-3
    data.SetODE2Coordinates_t(velocity, configuration=exu.ConfigurationType.Initial)
    start_energy = em.mechanical_energy_j(model, "initial").total
    energies: list[float] = []
    stretch: list[float] = []
    bar_index = np.concatenate([model.mbs.GetNodeODE2Index(n) + np.arange(model.roller_bars.bars.dofs_per_roller)
                                for n in model.roller_bars.nodes])

    def record(sample: em.StepSample) -> bool:
        energies.append(em.mechanical_energy_j(model).total)
        q = np.asarray(data.GetODE2Coordinates(configuration=exu.ConfigurationType.Current))
        stretch.append(float(np.max(np.abs(q[bar_index]))))
        return False

    result = em.simulate(model, 0.003, 2e-5, progress=False, spectral_radius=1.0, stop_on=record)
    assert result.completed and result.min_contact_force_n.min() > 0.0
    assert max(stretch) > 0.0  # the bars do stretch
    assert np.max(np.abs(np.array(energies) - start_energy)) / (start_energy - static) < 5e-4


def test_only_the_vectorized_hertz_contacts_take_elastic_rollers() -> None:
    for law, kind in (("hertz", "symbolic"), ("hertz", "python"), ("linear", "vectorized")):
        with pytest.raises(ValueError, match="roller_axial = 'elastic' needs contact_law = 'hertz' with "
                                             "user_function = 'vectorized'"):
            em.build_exudyn_model(THREE_BODY, ELASTIC, contact_law=law, user_function=kind)  # type: ignore[arg-type]
    rigid = em.build_exudyn_model(REDUCED, ModelOptions(form="roller"), user_function="vectorized")
    assert rigid.roller_bars is None and rigid.ode2_size == exudyn_coordinates(REDUCED, ModelOptions(form="roller"))


def test_the_nonlinear_commands_take_elastic_rollers() -> None:
    """``prsa frf`` / ``prsa crosscheck`` / ``prsa hbm``'s check: elastic rollers and the
    three-body share are taken, with manufacturing errors through the errors' equilibrium
    (``error_gaps``: from the three-body share, below) and not by the track (no ``error_gaps``);
    on rigid rollers the three-body share is refused with the way to run it."""
    assert nonlinear_model_refusal(THREE_BODY, error_gaps=False, roller_axial="elastic") is None
    assert nonlinear_model_refusal(THREE_BODY, error_gaps=True, roller_axial="elastic") is None
    assert nonlinear_model_refusal(REDUCED, roller_axial="elastic") is None
    with_errors = dataclasses.replace(THREE_BODY, errors=dataclasses.replace(THREE_BODY.errors, screw_lead_error_um=0.2))
    assert nonlinear_model_refusal(with_errors, error_gaps=True, roller_axial="elastic") is None
    assert "rigid rollers" in nonlinear_model_refusal(with_errors, error_gaps=False, roller_axial="elastic")
    refusal = nonlinear_model_refusal(THREE_BODY, roller_axial="rigid")
    assert "rigid rollers" in refusal and "--roller-axial elastic" in refusal


def test_error_gaps_on_elastic_rollers_equal_the_harmonic_balance_equilibrium() -> None:
    """The API's errors' equilibrium (:func:`mbs_models.exudyn.solve_error_gaps`) from the
    elastic rollers' three-body share: the harmonic balance's Newton on the linear FE with
    elastic rollers (:func:`mbs_models.error_equilibrium.solve_error_equilibrium`, the nominal
    design keeping the three-body share) and Exudyn's static solve agree (as on rigid rollers,
    tests/mbs_models/test_exudyn_error_gaps.py: 1e-8 of the largest force; measured 8e-9)."""
    from mbs_models.contact_system import contact_system
    from mbs_models.error_equilibrium import contact_row_gaps_m, nonlinear_nominal_design, solve_error_equilibrium
    from mbs_models.manufacturing_errors import ManufacturingErrors

    errors = ManufacturingErrors(screw_lead_error_um=-1.0, nut_lead_error_um=0.5, roller_pitch_error_um=0.3)
    design = dataclasses.replace(THREE_BODY, errors=errors)
    options = ModelOptions(form="roller", roller_axial="elastic")
    nominal = nonlinear_nominal_design(design, roller_axial="elastic")
    assert nominal.load_share == "three-body"
    linear = build_linear_model(nominal, options)
    gaps = contact_row_gaps_m(design, linear)
    model = _preloaded(nominal, options)
    state = em.solve_error_gaps(model, gaps)
    row = np.zeros(linear.mass.shape[0])
    row[linear.free[0]] = 1.0
    system = contact_system(linear, row, row)
    reference = solve_error_equilibrium(system, gaps).force_n
    preload = system.law.preload_n
    assert np.max(np.abs(reference - preload)) > 0.05 * np.max(preload)  # the errors do move load
    assert np.max(np.abs(state.nominal_forces_n - preload)) < 1e-9 * np.max(preload)
    assert np.max(np.abs(state.forces_n - reference)) < 1e-8 * np.max(reference)
