"""``prsa report``: the main job, a Markdown report with figures and data.
"""

from __future__ import annotations

import argparse
from typing import Any

from comparisons.cli.arguments import (
    UsageError,
    _add_allow_long,
    _count,
    _design,
    _design_source,
    _geometry_notes,
    _input_file,
    _output_dir,
    _quiet_exudyn,
    _solver_step,
)
from comparisons.runtime.errors import (
    RunFailed,
    RunInterrupted,
)
from mbs_models.parameter_ranges import ParameterError


def _cmd_report(args: argparse.Namespace) -> None:
    from comparisons.report.job import prepare_report, write_report_data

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


def _register_report(sub: Any) -> None:
    """Add ``prsa report`` to the sub-parsers ``sub``."""
    p = sub.add_parser("report", help="the main job: a Markdown report with figures and data")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), default="report", help="output directory (default ./report)")
    p.add_argument("--quick", action="store_true", help="about 1 minute instead of 3: the same model and harmonic balance; time-domain sweeps only at the highest force, 3x faster, omega h 0.3; no compliance readings, predictive-preset HB, time-domain HB check or oscillator verification")
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None, help="parallel processes (default: all cores)")
    p.add_argument("--params", metavar="FILE", type=_input_file("--params"), help="design parameters (TOML); default: the study's Table 1")
    _add_allow_long(p)
    p.set_defaults(handler=_cmd_report, json=False)
