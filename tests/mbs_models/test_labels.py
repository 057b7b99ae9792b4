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
