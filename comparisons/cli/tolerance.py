"""``prsa tolerance``: what a tolerance class does to load sharing, stiffness, frequencies and
contact loss (docs/tolerance.md).

    prsa tolerance --classes [--json]
    prsa tolerance --class C --samples N [--seed S] [--job stiffness|modes|hbm] [--preset P]
                   [--contacts per-thread|lumped:N] [--axial-load N] [--out DIR] [--scheduler ADDRESS]
                   [--workers N] [--resume]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from typing import Any

from comparisons.cli.arguments import (
    _axial_load,
    _run_messages_on_stderr,
    UsageError,
    _add_common,
    _contacts,
    _count,
    _design,
    _checkpoint_rejections,
    _emit,
    _geometry_notes,
    _output_dir,
)
from comparisons.runtime.errors import RunFailed, RunInterrupted


@dataclass(frozen=True)
class _ClassList:
    """``prsa tolerance --classes``: the classes with their deviations and what they sample."""

    engaged_length_m: float

    def to_dict(self) -> dict[str, Any]:
        from mbs_models.tolerance_classes import (
            LIMIT_IN_SIGMA,
            SOURCE,
            class_table,
            sampled_fields,
        )

        return {
            "classes": class_table(self.engaged_length_m),
            "engaged_length_mm": self.engaged_length_m * 1e3,
            "sampled_errors": list(sampled_fields()),
            "limit_in_sigma": LIMIT_IN_SIGMA,
            "source": SOURCE,
        }

    def to_text(self) -> str:
        d = self.to_dict()
        lines = [
            f"PRSA tolerance classes (lead accuracy, ISO 3408-3 grades), engaged length {d['engaged_length_mm']:g} mm",
            "",
            f"  {'class':<6}{'grade':>6}{'e_p':>8}{'v_300p':>8}{'v_2pi_p':>9}{'lead limit':>12}{'start limit':>13}  [µm]",
        ]
        for c in d["classes"]:
            lines.append(f"  {c['name']:<6}{c['iso_3408_3_grade']:>6}{c['e_p_um']:>8g}{c['v_300p_um']:>8g}"
                         f"{c['v_2pi_p_um']:>9g}{c['lead_deviation_limit_um']:>12.3g}{c['start_offset_limit_um']:>13.3g}")
        lines += [
            "",
            "  lead limit: v_300p scaled to the engaged length (screw and nut lead, every roller's pitch);",
            "  start limit: v_2pi_p / 2 for every start of the multi-start screw and nut;",
            f"  each error normal with sigma = limit / {d['limit_in_sigma']:g}, truncated at the limit.",
            f"  source: {d['source']}",
        ]
        return "\n".join(lines)


def _cmd_tolerance(args: argparse.Namespace) -> None:
    from comparisons.sweeps.engines import EngineError
    from comparisons.sweeps.run import sigterm_as_interrupt
    from comparisons.tolerance.run import ToleranceInterrupted, run_tolerance
    from comparisons.tolerance.spec import ToleranceSpecError, make_tolerance_spec
    from mbs_models.parameter_ranges import ParameterError

    design = _design(args)
    if args.classes:
        _emit(args, _ClassList(design.threads_per_roller * design.thread_pitch_m))
        return
    missing = [option for option, value in (("--class", args.tolerance_class), ("--samples", args.samples))
               if value is None]
    if missing:
        raise UsageError(f"prsa tolerance: {' and '.join(missing)} required (or --classes to list the classes)")
    _geometry_notes(design, args)
    try:
        contacts = args.contacts if getattr(args, "contacts_given", False) else None
        if getattr(args, "contacts_given", False) and args.job != "hbm":
            raise ToleranceSpecError("--contacts", "--contacts applies to --job hbm only", "--job hbm")
        spec = make_tolerance_spec(args.tolerance_class, args.samples, args.seed, args.job, args.preset,
                                   args.axial_load, design, args.params or "default", hbm_contacts=contacts,
                                   phasing=args.phasing)
        _ = spec.sample_list  # every sample's design is built (and checked) before anything runs
    except ToleranceSpecError as exc:
        raise UsageError(str(exc)) from None
    except ParameterError as exc:  # a sampled design outside a range (e.g. errors beyond 200 µm)
        source = f"--params {args.params}: " if args.params else ""
        raise UsageError(f"{source}{exc}") from None
    if design.load_share != "three-body":
        print(f"prsa: note: the tolerance study uses load_share = 'three-body' (the design's is {design.load_share!r}): "
              "only it holds per-contact gaps", file=sys.stderr)
    out = args.out or str(spec.default_out_dir())
    try:
        with _run_messages_on_stderr(), sigterm_as_interrupt():
            result = run_tolerance(spec, out, resume=args.resume, scheduler=args.scheduler, workers=args.workers,
                                   progress=not args.json)
    except EngineError as exc:
        raise UsageError(str(exc)) from None
    except ToleranceInterrupted as exc:
        r = exc.result
        _checkpoint_rejections(args, [f"sample {i}: {reason}" for i, reason in r.invalid])
        again = [f"--class {spec.tolerance_class.name}", f"--samples {spec.samples}", f"--seed {spec.seed}",
                 f"--job {spec.job}"]
        again += [f"--preset {args.preset}"] if args.preset else []
        again += [f"--contacts lumped:{spec.hbm_contacts}"] if spec.hbm_contacts is not None else []
        again += [f"--axial-load {args.axial_load:g}"] if args.axial_load is not None else []
        again += [f"--params {args.params}"] if args.params else []
        # the one line of the interrupt (exit 130), with the hint (not a second line from the boundary)
        raise RunInterrupted(f"tolerance study interrupted: {r.done} done and {r.failed} failed of {r.spec.samples} "
                             f"samples are saved in {out}; continue with: prsa tolerance {' '.join(again)} --out {out} "
                             "--resume") from None
    _checkpoint_rejections(args, [f"sample {i}: {reason}" for i, reason in result.invalid])
    _emit(args, result)
    if result.done == 0:
        first = result.failures()[0]["error"] if result.failures() else "no sample finished"
        raise RunFailed(f"every sample of the tolerance study failed (the first: {first}); the table is {result.table}")


def _register_tolerance(sub: Any) -> None:
    """Add ``prsa tolerance`` to the sub-parsers ``sub``."""
    from comparisons.tolerance.spec import DEFAULT_MODES_PRESET, MAX_SAMPLES

    p = sub.add_parser("tolerance", help="tolerance study: random manufacturing errors of a lead-accuracy class, the "
                       "spread of load share, stiffness, f1, f2 and contact loss (docs/tolerance.md)")
    p.add_argument("--classes", action="store_true", help="list the tolerance classes with their deviations")
    p.add_argument("--class", dest="tolerance_class", metavar="C", default=None,
                   help="tolerance class (prsa tolerance --classes lists them: G0, G1, G3, G5)")
    p.add_argument("--samples", type=_count("--samples", 1, MAX_SAMPLES), default=None, metavar="N",
                   help=f"number of random samples, [1, {MAX_SAMPLES}]")
    p.add_argument("--seed", type=_count("--seed", 0, 2**63 - 1), default=0, metavar="S",
                   help="seed of the sampling (default 0); kept in the output, the same seed gives the same samples")
    p.add_argument("--job", choices=("stiffness", "modes", "hbm"), default="stiffness",
                   help="stiffness: the three-body share and stiffness (default); modes: also f1, f2 and their "
                        "linear contact-loss forces on the linear model; hbm: the share and, by harmonic balance of "
                        "the nonlinear model with the errors, each mode's peak and contact-loss force at resonance "
                        "(20-50 s per sample and core with the default per-thread contacts and both modes)")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help=f"modelling preset of --job modes and --job hbm (default {DEFAULT_MODES_PRESET}: physical Hertz threads)")
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N",
                   help="contact fidelity of --job hbm (default per-thread: lumping averages the gaps of its threads, "
                        "and lumped:15 cancels the 5-start screw's start offsets)")
    p.add_argument("--phasing", choices=("off", "helical"), default="off",
                   help="where each roller meets the screw's and nut's lead errors: off (default) every roller at the "
                        "same thread positions; helical shifted with the roller azimuth along the multi-start helix, so "
                        "that lead errors also move load between rollers (docs/tolerance.md)")
    p.add_argument("--axial-load", type=_axial_load("--axial-load"), default=None, metavar="N",
                   help="axial load every sample carries [N] (default: the design's preload)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, tcp://HOST:PORT (default: a LocalCluster)")
    p.add_argument("--workers", type=_count("--workers", 1, 1024), default=None,
                   help="local worker processes (default: all cores); with --scheduler, the workers to wait for")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"),
                   help="study directory: manifest, sample files, samples.csv, summary.json, histograms.png, "
                        "worst_sample.png (default tolerance/CLASS-JOB-nN-seedS)")
    p.add_argument("--resume", action="store_true", help="run only the missing samples of the study in --out DIR")
    _add_common(p)
    p.set_defaults(handler=_cmd_tolerance)
