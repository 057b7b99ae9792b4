"""The one mode labeller, on synthetic shapes with known answers and on both models."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_models.labels import lateral_shape_label, mode_label

Z = np.linspace(0.0, 0.256, 41)
MASS = np.full(Z.size, 0.1)
PIVOT = 0.128


def _shape(w: np.ndarray, angle: float = 0.3) -> np.ndarray:
    """Planar deflection w(z) along a lateral direction at ``angle``."""
    return np.stack([w * np.cos(angle), w * np.sin(angle)], axis=1)


def test_rotation_about_the_nut_is_a_swing_and_translation_is_lateral() -> None:
    assert lateral_shape_label(_shape(Z - PIVOT), MASS, Z, PIVOT) == "swing"
    assert lateral_shape_label(_shape(np.ones(Z.size)), MASS, Z, PIVOT) == "lateral"
    # mostly translation with a little tilt: still lateral; mostly tilt with a little translation: swing
    assert lateral_shape_label(_shape(1.0 + 2.0 * (Z - PIVOT)), MASS, Z, PIVOT) == "lateral"
    assert lateral_shape_label(_shape(0.01 + (Z - PIVOT)), MASS, Z, PIVOT) == "swing"


def test_bending_counts_the_nodes() -> None:
    w = np.cos(3 * np.pi * Z / Z[-1])  # three sign changes
    assert lateral_shape_label(_shape(w), MASS, Z, PIVOT) == "bending (3 nodes)"


@pytest.mark.parametrize(
    ("energy", "expected"),
    [({"axial": 0.9, "lateral": 0.1}, "axial"), ({"roller": 0.6, "lateral": 0.4}, "roller"), ({"nut": 0.7, "axial": 0.3}, "nut")],
)
def test_dominant_energy_group(energy: dict[str, float], expected: str) -> None:
    assert mode_label(500.0, energy, _shape(np.ones(Z.size)), MASS, Z, PIVOT) == expected


def test_rigid_body_and_unstable() -> None:
    assert mode_label(3.0, {"lateral": 1.0}, _shape(np.ones(Z.size)), MASS, Z, PIVOT) == "rigid-body"
    assert mode_label(-50.0, {"lateral": 1.0}, _shape(np.ones(Z.size)), MASS, Z, PIVOT) == "unstable"


def test_linear_and_exudyn_models_label_the_same_modes_alike() -> None:
    """Both models go through the one labeller, each with its own energy split:
    the reduced design's lowest modes get the same labels (swing first)."""
    from mbs_models import exudyn as em
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.options import ModelOptions
    from tests.reduced import REDUCED

    options = ModelOptions(form="roller", beam_theory="exudyn-linear")
    linear = solve_modes(build_linear_model(REDUCED, options), 20)
    linear_labels = [linear.labels[i] for i in linear.elastic[:8]]
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    modes = em.linearized_modes(model, 8)
    assert modes.labels == linear_labels
    assert linear_labels[0] == "swing" and "axial" in linear_labels


# -- the rigid-body threshold from the model's boundary conditions (issue 24) ------------------
def test_rigid_body_modes_follow_the_count_not_a_frequency() -> None:
    from mbs_models.labels import rigid_body_modes

    values = np.array([-1e-3, 2e-3, 0.5, 3.0, 1e6])  # limit 0.3 Hz: (2 pi 0.3)^2 = 3.55 rad^2/s^2
    assert rigid_body_modes(values, 2, 0.3).tolist() == [True, True, False, False, False]
    assert rigid_body_modes(values, 0, 0.3).tolist() == [True, False, False, False, False]  # -1e-3: round-off
    assert rigid_body_modes(values, None, 0.3).tolist() == [True, True, True, True, False]
    assert mode_label(0.1, {"lateral": 1.0}, _shape(Z - PIVOT), MASS, Z, PIVOT, 0.3, rigid=False) == "swing"


def _long_screw():
    import dataclasses

    from mbs_models.parameters import PRSADesign

    return dataclasses.replace(PRSADesign(), screw_length_m=10.0)


def test_a_10_m_screw_keeps_its_swing_pair_in_modes_and_frf() -> None:
    """Issue 24: the 10 m screw's first pair (0.148 Hz, below the 0.27 Hz round-off level
    of the study mesh) was zeroed and labelled rigid-body.  The models' supports leave no
    rigid motion free, so it is a swing, refined below the round-off level
    (``refine_low_modes``); the reference is the same physics on a coarse zone mesh
    (per-thread contacts inside elements), whose round-off level is 0.02 Hz, and the
    frequencies of two solves are the same (the eigen-solver alone gave 0.13-0.17 Hz)."""
    from dataclasses import replace

    from comparisons.frf.spec import FRFRunSpec, model_options
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.presets import DEFAULT_PRESET, get_preset

    design = _long_screw()
    options = get_preset(DEFAULT_PRESET).options_for(None)
    coarse = solve_modes(build_linear_model(design, replace(options, mesh=replace(options.mesh, zone_groups=5))), 4)
    assert coarse.rigid_body_limit_hz < 0.2 * coarse.frequencies_hz[0]  # resolved there (4 % in omega^2)
    result = solve_modes(build_linear_model(design, options), 4)
    assert result.rigid_body_count == 0
    assert result.labels[:2] == ["swing", "swing"] and result.elastic[0] == 0
    assert result.frequencies_hz[:4] == pytest.approx(coarse.frequencies_hz[:4], rel=1e-4)
    again = solve_modes(build_linear_model(design, options), 4)
    assert again.frequencies_hz == pytest.approx(result.frequencies_hz, rel=1e-9)
    frf = solve_modes(build_linear_model(design, model_options(FRFRunSpec())), 4)
    assert frf.labels[frf.elastic[0]] == "swing" and frf.frequencies_hz[frf.elastic[0]] < 0.3
