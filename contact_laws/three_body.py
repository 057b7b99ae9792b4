"""Three-body elastic load distribution: screw, rollers and nut as axial bars.

The two-bar model (:mod:`contact_laws.load_distribution`) joins screw and nut by
one series spring per thread position: each roller thread is a massless link
that hands its screw-side load straight across to the nut at the same thread.
Here every roller is an axial bar as well, so a roller can take load from the
screw at one thread and give it to the nut at another.

Bodies and nodes
----------------
Thread positions ``j = 0 .. m-1`` from the loaded end, one pitch ``P`` apart.
Every body has a node at every engaged thread:

* screw ``u_s[j]``, axial rigidity ``EA_s`` (segment stiffness ``k_S = EA_s / P``);
* roller ``i = 0 .. n-1``: ``u_r[i, j]``, ``EA_r`` (``k_R = EA_r / P``), free at both
  ends (the carrier does not hold the rollers axially);
* nut ``u_n[j]``, ``EA_n`` (``k_N = EA_n / P``).

``u`` is positive in the direction in which the external load F pushes the
screw relative to the nut (it closes the loaded flank).  ``EA = inf`` makes a
body rigid (one degree of freedom); ``EA_r = 0`` removes the roller's axial
load path (every roller node is then an independent link, the two-bar limit).

Contacts (each a unilateral normal-force law along the flank normal)
-------------------------------------------------------------------
At every thread of every roller, per flank ``f`` (``f = 0`` the loaded flank;
``f = 1`` the opposed flank, only with opposed-flank preload), with
``s = sin(beta)`` and the flank sign ``sigma_0 = +1``, ``sigma_1 = -1``:

* screw side: ``delta^s_{f i j} = sigma_f s (u_s[j] - u_r[i, j]) + e_s - g^s_{f i j}``
* nut side:   ``delta^n_{f i j} = sigma_f s (u_r[i, j] - u_n[j]) + e_n - g^n_{f i j}``

with the per-contact initial gap ``g`` (> 0 clearance, < 0 interference,
default 0) and the preload interference ``e`` (0 for a single flank; for opposed
flanks the approach at which one flank carries the preload ``Q0``).  The
normal load is ``Q = Q_c(delta)`` for ``delta > 0`` and 0 otherwise, with

* ``Q_c = Q_H`` the given law (e.g. Hertz ``k <delta>_+^1.5``), or
* with a linear tooth/ring spring ``k_L`` in series, solved exactly:
  ``Q_c(delta) = Q_H(d) = k_L (delta - d)`` with the Hertz part ``d`` in
  ``[0, delta]`` (both springs carry the same force), tangent
  ``dQ_c/d delta = (1/Q_H'(d) + 1/k_L)^-1``.

The axial load a screw-side contact puts on the roller is ``sigma_f s Q``; the
screw gets its reaction.  Likewise the roller pushes the nut with
``sigma_f s Q^n``.  The net axial thread loads of roller i at thread j are
``S_ij = s (Q^s_{0ij} - Q^s_{1ij})`` and ``N_ij = s (Q^n_{0ij} - Q^n_{1ij})``.

Equations (displacement method; ``T`` the bar segment forces)
-------------------------------------------------------------
* screw node j:  ``F delta_{j0} - sum_i S_ij + T^s_{j-1} - T^s_j = 0``
* roller node:   ``S_ij - N_ij + T^r_{i,j-1} - T^r_{ij} = 0``
* nut node j:    ``sum_i N_ij + T^n_{j-1} - T^n_j + R delta_{jh} = 0``
* bar segments:  ``T_j = (EA / P) (u[j] - u[j+1])`` (``T_{-1} = T_{m-1} = 0``)

with the nut held at node ``h``: ``u_n[h] = 0`` and reaction ``R = -F``.
``h = 0`` for ``"same-side"`` (the load leaves the nut at the end where it
enters the screw) and ``h = m-1`` for ``"opposite-side"``; exactly the boundary
conditions of :func:`contact_laws.load_distribution.thread_load_distribution`.
Compatibility is built in: every approach is computed from the node
displacements.  The equations are the gradient ``R(u) = dPi/du`` of the
potential energy ``Pi = sum_bars k (du)^2 / 2 + sum_contacts int_0^delta Q - F u_s[0]``,
which is convex for non-decreasing laws.

Nut held at a face (``nut_face_distance_m = L > 0``)
---------------------------------------------------
The nut's node ``h`` is then free and joined to the held face (``u = 0``) by a nut segment
``EA_n / L``, which carries the whole load: the thread loads are those of ``L = 0`` and the
end-to-end compliance grows by exactly ``L / EA_n``.  For a uniform nut whose nut-side
contacts sit a distance ``Delta`` along the nut from their threads (all alike, one pitch
apart), this is the same bar with ``L`` the distance from the held end's contacts to the face.

Rocking (``roller_rocking = "free"``)
-------------------------------------
Each roller also has its rigid rotation ``theta_i`` in its axial plane (about its tangential
axis), held only by its threads.  With both contacts of a roller thread on one line of
action through the roller axis (the project's contact kinematics, :mod:`mbs_models.contacts`)
the rotation moves both along their common normal by ``theta (r_r sin b + a_j cos b)``,
``a_j`` the thread's axial position from the roller centre: the same on the screw and the
nut side, so the roller carries no couple.  The constant part is a translation the roller
already has; what remains, in axial measure, is ``w_j theta`` with
``w_j = (j - (m - 1) / 2) P / tan(b)``:

* screw side: ``delta^s = sigma_f s (u_s[j] - u_r[i, j] - sigma_f w_j theta_i) + e_s - g^s``
* nut side:   ``delta^n = sigma_f s (u_r[i, j] + sigma_f w_j theta_i - u_n[j]) + e_n - g^n``
  (the rocking's radial part ``a_j cos(b) theta`` closes both flanks alike);
* rocking equation: ``sum_j w_j s sum_f (Q^n_fij - Q^s_fij) = 0``; for a single flank
  ``sum_j w_j (N_ij - S_ij) = 0``, the first moment of the roller's net thread loads about
  its centre vanishes.

The rocking unknowns are numbered last; the banded solve eliminates them by their Schur
complement (a border of one column per roller).  ``"held"`` (default) has no rocking.

Solution
--------
Newton's method on ``R(u) = 0`` with the sparse tangent stiffness ``K_t = dR/du``,
numbered thread by thread (screw, rollers, nut of thread j) so that it is banded
with the half-bandwidth ``n + 2`` and solved by banded Cholesky (LAPACK pbsv; a
rigid body, numbered last, or a singular K_t falls back to sparse LU).  Unilateral contacts are
handled by the plain (semismooth) Newton method on the clipped law, i.e. an
active set that is updated every iteration: an open contact contributes
neither force nor tangent, a contact that closes again contributes both.  The
Hertz law is C^1 at ``delta = 0`` (``Q' = 1.5 k delta^0.5 -> 0``), the linear and
series laws are piecewise smooth.  Globalisation: the Newton direction ``p`` is
a descent direction of the convex ``Pi``; the step length ``alpha`` is accepted
when the directional derivative ``R(u + alpha p) . p`` is at most half its
initial magnitude (otherwise a regula-falsi line search on that monotone
function finds the minimum of ``Pi`` along ``p``), so ``Pi`` decreases every
iteration.  Start: a rigid translation of the bodies that shares F as a rigid
assembly would.  Converged when every nodal force residual is below
``tolerance * max(F, n m s Q0)``, or, at very small loads, when the Newton update
reaches the round-off of the displacements (64 eps): the bar forces
``k (u_j - u_j+1)`` are then differences of much larger numbers
(:attr:`ThreeBodyLoadDistribution.residual_n` reports what was reached).

Equal rollers (no gaps, or gaps equal on every roller) are lumped: one roller
whose contacts and bar are ``n`` times stronger; the per-roller results are the
lumped ones over n.  The per-roller model gives the same answer.

The end-to-end axial stiffness ``dF/du`` (screw at thread 0 against the nut's
held face) is ``1 / x_s0`` with ``K_t x = e_s0`` at the solution: the tangent of the
whole chain (bars, thread contacts, series springs), no finite differences.

Why this module is long: one solver, with its equations, unknowns and boundary
conditions written out above and the Newton iteration, line search and end-to-end tangent
kept together in one function that shares the banded system's numbering.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph
import scipy.sparse.linalg

from .laws import series_hertz_approach_m
from .load_distribution import LOADINGS, ElasticLaw, HertzThreadLaw, Loading

#: How a roller's rigid rotation in its axial plane is treated (module docstring, "Rocking").
ROLLER_ROCKINGS = ("held", "free")
RollerRocking = Literal["held", "free"]

__all__ = [
    "ROLLER_ROCKINGS",
    "SeriesSpringLaw",
    "ThreeBodyLoadDistribution",
    "three_body_load_distribution",
]


# --------------------------------------------------------------------------------------
# contact law in series with a linear spring
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SeriesSpringLaw:
    """A normal-force law in series with a linear spring, solved exactly.

    For the total approach ``delta`` the law's own approach ``d`` solves
    ``Q_H(d) = k_L (delta - d)`` on ``[0, delta]``; the force is ``Q_H(d)`` and the
    tangent ``(1 / Q_H'(d) + 1 / k_L)^-1``.  For a :class:`HertzThreadLaw` the
    project's :func:`contact_laws.laws.series_hertz_approach_m` solves it (the
    same as :class:`contact_laws.ContactLawSet`); for any other monotone law a
    bracketed Newton iteration does.  ``delta <= 0`` gives zero force and tangent.

    Attributes
    ----------
    law : ElasticLaw
        ``elastic(delta) -> (Q, dQ/d delta)``, elementwise, non-decreasing, Q(0) = 0.
    series_stiffness_n_per_m : float or ndarray
        k_L > 0 [N/m] (``inf``: no spring), broadcasting against the approaches.
    """

    law: ElasticLaw
    series_stiffness_n_per_m: float | np.ndarray

    def law_approach_m(self, approach_m: np.ndarray) -> np.ndarray:
        """The approach ``d`` of the law itself (Hertz part) [m]."""
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        k_l = np.broadcast_to(np.asarray(self.series_stiffness_n_per_m, dtype=float), delta.shape)
        stiff = ~np.isfinite(k_l)
        if isinstance(self.law, HertzThreadLaw):
            k = self.law.coefficient_n_per_m1p5
            d = series_hertz_approach_m(delta, np.full(delta.shape, k), np.where(stiff, 1.0, k_l))
            return np.where(stiff, delta, d)
        return _series_root(self.law, delta, k_l, stiff)

    def elastic(self, approach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        d = self.law_approach_m(delta)
        q, dq = self.law.elastic(d)
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        k_l = np.broadcast_to(np.asarray(self.series_stiffness_n_per_m, dtype=float), delta.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            tangent = np.where(dq > 0.0, dq * k_l / (dq + k_l), 0.0)
        tangent = np.where(np.isfinite(k_l), tangent, dq)
        return q, tangent


def _series_root(law: ElasticLaw, delta: np.ndarray, k_l: np.ndarray, stiff: np.ndarray) -> np.ndarray:
    """``g(d) = Q(d) + k_L (d - delta) = 0`` on ``[0, delta]``, safeguarded Newton (vectorised)."""
    lo = np.zeros_like(delta)
    hi = delta.copy()
    d = delta.copy()  # g(delta) = Q(delta) >= 0: start at the upper bracket end
    kl = np.where(stiff, 1.0, k_l)
    for _ in range(200):
        q, dq = law.elastic(d)
        g = np.asarray(q, dtype=float) + kl * (d - delta)
        hi = np.where(g >= 0.0, d, hi)
        lo = np.where(g <= 0.0, d, lo)
        new = d - g / (np.asarray(dq, dtype=float) + kl)
        outside = ~((new > lo) & (new < hi))
        new = np.where(outside, 0.5 * (lo + hi), new)
        done = np.abs(new - d) <= 1e-15 * np.maximum(delta, 1e-300)
        d = new
        if np.all(done | stiff):
            break
    return np.where(stiff, delta, d)


def _inverse_law_m(law: ElasticLaw, load_n: float) -> float:
    """The approach at which one contact carries ``load_n`` (monotone law, bisection+Newton)."""
    if load_n <= 0.0:
        return 0.0
    if isinstance(law, HertzThreadLaw):
        return float((load_n / law.coefficient_n_per_m1p5) ** (2.0 / 3.0))
    return _monotone_root(lambda x: tuple(float(np.asarray(v).ravel()[0]) for v in law.elastic(np.array([x]))), load_n, 1e-9)


def _monotone_root(fun: Any, target: float, scale: float) -> float:
    """x with ``fun(x)[0] = target`` for a continuous non-decreasing ``fun`` -> (value, slope)."""
    lo, hi = -scale, scale
    for _ in range(200):
        if fun(hi)[0] >= target:
            break
        lo, hi = hi, 2.0 * hi if hi > 0 else scale
    else:
        raise ValueError("contact law: the requested force is never reached")
    for _ in range(200):
        if fun(lo)[0] <= target:
            break
        hi, lo = lo, 2.0 * lo
    else:
        raise ValueError("contact law: cannot bracket the requested force")
    x = hi
    for _ in range(300):
        value, slope = fun(x)
        if value >= target:
            hi = x
        if value <= target:
            lo = x
        new = x - (value - target) / slope if slope > 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - x) <= 1e-15 * max(abs(x), 1e-300) or hi - lo <= 1e-15 * max(abs(hi), abs(lo)):
            return new
        x = new
    return x


# --------------------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ThreeBodyLoadDistribution:
    """Solved three-body load distribution (SI units; module docstring for the equations).

    Index order: ``(flank, roller, thread)``; thread 0 is the loaded end.  Axial
    loads are positive in the direction of F on the roller (screw side) and on
    the nut (nut side).

    Attributes
    ----------
    axial_load_n : float
        External axial load F [N].
    loading : {"same-side", "opposite-side"}
    arrangement : {"single-flank", "opposed-flanks"}
    screw_side_roller_loads_n, nut_side_roller_loads_n : ndarray, shape (n, m)
        Net axial load ``S_ij`` (screw on roller i at thread j) and ``N_ij``
        (roller i on the nut) [N], both flanks together.
    screw_side_normal_loads_n, nut_side_normal_loads_n : ndarray, shape (flanks, n, m)
        Normal load of every contact [N].
    screw_side_approach_m, nut_side_approach_m : ndarray, shape (flanks, n, m)
        Normal approach ``delta`` of every contact (Hertz part plus series
        spring, minus gap, plus preload interference) [m]; ``<= 0``: open.
    screw_displacement_m, nut_displacement_m : ndarray, shape (m,)
    roller_displacement_m : ndarray, shape (n, m)
        Axial node displacements [m]; ``nut_displacement_m[held] = 0``.
    screw_forces_n, nut_forces_n : ndarray, shape (m - 1,)
    roller_forces_n : ndarray, shape (n, m - 1)
        Segment forces ``T_j`` between nodes j and j+1, from nodal equilibrium
        (equal to ``EA/P (u[j] - u[j+1])`` of elastic bars) [N].
    axial_stiffness_n_per_m : float
        End-to-end tangent ``dF/du`` (screw node 0 against the nut's held face)
        from the solved tangent system [N/m].
    held_nut_node : int
        0 (same side) or m - 1 (opposite side).
    lumped : bool
        True if the rollers were solved as one lumped roller.
    iterations : int
        Newton iterations.
    residual_n : float
        Largest nodal force residual at the solution [N].
    nut_face_distance_m : float
        Length of nut between the held node and the face where it is held [m]; 0: held at
        the node (``nut_displacement_m[held] = 0``).
    roller_rocking_rad : ndarray, shape (n,), or None
        Each roller's rigid rotation in its axial plane (``roller_rocking = "free"``) [rad],
        positive when it moves the roller's contacts at the far end (high j) along the load;
        None: rocking held.
    """

    axial_load_n: float
    loading: str
    arrangement: str
    screw_side_roller_loads_n: np.ndarray
    nut_side_roller_loads_n: np.ndarray
    screw_side_normal_loads_n: np.ndarray
    nut_side_normal_loads_n: np.ndarray
    screw_side_approach_m: np.ndarray
    nut_side_approach_m: np.ndarray
    screw_displacement_m: np.ndarray
    roller_displacement_m: np.ndarray
    nut_displacement_m: np.ndarray
    screw_forces_n: np.ndarray
    roller_forces_n: np.ndarray
    nut_forces_n: np.ndarray
    axial_stiffness_n_per_m: float
    held_nut_node: int
    lumped: bool
    iterations: int
    residual_n: float
    nut_face_distance_m: float = 0.0
    roller_rocking_rad: np.ndarray | None = None

    @property
    def screw_side_thread_loads_n(self) -> np.ndarray:
        """Axial load screw -> rollers at each thread, summed over the rollers [N], shape (m,)."""
        return self.screw_side_roller_loads_n.sum(axis=0)

    @property
    def nut_side_thread_loads_n(self) -> np.ndarray:
        """Axial load rollers -> nut at each thread, summed over the rollers [N], shape (m,)."""
        return self.nut_side_roller_loads_n.sum(axis=0)

    @property
    def screw_side_load_ratio_max_to_mean(self) -> float:
        """Largest screw-side thread load over the mean (of :attr:`screw_side_thread_loads_n`)."""
        loads = self.screw_side_thread_loads_n
        return float(loads.max() / loads.mean())

    @property
    def nut_side_load_ratio_max_to_mean(self) -> float:
        """Largest nut-side thread load over the mean (of :attr:`nut_side_thread_loads_n`)."""
        loads = self.nut_side_thread_loads_n
        return float(loads.max() / loads.mean())

    @property
    def axial_displacement_m(self) -> float:
        """``u_s[0]`` against the nut's held point (node ``held``, or its face at
        :attr:`nut_face_distance_m` beyond it, where ``u = 0``): the end-to-end axial
        deflection under F [m]."""
        held = 0.0 if self.nut_face_distance_m > 0.0 else self.nut_displacement_m[self.held_nut_node]
        return float(self.screw_displacement_m[0] - held)


# --------------------------------------------------------------------------------------
# solver
# --------------------------------------------------------------------------------------
def _positive(name: str, value: float, allow_zero: bool = False, allow_inf: bool = True) -> float:
    value = float(value)
    ok = (value > 0.0 or (allow_zero and value == 0.0)) and (math.isfinite(value) or (allow_inf and value == math.inf))
    if not ok:
        low = "[0" if allow_zero else "(0"
        high = "inf]" if allow_inf else "inf)"
        raise ValueError(f"{name} = {value!r} is out of range; allowed {low}, {high}")
    return value


def _gaps(name: str, value: np.ndarray | None, flanks: int, n: int, m: int) -> np.ndarray:
    """Gap array as (flanks, n, m): None -> 0; (n, m) -> flank 0 (flank 1 gets 0)."""
    out = np.zeros((flanks, n, m))
    if value is None:
        return out
    g = np.asarray(value, dtype=float)
    if g.shape == (n, m):
        out[0] = g
    elif g.shape == (flanks, n, m):
        out[:] = g
    else:
        allowed = f"({n}, {m})" + (f" or ({flanks}, {n}, {m})" if flanks == 2 else "")
        raise ValueError(f"{name} has shape {g.shape}; allowed {allowed}")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite")
    return out


def _series_array(name: str, value: float | np.ndarray, n: int, m: int) -> np.ndarray:
    k = np.broadcast_to(np.asarray(value, dtype=float), (n, m)).copy() if np.ndim(value) else np.full((n, m), float(value))
    if not np.all(k > 0.0) or np.any(np.isnan(k)):
        raise ValueError(f"{name} must be > 0 (inf: no series spring)")
    return k


def _rows_equal(a: np.ndarray) -> bool:
    """True if every roller (axis -2) holds the same values."""
    return bool(np.all(a == a[..., :1, :]))


class _Side:
    """All contacts of one side (screw or nut) in flattened (flank, roller, thread) order."""

    def __init__(self, law: ElasticLaw, k_l: np.ndarray, a: np.ndarray, b: np.ndarray, sign: np.ndarray,
                 offset: np.ndarray, weight: float, c: np.ndarray | None = None,
                 c_coefficient: np.ndarray | None = None) -> None:
        self.base_law = law
        self.law = law if np.all(np.isinf(k_l)) else SeriesSpringLaw(law, k_l)
        self.a, self.b, self.sign, self.offset, self.weight = a, b, sign, offset, weight
        # an optional third degree of freedom (a roller's rocking) with its coefficient:
        # approach = sign (u[a] - u[b] + c_coefficient u[c]) + offset
        self.c, self.c_coefficient = c, c_coefficient
        # the distinct contacts (sign, offset, series spring) for the rigid start, with counts
        distinct, self._count = np.unique(np.stack([sign, offset, k_l]), axis=1, return_counts=True)
        self._sign, self._offset, k_distinct = distinct
        self._law = law if np.all(np.isinf(k_distinct)) else SeriesSpringLaw(law, k_distinct)

    def approach(self, u_ext: np.ndarray) -> np.ndarray:
        if self.c is None:
            return self.sign * (u_ext[self.a] - u_ext[self.b]) + self.offset
        return self.sign * (u_ext[self.a] - u_ext[self.b] + self.c_coefficient * u_ext[self.c]) + self.offset

    def evaluate(self, u_ext: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(approach, Q, dQ/d delta) with the unilateral clip."""
        delta = self.approach(u_ext)
        on = delta > 0.0
        q, dq = self.law.elastic(np.where(on, delta, 0.0))
        q = np.where(on, np.asarray(q, dtype=float), 0.0)
        dq = np.where(on, np.asarray(dq, dtype=float), 0.0)
        return delta, q, dq

    def rigid_force(self, x: float) -> tuple[float, float]:
        """Net axial force (and its derivative) of the side under a common relative
        axial displacement x of its two bodies (the rigid start)."""
        delta = self._sign * x + self._offset
        on = delta > 0.0
        q, dq = self._law.elastic(np.where(on, delta, 0.0))
        q = np.where(on, q, 0.0) * self._count
        dq = np.where(on, dq, 0.0) * self._count
        return float(self.weight * np.sum(self._sign * q)), float(self.weight * np.sum(self._sign**2 * dq))


def three_body_load_distribution(
    axial_load_n: float,
    thread_count: int,
    pitch_m: float,
    screw_axial_stiffness_n: float,
    nut_axial_stiffness_n: float,
    roller_axial_stiffness_n: float,
    roller_count: int,
    screw_side_law: ElasticLaw,
    nut_side_law: ElasticLaw,
    contact_angle_rad: float,
    loading: Loading = "same-side",
    screw_side_series_stiffness_n_per_m: float | np.ndarray = math.inf,
    nut_side_series_stiffness_n_per_m: float | np.ndarray = math.inf,
    screw_side_gap_m: np.ndarray | None = None,
    nut_side_gap_m: np.ndarray | None = None,
    opposed_flank_preload_n: float | None = None,
    lumped: bool | None = None,
    tolerance: float = 1e-12,
    max_iterations: int = 100,
    nut_face_distance_m: float = 0.0,
    roller_rocking: RollerRocking = "held",
) -> ThreeBodyLoadDistribution:
    """Thread loads of screw, rollers and nut as axial bars (module docstring).

    Parameters
    ----------
    axial_load_n : float
        External axial load F [N]: > 0, or >= 0 with opposed flanks.
    thread_count : int
        Engaged threads m per roller (nodes per body).
    pitch_m : float
        Axial distance P of neighbouring threads [m].
    screw_axial_stiffness_n, nut_axial_stiffness_n : float
        ``EA_s``, ``EA_n`` [N], > 0; ``inf`` = rigid.
    roller_axial_stiffness_n : float
        ``EA_r`` of one roller [N], >= 0; ``inf`` = rigid roller, 0 = no axial
        load path along the roller (the two-bar model).
    roller_count : int
        n.
    screw_side_law, nut_side_law : ElasticLaw
        Normal-force law of ONE screw-roller / roller-nut contact,
        ``elastic(delta) -> (Q, dQ/d delta)``, elementwise and non-decreasing.
    contact_angle_rad : float
        beta from the radial plane: normal approach ``s du``, axial force ``s Q``,
        ``s = sin(beta)``.
    loading : {"same-side", "opposite-side"}
        The nut is held at node 0 (same side) or node m - 1 (opposite side).
    screw_side_series_stiffness_n_per_m, nut_side_series_stiffness_n_per_m : float or ndarray
        Linear tooth/ring spring in series with every contact of the side [N/m],
        scalar or shape (n, m) (both flanks); ``inf`` = none.
    screw_side_gap_m, nut_side_gap_m : ndarray, optional
        Initial normal gap of every contact [m] (> 0 clearance, < 0
        interference), shape (n, m) (the loaded flank) or (2, n, m) (both flanks,
        opposed flanks only); default 0.
    opposed_flank_preload_n : float, optional
        Opposed flanks: every thread has both flanks in contact on both sides,
        each carrying this normal preload Q0 [N] at F = 0 (e.g.
        ``PRSADesign.thread_normal_preload_n``).  None: single flank.
    lumped : bool, optional
        Solve one lumped roller (rollers must be equal); default: lump when
        the gaps and series springs are equal on every roller.
    tolerance : float
        Newton stops when every nodal force residual is below
        ``tolerance * max(F, n m s Q0)``.
    max_iterations : int
    nut_face_distance_m : float
        >= 0 [m]: the nut is held at a face this far beyond its held node (the end thread
        at ``h``), through a nut segment ``EA_n / L`` that carries the whole load; 0: held at
        the node (the default).  With a uniform nut this is also where the nut-side contacts
        sit along the nut bar: contacts shifted by ``Delta`` from their thread (on the line
        of action) are the same bar with ``L`` changed by ``Delta``
        (:func:`mbs_models.load_share.nut_face_distance_m`).
    roller_rocking : {"held", "free"}
        ``"free"``: each roller also has its rigid rotation theta in its axial plane (module
        docstring, "Rocking"), held only by its threads; ``"held"`` (default): no rocking.

    Returns
    -------
    ThreeBodyLoadDistribution
    """
    m = int(thread_count)
    n = int(roller_count)
    if m < 1 or n < 1:
        raise ValueError(f"thread_count = {thread_count!r} and roller_count = {roller_count!r} must be >= 1")
    if loading not in LOADINGS:
        raise ValueError(f"loading = {loading!r} is unknown; allowed {', '.join(LOADINGS)}")
    if not 0.0 < contact_angle_rad < 0.5 * math.pi:
        raise ValueError(f"contact_angle_rad = {contact_angle_rad!r} is out of range; allowed (0, pi/2)")
    opposed = opposed_flank_preload_n is not None
    force = float(axial_load_n)
    if not (math.isfinite(force) and (force > 0.0 or (opposed and force >= 0.0))):
        raise ValueError(f"axial_load_n = {axial_load_n!r} is out of range; allowed {'[0' if opposed else '(0'}, inf)")
    pitch = _positive("pitch_m", pitch_m, allow_inf=False)
    if roller_rocking not in ROLLER_ROCKINGS:
        raise ValueError(f"roller_rocking = {roller_rocking!r} is unknown; allowed {', '.join(ROLLER_ROCKINGS)}")
    rocking = roller_rocking == "free"
    face = float(nut_face_distance_m)
    if not (math.isfinite(face) and face >= 0.0):
        raise ValueError(f"nut_face_distance_m = {nut_face_distance_m!r} is out of range; allowed [0, inf)")
    ea_s = _positive("screw_axial_stiffness_n", screw_axial_stiffness_n)
    ea_n = _positive("nut_axial_stiffness_n", nut_axial_stiffness_n)
    ea_r = _positive("roller_axial_stiffness_n", roller_axial_stiffness_n, allow_zero=True)
    face_held = face > 0.0 and not math.isinf(ea_n)  # a rigid nut is held wherever
    if rocking and (ea_r == 0.0 or m < 2):
        raise ValueError(
            f"roller_rocking = 'free' needs a roller body (roller_axial_stiffness_n > 0, got {ea_r!r}) and "
            f"thread_count >= 2 (got {m}): otherwise the rocking is not held; allowed roller_rocking = 'held'"
        )
    preload = 0.0
    if opposed:
        preload = _positive("opposed_flank_preload_n", opposed_flank_preload_n, allow_inf=False)  # type: ignore[arg-type]
    flanks = 2 if opposed else 1
    s = math.sin(contact_angle_rad)
    gap_s = _gaps("screw_side_gap_m", screw_side_gap_m, flanks, n, m)
    gap_n = _gaps("nut_side_gap_m", nut_side_gap_m, flanks, n, m)
    kl_s = _series_array("screw_side_series_stiffness_n_per_m", screw_side_series_stiffness_n_per_m, n, m)
    kl_n = _series_array("nut_side_series_stiffness_n_per_m", nut_side_series_stiffness_n_per_m, n, m)
    equal = _rows_equal(gap_s) and _rows_equal(gap_n) and _rows_equal(kl_s) and _rows_equal(kl_n)
    if lumped is None:
        lumped = equal
    elif lumped and not equal:
        raise ValueError("lumped = True needs equal rollers (gaps and series springs equal on every roller)")
    rollers = 1 if lumped else n  # rollers in the model
    weight = float(n) if lumped else 1.0
    if lumped:
        gap_s, gap_n, kl_s, kl_n = gap_s[:, :1], gap_n[:, :1], kl_s[:1], kl_n[:1]

    # preload interference: the total approach (law + series spring) at Q0, per contact
    def interference(law: ElasticLaw, k_l: np.ndarray) -> np.ndarray:
        if not opposed:
            return np.zeros_like(k_l)
        return _inverse_law_m(law, preload) + preload / k_l

    e_s = interference(screw_side_law, kl_s)
    e_n = interference(nut_side_law, kl_n)

    # ---- degrees of freedom (index `dofs` = fixed, u = 0) -----------------------------
    # thread by thread (screw, rollers, nut at thread j), so that K_t is banded with the
    # half-bandwidth rollers + 2; a rigid body has one degree of freedom, numbered last
    held = 0 if loading == "same-side" else m - 1
    rigid_s, rigid_r, rigid_n = math.isinf(ea_s), math.isinf(ea_r), math.isinf(ea_n)
    screw_dof = np.zeros(m, dtype=int)
    roller_dof = np.zeros((rollers, m), dtype=int)
    nut_dof = np.full(m, -1)
    count = 0
    for j in range(m):
        if not rigid_s:
            screw_dof[j] = count
            count += 1
        if not rigid_r:
            roller_dof[:, j] = count + np.arange(rollers)
            count += rollers
        if not rigid_n and (j != held or face_held):
            nut_dof[j] = count
            count += 1
    if rigid_s:
        screw_dof[:] = count
        count += 1
    if rigid_r:
        roller_dof[:] = count + np.arange(rollers)[:, None]
        count += rollers
    rock_dof = count + np.arange(rollers) if rocking else np.zeros(0, dtype=int)
    count += rock_dof.size
    dofs = count
    nut_dof = np.where(nut_dof < 0, dofs, nut_dof)  # the fixed slot u_ext[dofs] = 0

    # ---- bar segments ----------------------------------------------------------------
    seg_a, seg_b, seg_k = [], [], []
    for idx, ea, w in ((screw_dof, ea_s, 1.0), (nut_dof, ea_n, 1.0)) + tuple((row, ea_r, weight) for row in roller_dof):
        if m > 1 and math.isfinite(ea) and ea > 0.0:
            seg_a.append(idx[:-1])
            seg_b.append(idx[1:])
            seg_k.append(np.full(m - 1, w * ea / pitch))
    if face_held:  # the nut from its held node to the held face, carrying the whole load
        seg_a.append(nut_dof[held:held + 1])
        seg_b.append(np.array([dofs]))
        seg_k.append(np.array([ea_n / face]))
    bar_a = np.concatenate(seg_a) if seg_a else np.zeros(0, dtype=int)
    bar_b = np.concatenate(seg_b) if seg_b else np.zeros(0, dtype=int)
    bar_k = np.concatenate(seg_k) if seg_k else np.zeros(0)

    # ---- contacts (flattened flank, roller, thread) ------------------------------------
    shape = (flanks, rollers, m)
    sigma = np.array([1.0, -1.0])[:flanks, None, None] * s
    screw_a = np.broadcast_to(screw_dof[None, None, :], shape).ravel()
    roller_b = np.broadcast_to(roller_dof[None, :, :], shape).ravel()
    nut_b = np.broadcast_to(nut_dof[None, None, :], shape).ravel()
    sign = np.broadcast_to(sigma, shape).ravel()
    # a roller's rocking moves its contacts at thread j along the load by w_j theta (both
    # sides alike): the screw side's approach loses it, the nut side's gains it
    rock_c = rock_w = None
    if rocking:
        arm = (np.arange(m) - 0.5 * (m - 1)) * pitch / math.tan(contact_angle_rad)
        rock_c = np.broadcast_to(rock_dof[None, :, None], shape).ravel()
        # the radial part of the rocking closes both flanks alike: sigma_f w_j inside sigma_f s (...)
        rock_w = np.broadcast_to(np.array([1.0, -1.0])[:flanks, None, None] * arm[None, None, :], shape).ravel()
    screw_side = _Side(
        screw_side_law, np.broadcast_to(kl_s, shape).ravel(), screw_a, roller_b, sign,
        np.broadcast_to(e_s, shape).ravel() - gap_s.ravel(), weight, rock_c, None if rock_w is None else -rock_w,
    )
    nut_side = _Side(
        nut_side_law, np.broadcast_to(kl_n, shape).ravel(), roller_b, nut_b, sign,
        np.broadcast_to(e_n, shape).ravel() - gap_n.ravel(), weight, rock_c, rock_w,
    )
    sides = (screw_side, nut_side)

    # ---- sparse pattern of K_t: bars then contacts -------------------------------------
    # every spring acts on the generalised elongation e = sum_k coef_k u[idx_k] (bars and
    # contacts: u[a] - u[b]; with rocking the contacts' third term c_coefficient u[c])
    spring_a = np.concatenate([bar_a, screw_side.a, nut_side.a])
    spring_b = np.concatenate([bar_b, screw_side.b, nut_side.b])
    spring_idx = [spring_a, spring_b]
    spring_coef = [np.ones(spring_a.size), -np.ones(spring_a.size)]
    if rocking:
        spring_idx.append(np.concatenate([np.full(bar_a.size, dofs), screw_side.c, nut_side.c]))
        spring_coef.append(np.concatenate([np.zeros(bar_a.size), screw_side.c_coefficient, nut_side.c_coefficient]))
    width = len(spring_idx)
    pairs = [(k, k) for k in range(width)] + [p for k in range(width) for l in range(k + 1, width) for p in ((k, l), (l, k))]
    rows = np.concatenate([spring_idx[k] for k, _ in pairs])
    cols = np.concatenate([spring_idx[l] for _, l in pairs])
    signs = np.concatenate([spring_coef[k] * spring_coef[l] for k, l in pairs])
    valid = (rows < dofs) & (cols < dofs)
    linear = rows[valid] * dofs + cols[valid]
    keys, position = np.unique(linear, return_inverse=True)
    indptr = np.searchsorted(keys // dofs, np.arange(dofs + 1))
    indices = (keys % dofs).astype(np.int32)
    diag_position = np.searchsorted(keys, np.arange(dofs) * dofs + np.arange(dofs))
    spring_of_entry = np.tile(np.arange(spring_a.size), len(pairs))[valid]
    sign_of_entry = signs[valid]
    load_dof = int(screw_dof[0])
    scale = max(force, n * m * s * preload)

    def residual(u: np.ndarray) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
        u_ext = np.append(u, 0.0)
        t = bar_k * (u_ext[bar_a] - u_ext[bar_b])
        a_all, b_all, f_all = [bar_a], [bar_b], [t]
        states = []
        for side in sides:
            delta, q, dq = side.evaluate(u_ext)
            states.append((delta, q, dq))
            a_all.append(side.a)
            b_all.append(side.b)
            f_all.append(side.weight * side.sign * q)
        f = np.concatenate(f_all)
        r = np.bincount(np.concatenate(a_all), f, dofs + 1) - np.bincount(np.concatenate(b_all), f, dofs + 1)
        if rocking:
            r += np.bincount(spring_idx[2], spring_coef[2] * f, dofs + 1)
        r = r[:dofs]
        r[load_dof] -= force
        return r, states

    def spring_stiffness(states: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
        return np.concatenate([bar_k] + [side.weight * side.sign**2 * st[2] for side, st in zip(sides, states)])

    def tangent(states: list[tuple[np.ndarray, np.ndarray, np.ndarray]], shift: bool = True) -> np.ndarray:
        """The nonzeros of K_t in the order of ``keys``."""
        k = spring_stiffness(states)
        data = np.bincount(position, sign_of_entry * k[spring_of_entry], keys.size)
        if shift:
            # a body whose contacts all opened has no stiffness: a tiny diagonal shift keeps the
            # factorisation regular; it changes the Newton step only, not the converged state
            data[diag_position] += 1e-14 * max(float(np.max(np.abs(data))), 1.0)
        return data

    def sparse(data: np.ndarray) -> scipy.sparse.csc_matrix:
        # symmetric: the CSR arrays of K are the CSC arrays of K^T = K
        return scipy.sparse.csc_matrix((data, indices, indptr), shape=(dofs, dofs))

    # banded storage (upper form of LAPACK's pbsv) when the numbering is banded (no rigid body);
    # the rocking degrees of freedom, numbered last, are a dense border, eliminated by their
    # Schur complement: K = [[A, B], [B^T, C]], A banded
    border = rock_dof.size
    core = dofs - border
    key_row, key_col = keys // dofs, keys % dofs
    in_core = (key_row < core) & (key_col < core)
    bandwidth = int(np.max((key_col - key_row)[in_core]))
    banded = bandwidth <= 4 * (rollers + 2)
    upper = in_core & (key_row <= key_col)
    band_index = np.ravel_multi_index((bandwidth + key_row[upper] - key_col[upper], key_col[upper]), (bandwidth + 1, core))
    to_border = key_col >= core  # the entries of K[:, core:]
    border_row, border_col = key_row[to_border], key_col[to_border] - core

    def solve(data: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """K_t x = rhs: banded Cholesky (with the rocking border's Schur complement), or sparse
        LU (rigid bodies, or K_t not positive definite)."""
        if banded:
            band = np.zeros((bandwidth + 1) * core)
            band[band_index] = data[upper]
            ab = band.reshape(bandwidth + 1, core)
            try:
                if border == 0:
                    return scipy.linalg.solveh_banded(ab, rhs, check_finite=False)
                k_border = np.zeros((dofs, border))
                k_border[border_row, border_col] = data[to_border]
                b, c = k_border[:core], k_border[core:]
                y = scipy.linalg.solveh_banded(ab, np.column_stack([rhs[:core], b]), check_finite=False)
                x_border = np.linalg.solve(c - b.T @ y[:, 1:], rhs[core:] - b.T @ y[:, 0])
                return np.concatenate([y[:, 0] - y[:, 1:] @ x_border, x_border])
            except np.linalg.LinAlgError:
                pass
        return scipy.sparse.linalg.spsolve(sparse(data), rhs)

    # ---- robust start: rigid translations sharing F as a rigid assembly ---------------
    def start_offset(side: _Side) -> float:
        if force == 0.0 and opposed and np.all(side.offset == side.offset[0]):
            return 0.0
        guess = max(_inverse_law_m(side.base_law, force / (n * m * s) + preload) / s, 1e-12)
        return _monotone_root(side.rigid_force, force, guess)

    x_s = start_offset(screw_side)  # u_s - u_r
    x_n = start_offset(nut_side)  # u_r - u_n
    u = np.zeros(dofs)
    u[screw_dof] = x_s + x_n
    u[roller_dof.ravel()] = x_n
    # (the nut stays at 0: a rigid translation of the nut is the held face's; with a face
    # beyond the held node, everything moves by the stretch F L / EA_n of that segment)
    if face_held:
        u += force * face / ea_n

    r, states = residual(u)
    error = float(np.max(np.abs(r))) / scale
    iterations = 0
    step = math.inf
    # converged: residual below the tolerance, or (at very small loads, where the bar forces
    # k (u_j - u_j+1) are differences of much larger displacements) the round-off floor:
    # a Newton update below 64 eps of the displacements
    while error > tolerance and step > 64.0 * np.finfo(float).eps * float(np.max(np.abs(u))):
        if iterations >= max_iterations:
            raise RuntimeError(
                f"three-body load distribution did not converge in {max_iterations} Newton iterations "
                f"(residual {error:.3g} F)"
            )
        iterations += 1
        jac = tangent(states)
        p = solve(jac, -r)
        g0 = float(r @ p)
        if not g0 < 0.0:  # not a descent direction (only from round-off at convergence)
            p = -r / jac[diag_position]
            g0 = float(r @ p)
        alpha = 1.0
        r1, states1 = residual(u + p)
        g1 = float(r1 @ p)
        if g1 > 0.5 * abs(g0):
            # the minimum of Pi along p lies before alpha = 1: regula falsi (Illinois) on g(alpha)
            lo, glo, hi, ghi = 0.0, g0, 1.0, g1
            side = 0
            for _ in range(60):
                alpha = (lo * ghi - hi * glo) / (ghi - glo)
                r1, states1 = residual(u + alpha * p)
                g1 = float(r1 @ p)
                if abs(g1) <= 0.25 * abs(g0):
                    break
                if g1 > 0.0:
                    hi, ghi = alpha, g1
                    if side == 1:
                        glo *= 0.5
                    side = 1
                else:
                    lo, glo = alpha, g1
                    if side == -1:
                        ghi *= 0.5
                    side = -1
        u = u + alpha * p
        step = float(np.max(np.abs(alpha * p)))
        r, states = r1, states1
        error = float(np.max(np.abs(r))) / scale

    # ---- end-to-end tangent stiffness ---------------------------------------------------
    # exact tangent (no shift), restricted to the degrees of freedom connected to the held
    # nut through stiff springs: a roller whose contacts are all open floats and is left out
    k_springs = spring_stiffness(states)
    stiff_springs = k_springs > 0.0
    edge_a, edge_b = [spring_a[stiff_springs]], [spring_b[stiff_springs]]
    if rocking:
        coupled = stiff_springs & (spring_coef[2] != 0.0)
        edge_a.append(spring_a[coupled])
        edge_b.append(spring_idx[2][coupled])
    edge_a, edge_b = np.concatenate(edge_a), np.concatenate(edge_b)
    graph = scipy.sparse.coo_matrix((np.ones(edge_a.size), (edge_a, edge_b)), shape=(dofs + 1, dofs + 1))
    _, label = scipy.sparse.csgraph.connected_components(graph, directed=False)
    keep = np.flatnonzero(label[:dofs] == label[dofs])
    if label[load_dof] != label[dofs]:
        raise RuntimeError("three-body load distribution: the loaded screw node is not held by the nut")
    exact = tangent(states, shift=False)
    unit = np.zeros(dofs)
    unit[load_dof] = 1.0
    if keep.size == dofs and banded:
        compliance = float(solve(exact, unit)[load_dof])
    else:
        jac = sparse(exact)[keep][:, keep]
        compliance = float(scipy.sparse.linalg.spsolve(jac.tocsc(), unit[keep])[np.flatnonzero(keep == load_dof)[0]])
    stiffness = 1.0 / compliance

    # ---- results ------------------------------------------------------------------------
    u_ext = np.append(u, 0.0)
    (delta_s, q_s, _), (delta_n, q_n, _) = states
    q_s = q_s.reshape(shape)
    q_n = q_n.reshape(shape)
    delta_s = delta_s.reshape(shape)
    delta_n = delta_n.reshape(shape)
    flank_sign = np.array([1.0, -1.0])[:flanks, None, None]
    screw_axial = s * np.sum(flank_sign * q_s, axis=0)  # (rollers, m)
    nut_axial = s * np.sum(flank_sign * q_n, axis=0)
    u_s = u_ext[screw_dof]
    u_r = u_ext[roller_dof]
    u_n = u_ext[nut_dof]
    # segment forces from nodal equilibrium, T_j = sum_{k <= j} p_k (p: the non-bar loads)
    p_screw = -weight * screw_axial.sum(axis=0)
    p_screw[0] += force
    t_screw = np.cumsum(p_screw)[:-1]
    t_roller = np.cumsum(screw_axial - nut_axial, axis=1)[:, :-1]
    p_nut = weight * nut_axial.sum(axis=0)
    if held == 0:  # the reaction sits at node 0: sum over the nodes beyond the segment
        t_nut = -(np.cumsum(p_nut[::-1])[::-1])[1:]
    else:
        t_nut = np.cumsum(p_nut)[:-1]
    if lumped:
        screw_axial = np.repeat(screw_axial, n, axis=0)
        nut_axial = np.repeat(nut_axial, n, axis=0)
        q_s, q_n = np.repeat(q_s, n, axis=1), np.repeat(q_n, n, axis=1)
        delta_s, delta_n = np.repeat(delta_s, n, axis=1), np.repeat(delta_n, n, axis=1)
        u_r = np.repeat(u_r, n, axis=0)
        t_roller = np.repeat(t_roller, n, axis=0)
    return ThreeBodyLoadDistribution(
        axial_load_n=force,
        loading=loading,
        arrangement="opposed-flanks" if opposed else "single-flank",
        screw_side_roller_loads_n=screw_axial,
        nut_side_roller_loads_n=nut_axial,
        screw_side_normal_loads_n=q_s,
        nut_side_normal_loads_n=q_n,
        screw_side_approach_m=delta_s,
        nut_side_approach_m=delta_n,
        screw_displacement_m=u_s,
        roller_displacement_m=u_r,
        nut_displacement_m=u_n,
        screw_forces_n=t_screw,
        roller_forces_n=t_roller,
        nut_forces_n=t_nut,
        axial_stiffness_n_per_m=stiffness,
        held_nut_node=held,
        lumped=bool(lumped),
        iterations=iterations,
        residual_n=error * scale,
        nut_face_distance_m=face if face_held else 0.0,
        roller_rocking_rad=(np.repeat(u_ext[rock_dof], n) if lumped else u_ext[rock_dof]) if rocking else None,
    )
