"""Build the Exudyn model of a PRSA design (:func:`build_exudyn_model`)."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from ..contacts import ContactSet, build_contacts, contact_law_set
from ..drive import lead_parameter_m, thread_leads_m
from ..supports import resolve_supports
from ..mesh import ScrewMesh, screw_mesh
from ..options import ModelOptions
from ..parameters import PRSADesign
from ..screw_reduction import ReducedScrew
from .bodies import _add_nut, _add_rollers
from .contacts import (
    _contact_coefficients,
    _ContactForces,
    _ContactParts,
    _expected_static,
    _Springs,
)
from .context import _Context, _new_system
from .drive_train import _add_drive
from .kinematics import _body_end, _End, _ground_end, _screw_end
from .reduced_screw import _add_modal_actuation, _add_reduced_screw, _ModalActuation
from .roller_bars import RollerBarParts, add_roller_bars
from .screw import _add_screw
from .system import (
    CONTACT_LAWS,
    USER_FUNCTION_KINDS,
    ContactLaw,
    UserFunctionKind,
    _eii,
    _exu,
)
from .types import Actuation, ExudynModel, _ModelState, _ResponseMap


def _validate_build(design: PRSADesign, options: ModelOptions, contact_law: str, user_function: str) -> None:
    if contact_law not in CONTACT_LAWS:
        raise ValueError(f"contact_law must be one of {CONTACT_LAWS}, got {contact_law!r}")
    if user_function not in USER_FUNCTION_KINDS:
        raise ValueError(f"user_function must be one of {USER_FUNCTION_KINDS}, got {user_function!r}")
    _check_law_implementation(options.damping.contact_damping_model, contact_law, user_function, options.compliance)
    if options.nut == "elastic" and not options.bare:
        raise ValueError("nut = 'elastic' is implemented in the linear model only; allowed here: ground, rigid")
    if options.roller_axial != "rigid" and not options.bare and (contact_law != "hertz" or user_function != "vectorized"):
        raise ValueError(
            f"roller_axial = 'elastic' needs contact_law = 'hertz' with user_function = 'vectorized', got "
            f"contact_law = {contact_law!r}, user_function = {user_function!r} (the bars' coordinates enter the "
            "vectorized contacts' gap map; the connectors' markers are points of the rigid bodies; "
            "mbs_models.exudyn.roller_bars); with these, allowed roller_axial: rigid"
        )
    if options.has_torsion and not options.bare and contact_law == "hertz" and user_function != "vectorized":
        raise ValueError(
            f"torsion and drive need user_function = 'vectorized' with the Hertz law, got {user_function!r} "
            "(the connectors' exact marker kinematics miss the lead coupling: a flank normal has no "
            "circumferential component in the model, the helicoid identity of mbs_models.drive supplies it)"
        )
    if options.has_torsion and not options.bare and contact_law == "linear" and options.screw == "beam":
        raise ValueError(
            "torsion and drive with contact_law = 'linear' need screw = 'reduced': the linear law's dead preload "
            "winds the beam screw through its free helical motion by ~0.05 rad, beyond the small rotations of the "
            "beam's gap map (the Hertz law puts the preloaded state at q = 0 by interference)"
        )
    if (options.drive is not None and options.drive.driven == "nut" and options.nut == "ground"
            and options.supports != "design" and not options.bare):
        raise ValueError("drive.driven = 'nut' needs the nut as a body; allowed nut: rigid (or supports = 'design')")
    if options.spring_model != "flank" and not options.bare:
        raise ValueError(
            f"spring_model = {options.spring_model!r} is implemented in the linear model only; allowed here: flank"
        )
    if options.screw == "reduced" and contact_law == "hertz" and user_function != "vectorized" and not options.bare:
        raise ValueError(
            f"screw = 'reduced' needs user_function = 'vectorized' with the Hertz law, got {user_function!r} "
            "(the reduced screw has no point markers for the connectors)"
        )


def _check_law_implementation(damping_model: str, contact_law: str, user_function: str, compliance: str = "in-hertz") -> None:
    """The connectors' user functions implement the viscous pure-Hertz law only."""
    if contact_law == "hertz" and damping_model != "viscous" and user_function != "vectorized":
        raise ValueError(
            f"contact_damping_model = {damping_model!r} needs user_function = 'vectorized' "
            f"(the {user_function!r} connectors implement the viscous law only)"
        )
    if contact_law == "hertz" and compliance != "in-hertz" and user_function != "vectorized":
        raise ValueError(
            f"compliance = {compliance!r} needs user_function = 'vectorized' "
            f"(the {user_function!r} connectors implement the pure Hertz law only)"
        )

def _add_thread_contacts(
    ctx: _Context,
    springs: _Springs,
    design: PRSADesign,
    options: ModelOptions,
    contacts: ContactSet,
    rollers: list[tuple[int, int]],
    nut: tuple[int, int] | None,
    bars: RollerBarParts | None = None,
) -> _ContactParts:
    """Screw-side and nut-side springs of every contact and the preload loads; with the
    rollers' bars (``roller_axial = "elastic"``) the roller point of each contact also moves
    with its thread node, and where the sides' preloads differ each roller point takes the
    dead load ``(F0_n - F0_s) n`` (:mod:`mbs_models.exudyn.roller_bars`)."""
    out = _ContactParts()
    k_s, c_s, k_n, c_n = _contact_coefficients(contacts, options, springs.law)
    nut_centre = np.array([0.0, 0.0, design.nut_centre_m])
    _, h_roller, h_nut = ctx.leads if ctx.leads is not None else (0.0, 0.0, 0.0)
    roller_ends: list[_End] = []
    for c in range(contacts.count):
        p, n, f0 = contacts.screw_points_m[c], contacts.normals[c], float(contacts.preload_n[c])
        screw, on_node = _screw_end(ctx, float(contacts.z_m[c]), np.array([p[0], p[1], 0.0]))
        out.off_node += 0 if on_node else 1
        out.markers["screw_points"].append(screw.marker)
        if rollers:
            r = int(contacts.roller_index[c])
            arc_centre = 0.5 * (p + contacts.nut_points_m[c])  # one roller point for both sides
            roller = _body_end(ctx, rollers[r][0], rollers[r][1], contacts.roller_centres_m[r], arc_centre, h_roller)
            if bars is not None:
                roller = bars.contact_end(roller, c, r)
            roller_ends.append(roller)
            out.markers["roller_points"].append(roller.marker)
            out.screw_side.append(out.add(springs, screw, roller, n, k_s[c], c_s[c]))
        elif nut is not None:  # study form, nut body: the series spring from the flank to the nut
            far = _body_end(ctx, nut[0], nut[1], nut_centre, contacts.nut_points_m[c], h_nut)
            out.markers["nut_points"].append(far.marker)
            out.screw_side.append(out.add(springs, screw, far, n, k_s[c], c_s[c]))
            out.loads.append(out.load(springs, far, -f0 * n))
        else:
            out.screw_side.append(out.add(springs, screw, _ground_end(ctx, p), n, k_s[c], c_s[c]))
        out.loads.append(out.load(springs, screw, f0 * n))
    nut_preload = contacts.nut_side_preload_n
    for c, roller in enumerate(roller_ends):
        q, n, f0 = contacts.nut_points_m[c], contacts.normals[c], float(nut_preload[c])
        if bars is not None and f0 != float(contacts.preload_n[c]):  # the share's G^T F0 on the roller
            out.loads.append(out.load(springs, roller, (f0 - float(contacts.preload_n[c])) * n))
        if nut is None:
            far = _ground_end(ctx, q)
        else:
            far = _body_end(ctx, nut[0], nut[1], nut_centre, q, h_nut)
            out.loads.append(out.load(springs, far, -f0 * n))  # preload between screw and nut
        out.markers["nut_points"].append(far.marker)
        out.nut_side.append(out.add(springs, roller, far, n, k_n[c], c_n[c]))
    return out


def build_exudyn_model(
    design: PRSADesign,
    options: ModelOptions,
    *,
    contact_law: ContactLaw = "hertz",
    actuation: Actuation | Callable[[float], float] | None = None,
    response_z_m: float | None = None,
    user_function: UserFunctionKind = "symbolic",
) -> ExudynModel:
    """Build and assemble the Exudyn model of ``design`` modelled with ``options``.

    Parameters
    ----------
    design : PRSADesign
    options : ModelOptions
        Both forms are supported (``study``: series springs from the screw flank
        points to ground; ``roller``: the reference topology, see the module
        docstring); ``bare`` gives the free screw alone; ``screw = "reduced"`` the
        reduced screw (with the vectorized Hertz law or the linear law; the force
        point and the response point get static correction modes).
    contact_law : {"hertz", "linear"}
        Unilateral Hertz law through a user function, or built-in linear springs
        of the contacts' tangent stiffness (one ``ObjectGenericODE2``).
    actuation : Actuation or callable, optional
        External force on the screw axis; a callable ``force_n(t)`` acts axially
        at the response point.
    response_z_m : float, optional
        Axial position of the default response point of :func:`simulate`
        (default: the last engaged thread, the nut-side end of the engaged zone).
    user_function : {"symbolic", "python", "vectorized"}
        Implementation of the Hertz law: one ``ObjectConnectorCartesianSpringDamper``
        per contact with a symbolic or a Python user function (symbolic is the
        faster of the two), or ``"vectorized"``: all contacts in one
        ``ObjectGenericODE2`` with a numpy force function on the linearised
        contact kinematics (module docstring; 6x faster per step on the full
        model, docs/performance.md).

    Returns
    -------
    ExudynModel
        Assembled, not yet preloaded (see :func:`solve_preload`).
    """
    _validate_build(design, options, contact_law, user_function)
    if options.bare:
        options = options.as_bare()
    options = resolve_supports(design, options)
    mesh = screw_mesh(design, options.mesh)
    response_z_m = float(mesh.thread_z_m[-1]) if response_z_m is None else float(response_z_m)
    if not 0.0 <= response_z_m <= design.screw_length_m:
        raise ValueError(f"response_z_m = {response_z_m!r} is out of range; allowed [0, {design.screw_length_m:g}] m")
    if callable(actuation) and not isinstance(actuation, Actuation):
        actuation = Actuation(force_n=actuation)
    z_act = None if actuation is None else (response_z_m if actuation.z_m is None else actuation.z_m)
    if z_act is not None and mesh.node_at(z_act) is None:
        raise ValueError(f"Actuation.z_m = {z_act!r} m is not on a mesh node; allowed: the mesh node positions")

    exu, eii = _exu(), _eii()
    sc, ctx = _new_system(mesh)
    mbs = ctx.mbs
    state = _ModelState()
    torsion = options.has_torsion and not options.bare
    if torsion:
        ctx.leads = tuple(lead_parameter_m(lead) for lead in thread_leads_m(design))  # type: ignore[assignment]
    if options.screw == "reduced":
        _add_reduced_screw(ctx, design, options, [z for z in (z_act, response_z_m) if z is not None])
    else:
        _add_screw(ctx, design, options)

    contacts = build_contacts(design, options)
    rollers: list[tuple[int, int]] = []
    nut: tuple[int, int] | None = None
    bars: RollerBarParts | None = None
    hertz_law = None if options.bare else contact_law_set(contacts, options)
    springs = _Springs(mbs, contact_law, user_function, hertz_law)
    if ctx.reduced is not None:
        springs.generic_sizes[int(ctx.screw_nodes[0])] = ctx.reduced.size
    parts = _ContactParts()
    if not options.bare:
        if options.form == "roller":
            rollers = _add_rollers(ctx, design, options, contacts)
            if options.roller_axial == "elastic":
                bars = add_roller_bars(ctx, design, contacts, rollers)
                for node in () if bars is None else bars.nodes:
                    springs.generic_sizes[node] = bars.bars.dofs_per_roller
        if options.nut == "rigid":
            nut = _add_nut(ctx, design, options)
        parts = _add_thread_contacts(ctx, springs, design, options, contacts, rollers, nut, bars)
    drive_parts = None
    if torsion and options.drive is not None:
        drive_parts = _add_drive(ctx, options.drive, None if nut is None else nut[0])
    generic = springs.finish()
    keep: list[Any] = [] if springs.user_function is None else [springs.user_function]

    actuation_load = None
    if actuation is not None and z_act is not None and ctx.reduced is not None:
        modal = _ModalActuation(ctx.reduced.point_map(z_act).T @ np.asarray(actuation.direction), actuation.force_n, state)
        keep.append(modal)
        if springs.vectorized is not None and contact_law == "hertz":
            # in the contacts' force function: no further Python call per evaluation
            springs.vectorized.add_load(springs.local_index(ctx.screw_nodes[0]), modal)
            actuation_load = generic
        else:
            actuation_load = _add_modal_actuation(ctx, modal)
    elif actuation is not None and z_act is not None:
        marker = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=ctx.screw_nodes[mesh.node_at(z_act)]))
        actuation_load, load_function = _actuation_load(mbs, marker, actuation, state)
        keep.append(load_function)
    response_nodes, response_weights = _axis_reader(mesh, response_z_m)
    sensor = mbs.AddSensor(
        eii.SensorNode(
            nodeNumber=ctx.screw_nodes[0 if ctx.reduced is not None else int(response_nodes[np.argmax(response_weights)])],
            outputVariableType=(
                exu.OutputVariableType.Coordinates if ctx.reduced is not None else exu.OutputVariableType.Displacement
            ),
            storeInternal=True,
            writeToFile=False,
        )
    )
    mbs.Assemble()
    springs.bind(mbs)

    if generic is not None:  # linear law, vectorized Hertz law: all springs are one object
        parts.screw_side = [generic] * len(parts.screw_side)
        parts.nut_side = [generic] * len(parts.nut_side)
        parts.loads = [generic] if parts.loads else []
    if options.bare:
        approach, static, expected_disp = np.zeros(0), np.zeros(0), math.nan
    else:
        approach, static, expected_disp = _expected_static(contacts, design, options, contact_law)
    forces = _ContactForces(
        law=contact_law,
        point_a=np.array(parts.point_a, dtype=int),
        point_b=np.array(parts.point_b, dtype=int),
        normals=np.array(parts.normals, dtype=float).reshape(-1, 3),
        coefficient=np.array(parts.coefficient, dtype=float),
        damping_n_s_per_m=np.array(parts.damping, dtype=float),
        hertz=hertz_law if contact_law == "hertz" else None,
    )
    response = _response_map(mbs, mesh, ctx.screw_nodes, ctx.reduced, response_z_m)
    state.interference_m = np.zeros(len(parts.point_a))
    return ExudynModel(
        system_container=sc,
        mbs=mbs,
        design=design,
        options=options,
        contact_law=contact_law,
        mesh=mesh,
        contacts=None if options.bare else contacts,
        screw_nodes=tuple(ctx.screw_nodes),
        screw_elements=tuple(ctx.elements),
        roller_nodes=tuple(node for node, _ in rollers),
        roller_bodies=tuple(body for _, body in rollers),
        nut_node=None if nut is None else nut[0],
        nut_body=None if nut is None else nut[1],
        screw_side_contacts=tuple(parts.screw_side),
        nut_side_contacts=tuple(parts.nut_side),
        markers={k: tuple(v) for k, v in parts.markers.items()},
        sensors={"response": sensor},
        preload_loads=tuple(parts.loads),
        actuation_load=actuation_load,
        actuation=actuation,
        locked_coordinates=ctx.parts.locked_coordinates(mbs),
        off_node_contacts=parts.off_node,
        keep_alive=tuple(keep),
        _kinematics=ctx.parts.kinematics(mbs),
        _forces=forces,
        _expected_approach_m=approach,
        _expected_preload_n=np.zeros(0) if options.bare else contacts.preload_n,
        _expected_nut_preload_n=None if options.bare else contacts.nut_preload_n,
        _load_points=np.array(parts.load_points, dtype=int),
        _load_vectors=np.array(parts.load_vectors, dtype=float).reshape(-1, 3),
        _expected_displacement_m=expected_disp,
        _default_response=response,
        _state=state,
        _vectorized=springs.vectorized,
        _static_interference_m=static,
        reduced_screw=ctx.reduced,
        motor_node=None if drive_parts is None else drive_parts.motor_node,
        motor_constraint=None if drive_parts is None else drive_parts.motor_constraint,
        roller_bars=bars,
    )


def _response_map(
    mbs: Any, mesh: ScrewMesh, screw_nodes: Sequence[int], reduced: ReducedScrew | None, z_m: float
) -> _ResponseMap:
    """Displacement of the screw axis at ``z_m``: linear interpolation of the beam's
    node translations, or the reduced screw's point map ``N(z) T`` on its modal
    coordinates (exact for a point that had a static correction mode, else within
    the basis)."""
    if reduced is not None:
        start = int(mbs.GetNodeODE2Index(screw_nodes[0]))
        return _ResponseMap(start + np.arange(reduced.size), reduced.point_map(z_m), z_m)
    nodes, weights = _axis_reader(mesh, z_m)
    starts = np.array([mbs.GetNodeODE2Index(screw_nodes[int(j)]) for j in nodes], dtype=int)
    return _ResponseMap.of_nodes(starts, weights, z_m)


def _axis_reader(mesh: ScrewMesh, z_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the linear interpolation of the axis displacement at z."""
    node = mesh.node_at(z_m)
    if node is not None:
        return np.array([node]), np.array([1.0])
    element, xi = mesh.locate(z_m)
    e, x = int(element[0]), float(xi[0])
    return np.array([e, e + 1]), np.array([1.0 - x, x])


def _actuation_load(mbs: Any, marker: int, actuation: Actuation, state: _ModelState) -> tuple[int, Callable[..., Any]]:
    """``LoadForceVector`` with a Python user function ``force_n(t) direction``,
    zero unless ``state.actuation_on``."""
    eii = _eii()
    direction = [float(x) for x in actuation.direction]
    force = actuation.force_n

    def load(mbs: Any, t: float, load_vector: Any) -> list[float]:
        if not state.actuation_on:
            return [0.0, 0.0, 0.0]
        f = float(force(t))
        return [f * direction[0], f * direction[1], f * direction[2]]

    number = mbs.AddLoad(
        eii.LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=load)
    )
    return number, load
