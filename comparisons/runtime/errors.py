"""Expected failures of the ``prsa`` commands and their exit statuses (one table).

The command line has one error boundary (:func:`comparisons.cli.main.main`): every
exception below becomes one line on stderr and its ``exit_status``; anything else
is an internal error (status 1, the traceback with ``--debug``).

====== =================================================================================
status meaning
====== =================================================================================
0      success
1      internal error (a bug: please report it with the ``--debug`` traceback)
2      bad input, refused before any work: options, design files, output paths, a run
       estimated beyond the cost limit without ``--allow-long``, an output directory
       locked by another run
3      the run failed: a solver failure, a job that raised or stopped early, a full
       disk; what finished is kept (and said)
130    interrupted (SIGINT / Ctrl-C or SIGTERM); what finished is kept, ``--resume``
       goes on
141    stdout was closed by its reader (``prsa ... | head``): the command ends quietly,
       without a message, as other command-line tools do (128 + SIGPIPE)
====== =================================================================================

An ``OSError`` that reaches the boundary (a full disk, a file that cannot be written)
is an environment failure: status 3 with one line naming the file.
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_FAILED = 3
EXIT_INTERRUPTED = 130
#: stdout closed by its reader (128 + SIGPIPE, what a shell reports for ``yes | head``)
EXIT_BROKEN_PIPE = 141

#: (status, meaning) for ``prsa --help`` and the README.
EXIT_STATUSES = (
    (EXIT_OK, "success"),
    (EXIT_INTERNAL, "internal error (a bug; --debug shows the traceback)"),
    (EXIT_USAGE, "bad input, refused before any work (options, files, cost limit, locked --out)"),
    (EXIT_FAILED, "the run failed (solver failure, a failed or aborted job, full disk); finished results are kept"),
    (EXIT_INTERRUPTED, "interrupted (SIGINT or SIGTERM); finished results are kept, --resume goes on"),
    (EXIT_BROKEN_PIPE, "stdout closed by its reader (prsa ... | head): ends quietly, no message"),
)


class PrsaError(Exception):
    """An expected failure with a one-line message and an exit status."""

    exit_status = EXIT_INTERNAL


class InputError(PrsaError):
    """Bad input, found before any work started (exit status 2)."""

    exit_status = EXIT_USAGE


class RunFailed(PrsaError):
    """The run itself failed or produced no valid result (exit status 3)."""

    exit_status = EXIT_FAILED


class RunInterrupted(PrsaError):
    """The run was interrupted; the message says what is kept and how to resume (exit status 130)."""

    exit_status = EXIT_INTERRUPTED
