"""How a design's axial load is shared by its threads: uniform, two-bar or three-body.

:func:`thread_load_share` is the one entry point every model and table uses.  It reads
``design.load_share``:

* ``uniform``: every contact ``Q = F / (n m sin b)`` (the study's assumption);
* ``elastic``: the two-bar model, screw and nut as axial bars joined at each thread by the
  screw-side and nut-side Hertz contacts in series, each roller thread a massless link
  (:func:`contact_laws.load_distribution.thread_load_distribution`);
* ``three-body``: screw, rollers and nut as axial bars with separate screw-side and
  nut-side contacts at every thread (:func:`contact_laws.three_body.three_body_load_distribution`).
  The roller is a bar of its root section (:func:`roller_root_radius_m`), so the
  screw-side and nut-side loads of a thread differ.  As the roller section goes to zero it
  becomes the two-bar model (docs/three_body.md).

Manufacturing errors (``design.errors``, :mod:`mbs_models.manufacturing_errors`) are per-contact
gaps, which only the three-body share holds: :func:`three_body_from_design` adds them
(:func:`design_contact_gaps_m`) to the gaps it is given, and :func:`thread_load_share` refuses
a design with errors under the ``uniform`` or ``elastic`` share (:class:`ParameterError` naming
``load_share``) rather than silently computing the nominal share.

Every share can carry the linear tooth and ring springs of the design
(``design.tooth_compliance = "closed-form"``, :func:`mbs_models.tooth_springs.tooth_springs`)
in series with each Hertz contact, and a stiffness scale kappa (coefficient times
``kappa**1.5``: the thread springs of a model with that scale).  The result says the
normal load of one roller's contact at every thread on each side
(:attr:`ThreadShare.screw_side_normal_loads_n`, :attr:`ThreadShare.nut_side_normal_loads_n`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact_laws.assembly import PRELOAD_ARRANGEMENTS
from contact_laws.chain import series_stiffness_n_per_m
from contact_laws.load_distribution import (
    HertzThreadLaw,
    ThreadLoadDistribution,
    thread_load_distribution,
    uniform_thread_loads,
)
from contact_laws.three_body import SeriesSpringLaw, ThreeBodyLoadDistribution, three_body_load_distribution

from .manufacturing_errors import contact_gaps_m
from .parameter_ranges import ParameterError
from .parameters import PRSADesign
from .tooth_springs import tooth_springs


def roller_root_radius_m(design: PRSADesign) -> float:
    """Root radius of the roller thread, ``r_r - (P / 4) tan(beta)`` [m].

    A sharp-V thread whose flanks make the angle beta with the axis (flank normal
    ``cos b e_r + sin b e_z``, the project's convention) has the depth
    ``H = (P / 2) tan(beta)`` (its flank length is then ``P / (2 cos b)``,
    :func:`contact_laws.flank_length_m`); the pitch radius r_r lies at half depth, where
    tooth and groove are equally wide, so the root is ``H / 2`` below it.  Table 1:
    3.5 mm - 0.1 mm = 3.4 mm.
    """
    depth = 0.5 * design.thread_pitch_m * math.tan(design.contact_angle_rad)
    root = design.roller_radius_m - 0.5 * depth
    if not root > 0.0:
        raise ValueError(
            f"roller root radius {root * 1e3:.4g} mm is not positive: the thread depth (P/2) tan(beta) = "
            f"{depth * 1e3:.4g} mm is deeper than the roller radius; allowed roller_radius_m > {0.5 * depth * 1e3:.4g} mm"
        )
    return root


def roller_root_axial_stiffness_n(design: PRSADesign) -> float:
    """Axial rigidity of one roller, ``E_r pi r_root^2`` [N] (:func:`roller_root_radius_m`)."""
    return design.roller_material.youngs_modulus_pa * math.pi * roller_root_radius_m(design) ** 2


@dataclass(frozen=True, eq=False)
class ThreadShare:
    """The share of an axial load among the threads, per side (SI units).

    Attributes
    ----------
    load_share : {"uniform", "elastic", "three-body"}
    axial_load_n : float
    screw_side_normal_loads_n, nut_side_normal_loads_n : ndarray, shape (m,)
        Normal load of one roller's loaded-flank contact at each thread, from the loaded
        end [N] (the mean over the rollers; the rollers are equal without errors).
    two_bar : ThreadLoadDistribution or None
        The uniform or two-bar solution (``uniform``, ``elastic``).
    three_body : ThreeBodyLoadDistribution or None
        The three-body solution (``three-body``).
    """

    load_share: str
    axial_load_n: float
    screw_side_normal_loads_n: np.ndarray
    nut_side_normal_loads_n: np.ndarray
    two_bar: ThreadLoadDistribution | None = None
    three_body: ThreeBodyLoadDistribution | None = None

    def contact_loads_n(self, flank_index: np.ndarray, roller_index: np.ndarray,
                        thread_index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normal loads (screw side, nut side) of the contacts at ``(flank, roller, thread)`` [N].

        The solved per-roller loads of a three-body share whose rollers differ (manufacturing
        errors: solved roller by roller); otherwise the per-thread loads above (every roller
        and flank alike), as the models always took them."""
        solved = self.three_body
        if solved is not None and not solved.lumped:
            flank = np.minimum(np.asarray(flank_index), solved.screw_side_normal_loads_n.shape[0] - 1)
            return (solved.screw_side_normal_loads_n[flank, roller_index, thread_index],
                    solved.nut_side_normal_loads_n[flank, roller_index, thread_index])
        return self.screw_side_normal_loads_n[thread_index], self.nut_side_normal_loads_n[thread_index]

    @property
    def sides_differ(self) -> bool:
        """True when the screw-side and nut-side loads of a thread are not the same."""
        return not np.allclose(self.screw_side_normal_loads_n, self.nut_side_normal_loads_n, rtol=1e-12, atol=0.0)

    @property
    def screw_side_load_ratio_max_to_mean(self) -> float:
        if self.two_bar is not None:
            return self.two_bar.load_ratio_max_to_mean
        loads = self.screw_side_normal_loads_n
        return float(loads.max() / loads.mean())

    @property
    def nut_side_load_ratio_max_to_mean(self) -> float:
        loads = self.nut_side_normal_loads_n
        return float(loads.max() / loads.mean())


def _laws(design: PRSADesign, stiffness_scale: float) -> tuple[HertzThreadLaw, HertzThreadLaw]:
    meshing = design.thread_meshing()
    factor = stiffness_scale**1.5
    return (
        HertzThreadLaw(meshing.screw_side.stiffness_coefficient_n_per_m1p5 * factor),
        HertzThreadLaw(meshing.nut_side.stiffness_coefficient_n_per_m1p5 * factor),
    )


def design_contact_gaps_m(design: PRSADesign, arrangement: str = "single-flank",
                          phasing: str = "off") -> tuple[np.ndarray, np.ndarray] | None:
    """The design's manufacturing errors as per-contact gaps (screw side, nut side), each of
    shape (flanks, n, m) [m] (:func:`mbs_models.manufacturing_errors.contact_gaps_m`); ``None``
    for a design without errors.  ``phasing = "helical"`` reads the lead errors where each
    roller meets the screw and nut helix (``ModelOptions.phasing``; docs/tolerance.md)."""
    if design.errors.is_zero:
        return None
    return contact_gaps_m(
        design.errors, roller_count=design.roller_count, thread_count=design.threads_per_roller,
        pitch_m=design.thread_pitch_m, contact_angle_rad=design.contact_angle_rad,
        first_roller_angle_rad=design.first_roller_angle_rad, screw_starts=design.screw_starts,
        nut_starts=design.nut_starts, flanks=2 if arrangement == "opposed-flanks" else 1, phasing=phasing,
    )


def _with_gaps(errors: np.ndarray | None, given: np.ndarray | None) -> np.ndarray | None:
    """The errors' gaps (flanks, n, m) plus the given ones ((n, m): the loaded flank, or (flanks, n, m))."""
    if errors is None or given is None:
        return given if errors is None else errors
    out = errors.copy()
    g = np.asarray(given, dtype=float)
    if g.shape == out.shape[1:]:
        out[0] += g
    elif g.shape == out.shape:
        out += g
    else:
        raise ValueError(f"gap array of shape {g.shape}; allowed {out.shape[1:]} or {out.shape}")
    return out


def three_body_from_design(
    design: PRSADesign,
    axial_load_n: float | None = None,
    loading: str | None = None,
    tooth_series: float | tuple[float, float] | None = None,
    arrangement: str = "single-flank",
    screw_side_gap_m: np.ndarray | None = None,
    nut_side_gap_m: np.ndarray | None = None,
    roller_axial_stiffness_n: float | None = None,
    stiffness_scale: float = 1.0,
    lumped: bool | None = None,
    tolerance: float = 1e-12,
    max_iterations: int = 100,
    opposed_flank_preload_n: float | None = None,
    *,
    nut_held_at: str = "end-thread",
    nut_contacts: str = "at-threads",
    roller_rocking: str = "held",
    phasing: str = "off",
) -> ThreeBodyLoadDistribution:
    """:func:`contact_laws.three_body.three_body_load_distribution` of a design.

    ``m = threads_per_roller``, ``P = thread_pitch_m``, ``EA_s = screw_axial_stiffness_n``,
    ``EA_n = nut_axial_stiffness_n``, ``EA_r`` of the roller's root section (unless given),
    n rollers, beta, ``loading`` (default ``design.loading``); the screw-side and nut-side
    Hertz contacts of ``thread_meshing()`` as two laws (coefficients times
    ``stiffness_scale**1.5``), in series with the linear springs ``tooth_series`` [N/m per
    contact, along its normal]: one value for both sides or (screw side, nut side); None:
    the design's tooth springs (:func:`mbs_models.tooth_springs.tooth_springs`, infinitely
    stiff with ``tooth_compliance = "off"``).  Opposed flanks: both flanks preloaded against
    each other with ``opposed_flank_preload_n`` (default ``design.thread_normal_preload_n``)
    each, ``axial_load_n`` the external load on top.  The gaps of the design's manufacturing
    errors (:func:`design_contact_gaps_m`) are added to ``screw_side_gap_m`` and
    ``nut_side_gap_m``; with errors the rollers differ and are solved one by one.  ``phasing``
    (``"off"``, the default layout, or ``"helical"``) says where each roller meets the screw and
    nut helix when the lead errors are read (:func:`mbs_models.manufacturing_errors.contact_gaps_m`).

    The nut's and the rollers' geometry (named options; the defaults are the zone model of
    docs/three_body.md, docs/stiffness_chain.md says what each changes):

    * ``nut_held_at``: ``"end-thread"`` (the nut held at the end thread's node) or
      ``"face"`` (held at the design's nut face, :func:`nut_face_distance_m`: the nut body
      between the zone and that face becomes part of the solved model);
    * ``nut_contacts``: ``"at-threads"`` (each nut-side contact at its thread's axial
      position) or ``"line-of-action"`` (on the screw-side contact's line of action,
      ``2 r_r tan(b)`` further along +z, as in the project's contact kinematics,
      :mod:`mbs_models.contacts`; needs ``nut_held_at = "face"``);
    * ``roller_rocking``: ``"held"`` or ``"free"`` (each roller's rigid rotation in its
      axial plane, held only by its threads, as in the linear FE model, whose carrier does
      not hold it: :func:`mbs_models.linear._carrier_springs`).
    """
    if arrangement not in PRELOAD_ARRANGEMENTS:
        raise ValueError(f"arrangement = {arrangement!r} is unknown; allowed {', '.join(PRELOAD_ARRANGEMENTS)}")
    error_gaps = design_contact_gaps_m(design, arrangement, phasing)
    if error_gaps is not None:
        screw_side_gap_m = _with_gaps(error_gaps[0], screw_side_gap_m)
        nut_side_gap_m = _with_gaps(error_gaps[1], nut_side_gap_m)
    load = design.axial_preload_n if axial_load_n is None else float(axial_load_n)
    screw_law, nut_law = _laws(design, stiffness_scale)
    if tooth_series is None:
        springs = tooth_springs(design)
        k_ls, k_ln = springs.screw_side_n_per_m, springs.nut_side_n_per_m
    elif np.ndim(tooth_series) == 0:
        k_ls = k_ln = float(tooth_series)  # type: ignore[arg-type]
    else:
        k_ls, k_ln = (float(v) for v in tooth_series)  # type: ignore[union-attr]
    ea_r = roller_root_axial_stiffness_n(design) if roller_axial_stiffness_n is None else roller_axial_stiffness_n
    preload = design.thread_normal_preload_n if opposed_flank_preload_n is None else opposed_flank_preload_n
    loading = design.loading if loading is None else loading
    face = nut_face_distance_m(design, loading, nut_held_at, nut_contacts, arrangement)
    return three_body_load_distribution(
        load,
        design.threads_per_roller,
        design.thread_pitch_m,
        design.screw_axial_stiffness_n,
        design.nut_axial_stiffness_n,
        ea_r,
        design.roller_count,
        screw_law,
        nut_law,
        design.contact_angle_rad,
        loading=loading,  # type: ignore[arg-type]
        screw_side_series_stiffness_n_per_m=k_ls,
        nut_side_series_stiffness_n_per_m=k_ln,
        screw_side_gap_m=screw_side_gap_m,
        nut_side_gap_m=nut_side_gap_m,
        opposed_flank_preload_n=preload if arrangement == "opposed-flanks" else None,
        lumped=lumped,
        tolerance=tolerance,
        max_iterations=max_iterations,
        nut_face_distance_m=face,
        roller_rocking=roller_rocking,  # type: ignore[arg-type]
    )


#: Where the three-body model holds the nut (:func:`three_body_from_design`).
NUT_HELD_AT = ("end-thread", "face")
#: Where the nut-side contacts sit along the nut (:func:`three_body_from_design`).
NUT_CONTACTS = ("at-threads", "line-of-action")


def nut_contact_offset_m(design: PRSADesign) -> float:
    """Axial offset of a nut-side contact from its thread on the line of action,
    ``2 r_r tan(b)`` towards +z [m] (Table 1: 7 mm; :mod:`mbs_models.contacts` puts the
    nut point at ``p + (2 r_r / cos b) n``)."""
    return 2.0 * design.roller_radius_m * math.tan(design.contact_angle_rad)


def nut_face_distance_m(design: PRSADesign, loading: str | None = None, nut_held_at: str = "end-thread",
                        nut_contacts: str = "at-threads", arrangement: str = "single-flank") -> float:
    """Length of nut between the nut-side contact at the held end and the held face [m].

    ``"end-thread"``: 0.  ``"face"``: the nut is centred on the zone (as the linear FE model's
    nut bar, :func:`mbs_models.linear.nut_body`), so the face lies ``(L_n - (m - 1) P) / 2``
    beyond the end thread (Table 1: 17.7 mm); with ``nut_contacts = "line-of-action"`` every
    nut-side contact sits :func:`nut_contact_offset_m` further along +z, i.e. further from
    the held face for same-side loading (24.7 mm) and nearer to it for opposite-side loading
    (10.7 mm).  A uniform nut bar with its contacts one pitch apart is then the zone model
    with this length of nut in series at the held end (exact).

    Raises ValueError for an unknown option, ``line-of-action`` without ``face``, opposed
    flanks with ``line-of-action`` (the twin flank's contacts shift the other way, which one
    node per thread cannot hold), or a contact beyond the nut's end (as the FE model does).
    """
    if nut_held_at not in NUT_HELD_AT:
        raise ValueError(f"nut_held_at = {nut_held_at!r} is unknown; allowed {', '.join(NUT_HELD_AT)}")
    if nut_contacts not in NUT_CONTACTS:
        raise ValueError(f"nut_contacts = {nut_contacts!r} is unknown; allowed {', '.join(NUT_CONTACTS)}")
    if nut_held_at == "end-thread":
        if nut_contacts != "at-threads":
            raise ValueError("nut_contacts = 'line-of-action' needs nut_held_at = 'face' (a nut held at its end "
                             "thread has no length beyond it to shift its contacts into); allowed nut_held_at = 'face'")
        return 0.0
    loading = design.loading if loading is None else loading
    overhang = 0.5 * (design.nut_length_m - (design.threads_per_roller - 1) * design.thread_pitch_m)
    if nut_contacts == "at-threads":
        return overhang
    if arrangement == "opposed-flanks":
        raise ValueError("nut_contacts = 'line-of-action' with preload_arrangement = 'opposed-flanks': the opposed "
                         "flank's nut-side contacts shift the other way; allowed nut_contacts = 'at-threads'")
    shift = nut_contact_offset_m(design)
    if overhang - shift < 0.0:  # the last thread's contact (at +z) must lie on the nut
        raise ValueError(
            f"nut_contacts = 'line-of-action': the nut-side contact of the last thread lies {(shift - overhang) * 1e3:.4g} mm "
            f"beyond the nut's end (nut_length_m = {design.nut_length_m!r}); allowed nut_length_m >= "
            f"{((design.threads_per_roller - 1) * design.thread_pitch_m + 2.0 * shift) * 1e3:.4g} mm")
    return overhang + shift if loading == "same-side" else overhang - shift


def thread_load_share(
    design: PRSADesign, axial_load_n: float | None = None, stiffness_scale: float = 1.0,
    arrangement: str = "single-flank", phasing: str = "off", geometry: dict[str, str] | None = None,
) -> ThreadShare:
    """The share of ``axial_load_n`` (default: the preload) as ``design.load_share`` says.

    The tooth springs of ``design.tooth_compliance`` are in series with every contact
    (``elastic``: the screw-side and nut-side springs in series with the pair, the law
    solved exactly by :class:`contact_laws.three_body.SeriesSpringLaw`).  With opposed
    flanks the load is the preload each flank family carries against the other, with no
    external load (as :func:`contact_laws.assembly_stiffness` reads it).  ``geometry``: the
    three-body model's geometry options (``nut_held_at``, ``nut_contacts``, ``roller_rocking``
    of :func:`three_body_from_design`; default its zone model).
    """
    load = design.axial_preload_n if axial_load_n is None else float(axial_load_n)
    if design.load_share != "three-body" and not design.errors.is_zero:
        raise ParameterError(
            "load_share", f"load_share = {design.load_share!r} cannot hold the design's manufacturing errors ([errors]): "
            "the uniform and two-bar shares have no per-contact gaps and would give the nominal share; "
            "allowed: load_share = 'three-body' (--load-share three-body)", "three-body")
    if design.load_share == "three-body":
        if arrangement == "opposed-flanks":
            solved = three_body_from_design(design, 0.0, stiffness_scale=stiffness_scale, arrangement=arrangement,
                                            phasing=phasing,
                                            opposed_flank_preload_n=design.thread_normal_load_n(load),
                                            **(geometry or {}))  # type: ignore[arg-type]
        else:
            solved = three_body_from_design(design, load, stiffness_scale=stiffness_scale, phasing=phasing,
                                            **(geometry or {}))  # type: ignore[arg-type]
        # loaded flank, mean over the rollers (equal rollers: all the same)
        screw = solved.screw_side_normal_loads_n[0].mean(axis=0)
        nut = solved.nut_side_normal_loads_n[0].mean(axis=0)
        return ThreadShare("three-body", load, screw, nut, three_body=solved)
    if design.load_share == "uniform":
        share = uniform_thread_loads(load, design.threads_per_roller, design.roller_count, design.contact_angle_rad,
                                     design.loading)
    else:
        meshing = design.thread_meshing()
        law = HertzThreadLaw(meshing.series_coefficient_n_per_m1p5 * stiffness_scale**1.5)
        springs = tooth_springs(design)
        thread_law = law
        if springs.active:
            pair_spring = series_stiffness_n_per_m(springs.screw_side_n_per_m, springs.nut_side_n_per_m)
            thread_law = SeriesSpringLaw(law, pair_spring)
        share = thread_load_distribution(
            load, design.threads_per_roller, design.thread_pitch_m, design.screw_axial_stiffness_n,
            design.nut_axial_stiffness_n, thread_law, design.contact_angle_rad, design.roller_count,
            design.loading,  # type: ignore[arg-type]
        )
    q = share.thread_normal_loads_n
    return ThreadShare(design.load_share, load, q, q.copy(), two_bar=share)
