"""``prsa study``: a parameter study of contact angle, roller radius or axial preload.
"""

from __future__ import annotations

import argparse
from typing import Any

from comparisons.cli.arguments import (
    _PRESET_HELP,
    UsageError,
    _add_common,
    _add_physics,
    _check_model,
    _emit,
    _figure_file,
    _geometry_notes,
    _physics_changes,
    _physics_design,
    _preset_name,
    _solver_step,
)
from mbs_models.parameter_ranges import ParameterError
from mbs_models.presets import DEFAULT_PRESET


def _cmd_study(args: argparse.Namespace) -> None:
    from comparisons.studies.parameter_study import (
        CONTACT_ANGLES_DEG,
        ROLLER_RADII_MM,
        _design_for,
        parameter_study,
    )
    from mbs_models.presets import get_preset

    design = _physics_design(args)
    changes = _physics_changes(args)
    values = {"contact-angle": CONTACT_ANGLES_DEG, "roller-radius": ROLLER_RADII_MM}.get(args.parameter, ())
    for value in values:  # every row's design is valid and fits, before the first is solved
        try:
            row = _design_for(design, args.parameter, value)
        except ParameterError as exc:
            where = f" of --params {args.params}" if args.params else ""
            raise UsageError(f"study {args.parameter}: the row {value:g} fails for the design{where}: {exc}") from None
        _check_model(row, get_preset(args.preset).options, args)
    _geometry_notes(design, args)  # of the base design (each row lists its own warnings too)
    try:
        table = _solver_step("the eigen-solution", lambda: parameter_study(args.parameter, args.preset, design, changes=changes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from comparisons.studies.plots import plot_study

        plot_study(table, args.plot)
    _emit(args, table)


def _register_study(sub: Any) -> None:
    """Add ``prsa study`` to the sub-parsers ``sub``."""
    p = sub.add_parser("study", help="parameter study of contact angle, roller radius or axial preload")
    p.add_argument("parameter", choices=("contact-angle", "roller-radius", "preload"))
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--plot", metavar="FILE", type=_figure_file("--plot"), help="write the study curves (PNG, PDF, SVG, ...)")
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_study)
