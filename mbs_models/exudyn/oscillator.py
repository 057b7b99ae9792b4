"""The analytic verification case: a point mass on one preloaded Hertz contact, in Exudyn."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from contact_laws import ContactDampingModel, ContactLawSet

from .builder import _actuation_load, _check_law_implementation
from .contacts import _ContactForces, _ContactParts, _Springs
from .context import _lock, _new_system
from .kinematics import _End, _ground_end
from .system import UserFunctionKind, _check_positive, _eii, _exu
from .types import Actuation, ExudynModel, _ModelState, _ResponseMap


def build_hertz_oscillator(
    mass_kg: float,
    stiffness_coefficient_n_per_m1p5: float,
    preload_n: float,
    damping_n_s_per_m: float = 0.0,
    actuation: Actuation | Callable[[float], float] | None = None,
    *,
    user_function: UserFunctionKind = "symbolic",
    contact_damping_model: ContactDampingModel = "viscous",
) -> ExudynModel:
    """A point mass on one unilateral, preloaded Hertz spring to ground.

    The spring acts along +z (``delta = u_z``), the preload ``F0`` pushes the mass
    into it; the same connector, user function, preload continuation and
    :func:`simulate` machinery as the PRSA model.  x and y are locked.  At the
    preloaded state ``delta0 = (F0 / k)^(2/3)`` and the linearised frequency is
    ``sqrt(1.5 F0 / (m delta0)) / (2 pi)`` (Johnson 1985, sec. 4.2).
    ``contact_damping_model``: the damping of the contact
    (:class:`contact_laws.ContactLawSet`; ``hunt-crossley`` needs
    ``user_function="vectorized"``).
    """
    mass = _check_positive("mass_kg", mass_kg, unit="kg")
    k = _check_positive("stiffness_coefficient_n_per_m1p5", stiffness_coefficient_n_per_m1p5, unit="N/m^1.5")
    f0 = _check_positive("preload_n", preload_n, unit="N")
    if not (damping_n_s_per_m >= 0.0 and math.isfinite(damping_n_s_per_m)):
        raise ValueError(f"damping_n_s_per_m = {damping_n_s_per_m!r} is out of range; allowed [0, inf) N s/m")
    _check_law_implementation(contact_damping_model, "hertz", user_function)
    hertz_law = ContactLawSet(np.array([k]), np.array([float(damping_n_s_per_m)]), np.array([f0]), contact_damping_model)
    if callable(actuation) and not isinstance(actuation, Actuation):
        actuation = Actuation(force_n=actuation)
    exu, eii = _exu(), _eii()
    sc, ctx = _new_system(None)
    mbs, ground_coordinate = ctx.mbs, ctx.ground_coordinate
    state = _ModelState()
    node = mbs.AddNode(eii.NodePoint(referenceCoordinates=[0.0, 0.0, 0.0]))
    body = mbs.AddObject(
        eii.ObjectMassPoint(nodeNumber=node, mass=mass, visualization=eii.VObjectMassPoint(show=False))
    )
    for coordinate in (0, 1):
        _lock(mbs, ctx.parts, ground_coordinate, node, coordinate)
    marker = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    point = ctx.parts.point(ctx.parts.body(node, False, (0.0, 0.0, 0.0)), np.zeros(3))
    springs = _Springs(mbs, "hertz", user_function, hertz_law)
    springs.point_nodes.add(int(node))
    # linear kinematics (vectorized law): u = u_node (no rotation)
    mass_end = _End(marker, point, np.zeros(3), ((node, 1.0, np.zeros(3), np.zeros((3, 3))),), body)
    parts = _ContactParts()
    n = np.array([0.0, 0.0, 1.0])
    contact = parts.add(springs, mass_end, _ground_end(ctx, np.zeros(3)), n, k, float(damping_n_s_per_m))
    load = parts.load(springs, mass_end, f0 * n)
    generic = springs.finish()
    if generic is not None:
        contact = load = generic
    keep: list[Any] = [springs.user_function]
    actuation_load = None
    if actuation is not None:
        actuation_load, load_function = _actuation_load(mbs, marker, actuation, state)
        keep.append(load_function)
    sensor = mbs.AddSensor(
        eii.SensorNode(
            nodeNumber=node,
            outputVariableType=exu.OutputVariableType.Displacement,
            storeInternal=True,
            writeToFile=False,
        )
    )
    mbs.Assemble()
    springs.bind(mbs)
    delta0 = (f0 / k) ** (2.0 / 3.0)
    forces = _ContactForces(
        "hertz",
        np.array(parts.point_a),
        np.array(parts.point_b),
        n[None, :],
        np.array([k]),
        np.array([float(damping_n_s_per_m)]),
        hertz_law,
    )
    start = int(mbs.GetNodeODE2Index(node))
    state.interference_m = np.zeros(1)
    return ExudynModel(
        system_container=sc,
        mbs=mbs,
        design=None,
        options=None,
        contact_law="hertz",
        mesh=None,
        contacts=None,
        screw_nodes=(node,),
        screw_elements=(),
        roller_nodes=(),
        roller_bodies=(),
        nut_node=None,
        nut_body=None,
        screw_side_contacts=(contact,),
        nut_side_contacts=(),
        markers={"screw_points": (marker,), "roller_points": (), "nut_points": ()},
        sensors={"response": sensor},
        preload_loads=(load,),
        actuation_load=actuation_load,
        actuation=actuation,
        locked_coordinates=ctx.parts.locked_coordinates(mbs),
        off_node_contacts=0,
        keep_alive=tuple(keep),
        _kinematics=ctx.parts.kinematics(mbs),
        _forces=forces,
        _expected_approach_m=np.array([delta0]),
        _expected_preload_n=np.array([f0]),
        _load_points=np.array(parts.load_points, dtype=int),
        _load_vectors=np.array(parts.load_vectors, dtype=float).reshape(-1, 3),
        _expected_displacement_m=delta0,
        _default_response=_ResponseMap.of_nodes(np.array([start]), np.array([1.0]), None),
        _state=state,
        _vectorized=springs.vectorized,
    )


# -- the integrator's own frequency error --------------------------------------------------
def integrator_frequency_error(time_step_s: float, frequency_hz: float, spectral_radius: float = 0.9) -> float:
    """Relative frequency error of Exudyn's generalized-alpha integrator at step h.

    Free vibration of a linear mass-spring at ``frequency_hz`` (1 kg, 1 mm initial
    displacement, 0.05 s, tight Newton tolerances); the period from linearly
    interpolated upward zero crossings.  For the trapezoidal rule (spectral radius 1)
    the closed form is ``atan(w h / 2) / (w h / 2) - 1`` (about ``-(w h)^2 / 12``).
    """
    exu, eii = _exu(), _eii()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(eii.NodePoint(referenceCoordinates=[0, 0, 0], initialCoordinates=[0, 0, 1e-3]))
    mbs.AddObject(eii.ObjectMassPoint(nodeNumber=node, mass=1.0))
    ground = mbs.AddNode(eii.NodePointGround())
    m0 = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    m1 = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=2))
    omega = 2 * math.pi * frequency_hz
    mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m0, m1], stiffness=omega**2))
    sensor = mbs.AddSensor(
        eii.SensorNode(nodeNumber=node, outputVariableType=exu.OutputVariableType.Displacement, storeInternal=True, writeToFile=False)
    )
    mbs.Assemble()
    steps = int(round(0.05 / time_step_s))
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.timeIntegration.numberOfSteps = steps
    ss.timeIntegration.endTime = steps * time_step_s
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
    ss.solution.sensors.writePeriod = time_step_s
    ss.timeIntegration.newton.relativeTolerance = 1e-12
    ss.timeIntegration.newton.absoluteTolerance = 1e-14
    mbs.SolveDynamic(ss)
    data = mbs.GetSensorStoredData(sensor)
    t, z = data[:, 0], data[:, 3]
    i = np.where((z[:-1] < 0) & (z[1:] >= 0))[0]
    crossings = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    return float(1.0 / np.mean(np.diff(crossings)) / frequency_hz - 1.0)
