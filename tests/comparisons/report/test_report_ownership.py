"""``prsa report`` owns its output directory: built in a fresh directory, moved into place,
locked while it runs; an interrupt leaves the previous report as it was.

The report's parts are replaced by a stub (``compute_report`` and the renderer),
so that only the file handling is tested, in a second.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import comparisons.report.job as report
from comparisons.cli.main import main
from comparisons.report.job import write_report


class _Stub:
    """A ReportData stand-in; ``render_report`` writes its one file."""

    def __init__(self) -> None:
        self.timings_s: dict[str, float] = {}
        self.frf = type("FRF", (), {"ok": True, "problems": lambda self: []})()


@pytest.fixture
def stub_report(monkeypatch):
    calls = {"compute": 0}

    def compute(design, quick, workers, progress, frf_dir=None, **settings):
        calls["compute"] += 1
        if calls.get("interrupt"):
            raise KeyboardInterrupt
        return _Stub()

    def render(data, out, command="prsa report"):
        (out / "report.md").write_text(f"run {calls['compute']}\n")
        return out / "report.md"

    monkeypatch.setattr(report, "compute_report", compute)
    monkeypatch.setattr(report, "render_report", render)
    monkeypatch.setattr(report, "prepare_report", lambda *a, **k: None)
    return calls


def test_report_replaces_the_old_one_as_a_whole(stub_report, tmp_path):
    out = tmp_path / "report"
    write_report(None, out)
    (out / "old-figure.png").write_text("from the first run")
    write_report(None, out)
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert (out / "report.md").read_text() == "run 2\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".report.prsa-lock", "report"]


def test_interrupted_report_leaves_the_previous_one(stub_report, tmp_path, capsys):
    out = tmp_path / "report"
    write_report(None, out)
    stub_report["interrupt"] = True
    code = main(["report", "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 130 and "left as it was" in err.strip().splitlines()[-1]
    assert (out / "report.md").read_text() == "run 1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".report.prsa-lock", "report"]  # no staging left


LOCKER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from comparisons.runtime.checkpoints import directory_lock
    out = Path(sys.argv[1])
    with directory_lock(out.parent, f".{out.name}.prsa-lock"):
        print("locked", flush=True)
        time.sleep(60)
    """
)


def test_second_report_into_the_same_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "report"
    holder = subprocess.Popen([sys.executable, "-c", LOCKER, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        code = main(["report", "--quick", "--out", str(out)])
        _, err = capsys.readouterr()
        assert code == 2 and f"pid {holder.pid}" in err and len(err.strip().splitlines()) == 1
        assert not out.exists()
    finally:
        holder.kill()
        holder.wait()


def _mount_tmpfs(path, options: str) -> bool:
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True).returncode == 0


def test_read_only_places_are_refused_before_any_work(tmp_path, capsys):
    place = tmp_path / "ro"
    if not _mount_tmpfs(place, "ro,size=64k"):
        pytest.skip("cannot mount a read-only tmpfs here")
    try:
        for argv, name in ((["modes", "--plot", str(place / "m.png")], "--plot"),
                           (["frf", "--out", str(place / "run")], "--out"),
                           (["report", "--out", str(place / "report")], "--out")):
            assert main(argv) == 2
            _, err = capsys.readouterr()
            assert name in err and "Read-only file system" in err and len(err.strip().splitlines()) == 1
    finally:
        subprocess.run(["umount", str(place)])
