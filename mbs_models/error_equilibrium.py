"""Manufacturing errors in the harmonic balance: the static equilibrium of the nonlinear model.

The harmonic balance's contact system (:mod:`mbs_models.contact_system`) is written about a
preloaded state that the *share* imposes: every contact at the approach ``delta0`` of its
preload ``F0`` and the dead preload ``G^T F0`` in balance at ``q = 0``.  Its rollers are rigid
bodies, so that state is an equilibrium only for a share with equal loads on both sides of
every roller thread (uniform or two-bar); the three-body share, and the per-contact loads of
manufacturing errors, are not (:data:`mbs_models.contacts.THREE_BODY_NONLINEAR_REFUSAL`).

With errors the harmonic balance therefore solves the static equilibrium of the nonlinear
model itself:

1. **Nominal state.**  The design without errors, its ``three-body`` share replaced by the
   ``elastic`` (two-bar) share with the same loading (:func:`nonlinear_nominal_design`;
   with opposed flanks, whose two-bar share does not exist, the uniform one).  Its contact
   system gives ``K_s``, ``G``, the law ``F`` and the nominal approaches ``delta0``; the
   external static load is its dead preload ``f_ext = G^T F0`` (in balance at ``q = 0``
   without errors; ``K_s`` is linear, so measuring ``q`` from the nominal preloaded state
   changes nothing else).
2. **Gaps.**  Every contact row starts at ``delta0 - g``, ``g`` the error gap of that
   contact (:func:`mbs_models.manufacturing_errors.contact_gaps_m`, > 0 clearance; a lumped
   spring takes the mean gap of its threads; the study form's series spring the sum of the
   screw-side and nut-side gaps): :func:`contact_row_gaps_m`.
3. **Equilibrium.**  ``K_s q + G^T F(delta0 - lambda g + G q) = f_ext`` by Newton
   (:func:`mbs_models.steady_state.newton.newton_solve`) with continuation in ``lambda``
   from 0 (``q = 0`` exactly) to 1, the step halved where Newton fails
   (:func:`solve_error_equilibrium`).  The law is unilateral: a contact whose gap exceeds its
   approach carries nothing.  Converged when ``||residual|| <= 1e-9 ||f_ext||``.
4. **Re-centring.**  :func:`recentred_system`: the new ``delta0' = delta0 - g + G q*``,
   ``F0' = F(delta0')``, the static force ``G^T F0'`` (which balances ``q = 0`` exactly), the
   contact damping scaled with the tangent (``c = 2 zeta k_t / omega_ref`` per contact, the
   rule of :func:`mbs_models.contacts.contact_law_set`).  **Contacts open at the equilibrium
   are left out**: they carry nothing there, and the harmonic balance's open fraction and
   contact-loss force then measure the loss of the contacts that do carry load.  Their
   re-closure during vibration is not modelled; :attr:`ErrorEquilibrium.smallest_open_clearance_m`
   says how far the nearest one is from closing.

**What share this gives.**  The rigid-roller response of the model's own stiffness to the
errors, on top of the nominal two-bar share: NOT the three-body share of elastic rollers
that ``prsa stiffness`` and the linear model hold.  Without errors it is exactly the two-bar
harmonic-balance system (tested to round-off).  A uniform flank offset of one roller's thread
(``roller_flank_offset_um``) is a rigid motion of that roller along the contact normal, which
no carrier spring holds: it moves no load (tested).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import threadpoolctl

from contact_laws import ContactLawSet

from .linear import LinearModel
from .load_share import design_contact_gaps_m
from .manufacturing_errors import ManufacturingErrors
from .beam import DOF_PER_NODE
from .mesh import thread_groups
from .parameters import PRSADesign
from .steady_state import ContactSystem
from .steady_state.newton import NewtonOptions, newton_solve

__all__ = [
    "EQUILIBRIUM_RESIDUAL_TOLERANCE",
    "ErrorEquilibrium",
    "ErrorEquilibriumFailure",
    "check_loaded",
    "contact_row_gaps_m",
    "error_contact_system",
    "nonlinear_nominal_design",
    "recentred_system",
    "screw_axial_translation",
    "solve_error_equilibrium",
]

#: Largest relative static residual ``||K_s q + G^T F - f_ext|| / ||f_ext||`` accepted.
EQUILIBRIUM_RESIDUAL_TOLERANCE = 1e-9
#: Smallest continuation step in the error scale lambda before the solve gives up.
MIN_STEP = 2.0**-12


class ErrorEquilibriumFailure(RuntimeError):
    """The static equilibrium with the errors cannot be found (one-line reason)."""


def nonlinear_nominal_design(design: PRSADesign, arrangement: str = "single-flank",
                             roller_axial: str = "rigid") -> PRSADesign:
    """The nominal design of the nonlinear models (module docstring, step 1): no errors, and a
    ``three-body`` share replaced by the two-bar ``elastic`` one (the uniform one with opposed
    flanks); a ``uniform`` or ``elastic`` design keeps its share.  On axially elastic rollers
    (``roller_axial = "elastic"``, the harmonic balance's option, :mod:`mbs_models.roller_bars`)
    the three-body share is the model's own equilibrium and is kept: the errors' equilibrium
    then starts from the three-body share without errors."""
    share = design.load_share
    if share == "three-body" and roller_axial != "elastic":
        share = "uniform" if arrangement == "opposed-flanks" else "elastic"
    if share == design.load_share and design.errors.is_zero:
        return design
    return replace(design, errors=ManufacturingErrors(), load_share=share)


def contact_row_gaps_m(design: PRSADesign, model: LinearModel) -> np.ndarray:
    """The error gap of every contact row of ``model``'s contact system [m] (> 0 clearance).

    ``design`` holds the errors (:func:`mbs_models.load_share.design_contact_gaps_m`, shape
    (flanks, n, m), threads from the loaded end as the layout numbers them); ``model`` is the
    nominal model whose contact set gives each row's flank, roller and thread group.  Roller
    form: the screw-side rows, then the nut-side rows; study form: one series row per
    contact, the sum of its two gaps.  A lumped spring takes the mean gap of its threads.
    The lead errors are read where the model's contacts are (``model.options.phasing``:
    with ``"helical"`` shifted along the helix with the roller azimuth, as its contact points).
    """
    contacts = model.contacts
    count = contacts.count
    gaps = design_contact_gaps_m(design, model.options.preload_arrangement, model.options.phasing)
    study = model.options.form == "study"
    if gaps is None:
        return np.zeros(count if study else 2 * count)
    screw_gaps, nut_gaps = gaps
    groups = thread_groups(design.threads_per_roller, model.options.lumped_contacts)
    flank = np.zeros(count, dtype=int) if contacts.flank_index is None else np.asarray(contacts.flank_index)
    group = np.asarray(contacts.group_index)
    roller = np.asarray(contacts.roller_index)
    screw = np.array([screw_gaps[flank[k], roller[k], groups[group[k]]].mean() for k in range(count)])
    nut = np.array([nut_gaps[flank[k], roller[k], groups[group[k]]].mean() for k in range(count)])
    return screw + nut if study else np.concatenate([screw, nut])


@dataclass(frozen=True, eq=False)
class ErrorEquilibrium:
    """The static equilibrium of a contact system with per-contact gaps (SI units).

    Attributes
    ----------
    q_m : ndarray, shape (R,)
        Displacement from the nominal preloaded state.
    approach_m : ndarray, shape (n_c,)
        Approach of every contact row there, ``delta0 - g + G q``.
    force_n, tangent_n_per_m : ndarray, shape (n_c,)
        Force and tangent stiffness of every contact row there (0 where open).
    gaps_m : ndarray, shape (n_c,)
    relative_residual : float
        ``||K_s q + G^T F - f_ext|| / ||f_ext||``.
    steps : int
        Continuation steps taken in the error scale.
    support_load_n : float
        The extra axial force ``dP`` at the screw end that holds the contacts' axial load at
        its nominal value (force control; 0 under the dead load alone) [N].
    """

    q_m: np.ndarray
    approach_m: np.ndarray
    force_n: np.ndarray
    tangent_n_per_m: np.ndarray
    gaps_m: np.ndarray
    relative_residual: float
    steps: int
    support_load_n: float = 0.0

    @property
    def closed(self) -> np.ndarray:
        """True for every contact row closed (carrying load) at the equilibrium."""
        return self.approach_m > 0.0

    @property
    def open_count(self) -> int:
        return int(np.sum(~self.closed))

    @property
    def smallest_open_clearance_m(self) -> float | None:
        """Clearance of the open contact nearest to closing [m] (None: none open)."""
        return None if self.open_count == 0 else float(-self.approach_m[~self.closed].max())


def _contact_terms(system: ContactSystem, approach0: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(G^T F, G^T diag(k_t) G)`` at ``q`` with the contacts starting at ``approach0``."""
    force, stiffness, _ = system.law.evaluate((approach0 + system.gap_map @ q)[None, :])
    g = system.gap_map
    return g.T @ force[0], g.T @ (stiffness[0][:, None] * g)


def screw_axial_translation(model: LinearModel) -> np.ndarray:
    """The unit axial rigid translation of the screw on the free DOF of ``model``: ``d^T G^T F``
    is the axial force the contacts put on the screw [N]."""
    full = np.zeros(model.layout.total)
    full[2 : model.layout.screw_dofs : DOF_PER_NODE] = 1.0  # uz of every screw node
    return full[model.free]


def solve_error_equilibrium(system: ContactSystem, gaps_m: np.ndarray, *, axial_translation: np.ndarray | None = None,
                            load_point_row: np.ndarray | None = None, first_step: float = 0.25,
                            newton: NewtonOptions | None = None) -> ErrorEquilibrium:
    """``K_s q + G^T F(delta0 - g + G q) = G^T F0 (+ dP b)`` by Newton with continuation in the gaps.

    Parameters
    ----------
    system : ContactSystem
        The nominal system (its ``static_force_n`` is the external static load ``f_ext``).
    gaps_m : ndarray, shape (n_c,)
        Gap of every contact row (> 0 clearance, < 0 interference) [m].
    axial_translation, load_point_row : ndarray, shape (R,), optional
        Both or neither.  With them the axial load is **force-controlled**: the contacts'
        axial force on the screw ``d^T G^T F`` (``d = axial_translation``,
        :func:`screw_axial_translation`) is held at its nominal value by an extra axial
        force ``dP`` along ``b = load_point_row`` (the screw end), which the supports react,
        as the three-body share holds the design's load.  Without them the load is the dead
        load alone and the supports take part of any change in the contacts' total.
    first_step : float
        First continuation step in the error scale lambda in (0, 1].

    Raises
    ------
    ErrorEquilibriumFailure
        When Newton fails at a step below :data:`MIN_STEP`, or the residual stays above
        :data:`EQUILIBRIUM_RESIDUAL_TOLERANCE`; the message says where.
    """
    gaps = np.asarray(gaps_m, dtype=float)
    if gaps.shape != (system.contact_count,):
        raise ValueError(f"gaps_m has shape {gaps.shape}; allowed ({system.contact_count},)")
    if (axial_translation is None) != (load_point_row is None):
        raise ValueError("give both axial_translation and load_point_row, or neither")
    held = axial_translation is not None
    d = None if axial_translation is None else np.asarray(axial_translation, dtype=float)
    b = None if load_point_row is None else np.asarray(load_point_row, dtype=float)
    options = newton or NewtonOptions(residual_tolerance=1e-12, stagnation_tolerance=1e-10, max_iterations=60)
    r_count = system.coordinate_count
    f_ext = system.static_force_n
    f_scale = max(float(np.linalg.norm(f_ext)), 1e-300)
    k_s = system.stiffness_matrix
    _, k_c0 = _contact_terms(system, system.approach0_m, np.zeros(r_count))
    q_scale = max(f_scale / max(float(np.abs(k_s + k_c0).max()), 1e-300), 1e-300)
    axial0 = float(d @ f_ext) if d is not None else 0.0

    def residual(x: np.ndarray, approach0: np.ndarray, need_jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        q = x[:r_count] * q_scale
        force, k_c = _contact_terms(system, approach0, q)
        r = k_s @ q + force - f_ext
        if not held:
            return r / f_scale, ((k_s + k_c) * (q_scale / f_scale) if need_jacobian else None)
        assert d is not None and b is not None
        r = np.concatenate([r - x[r_count] * f_scale * b, [d @ force - axial0]]) / f_scale
        if not need_jacobian:
            return r, None
        jac = np.zeros((r_count + 1, r_count + 1))
        jac[:r_count, :r_count] = (k_s + k_c) * (q_scale / f_scale)
        jac[:r_count, r_count] = -b
        jac[r_count, :r_count] = (d @ k_c) * (q_scale / f_scale)
        return r, jac

    x = np.zeros(r_count + (1 if held else 0))
    done, step, steps = 0.0, float(first_step), 0
    solved = None
    while done < 1.0:
        target = min(1.0, done + step)
        approach0 = system.approach0_m - target * gaps

        def fun(z: np.ndarray, need_jacobian: bool, a0: np.ndarray = approach0) -> tuple[np.ndarray, np.ndarray | None]:
            return residual(z, a0, need_jacobian)

        with np.errstate(all="ignore"), threadpoolctl.threadpool_limits(1):  # small dense solves: one BLAS thread
            solved = newton_solve(fun, x, options)
        if solved.converged and np.all(np.isfinite(solved.x)):
            x, done, steps = solved.x, target, steps + 1
            step = min(2.0 * step, 1.0)
            continue
        step *= 0.5
        if step < MIN_STEP:
            raise ErrorEquilibriumFailure(
                f"no static equilibrium with the manufacturing errors beyond {100 * done:.3g} % of their size "
                f"({solved.message}); a body may have lost every loaded contact")
    q = x[:r_count] * q_scale
    extra = float(x[r_count] * f_scale) if held else 0.0
    approach = system.approach0_m - gaps + system.gap_map @ q
    force, tangent, _ = system.law.evaluate(approach[None, :])
    r, _ = residual(x, system.approach0_m - gaps, False)
    relative = float(np.linalg.norm(r))
    if not relative <= EQUILIBRIUM_RESIDUAL_TOLERANCE:
        raise ErrorEquilibriumFailure(f"the static equilibrium with the manufacturing errors holds only to "
                                      f"{relative:.2g} of the load (allowed <= {EQUILIBRIUM_RESIDUAL_TOLERANCE:g})")
    return ErrorEquilibrium(q, approach, force[0], tangent[0], gaps, relative, steps, extra)


def _recentred_law(law: ContactLawSet, nominal_approach_m: np.ndarray, keep: np.ndarray, force: np.ndarray,
                   tangent: np.ndarray) -> ContactLawSet:
    """The law of the kept contacts with the equilibrium's preloads, the contact damping
    scaled with the tangent (``c`` proportional to ``k_t``: :func:`mbs_models.contacts.contact_law_set`)."""
    _, nominal_tangent, _ = law.evaluate(np.asarray(nominal_approach_m)[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(nominal_tangent[0] > 0.0, tangent / nominal_tangent[0], 0.0)
    series = None if law.series_stiffness_n_per_m is None else law.series_stiffness_n_per_m[keep]
    return ContactLawSet(
        stiffness_coefficient_n_per_m1p5=law.stiffness_coefficient_n_per_m1p5[keep],
        damping_n_s_per_m=(law.damping_n_s_per_m * ratio)[keep],
        preload_n=force[keep],
        damping_model=law.damping_model,
        series_stiffness_n_per_m=series,
    )


def recentred_system(system: ContactSystem, equilibrium: ErrorEquilibrium) -> ContactSystem:
    """``system`` written about the equilibrium (module docstring, step 4): ``q`` measured from
    ``q*``, the open contacts left out, ``delta0' = delta0 - g + G q*``, the static force
    ``G^T F(delta0')``.  Without gaps it is ``system`` itself (to round-off)."""
    keep = equilibrium.closed
    gap = system.gap_map[keep]
    law = _recentred_law(system.law, system.approach0_m, keep, equilibrium.force_n, equilibrium.tangent_n_per_m)
    return replace(
        system,
        gap_map=gap,
        approach0_m=equilibrium.approach_m[keep],
        static_force_n=gap.T @ equilibrium.force_n[keep],
        law=law,
        friction=None if system.friction is None else system.friction.subset(keep),
    )


@dataclass(frozen=True, eq=False)
class ErrorContactSystem:
    """The harmonic balance's contact system of a design with errors, and its equilibrium."""

    system: ContactSystem
    equilibrium: ErrorEquilibrium | None


def error_contact_system(design: PRSADesign, model: LinearModel, nominal: ContactSystem) -> ErrorContactSystem:
    """The contact system of ``design`` (its errors) on ``nominal``, the contact system of
    ``model`` = the linear model of :func:`nonlinear_nominal_design`: re-centred at the
    equilibrium with the errors (``equilibrium`` None and ``nominal`` itself for a design
    without errors)."""
    if design.errors.is_zero:
        return ErrorContactSystem(nominal, None)
    gaps = contact_row_gaps_m(design, model)
    load_row = (np.array([0.0, 0.0, 1.0]) @ model.point_map(0.0))[model.free]
    equilibrium = solve_error_equilibrium(nominal, gaps, axial_translation=screw_axial_translation(model),
                                          load_point_row=load_row)
    check_loaded(model, equilibrium)
    return ErrorContactSystem(recentred_system(nominal, equilibrium), equilibrium)


def check_loaded(model: LinearModel, equilibrium: ErrorEquilibrium) -> None:
    """Raise :class:`ErrorEquilibriumFailure` when no contact, or no contact of some roller,
    is closed at ``equilibrium`` (a solve on ``model``'s contact system).  A roller with every
    contact open floats along the normal, where no carrier spring holds it: Newton's singular
    steps can still end at a small residual, so it is checked here."""
    if not np.any(equilibrium.closed):
        raise ErrorEquilibriumFailure("no static equilibrium with the manufacturing errors: they leave no contact "
                                      "carrying load")
    if model.options.form != "roller":
        return
    rows = np.concatenate([model.contacts.roller_index, model.contacts.roller_index])
    loaded = np.bincount(rows, weights=equilibrium.closed.astype(float), minlength=model.design.roller_count)
    floating = np.flatnonzero(loaded == 0)
    if floating.size:
        raise ErrorEquilibriumFailure(
            f"no static equilibrium with the manufacturing errors: roller {int(floating[0])} carries no load "
            f"({floating.size} roller(s) with every contact open: gaps larger than the approach); the nonlinear "
            "model has no stiffness for a floating roller")
