"""Pseudo-arclength continuation of ``r(z) = 0``, ``z = (y, lambda)``, n equations in n + 1 unknowns.

The caller passes the residual in scaled form (unknowns and parameter of order one
over the path, residual relative to a force scale) as ``fun(z, need_jacobian) ->
(r (n,), J_z (n, n + 1))``; the continuation parameter is the last entry of z.

* **Tangent** at a converged point: the unit solution of ``[J_z; t_prev^T] t = [0; 1]``
  (Seydel 2010, eq. 4.8), which keeps the orientation (``t . t_prev > 0``).
* **Predictor** ``z_p = z_k + ds t_k``.
* **Corrector**: damped Newton (:mod:`.newton`) on ``[r(z); t_k . (z - z_p)] = 0``
  (Keller's pseudo-arclength condition: the new point lies on the hyperplane
  through z_p normal to t_k), so folds in lambda are passed without special care.
* **Step control**: ``ds <- ds * clip(target_iterations / iterations, 0.5, 2)``
  within ``[min_step, max_step]``; a failed corrector, a backward step, a corrector
  that converged farther than ``max_distance_factor ds`` from the last point (Newton
  can land on another solution family on the hyperplane) or a turn of the tangent by
  more than ``max_turn_deg`` halves ds and retries; the run stops
  (``completed=False``, with the reason) when ds would fall below ``min_step``.
  A turn that does not shrink by a quarter when ds is halved is a kink of the path
  (the residual of unilateral contacts is piecewise smooth), not a too-long step:
  the step is then accepted.  A corner that turns the path by more than 90 deg
  leaves no point on the hyperplane ahead; when the corrector keeps failing at
  ``ds <= corner_step`` the run steps past it on a sphere (:func:`corner_step`).
* **End**: when a point passes ``lambda_end``, the last point is solved at
  ``lambda = lambda_end`` exactly.  The run also stops when lambda falls below the
  start by more than ``reversal_tolerance`` of the range, when ``stop(z)`` returns a
  message, or after ``max_points`` points.
* **Turning points** (folds in lambda, the sign change of ``t[-1]`` between two
  points) are located by :func:`refine_turning_point`: regula falsi (Illinois) on
  ``t[-1]`` along the arclength between the two points, each trial corrected onto
  the branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .newton import NewtonOptions, NewtonResult, newton_solve
from .validation import check_integer, check_number

FloatArray = NDArray[np.float64]
ExtendedFunction = Callable[[FloatArray, bool], tuple[FloatArray, FloatArray | None]]


@dataclass(frozen=True)
class ContinuationOptions:
    """Step control of :func:`continue_path` (arclength in scaled unknowns).

    Attributes
    ----------
    initial_step, min_step, max_step : float
        Arclength steps; with the default scaling (:mod:`.frequency_response`) the
        band and the linear peak response both have length about one.
    max_points : int
    target_iterations : int
        Newton iterations per corrector that the step control aims at.
    max_turn_deg : float
        Largest angle between consecutive tangents before the step is halved.
    reversal_tolerance : float
        How far (fraction of the parameter range) the path may go back past its start.
    max_distance_factor : float
        A corrector solution farther than this times ds from the last point is
        rejected (the point on the hyperplane is about ds away).
    corner_step : float
        When the corrector fails at steps this short, try :func:`corner_step` with
        radii 1, 10 and 100 times this.
    refine_folds : bool
        Locate turning points by :func:`refine_turning_point`.
    newton : NewtonOptions
        Corrector tolerances (scaled residual and unknowns).
    """

    initial_step: float = 0.02
    min_step: float = 1e-6
    max_step: float = 0.1
    max_points: int = 1000
    target_iterations: int = 4
    max_turn_deg: float = 20.0
    reversal_tolerance: float = 0.02
    max_distance_factor: float = 4.0
    corner_step: float = 1e-4
    refine_folds: bool = True
    newton: NewtonOptions = field(default_factory=lambda: NewtonOptions(max_iterations=15))

    def __post_init__(self) -> None:
        check_number("max_step", self.max_step, 0.0, math.inf)
        check_number("min_step", self.min_step, 0.0, self.max_step, high_open=False)
        check_number("initial_step", self.initial_step, self.min_step, self.max_step, low_open=False, high_open=False)
        check_integer("max_points", self.max_points, 2, 10**6)
        check_integer("target_iterations", self.target_iterations, 1, 100)
        check_number("max_turn_deg", self.max_turn_deg, 0.0, 180.0, high_open=False)
        check_number("reversal_tolerance", self.reversal_tolerance, 0.0, math.inf, low_open=False)
        check_number("max_distance_factor", self.max_distance_factor, 1.0, math.inf, low_open=False)
        check_number("corner_step", self.corner_step, 0.0, self.max_step, high_open=False)


@dataclass(frozen=True, eq=False)
class PathPoint:
    """A converged point: scaled unknowns z, unit tangent, arclength, Newton statistics."""

    z: FloatArray
    tangent: FloatArray
    arclength: float
    iterations: int
    residual_norm: float


@dataclass(frozen=True, eq=False)
class PathResult:
    """Points of a continuation run and how it ended."""

    points: tuple[PathPoint, ...]
    completed: bool
    message: str


def tangent_vector(jacobian_z: FloatArray, reference: FloatArray) -> FloatArray | None:
    """Unit tangent from ``[J_z; reference^T] t = [0; 1]`` (None if singular)."""
    n = jacobian_z.shape[0]
    bordered = np.vstack([jacobian_z, reference[None, :]])
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(bordered, rhs)
    except np.linalg.LinAlgError:
        return None
    norm = float(np.linalg.norm(t))
    if not np.isfinite(norm) or norm == 0.0:
        return None
    return t / norm


def constrained_solve(fun: ExtendedFunction, z0: FloatArray, row: FloatArray, value: float,
                      options: NewtonOptions) -> NewtonResult:
    """Newton on ``[r(z); row . z - value] = 0`` from z0; ``jacobian`` of the result is J_z (n, n + 1)."""

    def extended(z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        r, jz = fun(z, need_jacobian)
        residual = np.append(r, float(row @ z) - value)
        return residual, (np.vstack([jz, row[None, :]]) if need_jacobian else None)

    solved = newton_solve(extended, z0, options)
    jz = solved.jacobian[:-1] if solved.jacobian is not None else None
    return NewtonResult(solved.x, solved.converged, solved.criterion, solved.iterations,
                        solved.residual_norm, jz, solved.evaluations, solved.message)


def arclength_corrector(fun: ExtendedFunction, z_start: FloatArray, tangent: FloatArray, step: float,
                        options: NewtonOptions, guess: FloatArray | None = None) -> NewtonResult:
    """Point on the branch on the hyperplane ``tangent . (z - z_start) = step``."""
    z0 = z_start + step * tangent if guess is None else guess
    return constrained_solve(fun, z0, tangent, float(tangent @ z_start) + step, options)


def sphere_solve(fun: ExtendedFunction, centre: FloatArray, radius: float, guess: FloatArray,
                 options: NewtonOptions) -> NewtonResult:
    """Newton on ``[r(z); (||z - centre||^2 - radius^2) / (2 radius)] = 0`` (true arclength); J_z in the result."""

    def extended(z: FloatArray, need_jacobian: bool) -> tuple[FloatArray, FloatArray | None]:
        r, jz = fun(z, need_jacobian)
        offset = z - centre
        residual = np.append(r, (float(offset @ offset) - radius**2) / (2.0 * radius))
        return residual, (np.vstack([jz, offset[None, :] / radius]) if need_jacobian else None)

    solved = newton_solve(extended, guess, options)
    jz = solved.jacobian[:-1] if solved.jacobian is not None else None
    return NewtonResult(solved.x, solved.converged, solved.criterion, solved.iterations,
                        solved.residual_norm, jz, solved.evaluations, solved.message)


def _distance_to_polyline(point: FloatArray, vertices: list[FloatArray]) -> float:
    """Smallest distance from ``point`` to the segments joining consecutive ``vertices``."""
    best = math.inf
    for a, b in zip(vertices[:-1], vertices[1:]):
        ab = b - a
        length2 = float(ab @ ab)
        w = 0.0 if length2 == 0.0 else min(max(float((point - a) @ ab) / length2, 0.0), 1.0)
        best = min(best, float(np.linalg.norm(point - (a + w * ab))))
    return best


def corner_step(fun: ExtendedFunction, current: PathPoint, recent: list[FloatArray], radius: float,
                options: NewtonOptions) -> tuple[NewtonResult, FloatArray] | None:
    """Step past a corner of the path that the pseudo-arclength hyperplane cannot reach.

    A piecewise-smooth residual can make the path turn by more than 90 deg at a kink
    (e.g. a non-smooth fold); no point then lies on the hyperplane ahead.  The step
    takes the tangent ``t_B`` of the Jacobian just beyond the corner (at
    ``z + radius t``) and solves on the sphere ``||z' - z|| = radius`` from ``z +- radius
    t_B`` and ``z + radius t``.  Solutions within ``radius / 10`` of the path already
    traced (the polyline through ``recent``, ending at the current point) are the
    incoming path and are rejected; of the others the one farthest from it is kept.
    Returns ``(solution, unit tangent)`` or None.
    """
    _, jb = fun(current.z + radius * current.tangent, True)
    if jb is None:
        return None
    tb = tangent_vector(jb, current.tangent)
    if tb is None:
        return None
    vertices = list(recent) + [current.z]
    best: tuple[float, NewtonResult, FloatArray] | None = None
    for direction in (tb, -tb, current.tangent):
        solved = sphere_solve(fun, current.z, radius, current.z + radius * direction, options)
        if not solved.converged or solved.jacobian is None:
            continue
        clearance = _distance_to_polyline(solved.x, vertices) if len(vertices) > 1 else radius
        if clearance < 0.1 * radius:
            continue  # the incoming path
        tangent = tangent_vector(solved.jacobian, (solved.x - current.z) / radius)
        if tangent is not None and (best is None or clearance > best[0]):
            best = (clearance, solved, tangent)
    return None if best is None else (best[1], best[2])


def continue_path(fun: ExtendedFunction, z0: FloatArray, jacobian0: FloatArray, direction: float,
                  parameter_end: float, options: ContinuationOptions = ContinuationOptions(),
                  stop: Callable[[FloatArray], str | None] | None = None) -> PathResult:
    """Pseudo-arclength continuation from the converged point z0 (module docstring).

    Parameters
    ----------
    fun : callable
        ``fun(z, need_jacobian) -> (r, J_z)``, scaled.
    z0, jacobian0 : ndarray
        Converged start point and ``J_z`` there.
    direction : float
        +1 to start towards increasing parameter, -1 towards decreasing.
    parameter_end : float
        Scaled parameter value that ends the run.
    stop : callable, optional
        ``stop(z)`` returns a message to end the run (completed) or None.
    """
    n1 = z0.size
    e_par = np.zeros(n1)
    e_par[-1] = direction
    t0 = tangent_vector(jacobian0, e_par)
    if t0 is None:
        return PathResult((), False, "singular Jacobian at the start point")
    start_par = float(z0[-1])
    span = abs(parameter_end - start_par)
    points = [PathPoint(np.array(z0), t0, 0.0, 0, 0.0)]
    ds = options.initial_step
    cos_turn = math.cos(math.radians(options.max_turn_deg))
    last_failure = ""
    rejected_turn = math.inf  # turn angle of the last step rejected for turning, at this point
    corner_tried = False
    while True:
        if len(points) >= options.max_points:
            return PathResult(tuple(points), False, f"max_points = {options.max_points} reached")
        current = points[-1]
        solved = arclength_corrector(fun, current.z, current.tangent, ds, options.newton)
        reason = ""
        t_new = None
        if not solved.converged:
            reason = f"corrector: {solved.message}"
        else:
            assert solved.jacobian is not None
            t_new = tangent_vector(solved.jacobian, current.tangent)
            if t_new is None:
                reason = "singular tangent system"
            elif float((solved.x - current.z) @ current.tangent) <= 0.0:
                reason = "step went backwards"
            elif float(np.linalg.norm(solved.x - current.z)) > options.max_distance_factor * ds:
                reason = f"corrector converged farther than {options.max_distance_factor:g} steps away"
            else:
                turn = math.acos(min(max(float(t_new @ current.tangent), -1.0), 1.0))
                if (math.cos(turn) < cos_turn and ds > options.min_step * 1.0001
                        and turn < 0.75 * rejected_turn):
                    rejected_turn = turn
                    reason = f"tangent turned by more than {options.max_turn_deg:g} deg"
        if reason:
            last_failure = reason
            if ds <= options.corner_step and not corner_tried and not reason.startswith("tangent"):
                corner_tried = True
                recent = [p.z for p in points[-12:-1]]
                for radius in (options.corner_step, 10.0 * options.corner_step, 100.0 * options.corner_step):
                    jumped = corner_step(fun, current, recent, min(radius, options.max_step), options.newton)
                    if jumped is not None:
                        break
                if jumped is not None:
                    solved, t_new = jumped
                    reason = ""
            if reason:
                if ds <= options.min_step * 1.0001:
                    return PathResult(tuple(points), False,
                                      f"step size fell below min_step = {options.min_step:g} at parameter "
                                      f"{current.z[-1]:.6g} (scaled); last failure: {last_failure}")
                ds = max(0.5 * ds, options.min_step)
                continue
        assert t_new is not None
        rejected_turn = math.inf
        corner_tried = False
        z_new = solved.x
        s_new = current.arclength + float(np.linalg.norm(z_new - current.z))
        par = float(z_new[-1])
        if direction * (par - parameter_end) >= 0.0:
            # passed the end: solve at the end value exactly
            frac = (parameter_end - current.z[-1]) / (par - current.z[-1])
            guess = current.z + frac * (z_new - current.z)
            row = np.zeros(n1)
            row[-1] = 1.0
            end = constrained_solve(fun, guess, row, parameter_end, options.newton)
            if end.converged and end.jacobian is not None:
                t_end = tangent_vector(end.jacobian, t_new)
                if t_end is not None:
                    s_end = current.arclength + float(np.linalg.norm(end.x - current.z))
                    points.append(PathPoint(end.x, t_end, s_end, end.iterations, end.residual_norm))
                    return PathResult(tuple(points), True, "reached the end of the range")
            points.append(PathPoint(z_new, t_new, s_new, solved.iterations, solved.residual_norm))
            return PathResult(tuple(points), True, "passed the end of the range")
        points.append(PathPoint(z_new, t_new, s_new, solved.iterations, solved.residual_norm))
        retrace = _retraced(points, ds)
        if retrace:
            return PathResult(tuple(points), False, retrace)
        if direction * (par - start_par) < -options.reversal_tolerance * span:
            return PathResult(tuple(points), False, "the path turned back past its start")
        if stop is not None:
            message = stop(z_new)
            if message:
                return PathResult(tuple(points), True, message)
        factor = options.target_iterations / max(solved.iterations, 1)
        ds = min(max(ds * min(max(factor, 0.5), 2.0), options.min_step), options.max_step)


#: Start of the message of a path that closed on itself (:func:`_retraced`).
CLOSED_ON_ITSELF = "the path closed on itself"


def closing_point(message: str) -> int | None:
    """The index of the earlier point a path closed on (from its message), or None."""
    import re

    found = re.match(re.escape(CLOSED_ON_ITSELF) + r" at point (\d+)", message)
    return None if found is None else int(found.group(1))


def _retraced(points: list[PathPoint], step: float, keep_clear: int = 4) -> str:
    """Message if the newest point closes a loop of the path (an isola), else "".

    Closed when it lies closer than ``step / 4`` to an earlier point (not among the
    last ``keep_clear``) with a parallel tangent: the path would go round again.  (An
    antiparallel neighbour is not a loop: very thin folds, where the path returns within
    ``1e-4`` of the step, occur with impacts and are followed.)
    """
    if len(points) <= keep_clear + 1:
        return ""
    newest = points[-1]
    earlier = np.array([p.z for p in points[: -keep_clear - 1]])
    distance = np.linalg.norm(earlier - newest.z, axis=1)
    i = int(np.argmin(distance))
    if distance[i] < 0.25 * step and float(points[i].tangent @ newest.tangent) > 0.9:
        return f"{CLOSED_ON_ITSELF} at point {i} (an isola, or a loop of the discretised branch)"
    return ""


def refine_on_path(fun: ExtendedFunction, first: PathPoint, second: PathPoint,
                   indicator: Callable[[FloatArray, FloatArray], float], options: NewtonOptions,
                   max_steps: int = 40, tolerance: float = 1e-10) -> tuple[FloatArray, float] | None:
    """Zero of ``indicator(z, t)`` on the path between two points where it changes sign.

    Regula falsi (Illinois variant) on ``g(s) = indicator(z(s), t(s))``, with z(s) the
    point corrected onto the hyperplane ``first.tangent . (z - first.z) = s`` and t(s)
    its tangent.  Returns ``(z, arclength)`` or None if the bracket is not valid or a
    corrector fails before any trial converged.
    """
    t0 = first.tangent
    s_hi = float((second.z - first.z) @ t0)
    g_lo, g_hi = indicator(first.z, t0), indicator(second.z, second.tangent)
    if not (g_lo * g_hi < 0.0 and s_hi > 0.0):
        return None
    s_lo = 0.0
    z_lo, z_hi = first.z, second.z
    best: FloatArray | None = None
    side = 0
    for _ in range(max_steps):
        s = s_lo - g_lo * (s_hi - s_lo) / (g_hi - g_lo)
        w = (s - s_lo) / (s_hi - s_lo)
        guess = z_lo + w * (z_hi - z_lo)
        solved = arclength_corrector(fun, first.z, t0, s, options, guess=guess)
        if not solved.converged or solved.jacobian is None:
            break
        t = tangent_vector(solved.jacobian, t0)
        if t is None:
            break
        g = indicator(solved.x, t)
        best = solved.x
        if abs(g) <= tolerance or abs(s_hi - s_lo) <= tolerance * max(1.0, abs(s_hi)):
            break
        if g * g_lo > 0.0:
            s_lo, g_lo, z_lo = s, g, solved.x
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            s_hi, g_hi, z_hi = s, g, solved.x
            if side == 1:
                g_lo *= 0.5
            side = 1
    if best is None:
        return None
    return best, first.arclength + float(np.linalg.norm(best - first.z))


def refine_turning_point(fun: ExtendedFunction, first: PathPoint, second: PathPoint, options: NewtonOptions,
                         max_steps: int = 40, tolerance: float = 1e-10) -> tuple[FloatArray, float] | None:
    """Turning point of the parameter (``t[-1] = 0``) between two points, by :func:`refine_on_path`."""
    return refine_on_path(fun, first, second, lambda z, t: float(t[-1]), options, max_steps, tolerance)
