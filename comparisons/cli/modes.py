"""``prsa modes``: the linear FE eigen-modes of a preset.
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
    _count,
    _emit,
    _figure_file,
    _geometry_notes,
    _physics_design,
    _positive,
    _preset_name,
    _solver_step,
)
from comparisons.cli.statespace import _add_drive_options, _drive_model_options
from mbs_models.parameter_ranges import MIN_THREAD_STIFFNESS_N_PER_M, STIFFNESS_FLOOR_REASON
from mbs_models.presets import DEFAULT_PRESET


def _cmd_modes(args: argparse.Namespace) -> None:
    from comparisons.studies.modes import modes_report

    design = _physics_design(args)
    options, changes = _drive_model_options(args)
    if args.thread_stiffness is not None and options.compliance == "series":
        raise UsageError("--thread-stiffness is the whole series tangent stiffness of a thread, used as given; "
                         "--compliance series (the preset's calibrated compliance as a spring in series) does not apply "
                         "to it: drop one of them")
    _check_model(design, options.as_bare() if args.bare else options, args)
    _geometry_notes(design, args)
    stiffness = None if args.thread_stiffness is None else args.thread_stiffness * 1e6
    try:
        report = _solver_step("the eigen-solution",
                              lambda: modes_report(design, args.preset, args.form, stiffness, args.bare, args.n, changes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from comparisons.studies.plots import plot_mode_shapes

        plot_mode_shapes(report.result, args.plot, title=f"preset {args.preset}, form {report.form}")
    _emit(args, report)


def _register_modes(sub: Any) -> None:
    """Add ``prsa modes`` to the sub-parsers ``sub``."""
    p = sub.add_parser("modes", help="linear FE eigen-modes of the screw on its thread springs")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--form", choices=("study", "roller"), default=None, help="model form (default: the preset's, study)")
    p.add_argument(
        "--thread-stiffness",
        type=_positive("--thread-stiffness", "N/µm", high=1e6, low=MIN_THREAD_STIFFNESS_N_PER_M * 1e-6,
                       why="above 1e6 N/µm the threads act as rigid (the modes change by < 0.01 %) and round-off takes over",
                       low_why=STIFFNESS_FLOOR_REASON),
        metavar="N_PER_UM",
        help="series tangent stiffness per thread [N/µm] (screw and nut side in series, as `prsa stiffness` prints "
             "it: 7.47 for Table 1 at the preload), used as given for every thread spring instead of Hertz at the "
             "preload: the preset's stiffness scale is not applied to it (under an elastic share the threads keep "
             "Hertz's variation with their loads around it; the JSON's thread_stiffness says what the springs are)",
    )
    p.add_argument("--bare", action="store_true", help="bare screw: no springs, no added masses, free ends")
    p.add_argument("--n", type=_count("--n", 1, 400), default=12, help="number of modes (default 12)")
    p.add_argument("--plot", metavar="FILE", type=_figure_file("--plot"), help="write mode shapes (PNG, PDF, SVG, ...)")
    _add_physics(p)
    _add_drive_options(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_modes)
