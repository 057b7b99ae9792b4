"""Exudyn set-up shared by every builder: imports, solver settings, rotations, argument checks."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ..checks import check_integer, check_number

ContactLaw = Literal["hertz", "linear"]
UserFunctionKind = Literal["symbolic", "python", "vectorized"]
USER_FUNCTION_KINDS: tuple[str, ...] = ("symbolic", "python", "vectorized")
CONTACT_LAWS: tuple[str, ...] = ("hertz", "linear")

#: Tait-Bryan (Rxyz) reference rotation of the screw nodes: local x -> global z.
SCREW_REFERENCE_ROTATION = (math.pi / 2.0, 0.0, math.pi / 2.0)
#: Interference of the first static solve, as a fraction of the expected approach.
INTERFERENCE_FRACTION = 0.5
#: ``numericalDifferentiation.minimumCoordinateSize`` (1e-4 measured best: the default 1e-2 biases Hertz tangents by -2e-5).
MINIMUM_COORDINATE_SIZE = 1.0e-4


def _exu() -> Any:
    import exudyn

    return exudyn


def _eii() -> Any:
    import exudyn.itemInterface as eii

    return eii

# -- rotations (Exudyn's Rxyz convention: R = Rx(a) Ry(b) Rz(c)) --------------------------
def rotation_matrices_rxyz(angles: np.ndarray) -> np.ndarray:
    """Rotation matrices ``Rx(a) Ry(b) Rz(c)`` of Tait-Bryan angles, shape (..., 3, 3)."""
    a, b, c = np.moveaxis(np.asarray(angles, dtype=float), -1, 0)
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    return np.stack(
        [
            np.stack([cb * cc, -cb * sc, sb], axis=-1),
            np.stack([sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb], axis=-1),
            np.stack([-ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb], axis=-1),
        ],
        axis=-2,
    )


def _angular_velocity_rxyz(angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Global angular velocity ``e_x a' + Rx(a) e_y b' + Rx(a) Ry(b) e_z c'``."""
    a, b, _ = np.moveaxis(angles, -1, 0)
    da, db, dc = np.moveaxis(rates, -1, 0)
    return np.stack(
        [da + np.sin(b) * dc, np.cos(a) * db - np.sin(a) * np.cos(b) * dc, np.sin(a) * db + np.cos(a) * np.cos(b) * dc],
        axis=-1,
    )

# -- validation ----------------------------------------------------------------------------
def _check_positive(name: str, value: float, high: float = math.inf, unit: str = "") -> float:
    """A number in (0, high] (:func:`mbs_models.checks.check_number`)."""
    return check_number(name, value, 0.0, high, high_open=False, unit=unit)


def _check_int(name: str, value: int, low: int, high: float = math.inf) -> int:
    """An integer in [low, high] (:func:`mbs_models.checks.check_integer`)."""
    return check_integer(name, value, low, high)


# -- settings ------------------------------------------------------------------------------
def _static_settings(relative_tolerance: float = 1e-9, absolute_tolerance: float = 1e-7) -> Any:
    exu = _exu()
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.solution.sensors.active = False
    ss.staticSolver.verboseMode = 0
    newton = ss.staticSolver.newton
    newton.relativeTolerance = relative_tolerance
    newton.absoluteTolerance = absolute_tolerance
    newton.adaptInitialResidual = False
    newton.maxIterations = 50
    newton.numericalDifferentiation.minimumCoordinateSize = MINIMUM_COORDINATE_SIZE
    ss.timeIntegration.newton.numericalDifferentiation.minimumCoordinateSize = MINIMUM_COORDINATE_SIZE
    # the static Newton uses the (numerical) Jacobian of the dead preload loads, the
    # geometric stiffness that cancels the contacts' own (the Exudyn default, made explicit)
    ss.staticSolver.computeLoadsJacobian = True
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss

def _dynamic_settings(
    duration_s: float,
    steps: int,
    output_every: int,
    spectral_radius: float,
    relative_tolerance: float,
    absolute_tolerance: float,
    adaptive_step: bool,
) -> Any:
    exu = _exu()
    ss = _static_settings()
    ti = ss.timeIntegration
    ti.solverType = exu.DynamicSolverType.GeneralizedAlpha
    ti.startTime = 0.0
    ti.endTime = duration_s
    ti.numberOfSteps = steps
    ti.adaptiveStep = adaptive_step
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = relative_tolerance
    ti.newton.absoluteTolerance = absolute_tolerance
    ti.newton.numericalDifferentiation.minimumCoordinateSize = MINIMUM_COORDINATE_SIZE
    ti.verboseMode = 0
    ss.solution.sensors.active = True
    ss.solution.sensors.writePeriod = duration_s / steps * output_every
    return ss


def quiet_console() -> None:
    """Stop Exudyn from printing to the console (its solver notes, e.g. retries at
    contact impacts and allocation warnings of user functions), process-wide.

    What matters is returned in the results (``TimeResult.completed`` / ``message``).
    Worker processes of the FRF runs call it so that their notes cannot interleave
    with the progress bar or break ``--json`` output.
    """
    _exu().config.printToConsole = False
