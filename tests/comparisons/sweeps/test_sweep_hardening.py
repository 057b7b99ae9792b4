"""``prsa sweep`` under hostile conditions (issue 24): failed points are ``failed``,
workers die with a SIGKILLed parent, the sweep directory is locked, every spec value is
validated before work, ``--json`` reports an interrupt, and a resumed sweep is bit for bit
the uninterrupted one."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.runtime.checkpoints import LOCK_NAME
from comparisons.sweeps.run import read_table, run_sweep
from comparisons.sweeps.spec import MAX_NAME_CHARS, parse_sweep_spec

ROOT = Path(__file__).resolve().parents[3]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _env(**extra: str) -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT), **extra)


# -- a point is done only when its job completed ----------------------------------------
def test_failed_frf_point_is_failed_with_its_reason(capsys, monkeypatch, tmp_path):
    """rate_factor = 1e-6: the FRF job refuses the sweep length ("duration/time_step out of
    range"); the point was recorded as done (complete false, no peaks, no error)."""
    pytest.importorskip("exudyn")
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    spec = write(tmp_path, 'job = "frf"\n[frf]\nrate_factor = 1e-6\namplitudes_n = [1.0]\nmodes = 1\n'
                           '[sweep]\ncontact_angle_deg = [40]\n')
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "sweep", spec, "--out", out, "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    assert (summary["done"], summary["failed"], summary["status"]) == (0, 1, "failed")
    assert json.loads((out / "summary.json").read_text())["failed"] == 1
    (row,) = read_table(out / "results.csv")
    assert row["status"] == "failed" and "duration_s / time_step_s" in row["error"] and "out of range" in row["error"]
    (point,) = (out / "points").glob("*.json")
    assert json.loads(point.read_text())["status"] == "failed"


def test_a_contact_set_that_cannot_hold_the_assembly_fails_its_point(capsys, monkeypatch, tmp_path):
    """frf.contacts = "lumped:1" leaves the rollers' tilts free (prsa frf refuses it); a
    sweep point with it failed only deep inside the run, or ran on a singular model: now
    it is failed at once with the refusal and the smallest count that holds."""
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    spec = write(tmp_path, 'job = "frf"\n[frf]\ncontacts = "lumped:1"\namplitudes_n = [1.0]\nmodes = 1\n'
                           '[sweep]\ncontact_angle_deg = [40]\n')
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "sweep", spec, "--out", out, "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    assert (summary["done"], summary["failed"]) == (0, 1)
    (row,) = read_table(out / "results.csv")
    assert row["status"] == "failed" and "cannot hold the preloaded assembly" in row["error"] and "lumped:2" in row["error"]


# -- workers die with their parent --------------------------------------------------------
_ENGINE_CHILD = (
    "import sys\n"
    "from comparisons.sweeps.engines import make_engine\n"
    "from tests.comparisons.sweeps._slow_task import SlowTask, sleep_task\n"
    "engine = make_engine(sys.argv[1], None, 2)\n"
    "engine.start()\n"
    "for _ in engine.run(sleep_task, [SlowTask(i, str(i), sys.argv[2]) for i in range(2)]):\n"
    "    pass\n"
)


def _descendants(pid: int) -> list[int]:
    psutil = pytest.importorskip("psutil")
    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def _alive(pids: list[int], within_s: float) -> list[int]:
    """The pids of ``pids`` still running (not zombies) after up to ``within_s``."""
    psutil = pytest.importorskip("psutil")
    deadline = time.monotonic() + within_s
    while True:
        alive = []
        for pid in pids:
            try:
                if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                    alive.append(pid)
            except psutil.NoSuchProcess:
                pass
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.05)


@pytest.mark.parametrize("engine", ["processes", "dask"])
def test_busy_workers_die_with_a_sigkilled_parent(tmp_path, engine):
    """SIGKILL of the sweep process while both workers are inside a task (minutes of computing that hold the GIL):
    no worker survives it by more than a few seconds (the sweep pool's start-up did not
    ask the kernel to kill them; they lived for minutes, burning CPU for nothing)."""
    if engine == "dask":
        pytest.importorskip("distributed")
    marks = tmp_path / "marks"
    marks.mkdir()
    child = subprocess.Popen([sys.executable, "-c", _ENGINE_CHILD, engine, str(marks)], cwd=ROOT, env=_env(),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 90
        while len(list(marks.iterdir())) < 2 and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert child.poll() is None, child.stderr.read().decode()[-2000:]
        busy = sorted(int(p.name) for p in marks.iterdir())
        assert len(busy) == 2
        workers = _descendants(child.pid)
        assert set(busy) <= set(workers)
        child.send_signal(signal.SIGKILL)
        child.wait(10)
        assert _alive(workers, within_s=5.0) == []
    finally:
        if child.poll() is None:
            child.kill()
        for pid in _alive(workers, 0.0):  # clean up after a failure
            os.kill(pid, signal.SIGKILL)
        child.stderr.close()


@pytest.mark.slow
def test_prsa_sweep_frf_workers_die_with_a_sigkilled_parent(tmp_path):
    """The issue's case: ``prsa sweep`` of an frf job on 2 workers, SIGKILLed mid-point."""
    pytest.importorskip("exudyn")
    spec = write(tmp_path, 'job = "frf"\n[frf]\nmodes = 1\namplitudes_n = [1.0]\n[sweep]\ncontact_angle_deg = [35, 40, 45, 50]\n')
    child = subprocess.Popen([sys.executable, "-m", "comparisons.cli", "sweep", str(spec), "--workers", "2", "--out",
                              str(tmp_path / "out")], cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        psutil = pytest.importorskip("psutil")
        deadline = time.monotonic() + 300
        busy: list[int] = []
        while len(busy) < 2 and time.monotonic() < deadline and child.poll() is None:
            time.sleep(0.5)  # until two workers have computed for a while (start-up is ~2 s of CPU)
            busy = []
            for pid in _descendants(child.pid):
                try:
                    if psutil.Process(pid).cpu_times().user > 8.0:
                        busy.append(pid)
                except psutil.NoSuchProcess:
                    pass
        assert len(busy) >= 2
        workers = _descendants(child.pid)
        child.send_signal(signal.SIGKILL)
        child.wait(10)
        assert _alive(workers, within_s=5.0) == []
    finally:
        if child.poll() is None:
            child.kill()
        for pid in _alive(workers, 0.0):  # clean up after a failure
            os.kill(pid, signal.SIGKILL)


# -- the lock of the sweep directory ------------------------------------------------------
_HOLDER = (
    "import sys, time\n"
    "from comparisons.runtime.checkpoints import directory_lock\n"
    "with directory_lock(sys.argv[1]):\n"
    "    print('locked', flush=True)\n"
    "    time.sleep(120)\n"
)


def _stiffness_spec(tmp_path: Path) -> Path:
    return write(tmp_path, 'job = "stiffness"\n[sweep]\ncontact_angle_deg = [40, 45, 50]\n')


def test_a_second_run_into_a_locked_sweep_directory_is_refused(capsys, monkeypatch, tmp_path):
    """Two ``--resume`` runs at once both computed every point; the second is refused now
    with one line naming the lock, and computes nothing."""
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    spec = _stiffness_spec(tmp_path)
    out = tmp_path / "out"
    assert run(capsys, "sweep", spec, "--out", out)[0] == 0
    for point in (out / "points").glob("*.json"):
        point.unlink()  # a partly done sweep: a resume would compute again
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(out)], cwd=ROOT, env=_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        code, stdout, err = run(capsys, "sweep", spec, "--out", out, "--resume", "--json")
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and LOCK_NAME in err and str(holder.pid) in err
    assert json.loads(stdout)["exit_status"] == 2
    assert list((out / "points").glob("*.json")) == []  # nothing computed
    # the holder is dead: its lock (file still there, with its pid) is taken over
    assert (out / LOCK_NAME).read_text().strip() == str(holder.pid)
    code, stdout, err = run(capsys, "sweep", spec, "--out", out, "--resume", "--json")
    assert code == 0, err
    assert json.loads(stdout)["computed"] == 3


def test_a_lock_file_that_is_a_directory_is_one_clean_line(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    out = tmp_path / "out"
    (out / LOCK_NAME).mkdir(parents=True)
    code, stdout, err = run(capsys, "sweep", _stiffness_spec(tmp_path), "--out", out, "--json")
    assert code in (2, 3), err
    assert len(err.strip().splitlines()) == 1 and LOCK_NAME in err and "internal error" not in err
    assert json.loads(stdout)["exit_status"] == code
    assert not (out / "manifest.json").exists()


def test_a_refused_run_leaves_no_directory(monkeypatch, tmp_path):
    """The lock is taken before the engine starts; a new directory is removed again when
    the run fails before writing its manifest (here: an engine that does not start)."""
    import comparisons.sweeps.run as sweep_run
    from comparisons.sweeps.engines import EngineError, SerialEngine

    class Unstartable(SerialEngine):
        def start(self) -> None:
            raise EngineError("cannot start")

    monkeypatch.setattr(sweep_run, "make_engine", lambda *args: Unstartable())
    spec = parse_sweep_spec({"job": "stiffness", "sweep": {"contact_angle_deg": [40]}}, tmp_path)
    out = tmp_path / "new"
    with pytest.raises(EngineError):
        run_sweep(spec, out)
    assert not out.exists()


# -- every spec value validated before work -----------------------------------------------
_SWEEP = '\n[sweep]\ncontact_angle_deg = [40]\n'
HOSTILE_SPECS = [
    ('job = "stiffness"\n[sweep]\ncontact_angle_deg = ' + "[" * 100_000 + "]" * 100_000 + "\n", "spec", "levels"),
    ('job = "stiffness"\n[sweep]\ncontact_angle_deg = ' + "{a = " * 5000 + "1" + "}" * 5000 + "\n", "spec", "levels"),
    ('job = "frf"' + _SWEEP + "[frf.damping]\n" + ".".join(["a"] * 2000) + " = 1\n", "frf", "levels"),  # dotted keys
    ('job = "stiffness"\n[sweep]\ncontact_angle_deg = {start = 0, stop = 1, step = 5e-324}\n',
     "sweep.contact_angle_deg", "allowed [1, 10000] values"),
    ('job = "stiffness"\n[sweep]\ncontact_angle_deg = {start = -1.7e308, stop = 1.7e308, num = 3}\n',
     "sweep.contact_angle_deg", "finite stop - start"),
    ('job = "stiffness"\n[sweep]\nroller_count = {start = -1.7e308, stop = 1.7e308, step = 1e300}\n',
     "sweep.roller_count", "finite stop - start"),
    ('job = "stiffness"\n[sweep]\ncontact_angle_deg = {start = 30, stop = 60, step = 0.001}\n',
     "sweep.contact_angle_deg", "allowed [1, 10000] values"),
    ('name = "' + "x" * 300 + '"\njob = "stiffness"' + _SWEEP, "name", f"1 to {MAX_NAME_CHARS} printable characters"),
    ('name = "a\\u0000b"\njob = "stiffness"' + _SWEEP, "name", "control character"),
    ('name = ".."\njob = "stiffness"' + _SWEEP, "name", "not '.' or '..'"),
    ('name = "."\njob = "stiffness"' + _SWEEP, "name", "not '.' or '..'"),
    ('name = "a/b"\njob = "stiffness"' + _SWEEP, "name", "path separator"),
    ('name = "../up"\njob = "stiffness"' + _SWEEP, "name", "path separator"),
    ('name = "a\\\\b"\njob = "stiffness"' + _SWEEP, "name", "path separator"),
    ('name = ""\njob = "stiffness"' + _SWEEP, "name", "non-empty"),
    ('name = 3\njob = "stiffness"' + _SWEEP, "name", "non-empty string"),
]


@pytest.mark.parametrize("text, key, fragment", HOSTILE_SPECS, ids=range(len(HOSTILE_SPECS)))
def test_hostile_spec_values_exit_2_naming_the_key(capsys, monkeypatch, tmp_path, text, key, fragment):
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)  # no --out: a name of ".." wrote the sweep into the current directory
    spec = write(tmp_path, text)
    code, stdout, err = run(capsys, "sweep", spec, "--json")
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "internal error" not in err, err
    assert fragment in err and (f"{key} " in err or f"{key}:" in err or f"{key}." in err), err
    assert json.loads(stdout)["exit_status"] == 2
    assert list(work.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["cwd", "spec.toml"]


def test_ordinary_names_still_work(tmp_path):
    for name in ("contact angle", "sweep-1.v2", "Kontaktwinkel_ä", "x" * MAX_NAME_CHARS):
        spec = parse_sweep_spec({"name": name, "job": "stiffness", "sweep": {"contact_angle_deg": [40]}}, tmp_path)
        assert spec.name == name


# -- --json on an interrupt ---------------------------------------------------------------
_CHILD = (
    "import signal, sys\n"
    "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
    "from comparisons.cli.main import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def test_json_object_on_an_interrupt(tmp_path):
    """``prsa sweep --json`` printed nothing but the error on an interrupt; it prints the
    object now (status interrupted, what was done, the command that resumes), as ``prsa
    frf --json`` does."""
    spec = write(tmp_path, 'job = "modes"\n[sweep]\ncontact_angle_deg = {start = 30, stop = 60, num = 40}\n')
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, "sweep", str(spec), "--out", str(out), "--json"], cwd=tmp_path,
                             env=_env(PRSA_SWEEP_ENGINE="serial"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    while len(list((out / "points").glob("*.json"))) < 4 and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    child.send_signal(signal.SIGINT)
    stdout, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    data = json.loads(stdout)
    assert data["status"] == "interrupted" and data["interrupted"] is True and data["exit_status"] == 130
    saved = len(list((out / "points").glob("*.json")))
    # the interrupt may land between a point's file and its count: at most that one is not counted
    assert 3 <= data["done"] <= saved <= data["done"] + 1 and saved < data["points"] == 40
    assert data["resume"].startswith("prsa sweep ") and data["resume"].endswith(f"--out {out} --resume")
    assert data["resume"] in data["error"] and data["resume"] in err


# -- a resumed sweep is bit for bit the uninterrupted one ---------------------------------
def test_resumed_sweep_is_bit_identical(tmp_path):
    spec = parse_sweep_spec({"job": "modes", "sweep": {"contact_angle_deg": [30, 40, 50], "axial_preload_n": [3000, 6000]}},
                            tmp_path)
    whole = run_sweep(spec, tmp_path / "whole", engine="serial", figures=False)
    part = tmp_path / "part"
    run_sweep(spec, part, engine="serial", figures=False)
    for point in sorted((part / "points").glob("*.json"))[::2]:
        point.unlink()  # as if interrupted: half the points to compute again
    resumed = run_sweep(spec, part, engine="serial", figures=False, resume=True)
    assert resumed.reused == 3 and resumed.computed == 3
    assert (part / "results.csv").read_bytes() == whole.table.read_bytes()
    for index, outcome in whole.outcomes.items():
        assert json.dumps(resumed.outcomes[index]["result"]) == json.dumps(outcome["result"])


def test_frf_checkpoint_round_trip_is_bit_identical():
    """``prsa frf --resume`` read ``response_amplitude_um`` back as ``1e-6 * um``, one ulp
    off for about a quarter of the values; the resumed run then wrote numbers one ulp off
    the uninterrupted run's.  Values of every kind stored in display units round-trip
    exactly now (response amplitude, preload displacements, envelope phase)."""
    from comparisons.frf.nonlinear import Envelope
    from comparisons.frf.results import PreloadCheck, SweepResult, envelope_from_dict

    rng = np.random.default_rng(24)
    amplitudes_m = rng.uniform(1e-9, 1e-3, 400)
    for a in amplitudes_m:
        sweep = SweepResult(mode=1, label="swing", direction="up", amplitude_n=1.0, channel="lateral", band_hz=(1.0, 2.0),
                            completed=True, message="", stopped_at_s=1.0, steps=10, wall_s=0.1, contact_loss=False,
                            contact_loss_onset_s=None, contact_loss_onset_hz=None, min_contact_force_n=None,
                            response_amplitude_m=float(a))
        first = sweep.to_dict()
        again = SweepResult.from_dict(json.loads(json.dumps(first))).to_dict()
        assert again["response_amplitude_um"] == first["response_amplitude_um"]  # == on floats: bit for bit
        fresh = PreloadCheck.from_dict(PreloadCheck(float(a), float(a) * 1.01, 1e-9, 0).to_dict())  # as a fresh job does
        assert PreloadCheck.from_dict(json.loads(json.dumps(fresh.to_dict()))).to_dict() == fresh.to_dict()
    phase = rng.uniform(-np.pi, np.pi, 400)
    envelope = Envelope(np.linspace(1, 2, 400), amplitudes_m, phase, np.zeros(400), "up")
    stored = envelope.to_dict()
    assert envelope_from_dict(json.loads(json.dumps(stored))).to_dict() == stored


def test_a_point_file_that_does_not_verify_is_one_warning_line_on_stderr(capsys, monkeypatch, tmp_path):
    """A resumed sweep recomputes a point file that does not verify; it says so on stderr
    (one ``prsa: warning:`` line naming the point), not only in the JSON."""
    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    spec = _stiffness_spec(tmp_path)
    out = tmp_path / "out"
    assert run(capsys, "sweep", spec, "--out", out)[0] == 0
    first = sorted((out / "points").glob("*.json"))[0]
    first.write_text("{garbage")
    code, stdout, err = run(capsys, "sweep", spec, "--out", out, "--resume", "--json")
    assert code == 0, err
    data = json.loads(stdout)
    assert [entry["point"] for entry in data["recomputed_invalid"]] == [0]
    warnings = [line for line in err.splitlines() if line.startswith("prsa: warning: checkpoint not reused")]
    assert len(warnings) == 1 and "point 0" in warnings[0]
    assert any("point 0" in w for w in data["warnings"])
