"""Friction at the PRSA's thread contacts in ``prsa hbm``: the slip directions, the
dissipation and equivalent damping against closed forms, the interface and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.frf.spec import model_options, plan_run
from comparisons.hbm.friction import point_friction_damping, with_friction
from comparisons.hbm.solve import HBMSpec, run_hbm, sensor_rows
from mbs_models.contact_loss import contact_tangent_maps, contact_tangents
from mbs_models.contact_system import contact_system, reduce_contact_system
from mbs_models.linear import build_linear_model
from mbs_models.steady_state import FourierBasis
from tests.reduced import REDUCED


@pytest.fixture(scope="module")
def reduced_model():
    spec = HBMSpec()
    plans, _ = plan_run(REDUCED, spec.frf_spec())
    model = build_linear_model(REDUCED, model_options(spec.frf_spec()))
    rows = sensor_rows(model, plans[-1], spec.frf_spec().force_z_m)
    return model, contact_system(model, *rows)


def test_tangents_are_an_orthonormal_frame_with_the_normal(reduced_model):
    model, _ = reduced_model
    n = model.contacts.normals
    t1, t2 = contact_tangents(n)
    for a, b in ((t1, n), (t2, n), (t1, t2)):
        np.testing.assert_allclose(np.einsum("ci,ci->c", a, b), 0.0, atol=1e-14)
    for a in (t1, t2):
        np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, rtol=1e-14)
    # t1 is the axial direction's part in the contact plane: e_z = n_z n + |t1_z| t1
    np.testing.assert_allclose(t1[:, 2], np.sqrt(1.0 - n[:, 2] ** 2), rtol=1e-12)


def test_an_axial_screw_translation_slips_along_the_meridional_tangent_only(reduced_model):
    """Roller form (the HB's): an axial translation u of the screw alone (rollers and nut
    held) slips every screw-side contact by ``u t1_z = u sqrt(1 - n_z^2)`` along t1 and not
    along t2 (from the normals alone, independent of the maps), and no nut-side contact."""
    from mbs_models.beam import DOF_PER_NODE

    model, _ = reduced_model
    assert model.options.form == "roller"
    u = np.zeros(model.layout.total)
    u[2 : model.layout.screw_dofs : DOF_PER_NODE] = 1e-6  # uz of every screw node
    maps = contact_tangent_maps(model)
    n = model.contacts.normals
    count = model.contacts.count
    assert maps.shape == (2, 2 * count, model.layout.total)
    np.testing.assert_allclose(maps[0, :count] @ u, 1e-6 * np.sqrt(1.0 - n[:, 2] ** 2), rtol=1e-10)
    np.testing.assert_allclose(maps[0, count:] @ u, 0.0, atol=1e-18)
    np.testing.assert_allclose(maps[1] @ u, 0.0, atol=1e-18)


def test_dissipation_in_the_viscous_limit_equals_the_closed_form(reduced_model):
    """With v_e far above every slip speed the law is the damper ``c = mu N / v_e`` along both
    tangents, whose dissipation per period for ``q = a cos + b sin`` is
    ``pi Omega sum_c c (|T a|^2 + |T b|^2)`` (exact for a linear damper)."""
    model, full = reduced_model
    mu, v_e = 0.1, 1.0
    system = reduce_contact_system(with_friction(full, model, mu, v_e, "regularised-coulomb"), 8, model=model).system
    basis = FourierBasis.build(3)
    rng = np.random.default_rng(1)
    q = np.zeros((basis.size, system.coordinate_count))
    q[1], q[2] = rng.normal(size=(2, system.coordinate_count)) * 1e-9  # tiny: every contact stays closed
    omega = 2.0 * math.pi * 700.0
    e_f, zeta_f, _, slip, sliding = point_friction_damping(system, basis, q.ravel(), omega, 1.0)
    assert slip < 1e-3 * v_e and sliding == 0.0  # all "stick" (viscous)
    c = mu * system.law.preload_n / v_e  # N at the preload (q small)
    t = system.friction.tangent_maps
    expected = math.pi * omega * sum(float(np.sum(c * ((t[k] @ q[1]) ** 2 + (t[k] @ q[2]) ** 2))) for k in range(2))
    assert e_f == pytest.approx(expected, rel=1e-4)
    energy = 0.5 * omega**2 * float(q[1] @ system.mass_matrix @ q[1] + q[2] @ system.mass_matrix @ q[2])
    assert zeta_f == pytest.approx(expected / (4.0 * math.pi * energy), rel=1e-4)


def test_dissipation_in_the_coulomb_limit_is_four_mu_n_x(reduced_model):
    """With v_e far below the slip speeds every contact dissipates Coulomb's ``4 mu N X`` per
    period (X its slip amplitude) when the motion is a single harmonic along t1."""
    model, full = reduced_model
    mu = 0.05
    system = reduce_contact_system(with_friction(full, model, mu, 1e-9, "regularised-coulomb"), 8, model=model).system
    basis = FourierBasis.build(3, 4096)
    rng = np.random.default_rng(2)
    q = np.zeros((basis.size, system.coordinate_count))
    q[1] = rng.normal(size=system.coordinate_count) * 1e-9
    omega = 2.0 * math.pi * 700.0
    e_f, _, _, _, sliding = point_friction_damping(system, basis, q.ravel(), omega, 1.0)
    assert sliding > 0.99
    t = system.friction.tangent_maps
    amplitude = np.hypot(t[0] @ q[1], t[1] @ q[1])  # in phase: a straight slip path of half-length X
    expected = float(np.sum(4.0 * mu * system.law.preload_n * amplitude))
    assert e_f == pytest.approx(expected, rel=2e-3)


def test_without_friction_nothing_changes():
    model_free = HBMSpec()
    assert "friction_coefficient" not in model_free.to_dict()  # run keys and JSON unchanged at the default
    spec = HBMSpec(modes=1, amplitudes_n=(0.05,), harmonics=3, backbones=False)
    result = run_hbm(REDUCED, spec)
    assert all(b.friction is None for b in result.branches)
    assert "friction" not in result.branches[0].to_dict()


def test_a_regularised_friction_run_reports_its_damping():
    """A small run with the regularised law: every point carries the equivalent damping, the
    JSON has the keys, the contacts' dissipation is positive, stability is computed."""
    spec = HBMSpec(modes=1, amplitudes_n=(0.05,), harmonics=3, backbones=False, friction_coefficient=0.01,
                   friction_velocity_m_per_s=1e-4, friction_law="regularised-coulomb")
    result = run_hbm(REDUCED, spec)
    (hb,) = result.branches
    assert hb.friction is not None and hb.friction.damping_ratio.size == hb.branch.omega_rad_s.size
    assert np.all(hb.friction.dissipated_energy_j > 0.0) and hb.branch.stability_computed
    d = hb.to_dict()
    assert set(d["friction"]) == {"law", "at_peak", "equivalent_damping_ratio_range", "smallest_sliding_fraction"}
    assert d["friction"]["law"] == "regularised-coulomb"
    assert {"friction_damping_ratio", "sliding_fraction"} <= set(d["points"][0])
    assert result.to_dict()["spec"]["friction_coefficient"] == 0.01
    assert "friction (regularised Coulomb):" in result.to_text()
    json.dumps(result.to_dict(), allow_nan=False)


def test_stuck_contacts_give_the_stuck_linear_mode():
    """Elastic Coulomb at a force far below any slip: every contact sticks, nothing is
    dissipated, and the HB peak is the linear mode of the system with the contacts'
    tangential springs (the enriched basis holds it: equal to the full model's eigenvalue)."""
    import scipy.linalg

    from comparisons.hbm.backbones import analysed_mode_shape
    from comparisons.hbm.friction import (
        friction_reduction,
        stuck_linear_hz,
        stuck_stiffness,
    )

    spec = HBMSpec(modes=1, amplitudes_n=(1e-4,), harmonics=3, backbones=False, friction_coefficient=0.1)
    result = run_hbm(REDUCED, spec)
    (hb,) = result.branches
    # the Jenkins element's own Floquet multipliers (mbs_models.steady_state.jenkins_stability): a
    # stuck linear system far below slip is stable at every point
    assert hb.branch.stability_computed and np.all(hb.branch.stable)
    assert "stability not computed" not in result.to_text()
    assert np.all(hb.friction.sliding_fraction == 0.0)
    assert np.all(np.abs(hb.friction.damping_ratio) < 1e-12)
    stuck_hz = result.to_dict()["friction"]["1"]["stuck_linear_hz"]
    # the full model's stuck mode: the eigenvalue nearest to it (the enriched basis is exact there)
    model, _ = (build_linear_model(REDUCED, model_options(spec.frf_spec())), None)
    plans, _ = plan_run(REDUCED, spec.frf_spec())
    full = with_friction(contact_system(model, *sensor_rows(model, plans[0], spec.frf_spec().force_z_m)), model, 0.1)
    omega2 = scipy.linalg.eigh(stuck_stiffness(full), full.mass_matrix, eigvals_only=True)
    nearest = float(np.min(np.abs(np.sqrt(np.maximum(omega2, 0.0)) / (2 * math.pi) - stuck_hz)))
    assert nearest <= 1e-6 * stuck_hz
    reduced = friction_reduction(full, 10, model)
    assert stuck_linear_hz(reduced.system, analysed_mode_shape(reduced, plans[0].linear_hz)) == pytest.approx(
        stuck_hz, rel=1e-9)
    assert stuck_hz > 1.5 * plans[0].linear_hz  # the stuck threads stiffen the mode
    # the HB's linear peak (light modal damping) at the stuck mode
    assert hb.branch.peak.frequency_hz == pytest.approx(stuck_hz, rel=5e-3)


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--friction-coefficient", "0.7"], "--friction-coefficient"),
        (["--friction-coefficient", "-0.1"], "--friction-coefficient"),
        (["--friction-coefficient", "nan"], "--friction-coefficient"),
        (["--friction-velocity", "0"], "--friction-velocity"),
        (["--friction-velocity", "inf"], "--friction-velocity"),
        (["--friction-coefficient", "0.1", "--track", "folds"], "--track"),
    ],
)
def test_bad_friction_input_exits_2_before_solving(capsys, argv, fragment):
    code = main(["hbm", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err


def test_spec_names_the_parameter():
    with pytest.raises(ValueError, match="friction_coefficient"):
        HBMSpec(friction_coefficient=0.6)
    with pytest.raises(ValueError, match="friction_velocity_m_per_s"):
        HBMSpec(friction_coefficient=0.1, friction_velocity_m_per_s=0.0)
