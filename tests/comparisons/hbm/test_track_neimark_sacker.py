"""``prsa hbm --track neimark-sacker`` at the CLI: the default design's axial mode on a small
basis (4 normal modes plus static corrections, H = 3: seconds), force 258-266 N, where its
branches have two Neimark-Sacker points each.  The JSON keys of the issue, and the tracked
curve's ends at both range ends equal the Neimark-Sacker points located on the branches at
those forces by the repeated-branch method (a second solver: regula falsi on each branch).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli.main import main
from mbs_models.steady_state.tracking import amplitude_family, neimark_sacker_points
from tests.comparisons.hbm.test_track import _axial

RANGE = (258.0, 266.0)


def test_neimark_sacker_track_json_matches_the_branches(tmp_path, capsys):
    out = tmp_path / "track"
    code = main(["hbm", "--modes", "2", "--harmonics", "3", "--reduction", "4", "--track", "neimark-sacker",
                 "--range", f"{RANGE[0]:g}:{RANGE[1]:g}", "--json", "--out", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(stdout)
    track = next(t for t in data["tracks"] if t["label"] == "axial")
    assert {"mode", "type", "over", "points", "cusp"} <= set(track)
    assert track["type"] == "neimark-sacker" and track["over"] == "amplitude" and track["completed"]
    assert all({"parameter", "frequency_hz", "secondary_frequency_hz"} <= set(p) for p in track["points"])
    assert (out / "track.json").exists() and (out / "track.png").stat().st_size > 0
    pieces, start = [], 0
    for size in track["pieces"]:
        pieces.append(track["points"][start : start + size])
        start += size
    assert len(pieces) == 2
    system, band, _ = _axial(4)
    grid = neimark_sacker_points(amplitude_family(system), band, np.array(RANGE), harmonics=3)
    for force in RANGE:
        on_branch = sorted(p.frequency_hz for p in grid.points if p.parameter == force)
        tracked = sorted(p["frequency_hz"] for piece in pieces for p in (piece[0], piece[-1])
                         if p["parameter"] == pytest.approx(force, rel=1e-12))
        assert len(on_branch) == 2 and len(tracked) == 2
        assert tracked == pytest.approx(on_branch, rel=1e-5)
