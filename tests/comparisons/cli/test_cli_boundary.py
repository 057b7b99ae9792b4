"""The error boundary under input and environment failures (issue 24): a lock file
replaced by a directory, a measured CSV with a repeated frequency, a closed pipe, a full
disk behind stdout or ``--plot``, input files that are FIFOs or devices, loads and
stiffnesses below the solvers' resolution, range errors that print the value as given,
and a double Ctrl-C that keeps the resume hint.

Each is one line on stderr with exit status 2 (input), 3 (environment) or, for a closed
pipe, a quiet 141; nothing here starts a simulation.
"""

from __future__ import annotations

import errno
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from comparisons.cli.main import main
from comparisons.runtime.errors import EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE, RunInterrupted
from mbs_models.parameter_ranges import MIN_AXIAL_LOAD_N, MIN_THREAD_LOAD_N, MIN_THREAD_STIFFNESS_N_PER_M


def prsa(*argv: str) -> list[str]:
    return [sys.executable, "-m", "comparisons.cli.main", *argv]


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# -- the lock file ---------------------------------------------------------------------------
def test_lock_file_replaced_by_a_directory_is_refused_in_one_line(capsys, tmp_path):
    params = tmp_path / "reduced.toml"
    params.write_text("threads_per_roller = 5\nroller_length_mm = 2.0\n")
    out = tmp_path / "run"
    (out / ".prsa-lock").mkdir(parents=True)
    code = main(["frf", "--params", str(params), "--preset", "study", "--modes", "1", "--direction", "up",
                 "--band", "10:40", "--amplitudes", "0.1", "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == EXIT_USAGE, err
    line = [x for x in err.strip().splitlines() if not x.startswith("prsa: note:")]
    assert len(line) == 1 and ".prsa-lock is a directory" in line[0] and "--out" in line[0], err
    assert not (out / "mode1_0p1N.json").exists()


# -- prsa compare ------------------------------------------------------------------------------
def test_compare_refuses_two_rows_at_one_frequency(capsys, tmp_path):
    path = tmp_path / "dup.csv"
    path.write_text("frequency_hz,real_m_per_n,imag_m_per_n\n100,1e-8,0\n200,1e-8,0\n200,2e-8,0\n300,1e-8,0\n")
    code = main(["compare", "--measured", str(path)])
    out, err = capsys.readouterr()
    assert code == EXIT_USAGE and out == ""
    line = one_line(err)
    assert str(path) in line and "lines 3 and 4" in line and "frequency_hz = 200" in line and "distinct" in line


def test_compare_reads_rows_in_any_order(tmp_path):
    """The rule is "distinct", not "increasing": shuffled rows are sorted, the values stay with their frequency."""
    from comparisons.measured.files import read_frf_file

    path = tmp_path / "shuffled.csv"
    path.write_text("frequency_hz,real_m_per_n,imag_m_per_n\n300,3,0\n100,1,0\n200,2,-1\n")
    (frf,) = read_frf_file(path)
    assert list(frf.frequency_hz) == [100.0, 200.0, 300.0]
    assert list(frf.response_per_force) == [1 + 0j, 2 - 1j, 3 + 0j]


# -- stdout: a closed pipe and a full disk ----------------------------------------------------------
@pytest.mark.parametrize("extra", [["--json"], []], ids=["json", "text"])
def test_closed_pipe_ends_quietly(extra):
    """The reader is gone before prsa writes (``prsa stiffness | head -c 0``): no message, status 141."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(prsa("stiffness", *extra), stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert proc.returncode == EXIT_BROKEN_PIPE, proc.stderr
    assert proc.stderr == ""


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("extra", [["--json"], []], ids=["json", "text"])
def test_stdout_on_a_full_disk_is_a_failed_run(extra):
    with open("/dev/full", "w") as full:
        proc = subprocess.run(prsa("stiffness", *extra), stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == EXIT_FAILED, proc.stderr
    line = one_line(proc.stderr)
    assert "writing stdout failed" in line and "No space left on device" in line


def test_plot_on_a_full_disk_is_a_failed_run(capsys, monkeypatch, tmp_path):
    """``--plot`` when the disk is full: exit status 3, one line naming the file; nothing half-written."""
    import comparisons.runtime.checkpoints as checkpoints

    def full(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(checkpoints, "atomic_write_bytes", full)
    plot = tmp_path / "modes.png"
    code = main(["modes", "--n", "4", "--plot", str(plot)])
    _, err = capsys.readouterr()
    assert code == EXIT_FAILED, err
    line = one_line(err)
    assert str(plot) in line and "No space left on device" in line and "kept" in line
    assert not plot.exists()


# -- input files that are no regular files -------------------------------------------------------
@pytest.fixture
def no_blocking():
    """Fail (instead of hanging) if the block waits for more than 20 s: a FIFO that nobody
    writes blocks ``open`` for ever on code that reads it."""

    def timeout(signum, frame):
        raise AssertionError("blocked reading a FIFO that nobody writes")

    previous = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.mark.skipif(not hasattr(os, "mkfifo") or sys.platform == "win32", reason="needs FIFOs and SIGALRM")
@pytest.mark.parametrize("argv", [["modes", "--params"], ["compare", "--measured"], ["sweep"], ["report", "--params"]],
                         ids=["params", "measured", "sweep-spec", "report-params"])
def test_a_fifo_as_input_file_is_refused_not_read(capsys, tmp_path, no_blocking, argv):
    fifo = tmp_path / "design.toml"
    os.mkfifo(fifo)
    code = main([*argv, str(fifo)])
    _, err = capsys.readouterr()
    assert code == EXIT_USAGE, err
    line = one_line(err)
    assert "FIFO" in line and "not a regular file" in line and str(fifo) in line


@pytest.mark.skipif(not hasattr(os, "mkfifo") or sys.platform == "win32", reason="needs FIFOs and SIGALRM")
def test_the_python_readers_refuse_a_fifo_without_blocking(tmp_path, no_blocking):
    from comparisons.measured.files import MeasuredFileError, read_frf_file
    from mbs_models.design_files import load_design
    from mbs_models.parameter_ranges import ParameterError

    fifo = tmp_path / "design.toml"
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match="FIFO") as info:
        load_design(fifo)
    assert info.value.key == "params"
    with pytest.raises(MeasuredFileError, match="FIFO"):
        read_frf_file(fifo)


def test_a_device_as_params_is_refused(capsys):
    code = main(["stiffness", "--params", os.devnull])
    _, err = capsys.readouterr()
    assert code == EXIT_USAGE and "character device" in one_line(err)


# -- floors of loads and stiffnesses ------------------------------------------------------------
@pytest.mark.parametrize("argv, option, floor", [
    (["stiffness", "--thread-load", "1e-300"], "--thread-load", f"[{MIN_THREAD_LOAD_N:g}, "),
    (["stiffness", "--thread-load", "1e-12"], "--thread-load", f"[{MIN_THREAD_LOAD_N:g}, "),
    (["stiffness", "--axial-load", "1e-300"], "--axial-load", f"[{MIN_AXIAL_LOAD_N:g}, "),
    (["efficiency", "--axial-load", "1e-9"], "--axial-load", f"[{MIN_AXIAL_LOAD_N:g}, "),
    (["modes", "--thread-stiffness", "1e-9"], "--thread-stiffness", f"[{MIN_THREAD_STIFFNESS_N_PER_M * 1e-6:g}, "),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_loads_and_stiffnesses_below_the_floor_are_refused(capsys, argv, option, floor):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == EXIT_USAGE and out == ""
    line = one_line(err)
    assert option in line and floor in line and argv[-1] in line


def test_the_floors_are_the_same_everywhere(tmp_path):
    """Design file, Python API and CLI use the one constant per quantity: the design's
    preload floor is MIN_AXIAL_LOAD_N, the API refuses the loads the CLI refuses."""
    from comparisons.studies.stiffness import stiffness_summary
    from mbs_models.design_files import design_from_dict
    from mbs_models.options import ModelOptions
    from mbs_models.parameter_ranges import ParameterError
    from mbs_models.parameters import PRSADesign

    design_from_dict({"axial_preload_n": MIN_AXIAL_LOAD_N})
    with pytest.raises(ParameterError, match="axial_preload_n"):
        design_from_dict({"axial_preload_n": MIN_AXIAL_LOAD_N * 0.999})
    with pytest.raises(ParameterError, match="thread_load_n"):
        stiffness_summary(PRSADesign(), thread_load_n=MIN_THREAD_LOAD_N * 0.999)
    with pytest.raises(ParameterError, match="axial_load_n"):
        stiffness_summary(PRSADesign(), axial_load_n=MIN_AXIAL_LOAD_N * 0.999)
    # the thread stiffness's floor is the CLI's (a number typed in N/µm); the Python API
    # keeps any positive value for limit studies (a free rod at 1e-30 N/m), where a contact
    # mode below the model's resolution is one of its counted rigid-body motions
    ModelOptions(thread_stiffness_n_per_m=MIN_THREAD_STIFFNESS_N_PER_M * 0.999)
    with pytest.raises(ValueError, match="thread_stiffness_n_per_m"):
        ModelOptions(thread_stiffness_n_per_m=0.0)
    result = subprocess.run([sys.executable, "-m", "comparisons.cli", "modes", "--thread-stiffness",
                             repr(MIN_THREAD_STIFFNESS_N_PER_M * 0.999e-6)], capture_output=True, text=True)
    assert result.returncode == 2 and "--thread-stiffness" in result.stderr


def test_thread_load_floor_resolves_the_hertz_approach():
    """The floor's reason, checked: at MIN_THREAD_LOAD_N the approach of Table 1's thread
    (F / k_secant of the two contacts in series) is >= 1e4 x the double-precision resolution
    of a position 10 m from the origin, and Hertz's tangent stiffness there is above the
    stiffness floor (the two floors agree)."""
    from comparisons.studies.stiffness import stiffness_summary
    from mbs_models.parameters import PRSADesign

    at_floor = stiffness_summary(PRSADesign(), thread_load_n=MIN_THREAD_LOAD_N, with_chain=False).to_dict()
    approach_m = MIN_THREAD_LOAD_N / (at_floor["series_secant_stiffness_n_per_um"] * 1e6)
    resolution_m = sys.float_info.epsilon * 10.0
    assert approach_m >= 1e4 * resolution_m
    assert at_floor["series_tangent_stiffness_n_per_um"] * 1e6 > MIN_THREAD_STIFFNESS_N_PER_M


def test_thread_stiffness_floor_keeps_the_contact_modes_above_the_rigid_body_limit(capsys):
    """The floor's reason, checked: at MIN_THREAD_STIFFNESS_N_PER_M ``prsa modes`` still finds
    f1 and f2, and f1 is far (> 10x) above the rigid-body limit of the model."""
    code = main(["modes", "--n", "6", "--json", "--thread-stiffness", f"{MIN_THREAD_STIFFNESS_N_PER_M * 1e-6!r}"])
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    assert data["f1_hz"] is not None and data["f2_hz"] is not None
    assert data["f1_hz"] > 10.0 * data["rigid_body_limit_hz"]


# -- range errors print the value as given ------------------------------------------------------
@pytest.mark.parametrize("argv, shown", [
    (["stiffness", "--contact-angle", "89.99999"], "--contact-angle 89.99999 is out of range"),
    (["stiffness", "--contact-angle", "90.000001"], "--contact-angle 90.000001 is out of range"),
    (["stiffness", "--params", "{angle}"], "contact_angle_deg = 89.99999 deg is out of range"),
    (["stiffness", "--params", "{preload}"], "axial_preload_n = 0.0009999999 N is out of range"),
], ids=["option-below-90", "option-above-90", "file", "file-preload"])
def test_range_errors_print_the_value_as_given(capsys, tmp_path, argv, shown):
    (tmp_path / "angle.toml").write_text("contact_angle_deg = 89.99999\n")
    (tmp_path / "preload.toml").write_text("axial_preload_n = 0.0009999999\n")
    argv = [a.format(angle=tmp_path / "angle.toml", preload=tmp_path / "preload.toml") for a in argv]
    assert main(argv) == EXIT_USAGE
    _, err = capsys.readouterr()
    assert shown in one_line(err)


# -- interrupts ------------------------------------------------------------------------------
@pytest.fixture
def fake_frf(monkeypatch):
    """Replace the frf command by ``body(args)`` (the parser and the boundary stay real)."""
    import comparisons.cli.frf as frf

    def install(body):
        monkeypatch.setattr(frf, "_cmd_frf", body)

    return install


def _resume_hint_in(line: str, out: str) -> bool:
    return "--resume" in line and f"--out {out}" in line


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_double_ctrl_c_keeps_the_resume_hint(capsys, fake_frf, tmp_path):
    """The second Ctrl-C arrives while the command saves what finished: it must not cut
    the command short (the old code printed a bare "prsa: interrupted")."""
    out = str(tmp_path / "run")

    def command(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)  # the first Ctrl-C, during the work
            raise AssertionError("no KeyboardInterrupt")
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGINT)  # the second, while saving
            raise RunInterrupted(f"interrupted: 1 of 2 jobs finished and are saved in {args.out}; "
                                 f"resume with: prsa frf --out {args.out} --resume") from None

    fake_frf(command)
    code = main(["frf", "--out", out])
    _, err = capsys.readouterr()
    assert code == EXIT_INTERRUPTED
    assert _resume_hint_in(one_line(err), out), err


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_a_third_ctrl_c_still_stops(capsys, fake_frf, tmp_path):
    out = str(tmp_path / "run")

    def command(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGINT)  # absorbed
            os.kill(os.getpid(), signal.SIGINT)  # stops the saving
            raise AssertionError("the third interrupt did not stop the command")

    fake_frf(command)
    code = main(["frf", "--out", out])
    _, err = capsys.readouterr()
    assert code == EXIT_INTERRUPTED
    assert _resume_hint_in(one_line(err), out), err  # the boundary still says how to resume


def test_a_bare_interrupt_of_a_resumable_command_has_the_hint(capsys, fake_frf, tmp_path):
    out = str(tmp_path / "run")

    def command(args):
        raise KeyboardInterrupt

    fake_frf(command)
    assert main(["frf", "--out", out, "--amplitudes", "1,2"]) == EXIT_INTERRUPTED
    line = one_line(capsys.readouterr().err)
    assert _resume_hint_in(line, out) and "--amplitudes 1,2" in line
    assert main(["frf"]) == EXIT_INTERRUPTED  # nothing saved: no hint that cannot work
    line = one_line(capsys.readouterr().err)
    assert "--resume" not in line and "no --out" in line


def test_value_text_keeps_the_digits_given():
    from mbs_models.parameter_ranges import value_text

    assert value_text(89.99999) == "89.99999"
    assert value_text(math.degrees(math.radians(89.99999))) == "89.99999"  # the conversion's round-off is not shown
    assert value_text(1e-300) == "1e-300" and value_text(5000.0) == "5000" and value_text(math.inf) == "inf"
