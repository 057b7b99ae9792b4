"""A driven rotation: the motor angle prescribed at constant speed (:func:`driven_rotation`).

The rotor angle of the drive (:mod:`mbs_models.exudyn.drive_train`) follows
``phi_m(t)`` through its coordinate constraint: a smooth start (the speed rises as
``Omega (1 - cos(pi t / t_r)) / 2`` over ``t_r``), then ``Omega`` constant.  The coupling
turns the screw, the threads turn that into an axial motion of the nut through the
lead (the helicoid identity of :mod:`mbs_models.drive`), and the nut, held against
rotation by its mount, advances by ``h_s phi`` (``h_s = l_s / 2 pi``) less the elastic
deflection of the drive train under the axial load its housing spring puts on it.

Why only on the reduced screw: its modal coordinates are linear (the torsion's rigid
mode is a coordinate like any other), and the contacts' gap map ``delta = g0 + G q`` on
a helicoid is exact for any rigid rotation of the screw (the flank is carried into
itself by the screw motion), so a rotation of many revolutions is represented
exactly.  The beam screw's nodes are ``NodeRigidBodyRxyz`` whose rotation about the
axis is the middle Tait-Bryan angle ``theta1`` (reference rotation ``[pi/2, 0, pi/2]``),
singular at ``+-pi/2``, and its gap map is linearised about the reference rotation:
refused.  A driven nut (the nut body turning by large angles in its mount spring) is
not verified: refused.

What "nothing slips" means here: the contacts are normal forces only (no friction, no
tangential compliance), at points fixed in space on the axisymmetric flanks; the
rollers do not orbit (their carrier is springs to ground) and their spin is the
deviation from ideal rolling, so the rolling kinematics are ideal by construction and
the model cannot slip.  The advance of one lead per revolution is then the lead
coupling itself plus elasticity: checking it verifies the coupling through a large
rotation, the drive train's static compliance and the time integration, not a
slip model (docs/exudyn.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..manufacturing_errors import ManufacturingErrors
from .preload import _set_interference, _solve_static, solve_preload
from .system import _check_positive, _dynamic_settings, _exu
from .travelling_errors import LocalDefect, TravellingErrors, travelling_errors
from .types import ExudynModel


@dataclass(frozen=True, eq=False)
class DrivenRotationResult:
    """The record of a driven rotation (SI units), from the preloaded state.

    Attributes
    ----------
    time_s : ndarray, shape (K,)
    motor_angle_rad : ndarray
        Prescribed rotor angle from the preloaded state.
    screw_twist_rad : ndarray, shape (K, 2)
        The screw's rotation about its axis at the driven end and at the middle of the
        engaged zone.
    nut_axial_m, nut_spin_rad : ndarray
        Axial displacement and rotation about the axis of the nut body.
    roller_axial_m, roller_spin_rad : ndarray, shape (K,)
        Mean over the rollers (roller form; zeros otherwise).
    contact_forces_n : ndarray, shape (K, C)
        Every contact's normal force (screw sides, then nut sides).
    speed_rad_per_s, ramp_s : float
    completed : bool
    message : str
    wall_time_s : float
    error_gaps_m : ndarray, shape (K, C), or None
        The travelling errors' gap of every contact row at each record (> 0 clearance;
        :mod:`mbs_models.exudyn.travelling_errors`); None without errors.
    """

    time_s: np.ndarray
    motor_angle_rad: np.ndarray
    screw_twist_rad: np.ndarray
    nut_axial_m: np.ndarray
    nut_spin_rad: np.ndarray
    roller_axial_m: np.ndarray
    roller_spin_rad: np.ndarray
    contact_forces_n: np.ndarray
    speed_rad_per_s: float
    ramp_s: float
    completed: bool
    message: str
    wall_time_s: float
    error_gaps_m: np.ndarray | None = None


def motor_angle_rad(t_s: float, speed_rad_per_s: float, ramp_s: float) -> float:
    """Prescribed rotor angle: speed ``Omega (1 - cos(pi t / t_r)) / 2`` for ``t < t_r``, then
    ``Omega``; angle ``Omega (t - t_r sin(pi t / t_r) / pi) / 2``, then ``Omega (t - t_r / 2)``."""
    if ramp_s > 0.0 and t_s < ramp_s:
        return 0.5 * speed_rad_per_s * (t_s - ramp_s / math.pi * math.sin(math.pi * t_s / ramp_s))
    return speed_rad_per_s * (t_s - 0.5 * ramp_s)


def _check_model(model: ExudynModel) -> None:
    options = model.options
    if options is None or options.drive is None or model.motor_constraint is None:
        raise ValueError("a driven rotation needs a drive (ModelOptions.drive = DriveTrain(...))")
    if options.drive.driven != "screw":
        raise ValueError(
            "a driven rotation of the nut is not verified (the nut body's large rotation in its mount spring); "
            "allowed drive.driven = 'screw'"
        )
    if model.reduced_screw is None:
        raise ValueError(
            "a driven rotation needs screw = 'reduced': the beam screw's torsion is the middle Tait-Bryan angle of "
            "NodeRigidBodyRxyz (singular at +-pi/2) and its gap map is linearised about the reference rotation"
        )
    if model.nut_node is None:
        raise ValueError("a driven rotation needs the nut as a body (nut = 'rigid' or supports = 'design')")
    if model.roller_bars is not None:
        raise ValueError("a driven rotation with roller_axial = 'elastic' is not verified (the travelling contacts on "
                         "the rollers' bars); allowed roller_axial: rigid")


def driven_rotation(
    model: ExudynModel,
    speed_rad_per_s: float,
    duration_s: float,
    time_step_s: float,
    *,
    ramp_s: float = 0.0,
    output_every: int = 1,
    spectral_radius: float = 0.8,
    relative_tolerance: float = 1e-8,
    absolute_tolerance: float = 1e-6,
    errors: ManufacturingErrors | None = None,
    defects: Sequence[LocalDefect] = (),
) -> DrivenRotationResult:
    """Turn the motor at ``speed_rad_per_s`` for ``duration_s`` from the preloaded state.

    Parameters
    ----------
    model : ExudynModel
        Reduced screw (``screw = "reduced"``) with ``drive = DriveTrain(driven="screw")``
        and the nut as a body (module docstring for why).
    speed_rad_per_s : float
        Constant rotor speed after the ramp, in (0, 1e4] rad/s.
    duration_s, time_step_s : float
        End time and constant step of the generalized-alpha integration [s].
    ramp_s : float
        Duration of the smooth start [s], in [0, duration_s].
    output_every : int
        Record every n-th step.
    spectral_radius : float
        Generalized-alpha spectral radius at infinity (numerical damping of the
        constraint's high-frequency response).
    relative_tolerance, absolute_tolerance : float
        Newton goals.
    errors : ManufacturingErrors, optional
        Manufacturing errors of the (nominal) design, read along each contact's path as
        the screw and the carrier turn: a time-varying interference
        ``g0(t) = g0 - g(phi(t))`` (:mod:`mbs_models.exudyn.travelling_errors`, with the
        prescribed angle ``phi``; the screw's elastic twist, ~1e-6 rad, is not in the
        azimuths).  The run then starts from the static equilibrium with the errors at
        ``phi = 0``; the model's preloaded state and interference are restored after it.
    defects : sequence of LocalDefect
        Local bumps on the nut's or the screw's flanks, travelling the same way.

    Raises
    ------
    ValueError
        A model that cannot take the rotation (module docstring) or bad numbers.
    """
    _check_model(model)
    speed = _check_positive("speed_rad_per_s", speed_rad_per_s, high=1e4, unit="rad/s")
    duration = _check_positive("duration_s", duration_s, unit="s")
    step = _check_positive("time_step_s", time_step_s, high=duration, unit="s")
    if not (0.0 <= ramp_s <= duration and math.isfinite(ramp_s)):
        raise ValueError(f"ramp_s = {ramp_s!r} is out of range; allowed [0, {duration:g}] s")
    if not (isinstance(output_every, int) and output_every >= 1):
        raise ValueError(f"output_every = {output_every!r} is out of range; allowed integers >= 1")
    travelling = travelling_errors(model, errors, defects) if (errors is not None or defects) else None
    if travelling is not None and travelling.is_zero:
        travelling = None  # no errors: exactly the nominal run
    if travelling is not None and model.contact_law != "hertz":
        raise ValueError("travelling errors need contact_law = 'hertz' (the linear law's springs have no interference)")
    if not model.is_preloaded:
        solve_preload(model, check_eigenvalues=False)
    exu = _exu()
    mbs = model.mbs
    data = mbs.systemData
    initial = exu.ConfigurationType.Initial
    vectorized = model._vectorized
    if vectorized is None:
        raise ValueError("a driven rotation needs the vectorized contacts (user_function = 'vectorized' or the linear law)")
    nominal_interference = vectorized.interference_m.copy()
    nominal_q = np.asarray(data.GetODE2Coordinates(configuration=initial), dtype=float)
    interference = None
    if travelling is not None:
        interference = _travelling_interference(travelling, nominal_interference, speed, ramp_s)
        _set_interference(model, interference(0.0))
        _solve_static(model, [(1e-6, 1e-6), (1e-4, 1e-4)])  # the errors' equilibrium at phi = 0
    q0 = np.asarray(data.GetODE2Coordinates(configuration=initial), dtype=float)
    motor = int(mbs.GetNodeODE2Index(model.motor_node))
    nut = int(mbs.GetNodeODE2Index(model.nut_node))
    rollers = np.array([mbs.GetNodeODE2Index(n) for n in model.roller_nodes], dtype=int)
    screw = model.reduced_screw
    assert screw is not None and screw.torsion_basis is not None and model.options is not None
    modal = model.screw_modal_index()
    drive_end = 0 if model.options.drive.end == "left" else screw.mesh.node_count - 1  # type: ignore[union-attr]
    middle = float(np.mean(model.contacts.z_m)) if model.contacts is not None else 0.5 * float(screw.mesh.node_z_m[-1])
    twist_rows = np.stack([screw.torsion_basis[drive_end], screw.torsion_map(middle)])
    phi0 = float(q0[motor])

    def offset(mbs_: object, t: float, item: int, l_offset: float) -> float:
        return phi0 + motor_angle_rad(float(t), speed, ramp_s)

    steps = round(duration / step)
    records: list[tuple[float, np.ndarray, np.ndarray]] = []
    gaps: list[np.ndarray] = []

    def sample(t: float, q: np.ndarray, v: np.ndarray) -> None:
        if interference is not None:
            vectorized.interference_m = interference(t)
            gaps.append(nominal_interference - vectorized.interference_m)
        records.append((t, q.copy(), vectorized.system_forces_n(q, v)))

    current = exu.ConfigurationType.Current
    counter = [0]

    def post_step(mbs_: object, t: float) -> bool:
        if t <= records[-1][0] and counter[0] == 0:  # Exudyn also calls it for the initial state
            return True
        counter[0] += 1
        if counter[0] % output_every == 0:
            sample(float(t), np.asarray(data.GetODE2Coordinates(configuration=current), dtype=float),
                   np.asarray(data.GetODE2Coordinates_t(configuration=current), dtype=float))
        return True

    sample(0.0, q0, np.asarray(data.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial), dtype=float))
    ss = _dynamic_settings(duration, steps, output_every, spectral_radius, relative_tolerance, absolute_tolerance, False)
    ss.timeIntegration.newton.useModifiedNewton = False
    constraint = model.motor_constraint
    mbs.SetObjectParameter(constraint, "offsetUserFunction", offset)
    mbs.SetObjectParameter(constraint, "activeConnector", True)
    mbs.SetPostStepUserFunction(post_step)
    vectorized.interference_function = interference
    completed, message = True, "completed"
    started = time.perf_counter()
    try:
        ok = mbs.SolveDynamic(ss)
        if ok is False or not mbs.sys["dynamicSolver"].output.finishedSuccessfully:
            completed, message = False, "the dynamic solver did not finish (Newton failure?)"
    except Exception as error:  # exudyn.SolverError and user-function errors
        completed, message = False, f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
    finally:
        wall = time.perf_counter() - started
        mbs.SetPostStepUserFunction(0)
        mbs.SetObjectParameter(constraint, "activeConnector", False)
        mbs.SetObjectParameter(constraint, "offsetUserFunction", 0)
        vectorized.interference_function = None
        if travelling is not None:  # back to the nominal preloaded state
            _set_interference(model, nominal_interference)
            data.SetODE2Coordinates(nominal_q, configuration=initial)
    t = np.array([r[0] for r in records])
    q = np.stack([r[1] for r in records]) - q0
    forces = np.stack([r[2] for r in records])
    return DrivenRotationResult(
        time_s=t,
        motor_angle_rad=q[:, motor],
        screw_twist_rad=q[:, modal] @ twist_rows.T,
        nut_axial_m=q[:, nut + 2],
        nut_spin_rad=q[:, nut + 5],
        roller_axial_m=q[:, rollers + 2].mean(axis=1) if rollers.size else np.zeros(t.size),
        roller_spin_rad=q[:, rollers + 5].mean(axis=1) if rollers.size else np.zeros(t.size),
        contact_forces_n=forces,
        speed_rad_per_s=speed,
        ramp_s=float(ramp_s),
        completed=completed,
        message=message,
        wall_time_s=wall,
        error_gaps_m=np.stack(gaps) if gaps else None,
    )


def _travelling_interference(travelling: TravellingErrors, nominal_m: np.ndarray, speed_rad_per_s: float,
                             ramp_s: float) -> Callable[[float], np.ndarray]:
    """``g0(t) = g0 - g(phi(t))`` with the prescribed screw angle ``phi(t)``, cached on ``t``
    (the force and Jacobian functions ask for the same time several times per step)."""
    cache: dict[str, object] = {"t": None, "value": None}

    def interference(t: float) -> np.ndarray:
        if cache["t"] != t:
            cache["value"] = nominal_m - travelling.gaps_m(motor_angle_rad(t, speed_rad_per_s, ramp_s))
            cache["t"] = t
        return cache["value"]  # type: ignore[return-value]

    return interference
