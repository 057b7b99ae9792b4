"""``prsa sweep``: a design-space sweep (docs/sweeps.md).
"""

from __future__ import annotations

import argparse
import shlex
from typing import Any

from comparisons.cli.arguments import (
    _run_messages_on_stderr,
    UsageError,
    _add_common,
    _count,
    _checkpoint_rejections,
    _emit,
    _input_file,
    _output_dir,
)
from comparisons.runtime.errors import RunInterrupted


def _cmd_sweep(args: argparse.Namespace) -> None:
    from comparisons.sweeps.engines import EngineError
    from comparisons.sweeps.run import SweepInterrupted, run_sweep, sigterm_as_interrupt
    from comparisons.sweeps.spec import default_out_dir, load_sweep_spec

    spec = load_sweep_spec(args.spec, args.params)  # validates every point before anything runs
    out = args.out or str(default_out_dir(spec))
    try:
        with _run_messages_on_stderr(), sigterm_as_interrupt():
            result = run_sweep(spec, out, resume=args.resume, scheduler=args.scheduler, workers=args.workers, progress=True)
    except EngineError as exc:
        raise UsageError(str(exc)) from None
    except SweepInterrupted as exc:
        # as prsa frf: the result so far (--json: the one object, status "interrupted",
        # with the command that resumes), then one line with the same hint, exit 130
        r = exc.result
        _checkpoint_rejections(args, [f"point {i}: {reason}" for i, reason in r.invalid])
        resume = shlex.join(["prsa", "sweep", str(args.spec), *(["--params", str(args.params)] if args.params else []),
                             "--out", str(out), "--resume"])
        args._json_result = {**r.to_dict(), "resume": resume}
        raise RunInterrupted(f"sweep interrupted: {r.done} done and {r.failed} failed of {r.points} points are saved in {out}; "
                             f"continue with: {resume}") from None
    _checkpoint_rejections(args, [f"point {i}: {reason}" for i, reason in result.invalid])
    _emit(args, result)


def _register_sweep(sub: Any) -> None:
    """Add ``prsa sweep`` to the sub-parsers ``sub``."""
    p = sub.add_parser("sweep", help="design-space sweep on Dask or a process pool: resumable, a table and maps (docs/sweeps.md)")
    p.add_argument("spec", metavar="SPEC.toml", type=_input_file("SPEC.toml"), help="sweep spec: job, preset, swept parameters (docs/sweeps.md)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, tcp://HOST:PORT (default: a LocalCluster)")
    p.add_argument("--workers", type=_count("--workers", 1, 1024), default=None,
                   help="local worker processes (default: all cores); with --scheduler, the workers to wait for")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="sweep directory: manifest, point files, results.csv, sweep.png (default sweeps/NAME)")
    p.add_argument("--resume", action="store_true", help="run only the missing points of the sweep in --out DIR")
    _add_common(p)
    p.set_defaults(handler=_cmd_sweep)
