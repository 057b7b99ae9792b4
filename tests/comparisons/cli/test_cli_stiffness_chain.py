"""``prsa stiffness`` with the three-body share, the tooth springs and the stiffness chain."""

from __future__ import annotations

import json

import pytest

from comparisons.cli.main import main
from mbs_models.load_share import three_body_from_design
from mbs_models.parameters import PRSADesign


def _run(capsys, *args: str) -> dict:
    assert main(["stiffness", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_three_body_keys(capsys, loading):
    d = _run(capsys, "--load-share", "three-body", "--loading", loading, "--axial-load", "5000")
    solved = three_body_from_design(PRSADesign(loading=loading), 5000.0)
    assert d["load_share"] == "three-body"
    assert d["screw_side_thread_loads_n"] == pytest.approx(list(solved.screw_side_thread_loads_n), rel=1e-12)
    assert d["nut_side_thread_loads_n"] == pytest.approx(list(solved.nut_side_thread_loads_n), rel=1e-12)
    assert sum(d["screw_side_thread_loads_n"]) == pytest.approx(5000.0, rel=1e-9)
    assert d["screw_side_load_ratio_max_to_mean"] > d["nut_side_load_ratio_max_to_mean"] > 1.0
    assert d["end_to_end_axial_stiffness_n_per_um"] == pytest.approx(solved.axial_stiffness_n_per_m * 1e-6, rel=1e-12)
    # the end-to-end path includes the bodies: softer than the threads' parallel sum
    assert d["end_to_end_axial_stiffness_n_per_um"] < d["assembly"]["axial_stiffness_n_per_um"]
    chain = d["stiffness_chain"]
    names = [link["name"] for link in chain["links"]]
    assert names == ["hertz_threads", "teeth", "screw_body", "roller_bodies", "nut_body", "screw_shaft",
                     "nut_to_face", "screw_support", "nut_support"]
    series = [link["stiffness_n_per_um"] for link in chain["links"] if link["in_series"]]
    total = 1.0 / (1.0 / chain["zone_n_per_um"] + sum(1.0 / k for k in series))
    assert chain["total"] == pytest.approx(total, rel=1e-12)


def test_uniform_and_elastic_keep_their_keys(capsys):
    for share in ("uniform", "elastic"):
        d = _run(capsys, "--load-share", share)
        assert "screw_side_thread_loads_n" not in d and "end_to_end_axial_stiffness_n_per_um" not in d
        assert "thread_loads_n" in d and "load_ratio_max_to_mean" in d and "stiffness_chain" in d


def test_opposed_flanks_pair_is_twice_a_single_flank(capsys):
    single = _run(capsys, "--axial-load", "5000")
    opposed = _run(capsys, "--axial-load", "5000", "--arrangement", "opposed-flanks", "--load-share", "three-body")
    assert opposed["assembly"]["axial_stiffness_n_per_um"] == pytest.approx(
        2.0 * single["assembly"]["axial_stiffness_n_per_um"], rel=1e-9)


@pytest.mark.parametrize("command", [["hbm"], ["frf"], ["crosscheck"]])
def test_nonlinear_commands_refuse_the_three_body_share_at_once(capsys, command):
    assert main([*command, "--load-share", "three-body"]) == 2
    err = capsys.readouterr().err
    assert "three-body" in err and "allowed there: load_share = uniform or elastic" in err
    assert len(err.strip().splitlines()) == 1
