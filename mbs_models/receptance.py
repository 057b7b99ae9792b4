"""Receptances of the linear FE model: modal damping ratios of its modes
(:func:`modal_damping_ratios`), the direct receptance ``(K - omega^2 M + i omega C)^-1``
(:func:`direct_receptance`) and its modal sum (:func:`modal_receptance`) between
any two points of the screw, in m/N.  What the FRF runs, the harmonic balance, the
measured-FRF comparison and the report borrow from the linear model.
"""

from __future__ import annotations

import math

import numpy as np
import threadpoolctl

from mbs_models.linear import LinearModel, ModalResult


# -- modal frequency response -----------------------------------------------------------
def modal_damping_ratios(result: ModalResult, damping_ratio: float | np.ndarray | None = None) -> np.ndarray:
    """Damping ratio per mode: given (scalar or array), or from the model's damping
    matrix C by the diagonal (proportional-damping) approximation
    ``zeta_r = phi_r^T C phi_r / (2 w_r)`` (exact for Rayleigh damping
    ``C = a M + b K``: ``zeta = a / (2 w) + b w / 2``)."""
    if damping_ratio is not None:
        return np.broadcast_to(np.asarray(damping_ratio, dtype=float), result.frequencies_hz.shape).copy()
    phi = result.shapes
    modal_c = np.einsum("ir,ij,jr->r", phi, result.model.damping, phi)
    w = 2.0 * math.pi * result.frequencies_hz
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(w > 0, modal_c / (2.0 * w), 0.0)


def direct_receptance(
    model: LinearModel, frequency_hz: np.ndarray, input_map: np.ndarray, output_map: np.ndarray
) -> np.ndarray:
    """Receptance from the full solution ``c^T (K - w^2 M + i w C)^-1 b`` (any damping)."""
    m_red, k_red = model.reduced()
    c_red = model.reduced_damping()
    b = input_map[model.free]
    c = output_map[model.free]
    out = np.empty(np.size(frequency_hz), dtype=complex)
    with threadpoolctl.threadpool_limits(1):  # small dense solves: threads only cost (20x under load)
        for i, f in enumerate(np.atleast_1d(frequency_hz)):
            w = 2.0 * math.pi * float(f)
            out[i] = c @ np.linalg.solve(k_red - w**2 * m_red + 1j * w * c_red, b)
    return out


def modal_receptance(
    result: ModalResult,
    frequency_hz: np.ndarray,
    input_map: np.ndarray,
    output_map: np.ndarray,
    damping_ratio: float | np.ndarray | None = None,
) -> np.ndarray:
    """Receptance ``H(w) = sum_r (c phi_r)(b phi_r) / (w_r^2 - w^2 + 2 i zeta_r w_r w)``.

    Parameters
    ----------
    input_map, output_map : ndarray, shape (ndof_full,)
        Row vectors b and c: the generalised force of a unit input is ``b^T`` and
        the output is ``c u`` (e.g. a direction times :meth:`LinearModel.point_map`).
    damping_ratio : float or ndarray, optional
        Modal damping; default: from the model's damping matrix
        (:func:`modal_damping_ratios`).

    Returns
    -------
    ndarray, complex
        Output per unit input [m/N] at each frequency.
    """
    w = 2.0 * math.pi * np.asarray(frequency_hz, dtype=float)
    wr = 2.0 * math.pi * result.frequencies_hz
    zeta = modal_damping_ratios(result, damping_ratio)
    participation = (output_map @ result.shapes) * (input_map @ result.shapes)
    denom = wr[None, :] ** 2 - w[:, None] ** 2 + 2j * zeta[None, :] * wr[None, :] * w[:, None]
    return (participation[None, :] / denom).sum(axis=1)
