"""``prsa efficiency``: quasi-static friction torque and forward / back-drive efficiency.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from comparisons.cli.arguments import _add_common, _axial_load, _design, _emit, _geometry_notes, _positive


def _friction_coefficient(text: str) -> float:
    from contact_laws.friction import FRICTION_COEFFICIENT_RANGE

    low, high = FRICTION_COEFFICIENT_RANGE
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--friction-coefficient must be a number, got {text!r}") from None
    if not (math.isfinite(value) and low <= value <= high):
        raise argparse.ArgumentTypeError(f"--friction-coefficient = {text} is out of range; allowed [{low:g}, {high:g}]")
    return value


def _cmd_efficiency(args: argparse.Namespace) -> None:
    from comparisons.studies.efficiency import efficiency_report

    design = _design(args)
    _geometry_notes(design, args)
    report = efficiency_report(design, args.axial_load, args.friction_coefficient, args.speed, args.rollers)
    _emit(args, report)


def _register_efficiency(sub: Any) -> None:
    """Add ``prsa efficiency`` to the sub-parsers ``sub``."""
    from comparisons.studies.efficiency import DEFAULT_FRICTION_COEFFICIENT, DEFAULT_SPEED_RPM

    p = sub.add_parser("efficiency", help="quasi-static friction torque and forward / back-drive efficiency")
    p.add_argument("--axial-load", type=_axial_load("--axial-load", high=1e8), default=None, metavar="N",
                   help="axial load the nut carries [N] (default: the design's preload)")
    p.add_argument("--friction-coefficient", type=_friction_coefficient, default=DEFAULT_FRICTION_COEFFICIENT,
                   metavar="MU", help=f"Coulomb friction coefficient at the thread contacts, [0, 0.5] "
                                      f"(default {DEFAULT_FRICTION_COEFFICIENT:g})")
    p.add_argument("--speed", type=_positive("--speed", "rpm", high=1e5), default=DEFAULT_SPEED_RPM, metavar="RPM",
                   help=f"screw speed relative to the nut [rpm] (default {DEFAULT_SPEED_RPM:g}; the slip velocities "
                        "scale with it, the efficiencies of Coulomb friction do not)")
    p.add_argument("--rollers", choices=("planetary", "locked-rollers"), default="planetary",
                   help="planetary (the roller screw) or locked-rollers (rollers fixed in the nut: the sliding screw, "
                        "the classic limit tan(lambda)/tan(lambda + rho')) (default planetary)")
    _add_common(p)
    p.set_defaults(handler=_cmd_efficiency)
