"""What every ``prsa`` sub-command shares: argument types that refuse bad values in one
line naming the option and its range (``_number``, ``_positive``, ``_count``,
``_input_file``, ``_output_dir``, ``_figure_file``, ...), the common options (``--params``,
``--json``, the physics and load-share options), the design with its command-line
overrides (``_design``, messages naming the option or the TOML key), the model-size checks
(``_check_model``, ``_check_contacts``), ``--allow-long``, and printing the result
(``_emit``).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterator, NoReturn

from comparisons.runtime.errors import (
    InputError,
    PrsaError,
    RunFailed,
)
from mbs_models.parameter_ranges import ParameterError, value_text
from mbs_models.parameters import PRSADesign, check_roller_spacing, geometry_inconsistencies
from mbs_models.design_files import load_design
from mbs_models.presets import DEFAULT_PRESET, PRESETS

_PRESET_HELP = f"modelling preset, one of {', '.join(PRESETS)} (default {DEFAULT_PRESET}; docs/model.md)"


class UsageError(InputError):
    """Bad command-line input (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


#: design field -> (option, display factor, unit) for messages about CLI overrides
_OPTION_OF_FIELD = {
    "contact_angle_rad": ("--contact-angle", 180.0 / math.pi, "deg"),
    "roller_radius_m": ("--roller-radius", 1e3, "mm"),
    "axial_preload_n": ("--preload", 1.0, "N"),
}


def _positive(name: str, unit: str, high: float = math.inf, why: str = "", low: float = 0.0,
              low_why: str = "") -> Callable[[str], float]:
    """A number in (0, high] (finite); with a floor ``low`` > 0 (the solvers' resolution,
    :mod:`mbs_models.parameter_ranges`), in [low, high], ``low_why`` saying why."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        above = value >= low if low > 0.0 else value > 0.0
        if not (above and math.isfinite(value) and value <= high):
            opening = f"[{low:g}" if low > 0.0 else "(0"
            reason = low_why if (low > 0.0 and math.isfinite(value) and 0.0 < value < low and low_why) else why
            raise argparse.ArgumentTypeError(
                f"{name} = {text} is out of range; allowed {opening}, {high:g}{']' if math.isfinite(high) else ')'} {unit}"
                + (f": {reason}" if reason else "")
            )
        return value

    return parse


def _axial_load(option: str, high: float = math.inf) -> Callable[[str], float]:
    """A total axial load [N] from the floor :data:`~mbs_models.parameter_ranges.MIN_AXIAL_LOAD_N` up."""
    from mbs_models.parameter_ranges import AXIAL_LOAD_FLOOR_REASON, MIN_AXIAL_LOAD_N

    return _positive(option, "N", high=high, low=MIN_AXIAL_LOAD_N, low_why=AXIAL_LOAD_FLOOR_REASON)


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _nonempty(option: str, text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{option} is empty; give a path")
    if "\x00" in text:
        raise argparse.ArgumentTypeError(f"{option} {text!r} holds a NUL byte")
    return text


def _input_file(option: str) -> Callable[[str], str]:
    """A path to read: a regular file if it is there (a FIFO that nobody writes would
    block the read for ever, a device is no input file); a missing file or a directory
    is said when it is read (:func:`mbs_models.design_files.load_design`), in the words
    of what the reader expected."""

    def parse(text: str) -> str:
        from mbs_models.design_files import not_a_regular_file

        problem = not_a_regular_file(_nonempty(option, text))
        if problem is not None and not Path(text).is_dir():  # a directory: its reader says what it expected
            raise argparse.ArgumentTypeError(f"{option} {text}: {problem}")
        return text

    return parse


def _writable_place(option: str, path: Path) -> None:
    """``path`` (a file or directory to be created or replaced) can be written:
    no file on its way, and its nearest existing directory takes a new file."""
    ancestor = path.parent
    while not ancestor.exists():
        if ancestor == ancestor.parent:
            break
        ancestor = ancestor.parent
    for parent in [path.parent, *path.parent.parents]:
        if parent.exists() and not parent.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {path}: {parent} is a file, not a directory")
    probe_dir = path if path.is_dir() else ancestor
    try:
        fd, probe = tempfile.mkstemp(prefix=".prsa-probe-", dir=probe_dir)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{option} {path}: cannot write in {probe_dir} ({exc.strerror})") from None


def _output_dir(option: str) -> Callable[[str], str]:
    """A directory to write into (created if needed)."""

    def parse(text: str) -> str:
        path = Path(_nonempty(option, text))
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: exists and is not a directory")
        _writable_place(option, path)
        return text

    return parse


def _figure_file(option: str) -> Callable[[str], str]:
    """A figure file to write (its extension one of ``plots.FIGURE_FORMATS``)."""

    def parse(text: str) -> str:
        from comparisons.output.figures import FIGURE_FORMATS

        path = Path(_nonempty(option, text))
        suffix = path.suffix.lower().lstrip(".")
        if suffix not in FIGURE_FORMATS:
            raise argparse.ArgumentTypeError(
                f"{option} {text}: unsupported figure format {('.' + suffix) if suffix else '(no extension)'}; "
                f"allowed {', '.join('.' + f for f in FIGURE_FORMATS)}"
            )
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{option} {text}: is a directory")
        _writable_place(option, path)
        return text

    return parse


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE", type=_input_file("--params"),
                        help="design parameters (TOML); default: the study's Table 1")
    parser.add_argument("--json", action="store_true", help="print exactly one JSON object")


def _add_load_share(parser: argparse.ArgumentParser) -> None:
    """Design overrides of the thread load share (docs/contact.md)."""
    parser.add_argument("--load-share", choices=("uniform", "elastic", "three-body"), default=None,
                        help="how the axial preload is shared by the threads: uniform, elastic (screw and nut as bars, "
                             "the two-bar model) or three-body (screw, rollers and nut as bars) (default: the design's, uniform)")
    parser.add_argument("--loading", choices=("same-side", "opposite-side"), default=None,
                        help="elastic and three-body shares: the load leaves the nut at the end where it enters the screw, or at the other")
    parser.add_argument("--tooth", choices=("off", "closed-form"), default=None,
                        help="tooth and ring compliance in series with every Hertz contact: off (rigid teeth) or "
                             "closed-form (Yamamoto's tooth terms and Lame rings; docs/teeth.md) (default: the design's, off)")
    parser.add_argument("--arrangement", choices=("single-flank", "opposed-flanks"), default=None,
                        help="preload on one flank per thread (default) or on opposed flanks against each other")


def _add_physics(parser: argparse.ArgumentParser) -> None:
    """Model-option overrides of the physics readings (docs/model.md)."""
    _add_load_share(parser)
    parser.add_argument("--preload", type=_positive("--preload", "N"), metavar="N", default=None,
                        help="total axial preload [N] (default: the design's, 5000)")
    parser.add_argument("--phasing", choices=("off", "helical"), default=None, help="thread phasing (default: off)")
    parser.add_argument("--compliance", choices=("in-hertz", "series"), default=None,
                        help="where the calibrated compliance lives (default: in-hertz)")
    parser.add_argument("--nut", choices=("ground", "rigid", "elastic"), default=None,
                        help="the nut as ground (mass lumped on the screw), a rigid body or an elastic bar (default: the preset's)")
    parser.add_argument("--roller-axial", choices=("rigid", "elastic"), default=None,
                        help="the rollers axially rigid bodies (default) or also axial bars of their root section with a "
                             "node per thread, which the three-body share needs to be the model's own equilibrium "
                             "(roller form; the linear model, the harmonic balance and the Exudyn model; docs/model.md)")


def _add_preload_state(parser: argparse.ArgumentParser) -> None:
    """``--preload-state`` of the commands that build the Exudyn model (``crosscheck``, ``frf``)."""
    parser.add_argument("--preload-state", choices=("rigid-body", "assembled"), default=None,
                        help="how the Exudyn model reaches its preload: rigid-body (the dead preload solved against "
                             "the supports) or assembled (every contact at its share, the supports unloaded, as in the "
                             "linear model and the harmonic balance); default: the preset's (physical: assembled, the "
                             "others rigid-body, the same forces without a support loop; docs/stiffness_chain.md)")


def _physics_changes(args: argparse.Namespace) -> dict[str, Any]:
    """ModelOptions changes from the physics options."""
    names = {"phasing": "phasing", "compliance": "compliance", "nut": "nut", "arrangement": "preload_arrangement",
             "preload_state": "preload_state", "roller_axial": "roller_axial"}
    return {field: getattr(args, name) for name, field in names.items() if getattr(args, name, None) is not None}


def _physics_design(args: argparse.Namespace) -> PRSADesign:
    """The design with the load-share and preload overrides."""
    design = _design(args, axial_preload_n=getattr(args, "preload", None))
    changes = {k: getattr(args, k) for k in ("load_share", "loading") if getattr(args, k, None) is not None}
    if getattr(args, "tooth", None) is not None:
        changes["tooth_compliance"] = args.tooth
    design = replace(design, **changes) if changes else design
    _check_loading(design, args)
    if design.load_share == "elastic" and getattr(args, "arrangement", None) == "opposed-flanks":
        raise UsageError("--load-share elastic needs --arrangement single-flank (opposed flanks share the preload uniformly)")
    return design


def _check_loading(design: PRSADesign, args: argparse.Namespace) -> None:
    """``--loading`` says where the load leaves the nut, which only a share computed
    along the threads uses: under the uniform share it would be ignored, so it is
    refused (exit 2)."""
    if getattr(args, "loading", None) is None or design.load_share != "uniform":
        return
    if getattr(args, "load_share", None) == "uniform":
        source = "--load-share uniform"
    elif getattr(args, "params", None):
        source = f"the load share of --params {args.params} (load_share = 'uniform')"
    else:
        source = "the default load share (uniform)"
    raise UsageError(f"--loading {args.loading} has no effect with {source}: every thread carries the same load; "
                     "add --load-share elastic (or another share along the threads), or drop --loading")


def _add_damping(parser: argparse.ArgumentParser) -> None:
    """Contact-damping overrides of the nonlinear runs (``prsa frf``, ``prsa hbm``; docs/frf.md)."""
    from mbs_models.options import CONTACT_DAMPING_MODELS

    parser.add_argument("--damping-model", choices=CONTACT_DAMPING_MODELS, default=None,
                        help="how the contact damping acts: viscous, <k d^1.5 + c d'>+, or hunt-crossley, "
                             "<k d^1.5 (1 + c d'/F0)>+, with the same small-amplitude damping c (default: the preset's, "
                             "viscous; docs/harmonic_balance.md)")
    parser.add_argument("--damping-ratio", type=_positive("--damping-ratio", "", high=1.0), default=None, metavar="ZETA",
                        help="contact damping ratio zeta_c in (0, 1]: c = 2 zeta_c k_t / (2 pi f_ref) per contact, "
                             "f_ref the preset's contact reference frequency (default: the preset's, 0.02 at 781 Hz)")


def _damping_changes(args: argparse.Namespace, base: Any) -> Any:
    """The :class:`~mbs_models.options.DampingSpec` ``base`` with ``--damping-model`` and
    ``--damping-ratio``; ``None`` when neither is given."""
    changes = {}
    if getattr(args, "damping_model", None) is not None:
        changes["contact_damping_model"] = args.damping_model
    if getattr(args, "damping_ratio", None) is not None:
        changes["contact_damping_ratio"] = args.damping_ratio
    return replace(base, **changes) if changes else None


def _physics_options_text(args: argparse.Namespace) -> str:
    """The physics and damping options given, as typed (for messages)."""
    names = ("phasing", "compliance", "nut", "roller_axial", "arrangement", "damping_model", "damping_ratio")
    given = [f"--{n.replace('_', '-')} {getattr(args, n):g}" if isinstance(getattr(args, n), float)
             else f"--{n.replace('_', '-')} {getattr(args, n)}" for n in names if getattr(args, n, None) is not None]
    return ", ".join(given) or "the preset's options"


def _load(args: argparse.Namespace) -> PRSADesign:
    """The design of ``--params`` (Table 1 without); errors name ``--params`` and the key."""
    params = getattr(args, "params", None)
    if params is None:
        return PRSADesign()
    try:
        return load_design(params)
    except ParameterError as exc:
        if exc.key == "params":
            raise UsageError(f"--params {exc}") from None
        raise UsageError(f"--params {params}: {exc}") from None


def _design(args: argparse.Namespace, **overrides: float | None) -> PRSADesign:
    """Design from ``--params`` with command-line overrides (SI values).

    A derived limit that an override violates is stated for the option (with the
    real allowed range, e.g. the roller radius that fits), one that the file
    violates for the TOML key as written."""
    base = _load(args)
    changes = {k: v for k, v in overrides.items() if v is not None}
    try:
        if "roller_radius_m" in changes:
            base = base.with_roller_radius(changes.pop("roller_radius_m"))
        design = replace(base, **changes) if changes else base
        check_roller_spacing(design)  # rollers that overlap (a derived rule for the designs a user gives)
        return design
    except ParameterError as exc:
        given = [f for f in overrides if overrides[f] is not None]
        if not given:  # the design of --params (or the default) as it is: the TOML key
            raise UsageError(f"{_design_source(args)}{exc}") from None
        error = exc
        if error.field not in given:
            for field in given:
                restated = error.for_field(field)
                if restated is not None:
                    error = restated
                    break
        if error.field in _OPTION_OF_FIELD and error.field in given:
            option, factor, _ = _OPTION_OF_FIELD[error.field]
            value = value_text((overrides[error.field] or 0.0) * factor)  # as given, not rounded to the range's end
            raise UsageError(str(error.named(option, separator=" ", value_text=value))) from None
        where = f" (with the design of --params {args.params})" if getattr(args, "params", None) else ""
        options = ", ".join(_OPTION_OF_FIELD[f][0] for f in given if f in _OPTION_OF_FIELD)
        raise UsageError(f"{options}: {error}{where}" if options else str(error)) from None


def _check_model(design: PRSADesign, options: Any, args: argparse.Namespace | None = None,
                 nonlinear: bool | str = False) -> None:
    """Model sizes (:func:`mbs_models.validation.check_design_size`: the same limit in
    every command) before building; a lumped contact set that cannot hold the assembly
    (:func:`mbs_models.contact_set_check.contact_set_refusal`, with the smallest count
    that can); with ``nonlinear``, also what the nonlinear models cannot take
    (:func:`mbs_models.contacts.nonlinear_model_refusal`)."""
    from mbs_models.contact_set_check import contact_set_refusal
    from mbs_models.contacts import nonlinear_model_refusal
    from mbs_models.validation import check_design_size

    try:
        check_design_size(design, options)
    except ParameterError as exc:
        raise UsageError(f"{_design_source(args)}{exc}") from None
    try:
        held = contact_set_refusal(design, options)
    except ParameterError as exc:
        raise UsageError(f"{_design_source(args)}{exc}") from None
    if held is not None:
        raise UsageError(held)
    # nonlinear = "error-gaps": the HB and the Exudyn time domain take three-body designs with errors
    # through the static equilibrium with the errors as gaps (mbs_models.error_equilibrium, exudyn.error_gaps)
    refusal = (nonlinear_model_refusal(design, error_gaps=nonlinear == "error-gaps", roller_axial=options.roller_axial)
               if nonlinear else None)
    if refusal is not None:
        raise UsageError(f"{_design_source(args)}{refusal}")


def _design_source(args: argparse.Namespace | None) -> str:
    params = getattr(args, "params", None)
    return f"--params {params}: " if params else "the design: "


def _emit(args: argparse.Namespace, result: Any) -> None:
    """Print the result: its text, or under ``--json`` its JSON object, which
    :func:`comparisons.cli.main.main` writes when the command ends, with the
    ``warnings`` that stderr showed and, if the command then fails, its ``error`` and
    ``exit_status`` (one object on stdout either way)."""
    if args.json:
        args._json_result = result.to_dict()
        return
    from comparisons.output.console import print_stdout

    print_stdout(result.to_text())  # a full disk behind stdout: exit status 3, not lost output


def _json_object(args: argparse.Namespace, error: str | None = None, status: int | None = None) -> dict[str, Any] | None:
    """The one JSON object of a ``--json`` run: the result (if any) with the warnings
    stderr showed (``warnings``: the result's own first, then the rest), and on a
    failure ``error`` (the one line of stderr) and ``exit_status``; ``None`` if there
    is nothing to print (a command that succeeded without a result)."""
    data: dict[str, Any] | None = getattr(args, "_json_result", None)
    if data is None and error is None:
        return None
    has_result = data is not None
    data = dict(data or {})
    shown = list(getattr(args, "_warnings", None) or [])
    if shown or (has_result and getattr(args, "_design_warnings", False)):
        own = data.get("warnings")
        own = list(own) if isinstance(own, list) else []
        data["warnings"] = own + [m for m in shown if m not in own]
    if error is not None:
        data["error"] = error
        data["exit_status"] = status
    return data


def _note_warnings(args: argparse.Namespace, messages: list[str]) -> None:
    """Keep warnings shown on stderr for the JSON object (``warnings``)."""
    collected = getattr(args, "_warnings", None)
    if collected is None:
        collected = []
        args._warnings = collected
    collected.extend(m for m in messages if m not in collected)


def _checkpoint_rejections(args: argparse.Namespace, notes: Any) -> None:
    """Every checkpoint a resumed run did not reuse (and why): one ``prsa: warning:`` line
    each on stderr, kept for the JSON object's ``warnings`` too (the result's own list,
    e.g. ``rejected_checkpoints``, stays as it is)."""
    lines = [f"checkpoint not reused: {' '.join(str(note).split())}" for note in notes or ()]
    for line in lines:
        print(f"prsa: warning: {line}", file=sys.stderr)
    _note_warnings(args, lines)


def _geometry_notes(design: PRSADesign, args: argparse.Namespace) -> list[str]:
    """Print the design's geometry warnings on stderr (and keep them for ``--json``)."""
    messages = geometry_inconsistencies(design)
    for message in messages:
        print(f"prsa: geometry warning: {message}", file=sys.stderr)
    args._design_warnings = True  # the JSON object has a warnings list, also when empty
    _note_warnings(args, messages)
    return messages


def _preset_name(text: str) -> str:
    from mbs_models.presets import PRESETS, get_preset

    if text not in PRESETS:
        try:
            get_preset(text)  # a preset the issues name but this design cannot offer says why
        except ValueError as exc:
            if text == "physical-identified":
                raise argparse.ArgumentTypeError(str(exc)) from None
        raise argparse.ArgumentTypeError(f"unknown preset {text!r}; allowed: {', '.join(PRESETS)}")
    return text


def _count(name: str, low: int, high: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if not (low <= value <= high):
            raise argparse.ArgumentTypeError(f"{name} = {value} is out of range; allowed [{low}, {high}]")
        return value

    return parse


def _amplitudes(text: str) -> tuple[float, ...]:
    items = [x.strip() for x in text.split(",")]
    if not text.strip() or any(not x for x in items):
        raise argparse.ArgumentTypeError(
            f"--amplitudes {text!r} is not a list: give forces in N separated by single commas, e.g. 1,2.5,10"
        )
    try:
        values = tuple(float(x) for x in items)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--amplitudes must be a comma-separated list of forces in N, got {text!r}") from None
    if any(not (v > 0.0 and math.isfinite(v)) for v in values):
        raise argparse.ArgumentTypeError(f"--amplitudes {text} is out of range; allowed forces in (0, inf) N")
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"--amplitudes {text} repeats {', '.join(f'{v:g}' for v in repeated)} N")
    return values


def _low_high(option: str, unit: str, note: str = "") -> Callable[[str], tuple[float, float]]:
    """The parser of ``option LOW:HIGH`` in ``unit``: two numbers, finite, 0 < LOW < HIGH."""
    def parse(text: str) -> tuple[float, float]:
        try:
            low, high = (float(x) for x in text.split(":"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be LOW:HIGH in {unit}, got {text!r}") from None
        if not (0.0 < low < high and math.isfinite(high)):
            raise argparse.ArgumentTypeError(f"{option} {text} is out of range; allowed 0 < LOW < HIGH {unit}{note}")
        return low, high

    return parse


#: ``--band LOW:HIGH`` [Hz].
_band = _low_high("--band", "Hz")
#: ``prsa hbm --range LOW:HIGH``: a force or preload range [N].
_range_n = _low_high("--range", "N", " (finite)")


def _contacts(text: str) -> int | None:
    from comparisons.studies.crosscheck import parse_contacts

    try:
        return parse_contacts(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _screw(text: str) -> tuple[str, int | None]:
    from comparisons.studies.crosscheck import parse_screw

    try:
        return parse_screw(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _screw_choice(args: argparse.Namespace, default: str, default_modes: int) -> tuple[str, int]:
    """(screw, screw_modes) from ``--screw beam|reduced[:R]`` and ``--screw-modes R``."""
    kind, modes = args.screw if args.screw is not None else (default, None)
    if args.screw_modes is not None:
        if kind != "reduced":
            raise UsageError("--screw-modes applies to --screw reduced only")
        if modes is not None and modes != args.screw_modes:
            raise UsageError(f"--screw reduced:{modes} and --screw-modes {args.screw_modes} disagree")
        modes = args.screw_modes
    return kind, default_modes if modes is None else modes


def _add_screw_options(parser: argparse.ArgumentParser, default: str) -> None:
    from mbs_models.options import DEFAULT_SCREW_MODES, SCREW_MODES_RANGE

    low, high = SCREW_MODES_RANGE
    parser.add_argument("--screw", type=_screw, default=None, metavar="beam|reduced[:R]",
                        help=f"screw of the Exudyn model: the beam elements or the reduced screw with R normal modes (default {default})")
    parser.add_argument("--screw-modes", type=_count("--screw-modes", low, high), default=None, metavar="R",
                        help=f"normal modes of the reduced screw, [{low}, {high}] (default {DEFAULT_SCREW_MODES})")


def _check_contacts(contacts: int | None, design: PRSADesign) -> None:
    """``--contacts lumped:N`` needs N <= threads per roller (else it would run per-thread)."""
    if contacts is not None and contacts > design.threads_per_roller:
        m = design.threads_per_roller
        raise UsageError(
            f"--contacts lumped:{contacts} is out of range; allowed lumped:1 .. lumped:{m} or per-thread: a roller "
            f"of this design has threads_per_roller = {m} threads to lump"
        )


def _solver_step(what: str, run: Callable[[], Any]) -> Any:
    """Run a solver step; its numerical failures (RuntimeError, e.g. a static solve
    that does not converge, an indefinite stiffness matrix) become a failed run."""
    try:
        return run()
    except (RuntimeError, FloatingPointError, _linalg_error()) as exc:
        if isinstance(exc, PrsaError):
            raise
        raise RunFailed(f"{what} failed: {_one_line(exc)}") from exc


def _linalg_error() -> type:
    import numpy as np

    return np.linalg.LinAlgError


def _quiet_exudyn() -> None:
    """Exudyn's console notes off in this process (also under --json, where the
    StdoutGuard would send them to stderr)."""
    from mbs_models.exudyn import quiet_console

    quiet_console()


def _add_allow_long(parser: argparse.ArgumentParser) -> None:
    from comparisons.frf.cost import RUN_TIME_LIMIT_S, duration_text

    parser.add_argument("--allow-long", action="store_true",
                        help=f"run even if the run is estimated beyond {duration_text(RUN_TIME_LIMIT_S)} (README: cost limit)")


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if not isinstance(error, PrsaError) else text


@contextlib.contextmanager
def _run_messages_on_stderr() -> Iterator[None]:
    """The package's INFO log messages (engine choice, resume, invalid point files) as
    ``prsa: ...`` lines on stderr while a sweep-engine run goes on."""
    import logging

    messages = logging.getLogger("comparisons")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("prsa: %(message)s"))
    level = messages.level
    messages.addHandler(handler)
    messages.setLevel(logging.INFO)
    try:
        yield
    finally:
        messages.removeHandler(handler)
        messages.setLevel(level)
