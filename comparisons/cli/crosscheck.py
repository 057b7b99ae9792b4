"""``prsa crosscheck``: the Exudyn model's linearisation against the linear FE model.

With ``--drive screw|nut`` (``--motor-inertia``, ``--coupling-stiffness``, ``--drive-end``,
as ``prsa modes`` takes them) both models have the screw's torsion, the lead coupling and
the motor (docs/exudyn.md); the Exudyn model then uses the vectorized contacts (the
connectors cannot carry the lead).
"""

from __future__ import annotations

import argparse
from typing import Any

from comparisons.cli.arguments import (
    _PRESET_HELP,
    UsageError,
    _add_allow_long,
    _add_common,
    _add_physics,
    _add_preload_state,
    _add_screw_options,
    _check_contacts,
    _check_model,
    _contacts,
    _count,
    _emit,
    _geometry_notes,
    _physics_changes,
    _physics_design,
    _preset_name,
    _quiet_exudyn,
    _screw_choice,
    _solver_step,
)
from comparisons.cli.statespace import _add_drive_options, _check_driven_nut, _drive_changes
from mbs_models.presets import DEFAULT_PRESET


def _cmd_crosscheck(args: argparse.Namespace) -> None:
    from comparisons.frf.cost import check_cost, crosscheck_cost
    from comparisons.studies.crosscheck import cross_check
    from mbs_models.options import DEFAULT_SCREW_MODES
    from mbs_models.presets import get_preset
    from mbs_models.validation import contact_count, exudyn_coordinates

    screw, modes = _screw_choice(args, "beam", DEFAULT_SCREW_MODES)
    design = _physics_design(args)
    changes = _physics_changes(args)
    changes.update(_drive_changes(args))
    _check_contacts(args.contacts, design)
    try:
        options = get_preset(args.preset).options_for("roller", **changes).at_contact_fidelity(args.contacts)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _check_driven_nut(options)
    _check_model(design, options, args, nonlinear=True)
    if args.contacts is not None:
        _check_model(design, options.at_contact_fidelity(None), args)  # the per-thread linear reference
    cost = crosscheck_cost(design, exudyn_coordinates(design, options), contact_count(design, options))
    check_cost(cost, args.allow_long, "prsa crosscheck", hint="use --contacts lumped:N")
    _geometry_notes(design, args)
    _quiet_exudyn()
    vectorized = (changes.get("compliance") == "series" or changes.get("phasing") == "helical"
                  or changes.get("drive") is not None
                  or changes.get("roller_axial") == "elastic")  # the connectors implement none of these
    user_function = "vectorized" if vectorized else "symbolic"
    try:
        result = _solver_step("the Exudyn cross-check", lambda: cross_check(
            design, args.preset, args.contacts, args.n, user_function, changes, screw=screw, screw_modes=modes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _emit(args, result)


def _register_crosscheck(sub: Any) -> None:
    """Add ``prsa crosscheck`` to the sub-parsers ``sub``."""
    p = sub.add_parser("crosscheck", help="Exudyn linearisation against the linear FE model")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N", help="contact fidelity (default per-thread)")
    p.add_argument("--n", type=_count("--n", 1, 100), default=8, help="number of elastic modes (default 8)")
    _add_physics(p)
    _add_preload_state(p)
    _add_drive_options(p)
    _add_screw_options(p, "beam")
    _add_allow_long(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_crosscheck)
