"""Damped Newton method with a backtracking line search on ``||r||``.

Solves ``r(x) = 0`` for a residual that the caller has already scaled (unknowns of
order one, residual relative to a force scale, see :mod:`.frequency_response`).  Each
iteration solves ``J dx = -r`` and backtracks ``x + lam dx`` until the Armijo
condition on the merit ``phi = ||r||^2 / 2``,

    ||r(x + lam dx)|| <= (1 - c lam) ||r(x)||,      c = 1e-4,

holds; lam is reduced by the minimiser of the quadratic model of ``phi`` through
``phi(0)``, ``phi'(0) = -||r||^2`` and ``phi(lam)``, kept in ``[0.1, 0.5] lam``
(Dennis & Schnabel 1996, sec. 6.3).  Converged when

* ``||r|| <= residual_tolerance`` ("residual"), or
* a step is shorter than ``step_tolerance (1 + ||x||)`` while ``||r|| <=
  stagnation_tolerance`` ("step"), or
* the iteration stagnates (the line search fails or the iteration limit is reached)
  with ``||r|| <= stagnation_tolerance`` ("stagnation").  The residual of the
  harmonic balance with unilateral contacts is only piecewise smooth (kinks where a
  contact opens or closes between samples); Newton can then cycle near the root at a
  residual far below any physical significance but above the strict tolerance.

When the line search cannot satisfy the Armijo condition down to
``min_step_fraction``, up to ``nonmonotone_steps`` full steps per solve are taken anyway
(a way out of a kink or jump of a piecewise-smooth residual); after that the solve
fails.  Non-convergence is reported in the result, never raised.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .validation import check_integer, check_number

FloatArray = NDArray[np.float64]
ResidualFunction = Callable[[FloatArray, bool], tuple[FloatArray, FloatArray | None]]
"""``fun(x, need_jacobian) -> (r, J or None)``."""


@dataclass(frozen=True)
class NewtonOptions:
    """Tolerances and limits of :func:`newton_solve` (scaled, dimensionless quantities)."""

    residual_tolerance: float = 1e-9
    step_tolerance: float = 1e-10
    stagnation_tolerance: float = 1e-8
    max_iterations: int = 30
    armijo: float = 1e-4
    min_step_fraction: float = 2.0**-12
    nonmonotone_steps: int = 2

    def __post_init__(self) -> None:
        check_number("residual_tolerance", self.residual_tolerance, 0.0, 1.0)
        check_number("step_tolerance", self.step_tolerance, 0.0, 1.0)
        check_number("stagnation_tolerance", self.stagnation_tolerance, 0.0, 1.0)
        check_integer("max_iterations", self.max_iterations, 1, 10_000)
        check_number("armijo", self.armijo, 0.0, 0.5)
        check_number("min_step_fraction", self.min_step_fraction, 0.0, 1.0)
        check_integer("nonmonotone_steps", self.nonmonotone_steps, 0, 1000)


@dataclass(frozen=True, eq=False)
class NewtonResult:
    """Outcome of :func:`newton_solve`.

    Attributes
    ----------
    x : ndarray
        Last iterate (the solution if ``converged``).
    converged : bool
    criterion : str
        ``"residual"``, ``"step"`` or ``"stagnation"`` when converged, else ``""``.
    iterations : int
        Newton iterations (linear solves).
    residual_norm : float
        ``||r(x)||``.
    jacobian : ndarray or None
        ``J(x)`` at the returned x (None if it was never evaluated there).
    evaluations : int
        Residual evaluations.
    message : str
    """

    x: FloatArray
    converged: bool
    criterion: str
    iterations: int
    residual_norm: float
    jacobian: FloatArray | None
    evaluations: int
    message: str


def newton_solve(fun: ResidualFunction, x0: FloatArray, options: NewtonOptions = NewtonOptions()) -> NewtonResult:
    """Solve ``fun(x) = 0`` by damped Newton from ``x0`` (see the module docstring)."""
    x = np.array(x0, dtype=float)
    r, jac = fun(x, True)
    evaluations = 1
    norm = float(np.linalg.norm(r))
    nonmonotone_left = options.nonmonotone_steps

    def result(converged: bool, criterion: str, iterations: int, message: str) -> NewtonResult:
        return NewtonResult(x, converged, criterion, iterations, norm, jac, evaluations, message)

    for iteration in range(options.max_iterations + 1):
        if not np.isfinite(norm):
            return result(False, "", iteration, "non-finite residual")
        if norm <= options.residual_tolerance:
            return result(True, "residual", iteration, "converged (residual)")
        if iteration == options.max_iterations:
            break
        assert jac is not None
        try:
            with np.errstate(all="ignore"):
                dx = scipy.linalg.solve(jac, -r, check_finite=True)
        except (np.linalg.LinAlgError, ValueError):
            return result(False, "", iteration, "singular Jacobian")
        if not np.all(np.isfinite(dx)):
            return result(False, "", iteration, "singular Jacobian")
        lam = 1.0
        accepted = False
        while lam >= options.min_step_fraction:
            x_try = x + lam * dx
            r_try, jac_try = fun(x_try, lam == 1.0)
            evaluations += 1
            norm_try = float(np.linalg.norm(r_try))
            if np.isfinite(norm_try) and norm_try <= (1.0 - options.armijo * lam) * norm:
                accepted = True
                break
            if not np.isfinite(norm_try):
                lam *= 0.1
                continue
            # minimiser of the quadratic model of phi = ||r||^2 / 2 along the step
            denominator = norm_try**2 - norm**2 + 2.0 * lam * norm**2
            model = norm**2 * lam**2 / denominator if denominator > 0.0 else 0.5 * lam
            lam = min(max(model, 0.1 * lam), 0.5 * lam)
        if not accepted:
            if norm <= options.stagnation_tolerance:
                return result(True, "stagnation", iteration, "converged (stagnation)")
            if nonmonotone_left <= 0:
                return result(False, "", iteration, f"line search failed (||r|| = {norm:.3e})")
            nonmonotone_left -= 1
            lam = 1.0
            x_try = x + dx
            r_try, jac_try = fun(x_try, True)
            evaluations += 1
            norm_try = float(np.linalg.norm(r_try))
        if jac_try is None:
            r_try, jac_try = fun(x_try, True)
            evaluations += 1
        step = lam * float(np.linalg.norm(dx))
        x, r, jac, norm = x_try, r_try, jac_try, norm_try
        if step <= options.step_tolerance * (1.0 + float(np.linalg.norm(x))) and norm <= options.stagnation_tolerance:
            return result(True, "step", iteration + 1, "converged (step)")
    if np.isfinite(norm) and norm <= options.stagnation_tolerance:
        return result(True, "stagnation", options.max_iterations, "converged (stagnation)")
    return result(False, "", options.max_iterations, f"no convergence in {options.max_iterations} iterations (||r|| = {norm:.3e})")
