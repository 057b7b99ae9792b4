"""``prsa hbm``: bands checked as ``prsa frf`` checks them, the cost estimate before work with
``--allow-long``, and the ``--track`` options (issues 21 and 24).

The runs that must be refused are refused before anything is solved: ``run_hbm`` and
``run_track`` are replaced by stubs that fail the test if they are reached (on the code
before this change ``--harmonics 64`` and ``--reduction 200`` started an unbounded run,
``--band 1:1e300`` reached an OverflowError, exit 1).
"""

from __future__ import annotations

import json

import pytest

from comparisons.cli.main import main
from comparisons.hbm.cost import HBMSize, default_time_samples, hbm_run_cost, track_cost
from mbs_models.design_files import design_to_toml
from tests.reduced import REDUCED


class Reached(Exception):
    """The run was started (the stub of a solver)."""


@pytest.fixture
def no_solve(monkeypatch):
    """Fail if a harmonic-balance run or track is started."""
    import comparisons.hbm.solve as solve
    import comparisons.hbm.track as track

    def reached(*args, **kwargs):
        raise Reached("the run was started")

    monkeypatch.setattr(solve, "run_hbm", reached)
    monkeypatch.setattr(track, "run_track", reached)


def _one_line_exit_2(capsys, argv, *fragments):
    code = main(["hbm", *argv])
    _, err = capsys.readouterr()
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.mark.parametrize("band", ["1:1e300", "1e-300:1000", "100:1e9", "1:1500"])
def test_a_band_far_outside_the_modes_is_refused_in_one_line(capsys, no_solve, band):
    """Finite and ordered bands that reach far beyond the analysed modes (1:1e300 was an
    OverflowError, exit 1) are refused with the allowed range."""
    _one_line_exit_2(capsys, ["--band", band], "--band", "allowed")


@pytest.mark.parametrize("band", ["inf:1000", "100:nan", "800:100", "abc"])
def test_non_finite_or_unordered_bands_are_refused(capsys, no_solve, band):
    _one_line_exit_2(capsys, [f"--band={band}"], "--band")


@pytest.mark.parametrize("argv", [["--harmonics", "64"], ["--reduction", "200"], ["--harmonics", "64", "--modes", "1"]])
def test_a_long_run_is_refused_before_work_naming_allow_long(capsys, no_solve, argv):
    """Inside the allowed option ranges, but estimated beyond the 30 min limit of prsa frf."""
    _one_line_exit_2(capsys, argv, "--allow-long", "estimated at")


def test_allow_long_starts_the_run(capsys, no_solve):
    """With --allow-long the same run passes the checks and is started (the stub is reached)."""
    main(["hbm", "--harmonics", "64", "--allow-long"])
    _, err = capsys.readouterr()
    assert "the run was started" in err and "--allow-long" not in err, err


def test_the_default_run_is_not_refused(capsys, no_solve):
    main(["hbm"])
    _, err = capsys.readouterr()
    assert "the run was started" in err and "estimated" not in err, err


def _size(harmonics=5, reduction=10, contacts=330):
    return HBMSize(reduction + 3, contacts, harmonics, default_time_samples(harmonics))


def test_the_estimate_grows_with_harmonics_reduction_and_amplitudes():
    """The model's scaling: more harmonics, a larger reduction, more amplitudes cost more;
    one amplitude per mode costs about a third of three (same backbones)."""
    base = hbm_run_cost([_size()] * 2, [3, 3], True, 1).wall_s
    assert hbm_run_cost([_size(harmonics=10)] * 2, [3, 3], True, 1).wall_s > 2.0 * base
    assert hbm_run_cost([_size(reduction=30)] * 2, [3, 3], True, 1).wall_s > 2.0 * base
    one = hbm_run_cost([_size()] * 2, [1, 1], False, 1).wall_s
    three = hbm_run_cost([_size()] * 2, [3, 3], False, 1).wall_s
    assert three == pytest.approx(3.0 * one)
    # two workers halve the total when the tasks are equal
    assert hbm_run_cost([_size()] * 2, [3, 3], False, 2).wall_s == pytest.approx(0.5 * three)
    assert track_cost([_size()], "neimark-sacker", 10).wall_s > track_cost([_size()], "neimark-sacker", 5).wall_s


def test_default_time_samples_is_the_solvers():
    from mbs_models.steady_state import default_time_samples as solver

    for h in (1, 3, 5, 16, 64):
        assert default_time_samples(h) == solver(h)


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (["--over", "preload"], ("--over", "--track")),
        (["--range", "1:2"], ("--range", "--track")),
        (["--track", "folds", "--points", "4"], ("--points",)),
        (["--track", "folds", "--range", "5:1"], ("--range",)),
        (["--track", "folds", "--range", "0:1e400"], ("--range",)),
        (["--track", "folds", "--amplitudes", "1,2"], ("--amplitudes", "--range")),
        (["--track", "folds", "--over", "preload", "--amplitudes", "1,2"], ("--amplitudes",)),
        (["--track", "folds", "--range", "1:1e9"], ("--range", "allowed")),
        (["--track", "maybe"], ("--track",)),
    ],
)
def test_track_options_are_checked_before_work(capsys, no_solve, argv, fragments):
    _one_line_exit_2(capsys, argv, *fragments)


def test_a_preload_range_that_moves_the_mode_out_of_its_band_is_refused(capsys, no_solve):
    _one_line_exit_2(capsys, ["--track", "folds", "--over", "preload", "--range", "50:20000"], "--range", "band")


def test_track_json_below_the_cusp(tmp_path, capsys):
    """A real run on the reduced design: a force range well below bistability has no fold at
    either end: the public keys, no points, no cusp, exit 0, track.json and track.png written."""
    params = tmp_path / "reduced.toml"
    params.write_text(design_to_toml(REDUCED))
    out = tmp_path / "track"
    code = main(["hbm", "--params", str(params), "--modes", "1", "--harmonics", "3", "--reduction", "4",
                 "--track", "folds", "--range", "0.5:2", "--json", "--out", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(stdout)
    (track,) = data["tracks"]
    assert {"mode", "type", "over", "points", "cusp"} <= set(track)
    assert track["type"] == "fold" and track["over"] == "amplitude" and track["mode"] == 1
    assert track["points"] == [] and track["cusp"] is None and track["range"] == [0.5, 2.0]
    assert json.loads((out / "track.json").read_text())["tracks"][0]["type"] == "fold"
    assert (out / "track.png").stat().st_size > 0
