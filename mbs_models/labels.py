"""Mode labels: one labeller for the linear FE model and the Exudyn model.

A mode is named from the split of its kinetic energy into groups and, for
lateral modes, from the shape of the screw's lateral deflection:

* ``rigid-body``: one of the model's rigid-body modes (:func:`rigid_body_modes`): among
  the lowest as many as the boundary conditions leave rigid motions free
  (:func:`mbs_models.rigid_motions.zero_stiffness_motion_count`: 0 for the study's models, 5
  for the free bare screw) and below the round-off level of its eigenvalues
  (:func:`rigid_body_limit_hz`, 0.27 Hz for the study mesh).  A mode above that count is
  elastic even below the round-off level (a 10 m screw's swing pair at 0.15 Hz);
* otherwise the group with the largest kinetic-energy share: ``axial`` (screw
  axial displacement), ``roller`` (the roller bodies), ``nut`` (a rigid nut), or
  lateral (screw lateral displacement and bending rotations);
* a lateral mode is named from its deflection ``w(z)`` along the principal
  lateral direction of the mode: with ``k >= 2`` sign changes
  ``bending (k nodes)``; with at most one, the mass-weighted rigid fit
  ``w = a + b (z - z_nut)`` splits the screw's lateral kinetic energy into
  translation ``sum m a^2`` and rotation about the nut ``sum m b^2 (z - z_nut)^2``:
  ``swing`` (the screw swinging about the nut, the study's first mode) when the
  rotation is larger, else ``lateral`` (lateral translation).

The names are the project's vocabulary in every file and table (``MODE_NAMES``).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

#: Former absolute rigid-body limit [Hz]; the default of :func:`mode_label` where a
#: caller knows no model scale.  The models compute their limit with
#: :func:`rigid_body_limit_hz` (a 10 m screw has real swing modes below 1 Hz).
RIGID_BODY_LIMIT_HZ = 10.0

#: Rigid-body modes are eigenvalues ``|w^2| < RIGID_BODY_ROUNDOFF_FACTOR * eps * max_i K_ii / M_ii``.
#: The eigen-solvers' round-off is ``~ eps * lambda_max`` and ``max K_ii / M_ii`` is
#: within a factor 4 below ``lambda_max`` for these models.  Measured: the free
#: study-mesh screw's rigid-body eigenvalues are at most 2 eps max K_ii/M_ii
#: (|f| <= 0.074 Hz in the linear model, 0.059 Hz in the Exudyn linearisation),
#: the lowest real mode of a 10 m screw on its threads 126 eps max K_ii/M_ii
#: (0.595 Hz); 25 leaves a factor 12 and 5 (in w^2) to either side.
RIGID_BODY_ROUNDOFF_FACTOR = 25.0


def rigid_body_limit_hz(stiffness_diagonal: np.ndarray, mass_diagonal: np.ndarray) -> float:
    """Frequency below which a mode of a model is a rigid-body (null-space) mode [Hz]:
    ``sqrt(RIGID_BODY_ROUNDOFF_FACTOR * eps * max_i K_ii / M_ii) / 2 pi`` over the DOF
    with mass (the round-off level of the generalised eigenvalues).

    Relative to the model, so that a long or softly supported screw keeps its real
    low modes (0.27 Hz for the study mesh, whose 0.4 mm thread elements set the
    scale; the same for the modes and study commands, which use the same mesh).
    """
    k = np.abs(np.asarray(stiffness_diagonal, dtype=float))
    m = np.asarray(mass_diagonal, dtype=float)
    has_mass = m > 0.0
    if not np.any(has_mass):
        return 0.0
    scale = float(np.max(k[has_mass] / m[has_mass]))
    return math.sqrt(RIGID_BODY_ROUNDOFF_FACTOR * np.finfo(float).eps * scale) / (2.0 * math.pi)


def rigid_body_modes(eigenvalues_rad2_per_s2: np.ndarray, rigid_count: int | None, limit_hz: float) -> np.ndarray:
    """Which of the (ascending) eigenvalues ``omega^2`` are rigid-body modes (bool mask).

    A mode is a rigid-body mode when ``|omega^2|`` lies below the round-off level
    ``(2 pi limit_hz)^2`` (:func:`rigid_body_limit_hz`) and it is one of the lowest
    ``rigid_count`` (the zero-stiffness rigid motions the model's supports and contacts
    leave, :func:`mbs_models.rigid_motions.zero_stiffness_motion_count`) or not positive (a
    round-off eigenvalue of a semi-definite stiffness is no elastic mode).  Any other
    mode is elastic, however low: the threshold follows the model's boundary
    conditions, not a fixed frequency.  ``rigid_count = None``: every mode below the
    round-off level (a model whose count is unknown).
    """
    values = np.asarray(eigenvalues_rad2_per_s2, dtype=float)
    below = np.abs(values) < (2.0 * math.pi * limit_hz) ** 2
    if rigid_count is None:
        return below
    return below & ((np.arange(values.size) < rigid_count) | (values <= 0.0))


#: Every label a mode can get (``bending (k nodes)`` for any k >= 2).
MODE_NAMES = ("rigid-body", "swing", "lateral", "axial", "roller", "nut", "bending (k nodes)")


def lateral_shape_label(deflection_xy: np.ndarray, node_mass_kg: np.ndarray, node_z_m: np.ndarray, pivot_z_m: float) -> str:
    """``swing``, ``lateral`` or ``bending (k nodes)`` from the screw's lateral deflection.

    Parameters
    ----------
    deflection_xy : ndarray, shape (nodes, 2)
        Lateral displacements (x, y) of the screw nodes in the mode.
    node_mass_kg : ndarray, shape (nodes,)
        Translational mass of each node (lumped row sums of the mass matrix).
    node_z_m : ndarray, shape (nodes,)
    pivot_z_m : float
        Axial position of the nut (the centre of the engaged zone).
    """
    w = np.asarray(deflection_xy, dtype=float)
    _, vecs = np.linalg.eigh(w.T @ w)
    deflection = w @ vecs[:, -1]
    significant = deflection[np.abs(deflection) > 1e-3 * np.max(np.abs(deflection))]
    crossings = int(np.count_nonzero(np.diff(np.sign(significant)) != 0))
    if crossings >= 2:
        return f"bending ({crossings} nodes)"
    mass = np.maximum(np.asarray(node_mass_kg, dtype=float), 0.0)
    arm = np.asarray(node_z_m, dtype=float) - pivot_z_m
    basis = np.stack([np.ones(arm.size), arm], axis=1)
    weights = np.sqrt(mass)
    (a, b), *_ = np.linalg.lstsq(basis * weights[:, None], deflection * weights, rcond=None)
    translation = float(np.sum(mass) * a**2)
    rotation = float(np.sum(mass * arm**2) * b**2)
    return "swing" if rotation > translation else "lateral"


def mode_label(
    frequency_hz: float,
    energy: Mapping[str, float],
    deflection_xy: np.ndarray,
    node_mass_kg: np.ndarray,
    node_z_m: np.ndarray,
    pivot_z_m: float,
    rigid_body_limit: float = RIGID_BODY_LIMIT_HZ,
    rigid: bool | None = None,
) -> str:
    """Label of one mode (module docstring).

    Parameters
    ----------
    frequency_hz : float
        Negative for an unstable (negative-eigenvalue) mode: ``unstable``.
    rigid_body_limit : float
        The model's rigid-body limit [Hz] (:func:`rigid_body_limit_hz`).
    rigid : bool or None
        Whether the mode is a rigid-body mode (:func:`rigid_body_modes`); None: when
        ``|frequency_hz|`` is below ``rigid_body_limit``.
    energy : mapping
        Kinetic-energy shares ``axial``, ``lateral`` (screw lateral translations and
        bending rotations), ``roller`` and ``nut`` (any scale).
    deflection_xy, node_mass_kg, node_z_m, pivot_z_m
        See :func:`lateral_shape_label`.
    """
    if rigid is None:
        rigid = -rigid_body_limit < frequency_hz < rigid_body_limit
    if rigid:
        return "rigid-body"
    if frequency_hz < 0.0:
        return "unstable"
    groups = {name: float(energy.get(name, 0.0)) for name in ("axial", "roller", "nut", "lateral")}
    dominant = max(groups, key=groups.__getitem__)
    if dominant != "lateral":
        return dominant
    return lateral_shape_label(deflection_xy, node_mass_kg, node_z_m, pivot_z_m)
