"""``prsa compare``: a measured FRF file against the model's linear FRF.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from comparisons.cli.arguments import (
    _PRESET_HELP,
    UsageError,
    _add_common,
    _design,
    _emit,
    _geometry_notes,
    _input_file,
    _output_dir,
    _preset_name,
    _solver_step,
)
from comparisons.runtime.errors import (
    RunFailed,
)
from mbs_models.presets import DEFAULT_PRESET


def _cmd_compare(args: argparse.Namespace) -> None:
    from comparisons.measured.compare import compare_measured, plot_comparison
    from comparisons.measured.files import MeasuredFileError
    from comparisons.runtime.checkpoints import atomic_write_text

    design = _design(args)
    _geometry_notes(design, args)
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


def _register_compare(sub: Any) -> None:
    """Add ``prsa compare`` to the sub-parsers ``sub``."""
    p = sub.add_parser("compare", help="a measured FRF (UFF 58 or CSV) against the model's linear FRF")
    p.add_argument("--measured", metavar="FILE", required=True, type=_input_file("--measured"), help="measured FRF: .uff/.unv (dataset 58) or .csv (docs/frf.md)")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="write compare.png and compare.json here")
    _add_common(p)
    p.set_defaults(handler=_cmd_compare)
