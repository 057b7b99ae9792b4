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
    _geometry_notes(design, args)
    result = stiffness_summary(design, args.thread_load, args.axial_load, args.method, arrangement)
    _emit(args, result)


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
    _add_common(p)
    p.set_defaults(handler=_cmd_stiffness)
