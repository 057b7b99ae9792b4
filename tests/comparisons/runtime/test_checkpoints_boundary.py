"""Lock files that are not files, and checkpoint rejections said on stderr (issue 24).

The run-level tests use the fake jobs of ``test_checkpoints`` (a second per run).
"""

from __future__ import annotations

import json
import os
import signal
import sys

import pytest

from comparisons.cli.main import main
from comparisons.runtime.checkpoints import LOCK_NAME, LockFileError, directory_lock, lock_owner
from comparisons.runtime.errors import InputError
from tests.comparisons.runtime.test_checkpoints import FRF, fake_jobs  # noqa: F401  (the fixture)


def test_a_directory_in_place_of_the_lock_file_is_refused(tmp_path):
    (tmp_path / LOCK_NAME).mkdir()
    with pytest.raises(LockFileError, match=f"{LOCK_NAME} is a directory") as info:
        with directory_lock(tmp_path):
            raise AssertionError("the block ran without a lock")
    assert isinstance(info.value, InputError) and info.value.exit_status == 2
    assert lock_owner(tmp_path) is None  # the check before the run does not fail either


@pytest.mark.skipif(not hasattr(os, "mkfifo") or sys.platform == "win32", reason="needs FIFOs and SIGALRM")
def test_a_fifo_in_place_of_the_lock_file_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / LOCK_NAME)

    def timeout(signum, frame):
        raise AssertionError("opening the lock file blocked")

    previous = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(20)
    try:
        assert lock_owner(tmp_path) is None
        with pytest.raises(LockFileError, match="FIFO"):
            with directory_lock(tmp_path):
                raise AssertionError("the block ran without a lock")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def test_a_regular_lock_file_left_behind_still_works(tmp_path):
    (tmp_path / LOCK_NAME).write_text("12345")  # a stale lock of a killed run: no flock held
    with directory_lock(tmp_path):
        assert (tmp_path / LOCK_NAME).read_text() == str(os.getpid())


def test_every_rejected_checkpoint_is_a_line_on_stderr(fake_jobs, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "run"
    assert main(FRF + ["--out", str(out)]) == 0
    capsys.readouterr()
    (out / "mode1_1p0N.json").write_text("{")  # not JSON
    (out / "mode1_3p0N.npz").write_bytes(b"")  # arrays emptied
    assert main(FRF + ["--out", str(out), "--resume"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    lines = [x for x in captured.err.splitlines() if x.startswith("prsa: warning: checkpoint not reused:")]
    assert len(data["rejected_checkpoints"]) == 2 and len(lines) == 2
    for note in data["rejected_checkpoints"]:
        assert any(note in line for line in lines)
        assert f"checkpoint not reused: {note}" in data["warnings"]
