"""Checkpoints that cannot lie, output directories owned by one run, a full disk.

Unit level: every way a checkpoint can be wrong (truncated, emptied, foreign,
edited, arrays truncated next to intact JSON, another amplitude that rounds to
the same digits) is refused with the reason.  Run level (``prsa frf`` in-process
with a fake job instead of the Exudyn simulation, so that it takes a second):
``--resume`` recomputes exactly the jobs whose checkpoint does not verify and
says so; a full disk mid-run is a failed run (exit 3) that keeps and says what
finished; a second run into a locked directory is refused.
"""

from __future__ import annotations

import errno
import json
import subprocess
import sys
import textwrap
import time
import tomllib

import numpy as np
import pytest

import comparisons.frf.jobs as jobs
import comparisons.frf.runs as runs
from comparisons.runtime.checkpoints import read_checkpoint, write_checkpoint
from comparisons.cli.main import main
from comparisons.frf.results import JobResult, PreloadCheck, SweepResult
from mbs_models.design_files import design_from_dict

KEY = {"spec_key": "abc", "mode": 1, "amplitude_n": 1.0}


@pytest.fixture
def checkpoint(tmp_path):
    write_checkpoint(tmp_path, "job", KEY, {"value": 1.5, "complete": True}, {"x": np.arange(1000.0)})
    return tmp_path


def test_intact_checkpoint_is_read(checkpoint):
    payload, problem = read_checkpoint(checkpoint, "job", KEY)
    assert problem is None and payload == {"value": 1.5, "complete": True}


@pytest.mark.parametrize(
    "damage, reason",
    [
        (lambda d: (d / "job.json").write_bytes((d / "job.json").read_bytes()[:40]), "not JSON"),
        (lambda d: (d / "job.json").write_bytes(b""), "not JSON"),
        (lambda d: (d / "job.json").write_text(json.dumps({"peaks": [1, 2, 3]})), "not a prsa-checkpoint"),
        (lambda d: (d / "job.json").write_text("[1, 2]"), "not a prsa-checkpoint"),
        (lambda d: (d / "job.json").write_bytes(b"\xff\xfe\x00garbage"), "not JSON"),
        (lambda d: (d / "job.json").write_text((d / "job.json").read_text().replace("1.5", "1.6")), "modified"),
        (lambda d: (d / "job.npz").write_bytes((d / "job.npz").read_bytes()[:100]), "truncated or modified"),
        (lambda d: (d / "job.npz").unlink(), "missing"),
    ],
    ids=["truncated", "emptied", "foreign", "not-an-object", "binary", "edited", "npz-truncated", "npz-missing"],
)
def test_damaged_checkpoint_is_refused_with_its_reason(checkpoint, damage, reason):
    damage(checkpoint)
    payload, problem = read_checkpoint(checkpoint, "job", KEY)
    assert payload is None and reason in problem


def test_another_amplitude_never_matches():
    """Amplitudes equal to 6 digits are different jobs: different file, different key."""
    assert jobs.job_tag(1, 1.0) != jobs.job_tag(1, 1.0000001)
    assert jobs.job_key("k", 1, 1.0) != jobs.job_key("k", 1, 1.0000001)


def test_checkpoint_for_another_key_is_refused(checkpoint):
    payload, problem = read_checkpoint(checkpoint, "job", {**KEY, "amplitude_n": 1.0000001})
    assert payload is None and "another spec, design or amplitude" in problem


# -- run level, with a fake job ----------------------------------------------------------------
CALLS: list[float] = []


def fake_run_job(design_toml, spec, plan, amplitude_n, out_dir, progress=None):
    """A job's result and checkpoint without the simulation (deterministic in the amplitude)."""
    CALLS.append(amplitude_n)
    design = design_from_dict(tomllib.loads(design_toml))
    sweep = SweepResult(
        mode=plan.mode, label=plan.label, direction="up", amplitude_n=float(amplitude_n), channel=plan.channel,
        band_hz=(plan.low_hz, plan.high_hz), completed=True, message="completed", stopped_at_s=1.0, steps=10, wall_s=0.0,
        contact_loss=False, contact_loss_onset_s=None, contact_loss_onset_hz=None, min_contact_force_n=1.0,
        natural_frequency_hz=plan.linear_hz * (1.0 - 1e-3 * amplitude_n), damping_ratio=0.01, identification="sdof-fit",
        peak_frequency_hz=plan.linear_hz, response_amplitude_m=1e-6 * amplitude_n,
    )
    result = JobResult(plan.mode, float(amplitude_n), spec.key(design), 0.0, 0.0, (plan.linear_hz,), (plan.label,),
                       PreloadCheck(1e-6, 1e-6, 0.0, 0), (sweep,))
    if out_dir is not None:
        write_checkpoint(out_dir, jobs.job_tag(plan.mode, amplitude_n), jobs.job_key(result.spec_key, plan.mode, amplitude_n),
                              result.to_dict(), {"up_time_s": np.arange(50.0) * amplitude_n})
    return result


@pytest.fixture
def fake_jobs(monkeypatch):
    CALLS.clear()
    monkeypatch.setattr(runs, "run_job", fake_run_job)
    monkeypatch.setattr("comparisons.frf.plots.plot_frf_run", lambda *a, **k: None)
    monkeypatch.setattr("comparisons.frf.plots.plot_backbones", lambda *a, **k: None)
    monkeypatch.setattr(runs, "linear_reference", lambda *a, **k: {})
    return CALLS


FRF = ["frf", "--modes", "1", "--amplitudes", "1,2,3", "--workers", "1", "--json"]


def test_resume_recomputes_exactly_what_does_not_verify(fake_jobs, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(FRF + ["--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out)
    assert fake_jobs == [1.0, 2.0, 3.0] and first["status"] == "ok"
    assert (out / "frf.json").stat().st_size > 0
    (out / "mode1_1p0N.json").write_text((out / "mode1_1p0N.json").read_text()[:30])  # truncated
    (out / "mode1_3p0N.npz").write_bytes(b"")  # arrays emptied next to an intact JSON
    fake_jobs.clear()
    assert main(FRF + ["--out", str(out), "--resume"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert fake_jobs == [1.0, 3.0]
    assert again["reused_checkpoints"] == 1 and len(again["rejected_checkpoints"]) == 2
    assert any("not JSON" in r for r in again["rejected_checkpoints"])
    assert any("npz is truncated or modified" in r for r in again["rejected_checkpoints"])
    assert again["peaks"] == first["peaks"]


def test_edited_and_foreign_checkpoints_are_not_reused(fake_jobs, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(FRF + ["--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out)
    path = out / "mode1_2p0N.json"
    body = json.loads(path.read_text())
    body["payload"]["sweeps"][0]["frequency_hz"] = 1.0  # an edited value, the hash left as it was
    path.write_text(json.dumps(body))
    foreign = out / "mode1_3p0N.json"
    body = json.loads(foreign.read_text())
    body["key"]["spec_key"] = "another design"
    foreign.write_text(json.dumps(body))
    fake_jobs.clear()
    assert main(FRF + ["--out", str(out), "--resume"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert fake_jobs == [2.0, 3.0]
    assert any("modified after it was written" in r for r in again["rejected_checkpoints"])
    assert any("another spec, design or amplitude" in r for r in again["rejected_checkpoints"])
    assert again["peaks"] == first["peaks"]


def test_resume_of_a_near_amplitude_is_a_new_job(fake_jobs, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["frf", "--modes", "1", "--amplitudes", "1", "--workers", "1", "--out", str(out), "--json"]) == 0
    capsys.readouterr()
    fake_jobs.clear()
    assert main(["frf", "--modes", "1", "--amplitudes", "1.0000001", "--workers", "1", "--out", str(out),
                 "--resume", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert fake_jobs == [1.0000001] and data["reused_checkpoints"] == 0
    assert data["peaks"][0]["amplitude_n"] == 1.0000001


def test_a_second_fresh_run_into_a_run_directory_is_refused(fake_jobs, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(FRF + ["--out", str(out)]) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(FRF + ["--out", str(out)]) == 2
    _, err = capsys.readouterr()
    assert "already holds an FRF run" in err and "--resume" in err and len(err.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_full_disk_mid_run_is_a_failed_run_that_keeps_what_finished(fake_jobs, tmp_path, capsys, monkeypatch):
    import comparisons.runtime.checkpoints as checkpoints

    real = checkpoints.atomic_write_bytes
    writes = []

    def filling(path, data):
        writes.append(path.name)
        if len(writes) > 3:  # run.json and the first job's arrays and JSON fit, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(checkpoints, "atomic_write_bytes", filling)
    out = tmp_path / "run"
    code = main(FRF + ["--out", str(out)])
    out_text, err = capsys.readouterr()
    assert code == 3 and json.loads(out_text) == {"error": err.strip(), "exit_status": 3}  # --json: one object
    assert len(err.strip().splitlines()) == 1 and "No space left on device" in err and "kept" in err
    assert "Traceback" not in err
    assert sorted(p.name for p in out.glob("mode*")) == ["mode1_1p0N.json", "mode1_1p0N.npz"]
    assert not list(out.glob(".*.tmp")) and not (out / "frf.json").exists()
    monkeypatch.setattr(checkpoints, "atomic_write_bytes", real)
    fake_jobs.clear()
    assert main(FRF + ["--out", str(out), "--resume"]) == 0
    assert fake_jobs == [2.0, 3.0]


LOCKER = textwrap.dedent(
    """
    import sys, time
    from comparisons.runtime.checkpoints import directory_lock
    with directory_lock(sys.argv[1]):
        print("locked", flush=True)
        time.sleep(60)
    """
)


def test_a_second_run_into_a_locked_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", LOCKER, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        code = main(["frf", "--modes", "1", "--out", str(out)])
        _, err = capsys.readouterr()
        assert code == 2 and f"pid {holder.pid}" in err and "another prsa run" in err
        assert len(err.strip().splitlines()) == 1
        assert not (out / "run.json").exists()
    finally:
        holder.kill()
        holder.wait()
    # the lock dies with its owner (flock): the directory is free again
    deadline = time.time() + 10
    from comparisons.runtime.checkpoints import lock_owner

    while lock_owner(out) is not None and time.time() < deadline:
        time.sleep(0.1)
    assert lock_owner(out) is None
