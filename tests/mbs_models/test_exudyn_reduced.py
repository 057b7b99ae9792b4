"""The reduced screw in the Exudyn model (``ModelOptions.screw = "reduced"``) against the full beam.

Reduced design (tests/reduced.py: 28 screw nodes, 110 contacts; seconds).  Both
models use the ``exudyn-linear`` element here, so that what differs is the
reduction alone (the full beam's Exudyn element equals it to round-off,
test_exudyn_model.py).  The full-size checks of the benchmark's targets are
``slow``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import exudyn as exu  # noqa: E402

from mbs_models import exudyn as em  # noqa: E402
from mbs_models.linear import build_linear_model  # noqa: E402
from mbs_models.options import DampingSpec, ModelOptions  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402
from tests.reduced import MODES, REDUCED  # noqa: E402

BEAM = ModelOptions(form="roller", beam_theory="exudyn-linear")
REDUCED_SCREW = BEAM.with_(screw="reduced")


@pytest.fixture(scope="module")
def models() -> tuple[em.ExudynModel, em.ExudynModel]:
    """(full beam, reduced screw), vectorized Hertz contacts, preloaded."""
    out = []
    for options in (BEAM, REDUCED_SCREW):
        model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
        em.solve_preload(model)
        out.append(model)
    return out[0], out[1]


def test_the_screw_is_one_generic_object_on_modal_coordinates(models) -> None:
    full, reduced = models
    screw = reduced.reduced_screw
    assert screw is not None and full.reduced_screw is None
    assert len(reduced.screw_nodes) == 1 and reduced.ode2_size == screw.size + 66
    assert reduced.off_node_contacts == 0 and set(reduced.markers["screw_points"]) == {-1}
    with pytest.raises(ValueError, match="no node coordinates"):
        reduced.linear_dof_map()


def test_frequencies_and_labels_equal_the_full_beams(models) -> None:
    """Measured: the first 6 within 4e-5, the 8th (3-node bending, 4.2 kHz) 2e-4."""
    full, reduced = (em.linearized_modes(m, MODES) for m in models)
    error = reduced.frequencies_hz / full.frequencies_hz - 1.0
    assert np.all(np.abs(error[:6]) < 1e-4) and np.all(np.abs(error) < 1e-3)
    assert np.all(error > -1e-5)  # Rayleigh-Ritz: a reduced basis is stiffer (linearisation noise ~1e-6)
    assert reduced.labels == full.labels


def test_linearisation_is_the_linear_model_on_the_same_basis(models) -> None:
    """Independent of the reduction's accuracy: the linear model with its screw DOF
    replaced by T eta has the reduced Exudyn model's frequencies to round-off (same
    matrices, contact rows, preload)."""
    _, reduced = models
    linear = build_linear_model(REDUCED, BEAM)
    n = linear.layout.screw_dofs
    t = np.zeros((linear.layout.total, reduced.reduced_screw.size + linear.layout.total - n))
    t[:n, : reduced.reduced_screw.size] = reduced.reduced_screw.basis
    t[n:, reduced.reduced_screw.size :] = np.eye(linear.layout.total - n)
    omega2 = scipy.linalg.eigh(t.T @ linear.stiffness @ t, t.T @ linear.mass @ t, eigvals_only=True)
    hz = np.sqrt(np.abs(omega2)) / (2 * np.pi)
    expected = hz[hz > 10.0][:MODES]
    got = em.linearized_modes(reduced, MODES).frequencies_hz
    assert np.allclose(got, expected, rtol=2e-6)


def test_preload_is_the_contact_laws(models) -> None:
    result = models[1].preload
    assert result is not None and result.negative_eigenvalues == 0
    assert abs(result.displacement_error) < 1e-9 and result.force_error < 1e-9


def _forced(options: ModelOptions, law: str = "hertz", amplitude: float = 20.0) -> em.TimeResult:
    force = lambda t: amplitude * math.sin(2 * math.pi * 900.0 * t)  # noqa: E731
    actuation = em.Actuation(force, z_m=0.0, direction=(math.sqrt(0.5), 0.0, math.sqrt(0.5)))
    model = em.build_exudyn_model(REDUCED, options, contact_law=law, actuation=actuation, user_function="vectorized")
    result = em.simulate(model, 3e-3, 2e-5, progress=False, check_contacts_every_step=True)
    assert result.completed
    return result


@pytest.mark.parametrize("law", ["hertz", "linear"])
def test_small_amplitude_response_equals_the_full_beams(law: str) -> None:
    """20 N at 900 Hz on the screw end, lateral and axial, with damping: the response
    point's displacement (x, z) and the smallest contact force agree; the Hertz law
    evaluates the actuation in the contacts' force function, the linear law in an
    object of its own."""
    damping = DampingSpec(rayleigh_mass_per_s=45.0, contact_damping_ratio=0.02)
    beam, reduced = (_forced(o.with_(damping=damping), law) for o in (BEAM, REDUCED_SCREW))
    a, b = beam.displacement_m, reduced.displacement_m
    assert np.max(np.abs(a)) > 1e-8
    assert np.max(np.abs(a - b)) < 2e-3 * np.max(np.abs(a))
    assert np.allclose(beam.min_contact_force_n, reduced.min_contact_force_n, rtol=1e-3)


def test_free_vibration_conserves_the_energy_with_the_screws_share() -> None:
    """No damping, rho_inf = 1: the energy of a free vibration (kinetic + structural,
    which holds the reduced screw's 1/2 eta^T K_r eta, + Hertz + preload potential) is
    conserved, as for the full beam (test_exudyn_vectorized.py); the screw's kinetic
    energy 1/2 eta'^T M_r eta' is in the total."""
    model = em.build_exudyn_model(REDUCED, REDUCED_SCREW, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    static = em.mechanical_energy_j(model, "initial").total
    screw = model.reduced_screw
    u = np.zeros(screw.basis.shape[0])
    u[0::5] = u[2::5] = 1e-3  # the full-beam test's velocity field: ux = uz = 1 mm/s
    eta_t = screw.basis.T @ screw.dof_mass @ u  # its M-orthogonal projection
    data = model.mbs.systemData
    velocity = np.array(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    velocity[model.screw_modal_index()] = eta_t
    data.SetODE2Coordinates_t(velocity, configuration=exu.ConfigurationType.Initial)
    start = em.mechanical_energy_j(model, "initial")
    assert start.kinetic == pytest.approx(0.5 * eta_t @ screw.mass @ eta_t, rel=1e-12)
    vibration = start.total - static
    energies: list[em.EnergyTerms] = []

    def record(sample: em.StepSample) -> bool:
        energies.append(em.mechanical_energy_j(model))
        return False

    result = em.simulate(model, 0.005, 2e-5, progress=False, spectral_radius=1.0, stop_on=record)
    assert result.completed and result.min_contact_force_n.min() > 0.0
    totals = np.array([e.total for e in energies])
    assert np.max(np.abs(totals - start.total)) / vibration < 5e-4
    # the exchange between the screw's kinetic and strain energy is real (not a static screw)
    assert min(e.structural for e in energies) < 0.5 * max(e.structural for e in energies)


def test_post_step_contact_check_reads_the_last_evaluation() -> None:
    """The post-step check takes the forces of the solver's last evaluation when it was
    at the accepted state; they equal the forces recomputed from the state at every
    step, also through contact loss with step reductions."""
    force = lambda t: 4000.0 * math.sin(2 * math.pi * 2900.0 * t)  # noqa: E731
    model = em.build_exudyn_model(REDUCED, REDUCED_SCREW, actuation=em.Actuation(force), user_function="vectorized")
    hits = []

    def compare(sample: em.StepSample) -> bool:
        q, v = em.types._state_vectors(model)
        recomputed = float(np.min(model._vectorized.system_forces_n(q, v)))
        hits.append(model._vectorized.cached_forces_n(q) is not None)
        assert sample.min_contact_force_n == pytest.approx(recomputed, rel=1e-12, abs=1e-9)
        return False

    result = em.simulate(model, 3e-3, 2e-5, progress=False, stop_on=compare, adaptive_step=True)
    assert result.completed and result.contact_lost and all(hits)


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="screw = 'reduced' needs user_function = 'vectorized'"):
        em.build_exudyn_model(REDUCED, REDUCED_SCREW, user_function="symbolic")
    with pytest.raises(ValueError, match=r"screw_modes = 3 is out of range; allowed integers \[5, 100\]"):
        REDUCED_SCREW.with_(screw_modes=3)


# -- full size (slow) ------------------------------------------------------------------
@pytest.mark.slow
def test_full_size_frequencies_within_half_a_percent_of_the_per_thread_beam() -> None:
    """The benchmark's frequency target on the FRF runs' model: the default fidelity with
    the reduced screw against one contact per thread on the study mesh (measured
    -0.21 % for the swing pair, from the lumping)."""
    from mbs_models.presets import get_preset

    base = get_preset("study-calibrated").options_for("roller")
    hz = []
    for options in (base.at_contact_fidelity(None), base.at_contact_fidelity(15).with_(screw="reduced")):
        model = em.build_exudyn_model(PRSADesign(), options, user_function="vectorized")
        em.solve_preload(model, check_eigenvalues=False)
        hz.append(em.linearized_modes(model, 6))
    assert hz[0].labels == hz[1].labels
    assert np.all(np.abs(hz[1].frequencies_hz / hz[0].frequencies_hz - 1.0) < 5e-3)


@pytest.mark.slow
def test_full_size_contact_loss_sweep_within_the_targets() -> None:
    """The axial mode at 300 N (contact loss), down sweep at twice the default rate for
    both models, as prsa frf runs them (the reduced screw at its Newton tolerance, the
    beam at 1e-6): first-harmonic amplitude within 2 %, contact-loss onset within 0.5 %
    (benchmark, full rate: 0.13 % and 0)."""
    from comparisons.frf.spec import FRFRunSpec, plan_run
    from comparisons.frf.jobs import run_job
    from mbs_models.design_files import design_to_toml

    design = PRSADesign()
    common = {"directions": ("down",), "rate_factor": 2.0}
    reference = FRFRunSpec(lumped_contacts=None, screw="beam", **common)
    plan = plan_run(design, reference)[0][1]
    amplitude = max(plan.amplitudes_n)
    results = [
        run_job(design_to_toml(design), spec, plan, amplitude, None).sweeps[0]
        for spec in (reference, FRFRunSpec(screw="reduced", **common))
    ]
    full, reduced = results
    assert full.completed and reduced.completed
    assert full.contact_loss and reduced.contact_loss
    assert abs(reduced.response_amplitude_um / full.response_amplitude_um - 1.0) < 0.02
    assert abs(reduced.contact_loss_onset_hz / full.contact_loss_onset_hz - 1.0) < 0.005
