"""``prsa sweep``: spec validation, engines (a real 2-worker LocalCluster, a process pool,
serial), a killed worker, interrupt and resume, failed points, the table and maps."""

from __future__ import annotations

import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from comparisons.studies.modes import modes_report
from mbs_models.parameters import PRSADesign

import comparisons.sweeps.engines as sweep_engines; import comparisons.sweeps.jobs as sweep_jobs
from comparisons.cli.main import main
from comparisons.sweeps.jobs import value_list
from comparisons.sweeps.spec import load_sweep_spec, parse_sweep_spec
from comparisons.sweeps.run import read_table, run_sweep

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "sweeps" / "contact-angle-modes.toml"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


_SERIAL: dict[str, str] = {}


def serial_table(spec, tmp_path: Path) -> str:
    """results.csv of a serial run of ``spec`` (computed once per spec in this session)."""
    if spec.fingerprint() not in _SERIAL:
        result = run_sweep(spec, tmp_path / "serial", engine="serial", figures=False)
        _SERIAL[spec.fingerprint()] = result.table.read_text()
    return _SERIAL[spec.fingerprint()]


# -- spec -------------------------------------------------------------------------------
def test_value_lists():
    assert value_list("k", {"start": 30, "stop": 60, "num": 7}) == (30, 35, 40, 45, 50, 55, 60)
    assert value_list("k", {"start": 30, "stop": 60, "step": 10}) == (30, 40, 50, 60)
    assert value_list("k", {"start": 0.5, "stop": 0.1, "step": -0.2}) == (0.5, 0.3, 0.1)
    assert value_list("k", [2.5, 3]) == (2.5, 3)
    assert value_list("k", {"start": 1.0, "stop": 1.0, "num": 1}) == (1.0,)


def test_example_spec_points():
    spec = load_sweep_spec(EXAMPLE)
    assert spec.job == "modes" and spec.preset == "study-calibrated"  # the default preset of every command
    assert spec.axes[0].values == (30, 35, 40, 45, 50, 55, 60)
    assert [p.design.contact_angle_rad for p in spec.points] == [math.radians(v) for v in spec.axes[0].values]
    assert {"contact_angle_deg", "f1_hz", "f2_hz", "axial_stiffness_n_per_um"} <= set(spec.columns())
    assert len({p.key for p in spec.points}) == 7


def test_grid_zip_and_roller_radius(tmp_path):
    spec = parse_sweep_spec(
        {"job": "modes", "sweep": {"roller_radius_mm": [3.0, 4.0], "axial_preload_n": [4000, 5000, 6000]}}, tmp_path
    )
    assert spec.point_count == 6 and spec.points[1].values == (("roller_radius_mm", 3.0), ("axial_preload_n", 5000))
    design = spec.points[5].design  # radius through with_roller_radius: the nut radius follows
    assert design.roller_radius_m == pytest.approx(4e-3)
    assert design.nut_radius_m == pytest.approx(design.screw_radius_m + 2 * 4e-3)
    assert design.axial_preload_n == 6000
    zipped = parse_sweep_spec(
        {"job": "stiffness", "combine": "zip", "sweep": {"roller_count": [7, 9], "axial_preload_n": [7000, 6000]}}, tmp_path
    )
    assert [p.values_dict for p in zipped.points] == [
        {"roller_count": 7, "axial_preload_n": 7000},
        {"roller_count": 9, "axial_preload_n": 6000},
    ]


BAD_SPECS = [
    ('job = "modes"\ncolour = 1\n[sweep]\ncontact_angle_deg = [30]', "unknown key 'colour'"),
    ('job = "nope"\n[sweep]\ncontact_angle_deg = [30]', "job = 'nope' is not a known job; allowed: stiffness, modes, frf"),
    ('job = "modes"\n[sweep]\npitch_mm = [0.4]', "unknown design parameter sweep.'pitch_mm'"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = [30]\n[modes]\nn = 3', "unknown option modes.'n'"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = []', "sweep.contact_angle_deg is empty; allowed a non-empty list"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = {start = 30, stop = 60, num = 0}',
     "sweep.contact_angle_deg.num = 0 is out of range; allowed integers [1, 10000]"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = {start = 30, stop = 60, num = 20000}',
     "sweep.contact_angle_deg.num = 20000 is out of range; allowed integers [1, 10000]"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = [30, 95]', "sweep.contact_angle_deg = 95 is out of range; allowed (0, 90) deg"),
    ('job = "modes"\n[sweep]\nroller_radius_mm = [0, 3]', "sweep.roller_radius_mm = 0 is out of range; allowed (0, 10000] mm"),
    ('job = "modes"\n[sweep]\nroller_count = [10.5]', "sweep.roller_count = 10.5 must be an integer; allowed integers [1, 1000]"),
    ('job = "modes"\ncombine = "zip"\n[sweep]\ncontact_angle_deg = [30, 40]\nroller_count = [9, 10, 11]',
     "sweep.roller_count has 3 values but sweep.contact_angle_deg has 2"),
    ('job = "modes"\n[sweep]\nroller_radius_mm = [3, 9]', "point 1 (roller_radius_mm = 9): roller_radius_m = 9 mm is out of range; allowed [0.063662, 8.25) mm"),
    ('job = "modes"\npreset = "nope"\n[sweep]\ncontact_angle_deg = [30]', "preset = 'nope' is not known; allowed: study"),
    ('job = "frf"\n[sweep]\ncontact_angle_deg = [30]\n[frf]\nomega_h = 2.0', "frf.omega_h: omega_h = 2.0 is out of range; allowed (0, 1]"),
    ('job = "frf"\n[sweep]\ncontact_angle_deg = [30]\n[frf]\namplitudes_n = [1, -2]', "frf.amplitudes_n[1] = -2 is out of range; allowed (0, inf) N"),
    ('job = "modes"\n[sweep]\ncontact_angle_deg = [30]\n[frf]\nmodes = 1', "[frf] options given, but job = 'modes'"),
]


@pytest.mark.parametrize("text, fragment", BAD_SPECS)
def test_bad_spec_exits_2_before_anything_runs(capsys, tmp_path, text, fragment):
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "sweep", write(tmp_path, text), "--out", out, "--json")
    assert code == 2 and json.loads(stdout)["exit_status"] == 2  # --json: the error as one object
    assert fragment in json.loads(stdout)["error"]
    assert fragment in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()  # nothing was set up, let alone submitted


# -- engines ----------------------------------------------------------------------------
def test_local_cluster_matches_serial(capsys, tmp_path):
    """A real 2-worker LocalCluster: the table equals a serial run exactly; the --json summary."""
    pytest.importorskip("distributed")
    out = tmp_path / "dask"
    code, stdout, err = run(capsys, "sweep", EXAMPLE, "--workers", "2", "--out", out, "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    assert {k: summary[k] for k in ("points", "done", "failed", "table", "engine", "workers")} == {
        "points": 7, "done": 7, "failed": 0, "table": f"{out}/results.csv", "engine": "dask", "workers": 2,
    }
    assert (out / "results.csv").read_text() == serial_table(load_sweep_spec(EXAMPLE), tmp_path)
    rows = read_table(out / "results.csv")
    assert [float(r["contact_angle_deg"]) for r in rows] == [30, 35, 40, 45, 50, 55, 60]
    f1 = [float(r["f1_hz"]) for r in rows]
    assert all(a > b for a, b in zip(f1, f1[1:]))  # f1 falls with the contact angle (docs/model.md)
    # the 45 deg point is the default design: the same numbers as `prsa modes` (same preset, same solver)
    direct = modes_report(PRSADesign())
    assert float(rows[3]["f1_hz"]) == pytest.approx(direct.f1_hz, rel=1e-9) and float(rows[3]["f2_hz"]) == pytest.approx(direct.f2_hz, rel=1e-9)
    assert float(rows[3]["axial_stiffness_n_per_um"]) == pytest.approx(3081.7, rel=1e-4)  # as `prsa stiffness`
    assert (out / "sweep.png").stat().st_size > 10_000
    assert len(list((out / "points").glob("*.json"))) == 7


def test_process_pool_without_dask(monkeypatch, caplog, tmp_path):
    """Without Dask the sweep runs on a local process pool and says so; same table."""
    monkeypatch.setattr(sweep_engines, "dask_available", lambda: False)
    monkeypatch.delenv(sweep_engines.ENGINE_ENV, raising=False)
    spec = load_sweep_spec(EXAMPLE)
    with caplog.at_level(logging.INFO, logger="comparisons"):
        result = run_sweep(spec, tmp_path / "pool", workers=2, figures=False)
    assert result.engine == "processes" and result.workers == 2
    assert "Dask is not installed" in caplog.text
    assert result.table.read_text() == serial_table(spec, tmp_path)
    with pytest.raises(sweep_engines.EngineError, match="--scheduler needs Dask"):
        sweep_engines.make_engine("auto", scheduler="tcp://127.0.0.1:1")


def test_points_per_task():
    """Sub-second jobs share engine tasks (at least TASKS_PER_WORKER tasks per worker, at
    most MAX_POINTS_PER_TASK points each); frf points never do."""
    from comparisons.sweeps.jobs import MAX_POINTS_PER_TASK, TASKS_PER_WORKER, points_per_task

    assert points_per_task("modes", 40, 2) == 40 // (2 * TASKS_PER_WORKER) == 3
    assert points_per_task("stiffness", 7, 2) == 1 and points_per_task("modes", 0, 2) == 1
    assert points_per_task("modes", 10_000, 4) == MAX_POINTS_PER_TASK
    assert points_per_task("frf", 10_000, 2) == 1


@pytest.mark.parametrize("engine", ["processes", "dask"])
def test_batched_points_equal_the_serial_run(engine, tmp_path):
    """24 modes points on 2 workers go 2 per task: every point still has its own file,
    its own wall time and worker, and the table equals the serial run's."""
    if engine == "dask":
        pytest.importorskip("distributed")
    spec = parse_sweep_spec({"job": "modes", "sweep": {"contact_angle_deg": {"start": 30, "stop": 60, "num": 24}}}, tmp_path)
    result = run_sweep(spec, tmp_path / engine, engine=engine, workers=2, figures=False)
    assert result.points_per_task == 2 and result.to_dict()["points_per_task"] == 2
    assert result.done == 24 and len(list((tmp_path / engine / "points").glob("*.json"))) == 24
    assert all(o["wall_s"] > 0 and o["worker"] for o in result.outcomes.values())
    assert result.table.read_text() == serial_table(spec, tmp_path)
    assert run_sweep(spec, tmp_path / "serial-again", engine="serial", figures=False).points_per_task == 1


def test_a_lost_batch_fails_each_of_its_points():
    """When the engine loses a whole task (dead workers, cancelled), every point of the
    batch is recorded as failed with the engine's error; a returned batch gives its points."""
    from comparisons.sweeps.engines import failed_outcome
    from comparisons.sweeps.jobs import PointBatch, PointTask
    from comparisons.sweeps.run import _point_outcomes

    tasks = [PointTask(k, f"k{k}", "modes", None, None, PRSADesign()) for k in (4, 5, 6)]
    batch = PointBatch.of(tasks)
    assert (batch.index, batch.key) == (4, "points-4-6")
    lost = _point_outcomes(failed_outcome(batch, "KilledWorker: worker died 3 times"), {4: batch})
    assert [(o["index"], o["key"], o["status"]) for o in lost] == [(4, "k4", "failed"), (5, "k5", "failed"), (6, "k6", "failed")]
    assert all("KilledWorker" in o["error"] for o in lost)
    done = [{"index": k, "status": "done"} for k in (4, 5, 6)]
    assert _point_outcomes({"index": 4, "key": batch.key, "batch": done}, {4: batch}) == done
    single = {"index": 9, "status": "done"}
    assert _point_outcomes(single, {}) == [single]


def test_unreachable_scheduler_is_an_engine_error():
    pytest.importorskip("distributed")
    engine = sweep_engines.DaskEngine("tcp://127.0.0.1:9", timeout_s=1.0)
    with pytest.raises(sweep_engines.EngineError, match="cannot connect to the Dask scheduler at tcp://127.0.0.1:9"):
        engine.start()


def test_engine_from_environment(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv(sweep_engines.ENGINE_ENV, "processes")
    code, stdout, err = run(capsys, "sweep", write(tmp_path, 'job = "stiffness"\n[sweep]\ncontact_angle_deg = [40, 50]'),
                            "--workers", "1", "--out", tmp_path / "o", "--json")
    assert code == 0 and json.loads(stdout)["engine"] == "processes"
    monkeypatch.setenv(sweep_engines.ENGINE_ENV, "threads")
    code, _, err = run(capsys, "sweep", tmp_path / "spec.toml", "--out", tmp_path / "o2")
    assert code == 2 and "engine 'threads' (PRSA_SWEEP_ENGINE) is not known" in err


def test_killed_worker_task_is_rerun(tmp_path):
    """SIGKILL one worker mid-sweep: the nanny restarts it, the scheduler reruns its task."""
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    spec = parse_sweep_spec({"job": "modes", "sweep": {"contact_angle_deg": {"start": 30, "stop": 60, "num": 30}}}, tmp_path)
    out = tmp_path / "killed"
    killed: list[int] = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster, set_as_default=False) as client:
        address, victim = sorted(client.run(os.getpid).items())[0]
        running: list[str] = []

        def kill_when_started() -> None:
            deadline = time.monotonic() + 60
            while len(list((out / "points").glob("*.json"))) < 5 and time.monotonic() < deadline:
                time.sleep(0.01)
            running.extend(str(k) for k in client.processing(workers=[address]).get(address, ()))
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

        killer = threading.Thread(target=kill_when_started, daemon=True)
        killer.start()
        result = run_sweep(spec, out, scheduler=cluster.scheduler_address, engine="dask", figures=False)
        killer.join(5)
        client.wait_for_workers(2, timeout=30)
        after = set(client.run(os.getpid).values())
    assert killed == [victim] and victim not in after  # the worker died and was replaced
    assert running  # it had a point in hand, which another worker then computed
    for key in running:
        assert not result.outcomes[int(key.split("-")[2])]["worker"].endswith(f":{victim}")
    assert result.engine == "dask" and result.done == 30 and result.failed == 0
    assert result.table.read_text() == serial_table(spec, tmp_path)


# -- interrupt, resume ------------------------------------------------------------------
_CHILD = (
    "import signal, sys\n"
    "signal.signal(signal.SIGINT, signal.default_int_handler)\n"  # a parent may have ignored SIGINT
    "from comparisons.cli.main import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _gone(pids: list[int], timeout_s: float = 20.0) -> list[int]:
    import psutil  # a dependency of distributed

    deadline = time.monotonic() + timeout_s
    alive = pids
    while alive and time.monotonic() < deadline:
        alive = []
        for pid in pids:
            try:
                if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                    alive.append(pid)
            except psutil.NoSuchProcess:
                pass
        time.sleep(0.1)
    return alive


@pytest.mark.parametrize("signum, engine", [(signal.SIGINT, "dask"), (signal.SIGTERM, "processes")])
def test_interrupt_then_resume(capsys, monkeypatch, tmp_path, signum, engine):
    """Interrupt: exit 130, finished points kept, no orphans.  Resume: nothing finished is
    recomputed, a truncated point file is detected and recomputed, the table is complete."""
    if engine == "dask":
        pytest.importorskip("distributed")
    psutil = pytest.importorskip("psutil")

    spec_path = write(tmp_path, 'job = "modes"\n[sweep]\ncontact_angle_deg = {start = 30, stop = 60, num = 6}\n'
                                'axial_preload_n = {start = 3000, stop = 6000, num = 5}\n')
    out = tmp_path / "out"
    env = dict(os.environ, PRSA_SWEEP_ENGINE=engine, PYTHONPATH=str(ROOT))
    child = subprocess.Popen([sys.executable, "-c", _CHILD, "sweep", str(spec_path), "--workers", "2", "--out", str(out)],
                             cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    while len(list((out / "points").glob("*.json"))) < 4 and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = [p.pid for p in psutil.Process(child.pid).children(recursive=True)]
    child.send_signal(signum)
    signalled = time.monotonic()
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert time.monotonic() - signalled < 15
    assert "--resume" in err and "sweep interrupted" in err
    assert _gone(workers) == []  # no orphan worker processes
    assert not (out / "results.csv").exists()

    files = sorted((out / "points").glob("*.json"))
    assert 4 <= len(files) < 30
    truncated = files[1]
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    before = {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in files if f != truncated}

    monkeypatch.setenv("PRSA_SWEEP_ENGINE", "serial")
    code, stdout, err = run(capsys, "sweep", spec_path, "--out", out, "--resume", "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    index = int(truncated.stem)
    assert summary["done"] == 30 and summary["failed"] == 0 and summary["points"] == 30
    assert summary["reused"] == len(before) and summary["computed"] == 30 - len(before)
    assert summary["recomputed_invalid"] == [{"point": index, "reason": "unreadable: JSONDecodeError"}]
    assert f"{truncated} does not verify" in err
    for f in files:
        if f != truncated:
            assert (f.stat().st_ino, f.stat().st_mtime_ns) == before[f.name]  # not recomputed, not rewritten
    assert json.loads(truncated.read_text())["status"] == "done"
    spec = load_sweep_spec(spec_path)
    assert (out / "results.csv").read_text() == serial_table(spec, tmp_path)


def test_resume_refuses_a_changed_spec_and_a_used_directory(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv(sweep_engines.ENGINE_ENV, "serial")  # the refusals are the point here
    spec_path = write(tmp_path, 'job = "stiffness"\n[sweep]\ncontact_angle_deg = [40, 50]\n')
    out = tmp_path / "out"
    assert run(capsys, "sweep", spec_path, "--out", out, "--json")[0] == 0
    code, _, err = run(capsys, "sweep", spec_path, "--out", out)
    assert code == 2 and "holds a sweep already" in err and "--resume" in err
    write(tmp_path, 'job = "stiffness"\n[sweep]\ncontact_angle_deg = [40, 55]\n')
    code, _, err = run(capsys, "sweep", spec_path, "--out", out, "--resume")
    assert code == 2 and "--resume refused: the spec differs" in err and "changed: sweep.contact_angle_deg" in err
    design = write(tmp_path, "axial_preload_n = 4000\n", "design.toml")
    write(tmp_path, 'job = "stiffness"\n[sweep]\ncontact_angle_deg = [40, 50]\n')
    code, _, err = run(capsys, "sweep", spec_path, "--params", design, "--out", out, "--resume")
    assert code == 2 and "base_design_sha256" in err
    code, stdout, _ = run(capsys, "sweep", spec_path, "--out", out, "--resume", "--json")
    assert code == 0 and json.loads(stdout)["reused"] == 2 and json.loads(stdout)["workers"] == 0


def test_failed_point_is_recorded_and_the_sweep_goes_on(monkeypatch, tmp_path):
    kind = sweep_jobs.JOBS["stiffness"]

    def fragile(design, preset, options):
        if design.axial_preload_n == 4000:
            raise RuntimeError("no convergence at this point")
        return kind.run(design, preset, options)

    monkeypatch.setitem(sweep_jobs.JOBS, "stiffness", kind.__class__(**{**kind.__dict__, "run": fragile}))
    spec = parse_sweep_spec({"job": "stiffness", "sweep": {"axial_preload_n": [3000, 4000, 5000]}}, tmp_path)
    result = run_sweep(spec, tmp_path / "out", engine="serial")
    assert (result.done, result.failed) == (2, 1)
    rows = read_table(result.table)
    assert [r["status"] for r in rows] == ["done", "failed", "done"]
    assert rows[1]["error"] == "RuntimeError: no convergence at this point" and rows[1]["axial_stiffness_n_per_um"] == ""
    assert float(rows[2]["axial_stiffness_n_per_um"]) > float(rows[0]["axial_stiffness_n_per_um"])
    monkeypatch.setitem(sweep_jobs.JOBS, "stiffness", kind)
    again = run_sweep(spec, tmp_path / "out", engine="serial", resume=True)  # failed points are run again
    assert (again.done, again.failed, again.reused, again.retried) == (3, 0, 2, 1)


def test_heat_maps_of_a_grid(tmp_path):
    spec = parse_sweep_spec(
        {"job": "stiffness", "sweep": {"contact_angle_deg": [30, 45, 60], "roller_radius_mm": [3.0, 3.5, 4.0, 4.5]}}, tmp_path
    )
    result = run_sweep(spec, tmp_path / "grid", engine="serial")
    assert result.figure is not None and result.figure.stat().st_size > 20_000
    rows = read_table(result.table)
    assert len(rows) == 12 and list(rows[0])[:3] == ["point", "contact_angle_deg", "roller_radius_mm"]
    assert "overlap" in rows[-1]["warnings"]  # 11 rollers of 4.5 mm (geometry warning, not an error)
    if result.parquet is not None:
        import pyarrow.parquet as pq

        assert pq.read_table(result.parquet).num_rows == 12


def test_frf_point_on_the_reduced_design(tmp_path):
    """One quick nonlinear point (reduced design, per-thread contacts, heavy damping): the
    peak per amplitude and the peak shift at the highest amplitude."""
    pytest.importorskip("exudyn")
    from mbs_models.design_files import save_design
    from tests.reduced import REDUCED

    save_design(REDUCED, tmp_path / "reduced.toml")
    spec_path = write(tmp_path, (
        'job = "frf"\nparams = "reduced.toml"\n[sweep]\naxial_preload_n = [5000]\n'
        '[frf]\nmodes = 1\ndirection = "up"\ncontacts = "per-thread"\namplitudes_n = [1.0, 60.0]\n'
        '[frf.damping]\nrayleigh_mass_per_s = 150.0\ncontact_damping_ratio = 0.05\ncontact_reference_hz = 300.0\n'
    ))
    result = run_sweep(load_sweep_spec(spec_path), tmp_path / "frf", engine="serial")
    assert (result.done, result.failed) == (1, 0), result.outcomes
    (row,) = read_table(result.table)
    low, high = float(row["mode1_a1_up_peak_hz"]), float(row["mode1_a2_up_peak_hz"])
    assert row["mode1_a1_n"] == "1.0" and row["mode1_a2_n"] == "60.0" and row["complete"] == "True"
    assert low == pytest.approx(float(row["f1_hz"]), rel=0.03)
    assert float(row["mode1_peak_shift_hz"]) == pytest.approx(high - low)
    assert float(row["mode1_peak_shift_pct"]) == pytest.approx(100 * (high - low) / low)
