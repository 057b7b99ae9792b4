"""Friction at the thread contacts in ``prsa hbm``: the system with friction and the
amplitude-dependent damping it brings.

``prsa hbm --friction-coefficient MU [--friction-velocity V]`` adds the regularised
Coulomb law of :mod:`mbs_models.steady_state.friction` at every contact row of the
harmonic balance's system, with the slip directions of
:func:`mbs_models.contact_loss.contact_tangent_maps` (the flank's meridional and
circumferential tangents).  Along every branch the friction's dissipation per period
``E_f`` (from the AFT samples) gives an *equivalent damping ratio*

    zeta_f = E_f / (4 pi U),    U = Omega^2 (a^T M a + b^T M b) / 2,

``a``, ``b`` the cosine and sine coefficients of the first harmonic (``U`` the largest
kinetic energy of a single-mode first harmonic): for a viscous damper at resonance this
is exactly its damping ratio, for Coulomb friction it falls as 1 / amplitude (Den Hartog
1931; Krack & Gross 2019, sec. 2.3).  The same ratio of the rest of the damping (the
modal/Rayleigh matrix and the contacts' normal damping), ``zeta_c``, is given beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from contact_laws.materials import mindlin_stiffness_ratio
from mbs_models.contact_loss import contact_tangent_maps
from mbs_models.contact_system import contact_sides
from mbs_models.linear import LinearModel
from mbs_models.steady_state import (
    ContactFriction,
    ContactSystem,
    FourierBasis,
    dissipated_energy_j,
    hb_residual,
)
from mbs_models.steady_state.elastic_friction import ElasticCoulombFriction, hysteretic
from mbs_models.steady_state.friction import (
    FRICTION_COEFFICIENT_RANGE,
    REGULARISATION_VELOCITY_RANGE_M_PER_S,
)

#: Default regularisation velocity [m/s]: 0.1 mm/s, about 2 % of the slip velocity of a
#: 1 µm axial vibration at the axial mode (4.7 mm/s at 750 Hz), so the law is Coulomb's at
#: the studied amplitudes and viscous only below about 0.02 µm (docs/harmonic_balance.md).
DEFAULT_FRICTION_VELOCITY_M_PER_S = 1e-4
#: The friction laws (:mod:`mbs_models.steady_state.elastic_friction`, :mod:`mbs_models.steady_state.friction`).
FRICTION_LAWS = ("elastic-coulomb", "regularised-coulomb")
#: The default law: a stuck contact is a tangential spring (docs/harmonic_balance.md: the
#: regularised law turns the PRSA's stuck threads into dampers of zeta 2-10).
DEFAULT_FRICTION_LAW = "elastic-coulomb"

#: Below this sliding fraction anywhere on a branch the text warns that the contacts stick.
STICK_WARNING_SLIDING_FRACTION = 0.9

__all__ = [
    "DEFAULT_FRICTION_LAW",
    "DEFAULT_FRICTION_VELOCITY_M_PER_S",
    "FRICTION_COEFFICIENT_RANGE",
    "FRICTION_LAWS",
    "REGULARISATION_VELOCITY_RANGE_M_PER_S",
    "FrictionDamping",
    "branch_friction_damping",
    "check_friction",
    "friction_summary",
    "friction_text",
    "tangential_stiffness_n_per_m",
    "with_friction",
]


def check_friction(coefficient: float, velocity_m_per_s: float, law: str = DEFAULT_FRICTION_LAW,
                   stiffness_ratio: float | None = None) -> None:
    """Raise ValueError naming the parameter and its allowed range."""
    if law not in FRICTION_LAWS:
        raise ValueError(f"friction_law is {law!r}; allowed {', '.join(FRICTION_LAWS)}")
    if stiffness_ratio is not None and not (isinstance(stiffness_ratio, (int, float)) and math.isfinite(stiffness_ratio)
                                            and 0.0 < stiffness_ratio <= 10.0):
        raise ValueError(f"friction_stiffness_ratio is {stiffness_ratio!r}; allowed (0, 10] or None (Mindlin's)")
    lo, hi = FRICTION_COEFFICIENT_RANGE
    if not (isinstance(coefficient, (int, float)) and math.isfinite(coefficient) and lo <= coefficient <= hi):
        raise ValueError(f"friction_coefficient is {coefficient!r}; allowed [{lo}, {hi}]")
    lo_v, hi_v = REGULARISATION_VELOCITY_RANGE_M_PER_S
    if not (isinstance(velocity_m_per_s, (int, float)) and math.isfinite(velocity_m_per_s)
            and lo_v <= velocity_m_per_s <= hi_v):
        raise ValueError(f"friction_velocity_m_per_s is {velocity_m_per_s!r}; allowed [{lo_v:g}, {hi_v:g}] m/s")


def tangential_stiffness_n_per_m(system: ContactSystem, model: LinearModel, ratio: float | None = None) -> np.ndarray:
    """Per contact row the stuck contact's tangential stiffness: ``ratio`` (default the
    Mindlin ratio of the row's two materials, :func:`contact_laws.materials.mindlin_stiffness_ratio`) times the normal
    tangent stiffness of the row's law at its preload ``dF/ddelta(delta0)`` (the law as the
    model has it: a preset's stiffness scale and series compliance included)."""
    _, normal, _ = system.law.evaluate(system.approach0_m, np.zeros(system.contact_count))
    design = model.design
    if ratio is None:
        sides = contact_sides(model)
        screw = mindlin_stiffness_ratio(design.screw_material, design.roller_material)
        nut = mindlin_stiffness_ratio(design.roller_material, design.nut_material)
        factor = np.where(sides == "nut", nut, screw)  # the study form's series row: the screw side's
    else:
        factor = np.full(system.contact_count, float(ratio))
    return factor * np.asarray(normal, dtype=float)


def with_friction(system: ContactSystem, model: LinearModel, coefficient: float,
                  velocity_m_per_s: float = DEFAULT_FRICTION_VELOCITY_M_PER_S, law: str = DEFAULT_FRICTION_LAW,
                  stiffness_ratio: float | None = None) -> ContactSystem:
    """``system`` (the full contact system of ``model``, :func:`mbs_models.contact_system.contact_system`)
    with friction of coefficient mu at every contact row, by ``law`` (:data:`FRICTION_LAWS`);
    ``coefficient = 0`` returns it unchanged."""
    check_friction(coefficient, velocity_m_per_s, law, stiffness_ratio)
    if coefficient == 0.0:
        return system
    maps = contact_tangent_maps(model)[:, :, model.free]
    if maps.shape[1] != system.contact_count:  # pragma: no cover - a programming error
        raise RuntimeError(f"{maps.shape[1]} tangent rows for {system.contact_count} contacts")
    mu = np.full(system.contact_count, float(coefficient))
    if law == "elastic-coulomb":
        k_t = tangential_stiffness_n_per_m(system, model, stiffness_ratio)
        return replace(system, friction=ElasticCoulombFriction(maps, mu, k_t))
    return replace(system, friction=ContactFriction(maps, mu, float(velocity_m_per_s)))


@dataclass(frozen=True)
class FrictionDamping:
    """Per branch point: friction dissipation and equivalent damping ratios (SI).

    Attributes
    ----------
    dissipated_energy_j : ndarray
        ``E_f`` per period [J].
    damping_ratio : ndarray
        ``zeta_f`` (module docstring).
    other_damping_ratio : ndarray
        ``zeta_c``: the same ratio of the damping matrix and the contacts' normal damping.
    max_slip_velocity_m_per_s : ndarray
        The largest slip speed of any contact over the period [m/s].
    sliding_fraction : ndarray
        The share of the normal force (over contacts and the period) that slides: at the
        slip limit (elastic Coulomb), or in Coulomb's regime ``|v| > 10 v_e`` (regularised:
        the law within 0.5 % of ``mu N``; the rest is the regularisation's viscous "stick",
        with no tangential stiffness, :mod:`mbs_models.steady_state.friction`).
    """

    dissipated_energy_j: np.ndarray
    damping_ratio: np.ndarray
    other_damping_ratio: np.ndarray
    max_slip_velocity_m_per_s: np.ndarray
    sliding_fraction: np.ndarray
    law: str = DEFAULT_FRICTION_LAW

    def point(self, index: int) -> dict[str, float | None]:
        """The keys a branch point gains in JSON: ``friction_damping_ratio`` and ``sliding_fraction``."""
        zeta, sliding = float(self.damping_ratio[index]), float(self.sliding_fraction[index])
        return {"friction_damping_ratio": zeta if math.isfinite(zeta) else None,
                "sliding_fraction": sliding if math.isfinite(sliding) else None}

    def at(self, index: int) -> dict[str, float | None]:
        """Every quantity at one point (NaN, e.g. a ratio at zero response, as None)."""
        values = {"dissipated_energy_j": self.dissipated_energy_j[index],
                  "equivalent_damping_ratio": self.damping_ratio[index],
                  "other_damping_ratio": self.other_damping_ratio[index],
                  "max_slip_velocity_m_per_s": self.max_slip_velocity_m_per_s[index],
                  "sliding_fraction": self.sliding_fraction[index]}
        return {k: float(v) if math.isfinite(float(v)) else None for k, v in values.items()}


def point_friction_damping(system: ContactSystem, basis: FourierBasis, coefficients: np.ndarray, omega_rad_s: float,
                           force_amplitude_n: float) -> tuple[float, float, float, float, float]:
    """``(E_f, zeta_f, zeta_c, max slip speed, sliding fraction)`` of one HB solution
    (module docstring, :class:`FrictionDamping`)."""
    r = system.coordinate_count
    q = np.asarray(coefficients, dtype=float).reshape(basis.size, r)
    ev = hb_residual(system, basis, q.ravel(), omega_rad_s, force_amplitude_n, jacobian=False)
    samples = ev.samples
    period = 2.0 * math.pi / omega_rad_s
    a, b = q[1], q[2]
    m = system.mass_matrix
    energy = 0.5 * omega_rad_s**2 * float(a @ m @ a + b @ m @ b)
    elastic, _, _ = system.law.evaluate(samples.approach_m, np.zeros_like(samples.approach_m))
    elastic = np.asarray(elastic, dtype=float)
    if samples.friction_force_n is None or samples.slip_m_per_s is None or system.friction is None:
        e_f, slip, sliding = 0.0, 0.0, math.nan
    else:
        e_f = dissipated_energy_j(samples.friction_force_n, samples.slip_m_per_s, period)
        speed = np.sqrt(samples.slip_m_per_s[0] ** 2 + samples.slip_m_per_s[1] ** 2)
        slip = float(speed.max())
        total = float(np.sum(elastic))
        if system.friction.hysteretic:  # Jenkins: at the slip limit
            limit = system.friction.coefficient * np.maximum(elastic, 0.0)
            fast = (np.hypot(*samples.friction_force_n) >= limit * (1.0 - 1e-9)) & (limit > 0.0)
        else:
            fast = speed > 10.0 * system.friction.regularisation_velocity_m_per_s
        sliding = float(np.sum(elastic[fast]) / total) if total > 0.0 else math.nan
    # the rest: velocity . (C v + G^T F_damping) over the period
    velocity = omega_rad_s * (basis.synthesis @ (basis.derivative @ q))  # (N_t, R)
    damping_force = samples.force_n - elastic  # the law's rate part (and its jumps)
    power = np.einsum("nr,rs,ns->n", velocity, system.damping_matrix, velocity) + np.sum(
        damping_force * samples.rate_m_per_s, axis=1)
    e_c = float(np.mean(power) * period)
    if energy <= 0.0:
        return e_f, math.nan, math.nan, slip, sliding
    return e_f, e_f / (4.0 * math.pi * energy), e_c / (4.0 * math.pi * energy), slip, sliding


def branch_friction_damping(system: ContactSystem, branch: Any) -> FrictionDamping | None:
    """:class:`FrictionDamping` at every point of an HB ``branch`` of ``system``; None without friction."""
    if system.friction is None:
        return None
    basis = FourierBasis.build(branch.harmonics, branch.time_samples)
    rows = [point_friction_damping(system, basis, q, w, branch.force_amplitude_n)
            for q, w in zip(branch.coefficients, branch.omega_rad_s)]
    values = np.array(rows, dtype=float).reshape(-1, 5)
    law = "elastic-coulomb" if system.friction.hysteretic else "regularised-coulomb"
    return FrictionDamping(*(values[:, k] for k in range(5)), law=law)


def friction_summary(hb: Any, damping: FrictionDamping) -> dict[str, Any]:
    """JSON of a branch's friction: the equivalent damping at its (stable) peak and its range."""
    peak = hb.branch.peak
    index = None
    if peak is not None and hb.branch.omega_rad_s.size:
        index = int(np.argmin(np.abs(hb.frequency_hz - peak.frequency_hz)
                              + np.abs(hb.response_amplitude_m - peak.response_amplitude) * 1e9))
    finite = damping.damping_ratio[np.isfinite(damping.damping_ratio)]
    return {
        "law": damping.law,
        "at_peak": None if index is None else {"frequency_hz": float(hb.frequency_hz[index]),
                                               "response_amplitude_um": 1e6 * float(hb.response_amplitude_m[index]),
                                               **damping.at(index)},
        "equivalent_damping_ratio_range": [float(finite.min()), float(finite.max())] if finite.size else None,
        "smallest_sliding_fraction": (float(np.nanmin(damping.sliding_fraction))
                                      if np.any(np.isfinite(damping.sliding_fraction)) else None),
    }


def _g(value: float | None, digits: int = 4, scale: float = 1.0) -> str:
    """``value * scale`` in ``digits`` significant digits; "–" for None; round-off (< 1e-12) as 0."""
    if value is None:
        return "–"
    value *= scale
    return "0" if abs(value) < 1e-12 * scale else f"{value:.{digits}g}"


def friction_text(hb: Any) -> str:
    """One line of a branch's friction damping (``prsa hbm`` text)."""
    assert hb.friction is not None
    summary = friction_summary(hb, hb.friction)
    peak = summary["at_peak"]
    span = summary["equivalent_damping_ratio_range"]
    sliding = summary["smallest_sliding_fraction"]
    at_peak = "no peak" if peak is None else (
        f"at the peak ({peak['frequency_hz']:.2f} Hz) zeta_f = {_g(peak['equivalent_damping_ratio'])} (other "
        f"damping {_g(peak['other_damping_ratio'])}), {_g(peak['dissipated_energy_j'], scale=1e3)} mJ per period, "
        f"{_g(peak['sliding_fraction'], 3, 100.0)} % of the normal force sliding, slip speed up to "
        f"{_g(peak['max_slip_velocity_m_per_s'], 3, 1e3)} mm/s")
    along = "" if span is None else f"; zeta_f {_g(span[0], 3)}–{_g(span[1], 3)} along the branch"
    regularised = hb.friction.law == "regularised-coulomb"
    stick = ("" if sliding is None or sliding >= STICK_WARNING_SLIDING_FRACTION or not regularised else
             f"; WARNING: down to {100 * sliding:.0f} % of the normal force slides: the rest sticks, where the "
             "regularised law is a viscous damper mu N / v_e with no tangential stiffness (not physical there)")
    return f"friction ({damping_law_text(hb.friction.law)}): {at_peak}{along}{stick}"


def damping_law_text(law: str) -> str:
    return "elastic Coulomb, Jenkins" if law == "elastic-coulomb" else "regularised Coulomb"


def stuck_linear_hz(system: ContactSystem, mode_shape: np.ndarray) -> float | None:
    """The linear frequency [Hz] of the mode with every contact stuck (elastic Coulomb,
    :func:`stuck_stiffness`) that is most like ``mode_shape`` (the frictionless analysed mode;
    largest mass-weighted MAC); None for the regularised law (no stuck stiffness)."""
    import scipy.linalg

    if not hysteretic(system.friction):
        return None
    stuck = stuck_stiffness(system)
    m = system.mass_matrix
    omega2, shapes = scipy.linalg.eigh(0.5 * (stuck + stuck.T), m)
    weight = np.abs(shapes.T @ (m @ mode_shape)) ** 2 / float(mode_shape @ m @ mode_shape)
    index = int(np.argmax(weight))
    return float(math.sqrt(max(omega2[index], 0.0)) / (2.0 * math.pi))


def friction_band_hz(plan: Any, stuck_hz: float | None) -> tuple[float, float]:
    """The HB band of a mode with friction: the frictionless plan's band, its upper end raised
    so that it holds the stuck mode with the same relative margin (the response moves from the
    stuck towards the sliding frequency as the force grows)."""
    if stuck_hz is None or stuck_hz <= plan.high_hz:
        return plan.low_hz, plan.high_hz
    return plan.low_hz, stuck_hz * plan.high_hz / plan.linear_hz


def friction_facts_text(facts: dict[str, Any] | None) -> list[str]:
    """The line under a mode's heading: its stuck frequency and the band the HB covers."""
    if not facts or facts.get("stuck_linear_hz") is None:
        return []
    band = facts.get("band_hz")
    covered = "" if band is None else f"; with friction the band runs {band[0]:.1f}–{band[1]:.1f} Hz"
    return [f"    every contact stuck: linear {facts['stuck_linear_hz']:.2f} Hz{covered}"]


def stuck_stiffness(system: ContactSystem) -> np.ndarray:
    """``K_t + sum_a T_a^T diag(k_t) T_a`` at the preloaded state: every contact stuck (elastic Coulomb)."""
    from mbs_models.contact_system import tangent_matrices

    friction = system.friction
    k, _ = tangent_matrices(system)
    if not hysteretic(friction):
        return k
    maps, k_t = friction.tangent_maps, friction.tangential_stiffness_n_per_m
    return k + sum(maps[a].T @ (k_t[:, None] * maps[a]) for a in range(2))


def friction_reduction(full: ContactSystem, modes: int, model: LinearModel) -> Any:
    """The reduction of a system with elastic-Coulomb friction: the frictionless basis of
    :func:`mbs_models.contact_system.reduce_contact_system` *enriched* with the lowest
    ``modes`` modes (and static corrections) of the stuck system (:func:`stuck_stiffness`),
    so that both ends of the stick-slip range are represented; the coordinates are the
    frictionless tangent system's modes in the enriched space (labelled).  With the
    regularised law (no stuck stiffness), the frictionless reduction itself."""
    import scipy.linalg

    from mbs_models.contact_system import (
        ReducedContactSystem,
        project_contact_system,
        reduce_contact_system,
        reduced_mode_labels,
        tangent_matrices,
    )
    from mbs_models.reduction import Reduction, modal_reduction

    plain = reduce_contact_system(full, modes, model=model)
    if not hysteretic(full.friction):
        return plain
    loads = np.stack([full.excitation_shape, full.output_row], axis=1)
    stuck = modal_reduction(full.mass_matrix, stuck_stiffness(full), plain.reduction.normal_modes, static_loads=loads)
    candidates = np.hstack([plain.reduction.basis, stuck.basis])
    m, (k, c) = full.mass_matrix, tangent_matrices(full)
    gram = candidates.T @ m @ candidates
    values, vectors = scipy.linalg.eigh(0.5 * (gram + gram.T))
    keep = values > 1e-10 * values.max()
    orthonormal = candidates @ (vectors[:, keep] / np.sqrt(values[keep]))
    k_r = orthonormal.T @ k @ orthonormal
    omega2, shapes = scipy.linalg.eigh(0.5 * (k_r + k_r.T))
    basis = orthonormal @ shapes
    reduction = Reduction(basis, basis.T @ m @ basis, basis.T @ k @ basis, basis.T @ c @ basis, "modal+stuck",
                          plain.reduction.normal_modes + stuck.normal_modes, basis.shape[1] - plain.reduction.normal_modes
                          - stuck.normal_modes, np.sqrt(np.maximum(omega2, 0.0)) / (2.0 * math.pi))
    return ReducedContactSystem(project_contact_system(full, basis), reduction, modes, reduced_mode_labels(model, reduction))
