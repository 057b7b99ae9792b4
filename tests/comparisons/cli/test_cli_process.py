"""``prsa`` as a process: exit statuses, one line per failure, and a clean stdout under ``--json``.

The solver's console output is simulated by wrapping the command's work in a
function that writes to file descriptor 1 from C (``os.write``), through
Exudyn's own ``exudyn.Print`` and with Python ``print`` -- everything a solver
can do -- and then returns, raises a solver failure, or raises a bug.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(
    """
    import os, sys
    import exudyn
    import comparisons.studies.modes as modes

    real = modes.modes_report
    mode = os.environ["PRSA_TEST_MODE"]

    def noisy(*args, **kwargs):
        exudyn.config.printToConsole = True
        os.write(1, b"C-LEVEL SOLVER BANNER\\n")
        exudyn.Print("EXUDYN CONSOLE NOTE")
        print("python noise")
        if mode == "solver-failure":
            raise RuntimeError("static preload solve failed:\\n  relTol=1e-06: SolveStatic terminated due to errors")
        if mode == "bug":
            raise TypeError("unsupported operand type(s)")
        return real(*args, **kwargs)

    modes.modes_report = noisy
    from comparisons.cli.main import main
    sys.exit(main(sys.argv[1:]))
    """
)


def run_prsa(mode: str, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", SCRIPT, *argv], capture_output=True, text=True, timeout=300,
        env={**__import__("os").environ, "PRSA_TEST_MODE": mode},
    )


def test_json_stdout_is_one_object_while_the_solver_prints():
    proc = run_prsa("ok", "modes", "--json", "--n", "4")
    assert proc.returncode == 0, proc.stderr
    assert len(proc.stdout.strip().splitlines()) == 1
    data = json.loads(proc.stdout)
    assert len(data["frequencies_hz"]) == 4
    for noise in ("C-LEVEL SOLVER BANNER", "EXUDYN CONSOLE NOTE", "python noise"):
        assert noise in proc.stderr and noise not in proc.stdout


def test_solver_failure_is_exit_3_one_line_and_the_error_as_json():
    proc = run_prsa("solver-failure", "modes", "--json")
    assert proc.returncode == 3
    errors = [line for line in proc.stderr.splitlines() if line.startswith("prsa:")]
    assert errors == [errors[-1]] and "failed" in errors[-1] and "static preload solve failed" in errors[-1]
    assert "Traceback" not in proc.stderr
    # stdout: exactly one JSON object, the same one line and the exit status
    assert len(proc.stdout.strip().splitlines()) == 1
    assert json.loads(proc.stdout) == {"error": errors[-1], "exit_status": 3}
    for noise in ("C-LEVEL SOLVER BANNER", "python noise"):
        assert noise not in proc.stdout


def test_internal_error_under_json_is_one_object_too():
    proc = run_prsa("bug", "modes", "--json")
    assert proc.returncode == 1
    data = json.loads(proc.stdout)
    assert data["exit_status"] == 1 and data["error"].startswith("prsa: internal error: TypeError")
    assert data["error"] == proc.stderr.strip().splitlines()[-1]


def test_bad_input_as_a_process_under_json():
    proc = subprocess.run([sys.executable, "-m", "comparisons.cli.main", "frf", "--band", "-1:100", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert json.loads(proc.stdout) == {"error": proc.stderr.strip(), "exit_status": 2}
    assert "--band -1:100 is out of range" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_internal_error_is_exit_1_traceback_only_with_debug():
    proc = run_prsa("bug", "modes")
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("prsa: internal error: TypeError")
    assert "--debug" in proc.stderr
    proc = run_prsa("bug", "modes", "--debug")
    assert proc.returncode == 1 and "Traceback" in proc.stderr


def test_bad_input_as_a_process():
    proc = subprocess.run([sys.executable, "-m", "comparisons.cli.main", "frf", "--band", "-1:100"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()] and "--band -1:100 is out of range" in proc.stderr


@pytest.mark.parametrize("argv", [["stiffness", "--json"], ["study", "contact-angle", "--json"]])
def test_json_commands_print_one_object(argv):
    proc = subprocess.run([sys.executable, "-m", "comparisons.cli.main", *argv], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    json.loads(proc.stdout)
    assert len(proc.stdout.strip().splitlines()) == 1
