"""Elastic load distribution along the engaged threads (direct stiffness method).

The screw and the nut are axial bars; at each of the ``m`` engaged thread
positions the ``n`` rollers join them by nonlinear thread springs.  The load
``F`` enters the screw at the loaded end (thread 0).  It leaves the nut

* ``"same-side"``: at the same end (thread 0): the screw is in tension and the
  nut in compression (or both reversed), like a standard bolt and nut.  Both
  bars carry the remaining load ``T_j = sum_{i>j} F_i`` between threads j and
  j+1, and the relative displacement decreases fastest near the loaded end;
* ``"opposite-side"``: at the other end (thread m-1): both bars are in tension
  (or both in compression), like a tension nut.  The screw carries
  ``T_j = sum_{i>j} F_i``, the nut ``N_j = sum_{i<=j} F_i = F - T_j``.

Unknowns: the relative axial displacement ``w_j`` of screw and nut at every
thread (positive: the threads are pressed) and the screw force ``T_j`` in every
segment.  Equations (Jones & Velinsky 2013's direct stiffness method for the
roller screw; Sopwith 1948 / Yamamoto 1980 for threaded joints):

* equilibrium of thread j: ``T_{j-1} - T_j - F_j(w_j) = 0`` with ``T_{-1} = F``
  and ``T_{m-1} = 0``;
* compatibility of segment j (length P, compliances ``c_s = P / EA_s``,
  ``c_n = P / EA_n``): ``w_{j+1} - w_j + c_s T_j + c_n T_j = 0`` (same side) or
  ``w_{j+1} - w_j + c_s T_j - c_n (F - T_j) = 0`` (opposite side);
* thread law: all rollers at thread j in parallel, the normal approach
  ``delta = w sin(b)`` and ``F_j = n sin(b) Q(delta)`` with the normal load
  ``Q(delta)`` of one contact (Hertz ``k delta^1.5``, or any law with
  ``elastic(delta) -> (Q, dQ/d delta)``, e.g. :class:`contact_laws.ContactLawSet`).

The 2m - 1 equations are solved by Newton's method (sparse banded Jacobian) from
the uniform share, with step halving that keeps every thread in contact.

The scheme is the cell-centred finite-volume discretisation of the continuous
shear-lag problem ``T'' = lambda^2 T`` (two bars joined by a continuous elastic
layer of stiffness ``k_a / P`` per unit length, ``lambda^2 = (k_a / P)(1/EA_s +
1/EA_n)``, ``k_a`` the axial tangent stiffness of one thread position), so for
linear threads it converges to the closed form :func:`continuous_layer_loads_n`
as ``(lambda P)^2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, get_args

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

#: Where the load leaves the nut relative to where it enters the screw.
Loading = Literal["same-side", "opposite-side"]
LOADINGS: tuple[str, ...] = get_args(Loading)


class ElasticLaw(Protocol):
    """A normal-force law of one contact: ``elastic(delta) -> (Q, dQ/d delta)``."""

    def elastic(self, approach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class LinearThreadLaw:
    """A linear thread spring ``Q = k delta`` (the linearised limit)."""

    stiffness_n_per_m: float

    def elastic(self, approach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        delta = np.asarray(approach_m, dtype=float)
        return self.stiffness_n_per_m * delta, np.full(delta.shape, self.stiffness_n_per_m)


@dataclass(frozen=True)
class HertzThreadLaw:
    """A Hertz thread spring ``Q = k <delta>_+^1.5`` [N], ``k`` in N/m^1.5."""

    coefficient_n_per_m1p5: float

    def elastic(self, approach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        root = np.sqrt(delta)
        return self.coefficient_n_per_m1p5 * root**3, 1.5 * self.coefficient_n_per_m1p5 * root


@dataclass(frozen=True, eq=False)
class ThreadLoadDistribution:
    """Loads of the ``m`` engaged thread positions, from the loaded end (SI units).

    Attributes
    ----------
    axial_load_n : float
        Total axial load F [N].
    loading : {"same-side", "opposite-side"}
    thread_axial_loads_n : ndarray, shape (m,)
        Axial load carried by all rollers at thread position j [N]; sums to F.
    thread_normal_loads_n : ndarray, shape (m,)
        Normal load of one roller's contact at thread position j,
        ``F_j / (n sin b)`` [N].
    relative_displacement_m : ndarray, shape (m,)
        Axial approach of screw and nut at each thread [m].
    screw_forces_n : ndarray, shape (m - 1,)
        Axial force of the screw between threads j and j+1 [N].
    iterations : int
        Newton iterations (0 for the uniform share).
    """

    axial_load_n: float
    loading: str
    thread_axial_loads_n: np.ndarray
    thread_normal_loads_n: np.ndarray
    relative_displacement_m: np.ndarray
    screw_forces_n: np.ndarray
    iterations: int

    @property
    def share(self) -> np.ndarray:
        """Load of each thread position relative to the mean (mean 1)."""
        loads = self.thread_axial_loads_n
        return loads / loads.mean()

    @property
    def load_ratio_max_to_mean(self) -> float:
        """Largest thread load over the mean thread load."""
        return float(np.max(self.share))


def _check(name: str, value: float, allow_inf: bool = False) -> float:
    value = float(value)
    ok = value > 0.0 and (math.isfinite(value) or (allow_inf and value == math.inf))
    if not ok:
        allowed = "(0, inf]" if allow_inf else "(0, inf)"
        raise ValueError(f"{name} = {value!r} is out of range; allowed {allowed}")
    return value


def uniform_thread_loads(
    axial_load_n: float, thread_count: int, roller_count: int, contact_angle_rad: float, loading: str = "same-side"
) -> ThreadLoadDistribution:
    """The uniform share: every thread carries ``F / m`` (``Q = F / (n m sin b)``)."""
    _check("axial_load_n", axial_load_n)
    loads = np.full(thread_count, axial_load_n / thread_count)
    normal = loads / (roller_count * math.sin(contact_angle_rad))
    screw = axial_load_n * (1.0 - np.arange(1, thread_count) / thread_count)
    return ThreadLoadDistribution(axial_load_n, loading, loads, normal, np.full(thread_count, np.nan), screw, 0)


def thread_load_distribution(
    axial_load_n: float,
    thread_count: int,
    pitch_m: float,
    screw_axial_stiffness_n: float,
    nut_axial_stiffness_n: float,
    thread_law: ElasticLaw,
    contact_angle_rad: float,
    roller_count: int,
    loading: Loading = "same-side",
    tolerance: float = 1e-13,
    max_iterations: int = 100,
) -> ThreadLoadDistribution:
    """Per-thread loads from compatibility of screw, nut and thread springs (module docstring).

    Parameters
    ----------
    axial_load_n : float
        Total axial load F [N], > 0.
    thread_count : int
        Engaged thread positions m (from the loaded end).
    pitch_m : float
        Axial distance of neighbouring threads P [m].
    screw_axial_stiffness_n, nut_axial_stiffness_n : float
        Axial rigidities ``EA`` of screw and nut [N]; ``math.inf`` = rigid.
    thread_law : ElasticLaw
        Normal-force law of ONE roller contact (``elastic(delta) -> (Q, dQ/d delta)``).
    contact_angle_rad : float
        beta, from the radial plane: the normal approach is ``w sin(b)`` and the
        axial force ``Q sin(b)``.
    roller_count : int
        n rollers in parallel at each thread position.
    loading : {"same-side", "opposite-side"}
    tolerance : float
        Newton stops when the largest equation residual is below
        ``tolerance * F`` (forces) and ``tolerance * max|w|`` (displacements).

    Returns
    -------
    ThreadLoadDistribution
        With rigid screw and nut the share is uniform; the loads sum to F.
    """
    force = _check("axial_load_n", axial_load_n)
    m = int(thread_count)
    if m < 1:
        raise ValueError(f"thread_count = {thread_count!r} is out of range; allowed [1, inf)")
    if loading not in LOADINGS:
        raise ValueError(f"loading = {loading!r} is unknown; allowed {', '.join(LOADINGS)}")
    pitch = _check("pitch_m", pitch_m)
    c_s = pitch / _check("screw_axial_stiffness_n", screw_axial_stiffness_n, allow_inf=True)
    c_n = pitch / _check("nut_axial_stiffness_n", nut_axial_stiffness_n, allow_inf=True)
    if not 0.0 < contact_angle_rad < 0.5 * math.pi:
        raise ValueError(f"contact_angle_rad = {contact_angle_rad!r} is out of range; allowed (0, pi/2)")
    sin_b = math.sin(contact_angle_rad)
    factor = roller_count * sin_b  # axial load of a thread position per unit normal load

    def thread(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, dq = thread_law.elastic(w * sin_b)
        return factor * np.asarray(q, dtype=float), factor * sin_b * np.asarray(dq, dtype=float)

    uniform = uniform_thread_loads(force, m, roller_count, contact_angle_rad, loading)
    if m == 1:
        return uniform
    # start: the uniform share (w from the law at F / m; bisection on the monotone law)
    target = force / m
    low, high = 0.0, 1e-9
    while thread(np.array([high]))[0][0] < target:
        high *= 2.0
        if high > 1.0:
            raise ValueError("thread_law carries less than F / m at an approach of 1 m")
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if thread(np.array([mid]))[0][0] < target else (low, mid)
    w = np.full(m, 0.5 * (low + high))
    t = uniform.screw_forces_n.copy()

    def residual(w: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        f_thread, k_thread = thread(w)
        t_full = np.concatenate([[force], t, [0.0]])
        equilibrium = t_full[:-1] - t_full[1:] - f_thread
        nut_force = t if loading == "same-side" else -(force - t)
        compatibility = w[1:] - w[:-1] + c_s * t + c_n * nut_force
        return equilibrium, compatibility, k_thread

    # Jacobian pattern: unknowns x = [w_0..w_{m-1}, T_0..T_{m-2}]
    rows_eq_t = np.concatenate([np.arange(1, m), np.arange(0, m - 1)])
    cols_eq_t = m + np.concatenate([np.arange(0, m - 1), np.arange(0, m - 1)])
    vals_eq_t = np.concatenate([np.ones(m - 1), -np.ones(m - 1)])
    j = np.arange(m - 1)
    rows_c = m + np.concatenate([j, j, j])
    cols_c = np.concatenate([j + 1, j, m + j])
    # d(compatibility)/dT_j = c_s + c_n for both loadings (opposite side: d/dT of -c_n (F - T))
    vals_c = np.concatenate([np.ones(m - 1), -np.ones(m - 1), np.full(m - 1, c_s + c_n)])

    def norm(eq: np.ndarray, comp: np.ndarray, w: np.ndarray) -> float:
        return max(float(np.max(np.abs(eq))) / force, float(np.max(np.abs(comp))) / float(np.max(np.abs(w))))

    eq, comp, k_thread = residual(w, t)
    error = norm(eq, comp, w)
    iterations = 0
    while error > tolerance:
        if iterations >= max_iterations:
            raise RuntimeError(f"thread load distribution did not converge in {max_iterations} Newton iterations")
        iterations += 1
        jac = scipy.sparse.csc_matrix(
            (
                np.concatenate([-k_thread, vals_eq_t, vals_c]),
                (
                    np.concatenate([np.arange(m), rows_eq_t, rows_c]),
                    np.concatenate([np.arange(m), cols_eq_t, cols_c]),
                ),
            ),
            shape=(2 * m - 1, 2 * m - 1),
        )
        step = scipy.sparse.linalg.spsolve(jac, -np.concatenate([eq, comp]))
        scale = 1.0
        for _ in range(60):
            w_new = w + scale * step[:m]
            if np.all(w_new > 0.0):
                t_new = t + scale * step[m:]
                eq_new, comp_new, k_new = residual(w_new, t_new)
                error_new = norm(eq_new, comp_new, w_new)
                if error_new < error or scale < 1e-6:
                    break
            scale *= 0.5
        else:
            raise RuntimeError("thread load distribution: no step keeps every thread in contact")
        w, t, eq, comp, k_thread, error = w_new, t_new, eq_new, comp_new, k_new, error_new
    # the thread loads from equilibrium sum to F exactly (telescoping T)
    t_full = np.concatenate([[force], t, [0.0]])
    loads = t_full[:-1] - t_full[1:]
    return ThreadLoadDistribution(force, loading, loads, loads / factor, w, t.copy(), iterations)


def continuous_layer_loads_n(
    axial_load_n: float,
    thread_count: int,
    pitch_m: float,
    screw_axial_stiffness_n: float,
    nut_axial_stiffness_n: float,
    thread_axial_stiffness_n_per_m: float,
    loading: Loading = "same-side",
) -> np.ndarray:
    """Closed-form loads of two elastic bars joined by a continuous elastic layer.

    The shear-lag solution of threaded joints (Sopwith 1948, Proc. IMechE 160:24;
    Yamamoto 1980): a layer of stiffness ``k = k_a / P`` per unit length over
    ``L = m P``, ``lambda^2 = k (1/EA_s + 1/EA_n)``, load F entering the screw at
    z = 0.  The transferred load per unit length is

    ``q(z) = lambda F / sinh(lambda L) [a cosh(lambda z) + (1 - a) cosh(lambda (L - z))]``

    with ``a = 0`` for the same-side loading and ``a = EA_s / (EA_s + EA_n)`` for the
    opposite-side loading (derivation in docs/contact.md).  Returns the load of each
    pitch-long strip, ``int_{jP}^{(j+1)P} q dz`` [N] (the strips sum to F exactly).
    """
    if loading not in LOADINGS:
        raise ValueError(f"loading = {loading!r} is unknown; allowed {', '.join(LOADINGS)}")
    ea_s, ea_n = float(screw_axial_stiffness_n), float(nut_axial_stiffness_n)
    layer = thread_axial_stiffness_n_per_m / pitch_m
    lam = math.sqrt(layer * (1.0 / ea_s + 1.0 / ea_n))
    length = thread_count * pitch_m
    a = 0.0 if loading == "same-side" else ea_s / (ea_s + ea_n)
    z = pitch_m * np.arange(thread_count + 1)
    # integral of q from 0 to z
    cumulative = axial_load_n / math.sinh(lam * length) * (
        a * np.sinh(lam * z) + (1.0 - a) * (math.sinh(lam * length) - np.sinh(lam * (length - z)))
    )
    return np.diff(cumulative)
