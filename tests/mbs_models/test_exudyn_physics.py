"""The physics options in the Exudyn model (reduced design, seconds): thread phasing,
elastic load share, series compliance, opposed flanks, the study-form nut body and
the rig mass -- preload and linearisation against the linear model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mbs_models import exudyn as em
from mbs_models.options import ModelOptions

from tests.reduced import MODES, REDUCED, linear_elastic_hz

ELASTIC = dataclasses.replace(REDUCED, load_share="elastic")

CASES = {
    "phasing": (REDUCED, {"form": "roller", "phasing": "helical"}),
    "elastic-share": (ELASTIC, {"form": "roller"}),
    "elastic-share-study-form": (ELASTIC, {"form": "study"}),
    "series": (REDUCED, {"form": "roller", "stiffness_scale": 0.1, "compliance": "series"}),
    "opposed-flanks": (REDUCED, {"form": "roller", "preload_arrangement": "opposed-flanks"}),
    "opposed-flanks-phased": (REDUCED, {"form": "roller", "preload_arrangement": "opposed-flanks", "phasing": "helical"}),
    "study-form-nut": (REDUCED, {"form": "study", "nut": "rigid"}),
    "nut-housing": (REDUCED, {"form": "roller", "nut": "rigid", "nut_housing_axial_stiffness_n_per_m": 3e7,
                              "nut_mount_rotational_stiffness_n_m_per_rad": 6e3}),
    "rig-rigid": (REDUCED, {"form": "study", "rig_mass_kg": 0.5, "rig_coupling": "rigid", "rig_radius_of_gyration_m": 0.01}),
}


@pytest.mark.parametrize("name", list(CASES))
def test_preload_and_linearisation_equal_the_linear_model(name: str) -> None:
    """Vectorized contacts (linear interpolation between node cross-sections, like
    the linear model's "exudyn-linear" element): the preloaded state carries every
    contact's own preload and the linearisation is the linear model's."""
    design, changes = CASES[name]
    options = ModelOptions(beam_theory="exudyn-linear", **changes)
    model = em.build_exudyn_model(design, options, user_function="vectorized")
    result = em.solve_preload(model)
    assert result.negative_eigenvalues == 0
    assert abs(result.displacement_error) < 1e-6 and result.force_error < 1e-6
    got = em.linearized_modes(model, MODES).frequencies_hz
    reference = linear_elastic_hz(design, options)
    error = np.abs(got / reference - 1.0)
    # central differences of the ODE2 residual leave round-off on the soft pair of the
    # rigidly coupled 4 kg rig mass (7-14 Hz; its K / M spans 1e13 / 1e-4) that moves
    # with the BLAS summation order: series case 7.187670 Hz with one BLAS thread,
    # 7.187914 Hz with two, linear model 7.187919 Hz (3.5e-5 and 8e-7).  Elsewhere
    # <= 4e-6 (study-form nut), mostly 1e-9 .. 1e-7.
    soft = reference < 20.0
    assert np.all(error[soft] < 1e-4), error
    assert np.all(error[~soft] < 1e-5), error


@pytest.mark.parametrize("name", ["phasing", "elastic-share", "opposed-flanks", "study-form-nut"])
def test_connectors_agree_too(name: str) -> None:
    """The symbolic connectors (exact marker kinematics); phased contacts sit inside
    the 0.4 mm elements, where Exudyn's markers interpolate on SE(3): 2e-5 measured."""
    design, changes = CASES[name]
    options = ModelOptions(beam_theory="exudyn-linear", **changes)
    model = em.build_exudyn_model(design, options, user_function="symbolic")
    result = em.solve_preload(model)
    assert abs(result.displacement_error) < 1e-6 and result.force_error < 1e-6
    got = em.linearized_modes(model, MODES).frequencies_hz
    assert np.all(np.abs(got / linear_elastic_hz(design, options) - 1.0) < 1e-4)


def test_series_and_in_hertz_readings_share_the_linear_frequencies() -> None:
    """The two readings of the compliance: equal linearised frequencies, different
    preloaded states -- the static approach is the law's opening approach,
    (1 + kappa / 2) / 1.5 of the in-Hertz one with the series spring."""
    kappa = 0.1
    states, freqs = {}, {}
    for compliance in ("in-hertz", "series"):
        options = ModelOptions(form="study", beam_theory="exudyn-linear", stiffness_scale=kappa, compliance=compliance)
        model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
        states[compliance] = em.solve_preload(model)
        freqs[compliance] = em.linearized_modes(model, MODES).frequencies_hz
    # eigenvalues omega^2 equal to the central-difference accuracy of the linearisation
    # (~1e-8 of the largest stiffness): 1e-6 relative for the elastic modes, and for the
    # soft 7 Hz pair (eigenvalue 3e-6 of the largest) 1e-9 of the largest eigenvalue
    series, in_hertz = freqs["series"] ** 2, freqs["in-hertz"] ** 2
    assert np.all(np.abs(series - in_hertz) < np.maximum(1e-6 * in_hertz, 1e-9 * in_hertz.max()))
    ratio = states["series"].displacement_m / states["in-hertz"].displacement_m
    assert ratio == pytest.approx((1 + kappa / 2) / 1.5, rel=1e-6)


def test_opposed_flanks_preload_without_displacement() -> None:
    design, changes = CASES["opposed-flanks"]
    model = em.build_exudyn_model(design, ModelOptions(**changes), user_function="vectorized")
    result = em.solve_preload(model, check_eigenvalues=False)
    assert result.expected_displacement_m == 0.0
    assert abs(result.displacement_m) < 1e-9 * result.displacement_scale_m
    assert result.force_error < 1e-9


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"stiffness_scale": 0.1, "compliance": "series"}, "compliance = 'series' needs user_function = 'vectorized'"),
        ({"nut": "elastic"}, "nut = 'elastic' is implemented in the linear model only"),
        ({"spring_model": "study-literal"}, "spring_model = 'study-literal' is implemented in the linear model only"),
    ],
)
def test_what_the_exudyn_model_refuses(changes: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        em.build_exudyn_model(REDUCED, ModelOptions(**changes), user_function="symbolic")


def test_series_law_in_the_vectorized_contacts() -> None:
    """The vectorized contacts evaluate the series law of contact_law_set: at the
    preloaded state every contact's force is its preload and its tangent the
    linear model's (Hertz and linear spring in series)."""
    options = ModelOptions(form="roller", stiffness_scale=0.2, compliance="series")
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    law = model._vectorized.hertz
    assert law is not None and law.series_stiffness_n_per_m is not None
    contacts = model.contacts
    approach = np.concatenate([contacts.screw_preload_deflection_m, contacts.nut_preload_deflection_m])
    force, tangent = law.elastic(approach)
    assert force == pytest.approx(np.concatenate([contacts.preload_n, contacts.preload_n]), rel=1e-9)
    expected = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
    assert tangent == pytest.approx(expected, rel=1e-9)
    assert math.isfinite(float(np.sum(law.potential_j(approach))))
