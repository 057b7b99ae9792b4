"""Thread contacts in Exudyn: the Hertz and linear laws, connectors, the vectorized contacts object."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from contact_laws import ContactLawSet

from ..contacts import ContactSet, contact_law_set
from ..options import ModelOptions
from ..parameters import PRSADesign
from .kinematics import _End
from .points import _Kinematics
from .system import ContactLaw, UserFunctionKind, _eii, _exu


@dataclass(frozen=True, eq=False)
class _ContactForces:
    """Contact law data of all connectors, to evaluate forces from the state."""

    law: ContactLaw
    point_a: np.ndarray
    point_b: np.ndarray
    normals: np.ndarray
    coefficient: np.ndarray  # k [N/m^1.5] (hertz) or k_t [N/m] (linear)
    damping_n_s_per_m: np.ndarray
    hertz: ContactLawSet | None = None  # the Hertz law of every contact (hertz law only)

    def forces_n(self, kinematics: _Kinematics, q: np.ndarray, v: np.ndarray, interference_m: np.ndarray) -> np.ndarray:
        """Normal force of every contact [N] (hertz: >= 0; linear: bilateral)."""
        damped = bool(np.any(self.damping_n_s_per_m != 0.0))
        u, du = kinematics.displacements(q, v if damped else None)
        n = self.normals
        delta = self.approaches_m(u, interference_m)
        rate = np.einsum("ci,ci->c", n, du[self.point_a] - du[self.point_b]) if du is not None else None
        if self.law == "linear":
            return self.coefficient * delta + self.damping_n_s_per_m * (0.0 if rate is None else rate)
        assert self.hertz is not None
        return self.hertz.force_n(delta, rate)

    def approaches_m(self, u: np.ndarray, interference_m: np.ndarray) -> np.ndarray:
        """``delta = g0 + n . (u_a - u_b)`` of every contact from point displacements."""
        return interference_m + np.einsum("ci,ci->c", self.normals, u[self.point_a] - u[self.point_b])

def _hertz_user_function(kind: UserFunctionKind) -> Callable[..., Any]:
    """Spring-force UF of ``ObjectConnectorCartesianSpringDamper``.

    ``stiffness = [k, c, g0]``, ``damping = n`` (unit normal from marker 0 to
    marker 1), ``offset`` = reference ``p1 - p0``.  Exudyn passes
    ``u = p1 - p0 - offset`` and ``v = v1 - v0``; the approach is
    ``delta = g0 - n . u``; the returned vector acts on marker 0, its negative on
    marker 1 (checked by tests/mbs_models/test_exudyn_vectorized.py against the vectorized law).
    """
    if kind == "python":

        def force(mbs: Any, t: float, item: int, u: Any, v: Any, k: Any, n: Any, offset: Any) -> list[float]:
            delta = k[2] - (u[0] * n[0] + u[1] * n[1] + u[2] * n[2])
            if delta <= 0.0:
                return [0.0, 0.0, 0.0]
            f = k[0] * delta**1.5 - k[1] * (v[0] * n[0] + v[1] * n[1] + v[2] * n[2])
            if f < 0.0:
                f = 0.0
            return [-f * n[0], -f * n[1], -f * n[2]]

        return force

    esym = _exu().symbolic

    def force_symbolic(mbs: Any, t: Any, item: Any, u: Any, v: Any, k: Any, n: Any, offset: Any) -> list[Any]:
        zero = esym.Real(0.0)
        delta = k[2] - (u[0] * n[0] + u[1] * n[1] + u[2] * n[2])
        elastic_damped = k[0] * esym.pow(delta, 1.5) - k[1] * (v[0] * n[0] + v[1] * n[1] + v[2] * n[2])
        f = esym.IfThenElse(delta > zero, esym.max(elastic_damped, zero), zero)
        return [-f * n[0], -f * n[1], -f * n[2]]

    return force_symbolic


#: Exudyn Rxyz angle increments -> small global rotation vector at the reference rotation:

#: A gap map with at least this fraction of non-zeros is kept dense (numpy) for the
#: products of every call (the reduced screw's: ~40 %; the beam models': < 5 %).
DENSE_GAP_MAP_FILL = 0.2


class _VectorizedContacts:
    """All Hertz contacts of a model as one ``ObjectGenericODE2`` with a numpy force function.

    The approach of every contact is ``delta = g0 + G q`` with the sparse map
    ``G`` (contacts x object coordinates) of the linearised point kinematics
    (``u(p) = sum w (u_node + phi x arm)``, the linear model's and the linear
    law's), so the force function is three vector operations for all contacts:
    ``F = <k <delta>_+^1.5 + c G q'>_+`` (zero where ``delta <= 0``) and the
    generalised force ``f = f_preload - G^T F``; its Jacobian
    ``G^T diag(dF/ddelta) G`` (times ``f_ODE2``) ``+ G^T diag(c) G`` (times
    ``f_ODE2_t``, active contacts) is returned analytically.  ``f_preload`` is the
    dead preload's generalised force ``sum F0 (J^T n)``, as in the linear law.
    Linear kinematics drop terms of second order in the rotations (~1e-5 rad):
    a change of the approach by ~r theta^2 ~ 1e-12 m against approaches of
    ~1e-6 m; the geometric stiffness of the preload, which the exact model
    cancels with its dead loads at the same material points, is absent here on
    both sides.
    """

    def __init__(self, gap_map: Any, coefficient: np.ndarray, damping: np.ndarray, preload_force: np.ndarray,
                 system_index: np.ndarray, law: ContactLaw = "hertz", hertz: ContactLawSet | None = None) -> None:
        if law == "hertz" and hertz is None:
            raise ValueError("the vectorized Hertz contacts need their ContactLawSet")
        self.law = law
        self.hertz = hertz
        self.gap_map = gap_map.tocsr()
        self.gap_map_t = self.gap_map.T.tocsr()
        self.coefficient = np.asarray(coefficient, dtype=float)
        self.damping = np.asarray(damping, dtype=float)
        self.damped = bool(np.any(self.damping != 0.0))
        self.preload_force = np.asarray(preload_force, dtype=float)
        self.system_index = np.asarray(system_index, dtype=int)  # object coordinate -> ODE2 index
        self.interference_m = np.zeros(self.coefficient.size)
        self.active = True
        self.size = self.preload_force.size
        self._zeros = np.zeros(self.size)
        # the products with G in every call: a dense G (the reduced screw's rows are
        # dense) as numpy arrays, which skips scipy's per-call dispatch
        rows, cols = self.gap_map.shape
        dense = self.gap_map.nnz >= DENSE_GAP_MAP_FILL * rows * cols
        self._g = self.gap_map.toarray() if dense else self.gap_map
        self._g_t = np.ascontiguousarray(self._g.T) if dense else self.gap_map_t
        # the default law (viscous, no series compliance) in a few vector operations,
        # equal to ContactLawSet.force_n (tested)
        self._viscous_hertz = (
            law == "hertz" and hertz is not None and hertz.series_stiffness_n_per_m is None
            and hertz.damping_model == "viscous"
        )
        self._k = None if hertz is None else hertz.stiffness_coefficient_n_per_m1p5
        self._c = None if hertz is None else hertz.damping_n_s_per_m
        #: a time-dependent generalised load evaluated in the same call (the reduced
        #: screw's actuation, :meth:`add_load`): (object coordinates, load object)
        self.load: tuple[np.ndarray, Any] | None = None
        #: a time-dependent interference ``g0(t)`` set at every force and Jacobian call
        #: (a driven rotation's travelling errors, :mod:`mbs_models.exudyn.travelling_errors`);
        #: None: the constant :attr:`interference_m`
        self.interference_function: Callable[[float], np.ndarray] | None = None
        #: the coordinates and forces of the last force-function call (:meth:`cached_forces_n`)
        self._last_q = np.full(self.size, np.nan)
        self._last_forces: np.ndarray | None = None

    def add_load(self, index: np.ndarray, load: Any) -> None:
        """Add ``load.force_function(mbs, t, item, q, q_t)`` (on the coordinates
        ``index`` of this object) to the force function: one Python call per residual
        evaluation for contacts and load together."""
        self.load = (np.asarray(index, dtype=int), load)

    def approaches_m(self, q: np.ndarray) -> np.ndarray:
        return self.interference_m + self._g @ q

    def forces_n(self, q: np.ndarray, v: np.ndarray | None) -> np.ndarray:
        """Normal force of every contact [N] from object coordinates and velocities
        (linear law: bilateral ``k_t delta + c d(delta)/dt``)."""
        delta = self.approaches_m(q)
        rate = self._g @ v if (self.damped and v is not None) else None
        if self.law == "linear":
            return self.coefficient * delta + self.damping * (0.0 if rate is None else rate)
        if self._viscous_hertz:  # <k <delta>_+^1.5 + c delta'>_+, zero where delta <= 0
            closed = np.maximum(delta, 0.0)
            force = self._k * closed * np.sqrt(closed)
            if rate is not None:
                force += self._c * rate
                force *= delta > 0.0
                np.maximum(force, 0.0, out=force)
            return force
        assert self.hertz is not None
        return self.hertz.force_n(delta, rate)

    def cached_forces_n(self, q: np.ndarray) -> np.ndarray | None:
        """The forces of the last force-function call if it was at the system
        coordinates ``q`` (bit for bit), else None.

        After a time step the solver's last residual evaluation is at the accepted
        state (Newton checks the residual after its last update), so the post-step
        contact check reads the forces from there instead of evaluating them again
        (tested against the recomputed forces, also with contact loss and step
        reductions)."""
        if self._last_forces is None or not self.active:
            return None
        if not np.array_equal(np.asarray(q)[self.system_index], self._last_q):
            return None
        return self._last_forces

    def system_forces_n(self, q: np.ndarray, v: np.ndarray | None) -> np.ndarray:
        """The same from the system's ODE2 coordinates and velocities."""
        index = self.system_index
        return self.forces_n(q[index], None if v is None else v[index])

    def force_function(self, mbs: Any, t: float, item: int, q: Any, q_t: Any) -> np.ndarray:
        if not self.active:
            return self._zeros
        if self.interference_function is not None:
            self.interference_m = self.interference_function(float(t))
        q = np.asarray(q)
        force = self.forces_n(q, np.asarray(q_t) if self.damped else None)
        self._last_q[:] = q
        self._last_forces = force
        out = self.preload_force - self._g_t @ force
        if self.load is not None:
            index, load = self.load
            out[index] += load.force_function(mbs, t, item, q, q_t)
        return out

    def jacobian_matrix(self, q: np.ndarray, v: np.ndarray, f_ode2: float, f_ode2_t: float) -> Any:
        """``-(f_ODE2 df/dq + f_ODE2_t df/dq')`` of the force function (scipy CSR,
        no stored zeros): ``G^T diag(w) G`` with ``w = f_ODE2 dF/d delta +
        f_ODE2_t dF/d delta'`` of the contact law (zero on open contacts)."""
        import scipy.sparse

        weight = np.zeros(self.coefficient.size)
        if self.active:
            assert self.hertz is not None
            rate = self.gap_map @ v if self.damped else None
            _, d_delta, d_rate = self.hertz.evaluate(self.approaches_m(q), rate)
            weight = f_ode2 * d_delta + f_ode2_t * d_rate
        matrix = (self.gap_map_t @ scipy.sparse.diags(weight) @ self.gap_map).tocsr()
        matrix.eliminate_zeros()  # sparse triplets must not hold zeros
        return matrix

    def jacobian_function(self, mbs: Any, t: float, item: int, q: Any, q_t: Any, f_ode2: float, f_ode2_t: float) -> Any:
        out = _exu().MatrixContainer()
        if self.interference_function is not None:
            self.interference_m = self.interference_function(float(t))
        matrix = self.jacobian_matrix(np.asarray(q), np.asarray(q_t), f_ode2, f_ode2_t)
        out.SetWithSparseMatrix(matrix, useDenseMatrix=False)
        return out


class _Springs:
    """Adds the contact springs and the preload loads of one contact law.

    Hertz: ``ObjectConnectorCartesianSpringDamper`` with one shared user function
    and ``LoadForceVector`` on the contact markers; with
    ``kind="vectorized"`` all contacts and the preload are one
    ``ObjectGenericODE2`` with a numpy force function (:class:`_VectorizedContacts`).
    Linear: one ``ObjectGenericODE2`` holding ``sum k g g^T``, ``sum c g g^T`` and the
    preload's generalised force ``sum F0 (J^T n)`` on the node coordinates
    (built-in, no user function; exact linear kinematics, like the linear model).
    """

    def __init__(self, mbs: Any, law: ContactLaw, kind: UserFunctionKind, hertz: ContactLawSet | None = None) -> None:
        self.mbs, self.law = mbs, law
        self.hertz = hertz  # the vectorized Hertz contacts' law (in the order of add())
        self.user_function: Any = None
        self.linear_terms: list[tuple[list[tuple[int, np.ndarray]], float, float]] = []
        self.linear_loads: list[tuple[int, np.ndarray]] = []
        self.generic: int | None = None
        self.vectorized: _VectorizedContacts | None = None
        #: the linear kinematics (one generic object) serve the linear law and the vectorized Hertz law
        self.assembled = law == "linear" or kind == "vectorized"
        #: nodes with 3 coordinates (NodePoint); all others have 6 ...
        self.point_nodes: set[int] = set()
        #: ... except generic nodes with their own count (the reduced screw's modal node)
        self.generic_sizes: dict[int, int] = {}
        if law == "hertz" and kind != "vectorized":
            function = _hertz_user_function(kind)
            if kind == "symbolic":
                from exudyn.advancedUtilities import CreateSymbolicUserFunction

                function = CreateSymbolicUserFunction(
                    mbs, function, "springForceUserFunction", itemTypeName="ObjectConnectorCartesianSpringDamper"
                )
            self.user_function = function

    def add(self, a: _End, b: _End, normal: np.ndarray, coefficient: float, damping: float) -> int:
        """Spring with approach ``delta = g0 + n . (u_a - u_b)`` (g0 = 0 at first).

        Returns the connector number (linear law and vectorized Hertz law: -1
        until :meth:`finish`).
        """
        if self.assembled:
            terms = a.coefficients(normal) + [(node, -c) for node, c in b.coefficients(normal)]
            self.linear_terms.append((terms, float(coefficient), float(damping)))
            return -1
        eii = _eii()
        return self.mbs.AddObject(
            eii.ObjectConnectorCartesianSpringDamper(
                markerNumbers=[a.marker, b.marker],
                stiffness=[float(coefficient), float(damping), 0.0],
                damping=[float(x) for x in normal],
                offset=[float(x) for x in b.reference_m - a.reference_m],
                springForceUserFunction=self.user_function,
                visualization=eii.VObjectConnectorCartesianSpringDamper(show=False),
            )
        )

    def load(self, end: _End, force_n: np.ndarray) -> int:
        """Dead load at a contact point (generic-object laws: generalised force; returns -1)."""
        if self.assembled:
            magnitude = float(np.linalg.norm(force_n))
            if magnitude > 0.0:
                direction = force_n / magnitude
                self.linear_loads += [(node, magnitude * c) for node, c in end.coefficients(direction)]
            return -1
        eii = _eii()
        return self.mbs.AddLoad(eii.LoadForceVector(markerNumber=end.marker, loadVector=[float(x) for x in force_n]))

    def finish(self) -> int | None:
        """Create the ``ObjectGenericODE2`` of the linear law or of the vectorized
        Hertz law (None for the per-connector Hertz law)."""
        if not self.assembled or not self.linear_terms:
            return None
        import scipy.sparse

        exu, eii = _exu(), _eii()
        nodes = {node for terms, _, _ in self.linear_terms for node, _ in terms}
        nodes = sorted(nodes | {node for node, _ in self.linear_loads})
        sizes = [self.generic_sizes.get(node, 3 if node in self.point_nodes else 6) for node in nodes]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
        local = {node: (int(start), size) for node, start, size in zip(nodes, starts, sizes)}
        size = int(sum(sizes))
        force = np.zeros(size)
        for node, coefficients in self.linear_loads:
            start, width = local[node]
            force[start : start + width] += coefficients[:width]

        def container(matrix: Any) -> Any:
            out = exu.MatrixContainer()
            out.SetWithSparseMatrix(matrix, useDenseMatrix=False)
            return out

        # rows of the gap map G: one per spring, in the order of add()
        g_rows, g_cols, g_values = [], [], []
        for row, (terms, _, _) in enumerate(self.linear_terms):
            for node, coefficients in terms:
                start, width = local[node]
                g_rows.append(np.full(width, row))
                g_cols.append(start + np.arange(width))
                g_values.append(coefficients[:width])
        count = len(self.linear_terms)
        gap_map = scipy.sparse.csr_matrix(
            (np.concatenate(g_values), (np.concatenate(g_rows), np.concatenate(g_cols))), shape=(count, size)
        )
        k = np.array([term[1] for term in self.linear_terms])
        c = np.array([term[2] for term in self.linear_terms])
        self.nodes = nodes
        self.node_sizes = sizes
        empty = container(scipy.sparse.csr_matrix((size, size)))
        if self.law == "linear":
            stiffness = (gap_map.T @ scipy.sparse.diags(k) @ gap_map).tocsr()
            damping = (gap_map.T @ scipy.sparse.diags(c) @ gap_map).tocsr()
            stiffness.eliminate_zeros()
            damping.eliminate_zeros()
            self.generic = self.mbs.AddObject(
                eii.ObjectGenericODE2(
                    nodeNumbers=nodes,
                    massMatrix=empty,
                    stiffnessMatrix=container(stiffness),
                    dampingMatrix=container(damping),
                    forceVector=force,
                    visualization=eii.VObjectGenericODE2(show=False),
                )
            )
            # the same linear map evaluates the contact forces after a step (no user function)
            self.vectorized = _VectorizedContacts(gap_map, k, c, force, np.zeros(size, dtype=int), law="linear")
            return self.generic
        vectorized = _VectorizedContacts(gap_map, k, c, force, np.zeros(size, dtype=int), hertz=self.hertz)
        self.vectorized = vectorized
        self.user_function = vectorized  # kept alive by the model
        self.generic = self.mbs.AddObject(
            eii.ObjectGenericODE2(
                nodeNumbers=nodes,
                massMatrix=empty,
                forceUserFunction=vectorized.force_function,
                jacobianUserFunction=vectorized.jacobian_function,
                visualization=eii.VObjectGenericODE2(show=False),
            )
        )
        return self.generic

    def local_index(self, node: int) -> np.ndarray:
        """Coordinates of ``node`` in the generic object's coordinate vector (after :meth:`finish`)."""
        position = self.nodes.index(int(node))
        start = int(sum(self.node_sizes[:position]))
        return start + np.arange(self.node_sizes[position])

    def bind(self, mbs: Any) -> None:
        """After ``Assemble``: map the generic object's coordinates to ODE2 indices."""
        if self.vectorized is None:
            return
        index = [mbs.GetNodeODE2Index(node) + np.arange(size) for node, size in zip(self.nodes, self.node_sizes)]
        self.vectorized.system_index = np.concatenate(index).astype(int)

def _expected_static(
    contacts: ContactSet, design: PRSADesign, options: ModelOptions, law: ContactLaw
) -> tuple[np.ndarray, np.ndarray, float]:
    """(expected approach of every contact at the preload [m], static interference
    [m], expected axial screw displacement [m]).

    The approach at the preload is the law's: ``1.5 F0 / k_t`` (Hertz, compliance
    inside), ``1.5 F0 / k_H + F0 / k_L`` (Hertz in series with a linear spring),
    ``F0 / k_t`` (linear law).  The static interference ``g_c`` is the part of each
    contact's approach that the rigid-body preload state does not produce: a
    single flank reaches it by a rigid axial translation of the screw (and the
    rollers), which gives every contact of a side the same approach, the mean
    ``a_mean``; so ``g_c = a_c - a_mean`` (0 for a uniform share).  Opposed flanks
    preload each other without any displacement: ``g_c = a_c`` and the expected
    displacement is 0; so is ``ModelOptions.preload_state = "assembled"`` (and torsion, and
    sides with different preloads: the three-body share on axially elastic rollers,
    :mod:`mbs_models.exudyn.roller_bars`).
    """
    f0 = contacts.preload_n
    if law == "hertz":
        screw, nut, series = (
            contacts.screw_preload_deflection_m,
            contacts.nut_preload_deflection_m,
            contacts.series_preload_deflection_m,
        )
    else:
        screw, nut = f0 / contacts.screw_tangent_n_per_m, f0 / contacts.nut_tangent_n_per_m
        series = f0 / contacts.series_tangent_n_per_m
    sides = [series] if options.form == "study" else [screw, nut]
    approach = np.concatenate(sides)
    if (contacts.opposed_flanks or options.has_torsion or options.preload_state == "assembled"
            or contacts.nut_preload_n is not None):
        # with torsion the screw's rigid helical motion (turn and advance through the
        # lead) is free: the rigid-body preload state would be a twist of ~0.05 rad
        # (the approach over h_s), beyond the small rotations of the beam's gap map;
        # the whole approach as interference puts the preloaded state at q = 0 with
        # the same contact forces and tangent stiffness (docs/exudyn.md); preload_state =
        # "assembled" asks for that state (the supports unloaded, as the linear model's); sides with
        # different preloads (the three-body share on elastic rollers) hold their share only there
        # (mbs_models.exudyn.roller_bars)
        return approach, approach.copy(), 0.0
    if law == "hertz":
        # exactly 0 for a uniform share (no round-off interference)
        static = np.concatenate([side - np.mean(side) if np.ptp(side) > 1e-12 * np.mean(side) else 0.0 * side for side in sides])
    else:
        static = np.zeros(approach.size)  # the linear law's dead loads need no interference
    per_contact = series if options.form == "study" else screw + nut
    return approach, static, float(np.mean(per_contact)) / math.sin(design.contact_angle_rad)


@dataclass
class _ContactParts:
    """Contact items collected while building."""

    screw_side: list[int] = field(default_factory=list)
    nut_side: list[int] = field(default_factory=list)
    markers: dict[str, list[int]] = field(
        default_factory=lambda: {"screw_points": [], "roller_points": [], "nut_points": []}
    )
    loads: list[int] = field(default_factory=list)
    point_a: list[int] = field(default_factory=list)
    point_b: list[int] = field(default_factory=list)
    coefficient: list[float] = field(default_factory=list)
    damping: list[float] = field(default_factory=list)
    normals: list[np.ndarray] = field(default_factory=list)
    load_points: list[int] = field(default_factory=list)
    load_vectors: list[np.ndarray] = field(default_factory=list)
    off_node: int = 0

    def add(self, springs: _Springs, a: _End, b: _End, n: np.ndarray, k: float, c: float) -> int:
        self.point_a.append(a.point)
        self.point_b.append(b.point)
        self.coefficient.append(float(k))
        self.damping.append(float(c))
        self.normals.append(np.asarray(n, dtype=float))
        return springs.add(a, b, n, k, c)

    def load(self, springs: _Springs, end: _End, force_n: np.ndarray) -> int:
        self.load_points.append(end.point)
        self.load_vectors.append(np.asarray(force_n, dtype=float))
        return springs.load(end, force_n)

def _contact_coefficients(
    contacts: ContactSet, options: ModelOptions, law: ContactLaw
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(k screw side, c screw side, k nut side, c nut side); study form: series springs
    (nut side zero).  Hertz: the coefficients of :func:`mbs_models.contacts.contact_law_set`;
    linear: the tangent stiffnesses."""
    hertz_law = contact_law_set(contacts, options)
    n = contacts.count
    c = hertz_law.damping_n_s_per_m
    if law == "hertz":
        k = hertz_law.stiffness_coefficient_n_per_m1p5
    elif options.form == "study":
        k = contacts.series_tangent_n_per_m
    else:
        k = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
    if options.form == "study":
        return k, c, np.zeros(n), np.zeros(n)
    return k[:n], c[:n], k[n:], c[n:]
