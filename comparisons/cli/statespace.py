"""``prsa statespace``: the linearised preloaded actuator as a state-space model
(A, B, C, D) for control design; and the drive-train options it shares with ``prsa
modes`` (``--drive``, ``--motor-inertia``, ``--coupling-stiffness``, ``--drive-end``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from comparisons.cli.arguments import (
    UsageError,
    _add_common,
    _add_physics,
    _check_model,
    _count,
    _emit,
    _geometry_notes,
    _nonempty,
    _physics_changes,
    _physics_design,
    _positive,
    _preset_name,
    _solver_step,
    _writable_place,
)
from mbs_models.drive import (
    DEFAULT_COUPLING_STIFFNESS_N_M_PER_RAD,
    DEFAULT_MOTOR_INERTIA_KG_M2,
    DRIVE_ENDS,
    DRIVEN_MEMBERS,
    MOTOR_INERTIA_RANGE,
    TORSIONAL_STIFFNESS_RANGE,
)

#: ``prsa statespace``'s preset: an actuator needs the screw in its bearing and the nut as a body.
STATESPACE_PRESET = "physical"


# -- the drive-train options of `prsa modes` and `prsa statespace` ----------------------
def _add_drive_options(parser: argparse.ArgumentParser, required: bool = False) -> None:
    """``--drive screw|nut`` with the motor's inertia, the coupling and the driven end."""
    parser.add_argument("--drive", choices=DRIVEN_MEMBERS, default="screw" if required else None,
                        help="the member the motor turns: the screw, or the nut (inverted / rotating-nut arrangement; "
                             "needs --nut rigid or elastic); the screw's torsion and the lead coupling then act "
                             "(docs/actuator.md)" + (" (default screw)" if required else " (default: no drive, torsion locked)"))
    parser.add_argument("--motor-inertia", type=_positive("--motor-inertia", "kg m^2", high=MOTOR_INERTIA_RANGE[1]),
                        default=None, metavar="KG_M2",
                        help=f"motor rotor inertia, (0, {MOTOR_INERTIA_RANGE[1]:g}] kg m^2 "
                             f"(default {DEFAULT_MOTOR_INERTIA_KG_M2:g})")
    parser.add_argument("--coupling-stiffness",
                        type=_positive("--coupling-stiffness", "N m/rad", high=TORSIONAL_STIFFNESS_RANGE[1]),
                        default=None, metavar="N_M_PER_RAD",
                        help=f"torsional stiffness of the coupling between motor and driven member, "
                             f"(0, {TORSIONAL_STIFFNESS_RANGE[1]:g}] N m/rad (default {DEFAULT_COUPLING_STIFFNESS_N_M_PER_RAD:g}, "
                             "an assumed typical bellows coupling)")
    parser.add_argument("--drive-end", choices=DRIVE_ENDS, default=None,
                        help="screw end z = 0 (left, the thrust bearing's) or z = L_s (right) where the motor drives "
                             "the screw, or where a driven nut's screw is held against rotation (default left)")


def _drive_changes(args: argparse.Namespace) -> dict[str, Any]:
    """``ModelOptions`` changes of the drive options (``{"drive": DriveTrain}``, or none);
    motor options without ``--drive`` are refused (exit 2)."""
    from mbs_models.drive import DriveTrain

    given = [f"--{name.replace('_', '-')}" for name in ("motor_inertia", "coupling_stiffness", "drive_end")
             if getattr(args, name, None) is not None]
    if getattr(args, "drive", None) is None:
        if given:
            raise UsageError(f"{', '.join(given)} needs --drive; allowed --drive {'|'.join(DRIVEN_MEMBERS)}")
        return {}
    if getattr(args, "bare", False):
        raise UsageError("--drive does not apply to --bare (the bare screw has no threads and no motor); drop one of them")
    if args.drive == "nut" and getattr(args, "nut", None) == "ground":
        raise UsageError("--drive nut needs the nut as a body; allowed --nut rigid or --nut elastic")
    fields: dict[str, Any] = {"driven": args.drive}
    if args.motor_inertia is not None:
        fields["motor_inertia_kg_m2"] = args.motor_inertia
    if args.coupling_stiffness is not None:
        fields["coupling_stiffness_n_m_per_rad"] = args.coupling_stiffness
    if args.drive_end is not None:
        fields["end"] = args.drive_end
    return {"drive": DriveTrain(**fields)}


def _check_driven_nut(options: Any) -> None:
    """A driven nut must be a body in the preset's options too (exit 2 otherwise)."""
    drive = getattr(options, "drive", None)
    if drive is not None and drive.driven == "nut" and options.nut == "ground" and options.supports != "design":
        raise UsageError("--drive nut needs the nut as a body, and this preset holds it as ground; "
                         "allowed: add --nut rigid or --nut elastic")


# -- prsa statespace ---------------------------------------------------------------------
def _names(kind: str, allowed: tuple[str, ...]) -> Any:
    def parse(text: str) -> tuple[str, ...]:
        items = tuple(x.strip() for x in text.split(","))
        if not text.strip() or any(not x for x in items):
            raise argparse.ArgumentTypeError(f"--{kind} {text!r} is not a list; allowed names {', '.join(allowed)} "
                                             "separated by commas")
        unknown = [x for x in items if x not in allowed]
        if unknown:
            raise argparse.ArgumentTypeError(f"--{kind} {', '.join(unknown)} unknown; allowed {', '.join(allowed)}")
        if len(set(items)) != len(items):
            raise argparse.ArgumentTypeError(f"--{kind} {text} names one twice; allowed {', '.join(allowed)}, each once")
        return items

    return parse


def _state_space_file(text: str) -> str:
    from mbs_models.statespace import STATE_SPACE_FORMATS

    path = Path(_nonempty("--out", text))
    suffix = path.suffix.lower()
    if suffix not in STATE_SPACE_FORMATS:
        raise argparse.ArgumentTypeError(f"--out {text}: unsupported format {suffix or '(no extension)'}; "
                                         f"allowed {', '.join(STATE_SPACE_FORMATS)}")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"--out {text}: is a directory")
    _writable_place("--out", path)
    return text


def _drive_model_options(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """The preset's options with the physics and drive options of the command line
    (``prsa modes``, ``prsa statespace``), and those changes; a combination the options
    refuse is exit 2."""
    from mbs_models.presets import get_preset

    changes = _physics_changes(args)
    changes.update(_drive_changes(args))
    try:
        options = get_preset(args.preset).options_for(args.form, **changes)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _check_driven_nut(options)
    return options, changes


def _cmd_statespace(args: argparse.Namespace) -> None:
    from comparisons.studies.statespace import statespace_report

    design = _physics_design(args)
    options, _ = _drive_model_options(args)
    if "nut-position" in args.outputs and options.nut == "ground" and options.supports != "design":
        raise UsageError("--outputs nut-position needs the nut as a body (this preset holds it as ground); "
                         "allowed: add --nut rigid or --nut elastic, or drop nut-position")
    _check_model(design, options, args)
    _geometry_notes(design, args)
    if args.out and Path(args.out).suffix.lower() == ".mat":
        try:
            import scipy.io  # noqa: F401
        except ImportError:  # pragma: no cover - scipy is a core dependency
            raise UsageError("--out FILE.mat needs scipy.io") from None
    try:
        report = _solver_step("the state-space model",
                              lambda: statespace_report(design, options, args.inputs, args.outputs, args.modes,
                                                        args.preset, args.out))
    except ValueError as exc:
        text = str(exc)
        raise UsageError("--modes " + text[len("modes = "):] if text.startswith("modes = ") else text) from None
    _emit(args, report)


def _register_statespace(sub: Any) -> None:
    """Add ``prsa statespace`` to the sub-parsers ``sub``."""
    from mbs_models.statespace import INPUTS, OUTPUTS

    p = sub.add_parser("statespace", help="the linearised preloaded actuator as A, B, C, D for control design")
    p.add_argument("--preset", type=_preset_name, default=STATESPACE_PRESET, metavar="NAME",
                   help=f"modelling preset (default {STATESPACE_PRESET}: the design's supports, the screw in its thrust "
                        "bearing and the nut a body on its housing; docs/model.md)")
    p.add_argument("--form", choices=("study", "roller"), default=None, help="model form (default: the preset's)")
    p.add_argument("--inputs", type=_names("inputs", tuple(INPUTS)), default=("motor-torque", "axial-force"),
                   metavar="NAMES", help=f"inputs, comma-separated, from {', '.join(INPUTS)} (default motor-torque,axial-force)")
    p.add_argument("--outputs", type=_names("outputs", tuple(OUTPUTS)), default=("nut-position", "motor-angle"),
                   metavar="NAMES", help=f"outputs, comma-separated, from {', '.join(OUTPUTS)} (default nut-position,motor-angle)")
    p.add_argument("--modes", type=_count("--modes", 1, 2000), default=None, metavar="N",
                   help="reduced order: the N lowest modes plus the static correction of the others (default: full order)")
    p.add_argument("--out", type=_state_space_file, default=None, metavar="FILE",
                   help="write A, B, C, D with names and units: FILE.npz (numpy) or FILE.mat (MATLAB, scipy.io)")
    _add_drive_options(p, required=True)
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_statespace)
