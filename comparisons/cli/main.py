"""``prsa`` command line: argument parsing and printing only.

Every sub-command accepts ``--params FILE.toml`` (a design file, see
:mod:`mbs_models.parameters`) and ``--json`` (print exactly one JSON object).

One error boundary (:func:`main`): every input is checked before any work
starts (argument types, the design with its derived ranges, model sizes, output
paths, the run's cost); every expected failure is one line on stderr and an exit
status (:mod:`comparisons.runtime.errors`): 2 bad input, 3 a failed run, 130 an
interrupt (SIGINT or SIGTERM), 1 an internal error.  Tracebacks only with
``--debug``.  Under ``--json`` stdout holds exactly one JSON object, whatever the
solvers print (:class:`comparisons.output.console.StdoutGuard`).

New sub-commands plug in with the shared argument types (``_number``,
``_positive``, ``_count``, ``_input_file``, ``_output_dir``, ``_figure_file``),
``_design`` (design with CLI overrides, messages naming the option or the TOML
key), ``_check_model`` (model sizes), ``_output_directory`` (locks, run
directories), :func:`comparisons.frf.cost.check_cost` with ``--allow-long``, and by
raising :class:`~comparisons.runtime.errors.InputError` / ``RunFailed`` /
``RunInterrupted``.
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import signal
import sys
import traceback
import warnings
from typing import Any, Sequence

from comparisons.cli.arguments import _json_object, _note_warnings, _one_line, _Parser
from comparisons.cli.compare import _register_compare
from comparisons.cli.crosscheck import _register_crosscheck
from comparisons.cli.efficiency import _register_efficiency
from comparisons.cli.frf import _register_frf
from comparisons.cli.hbm import _register_hbm
from comparisons.cli.modes import _register_modes
from comparisons.cli.report import _register_report
from comparisons.cli.statespace import _register_statespace
from comparisons.cli.stiffness import _register_stiffness
from comparisons.cli.study import _register_study
from comparisons.cli.sweep import _register_sweep
from comparisons.cli.tolerance import _register_tolerance
from comparisons.cli.verify import _register_verify
from comparisons.output.console import StdoutFailed, StdoutGuard, flush_stdout, print_stdout
from comparisons.runtime.errors import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_STATUSES,
    PrsaError,
    RunFailed,
    RunInterrupted,
)
from mbs_models.parameter_ranges import ParameterError


def build_parser() -> argparse.ArgumentParser:
    """The ``prsa`` argument parser."""
    epilog = "exit status:\n" + "\n".join(f"  {code:>3}  {meaning}" for code, meaning in EXIT_STATUSES)
    parser = _Parser(prog="prsa", description="Dynamics of planetary roller screw assemblies.", epilog=epilog,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure (also accepted after the command)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    _register_stiffness(sub)
    _register_modes(sub)
    _register_study(sub)
    _register_crosscheck(sub)
    _register_verify(sub)
    _register_frf(sub)
    _register_hbm(sub)
    _register_compare(sub)
    _register_sweep(sub)
    _register_tolerance(sub)
    _register_efficiency(sub)
    _register_statespace(sub)
    _register_report(sub)

    return parser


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


def _message(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"prsa: error: {text}".replace("prsa: error: prsa", "prsa")


#: Interrupts after the first that are absorbed while the command stops and saves
#: (a double Ctrl-C must not cut the saving short); the next one stops at once.
ABSORBED_INTERRUPTS = 1


def _interrupt_handler() -> Any:
    """The SIGTERM (and SIGINT) handler of one command run in the main process: the
    KeyboardInterrupt path of every command (finished work is kept, workers are
    stopped, the exit status is 130); the flag of :mod:`mbs_models.interrupts` stops a
    running time integration.  The first signal raises KeyboardInterrupt; the next
    :data:`ABSORBED_INTERRUPTS` only repeat the request, so that a double Ctrl-C does
    not break into the command while it stops its workers, saves what finished and
    prints the resume hint; one more raises again (an impatient user still gets out)."""
    from mbs_models import interrupts

    seen = [0]

    def handle(signum: int, frame: Any) -> None:
        interrupts.request()
        seen[0] += 1
        if seen[0] == 1 or seen[0] > 1 + ABSORBED_INTERRUPTS:
            raise KeyboardInterrupt

    return handle


def _interrupted_line(args: argparse.Namespace | None) -> str:
    """The line of an interrupt that reached the boundary as a bare KeyboardInterrupt;
    for a resumable command (one with ``--resume``) it says how to go on, so that the
    hint is there however the interrupt arrived (a second Ctrl-C while stopping)."""
    if args is None or not hasattr(args, "resume") or not getattr(args, "argv", None):
        return "prsa: interrupted"
    saves_without_out = getattr(args, "command", None) in _SAVED_WITHOUT_OUT
    if not getattr(args, "out", None) and not saves_without_out:
        return "prsa: interrupted (nothing saved: no --out)"
    import shlex

    words = [w for w in args.argv if w not in ("--resume", "--debug")]
    return f"prsa: interrupted; what finished is saved; resume with: prsa {shlex.join(words + ['--resume'])}"


#: Resumable commands that save into a default directory when ``--out`` is not given.
_SAVED_WITHOUT_OUT = frozenset({"sweep", "tolerance"})


def _environment_line(exc: OSError) -> str:
    """One line for an OSError that reached the boundary (exit status 3): the file (if
    known) and the system's reason; a full disk says that the finished work is kept
    (every result file is written atomically: :mod:`comparisons.runtime.checkpoints`)."""
    where = f"{exc.filename}: " if exc.filename is not None else ""
    reason = exc.strerror or _one_line(exc)
    kept = "; the results finished before it are kept" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ""
    return f"prsa: error: {where}{reason}{kept}"


def _detach_stdout() -> None:
    """stdout cannot take more (its reader went away, ``prsa ... | head``, or the disk
    behind it is full): point fd 1 at /dev/null and drop what is buffered, so that
    the interpreter's final flush cannot fail again (the Python docs' "Note on
    SIGPIPE"); a closed pipe then ends quietly with :data:`EXIT_BROKEN_PIPE`."""
    if not _has_fd(sys.stdout):  # an in-memory stream (tests): nothing to detach
        return
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, sys.stdout.fileno())
        finally:
            os.close(devnull)
        sys.stdout.flush()
    except (OSError, ValueError):  # pragma: no cover
        pass


def _has_fd(stream: Any) -> bool:
    try:
        stream.fileno()
        return True
    except (AttributeError, OSError, ValueError):
        return False


def _is_broken_pipe(exc: BaseException, guard: StdoutGuard | None = None) -> bool:
    """``exc`` is stdout's closed pipe (EPIPE, and the real stdout's reader is gone):
    not a broken pipe of something else (a worker's queue), which stays a failure."""
    if not (isinstance(exc, BrokenPipeError) or (isinstance(exc, OSError) and exc.errno == errno.EPIPE)):
        return False
    fd = guard.real_stdout_fd() if guard is not None else (sys.stdout.fileno() if _has_fd(sys.stdout) else None)
    return fd is None or _reader_gone(fd)


def _reader_gone(fd: int) -> bool:
    """The read end of the pipe ``fd`` writes to is closed (poll reports POLLERR on Linux
    and the BSDs); True where it cannot be told."""
    import select

    if not hasattr(select, "poll"):  # pragma: no cover
        return True
    poller = select.poll()
    poller.register(fd, select.POLLOUT)
    try:
        events = poller.poll(0)
    except OSError:  # pragma: no cover
        return True
    return any(mask & (select.POLLERR | select.POLLHUP) for _, mask in events)


def _show_warning(message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
    print(f"prsa: warning: {category.__name__}: {' '.join(str(message).split())}", file=sys.stderr)


def _warning_keeper(args: argparse.Namespace) -> Any:
    """``warnings.showwarning`` of a command: one line on stderr, and the message kept
    for the ``warnings`` of its JSON object."""

    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
        _show_warning(message, category, filename, lineno, file, line)
        _note_warnings(args, [" ".join(str(message).split())])

    return show


def _json_requested(raw: list[str]) -> bool:
    """``--json`` among the words before ``--`` (for errors before the arguments parse)."""
    words = raw[: raw.index("--")] if "--" in raw else raw
    return "--json" in words


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``prsa`` console script; returns the exit status.

    The one error boundary: :class:`~comparisons.runtime.errors.PrsaError` (input 2,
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

    from comparisons.runtime.workers import keep_freed_memory

    keep_freed_memory()  # the solvers' inner loops reuse freed arrays (comparisons.runtime.workers)
    with threadpoolctl.threadpool_limits(1):
        return _main(parser, raw, debug)


def _main(parser: argparse.ArgumentParser, raw: list[str], debug: bool) -> int:
    in_main_thread = _is_main_thread()
    handler = _interrupt_handler()
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)} if in_main_thread else {}
    guard: StdoutGuard | None = None
    args: argparse.Namespace | None = None
    as_json = _json_requested(raw)
    stdout_lost = False  # stdout cannot take more (a closed pipe, a full disk): detached at the end
    try:
        try:
            args = parser.parse_args(_join_dash_values(parser, raw))
            args.debug = debug
            args.argv = raw
            args.contacts_given = any(a == "--contacts" or a.startswith("--contacts=") for a in raw)
            as_json = bool(getattr(args, "json", False))
            if as_json:
                guard = StdoutGuard().__enter__()
                args._guard = guard
            with warnings.catch_warnings():
                warnings.simplefilter("default")
                warnings.showwarning = _warning_keeper(args)
                status = args.handler(args)
            status = EXIT_OK if status is None else int(status)
            if as_json:
                _print_json(guard, _json_object(args))
            flush_stdout()  # a closed pipe or a full disk shows here, inside the boundary
            return status
        except PrsaError as exc:
            stdout_lost = isinstance(exc, StdoutFailed)
            line = _report(exc, debug, f"prsa: {' '.join(str(exc).split())}" if isinstance(exc, RunInterrupted) else None)
            status = exc.exit_status
        except ParameterError as exc:
            line = _report(exc, debug)
            status = 2
        except KeyboardInterrupt:
            line = _report(None, debug, _interrupted_line(args))
            status = EXIT_INTERRUPTED
        except OSError as exc:  # the environment: a closed pipe, a full disk, a file that cannot be written
            if _is_broken_pipe(exc, guard):
                stdout_lost = True
                return EXIT_BROKEN_PIPE
            line = _report(exc, debug, _environment_line(exc))
            status = EXIT_FAILED
        except MemoryError as exc:
            line = _report(exc, debug, "prsa: error: out of memory; a smaller design or --contacts lumped:N needs less")
            status = RunFailed.exit_status
        except Exception as exc:  # a bug: one line, the traceback with --debug
            line = _report(exc, debug, f"prsa: internal error: {_one_line(exc)} (rerun with --debug for the traceback)")
            status = EXIT_INTERNAL
        if as_json and not stdout_lost:  # the failure as the one JSON object on stdout (with the result so far)
            try:
                _print_json(guard, _json_object(args if args is not None else argparse.Namespace(), line, status))
            except (OSError, PrsaError) as exc:  # stdout itself fails: the line on stderr said the rest
                stdout_lost = True
                if _is_broken_pipe(exc, guard):
                    return EXIT_BROKEN_PIPE
        if not stdout_lost:
            try:
                sys.stdout.flush()
            except OSError as exc:
                stdout_lost = True
                if _is_broken_pipe(exc):
                    return EXIT_BROKEN_PIPE
        return status
    finally:
        if guard is not None:
            guard.__exit__(None, None, None)
        if stdout_lost:
            _detach_stdout()
        for sig, previous_handler in previous.items():
            signal.signal(sig, previous_handler)


def _print_json(guard: StdoutGuard | None, data: dict[str, Any] | None) -> None:
    """The one JSON object of a ``--json`` run on the real stdout."""
    if data is None:
        return
    try:
        text = json.dumps(data, allow_nan=False)
    except (TypeError, ValueError):
        if "error" not in data:
            raise  # the command's own result does not serialise: an internal error
        text = json.dumps({"error": data["error"], "exit_status": data["exit_status"]})
    if guard is not None:
        guard.write(text)
    else:
        print_stdout(text)


def _report(error: BaseException | None, debug: bool, line: str | None = None) -> str:
    """Print the one line of a failure on stderr (after the traceback with ``--debug``); returns it."""
    if debug and error is not None:
        traceback.print_exception(error, file=sys.stderr)
    text = line if line is not None else _message(error)  # type: ignore[arg-type]
    try:  # stderr may be a closed pipe too (prsa ... 2>&1 | head)
        print(text, file=sys.stderr)
        sys.stderr.flush()
    except (OSError, ValueError):  # pragma: no cover
        pass
    return text


def _is_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
