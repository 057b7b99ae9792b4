"""Nonlinear unilateral Hertz force law used by the dynamic models.

The normal force on a contact with stiffness coefficient ``k`` [N/m^1.5], preload
deflection ``delta0`` and relative approach ``u`` (positive = closing) is::

    delta = delta0 + u
    F     = k <delta>_+^1.5 + F_d          (F >= 0: a contact cannot pull)

with the damping force ``F_d`` either

* ``"viscous"``: ``F_d = c * du/dt`` while in contact (``delta > 0``), or
* ``"hunt-crossley"``: ``F_d = 1.5 * alpha * k <delta>_+^1.5 * du/dt``
  (Hunt & Crossley 1975, J. Appl. Mech. 42:440; ``alpha`` [s/m] relates to the
  coefficient of restitution by ``e ~ 1 - alpha v`` at impact speed v).

About the preloaded state the tangent stiffness is ``1.5 k delta0^0.5 =
1.5 F0 / delta0`` and the equivalent viscous coefficient of Hunt-Crossley damping
is ``1.5 alpha F0``.

:class:`ContactLawSet` is the vectorised law of many contacts that every dynamic
model applies (the Exudyn vectorized contacts, the harmonic balance): the force
and its two derivatives from the approaches and approach rates, with the
damping model and an optional linear compliance in series as named choices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

DampingModel = Literal["none", "viscous", "hunt-crossley"]
#: Damping models of a contact set (the dynamic models' named option).
ContactDampingModel = Literal["viscous", "hunt-crossley"]
CONTACT_DAMPING_MODELS: tuple[str, ...] = get_args(ContactDampingModel)


def preload_deflection_m(stiffness_coefficient_n_per_m1p5: float, preload_n: float) -> float:
    """Static deflection ``delta0 = (F0 / k)^(2/3)`` of a Hertz contact under preload F0 [m]."""
    if stiffness_coefficient_n_per_m1p5 <= 0.0:
        raise ValueError("stiffness_coefficient_n_per_m1p5 must be > 0")
    if preload_n < 0.0:
        raise ValueError("preload_n must be >= 0")
    return (preload_n / stiffness_coefficient_n_per_m1p5) ** (2.0 / 3.0)


def hertz_force_n(
    approach_m: np.ndarray | float,
    stiffness_coefficient_n_per_m1p5: float | np.ndarray,
    preload_deflection_m: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Elastic unilateral force ``k <delta0 + u>_+^1.5`` [N] (vectorised)."""
    delta = np.maximum(np.asarray(approach_m, dtype=float) + preload_deflection_m, 0.0)
    return stiffness_coefficient_n_per_m1p5 * delta**1.5


def hertz_tangent_stiffness_n_per_m(
    approach_m: np.ndarray | float,
    stiffness_coefficient_n_per_m1p5: float | np.ndarray,
    preload_deflection_m: float | np.ndarray = 0.0,
) -> np.ndarray:
    """``dF/du = 1.5 k <delta0 + u>_+^0.5`` [N/m] (vectorised)."""
    delta = np.maximum(np.asarray(approach_m, dtype=float) + preload_deflection_m, 0.0)
    return 1.5 * stiffness_coefficient_n_per_m1p5 * np.sqrt(delta)


@dataclass(frozen=True)
class HertzLaw:
    """Unilateral Hertz spring-damper ``F = k <delta0 + u>_+^1.5 + F_d``.

    Attributes
    ----------
    stiffness_coefficient_n_per_m1p5 : float
        k [N/m^1.5].
    preload_deflection_m : float
        delta0 [m] (0 = no preload).
    damping : {"none", "viscous", "hunt-crossley"}
    viscous_damping_n_s_per_m : float
        c for ``"viscous"`` [N s/m].
    hunt_crossley_alpha_s_per_m : float
        alpha for ``"hunt-crossley"`` [s/m].
    """

    stiffness_coefficient_n_per_m1p5: float
    preload_deflection_m: float = 0.0
    damping: DampingModel = "none"
    viscous_damping_n_s_per_m: float = 0.0
    hunt_crossley_alpha_s_per_m: float = 0.0

    def __post_init__(self) -> None:
        if self.stiffness_coefficient_n_per_m1p5 <= 0.0:
            raise ValueError("stiffness_coefficient_n_per_m1p5 must be > 0")
        if self.preload_deflection_m < 0.0:
            raise ValueError("preload_deflection_m must be >= 0")
        if self.damping not in ("none", "viscous", "hunt-crossley"):
            raise ValueError(
                f"damping must be 'none', 'viscous' or 'hunt-crossley', got {self.damping!r}"
            )
        if self.viscous_damping_n_s_per_m < 0.0 or self.hunt_crossley_alpha_s_per_m < 0.0:
            raise ValueError("damping coefficients must be >= 0")

    @classmethod
    def from_preload(
        cls, stiffness_coefficient_n_per_m1p5: float, preload_n: float, **damping: object
    ) -> "HertzLaw":
        """Law whose reference state (u = 0) carries the force ``preload_n``."""
        delta0 = preload_deflection_m(stiffness_coefficient_n_per_m1p5, preload_n)
        return cls(stiffness_coefficient_n_per_m1p5, delta0, **damping)  # type: ignore[arg-type]

    @property
    def preload_n(self) -> float:
        """Force at u = 0 [N]."""
        return float(self.stiffness_coefficient_n_per_m1p5 * self.preload_deflection_m**1.5)

    @property
    def tangent_stiffness_at_preload_n_per_m(self) -> float:
        """``1.5 k delta0^0.5`` [N/m]."""
        return float(hertz_tangent_stiffness_n_per_m(0.0, self.stiffness_coefficient_n_per_m1p5, self.preload_deflection_m))

    @property
    def equivalent_viscous_damping_n_s_per_m(self) -> float:
        """Small-amplitude viscous coefficient about the preload [N s/m]."""
        if self.damping == "viscous":
            return self.viscous_damping_n_s_per_m
        if self.damping == "hunt-crossley":
            return 1.5 * self.hunt_crossley_alpha_s_per_m * self.preload_n
        return 0.0

    def force_n(
        self, approach_m: np.ndarray | float, approach_rate_m_per_s: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Total normal force [N], clipped at zero (vectorised)."""
        delta = np.asarray(approach_m, dtype=float) + self.preload_deflection_m
        rate = np.asarray(approach_rate_m_per_s, dtype=float)
        elastic = hertz_force_n(approach_m, self.stiffness_coefficient_n_per_m1p5, self.preload_deflection_m)
        if self.damping == "viscous":
            damping = np.where(delta > 0.0, self.viscous_damping_n_s_per_m * rate, 0.0)
        elif self.damping == "hunt-crossley":
            damping = 1.5 * self.hunt_crossley_alpha_s_per_m * elastic * rate
        else:
            damping = 0.0
        return np.maximum(elastic + damping, 0.0)

    def tangent_stiffness_n_per_m(self, approach_m: np.ndarray | float) -> np.ndarray:
        """Elastic tangent stiffness at approach u [N/m]."""
        return hertz_tangent_stiffness_n_per_m(
            approach_m, self.stiffness_coefficient_n_per_m1p5, self.preload_deflection_m
        )


def series_stiffness_coefficient(
    first_n_per_m1p5: float | np.ndarray, second_n_per_m1p5: float | np.ndarray
) -> np.ndarray:
    """Coefficient of two Hertz contacts in series at equal load.

    ``delta = (Q/k1)^(2/3) + (Q/k2)^(2/3) = (Q/k)^(2/3)`` gives
    ``k = (k1^(-2/3) + k2^(-2/3))^(-3/2)``: the series pair is again a 1.5-power law.
    """
    k1 = np.asarray(first_n_per_m1p5, dtype=float)
    k2 = np.asarray(second_n_per_m1p5, dtype=float)
    return (k1 ** (-2.0 / 3.0) + k2 ** (-2.0 / 3.0)) ** -1.5


@dataclass(frozen=True, eq=False)
class ContactLawSet:
    """The unilateral Hertz law of ``N`` contacts, vectorised, with its derivatives.

    For the approach ``delta`` (positive = closing, 0 = touching) and its rate:

    * elastic force ``F_e(delta)``: ``k <delta>_+^1.5`` (Hertz), or, with a linear
      compliance in series (``series_stiffness_n_per_m`` given), the force of a
      Hertz contact in series with a linear spring ``k_L``: ``F_e = k d_H^1.5 =
      k_L (delta - d_H)`` solved for the Hertz approach ``d_H`` in ``(0, delta)``
      (both springs unload together, so the series pair also opens at delta = 0);
      tangent ``1 / (1 / (1.5 k d_H^0.5) + 1 / k_L)``;
    * damping (``damping_model``), for ``delta > 0`` only:

      - ``"viscous"``: ``F = <F_e + c delta'>_+`` -- the force jumps from 0 to
        ``c delta'`` when a contact closes again (Exudyn's classic law);
      - ``"hunt-crossley"``: ``F = <F_e (1 + c delta' / F0)>_+`` (Hunt & Crossley
        1975, damping proportional to the elastic force), whose small-amplitude
        viscous coefficient at the preload force F0 is the same ``c`` and whose
        force vanishes continuously at delta = 0 (``1.5 alpha = c / F0`` in the
        notation of :class:`HertzLaw`).

    Attributes
    ----------
    stiffness_coefficient_n_per_m1p5 : ndarray, shape (N,)
        Hertz coefficient k of each contact.
    damping_n_s_per_m : ndarray, shape (N,)
        Viscous coefficient c (its small-amplitude value at the preload).
    preload_n : ndarray, shape (N,)
        Force of each contact at the preloaded state (used by Hunt-Crossley).
    damping_model : {"viscous", "hunt-crossley"}
    series_stiffness_n_per_m : ndarray, shape (N,), or None
        Linear compliance in series with each Hertz contact (None: pure Hertz).
    """

    stiffness_coefficient_n_per_m1p5: np.ndarray
    damping_n_s_per_m: np.ndarray
    preload_n: np.ndarray
    damping_model: ContactDampingModel = "viscous"
    series_stiffness_n_per_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        k = np.atleast_1d(np.asarray(self.stiffness_coefficient_n_per_m1p5, dtype=float))
        shape = k.shape
        object.__setattr__(self, "stiffness_coefficient_n_per_m1p5", k)
        for name in ("damping_n_s_per_m", "preload_n"):
            value = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), shape).copy()
            object.__setattr__(self, name, value)
        if self.series_stiffness_n_per_m is not None:
            series = np.broadcast_to(np.asarray(self.series_stiffness_n_per_m, dtype=float), shape).copy()
            if not np.all((series > 0.0) & np.isfinite(series)):
                raise ValueError("series_stiffness_n_per_m must be finite and > 0")
            object.__setattr__(self, "series_stiffness_n_per_m", series)
        if self.damping_model not in CONTACT_DAMPING_MODELS:
            raise ValueError(f"damping_model must be one of {CONTACT_DAMPING_MODELS}, got {self.damping_model!r}")
        if not np.all((k > 0.0) & np.isfinite(k)):
            raise ValueError("stiffness_coefficient_n_per_m1p5 must be finite and > 0")
        if np.any(self.damping_n_s_per_m < 0.0) or np.any(self.preload_n < 0.0):
            raise ValueError("damping_n_s_per_m and preload_n must be >= 0")
        if self.damping_model == "hunt-crossley" and np.any((self.preload_n <= 0.0) & (self.damping_n_s_per_m > 0.0)):
            raise ValueError("hunt-crossley damping needs preload_n > 0 where damping_n_s_per_m > 0")

    @property
    def count(self) -> int:
        return int(self.stiffness_coefficient_n_per_m1p5.size)

    @property
    def contact_count(self) -> int:
        """The number of contacts (the harmonic balance's law protocol)."""
        return self.count

    @property
    def damped(self) -> bool:
        return bool(np.any(self.damping_n_s_per_m != 0.0))

    def elastic(self, approach_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F_e, dF_e/d delta) of every contact; ``approach_m`` broadcasts against (N,)."""
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        k = self.stiffness_coefficient_n_per_m1p5
        if self.series_stiffness_n_per_m is None:
            root = np.sqrt(delta)  # delta * root: 2.5x faster than root**3 (the HB's hot path)
            return k * (delta * root), (1.5 * k) * root
        k_l = self.series_stiffness_n_per_m
        d_h = series_hertz_approach_m(delta, k, k_l)
        root = np.sqrt(d_h)
        force = k * (d_h * root)
        hertz_tangent = (1.5 * k) * root
        with np.errstate(divide="ignore", invalid="ignore"):
            tangent = np.where(hertz_tangent > 0.0, hertz_tangent * k_l / (hertz_tangent + k_l), 0.0)
        return force, tangent

    def evaluate(
        self, approach_m: np.ndarray, rate_m_per_s: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(force, dF/d delta, dF/d delta') [N, N/m, N s/m], arrays broadcasting against (N,).

        Zero force and derivatives where the contact is open (``delta <= 0``) or
        the damped force would pull (the ``< >_+`` clip).  Without a rate the
        damping force is 0.
        """
        delta = np.asarray(approach_m, dtype=float)
        force_e, tangent = self.elastic(delta)
        if rate_m_per_s is None or not self.damped:
            on = delta > 0.0
            return np.where(on, force_e, 0.0), np.where(on, tangent, 0.0), np.zeros(np.broadcast(delta, force_e).shape)
        rate = np.asarray(rate_m_per_s, dtype=float)
        c = self.damping_n_s_per_m
        if self.damping_model == "viscous":
            force = force_e + c * rate
            d_delta, d_rate = tangent, np.broadcast_to(c, force.shape)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                a = np.where(self.preload_n > 0.0, c / self.preload_n, 0.0)
            factor = 1.0 + a * rate
            force = force_e * factor
            d_delta, d_rate = tangent * factor, force_e * a
        on = (delta > 0.0) & (force > 0.0)
        return np.where(on, force, 0.0), np.where(on, d_delta, 0.0), np.where(on, d_rate, 0.0)

    def force_n(self, approach_m: np.ndarray, rate_m_per_s: np.ndarray | None = None) -> np.ndarray:
        """The force alone (:meth:`evaluate`)."""
        return self.evaluate(approach_m, rate_m_per_s)[0]

    def potential_j(self, approach_m: np.ndarray) -> np.ndarray:
        """Elastic energy stored in every contact [J]: ``0.4 k <delta>_+^2.5``, plus
        ``F^2 / (2 k_L)`` in a series compliance."""
        delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
        k = self.stiffness_coefficient_n_per_m1p5
        if self.series_stiffness_n_per_m is None:
            return 0.4 * k * delta**2.5
        k_l = self.series_stiffness_n_per_m
        d_h = series_hertz_approach_m(delta, k, k_l)
        force = k * d_h**1.5
        return 0.4 * k * d_h**2.5 + 0.5 * force**2 / k_l


def series_hertz_approach_m(approach_m: np.ndarray, k: np.ndarray, series_stiffness_n_per_m: np.ndarray) -> np.ndarray:
    """Hertz part ``d_H`` of the approach of a Hertz contact in series with a linear spring.

    Solves ``g(d) = k d^1.5 + k_L d - k_L delta = 0`` on ``[0, delta]`` by Newton's
    method from ``d = min(delta, (k_L delta / k)^(2/3))``, where ``g >= 0``: g is
    increasing and convex, so the iterates decrease monotonically to the root
    (quadratic convergence; stops at a relative change of 1e-14).
    """
    delta = np.maximum(np.asarray(approach_m, dtype=float), 0.0)
    k = np.asarray(k, dtype=float)
    k_l = np.asarray(series_stiffness_n_per_m, dtype=float)
    d = np.minimum(delta, np.cbrt((k_l * delta / k) ** 2))
    for _ in range(60):
        root = np.sqrt(d)
        g = k * root**3 + k_l * (d - delta)
        slope = 1.5 * k * root + k_l
        step = g / slope
        d = np.clip(d - step, 0.0, delta)
        if np.all(np.abs(step) <= 1e-14 * np.maximum(delta, 1e-300)):
            break
    return d
