"""Input and result types of the Exudyn models (the built model, preload, modes, time records)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..contacts import ContactSet
from ..mesh import ScrewMesh
from ..options import ModelOptions
from ..parameters import PRSADesign
from ..screw_reduction import ReducedScrew
from .contacts import _ContactForces, _VectorizedContacts
from .points import _Kinematics
from .roller_bars import RollerBarParts, bar_dof_map
from .system import ContactLaw, _exu


@dataclass(frozen=True)
class Actuation:
    """Time-dependent external force on the screw axis (or on the oscillator mass).

    Attributes
    ----------
    force_n : callable
        ``force_n(t)`` [N] at time t [s]; called from a Python load user function.
    z_m : float or None
        Axial position on the screw axis [m]; ``None`` = the default response
        point (the nut-side end of the engaged zone).  Must lie on a mesh node.
    direction : tuple of 3 floats
        Unit direction of the force (default axial, +z).
    """

    force_n: Callable[[float], float]
    z_m: float | None = None
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        if not callable(self.force_n):
            raise ValueError(f"Actuation.force_n must be callable force_n(t) -> N, got {self.force_n!r}")
        direction = np.asarray(self.direction, dtype=float)
        if direction.shape != (3,) or not abs(float(np.linalg.norm(direction)) - 1.0) < 1e-9:
            raise ValueError(f"Actuation.direction must be a unit 3-vector (norm 1 +- 1e-9), got {self.direction!r}")
        if self.z_m is not None and not math.isfinite(self.z_m):
            raise ValueError(f"Actuation.z_m must be finite, got {self.z_m!r}")

@dataclass(frozen=True)
class EnergyTerms:
    """Mechanical energy of a model state [J] (actuation work not included).

    ``kinetic = v^T M v / 2``; ``structural = q^T K_s q / 2`` with q from the
    reference state (beam, carriers, mounts, supports: everything but contacts
    and loads, linearised at the preloaded state, where all of it is unstressed;
    exact to O(q^3), the beam's strains are ~1e-6); ``contact`` the Hertz
    potential ``sum 0.4 k <delta>_+^2.5``; ``load = -sum F0 . u`` of the dead
    preload loads.  Hertz law only.
    """

    kinetic: float
    structural: float
    contact: float
    load: float

    @property
    def total(self) -> float:
        return self.kinetic + self.structural + self.contact + self.load


@dataclass(frozen=True, eq=False)
class _ResponseMap:
    """A point's displacement as a linear map of ODE2 coordinates: ``u = matrix @ q[index]``.

    Beam screw: the weighted translations of one or two nodes (linear
    interpolation on the axis); reduced screw: its point map on the modal
    coordinates; oscillator: the mass.
    """

    index: np.ndarray  # ODE2 indices
    matrix: np.ndarray  # (3, index.size)
    z_m: float | None

    @classmethod
    def of_nodes(cls, starts: np.ndarray, weights: np.ndarray, z_m: float | None) -> "_ResponseMap":
        """``u = sum w_j q[s_j : s_j + 3]``."""
        index = (np.asarray(starts, dtype=int)[:, None] + np.arange(3)[None, :]).ravel()
        matrix = np.hstack([w * np.eye(3) for w in np.asarray(weights, dtype=float)])
        return cls(index, matrix, z_m)

    def displacement(self, q: np.ndarray) -> np.ndarray:
        return self.matrix @ np.asarray(q)[self.index]


@dataclass
class _ModelState:
    """The mutable part of a model: the contacts' g0, the preload result, and
    whether the actuation acts (only inside :func:`simulate`; the static solver
    and the linearisation would otherwise evaluate it at their pseudo-times)."""

    interference_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    preload: "PreloadResult | None" = None
    #: the manufacturing-error gaps the model holds (:func:`mbs_models.exudyn.solve_error_gaps`), and the
    #: contacts loaded at that static state, the ones contact loss counts (None: every contact)
    error_gaps_m: np.ndarray | None = None
    loss_mask: np.ndarray | None = None
    actuation_on: bool = False
    energy_matrices: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True, eq=False)
class ExudynModel:
    """An assembled Exudyn model and the handles of its items.

    Keep this object alive while the system is used: it owns the
    ``SystemContainer``, the ``MainSystem`` and the user-function objects.

    Attributes
    ----------
    system_container, mbs : exudyn objects
    design, options : the modelled design and options (None for the oscillator)
    contact_law : {"hertz", "linear"}
    mesh : ScrewMesh or None
    contacts : ContactSet or None
        The contact springs in the order of ``screw_side_contacts``.
    screw_nodes, screw_elements : tuple of Exudyn indices
        Node and beam-object numbers in mesh order (the oscillator: its mass node;
        the reduced screw: its modal ``NodeGenericODE2`` and its ``ObjectGenericODE2``).
    roller_nodes, roller_bodies : tuple of Exudyn indices
    nut_node, nut_body : Exudyn index or None
    screw_side_contacts, nut_side_contacts : tuple of Exudyn indices
        Connector object numbers in ContactSet order (study form and oscillator:
        no nut side).  Linear law: all springs are one ``ObjectGenericODE2``,
        whose number is repeated.
    markers : dict of str to tuple
        ``screw_points`` (flank points, ContactSet order; -1 on the reduced
        screw, which has no point markers), ``roller_points`` (profile-arc
        centres, shared by both sides), ``nut_points``.
    sensors : dict of str to Exudyn index
        ``response``: displacement of the screw node nearest the response point
        (the reduced screw: its modal coordinates), stored internally during
        :func:`simulate`.
    preload_loads : tuple
        Dead preload loads (screw flank points, then rigid-nut points); linear
        law: the ``ObjectGenericODE2`` that holds them as a force vector.
    actuation_load : Exudyn index or None
        The load (beam screw) or the ``ObjectGenericODE2`` of the generalised
        actuation force ``T^T N(z)^T d F(t)`` (reduced screw).
    actuation : Actuation or None
    locked_coordinates : ndarray of int
        ODE2 indices fixed to ground by coordinate constraints (torsion, supports).
    off_node_contacts : int
        Screw-side contact points that lie inside an element.
    keep_alive : tuple
        User-function objects referenced by the system.
    reduced_screw : ReducedScrew or None
        The reduction of the screw (``ModelOptions.screw = "reduced"``).
    motor_node : Exudyn index or None
        The motor's rotor angle with ``ModelOptions.drive`` (docs/exudyn.md).
    """

    system_container: Any
    mbs: Any
    design: PRSADesign | None
    options: ModelOptions | None
    contact_law: ContactLaw
    mesh: ScrewMesh | None
    contacts: ContactSet | None
    screw_nodes: tuple[int, ...]
    screw_elements: tuple[int, ...]
    roller_nodes: tuple[int, ...]
    roller_bodies: tuple[int, ...]
    nut_node: int | None
    nut_body: int | None
    screw_side_contacts: tuple[int, ...]
    nut_side_contacts: tuple[int, ...]
    markers: dict[str, tuple[int, ...]]
    sensors: dict[str, int]
    preload_loads: tuple[int, ...]
    actuation_load: int | None
    actuation: Actuation | None
    locked_coordinates: np.ndarray
    off_node_contacts: int
    keep_alive: tuple[Any, ...]
    _kinematics: _Kinematics
    _forces: _ContactForces
    _expected_approach_m: np.ndarray
    _expected_preload_n: np.ndarray
    _load_points: np.ndarray
    _load_vectors: np.ndarray
    _expected_displacement_m: float
    _default_response: _ResponseMap
    _state: _ModelState
    _vectorized: _VectorizedContacts | None = None
    #: interference of every contact in the preloaded state (0 for a uniform single-flank
    #: preload; see :func:`mbs_models.exudyn.contacts._expected_static`)
    _static_interference_m: np.ndarray | None = None
    reduced_screw: ReducedScrew | None = None
    #: the motor's rotor angle (``ModelOptions.drive``): a ``NodeGenericODE2`` with one coordinate
    motor_node: int | None = None
    #: an inactive coordinate constraint on the rotor angle (a driven rotation activates it)
    motor_constraint: int | None = None
    #: the rollers' axial bars (``roller_axial = "elastic"``, :mod:`mbs_models.exudyn.roller_bars`)
    roller_bars: RollerBarParts | None = None
    #: the nut sides' preloads where they differ from the screw sides' (the three-body share)
    _expected_nut_preload_n: np.ndarray | None = None

    @property
    def is_preloaded(self) -> bool:
        return self._state.preload is not None

    @property
    def preload(self) -> "PreloadResult | None":
        """Result of :func:`solve_preload`, or None before it ran."""
        return self._state.preload

    @property
    def ode2_size(self) -> int:
        return int(self.mbs.systemData.ODE2Size())

    def contact_forces_n(self, configuration: str = "current") -> np.ndarray:
        """Normal force of every contact [N] (screw sides, then nut sides), from the
        ``"current"`` or ``"initial"`` state (exact kinematics of the markers)."""
        q, v = _state_vectors(self, configuration)
        return self._contact_forces(q, v)

    def _contact_forces(self, q: np.ndarray, v: np.ndarray | None) -> np.ndarray:
        """Contact forces from ODE2 coordinates and velocities, with the
        kinematics the solver uses (exact marker kinematics for connectors, the
        linear map of :class:`_VectorizedContacts` for the vectorized law)."""
        if self._vectorized is not None:
            return self._vectorized.system_forces_n(q, v)
        if v is None:
            v = np.zeros_like(q)
        return self._forces.forces_n(self._kinematics, q, v, self._state.interference_m)

    def screw_modal_index(self) -> np.ndarray:
        """ODE2 indices of the reduced screw's modal coordinates (empty for the beam)."""
        if self.reduced_screw is None:
            return np.zeros(0, dtype=int)
        start = int(self.mbs.GetNodeODE2Index(self.screw_nodes[0]))
        return start + np.arange(self.reduced_screw.size)

    def screw_displacements_m(self, q: np.ndarray) -> np.ndarray:
        """(nodes, 5): ``[ux, uy, uz, rx, ry]`` of the screw mesh nodes from the ODE2
        coordinates (the beam's node coordinates at small rotations, see
        :meth:`linear_dof_map`; the reduced screw's ``T eta``)."""
        if self.mesh is None:
            raise ValueError("screw_displacements_m applies to the screw model only")
        q = np.asarray(q, dtype=float)
        if self.reduced_screw is not None:
            return self.reduced_screw.node_displacements(q[self.screw_modal_index()])
        starts = np.array([self.mbs.GetNodeODE2Index(n) for n in self.screw_nodes], dtype=int)
        return np.stack([q[starts], q[starts + 1], q[starts + 2], q[starts + 3], -q[starts + 5]], axis=1)

    def linear_dof_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Map to the linear model's DOF: ``(exudyn_index, linear_index, sign)``.

        Screw node i: ``ux, uy, uz, rx, ry = q0, q1, q2, q3, -q5`` (Rxyz with the
        reference rotation ``[pi/2, 0, pi/2]``, at small rotations); rollers and
        nut (zero reference rotation): ``u, theta = q0..q5``.  In the linear
        model's DOF order (screw nodes, rollers, rigid nut).  Not for the reduced
        screw, whose node DOF are ``T eta`` (:meth:`screw_displacements_m`).
        """
        if self.reduced_screw is not None:
            raise ValueError("the reduced screw has no node coordinates; use screw_displacements_m")
        mbs = self.mbs
        ex, lin, sign = [], [], []
        for i, node in enumerate(self.screw_nodes):
            s = mbs.GetNodeODE2Index(node)
            for local, (offset, sg) in enumerate(((0, 1.0), (1, 1.0), (2, 1.0), (3, 1.0), (5, -1.0))):
                ex.append(s + offset)
                lin.append(5 * i + local)
                sign.append(sg)
        base = 5 * len(self.screw_nodes)
        bodies = list(self.roller_nodes) + ([self.nut_node] if self.nut_node is not None else [])
        for j, node in enumerate(bodies):
            s = mbs.GetNodeODE2Index(node)
            for k in range(6):
                ex.append(s + k)
                lin.append(base + 6 * j + k)
                sign.append(1.0)
        if self.options is not None and self.options.has_torsion and not self.options.bare:
            # the linear model's torsion block (one rotation about z per node: coordinate 4), then the motor
            base += 6 * len(bodies)
            for i, node in enumerate(self.screw_nodes):
                ex.append(mbs.GetNodeODE2Index(node) + 4)
                lin.append(base + i)
                sign.append(1.0)
            if self.motor_node is not None:
                ex.append(mbs.GetNodeODE2Index(self.motor_node))
                lin.append(base + len(self.screw_nodes))
                sign.append(1.0)
        if self.roller_bars is not None:  # the linear model's bar DOF come last
            bar_ex, bar_lin = bar_dof_map(mbs, self.roller_bars, max(lin) + 1)
            ex, lin, sign = ex + bar_ex, lin + bar_lin, sign + [1.0] * len(bar_ex)
        return np.array(ex), np.array(lin), np.array(sign)


@dataclass(frozen=True, eq=False)
class PreloadResult:
    """Static preloaded state and its checks (SI units).

    Attributes
    ----------
    displacement_m : float
        Static displacement along the preload: the mean axial displacement of the
        engaged screw nodes (oscillator: of the mass).
    expected_displacement_m : float
        From the contact laws: the series secant approach of one thread at its
        preload over sin(beta), ``(1.5 F0 / k_t,s + 1.5 F0 / k_t,n) / sin(beta)``
        (``delta = F / k_secant``, ``k_secant = k_t / 1.5``); linear springs:
        ``(F0 / k_t,s + F0 / k_t,n) / sin(beta)``.
    screw_side_forces_n, nut_side_forces_n : ndarray
        Contact forces at equilibrium (ContactSet order).
    expected_forces_n : ndarray
        ``ContactSet.preload_n``.
    lowest_eigenvalue_rad2_per_s2 : float
        Lowest eigenvalue omega^2 of the linearised, constraint-reduced system.
    negative_eigenvalues : int
        Eigenvalues below ``-(2 pi 1 Hz)^2``.
    newton_iterations : tuple of int
        Newton steps of the interference solve and of the final solve.
    solve_time_s : float
    """

    displacement_m: float
    expected_displacement_m: float
    screw_side_forces_n: np.ndarray
    nut_side_forces_n: np.ndarray
    expected_forces_n: np.ndarray
    lowest_eigenvalue_rad2_per_s2: float
    negative_eigenvalues: int
    newton_iterations: tuple[int, int]
    solve_time_s: float
    #: scale of the displacement error when none is expected (opposed flanks): the
    #: mean contact approach over sin(beta) [m]
    displacement_scale_m: float = math.nan
    #: the nut sides' preloads where they differ from ``expected_forces_n`` (the three-body
    #: share on axially elastic rollers); None: the same
    expected_nut_side_forces_n: np.ndarray | None = None

    @property
    def displacement_error(self) -> float:
        """Relative error of the static displacement (opposed flanks, which expect
        none: the displacement relative to ``displacement_scale_m``)."""
        if self.expected_displacement_m == 0.0:
            return self.displacement_m / self.displacement_scale_m
        return self.displacement_m / self.expected_displacement_m - 1.0

    @property
    def force_error(self) -> float:
        """Largest relative deviation of a contact force from its preload."""
        forces = np.concatenate([self.screw_side_forces_n, self.nut_side_forces_n])
        nut = self.expected_forces_n if self.expected_nut_side_forces_n is None else self.expected_nut_side_forces_n
        expected = np.concatenate([self.expected_forces_n, nut[: self.nut_side_forces_n.size]])
        return float(np.max(np.abs(forces / expected - 1.0)))

    def to_dict(self) -> dict[str, Any]:
        return {
            "displacement_um": 1e6 * self.displacement_m,
            "expected_displacement_um": 1e6 * self.expected_displacement_m,
            "displacement_error": self.displacement_error,
            "force_error": self.force_error,
            "lowest_eigenvalue_rad2_per_s2": self.lowest_eigenvalue_rad2_per_s2,
            "negative_eigenvalues": self.negative_eigenvalues,
            "newton_iterations": list(self.newton_iterations),
            "solve_time_s": self.solve_time_s,
        }


@dataclass(frozen=True, eq=False)
class ExudynModes:
    """Linearised modes at the preloaded state.

    Attributes
    ----------
    frequencies_hz : ndarray
    labels : list of str
        As :func:`mbs_models.linear.solve_modes` labels them (kinetic-energy
        groups; lateral modes by the sign changes of the deflection).
    shapes : ndarray, shape (ode2, N)
        Mass-normalised shapes on all ODE2 coordinates (0 on locked ones).
    rigid_body_modes : int
        Modes below the model's rigid-body limit
        (:func:`mbs_models.labels.rigid_body_limit_hz`) that were dropped (if requested).
    """

    frequencies_hz: np.ndarray
    labels: list[str]
    shapes: np.ndarray
    rigid_body_modes: int

    def to_dict(self) -> dict[str, Any]:
        return {"frequencies_hz": [float(f) for f in self.frequencies_hz], "labels": list(self.labels)}


@dataclass(frozen=True)
class StepSample:
    """What ``stop_on`` sees after each time step."""

    time_s: float
    displacement_m: np.ndarray
    min_contact_force_n: float
    actuation_n: float


@dataclass(frozen=True, eq=False)
class TimeResult:
    """Time-domain response (SI units), possibly stopped early.

    Attributes
    ----------
    time_s : ndarray, shape (K,)
        Output times, starting with the initial (preloaded) state at t = 0.
    actuation_n : ndarray, shape (K,)
        Actuation force (0 without actuation).
    displacement_m : ndarray, shape (K, 3)
        Displacement (x, y, z; z axial) of the response point from the
        preloaded static state (0 at t = 0).
    velocity_m_per_s : ndarray, shape (K, 3)
        Velocity of the response point.
    min_contact_force_n : ndarray, shape (K,)
        Smallest contact force over all contacts at the output step, or over
        all steps since the previous output if the contacts were checked after
        every step (``stop_on`` or ``check_contacts_every_step``); 0 = a contact
        opened.
    response_z_m : float or None
    completed : bool
    stopped_at_s : float
        Time of the last completed step.
    message : str
        One line: why the run stopped (or ``completed``).
    wall_time_s : float
    steps : int
        Completed time steps.
    interrupted : bool
        The run was stopped by an interrupt (SIGINT / KeyboardInterrupt, also
        when it arrived inside a user function, where Exudyn turns it into an
        error); callers that run several jobs stop there.
    """

    time_s: np.ndarray
    actuation_n: np.ndarray
    displacement_m: np.ndarray
    velocity_m_per_s: np.ndarray
    min_contact_force_n: np.ndarray
    response_z_m: float | None
    completed: bool
    stopped_at_s: float
    message: str
    wall_time_s: float
    steps: int
    interrupted: bool = False

    @property
    def ms_per_step(self) -> float:
        return 1e3 * self.wall_time_s / max(self.steps, 1)

    @property
    def contact_lost(self) -> bool:
        return bool(np.any(self.min_contact_force_n <= 0.0))

def _state_vectors(model: ExudynModel, configuration: str = "current") -> tuple[np.ndarray, np.ndarray]:
    exu = _exu()
    config = {"current": exu.ConfigurationType.Current, "initial": exu.ConfigurationType.Initial}[configuration]
    data = model.mbs.systemData
    q = np.asarray(data.GetODE2Coordinates(configuration=config), dtype=float)
    v = np.asarray(data.GetODE2Coordinates_t(configuration=config), dtype=float)
    return q, v
