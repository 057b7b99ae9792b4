"""Time integration of an Exudyn model with recording, progress and early stop (:func:`simulate`)."""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any, Callable, Literal

import numpy as np

from .. import interrupts
from .builder import _response_map
from .preload import solve_preload
from .roller_bars import bar_dof_map
from .system import _check_int, _check_positive, _dynamic_settings, _exu
from .types import ExudynModel, StepSample, TimeResult, _ResponseMap, _state_vectors

StopRule = Literal["contact-loss"]


def simulate(
    model: ExudynModel,
    duration_s: float,
    time_step_s: float,
    *,
    output_every: int = 1,
    progress: bool = False,
    stop_on: StopRule | Callable[[StepSample], bool] | None = None,
    response_z_m: float | None = None,
    spectral_radius: float = 0.9,
    relative_tolerance: float = 1e-6,
    absolute_tolerance: float = 1e-4,
    adaptive_step: bool = False,
    check_contacts_every_step: bool = False,
    on_step: Callable[[int], None] | None = None,
    initial_offset: tuple[np.ndarray, np.ndarray] | None = None,
) -> TimeResult:
    """Time integration from the preloaded static state (generalized-alpha).

    Modified Newton with Jacobian reuse, EigenSparse, solution file off, no
    adaptive step.  A Python post-step function records, every ``output_every``
    steps, the time, the actuation force, the displacement and velocity of the
    response point and the smallest contact force (from the exact kinematics of
    the contact markers, see ``check_contacts_every_step``), updates a tqdm
    progress bar and applies ``stop_on``.  The actuation acts only inside this
    function.  On a solver failure or an exception (also in a user function,
    or Ctrl-C) the data computed so far is returned, with ``completed=False``,
    ``stopped_at_s`` (the last completed step) and ``message``.  Every run starts
    from the preloaded state (solved first if needed); the initial velocities
    of the model's initial state are used (zero after :func:`solve_preload`).

    Parameters
    ----------
    duration_s, time_step_s : float
        End time and constant step [s]; ``duration_s / time_step_s`` is rounded to
        an integer number of steps.
    output_every : int
        Record every n-th step (the initial state is always recorded).
    progress : bool
        Show a tqdm bar (rate and remaining time).
    stop_on : "contact-loss" or callable, optional
        Stop after the step at which any contact force is 0, or when
        ``stop_on(StepSample)`` returns True.
    response_z_m : float, optional
        Axial position of the response point on the screw axis (linear
        interpolation between nodes); default: the model's response point.
    spectral_radius : float
        Generalized-alpha spectral radius at infinity in [0, 1]; 1 = no numerical
        damping (energy-conserving for linear systems).
    relative_tolerance, absolute_tolerance : float
        Newton tolerances (absolute: the residual norm in N as Exudyn defines
        it).  Exudyn's defaults 1e-8 / 1e-10 stall at the round-off floor of the
        steel beam; 1e-6 / 1e-4 take 1-2 iterations per step.
    adaptive_step : bool
        Let Exudyn reduce the step on Newton failure (output times then
        non-uniform); default: stop and report.
    check_contacts_every_step : bool
        Evaluate the contact forces after every step (always with ``stop_on``),
        so that ``min_contact_force_n`` is the minimum since the previous
        output; otherwise only at the output steps (1650 contacts: about 0.7 ms
        per evaluation with the connectors' exact marker kinematics, 40 us with
        the linear map of the vectorized Hertz law and of the linear law).
    on_step : callable, optional
        ``on_step(steps_done)`` after every step; cheap (no state is read), for
        progress reporting from worker processes.
    initial_offset : (ndarray, ndarray), optional
        ODE2 displacements and velocities added to the preloaded state at t = 0
        (e.g. a periodic solution of the harmonic balance mapped to Exudyn's
        coordinates, :func:`ode2_offset_from_linear`); the recorded displacement
        is still measured from the preloaded state, and the model's initial state
        is restored afterwards.
    """
    duration = _check_positive("duration_s", duration_s, unit="s")
    step = _check_positive("time_step_s", time_step_s, high=duration, unit="s")
    output_every = _check_int("output_every", output_every, 1)
    steps = _check_int("duration_s / time_step_s", int(round(duration / step)), 1, 1e9)
    if not 0.0 <= spectral_radius <= 1.0:
        raise ValueError(f"spectral_radius = {spectral_radius!r} is out of range; allowed [0, 1]")
    _check_positive("relative_tolerance", relative_tolerance)
    _check_positive("absolute_tolerance", absolute_tolerance)
    if stop_on is not None and stop_on != "contact-loss" and not callable(stop_on):
        raise ValueError(f"stop_on must be None, 'contact-loss' or a callable, got {stop_on!r}")
    reader = _response_reader(model, response_z_m)
    if not model.is_preloaded:
        solve_preload(model, check_eigenvalues=False)

    exu = _exu()
    mbs = model.mbs
    ss = _dynamic_settings(
        duration, steps, output_every, spectral_radius, relative_tolerance, absolute_tolerance, adaptive_step
    )
    recorder = _Recorder(model, reader, steps // output_every + 2, output_every, stop_on, check_contacts_every_step)
    recorder.on_step = on_step
    restore = _apply_initial_offset(model, initial_offset)
    q0, v0 = _state_vectors(model, "initial")
    recorder.record(0.0, q0, v0, force_min=recorder.min_force(q0, v0))
    bar = _progress_bar(steps, progress)
    recorder.bar = bar
    mbs.SetPostStepUserFunction(recorder.post_step)
    message, completed, interrupted = "completed", True, False
    started = time.perf_counter()
    model._state.actuation_on = True
    interrupts.clear()
    try:
        with interrupts.watch():
            ok = mbs.SolveDynamic(ss)
        solver = mbs.sys["dynamicSolver"]
        if interrupts.requested():  # also when Exudyn swallowed the KeyboardInterrupt
            message, completed, interrupted = "interrupted by the user", False, True
        elif recorder.stop_reason is not None:
            message, completed = recorder.stop_reason, False
        elif ok is False or not solver.output.finishedSuccessfully:
            message, completed = "the dynamic solver did not finish (Newton failure?)", False
    except KeyboardInterrupt:
        message, completed, interrupted = "interrupted by the user", False, True
    except Exception as error:  # exudyn.SolverError and user-function errors
        # an interrupt inside a Python user function reaches us as Exudyn's error about it
        interrupted = "KeyboardInterrupt" in str(error) or interrupts.requested()
        message = "interrupted by the user" if interrupted else one_line(f"{type(error).__name__}: {error}")
        completed = False
    finally:
        wall = time.perf_counter() - started
        model._state.actuation_on = False
        mbs.SetPostStepUserFunction(0)
        if restore is not None:
            restore()
        if bar is not None:
            bar.close()
    del exu
    result = recorder.result(completed, message, wall, reader.z_m)
    return replace(result, interrupted=True) if interrupted else result


def one_line(message: str, limit: int = 300) -> str:
    """A solver message on one line: Exudyn's user-function errors carry a Python
    stack ("At: ...") after the error itself, which is dropped."""
    lines = []
    for line in str(message).splitlines():
        if line.strip() == "At:":
            break
        if line.strip():
            lines.append(line.strip())
    text = " ".join(lines)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _response_reader(model: ExudynModel, z_m: float | None) -> _ResponseMap:
    if z_m is None:
        return model._default_response
    if model.mesh is None:
        raise ValueError("response_z_m applies to the screw model only")
    if not 0.0 <= z_m <= model.mesh.node_z_m[-1]:
        raise ValueError(f"response_z_m = {z_m!r} is out of range; allowed [0, {model.mesh.node_z_m[-1]:g}] m")
    return _response_map(model.mbs, model.mesh, model.screw_nodes, model.reduced_screw, float(z_m))


def _progress_bar(steps: int, progress: bool) -> Any:
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=steps, unit="step", mininterval=0.5, smoothing=0.1, desc="exudyn")


class _Recorder:
    """Post-step user function: records outputs, progress, early stop."""

    def __init__(
        self,
        model: ExudynModel,
        reader: _ResponseMap,
        capacity: int,
        output_every: int,
        stop_on: StopRule | Callable[[StepSample], bool] | None,
        every_step: bool,
    ) -> None:
        self.model = model
        self.reader = reader
        self.time = np.empty(capacity)
        self.force = np.empty(capacity)
        self.disp = np.empty((capacity, 3))
        self.vel = np.empty((capacity, 3))
        self.fmin = np.empty(capacity)
        self.count = 0
        self.steps = 0
        self.output_every = output_every
        self.stop_on = stop_on
        self.every_step = stop_on is not None or every_step
        self.stop_reason: str | None = None
        self.running_min = math.inf
        self.last_time = 0.0
        self.bar: Any = None
        self.on_step: Callable[[int], None] | None = None
        self.error: BaseException | None = None
        exu = _exu()
        self.current = exu.ConfigurationType.Current
        self.data = model.mbs.systemData
        self.has_contacts = model._forces.point_a.size > 0
        self.origin = np.zeros(3)
        q0 = np.asarray(self.data.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
        self.origin = self.displacement(q0)

    def min_force(self, q: np.ndarray, v: np.ndarray | None) -> float:
        """Smallest contact force at ``(q, v)``; ``v = None``: the current state, whose
        forces the vectorized contacts' last evaluation usually holds already
        (:meth:`_VectorizedContacts.cached_forces_n`), else read and evaluated."""
        if not self.has_contacts:
            return math.inf
        if v is None:
            vectorized = self.model._vectorized
            cached = None if vectorized is None else vectorized.cached_forces_n(q)
            if cached is not None:
                return self._loaded_min(cached)
            v = np.asarray(self.data.GetODE2Coordinates_t(configuration=self.current))
        return self._loaded_min(self.model._contact_forces(q, v))

    def _loaded_min(self, forces: np.ndarray) -> float:
        """The smallest force among the contacts that count for contact loss (those loaded at
        the static state; every contact unless error gaps opened some, ``_ModelState.loss_mask``)."""
        mask = self.model._state.loss_mask
        if mask is None:
            return float(np.min(forces))
        return float(np.min(forces[mask])) if np.any(mask) else math.inf

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Displacement of the response point from the preloaded state."""
        return self.reader.displacement(q) - self.origin

    def actuation(self, t: float) -> float:
        act = self.model.actuation
        return 0.0 if act is None else float(act.force_n(t))

    def _grow(self) -> None:
        """Double the buffers: the integrator cut steps (contact impacts), so more steps, and
        more outputs, than planned -- the record must hold all of them, never stop short."""
        for name in ("time", "force", "disp", "vel", "fmin"):
            old = getattr(self, name)
            new = np.empty((2 * max(old.shape[0], 1),) + old.shape[1:])
            new[: old.shape[0]] = old
            setattr(self, name, new)

    def record(self, t: float, q: np.ndarray, v: np.ndarray, force_min: float) -> None:
        if self.count >= self.time.size:
            self._grow()
        i = self.count
        self.time[i] = t
        self.force[i] = self.actuation(t)
        self.disp[i] = self.displacement(q)
        self.vel[i] = self.reader.displacement(v)
        self.fmin[i] = force_min
        self.count += 1

    def post_step(self, mbs: Any, t: float) -> bool:
        try:
            if interrupts.requested():
                self.stop_reason = f"interrupted by the user at t = {t:.6g} s"
                return False
            if t <= self.last_time:  # Exudyn also calls it for the initial state
                return True
            self.steps += 1
            self.last_time = t
            if self.bar is not None:
                self.bar.update(1)
            if self.on_step is not None:
                self.on_step(self.steps)
            output = self.steps % self.output_every == 0
            if not (output or self.every_step):
                return True  # nothing to read: skip fetching the state
            q = np.asarray(self.data.GetODE2Coordinates(configuration=self.current))
            f = self.min_force(q, None)
            self.running_min = min(self.running_min, f)
            if output:
                v = np.asarray(self.data.GetODE2Coordinates_t(configuration=self.current))
                self.record(t, q, v, self.running_min)
                self.running_min = math.inf
            return self._continue(t, q, f)
        except Exception as error:  # never let an exception escape into the C++ solver
            self.error = error
            self.stop_reason = f"post-step function failed at t = {t:.6g} s: {type(error).__name__}: {error}"
            return False

    def _continue(self, t: float, q: np.ndarray, f: float) -> bool:
        rule = self.stop_on
        if rule is None:
            return True
        if rule == "contact-loss":
            if f <= 0.0:
                self.stop_reason = f"contact lost at t = {t:.6g} s (stop_on='contact-loss')"
                return False
            return True
        sample = StepSample(t, self.displacement(q), f, self.actuation(t))
        if rule(sample):
            self.stop_reason = f"stopped by stop_on at t = {t:.6g} s"
            return False
        return True

    def result(self, completed: bool, message: str, wall: float, z: float | None) -> TimeResult:
        k = self.count
        return TimeResult(
            time_s=self.time[:k].copy(),
            actuation_n=self.force[:k].copy(),
            displacement_m=self.disp[:k].copy(),
            velocity_m_per_s=self.vel[:k].copy(),
            min_contact_force_n=self.fmin[:k].copy(),
            response_z_m=z,
            completed=completed,
            stopped_at_s=self.last_time,
            message=message,
            wall_time_s=wall,
            steps=self.steps,
        )


def _apply_initial_offset(model: ExudynModel, offset: tuple[np.ndarray, np.ndarray] | None) -> Callable[[], None] | None:
    """Add ``offset`` to the model's initial state; returns the function that restores it."""
    if offset is None:
        return None
    exu = _exu()
    data = model.mbs.systemData
    initial = exu.ConfigurationType.Initial
    q0 = np.asarray(data.GetODE2Coordinates(configuration=initial), dtype=float)
    v0 = np.asarray(data.GetODE2Coordinates_t(configuration=initial), dtype=float)
    dq, dv = (np.asarray(x, dtype=float) for x in offset)
    if dq.shape != q0.shape or dv.shape != v0.shape:
        raise ValueError(f"initial_offset must be two ODE2 vectors of length {q0.size}, got {dq.shape} and {dv.shape}")
    data.SetODE2Coordinates(q0 + dq, configuration=initial)
    data.SetODE2Coordinates_t(v0 + dv, configuration=initial)

    def restore() -> None:
        data.SetODE2Coordinates(q0, configuration=initial)
        data.SetODE2Coordinates_t(v0, configuration=initial)

    return restore


def ode2_offset_from_linear(model: ExudynModel, displacement: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exudyn ODE2 offsets of a state given on the linear model's full DOF vector.

    Beam screw: :meth:`ExudynModel.linear_dof_map` (screw ``ux, uy, uz, rx, ry`` =
    Exudyn ``q0, q1, q2, q3, -q5`` at small rotations; rollers and nut one to one;
    the locked torsion coordinates stay 0).  Reduced screw: the screw's modal
    coordinates by the mass-weighted projection ``eta = T^T M_s u_screw`` (``T^T M_s T
    = I``: exact for a state in the span of ``T``), rollers and nut one to one.  Axially
    elastic rollers: their bars' coordinates one to one (the linear model's last DOF).
    """
    u = np.asarray(displacement, dtype=float)
    v = np.asarray(velocity, dtype=float)
    dq = np.zeros(model.ode2_size)
    dv = np.zeros(model.ode2_size)
    screw = model.reduced_screw
    if screw is None:
        ex, lin, sign = model.linear_dof_map()
        dq[ex] = sign * u[lin]
        dv[ex] = sign * v[lin]
        return dq, dv
    n_screw = screw.basis.shape[0]
    project = screw.basis.T @ screw.dof_mass
    modal = model.screw_modal_index()
    dq[modal] = project @ u[:n_screw]
    dv[modal] = project @ v[:n_screw]
    mbs = model.mbs
    bodies = list(model.roller_nodes) + ([model.nut_node] if model.nut_node is not None else [])
    for j, node in enumerate(bodies):
        start = int(mbs.GetNodeODE2Index(node))
        dq[start : start + 6] = u[n_screw + 6 * j : n_screw + 6 * j + 6]
        dv[start : start + 6] = v[n_screw + 6 * j : n_screw + 6 * j + 6]
    if model.roller_bars is not None:  # the linear model's bar DOF come last
        bars = model.roller_bars
        bar_ex, bar_lin = bar_dof_map(mbs, bars, u.size - len(bars.nodes) * bars.bars.dofs_per_roller)
        dq[bar_ex], dv[bar_ex] = u[bar_lin], v[bar_lin]
    return dq, dv
