"""Interrupted ``prsa frf`` runs: stop within seconds, keep what finished, no process left, resume exactly.

A short real run (the reduced design, preset ``study``: its 23 Hz swing with a
wide band, two amplitudes, up sweeps only: about 6 s per job) is started as a
process, signalled by pid once its first job is saved, and resumed; the
resumed results equal an uninterrupted run's.  Children are found in /proc.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")

RUN = ["--preset", "study", "--modes", "1", "--direction", "up", "--band", "10:40", "--amplitudes", "0.1,0.2", "--json"]


def prsa(*argv: str) -> list[str]:
    return [sys.executable, "-m", "comparisons.cli.main", *argv]


@pytest.fixture(scope="module")
def params(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("interrupts") / "reduced.toml"
    path.write_text("threads_per_roller = 5\nroller_length_mm = 2.0\n")
    return str(path)


@pytest.fixture(scope="module")
def reference_run(params, tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("reference")
    proc = subprocess.run(prsa("frf", "--params", params, *RUN, "--workers", "1", "--out", str(out)),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["status"] == "ok" and [p["status"] for p in data["peaks"]] == ["ok", "ok"]
    return out, data


@pytest.fixture(scope="module")
def reference(reference_run) -> dict:
    return reference_run[1]


def descendants(pid: int) -> set[int]:
    """Live descendants of ``pid`` (from /proc/<p>/stat: ppid, state)."""
    parents: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if fields[0] != "Z":
            parents[int(entry)] = int(fields[1])
    out: set[int] = set()
    frontier = {pid}
    while frontier:
        children = {p for p, pp in parents.items() if pp in frontier}
        frontier = children - out
        out |= children
    return out


def alive(pids: set[int]) -> set[int]:
    out = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(pid)
    return out


def wait_for(condition, timeout: float, what: str) -> None:
    deadline = time.time() + timeout
    while not condition():
        if time.time() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


#: What may differ between a resumed run and an uninterrupted one: how it ran, not what it found.
HOW_IT_RAN = {"reused_checkpoints", "rejected_checkpoints", "wall_s", "workers", "warnings"}


def same_results(a: dict, b: dict) -> None:
    """Bit-identical results (every number of the JSON object compared exactly, issue 24)."""
    keys = ("amplitude_n", "frequency_hz", "damping_ratio", "response_amplitude_um", "peak_frequency_hz", "status")
    assert [[p[k] for k in keys] for p in a["peaks"]] == [[p[k] for k in keys] for p in b["peaks"]]
    assert {k: v for k, v in a.items() if k not in HOW_IT_RAN} == {k: v for k, v in b.items() if k not in HOW_IT_RAN}


@pytest.mark.parametrize("signum", [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)],
                         ids=["SIGINT", "SIGTERM"])
def test_interrupt_stops_keeps_the_finished_job_and_resumes_exactly(params, reference, tmp_path, signum):
    out = tmp_path / "run"
    proc = subprocess.Popen(prsa("frf", "--params", params, *RUN, "--workers", "1", "--out", str(out)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: (out / "mode1_0p1N.json").exists() or proc.poll() is not None, 300, "the first job")
        assert proc.poll() is None, proc.communicate()
        kids = descendants(proc.pid)
        sent = time.time()
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=30)
        stopped_after = time.time() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert stopped_after < 10.0
    last = stderr.strip().splitlines()[-1]
    assert "interrupted: 1 of 2 jobs finished" in last and "--resume" in last and f"--out {out}" in last
    assert not alive(kids)
    data = json.loads(stdout)  # one JSON object, marked
    assert data["interrupted"] and data["status"] == "interrupted"
    assert json.loads((out / "frf.json").read_text())["interrupted"]
    assert not (out / "mode1_0p2N.json").exists()  # the second job was stopped, not run to the end
    resumed = subprocess.run(prsa("frf", "--params", params, *RUN, "--workers", "1", "--out", str(out), "--resume"),
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    data = json.loads(resumed.stdout)
    assert data["reused_checkpoints"] == 1 and data["status"] == "ok"
    same_results(data, reference)


def _killed_run(params: str, out: Path) -> None:
    """Start a run on 2 pool workers, SIGKILL the main process while both jobs run,
    and check that the workers end with it and nothing writes into ``out`` any more."""
    proc = subprocess.Popen(prsa("frf", "--params", params, *RUN, "--workers", "2", "--out", str(out)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # both jobs running in their pool workers (spawned interpreters), the run not finished
        wait_for(lambda: len(descendants(proc.pid)) >= 3 or proc.poll() is not None, 120, "the pool workers")
        time.sleep(2.0)
        kids = descendants(proc.pid)
        assert proc.poll() is None and kids
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    wait_for(lambda: not alive(kids), 15, "the workers to end with their parent")
    files = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    time.sleep(1.0)
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == files  # nobody writes any more


def test_sigkill_leaves_no_worker_behind(params, tmp_path):
    _killed_run(params, tmp_path / "run")


@pytest.mark.slow
def test_sigkill_then_resume_gives_the_uninterrupted_results(params, reference, tmp_path):
    out = tmp_path / "run"
    _killed_run(params, out)
    resumed = subprocess.run(prsa("frf", "--params", params, *RUN, "--workers", "2", "--out", str(out), "--resume"),
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    same_results(json.loads(resumed.stdout), reference)


@pytest.mark.slow  # the stderr line is also checked fast, with fake jobs (tests/comparisons/runtime/test_checkpoints_boundary.py)
def test_a_rejected_checkpoint_is_said_on_stderr_and_recomputed_bit_identically(params, reference_run, tmp_path):
    """An edited checkpoint of a finished run: one warning line on stderr (and in the JSON's
    warnings), the job recomputed, the results bit-identical to the uninterrupted run."""
    import shutil

    source, reference = reference_run
    out = tmp_path / "run"
    shutil.copytree(source, out)
    body = json.loads((out / "mode1_0p2N.json").read_text())
    body["payload_sha256"] = "0" * 64
    (out / "mode1_0p2N.json").write_text(json.dumps(body))
    resumed = subprocess.run(prsa("frf", "--params", params, *RUN, "--workers", "1", "--out", str(out), "--resume"),
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    data = json.loads(resumed.stdout)
    warned = [x for x in resumed.stderr.splitlines() if x.startswith("prsa: warning: checkpoint not reused: mode 1 at 0.2 N")]
    assert len(warned) == 1 and "hash mismatch" in warned[0], resumed.stderr
    assert data["reused_checkpoints"] == 1 and len(data["rejected_checkpoints"]) == 1
    same_results(data, reference)
