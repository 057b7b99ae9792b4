"""``prsa verify``: the analytic verification cases.
"""

from __future__ import annotations

import argparse
from typing import Any

from comparisons.cli.arguments import _emit, _quiet_exudyn, _solver_step


def _cmd_verify(args: argparse.Namespace) -> None:
    from comparisons.studies.verify import verify_hertz_oscillator

    _quiet_exudyn()
    _emit(args, _solver_step("the verification", lambda: verify_hertz_oscillator(progress=not args.json)))


def _register_verify(sub: Any) -> None:
    """Add ``prsa verify`` to the sub-parsers ``sub``."""
    p = sub.add_parser("verify", help="analytic verification cases")
    p.add_argument("case", choices=("hertz-oscillator",))
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    p.set_defaults(handler=_cmd_verify, params=None)
