"""``prsa`` command line: argument parsing and printing only.

Every sub-command accepts ``--params FILE.toml`` (a design file, see
:mod:`mbs_models.parameters`) and ``--json`` (print exactly one JSON object).
Bad input exits with status 2 and a one-line message naming the parameter and its
allowed range.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from dataclasses import replace
from typing import Any, Callable, NoReturn, Sequence

from mbs_models.parameters import ParameterError, PRSADesign, geometry_inconsistencies, load_design
from mbs_models.presets import DEFAULT_PRESET, PRESETS

#: (harmonics, reduction) defaults of prsa hbm (comparisons.hbm; cheap to import)
HBM_DEFAULTS = (5, 10)
_PRESET_HELP = f"modelling preset, one of {', '.join(PRESETS)} (default {DEFAULT_PRESET}; docs/model.md)"


class UsageError(Exception):
    """Bad command-line input (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


#: design field -> (option, display factor, unit) for messages about CLI overrides
_OPTION_OF_FIELD = {
    "contact_angle_rad": ("--contact-angle", 180.0 / math.pi, "deg"),
    "roller_radius_m": ("--roller-radius", 1e3, "mm"),
}


def _positive(name: str, unit: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not (value > 0.0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"{name} = {text} is out of range; allowed (0, inf) {unit}")
        return value

    return parse


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE", help="design parameters (TOML); default: the study's Table 1")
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


def _design(args: argparse.Namespace, **overrides: float | None) -> PRSADesign:
    """Design from ``--params`` with command-line overrides (SI values)."""
    base = load_design(args.params) if args.params else PRSADesign()
    changes = {k: v for k, v in overrides.items() if v is not None}
    try:
        if "roller_radius_m" in changes:
            base = base.with_roller_radius(changes.pop("roller_radius_m"))
        return replace(base, **changes) if changes else base
    except ParameterError as exc:
        if exc.key in _OPTION_OF_FIELD:
            option, factor, unit = _OPTION_OF_FIELD[exc.key]
            value = (overrides[exc.key] or 0.0) * factor
            raise UsageError(f"{option} {value:g} is out of range; allowed {exc.allowed}") from None
        raise


def _emit(args: argparse.Namespace, result: Any) -> None:
    if args.json:
        print(json.dumps(result.to_dict(), allow_nan=False))
    else:
        print(result.to_text())


def _geometry_notes(design: PRSADesign, args: argparse.Namespace) -> None:
    for message in geometry_inconsistencies(design):
        print(f"prsa: geometry warning: {message}", file=sys.stderr)


# -- sub-commands -----------------------------------------------------------------------
def _cmd_stiffness(args: argparse.Namespace) -> None:
    from .stiffness import stiffness_summary

    if args.contact_angle is not None and not (0.0 < args.contact_angle < 90.0):
        raise UsageError(f"--contact-angle {args.contact_angle:g} is out of range; allowed (0, 90) deg")
    if args.roller_radius is not None and not (args.roller_radius > 0.0):
        raise UsageError(f"--roller-radius {args.roller_radius:g} is out of range; allowed (0, 10000) mm")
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
    from .modes import modes_report

    design = _physics_design(args)
    _geometry_notes(design, args)
    stiffness = None if args.thread_stiffness is None else args.thread_stiffness * 1e6
    try:
        report = modes_report(design, args.preset, args.form, stiffness, args.bare, args.n, _physics_changes(args))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from .plots import plot_mode_shapes

        plot_mode_shapes(report.result, args.plot, title=f"preset {args.preset}, form {report.form}")
    _emit(args, report)


def _cmd_study(args: argparse.Namespace) -> None:
    from .studies import parameter_study

    design = _physics_design(args)
    try:
        table = parameter_study(args.parameter, args.preset, design, changes=_physics_changes(args))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.plot:
        from .plots import plot_study

        plot_study(table, args.plot)
    _emit(args, table)


def _amplitudes(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--amplitudes must be a comma-separated list of forces in N, got {text!r}") from None
    if not values or any(not (v > 0.0 and math.isfinite(v)) for v in values):
        raise argparse.ArgumentTypeError(f"--amplitudes {text} is out of range; allowed forces in (0, inf) N")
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

    from .crosscheck import cross_check

    screw, modes = _screw_choice(args, "beam", DEFAULT_SCREW_MODES)
    design = _physics_design(args)
    _geometry_notes(design, args)
    changes = _physics_changes(args)
    user_function = "vectorized" if changes.get("compliance") == "series" or changes.get("phasing") == "helical" else "symbolic"
    try:
        result = cross_check(design, args.preset, args.contacts, args.n, user_function, changes, screw=screw, screw_modes=modes)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _emit(args, result)


def _cmd_verify(args: argparse.Namespace) -> None:
    from .verify import verify_hertz_oscillator

    _emit(args, verify_hertz_oscillator(progress=not args.json))


def _cmd_frf(args: argparse.Namespace) -> None:
    from .runs import FRFRunSpec, linear_reference, run_frf

    default = FRFRunSpec()
    screw, modes = _screw_choice(args, default.screw, default.screw_modes)
    design = _design(args)
    _geometry_notes(design, args)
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
    result = run_frf(design, spec, args.out, resume=args.resume, progress=not args.json, workers=args.workers)
    if args.out:
        from pathlib import Path

        from .plots import plot_backbones, plot_frf_run

        from .compare import model_frfs
        from .measured import write_frf_csv, write_uff58

        out = Path(args.out)
        (out / "frf.json").write_text(json.dumps(result.to_dict(), allow_nan=False, indent=1))
        if result.jobs:
            reference = linear_reference(design, spec, result.plans)
            plot_frf_run(result, out / "frf.png", reference)
            plot_backbones(result, out / "backbones.png")
            curves = model_frfs(result)
            if curves:
                write_frf_csv(out / "frf_curves.csv", curves)
                write_uff58(out / "frf.uff", curves)
    _emit(args, result)


def _cmd_hbm(args: argparse.Namespace) -> None:
    from .hbm import HBMSpec, run_hbm

    design = _design(args)
    _geometry_notes(design, args)
    try:
        spec = HBMSpec(
            preset=args.preset,
            amplitudes_n=args.amplitudes,
            band_hz=args.band,
            modes=args.modes,
            harmonics=args.harmonics,
            reduction=args.reduction,
            lumped_contacts=args.contacts if args.contacts_given else HBMSpec().lumped_contacts,
        )
    except ValueError as exc:
        raise UsageError(_option_message(str(exc))) from None
    progress = None if args.json else (lambda label: print(f"prsa hbm: {label}", file=sys.stderr, flush=True))
    result = run_hbm(design, spec, progress=progress)
    if args.out:
        from pathlib import Path

        from .hbm_plots import branch_rows, plot_hbm
        from .measured import write_frf_csv, write_uff58
        from .tables import write_csv

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "hbm.json").write_text(json.dumps(result.to_dict(), allow_nan=False, indent=1))
        plot_hbm(result, out / "hbm.png")
        write_csv(out / "hbm_branches.csv", ["mode", "label", "amplitude_n", "frequency_hz", "response_amplitude_um", "stable",
                                             "contact_open_fraction"], branch_rows(result))
        records = result.frf_records()
        if records:
            write_frf_csv(out / "hbm_frf.csv", records)
            write_uff58(out / "hbm.uff", records)
    _emit(args, result)


def _option_message(message: str) -> str:
    """Name the command-line option in a spec error (``harmonics = 0 ...`` -> ``--harmonics 0 ...``)."""
    for name in ("harmonics", "reduction", "amplitudes_n", "band_hz", "modes", "time_samples"):
        option = "--" + name.replace("_n", "").replace("_hz", "").replace("_", "-")
        if message.startswith(name + " "):
            return option + message[len(name):]
    return message


def _cmd_compare(args: argparse.Namespace) -> None:
    from .compare import compare_measured, plot_comparison
    from .measured import MeasuredFileError

    design = _design(args)
    try:
        comparison = compare_measured(design, args.measured, args.preset)
    except MeasuredFileError as exc:
        raise UsageError(str(exc)) from None
    if args.out:
        from pathlib import Path

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        plot_comparison(comparison, out / "compare.png")
        (out / "compare.json").write_text(json.dumps(comparison.to_dict(), allow_nan=False, indent=1))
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


def _cmd_report(args: argparse.Namespace) -> None:
    from .report import write_report

    design = _design(args)
    path = write_report(design, args.out, quick=args.quick, workers=args.workers, progress=True)
    print(f"report written to {path}")


def _frf_default_screw() -> str:
    from .runs import FRFRunSpec

    spec = FRFRunSpec()
    return spec.screw if spec.screw == "beam" else f"reduced:{spec.screw_modes}"


def build_parser() -> argparse.ArgumentParser:
    """The ``prsa`` argument parser."""
    parser = _Parser(prog="prsa", description="Dynamics of planetary roller screw assemblies.")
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
        type=_positive("--thread-stiffness", "N/µm"),
        metavar="N_PER_UM",
        help="series tangent stiffness per thread [N/µm] instead of Hertz at the preload",
    )
    p.add_argument("--bare", action="store_true", help="bare screw: no springs, no added masses, free ends")
    p.add_argument("--n", type=_count("--n", 1, 400), default=12, help="number of modes (default 12)")
    p.add_argument("--plot", metavar="FILE", help="write mode shapes (PNG)")
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_modes)

    p = sub.add_parser("study", help="parameter study of contact angle, roller radius or axial preload")
    p.add_argument("parameter", choices=("contact-angle", "roller-radius", "preload"))
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--plot", metavar="FILE", help="write the study curves (PNG)")
    _add_physics(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_study)

    p = sub.add_parser("crosscheck", help="Exudyn linearisation against the linear FE model")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N", help="contact fidelity (default per-thread)")
    p.add_argument("--n", type=_count("--n", 1, 100), default=8, help="number of elastic modes (default 8)")
    _add_physics(p)
    _add_screw_options(p, "beam")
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
    p.add_argument("--out", metavar="DIR", help="write every finished amplitude, frf.json and figures here")
    p.add_argument("--resume", action="store_true", help="reuse the finished amplitudes in --out DIR")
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
    p.add_argument("--out", metavar="DIR", help="write hbm.json, hbm.png, hbm_branches.csv, hbm_frf.csv and hbm.uff here")
    _add_common(p)
    p.set_defaults(handler=_cmd_hbm)

    p = sub.add_parser("compare", help="a measured FRF (UFF 58 or CSV) against the model's linear FRF")
    p.add_argument("--measured", metavar="FILE", required=True, help="measured FRF: .uff/.unv (dataset 58) or .csv (docs/frf.md)")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--out", metavar="DIR", help="write compare.png and compare.json here")
    _add_common(p)
    p.set_defaults(handler=_cmd_compare)


    p = sub.add_parser("sweep", help="design-space sweep on Dask or a process pool: resumable, a table and maps (docs/sweeps.md)")
    p.add_argument("spec", metavar="SPEC.toml", help="sweep spec: job, preset, swept parameters (docs/sweeps.md)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, tcp://HOST:PORT (default: a LocalCluster)")
    p.add_argument("--workers", type=_count("--workers", 1, 1024), default=None,
                   help="local worker processes (default: all cores); with --scheduler, the workers to wait for")
    p.add_argument("--out", metavar="DIR", help="sweep directory: manifest, point files, results.csv, sweep.png (default sweeps/NAME)")
    p.add_argument("--resume", action="store_true", help="run only the missing points of the sweep in --out DIR")
    _add_common(p)
    p.set_defaults(handler=_cmd_sweep)

    p = sub.add_parser("report", help="the main job: a Markdown report with figures and data")
    p.add_argument("--out", metavar="DIR", default="report", help="output directory (default ./report)")
    p.add_argument("--quick", action="store_true", help="shorter nonlinear runs (smaller model, fewer amplitudes)")
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None, help="parallel processes (default: all cores)")
    p.add_argument("--params", metavar="FILE", help="design parameters (TOML); default: the study's Table 1")
    p.set_defaults(handler=_cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``prsa`` console script; returns the exit status."""
    parser = build_parser()
    # the models' dense matrices are small (<= ~1000): one BLAS thread is faster, and
    # several threads spin-wait badly on a loaded machine (measured 20x slower)
    import threadpoolctl

    with threadpoolctl.threadpool_limits(1):
        return _run(parser, argv)


def _run(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        raw = list(sys.argv[1:] if argv is None else argv)
        args = parser.parse_args(raw)
        args.contacts_given = any(a == "--contacts" or a.startswith("--contacts=") for a in raw)
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            args.handler(args)
    except UsageError as exc:
        print(f"prsa: error: {exc}".replace("prsa: error: prsa", "prsa"), file=sys.stderr)
        return 2
    except ParameterError as exc:
        print(f"prsa: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("prsa: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
