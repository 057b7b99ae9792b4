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
  and halved where it fails (continuation in the error scale, as the harmonic balance's
  lambda), so the result becomes the initial state of the time integration
  (:func:`mbs_models.exudyn.simulate`); contact loss there counts only the contacts that carry
  load at that state (the others, opened by the errors, are reported as ``open_contacts``);
* the axial load (``axial_load``, a named choice): ``"held"`` (the harmonic balance's force
  control): an extra constant axial force ``dP`` on the screw axis at ``load_z_m`` (the screw
  end, where the harmonic balance puts it), added to the model's constant loads and found by
  secant steps (each a static solve) so that the contacts' axial force on the screw,
  ``sum over screw-side contacts F_c n_z,c``, equals the design's (the share's forces, the
  harmonic balance's ``d . f_ext``); ``"dead"``: the dead preload alone, the supports taking
  part of any change in the contacts' total.  These are
  :func:`mbs_models.error_equilibrium.solve_error_equilibrium` with and without its
  ``axial_translation`` / ``load_point_row``.  They differ only where the supports form a
  load path in parallel with the threads (``supports = "design"``); ``"held"`` needs the
  load point among the vectorized contacts' coordinates (the reduced screw).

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
from typing import Any, Callable

import numpy as np

from .builder import _response_map
from .preload import _set_interference, _solve_static
from .types import ExudynModel

__all__ = ["AXIAL_LOADS", "ErrorGapState", "solve_error_gaps"]

#: How the axial load is applied with the gaps (:func:`solve_error_gaps`).
AXIAL_LOADS = ("held", "dead")
#: Secant steps of the held axial load, and its relative tolerance on the contacts' axial force.
MAX_LOAD_STEPS = 12
LOAD_TOLERANCE = 1e-9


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
        Newton steps of every static solve (continuation, then the load's secant steps).
    solve_time_s : float
    axial_load : {"held", "dead"}
    axial_load_correction_n : float
        The extra axial force dP at ``load_z_m`` (0 for ``"dead"``).
    screw_axial_force_n : tuple of float
        The contacts' axial force on the screw (sum over the screw-side contacts of F n_z):
        nominal, with the gaps.
    """

    gaps_m: np.ndarray
    forces_n: np.ndarray
    nominal_forces_n: np.ndarray
    open_contacts: int
    newton_steps: tuple[int, ...]
    solve_time_s: float
    axial_load: str = "dead"
    axial_load_correction_n: float = 0.0
    screw_axial_force_n: tuple[float, float] = (0.0, 0.0)


def solve_error_gaps(model: ExudynModel, gaps_m: np.ndarray, *, axial_load: str = "dead", load_z_m: float = 0.0,
                     steps: int = 4, relative_tolerance: float = 1e-6,
                     absolute_tolerance: float = 1e-6) -> ErrorGapState:
    """Apply per-contact error gaps to a preloaded Exudyn model and solve its static equilibrium.

    Parameters
    ----------
    model : ExudynModel
        Preloaded (:func:`mbs_models.exudyn.preload.solve_preload`), Hertz contacts (the linear
        law's springs have no interference to offset).
    gaps_m : ndarray, shape (C,)
        Gap of every contact [m] (> 0 clearance), in the model's contact order.
    axial_load : {"dead", "held"}
        ``"dead"``: the preload's dead loads alone; ``"held"``: the contacts' axial force on
        the screw kept at its nominal value by an extra axial force at ``load_z_m`` (module
        docstring).
    load_z_m : float
        Axial position of the held load's extra force on the screw axis [m] (default 0: the
        screw end).
    steps : int
        Continuation steps in [1, 64] from the preloaded state to the full gaps.
    relative_tolerance, absolute_tolerance : float
        Newton goals of the static solver (relaxed by 100 once, as the preload solve).

    Raises
    ------
    ValueError
        For the linear law, a model without its preload, gaps of the wrong shape or not finite,
        ``steps`` outside [1, 64], an unknown ``axial_load``, or ``"held"`` where the load
        point is not among the vectorized contacts' coordinates.
    RuntimeError
        If no static equilibrium is found (continuation steps halved down to
        :data:`MIN_GAP_STEP`), or the held load's secant does not converge; the model is put
        back at its preloaded state first.  A model can take the gaps once.
    """
    if model.contact_law != "hertz":
        raise ValueError("error gaps need contact_law = 'hertz' (the linear law's springs have no interference)")
    if model._state.preload is None:
        raise ValueError("solve_preload(model) first: the gaps are applied from the preloaded state")
    if axial_load not in AXIAL_LOADS:
        raise ValueError(f"axial_load = {axial_load!r} is not allowed; allowed: {', '.join(AXIAL_LOADS)}")
    unit = _axial_unit_load(model, load_z_m) if axial_load == "held" else None
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 64:
        raise ValueError(f"steps = {steps!r} is out of range; allowed integers [1, 64]")
    if model._state.error_gaps_m is not None:
        raise ValueError("the model already holds error gaps (solve_error_gaps was called on it); build a new model")
    nominal = np.asarray(model._state.interference_m, dtype=float).copy()
    gaps = np.asarray(gaps_m, dtype=float)
    if gaps.shape != nominal.shape or not np.all(np.isfinite(gaps)):
        raise ValueError(f"gaps_m must be {nominal.shape[0]} finite values (one per contact); got shape {gaps.shape}")
    nominal_forces = model.contact_forces_n("initial")
    screw_count = len(model.screw_side_contacts)
    normal_z = np.asarray(model.contacts.normals, dtype=float)[:screw_count, 2]

    def screw_axial(forces: np.ndarray) -> float:
        return float(forces[:screw_count] @ normal_z)

    # the design's axial load on the contacts (the share's forces: the harmonic balance's d . f_ext),
    # and a scale that is not zero for opposed flanks, whose two flanks' axial forces cancel
    share = np.asarray(model.contacts.preload_n, dtype=float)[:screw_count]
    target = float(share @ normal_z)
    scale = max(abs(target), float(np.abs(share) @ np.abs(normal_z)))
    tolerances = [(relative_tolerance, absolute_tolerance), (100.0 * relative_tolerance, 100.0 * absolute_tolerance)]
    vectorized = model._vectorized
    base = None if vectorized is None else vectorized.preload_force.copy()
    started = time.perf_counter()
    newton: list[int] = []
    try:
        _apply_gaps(model, nominal, gaps, steps, tolerances, newton)
        correction = 0.0
        if unit is not None:
            assert vectorized is not None and base is not None
            correction = _hold_axial_load(model, vectorized, base, unit, screw_axial, target, scale, tolerances, newton)
    except RuntimeError as exc:  # back to the preloaded state, then say where it stopped
        _set_interference(model, nominal)
        if vectorized is not None and base is not None:
            vectorized.preload_force = base
        try:
            _solve_static(model, tolerances)
        except RuntimeError:  # pragma: no cover - the preloaded state solved before
            pass
        raise RuntimeError(f"the static solve with the manufacturing-error gaps failed ({exc}); the model is back at "
                           "its preloaded state") from None
    forces = model.contact_forces_n("initial")
    model._state.error_gaps_m = gaps.copy()
    model._state.loss_mask = forces > 0.0  # contact loss counts the contacts loaded at the static state
    return ErrorGapState(gaps, forces, nominal_forces, int(np.count_nonzero(forces <= 0.0)), tuple(newton),
                         time.perf_counter() - started, axial_load, float(correction),
                         (target, screw_axial(forces)))


#: Smallest continuation step in the error scale before the gap solve gives up.
MIN_GAP_STEP = 2.0**-8


def _apply_gaps(model: ExudynModel, nominal: np.ndarray, gaps: np.ndarray, steps: int,
                tolerances: list[tuple[float, float]], newton: list[int]) -> None:
    """Continuation in the error scale lambda from 0 to 1 in ``steps`` equal steps, each halved
    (down to :data:`MIN_GAP_STEP`) where the static solve fails, from the last converged state."""
    done, step = 0.0, 1.0 / steps
    while done < 1.0 - 1e-12:
        trial = min(1.0, done + step)
        _set_interference(model, nominal - trial * gaps)
        try:
            newton.append(_solve_static(model, tolerances))
        except RuntimeError:
            if step / 2.0 < MIN_GAP_STEP:
                raise RuntimeError(f"no static equilibrium found beyond {100.0 * done:.4g} % of the gaps (step "
                                   f"{step:.3g} of the error scale)") from None
            _set_interference(model, nominal - done * gaps)
            step /= 2.0
            continue
        done = trial


def _hold_axial_load(model: ExudynModel, vectorized: Any, base: np.ndarray, unit: np.ndarray,
                     screw_axial: Callable[[np.ndarray], float], target: float, scale: float,
                     tolerances: list[tuple[float, float]], newton: list[int]) -> float:
    """The extra axial force dP (secant steps, each a static solve) that puts the contacts' axial
    force on the screw at ``target``; returns dP."""

    def residual(dp: float) -> float:
        vectorized.preload_force = base + dp * unit
        newton.append(_solve_static(model, tolerances))
        return screw_axial(model.contact_forces_n("initial")) - target

    p0, h0 = 0.0, screw_axial(model.contact_forces_n("initial")) - target
    p1 = -h0
    h1 = residual(p1)
    for _ in range(MAX_LOAD_STEPS):
        if abs(h1) <= LOAD_TOLERANCE * scale or h1 == h0:
            break
        p0, h0, p1 = p1, h1, p1 - h1 * (p1 - p0) / (h1 - h0)
        h1 = residual(p1)
    if abs(h1) > 100.0 * LOAD_TOLERANCE * scale:
        raise RuntimeError(f"the held axial load did not converge: the contacts' axial force on the screw is "
                           f"{h1:+.3g} N from the design's {target:.6g} N after {MAX_LOAD_STEPS} secant steps")
    return p1


def _axial_unit_load(model: ExudynModel, z_m: float) -> np.ndarray:
    """The generalised force of a unit axial force on the screw axis at ``z_m``, on the
    vectorized contacts' object coordinates (its constant loads; the transpose of the axis
    displacement map of :func:`mbs_models.exudyn.builder._response_map`)."""
    vectorized = model._vectorized
    if vectorized is None or model.mesh is None:
        raise ValueError("axial_load = 'held' needs user_function = 'vectorized'; allowed otherwise: axial_load = 'dead'")
    axis = _response_map(model.mbs, model.mesh, model.screw_nodes, model.reduced_screw, z_m)
    where = {int(s): k for k, s in enumerate(vectorized.system_index)}
    unit = np.zeros(vectorized.size)
    for index, weight in zip(axis.index, axis.matrix[2]):
        if weight == 0.0:
            continue
        if int(index) not in where:
            raise ValueError(f"axial_load = 'held': the screw axis at z = {z_m:g} m is not among the contacts' "
                             "coordinates (the beam screw's support end); allowed: the reduced screw, or "
                             "axial_load = 'dead'")
        unit[where[int(index)]] += weight
    return unit
