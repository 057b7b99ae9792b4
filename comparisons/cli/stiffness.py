"""``prsa stiffness``: the Hertz thread-contact and assembly stiffness of a design.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import Any

from comparisons.cli.arguments import (
    UsageError,
    _add_common,
    _add_load_share,
    _check_loading,
    _design,
    _design_source,
    _emit,
    _geometry_notes,
    _number,
    _axial_load,
    _positive,
)
from mbs_models.parameter_ranges import LOAD_FLOOR_REASON, MIN_AXIAL_LOAD_N, MIN_THREAD_LOAD_N, value_text


# -- sub-commands -----------------------------------------------------------------------
def _cmd_stiffness(args: argparse.Namespace) -> None:
    from comparisons.studies.stiffness import stiffness_summary

    if args.contact_angle is not None and not (0.0 < args.contact_angle < 90.0):
        raise UsageError(f"--contact-angle {value_text(args.contact_angle)} is out of range; allowed (0, 90) deg")
    design = _design(
        args,
        contact_angle_rad=None if args.contact_angle is None else math.radians(args.contact_angle),
        roller_radius_m=None if args.roller_radius is None else args.roller_radius * 1e-3,
    )
    changes = {k: getattr(args, k) for k in ("load_share", "loading") if getattr(args, k) is not None}
    if args.tooth is not None:
        changes["tooth_compliance"] = args.tooth
    design = replace(design, **changes) if changes else design
    _check_loading(design, args)  # --loading under the uniform share would be ignored
    arrangement = args.arrangement or "single-flank"
    if design.load_share == "elastic" and arrangement == "opposed-flanks":
        raise UsageError("--load-share elastic needs --arrangement single-flank (opposed flanks share the preload uniformly)")
    from mbs_models.validation import MAX_LAYOUT_CONTACTS

    if design.roller_count * design.threads_per_roller > MAX_LAYOUT_CONTACTS:
        raise UsageError(
            f"{_design_source(args)}{design.roller_count * design.threads_per_roller} thread contacts (roller_count x "
            f"threads_per_roller); the limit is MAX_LAYOUT_CONTACTS = {MAX_LAYOUT_CONTACTS} (docs/parameters.md)"
        )
    geometry = _three_body_geometry(design, args, arrangement)
    _geometry_notes(design, args)
    result = stiffness_summary(design, args.thread_load, args.axial_load, args.method, arrangement, geometry=geometry)
    _emit(args, result)


#: The three-body geometry options of ``prsa stiffness`` (option, field).
_GEOMETRY_OPTIONS = (("--nut-held-at", "nut_held_at"), ("--nut-contacts", "nut_contacts"),
                     ("--roller-rocking", "roller_rocking"))


def _three_body_geometry(design: Any, args: argparse.Namespace, arrangement: str) -> dict[str, str] | None:
    """The three-body geometry options given (None: none), checked before any work: they need
    ``--load-share three-body``; ``line-of-action`` needs ``face`` and single flanks, and the
    shifted contacts must lie on the nut (:func:`mbs_models.load_share.nut_face_distance_m`)."""
    from mbs_models.load_share import nut_face_distance_m

    given = {field: getattr(args, field) for _, field in _GEOMETRY_OPTIONS if getattr(args, field, None) is not None}
    if not given:
        return None
    options = ", ".join(f"{option} {getattr(args, field)}" for option, field in _GEOMETRY_OPTIONS if field in given)
    if design.load_share != "three-body":
        raise UsageError(f"{options}: the three-body model's geometry; allowed only with --load-share three-body "
                         f"(the load share is {design.load_share!r})")
    try:
        nut_face_distance_m(design, nut_held_at=given.get("nut_held_at", "end-thread"),
                            nut_contacts=given.get("nut_contacts", "at-threads"), arrangement=arrangement)
    except ValueError as exc:
        raise UsageError(f"{options}: {exc}") from None
    return given


def _register_stiffness(sub: Any) -> None:
    """Add ``prsa stiffness`` to the sub-parsers ``sub``."""
    p = sub.add_parser("stiffness", help="Hertz thread-contact and assembly stiffness")
    p.add_argument("--contact-angle", type=_number, metavar="DEG", help="thread contact angle from the radial plane [deg], (0, 90)")
    p.add_argument("--roller-radius", type=_number, metavar="MM", help="roller pitch radius [mm]; the nut radius follows")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--thread-load", type=_positive("--thread-load", "N", low=MIN_THREAD_LOAD_N, low_why=LOAD_FLOOR_REASON),
                      metavar="N", help=f"normal load on one thread contact [N], at least {MIN_THREAD_LOAD_N:g}")
    load.add_argument("--axial-load", type=_axial_load("--axial-load"), metavar="N",
                      help=f"total axial load [N], at least {MIN_AXIAL_LOAD_N:g} (default: the design preload)")
    p.add_argument("--method", choices=("exact", "hamrock-brewe"), default="exact", help="Hertz solution (default exact)")
    _add_load_share(p)
    geometry = p.add_argument_group("three-body geometry (--load-share three-body; docs/stiffness_chain.md)")
    geometry.add_argument("--nut-held-at", choices=("end-thread", "face"), default=None,
                          help="where the nut is held: at its end thread's node (default, the zone model) or at the "
                               "design's nut face, the nut body between them then part of the solved model (the "
                               "linear FE model's)")
    geometry.add_argument("--nut-contacts", choices=("at-threads", "line-of-action"), default=None,
                          help="each nut-side contact at its thread (default) or on the screw-side contact's line of "
                               "action, 2 r_r tan(b) further along +z (the FE's; needs --nut-held-at face)")
    geometry.add_argument("--roller-rocking", choices=("held", "free"), default=None,
                          help="each roller's rigid rotation in its axial plane: held (default) or free, held only by "
                               "its threads (the FE's)")
    _add_common(p)
    p.set_defaults(handler=_cmd_stiffness)
