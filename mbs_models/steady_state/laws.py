"""Contact laws for the harmonic balance: the protocol and three vectorised laws.

The solver sees a law only through :class:`ContactLaw`: one call on all time samples
of all contacts at once,

    force, dforce_ddelta, dforce_drate = law.evaluate(delta, rate)

with ``delta`` (approach, positive = closed) and ``rate`` (its time derivative) of shape
``(N_t, n_c)`` and the three outputs of the same shape.  Per-contact coefficients are
arrays of shape ``(n_c,)`` that broadcast along the last axis.  ``dforce_ddelta`` and
``dforce_drate`` are the derivatives of the branch that is active at the sample
(one-sided at a kink or jump).

The solver treats ``delta = 0`` as the only place a law may jump (a unilateral contact
closing), see :mod:`.aft`.  The three laws here are small and separate from the solver
on purpose: any object with the same ``evaluate`` method (the project's
``contact_laws`` law, later) can replace them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact_laws import ContactLawSet

from .validation import as_per_contact

FloatArray = NDArray[np.float64]


@runtime_checkable
class ContactLaw(Protocol):
    """What the solver needs from a contact law (vectorised over time samples and contacts)."""

    def evaluate(self, delta: FloatArray, rate: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Force [N], dF/d(delta) [N/m] and dF/d(rate) [N s/m], each shaped like ``delta``."""
        ...


def _same_size(**arrays: FloatArray) -> None:
    sizes = {name: a.size for name, a in arrays.items()}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"per-contact arrays must have one length; got sizes {sizes}")


@dataclass(frozen=True, eq=False)
class CubicSpring:
    """Bilateral cubic spring ``F = k1 x + k3 x^3`` with ``x = delta`` (Duffing).

    Attributes
    ----------
    linear_n_per_m : ndarray, shape (n_c,)
        k1 [N/m] (may be 0 when the linear part sits in K).
    cubic_n_per_m3 : ndarray, shape (n_c,)
        k3 [N/m^3]; negative values give a softening spring.
    """

    linear_n_per_m: FloatArray
    cubic_n_per_m3: FloatArray

    def __post_init__(self) -> None:
        k1 = np.atleast_1d(np.array(self.linear_n_per_m, dtype=float))
        k3 = np.atleast_1d(np.array(self.cubic_n_per_m3, dtype=float))
        if k1.ndim != 1 or not np.all(np.isfinite(k1)):
            raise ValueError("linear_n_per_m must be a finite 1-D array (one value per contact)")
        if k3.ndim != 1 or not np.all(np.isfinite(k3)):
            raise ValueError("cubic_n_per_m3 must be a finite 1-D array (one value per contact)")
        _same_size(linear_n_per_m=k1, cubic_n_per_m3=k3)
        object.__setattr__(self, "linear_n_per_m", k1)
        object.__setattr__(self, "cubic_n_per_m3", k3)

    @property
    def contact_count(self) -> int:
        return int(self.linear_n_per_m.size)

    def evaluate(self, delta: FloatArray, rate: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``F = k1 x + k3 x^3``, ``dF/dx = k1 + 3 k3 x^2``, ``dF/drate = 0``."""
        x = np.asarray(delta, dtype=float)
        force = self.linear_n_per_m * x + self.cubic_n_per_m3 * x**3
        stiffness = self.linear_n_per_m + 3.0 * self.cubic_n_per_m3 * x**2
        return force, stiffness, np.zeros_like(force)


@dataclass(frozen=True, eq=False)
class ViscousHertz:
    """Unilateral Hertz spring with viscous damping, as the Exudyn model applies it.

    ``F = <k <delta>_+^1.5 + c rate>_+`` where ``delta > 0`` and ``F = 0`` where
    ``delta <= 0`` (``mbs_models/exudyn/contacts.py``, ``_VectorizedContacts``).  The force
    jumps from 0 to ``c rate`` when a contact closes again (``rate > 0`` at
    ``delta = 0``); it is continuous when it opens (the clip reaches 0 first).

    Attributes
    ----------
    stiffness_n_per_m1p5 : ndarray, shape (n_c,)
        k [N/m^1.5], > 0.
    damping_n_s_per_m : ndarray, shape (n_c,)
        c [N s/m], >= 0.
    """

    stiffness_n_per_m1p5: FloatArray
    damping_n_s_per_m: FloatArray

    def __post_init__(self) -> None:
        k = as_per_contact("stiffness_n_per_m1p5", self.stiffness_n_per_m1p5, strict=True)
        c = as_per_contact("damping_n_s_per_m", self.damping_n_s_per_m)
        if c.size == 1 and k.size > 1:
            c = np.full(k.size, c[0])
        _same_size(stiffness_n_per_m1p5=k, damping_n_s_per_m=c)
        object.__setattr__(self, "stiffness_n_per_m1p5", k)
        object.__setattr__(self, "damping_n_s_per_m", c)

    @property
    def contact_count(self) -> int:
        return int(self.stiffness_n_per_m1p5.size)

    def evaluate(self, delta: FloatArray, rate: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Force and the derivatives of the active branch (0 where open or clipped):
        the project's one implementation, :class:`contact_laws.ContactLawSet` (viscous)."""
        law = ContactLawSet(self.stiffness_n_per_m1p5, self.damping_n_s_per_m, 1.0, "viscous")
        force, stiffness, damping = law.evaluate(delta, np.asarray(rate, dtype=float))
        shape = np.broadcast(np.asarray(delta), np.asarray(rate)).shape
        return force, stiffness, np.broadcast_to(damping, shape).copy()


@dataclass(frozen=True, eq=False)
class HuntCrossleyHertz:
    """Unilateral Hertz spring with Hunt-Crossley damping, continuous at ``delta = 0``.

    ``F = <k <delta>_+^1.5 (1 + alpha rate)>_+`` (Hunt & Crossley 1975, J. Appl. Mech.
    42:440).  The damping force scales with the elastic force, so F vanishes
    continuously when a contact opens or closes.

    Small-amplitude damping about a preload deflection ``delta0``: ``dF/drate =
    alpha k delta0^1.5 = alpha F0``; :func:`hunt_crossley_alpha_s_per_m` gives the alpha
    that matches a viscous ``c`` of :class:`ViscousHertz`, ``alpha = c / (k delta0^1.5)``.
    (``contact_laws.HertzLaw`` writes the same law as ``F_d = 1.5 alpha_HC k delta^1.5
    rate``, so ``alpha = 1.5 alpha_HC`` and ``alpha_HC = c / (1.5 k delta0^1.5)``.)

    Attributes
    ----------
    stiffness_n_per_m1p5 : ndarray, shape (n_c,)
        k [N/m^1.5], > 0.
    alpha_s_per_m : ndarray, shape (n_c,)
        alpha [s/m], >= 0.
    """

    stiffness_n_per_m1p5: FloatArray
    alpha_s_per_m: FloatArray

    def __post_init__(self) -> None:
        k = as_per_contact("stiffness_n_per_m1p5", self.stiffness_n_per_m1p5, strict=True)
        a = as_per_contact("alpha_s_per_m", self.alpha_s_per_m)
        if a.size == 1 and k.size > 1:
            a = np.full(k.size, a[0])
        _same_size(stiffness_n_per_m1p5=k, alpha_s_per_m=a)
        object.__setattr__(self, "stiffness_n_per_m1p5", k)
        object.__setattr__(self, "alpha_s_per_m", a)

    @classmethod
    def matching_viscous(cls, stiffness_n_per_m1p5: ArrayLike, damping_n_s_per_m: ArrayLike,
                         preload_deflection_m: ArrayLike) -> "HuntCrossleyHertz":
        """Law whose small-amplitude damping about ``delta0`` equals a viscous ``c``."""
        k = np.atleast_1d(np.asarray(stiffness_n_per_m1p5, dtype=float))
        alpha = hunt_crossley_alpha_s_per_m(damping_n_s_per_m, k, preload_deflection_m)
        return cls(k, alpha)

    @property
    def contact_count(self) -> int:
        return int(self.stiffness_n_per_m1p5.size)

    def evaluate(self, delta: FloatArray, rate: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Force and the derivatives of the active branch (0 where open or clipped): the
        project's one implementation, :class:`contact_laws.ContactLawSet` (Hunt-Crossley,
        ``F_e (1 + c rate / F0)`` with ``c / F0 = alpha``)."""
        law = ContactLawSet(self.stiffness_n_per_m1p5, self.alpha_s_per_m, 1.0, "hunt-crossley")
        force, stiffness, damping = law.evaluate(delta, np.asarray(rate, dtype=float))
        shape = np.broadcast(np.asarray(delta), np.asarray(rate)).shape
        return force, stiffness, np.broadcast_to(damping, shape).copy()


def hunt_crossley_alpha_s_per_m(damping_n_s_per_m: ArrayLike, stiffness_n_per_m1p5: ArrayLike,
                                preload_deflection_m: ArrayLike) -> FloatArray:
    """``alpha = c / (k delta0^1.5)`` [s/m]: Hunt-Crossley damping equal to a viscous c at ``delta0``.

    From ``dF/drate = alpha k delta0^1.5`` of ``F = k delta^1.5 (1 + alpha rate)``.
    """
    c = as_per_contact("damping_n_s_per_m", damping_n_s_per_m)
    k = as_per_contact("stiffness_n_per_m1p5", stiffness_n_per_m1p5, strict=True)
    d0 = as_per_contact("preload_deflection_m", preload_deflection_m, strict=True)
    return c / (k * d0**1.5)
