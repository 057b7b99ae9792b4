"""Regularised Coulomb friction at the contacts of a :class:`.system.ContactSystem`.

Each contact ``c`` has two unit tangent directions in its tangent plane; the slip
velocities along them are linear in the generalised velocities,

    v_a = T_a q'     (a = 1, 2;  T_a of shape (n_c, R)),

and the friction force is the isotropic, regularised Coulomb law (the "smoothed"
Coulomb law of Krack & Gross 2019, *Harmonic Balance for Nonlinear Vibration
Problems*, sec. 2.3; Leine & Nijmeijer 2004, sec. 2.2)

    f_a = mu N(delta) v_a / s,     s = sqrt(v_1^2 + v_2^2 + v_e^2),

written, like the normal contact force ``G^T F``, as the force the contact *resists*
with: it stands on the left-hand side of ``M q'' + C q' + K q + G^T F + T_1^T f_1 +
T_2^T f_2 = f_ext``, so the force on the bodies is ``-f`` (against the slip) and the
power it takes out is ``+f . v >= 0``.

with ``N(delta)`` the contact's *elastic* normal force (the law at zero rate: the
Hertz force, continuous where the contact opens, so the friction force does not
jump there) and ``v_e`` the regularisation velocity.  For ``|v| >> v_e`` it is Coulomb's
``mu N`` against the slip; for ``|v| << v_e`` a viscous damper ``mu N / v_e``.  The
generalised force is ``T_1^T f_1 + T_2^T f_2``.

What the regularisation means for a harmonic motion of slip amplitude ``V``: when
``V >> v_e`` the dissipation per cycle tends to Coulomb's ``4 mu N X`` (``X = V / Omega``
the slip displacement amplitude), an equivalent viscous damping that falls as 1 / X
(the amplitude-dependent damping friction brings); when ``V << v_e`` the law is a
linear damper and the damping does not depend on amplitude.  There is no stick phase
with a tangential (Mindlin) stiffness: below ``v_e`` the law slips viscously.  This
is a modelling choice of the issue ("a regularised Coulomb force") and is documented
as such (docs/harmonic_balance.md, "Friction at the contacts").

Derivatives (per sample and contact; the solver's Jacobians, :mod:`.aft` and
:mod:`.monodromy`):

    df_a/ddelta = mu N'(delta) v_a / s,
    df_a/dv_b   = mu N (delta_ab / s - v_a v_b / s^3)     (positive semi-definite),

so ``d(T^T f)/dq = sum_a T_a^T diag(df_a/ddelta) G`` and
``d(T^T f)/dq' = sum_ab T_a^T diag(df_a/dv_b) T_b``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

# the prsa efficiency range of mu, [0, 0.5], and the allowed regularisation velocities [m/s]
from contact_laws.friction import FRICTION_COEFFICIENT_RANGE, REGULARISATION_VELOCITY_RANGE_M_PER_S

FloatArray = NDArray[np.float64]


def per_contact(name: str, values: ArrayLike, count: int) -> FloatArray:
    """A scalar or a (count,) array as a (count,) float array; ValueError naming ``name`` otherwise."""
    array = np.array(values, dtype=float)
    if array.ndim > 1 or (array.ndim == 1 and array.size not in (1, count)):
        raise ValueError(f"{name} has shape {array.shape}; allowed a scalar or ({count},) (one value per contact)")
    return np.broadcast_to(array.reshape(-1) if array.ndim else array, (count,)).copy()


def along_tangents(tangent_maps: FloatArray, values: FloatArray) -> FloatArray:
    """``(T_1 x, T_2 x)`` of shape (2, N_t, n_c) for generalised samples ``x`` (N_t, R): the
    slip (displacements) or slip velocities along the two tangents."""
    return np.stack([values @ tangent_maps[0].T, values @ tangent_maps[1].T])


def checked_maps_and_coefficient(tangent_maps: ArrayLike, coefficient: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The tangent maps (2, n_c, R) and the friction coefficients (n_c,) of a friction law,
    checked (ValueError naming the parameter)."""
    maps = np.array(tangent_maps, dtype=float)
    if maps.ndim != 3 or maps.shape[0] != 2 or maps.shape[1] < 1:
        raise ValueError(f"tangent_maps has shape {maps.shape}; allowed (2, n_c, R)")
    if not np.all(np.isfinite(maps)):
        raise ValueError("tangent_maps must be finite")
    mu = per_contact("coefficient", coefficient, maps.shape[1])
    lo, hi = FRICTION_COEFFICIENT_RANGE
    if not np.all(np.isfinite(mu)) or np.any(mu < lo) or np.any(mu > hi):
        raise ValueError(f"friction coefficient must lie in [{lo}, {hi}]")
    return maps, mu


@dataclass(frozen=True, eq=False)
class ContactFriction:
    """Regularised Coulomb friction of every contact (module docstring; SI units).

    Attributes
    ----------
    tangent_maps : ndarray, shape (2, n_c, R)
        ``T_1``, ``T_2``: slip velocity ``v_a = T_a q'`` [m/s] of every contact along
        its two unit tangents.
    coefficient : ndarray, shape (n_c,)
        mu, in [0, 0.5].
    regularisation_velocity_m_per_s : float
        v_e > 0 [m/s].
    """

    tangent_maps: FloatArray
    coefficient: FloatArray
    regularisation_velocity_m_per_s: float
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    #: Rate-dependent and stateless: the Floquet methods apply (:mod:`.elastic_friction` has a state).
    hysteretic = False

    def __post_init__(self) -> None:
        maps, mu = checked_maps_and_coefficient(self.tangent_maps, self.coefficient)
        v_e = float(self.regularisation_velocity_m_per_s)
        lo_v, hi_v = REGULARISATION_VELOCITY_RANGE_M_PER_S
        if not (math.isfinite(v_e) and lo_v <= v_e <= hi_v):
            raise ValueError(f"regularisation_velocity_m_per_s is {v_e!r}; allowed [{lo_v:g}, {hi_v:g}] m/s")
        object.__setattr__(self, "tangent_maps", maps)
        object.__setattr__(self, "coefficient", mu)
        object.__setattr__(self, "regularisation_velocity_m_per_s", v_e)

    @property
    def contact_count(self) -> int:
        return int(self.tangent_maps.shape[1])

    @property
    def coordinate_count(self) -> int:
        return int(self.tangent_maps.shape[2])

    def project(self, basis: ArrayLike) -> ContactFriction:
        """``q = B eta``: the tangent maps on the columns of ``basis``."""
        return ContactFriction(self.tangent_maps @ np.asarray(basis, dtype=float), self.coefficient,
                               self.regularisation_velocity_m_per_s)

    def subset(self, keep: ArrayLike) -> ContactFriction:
        """The contacts selected by the boolean or index array ``keep``."""
        return ContactFriction(self.tangent_maps[:, keep], self.coefficient[keep], self.regularisation_velocity_m_per_s)

    def slip_velocities(self, velocity: FloatArray) -> FloatArray:
        """``(v_1, v_2)`` of shape (2, N_t, n_c) for generalised velocities (N_t, R)."""
        return along_tangents(self.tangent_maps, velocity)

    def evaluate(self, normal_force_n: FloatArray, normal_stiffness_n_per_m: FloatArray,
                 slip_m_per_s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Force and derivatives on samples (module docstring).

        Parameters
        ----------
        normal_force_n, normal_stiffness_n_per_m : ndarray, shape (N_t, n_c)
            N and dN/ddelta (the law at zero rate).
        slip_m_per_s : ndarray, shape (2, N_t, n_c)
            ``(v_1, v_2)``.

        Returns
        -------
        force : ndarray, shape (2, N_t, n_c)
            ``f_a`` [N] (the resisting force, module docstring: the bodies feel ``-f_a``).
        d_approach : ndarray, shape (2, N_t, n_c)
            ``df_a/ddelta`` [N/m].
        d_slip : ndarray, shape (2, 2, N_t, n_c)
            ``df_a/dv_b`` [N s/m].
        """
        v = np.asarray(slip_m_per_s, dtype=float)
        speed = np.sqrt(v[0] ** 2 + v[1] ** 2 + self.regularisation_velocity_m_per_s**2)
        mu_n = self.coefficient * np.maximum(normal_force_n, 0.0)
        unit = v / speed
        force = mu_n * unit
        d_approach = (self.coefficient * np.where(normal_force_n > 0.0, normal_stiffness_n_per_m, 0.0)) * unit
        eye = np.eye(2)[:, :, None, None]
        d_slip = (mu_n / speed) * (eye - unit[:, None] * unit[None, :])
        return force, d_approach, d_slip

    def outer(self, a: int, other: FloatArray | int) -> FloatArray:
        """``A[c, r] B[c, s]`` as (n_c, R*R) for ``A = T_a`` and ``B = T_b`` (an int) or a
        given map (the gap map G): ``w @ outer`` is ``T_a^T diag(w) B``."""
        key = (a, other) if isinstance(other, int) else (a, "G")  # one slot: the last gap map, by identity
        found = self._cache.get(key)
        if found is not None and (isinstance(other, int) or found[0] is other):
            return found[1]
        left = self.tangent_maps[a]
        right = self.tangent_maps[other] if isinstance(other, int) else np.asarray(other, dtype=float)
        value = (left[:, :, None] * right[:, None, :]).reshape(left.shape[0], -1)
        self._cache[key] = (other, value)
        return value


def dissipated_energy_j(friction_force_n: FloatArray, slip_m_per_s: FloatArray, period_s: float) -> float:
    """Energy the friction forces dissipate per period: ``int sum f . v dt`` [J] (>= 0; ``f``
    the resisting force of :meth:`ContactFriction.evaluate`).

    ``friction_force_n``, ``slip_m_per_s`` of shape (2, N_t, n_c) on N_t equally spaced
    samples of one period (the rectangle rule: exact for trigonometric polynomials of
    degree < N_t).
    """
    samples = friction_force_n.shape[1]
    return float(np.sum(friction_force_n * slip_m_per_s) * period_s / samples)
