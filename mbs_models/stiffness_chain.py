"""The axial stiffness chain of a design: every link computed from geometry and materials.

Links (:class:`contact_laws.chain.ChainLink`, all axial, N/m) at an axial load F:

* in the engaged zone (joined in parallel along the zone by the threads, so summed in
  series only as the catalogue estimate):

  - ``hertz_threads``: every roller's screw-side and nut-side Hertz contacts in series
    per thread, all threads in parallel, at the thread loads of the three-body share,
    ``sum_j n sin^2(b) (1/k_s,j + 1/k_n,j)^-1`` (tangents ``1.5 k^(2/3) Q^(1/3)``: load
    dependent);
  - ``teeth``: the tooth and ring springs of ``design.tooth_compliance``
    (:func:`mbs_models.tooth_springs.tooth_springs`), ``n m sin^2(b) (1/k_Ls + 1/k_Ln)^-1``;
  - ``screw_body``, ``roller_bodies``, ``nut_body``: ``EA / (m P)`` of the screw, the n
    rollers (root section) and the nut over the engaged length;

* in series with the zone:

  - ``screw_shaft``: the screw from its thrust bearing at z = 0 to the first engaged
    thread, ``EA_s / (z_nut - L_r / 2)``;
  - ``screw_support``: the thrust bearing, ``design.screw_bearing_axial_stiffness_n_per_m``;
  - ``nut_to_face``: the nut body between the engaged zone and the face where the nut is
    held (its end at the loaded side for ``same-side`` loading, the other end for
    ``opposite-side``), ``EA_n / ((L_n - L_r) / 2)`` for a nut centred on the zone: it
    carries the whole load (the linear FE model, held at that face, shows it exactly:
    tests/mbs_models/test_chain_against_fe.py);
  - ``nut_support``: the nut's housing, ``design.nut_housing_axial_stiffness_n_per_m``.

The zone itself (:attr:`contact_laws.chain.StiffnessChain.zone_n_per_m`) is the
end-to-end ``dF/du`` of the solved three-body model (threads, teeth and bodies,
:func:`mbs_models.load_share.three_body_from_design`), from the screw at the first engaged
thread to the nut at the face where it is held; the chain's ``total`` adds the series
links.  ``prsa stiffness --json`` reports it as ``stiffness_chain``; its
``axial_stiffness_n_per_um`` keeps its old meaning, the parallel sum of the thread
springs alone (docs/stiffness_chain.md says which number is which).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from contact_laws.chain import ChainLink, StiffnessChain, parallel_axial_stiffness_n_per_m, series_stiffness_n_per_m
from contact_laws.three_body import ThreeBodyLoadDistribution

from .load_share import nut_face_distance_m, roller_root_axial_stiffness_n, three_body_from_design
from .parameters import PRSADesign
from .tooth_springs import tooth_springs


def hertz_thread_stiffness_n_per_m(design: PRSADesign, solved: ThreeBodyLoadDistribution) -> float:
    """``hertz_threads``: the Hertz contacts at the solved loads, sides in series, threads
    in parallel [N/m] (loaded flank; a thread whose contact is open adds nothing)."""
    meshing = design.thread_meshing()
    q_s = solved.screw_side_normal_loads_n[0]
    q_n = solved.nut_side_normal_loads_n[0]
    k_s = np.asarray(meshing.screw_side.tangent_stiffness_n_per_m(np.maximum(q_s, 0.0)), dtype=float)
    k_n = np.asarray(meshing.nut_side.tangent_stiffness_n_per_m(np.maximum(q_n, 0.0)), dtype=float)
    closed = (q_s > 0.0) & (q_n > 0.0)
    pair = np.where(closed, k_s * k_n / np.where(closed, k_s + k_n, 1.0), 0.0)
    return float(np.sum(pair) * np.sin(design.contact_angle_rad) ** 2)


def stiffness_chain(design: PRSADesign, axial_load_n: float | None = None,
                    arrangement: str = "single-flank", *, nut_held_at: str = "end-thread",
                    nut_contacts: str = "at-threads", roller_rocking: str = "held",
                    roller_axial_stiffness_n: float | None = None) -> StiffnessChain:
    """The stiffness chain of ``design`` at ``axial_load_n`` (default: the preload).

    The keyword options are those of :func:`mbs_models.load_share.three_body_from_design`
    for the solved zone (defaults: today's zone model).  With ``nut_held_at = "face"`` the
    solved zone reaches the nut's held face, so the ``nut_to_face`` link is inside it (its
    ``in_series`` is False and the total does not count it twice) and its length is the
    solved one (:func:`mbs_models.load_share.nut_face_distance_m`).  The options that match
    the linear FE model as built (``nut_held_at = "face"``, ``nut_contacts =
    "line-of-action"``, ``roller_rocking = "free"``, ``roller_axial_stiffness_n = inf``):
    docs/stiffness_chain.md, "The chain against the linear FE model".
    """
    load = design.axial_preload_n if axial_load_n is None else float(axial_load_n)
    springs = tooth_springs(design)
    geometry = {"nut_held_at": nut_held_at, "nut_contacts": nut_contacts, "roller_rocking": roller_rocking,
                "roller_axial_stiffness_n": roller_axial_stiffness_n}
    if arrangement == "opposed-flanks":  # the pair preloaded against itself, no external load
        solved = three_body_from_design(design, 0.0, arrangement=arrangement,
                                        opposed_flank_preload_n=design.thread_normal_load_n(load), **geometry)
    else:
        solved = three_body_from_design(design, load, **geometry)
    n, m = design.roller_count, design.threads_per_roller
    length = m * design.thread_pitch_m
    beta = design.contact_angle_rad
    flanks = 2 if arrangement == "opposed-flanks" else 1
    teeth_pair = series_stiffness_n_per_m(springs.screw_side_n_per_m, springs.nut_side_n_per_m)
    teeth = np.inf if np.isinf(teeth_pair) else parallel_axial_stiffness_n_per_m(teeth_pair, beta, flanks * n * m)
    # the solved zone ends at the end threads' nodes (the three-body model's), (m - 1) P apart
    # and centred on the nut: the screw shaft reaches the first of them, the nut's face lies
    # (L_n - (m - 1) P) / 2 beyond the held one (Table 1: 113.2 mm and 17.7 mm)
    shaft_length = design.nut_centre_m - 0.5 * (m - 1) * design.thread_pitch_m
    nut_overhang = nut_face_distance_m(design, nut_held_at="face")
    face_in_zone = solved.nut_face_distance_m > 0.0
    if face_in_zone:
        nut_overhang = solved.nut_face_distance_m
    rollers_k = (roller_root_axial_stiffness_n(design) if roller_axial_stiffness_n is None
                 else float(roller_axial_stiffness_n))
    links = (
        ChainLink("hertz_threads", flanks * hertz_thread_stiffness_n_per_m(design, solved), True, False,
                  "Hertz contacts, screw and nut side in series per thread, all threads in parallel"),
        ChainLink("teeth", float(teeth), False, False,
                  f"tooth bending, shear, root and ring compliance ({design.tooth_compliance})"),
        ChainLink("screw_body", design.screw_axial_stiffness_n / length, False, False,
                  "screw over the engaged length, EA_s / (m P)"),
        ChainLink("roller_bodies", n * rollers_k / length, False, False,
                  "the rollers' root sections over the engaged length, n EA_r / (m P)"),
        ChainLink("nut_body", design.nut_axial_stiffness_n / length, False, False,
                  "nut over the engaged length, EA_n / (m P)"),
        ChainLink("screw_shaft", design.screw_axial_stiffness_n / shaft_length if shaft_length > 0 else np.inf,
                  False, True, "screw from its thrust bearing at z = 0 to the first engaged thread"),
        ChainLink("nut_to_face", design.nut_axial_stiffness_n / nut_overhang if nut_overhang > 0 else np.inf,
                  False, not face_in_zone,
                  "nut body from the held end thread to the face where it is held, EA_n / ((L_n - (m - 1) P) / 2)"
                  if not face_in_zone else
                  f"nut body from the held end's nut-side contacts to the held face ({nut_overhang * 1e3:.4g} mm), "
                  "inside the solved zone"),
        ChainLink("screw_support", design.screw_bearing_axial_stiffness_n_per_m, False, True,
                  "the screw's thrust bearing (design.screw_bearing_axial_stiffness_n_per_m)"),
        ChainLink("nut_support", design.nut_housing_axial_stiffness_n_per_m, False, True,
                  "the nut's housing (design.nut_housing_axial_stiffness_n_per_m)"),
    )
    return StiffnessChain(load, links, solved.axial_stiffness_n_per_m, "three-body")


#: The options of :func:`stiffness_chain` (and :func:`mbs_models.load_share.three_body_from_design`)
#: that give the chain the linear FE model's physics: the nut held at its face, the nut-side
#: contacts on the line of action, rollers that rock and, as the FE's, are rigid
#: (docs/stiffness_chain.md, "The chain against the linear FE model").
FE_GEOMETRY: dict[str, object] = {"nut_held_at": "face", "nut_contacts": "line-of-action", "roller_rocking": "free",
                                  "roller_axial_stiffness_n": math.inf}


def fe_static_axial_stiffness_n_per_m(design: PRSADesign, axial_load_n: float | None = None,
                                      loading: str | None = None) -> float:
    """The static axial response of the linear FE model, dF/du [N/m], the reference of the chain.

    The roller-form model with an elastic nut (``ModelOptions(form="roller", nut="elastic")``,
    :func:`mbs_models.linear.build_linear_model`), its contacts linearised at the three-body
    share of ``axial_load_n`` (default: the preload; ``load_share = "three-body"``, the given
    ``loading``), the nut's supported face held (its axial DOF removed: a rigid housing), a
    unit axial force on the screw axis at the first engaged thread: ``1 / u`` there.
    """
    from .linear import build_linear_model
    from .options import ModelOptions

    load = design.axial_preload_n if axial_load_n is None else float(axial_load_n)
    design = replace(design, load_share="three-body", axial_preload_n=load,
                     loading=design.loading if loading is None else loading)
    model = build_linear_model(design, ModelOptions(form="roller", nut="elastic"))
    free = np.setdiff1d(model.free, [model.layout.nut_slice.start + 2])  # the supported face's uz
    force = model.point_map(model.mesh.thread_z_m[0])[2][free]
    displacement = np.linalg.solve(model.stiffness[np.ix_(free, free)], force)
    return 1.0 / float(force @ displacement)
