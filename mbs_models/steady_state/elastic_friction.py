"""Elastic Coulomb friction (a Jenkins element) at the contacts: a stuck contact is a
tangential spring, a sliding one carries ``mu N``.

The regularised law of :mod:`.friction` turns a stuck contact into a viscous damper
``mu N / v_e`` with no tangential stiffness; where the friction limit exceeds the
forcing (the PRSA's threads at a lubricated mu, docs/harmonic_balance.md, "Friction at
the contacts") that is neither stick nor slip.  Here each contact's tangential force
``f`` (two components along the tangents ``t_1``, ``t_2`` of :mod:`.friction`) follows
the slip *displacement* ``s_a = T_a q`` through a spring ``k_t`` in series with a
Coulomb slider (Jenkins element; Krack & Gross 2019, sec. 2.3, "elastic dry friction";
Mindlin 1949 for ``k_t``, :func:`contact_laws.materials.mindlin_stiffness_ratio`), on the AFT's time samples by the return map

    f_trial = f_{n-1} + k_t (s_n - s_{n-1}),
    f_n = f_trial                           if |f_trial| <= mu N_n   (stick),
    f_n = mu N_n f_trial / |f_trial|        otherwise               (slip),

``N_n`` the contact's elastic normal force at the sample (as in :mod:`.friction`).  It
is rate-independent: it enters the harmonic balance's ``K_nl`` only (no ``B``, no
dR/dOmega).

**Periodic state.**  The march starts at the first sample from ``f = k_t (s_0 - s_mean)``
(clipped to the limit) and runs ``passes`` periods; the last is used.  A contact that
slips once in a period has forgotten its start after that period (exactly in one
dimension; in two the component across the slip direction relaxes with each slip), so
two passes give the periodic state; a contact that never slips carries ``k_t (s -
s_mean)``: the static state (the harmonic balance's preload, solved without friction)
has no tangential force, and the mean slip is taken to be where the stuck contact is
unloaded tangentially (a choice: a stuck contact's static tangential force depends on
how it was assembled, which the model does not know).

**Derivatives** (exact for the discrete march): with ``D_n = df_n / dQ`` (2, n_c, N)

    stick:  D_n = D_{n-1} + k_t (dS_n - dS_{n-1}),
    slip:   D_n = mu u dN_n + (mu N_n / |f_trial|) (I - u u^T) (D_{n-1} + k_t (dS_n - dS_{n-1})),

``u = f_trial / |f_trial|``, ``dS_n[a, c, l R + r] = E[n, l] T_a[c, r]`` and ``dN_n = k_n E[n, :]
x G[c, :]``; the generalised-force Jacobian ``sum_n P[:, n] sum_c T_c^T D_n`` is added to
``K_nl``.

**Stability.**  Not by Hill's method (a pointwise periodic tangent) nor the monodromy
matrix of :mod:`.monodromy`: the Jenkins element has a state (the slider position), which
neither carries, so :func:`check_stability_supported` refuses them.  The branches are
solved with ``stability = False`` and their Floquet multipliers then come from
:mod:`.jenkins_stability` (the monodromy of the discrete variational march with the
friction-force perturbations in the state; :func:`.jenkins_stability.with_jenkins_stability`),
which ``prsa hbm`` does for every point of a friction branch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .friction import along_tangents, checked_maps_and_coefficient, per_contact

FloatArray = NDArray[np.float64]

#: Periods the return map is marched (module docstring).
DEFAULT_PASSES = 2


@dataclass(frozen=True, eq=False)
class ElasticCoulombFriction:
    """Jenkins-element friction of every contact (module docstring; SI units).

    Attributes
    ----------
    tangent_maps : ndarray, shape (2, n_c, R)
        ``T_1``, ``T_2``: slip ``s_a = T_a q`` [m] along the two unit tangents.
    coefficient : ndarray, shape (n_c,)
        mu, in [0, 0.5].
    tangential_stiffness_n_per_m : ndarray, shape (n_c,)
        k_t > 0 [N/m] of a stuck contact.
    passes : int
        Periods the return map is marched, 2-8.
    """

    tangent_maps: FloatArray
    coefficient: FloatArray
    tangential_stiffness_n_per_m: FloatArray
    passes: int = DEFAULT_PASSES
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    #: The law has a state (the slider): no Floquet stability (module docstring).
    hysteretic = True

    def __post_init__(self) -> None:
        maps, mu = checked_maps_and_coefficient(self.tangent_maps, self.coefficient)
        n_c = maps.shape[1]
        k_t = per_contact("tangential_stiffness_n_per_m", self.tangential_stiffness_n_per_m, n_c)
        if not np.all(np.isfinite(k_t)) or np.any(k_t <= 0.0):
            raise ValueError("tangential_stiffness_n_per_m must be finite and > 0 (one value per contact)")
        if not (isinstance(self.passes, (int, np.integer)) and 2 <= int(self.passes) <= 8):
            raise ValueError(f"passes is {self.passes!r}; allowed an integer in [2, 8]")
        object.__setattr__(self, "tangent_maps", maps)
        object.__setattr__(self, "coefficient", mu)
        object.__setattr__(self, "tangential_stiffness_n_per_m", k_t)
        object.__setattr__(self, "passes", int(self.passes))

    @property
    def contact_count(self) -> int:
        return int(self.tangent_maps.shape[1])

    def project(self, basis: ArrayLike) -> ElasticCoulombFriction:
        """``q = B eta``: the tangent maps on the columns of ``basis``."""
        return ElasticCoulombFriction(self.tangent_maps @ np.asarray(basis, dtype=float), self.coefficient,
                                      self.tangential_stiffness_n_per_m, self.passes)

    def subset(self, keep: ArrayLike) -> ElasticCoulombFriction:
        """The contacts selected by the boolean or index array ``keep``."""
        return ElasticCoulombFriction(self.tangent_maps[:, keep], self.coefficient[keep],
                                      self.tangential_stiffness_n_per_m[keep], self.passes)

    def slip_velocities(self, velocity: FloatArray) -> FloatArray:
        """``(v_1, v_2)`` of shape (2, N_t, n_c) for generalised velocities (N_t, R)."""
        return along_tangents(self.tangent_maps, velocity)

    def march(self, slip_m: FloatArray, normal_force_n: FloatArray, *,
              slip_derivative: FloatArray | None = None,
              normal_derivative: FloatArray | None = None) -> tuple[FloatArray, FloatArray | None, FloatArray]:
        """The return map over ``passes`` periods (module docstring).

        Parameters
        ----------
        slip_m : ndarray, shape (2, N_t, n_c)
            ``s_a`` at the samples of one period.
        normal_force_n : ndarray, shape (N_t, n_c)
        slip_derivative : ndarray, shape (2, N_t, n_c, N), optional
            ``dS_n``; with ``normal_derivative`` (N_t, n_c, N) the derivatives are returned.

        Returns
        -------
        force : ndarray, shape (2, N_t, n_c)
            The resisting tangential force of the last pass [N] (as :mod:`.friction`: it
            stands on the left-hand side, the bodies feel ``-f``).
        derivative : ndarray, shape (2, N_t, n_c, N) or None
        sliding : ndarray of bool, shape (N_t, n_c)
            Samples where the contact slides in the last pass.
        """
        s = np.asarray(slip_m, dtype=float)
        limit = self.coefficient * np.maximum(np.asarray(normal_force_n, dtype=float), 0.0)  # (N_t, n_c)
        k_t = self.tangential_stiffness_n_per_m
        n_t = s.shape[1]
        want = slip_derivative is not None and normal_derivative is not None
        mean = s.mean(axis=1)  # (2, n_c)
        f = k_t * (s[:, 0] - mean)  # start (module docstring)
        d = k_t[None, :, None] * (slip_derivative[:, 0] - slip_derivative.mean(axis=1)) if want else None
        force = np.empty_like(s)
        derivative = np.empty_like(slip_derivative) if want else None
        sliding = np.zeros((n_t, s.shape[2]), dtype=bool)
        f, d, _ = self._clip(f, d, limit[0], normal_derivative[0] if want else None)
        force[:, 0] = f
        if want:
            derivative[:, 0] = d
        previous_s = s[:, 0]
        previous_ds = slip_derivative[:, 0] if want else None
        last = self.passes - 1
        for p in range(self.passes):
            for n in range(n_t):
                if p == 0 and n == 0:
                    continue  # the start state
                trial = f + k_t * (s[:, n] - previous_s)
                d_trial = d + k_t[None, :, None] * (slip_derivative[:, n] - previous_ds) if want else None
                f, d, slides = self._clip(trial, d_trial, limit[n], normal_derivative[n] if want else None)
                previous_s = s[:, n]
                if want:
                    previous_ds = slip_derivative[:, n]
                if p == last:
                    force[:, n] = f
                    sliding[n] = slides
                    if want:
                        derivative[:, n] = d
        return force, derivative, sliding

    def _clip(self, trial: FloatArray, d_trial: FloatArray | None, limit: FloatArray,
              d_normal: FloatArray | None) -> tuple[FloatArray, FloatArray | None, FloatArray]:
        """Project a trial force (2, n_c) on the disc of radius ``limit`` (n_c,), with its derivative."""
        size = np.sqrt(trial[0] ** 2 + trial[1] ** 2)
        slides = size > limit
        if not np.any(slides):
            return trial, d_trial, slides
        safe = np.where(slides, size, 1.0)
        u = trial / safe
        f = np.where(slides, limit * u, trial)
        if d_trial is None or d_normal is None:
            return f, None, slides
        # slip: mu u dN + (limit / |f_trial|) (I - u u^T) d_trial
        ratio = np.where(slides, limit / safe, 0.0)
        along = np.einsum("ac,acK->cK", u, d_trial)
        projected = d_trial - u[:, :, None] * along[None]
        mu_dn = (self.coefficient * (limit > 0.0))[:, None] * d_normal  # (n_c, N)
        d_slip = u[:, :, None] * mu_dn[None] + ratio[None, :, None] * projected
        d = np.where(slides[None, :, None], d_slip, d_trial)
        return f, d, slides


def elastic_friction_coefficients(friction: ElasticCoulombFriction, synthesis: FloatArray, analysis: FloatArray,
                                  coefficients: FloatArray, normal_force_n: FloatArray,
                                  normal_stiffness_n_per_m: FloatArray, gap_map: FloatArray,
                                  jacobian: bool) -> tuple[FloatArray, FloatArray | None, FloatArray, FloatArray]:
    """The Jenkins forces of one AFT evaluation: ``(generalised force samples (N_t, R), dF_nl/dQ
    (N, N) or None, tangential forces (2, N_t, n_c), sliding (N_t, n_c))``.

    The derivatives are carried in the compact form ``D_n[a, c] = sum_b X[a, c, b, :] (x) row_b[c]``,
    rows ``(T_1, T_2, G)`` and ``X`` over the 2H + 1 coefficients, and assembled as
    ``sum_n P[j, n] sum_c T_a[c, r] X_n[a, c, b, l] row_b[c, s]`` (module docstring).
    """
    e = synthesis
    n_t, size = e.shape
    maps = friction.tangent_maps
    slip = along_tangents(maps, e @ coefficients)  # (2, N_t, n_c)
    n_c = slip.shape[2]
    seeds_s = seeds_n = None
    if jacobian:
        seeds_s = np.zeros((2, n_t, n_c, 3, size))
        for a in range(2):
            seeds_s[a, :, :, a, :] = e[:, None, :]
        seeds_n = np.zeros((n_t, n_c, 3, size))
        seeds_n[:, :, 2, :] = np.asarray(normal_stiffness_n_per_m)[:, :, None] * e[:, None, :]
        seeds_s = seeds_s.reshape(2, n_t, n_c, 3 * size)
        seeds_n = seeds_n.reshape(n_t, n_c, 3 * size)
    force, derivative, sliding = friction.march(slip, normal_force_n, slip_derivative=seeds_s, normal_derivative=seeds_n)
    generalised = force[0] @ maps[0] + force[1] @ maps[1]
    if not jacobian or derivative is None:
        return generalised, None, force, sliding
    r = maps.shape[2]
    compact = np.einsum("jn,ancK->acjK", analysis, derivative).reshape(2, n_c, size, 3, size)
    rows = (maps[0], maps[1], np.asarray(gap_map, dtype=float))
    total = np.zeros((size * size, r * r))
    for a in range(2):
        for b in range(3):
            # the tangent maps are the object's own (fixed); the gap map is the caller's: keep
            # one product per pair, the gap map's checked by identity (never a growing cache)
            key = (a, b)
            found = friction._cache.get(key)
            if found is None or (b == 2 and found[0] is not rows[2]):
                found = (rows[b] if b == 2 else None, (maps[a][:, :, None] * rows[b][:, None, :]).reshape(n_c, r * r))
                friction._cache[key] = found
            total += compact[a, :, :, b, :].reshape(n_c, size * size).T @ found[1]
    full = total.reshape(size, size, r, r).transpose(0, 2, 1, 3).reshape(size * r, size * r)
    return generalised, full, force, sliding


def hysteretic(friction: object) -> bool:
    """Whether ``friction`` (a friction law or None) has a state: the Jenkins element."""
    return bool(getattr(friction, "hysteretic", False))


def check_stability_supported(friction: object) -> None:
    """Raise ValueError for a hysteretic friction law (module docstring, "Stability")."""
    if hysteretic(friction):
        raise ValueError("Hill's method and the monodromy of mbs_models.steady_state.monodromy do not carry the "
                         "elastic-Coulomb friction's sliders; allowed stability = False, then the Jenkins element's "
                         "own Floquet multipliers (mbs_models.steady_state.jenkins_stability.with_jenkins_stability)")
