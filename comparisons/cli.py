"""``prsa`` command line: argument parsing and printing only.

Every sub-command accepts ``--params FILE.toml`` (a design file, see
:mod:`mbs_models.parameters`) and ``--json`` (print exactly one JSON object).

One error boundary (:func:`main`): every input is checked before any work
starts (argument types, the design with its derived ranges, model sizes, output
paths, the run's cost); every expected failure is one line on stderr and an exit
status (:mod:`comparisons.errors`): 2 bad input, 3 a failed run, 130 an
interrupt (SIGINT or SIGTERM), 1 an internal error.  Tracebacks only with
``--debug``.  Under ``--json`` stdout holds exactly one JSON object, whatever the
solvers print (:class:`comparisons.console.StdoutGuard`).

New sub-commands plug in with the shared argument types (``_number``,
``_positive``, ``_count``, ``_input_file``, ``_output_dir``, ``_figure_file``),
``_design`` (design with CLI overrides, messages naming the option or the TOML
key), ``_check_model`` (model sizes), ``_output_directory`` (locks, run
directories), :func:`comparisons.cost.check_cost` with ``--allow-long``, and by
raising :class:`~comparisons.errors.InputError` / ``RunFailed`` /
``RunInterrupted``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import signal
import sys
import tempfile
import traceback
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, NoReturn, Sequence

from mbs_models.parameters import ParameterError, PRSADesign, geometry_inconsistencies, load_design
from mbs_models.presets import DEFAULT_PRESET, PRESETS

#: (harmonics, reduction) defaults of prsa hbm (comparisons.hbm; cheap to import)
HBM_DEFAULTS = (5, 10)
_PRESET_HELP = f"modelling preset, one of {', '.join(PRESETS)} (default {DEFAULT_PRESET}; docs/model.md)"

from .console import StdoutGuard
from .errors import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_STATUSES, InputError, PrsaError, RunFailed, RunInterrupted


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


def _positive(name: str, unit: str, high: float = math.inf, why: str = "") -> Callable[[str], float]:
    """A number in (0, high] (finite)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not (value > 0.0 and math.isfinite(value) and value <= high):
            raise argparse.ArgumentTypeError(
                f"{name} = {text} is out of range; allowed (0, {high:g}{']' if math.isfinite(high) else ')'} {unit}"
                + (f": {why}" if why else "")
            )
        return value

    return parse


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
    """A path to read (checked when read: :func:`mbs_models.parameters.load_design`)."""
    return lambda text: _nonempty(option, text)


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
        from .plots import FIGURE_FORMATS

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
    parser.add_argument("--load-share", choices=("uniform", "elastic"), default=None,
                        help="how the axial preload is shared by the threads (default: the design's, uniform)")
    parser.add_argument("--loading", choices=("same-side", "opposite-side"), default=None,
                        help="elastic share: the load leaves the nut at the end where it enters the screw, or at the other")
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


def _physics_changes(args: argparse.Namespace) -> dict[str, Any]:
    """ModelOptions changes from the physics options."""
    names = {"phasing": "phasing", "compliance": "compliance", "nut": "nut", "arrangement": "preload_arrangement"}
    return {field: getattr(args, name) for name, field in names.items() if getattr(args, name, None) is not None}


def _physics_design(args: argparse.Namespace) -> PRSADesign:
    """The design with the load-share and preload overrides."""
    design = _design(args, axial_preload_n=getattr(args, "preload", None))
    changes = {k: getattr(args, k) for k in ("load_share", "loading") if getattr(args, k, None) is not None}
    design = replace(design, **changes) if changes else design
    if design.load_share == "elastic" and getattr(args, "arrangement", None) == "opposed-flanks":
        raise UsageError("--load-share elastic needs --arrangement single-flank (opposed flanks share the preload uniformly)")
    return design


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
        return replace(base, **changes) if changes else base
    except ParameterError as exc:
        given = [f for f in overrides if overrides[f] is not None]
        error = exc
        if error.field not in given:
            for field in given:
                restated = error.for_field(field)
                if restated is not None:
                    error = restated
                    break
        if error.field in _OPTION_OF_FIELD and error.field in given:
            option, factor, _ = _OPTION_OF_FIELD[error.field]
            value = f"{(overrides[error.field] or 0.0) * factor:g}"
            raise UsageError(str(error.named(option, separator=" ", value_text=value))) from None
        where = f" (with the design of --params {args.params})" if getattr(args, "params", None) else ""
        options = ", ".join(_OPTION_OF_FIELD[f][0] for f in given if f in _OPTION_OF_FIELD)
        raise UsageError(f"{options}: {error}{where}" if options else str(error)) from None


def _check_model(design: PRSADesign, options: Any, args: argparse.Namespace | None = None) -> None:
    """Model sizes (:func:`mbs_models.validation.check_model_size`) before building."""
    from mbs_models.validation import check_model_size

    try:
        check_model_size(design, options)
    except ParameterError as exc:
        raise UsageError(f"{_design_source(args)}{exc}") from None


def _design_source(args: argparse.Namespace | None) -> str:
    params = getattr(args, "params", None)
    return f"--params {params}: " if params else "the design: "


def _emit(args: argparse.Namespace, result: Any) -> None:
    guard: StdoutGuard | None = getattr(args, "_guard", None)
    text = json.dumps(result.to_dict(), allow_nan=False) if args.json else result.to_text()
    if guard is not None:
        guard.write(text)
    else:
        print(text)


def _geometry_notes(design: PRSADesign, args: argparse.Namespace) -> None:
    for message in geometry_inconsistencies(design):
        print(f"prsa: geometry warning: {message}", file=sys.stderr)


# -- sub-commands -----------------------------------------------------------------------
def _cmd_stiffness(args: argparse.Namespace) -> None:
    from .stiffness import stiffness_summary

    if args.contact_angle is not None and not (0.0 < args.contact_angle < 90.0):
        raise UsageError(f"--contact-angle {args.contact_angle:g} is out of range; allowed (0, 90) deg")
    design = _design(
        args,
        contact_angle_rad=None if args.contact_angle is None else math.radians(args.contact_angle),
        roller_radius_m=None if args.roller_radius is None else args.roller_radius * 1e-3,
    )
    changes = {k: getattr(args, k) for k in ("load_share", "loading") if getattr(args, k) is not None}
    design = replace(design, **changes) if changes else design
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


def _preset_name(text: str) -> str:
    from mbs_models.presets import PRESETS

    if text not in PRESETS:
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


def _cmd_modes(args: argparse.Namespace) -> None:
    from mbs_models.presets import get_preset

    from .modes import modes_report

    design = _physics_design(args)
    changes = _physics_changes(args)
    try:
        options = get_preset(args.preset).options_for(args.form, **changes)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _check_model(design, options.as_bare() if args.bare else options, args)
    _geometry_notes(design, args)
    stiffness = None if args.thread_stiffness is None else args.thread_stiffness * 1e6
    try:
        report = _solver_step("the eigen-solution",
                              lambda: modes_report(design, args.preset, args.form, stiffness, args.bare, args.n, changes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from .plots import plot_mode_shapes

        plot_mode_shapes(report.result, args.plot, title=f"preset {args.preset}, form {report.form}")
    _emit(args, report)


def _cmd_study(args: argparse.Namespace) -> None:
    from mbs_models.presets import get_preset

    from .studies import CONTACT_ANGLES_DEG, ROLLER_RADII_MM, _design_for, parameter_study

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
    try:
        table = _solver_step("the eigen-solution", lambda: parameter_study(args.parameter, args.preset, design, changes=changes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from .plots import plot_study

        plot_study(table, args.plot)
    _emit(args, table)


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


def _band(text: str) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--band must be LOW:HIGH in Hz, got {text!r}") from None
    if not (0.0 < low < high and math.isfinite(high)):
        raise argparse.ArgumentTypeError(f"--band {text} is out of range; allowed 0 < LOW < HIGH Hz")
    return low, high


def _contacts(text: str) -> int | None:
    from .crosscheck import parse_contacts

    try:
        return parse_contacts(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _screw(text: str) -> tuple[str, int | None]:
    from .crosscheck import parse_screw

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


def _cmd_crosscheck(args: argparse.Namespace) -> None:
    from mbs_models.options import DEFAULT_SCREW_MODES
    from mbs_models.presets import get_preset
    from mbs_models.validation import contact_count, exudyn_coordinates

    from .cost import check_cost, crosscheck_cost
    from .crosscheck import cross_check

    screw, modes = _screw_choice(args, "beam", DEFAULT_SCREW_MODES)
    design = _physics_design(args)
    changes = _physics_changes(args)
    _check_contacts(args.contacts, design)
    try:
        options = get_preset(args.preset).options_for("roller", **changes).at_contact_fidelity(args.contacts)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _check_model(design, options, args)
    if args.contacts is not None:
        _check_model(design, options.at_contact_fidelity(None), args)  # the per-thread linear reference
    cost = crosscheck_cost(design, exudyn_coordinates(design, options), contact_count(design, options))
    check_cost(cost, args.allow_long, "prsa crosscheck", hint="use --contacts lumped:N")
    _geometry_notes(design, args)
    _quiet_exudyn()
    user_function = "vectorized" if changes.get("compliance") == "series" or changes.get("phasing") == "helical" else "symbolic"
    try:
        result = _solver_step("the Exudyn cross-check", lambda: cross_check(
            design, args.preset, args.contacts, args.n, user_function, changes, screw=screw, screw_modes=modes))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _emit(args, result)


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


def _cmd_verify(args: argparse.Namespace) -> None:
    from .verify import verify_hertz_oscillator

    _quiet_exudyn()
    _emit(args, _solver_step("the verification", lambda: verify_hertz_oscillator(progress=not args.json)))


def _output_directory(args: argparse.Namespace, what: str = "FRF run") -> Path | None:
    """``--out`` of a run: not locked by another run, and -- without ``--resume`` --
    not holding an earlier run (which would be overwritten)."""
    from .checkpoints import lock_owner

    if not args.out:
        return None
    out = Path(args.out)
    owner = lock_owner(out)
    if owner is not None:
        raise UsageError(f"--out {args.out} is being written by another prsa run (pid {owner}); wait for it or choose another --out")
    if not args.resume and (out / "run.json").exists():
        raise UsageError(
            f"--out {args.out} already holds an {what} (run.json); add --resume to continue it, or choose a new directory"
        )
    return out


def _resume_command(argv: Sequence[str]) -> str:
    words = [w for w in argv if w != "--resume" and w != "--debug"]
    return "prsa " + shlex.join(words + ["--resume"])


def _cmd_frf(args: argparse.Namespace) -> None:
    from .checkpoints import atomic_write_text, directory_lock
    from .runs import FRFRunSpec, fitted_spec, linear_reference, model_options, prepare_frf_run, run_frf

    default = FRFRunSpec()
    screw, modes = _screw_choice(args, default.screw, default.screw_modes)
    design = _design(args)
    directions = ("up", "down") if args.direction == "both" else (args.direction,)
    try:
        spec = FRFRunSpec(
            preset=args.preset,
            amplitudes_n=args.amplitudes,
            band_hz=args.band,
            method=args.method,
            directions=directions,  # type: ignore[arg-type]
            modes=args.modes,
            lumped_contacts=args.contacts if args.contacts_given else FRFRunSpec().lumped_contacts,
            screw=screw,  # type: ignore[arg-type]
            screw_modes=modes,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the directory of the run to resume)")
    if args.contacts_given:
        _check_contacts(spec.lumped_contacts, design)
    notes = []
    if not args.contacts_given and fitted_spec(spec, design) is not spec:
        spec = fitted_spec(spec, design)
        notes.append(f"the design has {design.threads_per_roller} threads per roller, fewer than the default "
                     f"{FRFRunSpec().lumped_contacts} lumped contacts: running lumped:{spec.lumped_contacts} (one per thread)")
    _check_model(design, model_options(spec), args)
    out = _output_directory(args)
    # bands, amplitudes and cost are checked before anything is simulated
    plans, facts, _ = _solver_step("planning the run", lambda: prepare_frf_run(design, spec, args.workers, args.allow_long))
    for note in notes:
        print(f"prsa: note: {note}", file=sys.stderr)
    _geometry_notes(design, args)
    _quiet_exudyn()
    lock = directory_lock(out) if out is not None else _no_lock()
    with lock:
        try:
            result = run_frf(design, spec, args.out, resume=args.resume, progress=not args.json, workers=args.workers,
                             planned=(plans, facts))
        except OSError as exc:
            raise RunFailed(_disk_failure(exc, args.out)) from exc
        if out is not None:
            from .plots import plot_backbones, plot_frf_run

            try:
                atomic_write_text(out / "frf.json", json.dumps(result.to_dict(), allow_nan=False, indent=1))
                if result.jobs and not result.interrupted:  # an interrupt stops at once: no figures
                    reference = linear_reference(design, spec, result.plans)
                    plot_frf_run(result, out / "frf.png", reference)
                    plot_backbones(result, out / "backbones.png")
                    from .compare import model_frfs
                    from .measured import write_frf_csv, write_uff58

                    curves = model_frfs(result)
                    if curves:
                        write_frf_csv(out / "frf_curves.csv", curves)
                        write_uff58(out / "frf.uff", curves)
            except OSError as exc:
                raise RunFailed(_disk_failure(exc, args.out)) from exc
    _emit(args, result)
    done = sum(1 for job in result.jobs if job.complete)
    total = sum(len(p.amplitudes_n) for p in result.plans)
    if result.interrupted:
        kept = (f"{done} of {total} jobs finished and are saved in {args.out}; resume with: {_resume_command(args.argv)}"
                if out is not None else f"{done} of {total} jobs had finished (nothing saved: no --out)")
        raise RunInterrupted(f"interrupted: {kept}")
    if not result.ok:
        problems = result.problems()
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        saved = f"; the finished jobs are in {args.out}, --resume reruns the rest" if out is not None else ""
        raise RunFailed(f"{total - done} of {total} jobs did not give a valid result: {problems[0] if problems else 'jobs missing'}"
                        f"{more}{saved}")


def _cmd_hbm(args: argparse.Namespace) -> None:
    from .checkpoints import atomic_write_text, directory_lock
    from .hbm import HBMSpec, run_hbm
    from .runs import check_plans, model_options, plan_run

    design = _design(args)
    try:
        spec = HBMSpec(
            preset=args.preset,
            amplitudes_n=args.amplitudes,
            band_hz=args.band,
            modes=args.modes,
            harmonics=args.harmonics,
            reduction=args.reduction,
            lumped_contacts=args.contacts if args.contacts_given else HBMSpec().lumped_contacts,
            workers=args.workers or os.cpu_count() or 1,
        )
    except ValueError as exc:
        raise UsageError(_option_message(str(exc))) from None
    if args.contacts_given:
        _check_contacts(spec.lumped_contacts, design)
    _check_model(design, model_options(spec.frf_spec()), args)
    out = Path(args.out) if args.out else None
    if out is not None:
        from .checkpoints import lock_owner

        owner = lock_owner(out)
        if owner is not None:
            raise UsageError(f"--out {args.out} is being written by another prsa run (pid {owner}); wait for it or choose another --out")
    # bands (a mode inside, enough half-power widths) and amplitudes (above the
    # solver's resolution) are checked before anything is solved; no FFT-bin limit
    plans, _ = _solver_step("planning the run", lambda: plan_run(design, spec.frf_spec()))
    check_plans(plans, replace(spec.frf_spec(), method="stepped"))
    _geometry_notes(design, args)
    progress = None if args.json else (lambda label: print(f"prsa hbm: {label}", file=sys.stderr, flush=True))
    result = _solver_step("the harmonic balance", lambda: run_hbm(design, spec, progress=progress))
    if out is not None:
        from .hbm_plots import branch_rows, plot_hbm
        from .measured import write_frf_csv, write_uff58
        from .tables import write_csv

        try:
            out.mkdir(parents=True, exist_ok=True)
            with directory_lock(out):
                atomic_write_text(out / "hbm.json", json.dumps(result.to_dict(), allow_nan=False, indent=1))
                plot_hbm(result, out / "hbm.png")
                write_csv(out / "hbm_branches.csv", ["mode", "label", "amplitude_n", "frequency_hz", "response_amplitude_um",
                                                     "stable", "contact_open_fraction"], branch_rows(result))
                records = result.frf_records()
                if records:
                    write_frf_csv(out / "hbm_frf.csv", records)
                    write_uff58(out / "hbm.uff", records)
        except OSError as exc:
            raise RunFailed(f"writing{' ' + exc.filename if exc.filename else ''} failed: {exc.strerror or exc}") from exc
    _emit(args, result)
    if result.incomplete:
        first = result.incomplete[0]
        more = f" (and {len(result.incomplete) - 1} more)" if len(result.incomplete) > 1 else ""
        raise RunFailed(
            f"{len(result.incomplete)} of {len(result.branches)} branches stopped early: mode {first.mode} at "
            f"{first.amplitude_n:g} N: {first.branch.message}{more}; the points computed are "
            f"{'in ' + str(args.out) if out is not None else 'printed above'}"
        )


def _option_message(message: str) -> str:
    """Name the command-line option in a spec error (``harmonics = 0 ...`` -> ``--harmonics 0 ...``)."""
    for name in ("harmonics", "reduction", "amplitudes_n", "band_hz", "modes", "time_samples"):
        option = "--" + name.replace("_n", "").replace("_hz", "").replace("_", "-")
        if message.startswith(name + " "):
            return option + message[len(name):]
    return message


def _cmd_compare(args: argparse.Namespace) -> None:
    from .checkpoints import atomic_write_text
    from .compare import compare_measured, plot_comparison
    from .measured import MeasuredFileError

    design = _design(args)
    try:
        comparison = _solver_step("the comparison", lambda: compare_measured(design, args.measured, args.preset))
    except MeasuredFileError as exc:
        raise UsageError(f"--measured {exc}" if not str(exc).startswith("--measured") else str(exc)) from None
    if args.out:
        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
            plot_comparison(comparison, out / "compare.png")
            atomic_write_text(out / "compare.json", json.dumps(comparison.to_dict(), allow_nan=False, indent=1))
        except OSError as exc:
            raise RunFailed(f"writing{' ' + exc.filename if exc.filename else ''} failed: {exc.strerror or exc}") from exc
    _emit(args, comparison)


def _cmd_sweep(args: argparse.Namespace) -> None:
    import logging

    from .sweep_engines import EngineError
    from .sweeps import SweepInterrupted, default_out_dir, load_sweep_spec, run_sweep, sigterm_as_interrupt

    spec = load_sweep_spec(args.spec, args.params)  # validates every point before anything runs
    out = args.out or str(default_out_dir(spec))
    messages = logging.getLogger("comparisons")  # engine choice, resume, invalid point files
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("prsa: %(message)s"))
    level = messages.level
    messages.addHandler(handler)
    messages.setLevel(logging.INFO)
    try:
        with sigterm_as_interrupt():
            result = run_sweep(spec, out, resume=args.resume, scheduler=args.scheduler, workers=args.workers, progress=True)
    except EngineError as exc:
        raise UsageError(str(exc)) from None
    except SweepInterrupted as exc:
        r = exc.result
        params = f" --params {args.params}" if args.params else ""
        print(
            f"prsa: sweep interrupted: {r.done} done and {r.failed} failed of {r.points} points are saved in {out}; "
            f"continue with: prsa sweep {args.spec}{params} --out {out} --resume",
            file=sys.stderr,
        )
        raise KeyboardInterrupt from None
    finally:
        messages.removeHandler(handler)
        messages.setLevel(level)
    _emit(args, result)


class _no_lock:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: Any) -> None:
        return None


def _disk_failure(exc: OSError, out: str | None) -> str:
    where = f" {exc.filename}" if exc.filename else ""
    kept = f"; the jobs finished before it are kept in {out} (--resume goes on)" if out else ""
    return f"writing{where} failed: {exc.strerror or exc}{kept}"


def _cmd_report(args: argparse.Namespace) -> None:
    from .report import prepare_report, write_report_data

    design = _design(args)
    try:
        _solver_step("planning the report", lambda: prepare_report(design, args.out, quick=args.quick,
                                                                   workers=args.workers, allow_long=args.allow_long))
    except ParameterError as exc:
        raise UsageError(f"{_design_source(args)}{exc}") from None
    _geometry_notes(design, args)
    _quiet_exudyn()
    try:
        path, data = _solver_step("the report", lambda: write_report_data(design, args.out, quick=args.quick,
                                                                          workers=args.workers, progress=True))
    except OSError as exc:
        raise RunFailed(f"writing the report failed: {exc.strerror or exc}{' (' + exc.filename + ')' if exc.filename else ''}; "
                        f"{args.out} is left as it was") from exc
    except KeyboardInterrupt:
        raise RunInterrupted(f"interrupted: the report was not written; {args.out} is left as it was") from None
    print(f"report written to {path}")
    if not data.frf.ok:
        problems = data.frf.problems()
        raise RunFailed(f"the report's FRF run did not give a valid result for every job: "
                        f"{problems[0] if problems else 'jobs missing'} (the report says which)")


def _frf_default_screw() -> str:
    from .runs import FRFRunSpec

    spec = FRFRunSpec()
    return spec.screw if spec.screw == "beam" else f"reduced:{spec.screw_modes}"


def build_parser() -> argparse.ArgumentParser:
    """The ``prsa`` argument parser."""
    epilog = "exit status:\n" + "\n".join(f"  {code:>3}  {meaning}" for code, meaning in EXIT_STATUSES)
    parser = _Parser(prog="prsa", description="Dynamics of planetary roller screw assemblies.", epilog=epilog,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure (also accepted after the command)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("stiffness", help="Hertz thread-contact and assembly stiffness")
    p.add_argument("--contact-angle", type=_number, metavar="DEG", help="thread contact angle from the radial plane [deg], (0, 90)")
    p.add_argument("--roller-radius", type=_number, metavar="MM", help="roller pitch radius [mm]; the nut radius follows")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--thread-load", type=_positive("--thread-load", "N"), metavar="N", help="normal load on one thread contact [N]")
    load.add_argument("--axial-load", type=_positive("--axial-load", "N"), metavar="N", help="total axial load [N] (default: the design preload)")
    p.add_argument("--method", choices=("exact", "hamrock-brewe"), default="exact", help="Hertz solution (default exact)")
    _add_load_share(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_stiffness)

    p = sub.add_parser("modes", help="linear FE eigen-modes of the screw on its thread springs")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--form", choices=("study", "roller"), default=None, help="model form (default: the preset's, study)")
    p.add_argument(
        "--thread-stiffness",
        type=_positive("--thread-stiffness", "N/µm", high=1e6,
                       why="above 1e6 N/µm the threads act as rigid (the modes change by < 0.01 %) and round-off takes over"),
        metavar="N_PER_UM",
        help="series tangent stiffness per thread [N/µm] instead of Hertz at the preload",
    )
    p.add_argument("--bare", action="store_true", help="bare screw: no springs, no added masses, free ends")
    p.add_argument("--n", type=_count("--n", 1, 400), default=12, help="number of modes (default 12)")
    p.add_argument("--plot", metavar="FILE", type=_figure_file("--plot"), help="write mode shapes (PNG, PDF, SVG, ...)")
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_modes)

    p = sub.add_parser("study", help="parameter study of contact angle, roller radius or axial preload")
    p.add_argument("parameter", choices=("contact-angle", "roller-radius", "preload"))
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--plot", metavar="FILE", type=_figure_file("--plot"), help="write the study curves (PNG, PDF, SVG, ...)")
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_study)

    p = sub.add_parser("crosscheck", help="Exudyn linearisation against the linear FE model")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N", help="contact fidelity (default per-thread)")
    p.add_argument("--n", type=_count("--n", 1, 100), default=8, help="number of elastic modes (default 8)")
    _add_physics(p)
    _add_screw_options(p, "beam")
    _add_allow_long(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_crosscheck)

    p = sub.add_parser("verify", help="analytic verification cases")
    p.add_argument("case", choices=("hertz-oscillator",))
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    p.set_defaults(handler=_cmd_verify, params=None)

    p = sub.add_parser("frf", help="nonlinear time-domain FRFs at several force amplitudes (Exudyn)")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--amplitudes", type=_amplitudes, default=None, metavar="N,N,..",
                   help="force amplitudes [N] for every mode (default: per mode 0.05, 0.4, 1.0 x its contact-loss force estimate)")
    p.add_argument("--band", type=_band, default=None, metavar="LOW:HIGH", help="one band for all modes [Hz] (default: +-12 %% around each mode)")
    p.add_argument("--method", choices=("sweep", "stepped"), default="sweep")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both")
    p.add_argument("--modes", type=int, choices=(1, 2), default=2, help="analyse f1 only (1) or f1 and f2 (2, default)")
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N",
                   help="contact fidelity of the Exudyn model (default: the benchmarked default fidelity)")
    _add_screw_options(p, _frf_default_screw())
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None, help="parallel processes (default: all cores)")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="write every finished amplitude, frf.json and figures here")
    p.add_argument("--resume", action="store_true", help="reuse the finished amplitudes in --out DIR")
    _add_allow_long(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_frf)

    p = sub.add_parser("hbm", help="steady-state nonlinear FRFs by harmonic balance: branches, stability, folds, backbones")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--modes", type=int, choices=(1, 2), default=2, help="analyse f1 only (1) or f1 and f2 (2, default)")
    p.add_argument("--amplitudes", type=_amplitudes, default=None, metavar="N,N,..",
                   help="force amplitudes [N] for every mode (default: as prsa frf, per mode 0.05, 0.4, 1.0 x its contact-loss force estimate)")
    p.add_argument("--band", type=_band, default=None, metavar="LOW:HIGH", help="one band for all modes [Hz] (default: as prsa frf)")
    p.add_argument("--harmonics", type=_count("--harmonics", 1, 64), default=HBM_DEFAULTS[0], metavar="H",
                   help=f"harmonics H, 1-64 (default {HBM_DEFAULTS[0]}; docs/harmonic_balance.md)")
    p.add_argument("--reduction", type=_count("--reduction", 1, 200), default=HBM_DEFAULTS[1], metavar="R",
                   help=f"normal modes of the reduced model, 1-200, plus 2 static corrections (default {HBM_DEFAULTS[1]})")
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N",
                   help="contact fidelity (default: as prsa frf)")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"),
                   help="write hbm.json, hbm.png, hbm_branches.csv, hbm_frf.csv and hbm.uff here")
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None,
                   help="parallel processes for the branches and backbones (default: all cores; the result does not depend on it)")
    _add_common(p)
    p.set_defaults(handler=_cmd_hbm)

    p = sub.add_parser("compare", help="a measured FRF (UFF 58 or CSV) against the model's linear FRF")
    p.add_argument("--measured", metavar="FILE", required=True, type=_input_file("--measured"), help="measured FRF: .uff/.unv (dataset 58) or .csv (docs/frf.md)")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="write compare.png and compare.json here")
    _add_common(p)
    p.set_defaults(handler=_cmd_compare)


    p = sub.add_parser("sweep", help="design-space sweep on Dask or a process pool: resumable, a table and maps (docs/sweeps.md)")
    p.add_argument("spec", metavar="SPEC.toml", type=_input_file("SPEC.toml"), help="sweep spec: job, preset, swept parameters (docs/sweeps.md)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, tcp://HOST:PORT (default: a LocalCluster)")
    p.add_argument("--workers", type=_count("--workers", 1, 1024), default=None,
                   help="local worker processes (default: all cores); with --scheduler, the workers to wait for")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="sweep directory: manifest, point files, results.csv, sweep.png (default sweeps/NAME)")
    p.add_argument("--resume", action="store_true", help="run only the missing points of the sweep in --out DIR")
    _add_common(p)
    p.set_defaults(handler=_cmd_sweep)

    p = sub.add_parser("report", help="the main job: a Markdown report with figures and data")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), default="report", help="output directory (default ./report)")
    p.add_argument("--quick", action="store_true", help="about 1 minute instead of 3: the same model and harmonic balance; time-domain sweeps only at the highest force, 3x faster, omega h 0.3; no compliance readings, time-domain HB check or oscillator verification")
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None, help="parallel processes (default: all cores)")
    p.add_argument("--params", metavar="FILE", type=_input_file("--params"), help="design parameters (TOML); default: the study's Table 1")
    _add_allow_long(p)
    p.set_defaults(handler=_cmd_report, json=False)
    return parser


def _add_allow_long(parser: argparse.ArgumentParser) -> None:
    from .cost import RUN_TIME_LIMIT_S, duration_text

    parser.add_argument("--allow-long", action="store_true",
                        help=f"run even if the run is estimated beyond {duration_text(RUN_TIME_LIMIT_S)} (README: cost limit)")


def _value_options(parser: argparse.ArgumentParser) -> tuple[set[str], set[str]]:
    """(options that take one value, every option string) over all sub-commands."""
    takes, every = set(), set()
    parsers = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            parsers += list(action.choices.values())
    for p in parsers:
        for action in p._actions:
            every.update(action.option_strings)
            if action.option_strings and action.nargs is None and not isinstance(
                action, (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._HelpAction)
            ):
                takes.update(action.option_strings)
    return takes, every


def _join_dash_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--band -1:100`` -> ``--band=-1:100``: argparse takes a value starting with '-'
    for an option ("expected one argument"), so it never reaches the range check."""
    takes, every = _value_options(parser)
    out: list[str] = []
    i = 0
    while i < len(argv):
        word = argv[i]
        if word in takes and i + 1 < len(argv) and argv[i + 1].startswith("-") and argv[i + 1] not in every \
                and argv[i + 1] != "--" and not any(argv[i + 1].startswith(o + "=") for o in every):
            out.append(f"{word}={argv[i + 1]}")
            i += 2
            continue
        out.append(word)
        i += 1
    return out


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if not isinstance(error, PrsaError) else text


def _message(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"prsa: error: {text}".replace("prsa: error: prsa", "prsa")


def _interrupt(signum: int, frame: Any) -> None:
    """SIGTERM (and SIGINT) in the main process: the KeyboardInterrupt path of every
    command (finished work is kept, workers are stopped, the exit status is 130);
    the flag of :mod:`mbs_models.interrupts` stops a running time integration."""
    from mbs_models import interrupts

    interrupts.request()
    raise KeyboardInterrupt


def _show_warning(message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
    print(f"prsa: warning: {category.__name__}: {' '.join(str(message).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``prsa`` console script; returns the exit status.

    The one error boundary: :class:`~comparisons.errors.PrsaError` (input 2,
    failed run 3, interrupt 130), design errors (2), interrupts (130), anything
    else an internal error (1); each one line on stderr, the traceback only with
    ``--debug``.
    """
    raw = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in raw
    raw = [w for w in raw if w != "--debug"]
    parser = build_parser()
    # the models' dense matrices are small (<= ~1000): one BLAS thread is faster, and
    # several threads spin-wait badly on a loaded machine (measured 20x slower)
    import threadpoolctl

    from .workers import keep_freed_memory

    keep_freed_memory()  # the solvers' inner loops reuse freed arrays (comparisons.workers)
    with threadpoolctl.threadpool_limits(1):
        return _main(parser, raw, debug)


def _main(parser: argparse.ArgumentParser, raw: list[str], debug: bool) -> int:
    in_main_thread = _is_main_thread()
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)} if in_main_thread else {}
    guard: StdoutGuard | None = None
    try:
        args = parser.parse_args(_join_dash_values(parser, raw))
        args.debug = debug
        args.argv = raw
        args.contacts_given = any(a == "--contacts" or a.startswith("--contacts=") for a in raw)
        if getattr(args, "json", False):
            guard = StdoutGuard().__enter__()
            args._guard = guard
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _show_warning
            status = args.handler(args)
        return EXIT_OK if status is None else int(status)
    except PrsaError as exc:
        _report(exc, debug, f"prsa: {' '.join(str(exc).split())}" if isinstance(exc, RunInterrupted) else None)
        return exc.exit_status
    except ParameterError as exc:
        _report(exc, debug)
        return 2
    except KeyboardInterrupt:
        _report(None, debug, "prsa: interrupted")
        return EXIT_INTERRUPTED
    except MemoryError as exc:
        _report(exc, debug, "prsa: error: out of memory; a smaller design or --contacts lumped:N needs less")
        return RunFailed.exit_status
    except Exception as exc:  # a bug: one line, the traceback with --debug
        _report(exc, debug, f"prsa: internal error: {_one_line(exc)} (rerun with --debug for the traceback)")
        return EXIT_INTERNAL
    finally:
        if guard is not None:
            guard.__exit__(None, None, None)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _report(error: BaseException | None, debug: bool, line: str | None = None) -> None:
    if debug and error is not None:
        traceback.print_exception(error, file=sys.stderr)
    print(line if line is not None else _message(error), file=sys.stderr)  # type: ignore[arg-type]
    try:
        sys.stderr.flush()
    except (OSError, ValueError):  # pragma: no cover
        pass


def _is_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
