"""Reference systems of the steady-state package (tests, documentation, benchmarks).

* :func:`duffing_oscillator`: ``x'' + 2 zeta w0 x' + w0^2 x + gamma x^3 = A cos(Omega t)``;
* :func:`hertz_oscillator`: ``m x'' + c x' + k (delta0 + x)_+^1.5 = F0 + A cos(Omega t)``
  with the defaults of ``comparisons/studies/verify.py`` (1 kg, k = 1e10 N/m^1.5, F0 = 100 N,
  1 % damping at f0);
* :func:`synthetic_contact_system`: a random, reproducible stand-in for a reduced PRSA
  model (R modal coordinates, n_c preloaded unilateral Hertz contacts).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from .laws import CubicSpring, HuntCrossleyHertz, ViscousHertz
from .system import ContactSystem

LawName = Literal["viscous", "hunt-crossley"]


def duffing_oscillator(natural_rad_s: float = 1.0, damping_ratio: float = 0.02, cubic: float = 0.1) -> ContactSystem:
    """Duffing oscillator with unit mass: the cubic term is a bilateral 'contact' with ``delta = x``."""
    return ContactSystem(
        mass_matrix=[[1.0]],
        damping_matrix=[[2.0 * damping_ratio * natural_rad_s]],
        stiffness_matrix=[[natural_rad_s**2]],
        gap_map=[[1.0]],
        approach0_m=[0.0],
        static_force_n=[0.0],
        excitation_shape=[1.0],
        output_row=[1.0],
        law=CubicSpring([0.0], [cubic]),
    )


def hertz_preload_deflection_m(stiffness_n_per_m1p5: float, preload_n: float) -> float:
    """``delta0 = (F0 / k)^(2/3)`` [m]."""
    return (preload_n / stiffness_n_per_m1p5) ** (2.0 / 3.0)


def hertz_natural_rad_s(mass_kg: float, stiffness_n_per_m1p5: float, preload_n: float) -> float:
    """``w0 = sqrt(1.5 F0 / (m delta0))`` [rad/s] (tangent stiffness at the preload)."""
    return math.sqrt(1.5 * preload_n / (mass_kg * hertz_preload_deflection_m(stiffness_n_per_m1p5, preload_n)))


def hertz_oscillator(law: LawName = "viscous", mass_kg: float = 1.0, stiffness_n_per_m1p5: float = 1.0e10,
                     preload_n: float = 100.0, damping_ratio: float = 0.01) -> ContactSystem:
    """Mass on one preloaded Hertz contact; all damping in the contact law.

    ``c = 2 zeta m w0``; the Hunt-Crossley variant uses ``alpha = c / F0`` (same
    small-amplitude damping, :func:`.laws.hunt_crossley_alpha_s_per_m`).
    """
    delta0 = hertz_preload_deflection_m(stiffness_n_per_m1p5, preload_n)
    c = 2.0 * damping_ratio * mass_kg * hertz_natural_rad_s(mass_kg, stiffness_n_per_m1p5, preload_n)
    if law == "viscous":
        contact = ViscousHertz([stiffness_n_per_m1p5], [c])
    elif law == "hunt-crossley":
        contact = HuntCrossleyHertz.matching_viscous([stiffness_n_per_m1p5], [c], [delta0])
    else:
        raise ValueError(f"law = {law!r} is not allowed; allowed 'viscous' or 'hunt-crossley'")
    return ContactSystem([[mass_kg]], [[0.0]], [[0.0]], [[1.0]], [delta0], [preload_n], [1.0], [1.0], contact)


def synthetic_contact_system(coordinates: int = 20, contacts: int = 330, seed: int = 0, law: LawName = "viscous",
                             preload_n: float = 15.0, stiffness_n_per_m1p5: float = 3.0e9,
                             damping_ratio: float = 0.01) -> ContactSystem:
    """Random modal model on preloaded Hertz contacts (a stand-in for a reduced PRSA model).

    Unit modal masses, structural modes ``w_i`` spread over 2 pi (300 ... 6000) Hz, each
    contact's approach a random combination of three coordinates, every contact
    preloaded by ``preload_n`` with ``f_static = G^T F(delta0)`` (equilibrium at q = 0).
    Damping: modal ``damping_ratio`` on the structure, and contact dampers
    ``c = 2 zeta k_t / w_1`` (about ``damping_ratio`` at the first mode).  Excitation and
    output on coordinate 0.
    """
    rng = np.random.default_rng(seed)
    r, n_c = coordinates, contacts
    omega = 2.0 * np.pi * np.geomspace(300.0, 6000.0, r)
    mass = np.eye(r)
    gap = np.zeros((n_c, r))
    for i in range(n_c):
        columns = rng.choice(r, size=min(3, r), replace=False)
        gap[i, columns] = rng.normal(size=columns.size)
    gap /= np.linalg.norm(gap, axis=1, keepdims=True)
    k = np.full(n_c, stiffness_n_per_m1p5) * rng.uniform(0.7, 1.3, n_c)
    delta0 = (preload_n / k) ** (2.0 / 3.0)
    tangent = 1.5 * k * np.sqrt(delta0)
    contact_stiffness = gap.T @ (tangent[:, None] * gap)
    stiffness = np.diag(omega**2)
    w1 = math.sqrt(max(float(np.linalg.eigvalsh(stiffness + contact_stiffness)[0]), 1e-12))
    c = 2.0 * damping_ratio * tangent / w1
    damping = np.diag(2.0 * damping_ratio * omega)
    if law == "viscous":
        contact_law = ViscousHertz(k, c)
    elif law == "hunt-crossley":
        contact_law = HuntCrossleyHertz.matching_viscous(k, c, delta0)
    else:
        raise ValueError(f"law = {law!r} is not allowed; allowed 'viscous' or 'hunt-crossley'")
    static = gap.T @ (k * delta0**1.5)
    shape = np.zeros(r)
    shape[0] = 1.0
    return ContactSystem(mass, damping, stiffness, gap, delta0, static, shape, shape.copy(), contact_law)
