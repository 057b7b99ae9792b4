"""The backbones of ``prsa hbm`` (:mod:`comparisons.hbm.solve`): where one starts (the
analysed linear mode's shape in the reduced system), the undamped conservative system it
follows, the task a worker solves and its result."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import threadpoolctl

from mbs_models.contact_system import ReducedContactSystem, tangent_matrices
from mbs_models.steady_state import Backbone, ContactSystem, backbone

__all__ = ["BackboneTask", "HBMBackbone", "analysed_mode_shape", "conservative", "solve_backbone"]


def analysed_mode_shape(reduced: ReducedContactSystem, frequency_hz: float) -> np.ndarray:
    """The reduced system's linear mode at ``frequency_hz`` that the force excites.

    For a degenerate pair (the swing and lateral pairs of 11 equal rollers) the
    M-orthogonal projection of the force on the pair's eigenspace; mass-normalised.
    """
    system = reduced.system
    k_t, _ = tangent_matrices(system)
    import scipy.linalg

    omega2, shapes = scipy.linalg.eigh(k_t, system.mass_matrix)
    freq = np.sqrt(np.maximum(omega2, 0.0)) / (2.0 * math.pi)
    near = np.flatnonzero(np.abs(freq - frequency_hz) <= 1e-5 * frequency_hz)
    if near.size == 0:
        near = np.array([int(np.argmin(np.abs(freq - frequency_hz)))])
    pair = shapes[:, near]
    phi = pair @ (pair.T @ system.excitation_shape)
    if not np.any(phi):
        phi = pair[:, 0]
    return phi / math.sqrt(float(phi @ system.mass_matrix @ phi))


def conservative(system: ContactSystem) -> ContactSystem:
    """The undamped conservative system: no damping matrix, no contact damping, no friction."""
    law = system.law
    undamped = replace(law, damping_n_s_per_m=np.zeros(law.count)) if hasattr(law, "damping_n_s_per_m") else law
    return replace(system, damping_matrix=np.zeros_like(system.damping_matrix), law=undamped, friction=None)


@dataclass(frozen=True, eq=False)
class HBMBackbone:
    """The backbone (nonlinear normal mode) of one analysed mode."""

    mode: int
    label: str
    backbone: Backbone
    wall_s: float

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.backbone.omega_rad_s / (2.0 * math.pi)

    def to_dict(self) -> dict[str, Any]:
        b = self.backbone
        return {
            "mode": self.mode,
            "label": self.label,
            "linear_hz": b.linear_omega_rad_s / (2.0 * math.pi),
            "points": [{"frequency_hz": float(f), "response_amplitude_um": 1e6 * float(a), "contact_open_fraction": float(o)}
                       for f, a, o in zip(self.frequency_hz, b.response_amplitude, b.open_fraction)],
            "completed": bool(b.completed),
            "message": b.message,
            "ended": b.ended,
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True, eq=False)
class BackboneTask:
    """One mode's backbone to solve (picklable)."""

    mode: int
    label: str
    system: ContactSystem
    mode_shape: np.ndarray
    response_amplitude_max_m: float
    harmonics: int
    time_samples: int | None

    @property
    def title(self) -> str:
        return f"backbone f{self.mode} ({self.label})"


def solve_backbone(task: BackboneTask) -> HBMBackbone:
    """The backbone of one task (in this process or a worker)."""
    t0 = time.perf_counter()
    with threadpoolctl.threadpool_limits(1):
        bb = backbone(task.system, task.mode_shape, task.response_amplitude_max_m, harmonics=task.harmonics,
                      time_samples=task.time_samples)
    return HBMBackbone(task.mode, task.label, bb, time.perf_counter() - t0)
