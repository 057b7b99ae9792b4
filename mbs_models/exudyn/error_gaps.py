"""Manufacturing errors as static gaps in the Exudyn model: its own static equilibrium with them.

The harmonic balance holds a design's errors through the static equilibrium of the nonlinear
model with the errors as per-contact gaps (:mod:`mbs_models.error_equilibrium`: Newton on the
linear model's coordinates).  This module gives the Exudyn model the same state by Exudyn's
own static solver, a second solver of the same equations:

* every contact's approach is ``delta_c = g0_c + n_c . (u_a - u_b)``; a gap ``g_c`` (> 0 a
  clearance, the sign of :func:`mbs_models.manufacturing_errors.contact_gaps_m`) lowers its
  interference ``g0_c`` by ``g_c``;
* from the preloaded state (:func:`mbs_models.exudyn.preload.solve_preload`) the gaps are
  applied in ``steps`` equal parts, each followed by ``SolveStatic(updateInitialValues=True)``
  (continuation in the error scale, as the harmonic balance's lambda), so the result becomes
  the initial state of the time integration (:func:`mbs_models.exudyn.simulate`);
* the load is the dead preload alone (the supports take part of any change in the contacts'
  total), i.e. :func:`mbs_models.error_equilibrium.solve_error_equilibrium` without its
  force control.

The gaps of a design come from :func:`mbs_models.error_equilibrium.contact_row_gaps_m` on the
linear model of the *nominal* nonlinear design
(:func:`mbs_models.error_equilibrium.nonlinear_nominal_design`), whose contact rows are the
Exudyn model's contacts in the same order (screw sides, then nut sides).
Verified (tests/mbs_models/test_exudyn_error_gaps.py): the Exudyn contact forces equal the
harmonic balance's equilibrium within 1e-8 of the largest force, with and without contacts
opened by the errors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .preload import _set_interference, _solve_static
from .types import ExudynModel

__all__ = ["ErrorGapState", "solve_error_gaps"]


@dataclass(frozen=True, eq=False)
class ErrorGapState:
    """The Exudyn model's static state with error gaps (SI units).

    Attributes
    ----------
    gaps_m : ndarray, shape (C,)
        The gap of every contact (> 0 clearance).
    forces_n : ndarray, shape (C,)
        Contact forces there (screw sides, then nut sides); 0 where open.
    nominal_forces_n : ndarray, shape (C,)
        Contact forces of the preloaded state without the gaps.
    open_contacts : int
        Contacts that carry nothing there.
    newton_steps : tuple of int
        Newton steps of every continuation step.
    solve_time_s : float
    """

    gaps_m: np.ndarray
    forces_n: np.ndarray
    nominal_forces_n: np.ndarray
    open_contacts: int
    newton_steps: tuple[int, ...]
    solve_time_s: float


def solve_error_gaps(model: ExudynModel, gaps_m: np.ndarray, *, steps: int = 4, relative_tolerance: float = 1e-6,
                     absolute_tolerance: float = 1e-6) -> ErrorGapState:
    """Apply per-contact error gaps to a preloaded Exudyn model and solve its static equilibrium.

    Parameters
    ----------
    model : ExudynModel
        Preloaded (:func:`mbs_models.exudyn.preload.solve_preload`), Hertz contacts (the linear
        law's springs have no interference to offset).
    gaps_m : ndarray, shape (C,)
        Gap of every contact [m] (> 0 clearance), in the model's contact order.
    steps : int
        Continuation steps in [1, 64] from the preloaded state to the full gaps.
    relative_tolerance, absolute_tolerance : float
        Newton goals of the static solver (relaxed by 100 once, as the preload solve).

    Raises
    ------
    ValueError
        For the linear law, a model without its preload, gaps of the wrong shape or not finite,
        or ``steps`` outside [1, 64].
    RuntimeError
        If a static solve does not converge (the model keeps the last converged state).
    """
    if model.contact_law != "hertz":
        raise ValueError("error gaps need contact_law = 'hertz' (the linear law's springs have no interference)")
    if model._state.preload is None:
        raise ValueError("solve_preload(model) first: the gaps are applied from the preloaded state")
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 64:
        raise ValueError(f"steps = {steps!r} is out of range; allowed integers [1, 64]")
    nominal = np.asarray(model._state.interference_m, dtype=float).copy()
    gaps = np.asarray(gaps_m, dtype=float)
    if gaps.shape != nominal.shape or not np.all(np.isfinite(gaps)):
        raise ValueError(f"gaps_m must be {nominal.shape[0]} finite values (one per contact); got shape {gaps.shape}")
    nominal_forces = model.contact_forces_n("initial")
    tolerances = [(relative_tolerance, absolute_tolerance), (100.0 * relative_tolerance, 100.0 * absolute_tolerance)]
    started = time.perf_counter()
    newton = []
    for k in range(1, steps + 1):
        _set_interference(model, nominal - (k / steps) * gaps)
        newton.append(_solve_static(model, tolerances))
    forces = model.contact_forces_n("initial")
    return ErrorGapState(gaps, forces, nominal_forces, int(np.count_nonzero(forces <= 0.0)), tuple(newton),
                         time.perf_counter() - started)
