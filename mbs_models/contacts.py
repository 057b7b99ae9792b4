"""Thread-contact springs of a modelled PRSA, shared by the linear and Exudyn models.

Every engaged thread of every roller has a screw-side and a nut-side contact.  A
contact is a spring along the fixed normal ``n = cos(b) e_r + sin(b) e_z``:

* screw side: at the screw flank point ``p`` (radius r_s, axial position from
  :func:`contact_laws.contact_layout`, with the helical phase shift of the
  roller when ``options.phasing = "helical"``); approach
  ``delta_s = n . (u_screw(p) - u_roller(p))``;
* nut side: on the same line of action, at the nut pitch radius,
  ``q = p + (2 r_r / cos b) n``; approach ``delta_n = n . (u_roller(q) - u_nut(q))``.

Placing both on one line (through the centre of the roller's profile arc, which
lies on the roller axis) means a roller carries no couple under its thread
loads.  For rigid bodies the approach along n does not depend on where on the
line the spring is attached.  (Pairing each screw flank with the nut flank at the
same axial position would instead load each roller with a couple
``2 Q r_r sin b`` per thread; see ``docs/model.md``.)  With the nut on the
line of action the nut side carries the screw side's phase: the nut helix's own
phase at the roller, up to a roller-independent constant, for ``N_n = N_s``.

With ``preload_arrangement = "opposed-flanks"`` every contact has a twin on the
opposite flank at the same screw point with the normal mirrored in z,
``n' = cos(b) e_r - sin(b) e_z`` (its nut point ``p + (2 r_r / cos b) n'``); both
carry the preload.

Per-thread loads: :func:`mbs_models.load_share.thread_load_share` (uniform, the
two-bar elastic share of screw and nut bars on the model's own thread springs, i.e.
with the stiffness scale, or the three-body share with separate screw-side and
nut-side loads), so every contact has its own preload and tangent stiffness on each
side.

``design.tooth_compliance = "closed-form"``: the tooth and ring springs of
:func:`mbs_models.tooth_springs.tooth_springs` in series with each side's contact
(a lumped group: its threads' springs in parallel), on top of a ``series``
compliance's spring; the Hertz part keeps its own tangent.

With ``lumped_contacts = N`` the threads of each roller (and flank) are split into
N contiguous groups; a group's spring sits at the group's mean position (with
the roller's phase shift) with the summed tangent stiffness and preload (exact
for a uniform approach).

``options.compliance = "series"``: each side's tangent ``k_t = kappa k_H`` (kappa the
stiffness scale, k_H the physical Hertz tangent at the contact's preload) is split
into the physical Hertz contact in series with a linear spring
``k_L = kappa k_H / (1 - kappa)`` (``1/k_t = 1/k_H + 1/k_L``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from contact_laws import ContactLawSet, study_deflection_m

from .load_share import ThreadShare, thread_load_share
from .mesh import thread_groups
from .options import ModelOptions
from .parameters import PRSADesign
from .tooth_springs import tooth_springs


def hertz_coefficient_from_tangent(tangent_n_per_m: np.ndarray, preload_n: np.ndarray) -> np.ndarray:
    """Coefficient k of ``F = k delta^1.5`` with tangent ``k_t`` at force ``F0``.

    From ``k_t = 1.5 k^(2/3) F0^(1/3)``: ``k = (k_t / (1.5 F0^(1/3)))^1.5``.
    """
    return (np.asarray(tangent_n_per_m) / (1.5 * np.cbrt(np.asarray(preload_n)))) ** 1.5


def _series(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    """Two springs in series, ``(1/a + 1/b)^-1``; None is rigid."""
    if a is None:
        return b
    if b is None:
        return a
    return a * b / (a + b)


def _hertz_part(tangent: np.ndarray, linear: np.ndarray | None) -> np.ndarray:
    """Hertz tangent of a contact whose total tangent ``tangent`` includes ``linear`` in series."""
    return tangent if linear is None else 1.0 / (1.0 / tangent - 1.0 / linear)


@dataclass(frozen=True, eq=False)
class ContactSet:
    """All contact springs (per thread or lumped) of a model, SI units.

    Attributes
    ----------
    roller_index : ndarray of int, shape (N,)
    thread_count : ndarray of int, shape (N,)
        Number of engaged threads each spring stands for.
    z_m : ndarray, shape (N,)
        Axial position of the screw-side contact point.
    screw_points_m, nut_points_m, normals : ndarray, shape (N, 3)
    preload_n : ndarray, shape (N,)
        Normal force of each spring at the preload.
    screw_tangent_n_per_m, nut_tangent_n_per_m : ndarray, shape (N,)
        Tangent stiffness of each side at its preload (stiffness scale applied;
        with a series compliance, of the Hertz contact and the linear spring
        together).
    roller_centres_m : ndarray, shape (n, 3)
    roller_angles_rad : ndarray, shape (n,)
    flank_index : ndarray of int, shape (N,)
        0: the loaded flank (normal ``cos b e_r + sin b e_z``); 1: the opposed
        flank (normal mirrored in z).
    group_index : ndarray of int, shape (N,)
        Thread (or lumped group) index along the roller, from the low-z end.
    screw_linear_n_per_m, nut_linear_n_per_m : ndarray or None
        Linear spring in series with each side's Hertz contact (``compliance =
        "series"``, tooth springs); None: the compliance is inside the Hertz law.
    arrangement : {"single-flank", "opposed-flanks"}
    nut_preload_n : ndarray or None
        Normal force of each nut-side spring at the preload where it differs from the
        screw side's ``preload_n`` (the three-body share); None: the same.
    """

    roller_index: np.ndarray
    thread_count: np.ndarray
    z_m: np.ndarray
    screw_points_m: np.ndarray
    nut_points_m: np.ndarray
    normals: np.ndarray
    preload_n: np.ndarray
    screw_tangent_n_per_m: np.ndarray
    nut_tangent_n_per_m: np.ndarray
    roller_centres_m: np.ndarray
    roller_angles_rad: np.ndarray
    flank_index: np.ndarray | None = None
    group_index: np.ndarray | None = None
    screw_linear_n_per_m: np.ndarray | None = None
    nut_linear_n_per_m: np.ndarray | None = None
    arrangement: str = "single-flank"
    nut_preload_n: np.ndarray | None = None

    @property
    def nut_side_preload_n(self) -> np.ndarray:
        """Normal force of each nut-side spring at the preload [N]."""
        return self.preload_n if self.nut_preload_n is None else self.nut_preload_n

    @property
    def count(self) -> int:
        return int(self.z_m.size)

    @property
    def opposed_flanks(self) -> bool:
        return self.arrangement == "opposed-flanks"

    @property
    def series_tangent_n_per_m(self) -> np.ndarray:
        """Series tangent stiffness of each screw-nut pair [N/m]."""
        ks, kn = self.screw_tangent_n_per_m, self.nut_tangent_n_per_m
        total = ks + kn
        return ks * kn / np.where(total > 0.0, total, 1.0)  # both sides open: no spring

    # -- the Hertz parts and the linear springs in series ---------------------------------
    @property
    def screw_hertz_tangent_n_per_m(self) -> np.ndarray:
        """Tangent of the screw side's Hertz contact alone [N/m]."""
        return _hertz_part(self.screw_tangent_n_per_m, self.screw_linear_n_per_m)

    @property
    def nut_hertz_tangent_n_per_m(self) -> np.ndarray:
        return _hertz_part(self.nut_tangent_n_per_m, self.nut_linear_n_per_m)

    @property
    def series_hertz_tangent_n_per_m(self) -> np.ndarray:
        """Hertz part of the series screw-nut pair (the two Hertz contacts in series)."""
        return _series(self.screw_hertz_tangent_n_per_m, self.nut_hertz_tangent_n_per_m)  # type: ignore[return-value]

    @property
    def series_linear_n_per_m(self) -> np.ndarray | None:
        """Linear part of the series pair (both linear springs in series), or None."""
        return _series(self.screw_linear_n_per_m, self.nut_linear_n_per_m)

    @property
    def screw_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.screw_hertz_tangent_n_per_m, self.preload_n)

    @property
    def nut_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.nut_hertz_tangent_n_per_m, self.nut_side_preload_n)

    @property
    def series_coefficient_n_per_m1p5(self) -> np.ndarray:
        return hertz_coefficient_from_tangent(self.series_hertz_tangent_n_per_m, self.preload_n)

    @staticmethod
    def _opening(preload: np.ndarray, hertz: np.ndarray, linear: np.ndarray | None) -> np.ndarray:
        """Approach at the preload, from touching: ``1.5 F0 / k_H`` (+ ``F0 / k_L``)."""
        approach = 1.5 * preload / hertz
        return approach if linear is None else approach + preload / linear

    @property
    def screw_preload_deflection_m(self) -> np.ndarray:
        """Approach of the screw side at its preload [m]: ``1.5 F0 / k_t`` (Hertz law),
        ``1.5 F0 / k_H + F0 / k_L`` with a series compliance -- the approach by
        which the contact must open to lose contact."""
        return self._opening(self.preload_n, self.screw_hertz_tangent_n_per_m, self.screw_linear_n_per_m)

    @property
    def nut_preload_deflection_m(self) -> np.ndarray:
        return self._opening(self.nut_side_preload_n, self.nut_hertz_tangent_n_per_m, self.nut_linear_n_per_m)

    @property
    def series_preload_deflection_m(self) -> np.ndarray:
        """Approach of the series pair at its preload (screw + nut side) [m]."""
        return self.screw_preload_deflection_m + self.nut_preload_deflection_m


def _user_stiffness_factor(design: PRSADesign, options: ModelOptions) -> float:
    """Factor on the Hertz tangents that gives ``options.thread_stiffness_n_per_m`` (1 if not given)."""
    if options.thread_stiffness_n_per_m is None:
        return 1.0
    meshing = design.thread_meshing()
    q_ref = design.thread_normal_preload_n
    ks_ref = float(meshing.screw_side.tangent_stiffness_n_per_m(q_ref))
    kn_ref = float(meshing.nut_side.tangent_stiffness_n_per_m(q_ref))
    return options.thread_stiffness_n_per_m / (ks_ref * kn_ref / (ks_ref + kn_ref))


def modelled_design(design: PRSADesign, options: ModelOptions) -> PRSADesign:
    """The design as the model sees it: ``design.tooth_compliance`` replaced by a preset's
    own ``options.tooth`` (unless ``"design"``)."""
    if options.tooth == "design" or options.tooth == design.tooth_compliance:
        return design
    return replace(design, tooth_compliance=options.tooth)


def model_thread_share(design: PRSADesign, options: ModelOptions) -> ThreadShare:
    """The thread loads a model's contacts carry at the preload: the design's share on the
    model's own thread springs (stiffness scale and user stiffness applied), with the
    model's flank arrangement.  The one source of :func:`build_contacts` and of every
    table that reports the share of a model (``prsa study``)."""
    if options.preload_arrangement == "opposed-flanks" and design.load_share == "elastic":
        raise ValueError(
            "load_share = 'elastic' needs preload_arrangement = 'single-flank': opposed flanks preload each "
            "other thread by thread, no axial force flows along screw and nut and the share is uniform"
        )
    design = modelled_design(design, options)
    factor = _user_stiffness_factor(design, options)
    return thread_load_share(design, stiffness_scale=options.stiffness_scale * factor,
                             arrangement=options.preload_arrangement, phasing=options.phasing)


def build_contacts(design: PRSADesign, options: ModelOptions) -> ContactSet:
    """Contact springs of ``design`` as modelled by ``options``."""
    design = modelled_design(design, options)
    n, m = design.roller_count, design.threads_per_roller
    beta = design.contact_angle_rad
    meshing = design.thread_meshing()
    factor = _user_stiffness_factor(design, options)
    scale = options.stiffness_scale
    # per-thread normal loads from the model's own thread springs (scale and user stiffness applied)
    share = model_thread_share(design, options)

    layout = design.contact_layout(options.phasing, options.preload_arrangement)
    groups = thread_groups(m, options.lumped_contacts)
    group_of_thread = np.empty(m, dtype=int)
    for g, members in enumerate(groups):
        group_of_thread[members] = g
    per_roller = len(groups)
    families = layout.flank_families
    # one spring per (flank, roller, group), in the layout's order
    key = (layout.flank_index * n + layout.roller_index) * per_roller + group_of_thread[layout.thread_index]
    size = families * n * per_roller

    def total(values: np.ndarray) -> np.ndarray:
        return np.bincount(key, weights=values, minlength=size)

    count = np.bincount(key, minlength=size).astype(int)
    thread = layout.thread_index
    # every contact's loads: per thread, or per roller where the rollers differ (manufacturing
    # errors; an open contact has no load and no stiffness)
    q_thread, q_nut_thread = share.contact_loads_n(layout.flank_index, layout.roller_index, thread)
    ks_hertz = factor * np.asarray(meshing.screw_side.tangent_stiffness_n_per_m(q_thread))
    kn_hertz = factor * np.asarray(meshing.nut_side.tangent_stiffness_n_per_m(q_nut_thread))
    z = total(layout.points_m[:, 2]) / count
    preload = total(q_thread)
    ks = scale * total(ks_hertz)
    kn = scale * total(kn_hertz)
    screw_linear = nut_linear = None
    if options.compliance == "series":
        # 1/k_t = 1/k_H + 1/k_L with k_t = kappa k_H (the same ratio for every thread: the
        # sums over a lumped group keep it)
        screw_linear = ks / (1.0 - scale)
        nut_linear = kn / (1.0 - scale)
    teeth = tooth_springs(design)
    if teeth.active and scale != 1.0:
        raise ValueError(
            f"tooth_compliance = 'closed-form' with stiffness_scale = {scale:g}: a fitted stiffness scale already "
            "holds every compliance of the support path, teeth included, so the teeth would count twice; allowed: "
            "tooth_compliance = 'off' with a calibrated preset, or a preset with scale 1 (study, physical)"
        )
    if teeth.active:
        # the tooth springs of a group's threads in parallel, in series with the side
        screw_teeth = count * teeth.screw_side_n_per_m
        nut_teeth = count * teeth.nut_side_n_per_m
        with np.errstate(divide="ignore"):  # an open contact (k = 0) stays without stiffness
            ks = 1.0 / (1.0 / ks + 1.0 / screw_teeth)
            kn = 1.0 / (1.0 / kn + 1.0 / nut_teeth)
        screw_linear = screw_teeth if screw_linear is None else 1.0 / (1.0 / screw_linear + 1.0 / screw_teeth)
        nut_linear = nut_teeth if nut_linear is None else 1.0 / (1.0 / nut_linear + 1.0 / nut_teeth)
    first = np.searchsorted(key, np.arange(size)) if np.all(np.diff(key) >= 0) else None
    if first is None:
        raise RuntimeError("contact layout order is not flank, roller, thread")
    roller = layout.roller_index[first]
    normals = layout.normals[first]
    theta = layout.roller_angles_rad
    th = theta[roller]
    e_r = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=1)
    screw_points = design.screw_radius_m * e_r + z[:, None] * np.array([0.0, 0.0, 1.0])
    nut_points = screw_points + (2.0 * design.roller_radius_m / math.cos(beta)) * normals
    centres = np.stack(
        [
            (design.screw_radius_m + design.roller_radius_m) * np.cos(theta),
            (design.screw_radius_m + design.roller_radius_m) * np.sin(theta),
            np.full(n, design.nut_centre_m),
        ],
        axis=1,
    )
    return ContactSet(
        roller_index=roller,
        thread_count=count,
        z_m=z,
        screw_points_m=screw_points,
        nut_points_m=nut_points,
        normals=normals,
        preload_n=preload,
        screw_tangent_n_per_m=ks,
        nut_tangent_n_per_m=kn,
        roller_centres_m=centres,
        roller_angles_rad=theta,
        flank_index=layout.flank_index[first],
        group_index=group_of_thread[layout.thread_index[first]],
        screw_linear_n_per_m=screw_linear,
        nut_linear_n_per_m=nut_linear,
        arrangement=options.preload_arrangement,
        nut_preload_n=total(q_nut_thread) if share.sides_differ else None,
    )


#: Why the nonlinear models (Exudyn, harmonic balance) cannot take a three-body share.
THREE_BODY_NONLINEAR_REFUSAL = (
    "load_share = 'three-body' (or manufacturing errors) gives the contacts of a thread different preloads on "
    "the screw and the nut side, which the nonlinear models (Exudyn, harmonic balance) cannot hold on rigid "
    "rollers (roller_axial = 'rigid'): those are in equilibrium at the preload only with equal loads on both sides "
    "of every roller thread; allowed there: load_share = uniform or elastic, or axially elastic rollers "
    "(--roller-axial elastic, docs/model.md; the linear model and prsa stiffness take three-body either way)"
)


def nonlinear_model_refusal(design: PRSADesign, error_gaps: bool = False, roller_axial: str = "rigid") -> str | None:
    """Why the nonlinear models cannot be built for ``design`` (None: they can); the check a
    command makes before any work, the same rule as :func:`contact_law_set`.

    ``error_gaps``: the harmonic balance and the Exudyn time domain (``prsa hbm``,
    ``prsa frf``) take a three-body design *with manufacturing errors* through the static
    equilibrium of their own rigid-roller model on the two-bar share with the errors as gaps
    (:mod:`mbs_models.error_equilibrium`, :mod:`mbs_models.exudyn.error_gaps`); without errors
    that would be the two-bar share itself, so a three-body design without errors is refused
    there too (not silently run on another share).

    ``roller_axial`` (``ModelOptions.roller_axial``): with ``"elastic"`` rollers the three-body
    share is the model's own equilibrium (:mod:`mbs_models.roller_bars`), so the harmonic
    balance and the Exudyn model (:mod:`mbs_models.exudyn.roller_bars`) take it as it is; with manufacturing errors both go
    through the errors' equilibrium (``error_gaps``) from the three-body share without errors
    (:func:`mbs_models.error_equilibrium.nonlinear_nominal_design`); the track, without
    ``error_gaps``, refuses errors."""
    if design.load_share != "three-body":
        return None
    if roller_axial == "elastic" and design.errors.is_zero:
        return None
    if not error_gaps:
        return THREE_BODY_NONLINEAR_REFUSAL
    if not design.errors.is_zero:
        return None
    return (THREE_BODY_NONLINEAR_REFUSAL + "; prsa hbm and prsa frf take a three-body design with manufacturing errors "
            "([errors]) through the static equilibrium of their rigid-roller model on the two-bar share "
            "(docs/harmonic_balance.md)")


def contact_law_set(contacts: ContactSet, options: ModelOptions) -> ContactLawSet:
    """The nonlinear law of every contact spring of a model, in the models' order.

    Roller form: the screw sides of all contacts, then the nut sides; study form:
    one series spring per contact.  Hertz coefficients from the Hertz part of the
    tangent stiffness at the preload (:func:`hertz_coefficient_from_tangent`), the
    linear spring in series with a ``series`` compliance
    (``ContactLawSet.series_stiffness_n_per_m``), viscous coefficients from
    ``options.damping`` (``c = 2 zeta k_t / (2 pi f_ref)`` on the total tangent),
    the preload force of each spring, and ``options.damping.contact_damping_model``.
    The Exudyn vectorized contacts and the harmonic balance both evaluate this law.

    Sides with different preloads (the three-body share) need axially elastic rollers
    (``options.roller_axial = "elastic"``), on which that share is the model's equilibrium;
    each side's law then has its own preload.
    """
    if contacts.nut_preload_n is not None and not (options.form == "roller" and options.roller_axial == "elastic"):
        raise ValueError(THREE_BODY_NONLINEAR_REFUSAL)
    spec = options.damping
    if options.form == "study":
        tangent = contacts.series_tangent_n_per_m
        hertz = contacts.series_hertz_tangent_n_per_m
        linear = contacts.series_linear_n_per_m
        preload = contacts.preload_n
    else:
        tangent = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
        hertz = np.concatenate([contacts.screw_hertz_tangent_n_per_m, contacts.nut_hertz_tangent_n_per_m])
        linear = (
            None
            if contacts.screw_linear_n_per_m is None or contacts.nut_linear_n_per_m is None
            else np.concatenate([contacts.screw_linear_n_per_m, contacts.nut_linear_n_per_m])
        )
        preload = np.concatenate([contacts.preload_n, contacts.nut_side_preload_n])
    return ContactLawSet(
        stiffness_coefficient_n_per_m1p5=hertz_coefficient_from_tangent(hertz, preload),
        damping_n_s_per_m=spec.contact_damping_n_s_per_m(tangent),
        preload_n=preload,
        damping_model=spec.contact_damping_model,
        series_stiffness_n_per_m=linear,
    )


def study_literal_springs(design: PRSADesign, options: ModelOptions, thread_z_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The study's thread springs read literally (``spring_model = "study-literal"``).

    "At the locations corresponding to thread engagements (nodes 13 to 87) I
    added spring elements with stiffness K_H": one spring per engaged thread
    node, with the study's own K_H -- its deformation formula
    (:func:`contact_laws.study_deflection_m`, the exact Hertz approach times
    cos(beta)), the secant ``K_HS = F / delta_S`` and ``K_HN = F / delta_N`` in
    series, ``K_H = F / (delta_S + delta_N)`` at the thread's normal load -- times
    ``options.stiffness_scale`` (or ``options.thread_stiffness_n_per_m`` if given).
    The spring acts on the screw axis in x, y and z (the model applies it in each
    direction).  Returns (positions [m], stiffness [N/m]) per thread.
    """
    z = np.asarray(thread_z_m, dtype=float)
    if options.thread_stiffness_n_per_m is not None:
        k = np.full(z.size, options.thread_stiffness_n_per_m)
    else:
        meshing = design.thread_meshing()
        beta = design.contact_angle_rad
        q = design.thread_load_distribution(stiffness_scale=options.stiffness_scale).thread_normal_loads_n
        deflection = study_deflection_m(meshing.screw_side, q, beta) + study_deflection_m(meshing.nut_side, q, beta)
        k = q / deflection
    return z, options.stiffness_scale * k
