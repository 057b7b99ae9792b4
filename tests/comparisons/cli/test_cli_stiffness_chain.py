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


# -- the three-body geometry options (--nut-held-at, --nut-contacts, --roller-rocking) ----------
@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_fe_geometry_options_solve_the_share_and_chain_with_them(capsys, loading):
    """The three options reach the share and the chain: the JSON equals the three-body model
    solved with them (and differs from the zone model's), and says which geometry it used."""
    from mbs_models.stiffness_chain import stiffness_chain

    geometry = {"nut_held_at": "face", "nut_contacts": "line-of-action", "roller_rocking": "free"}
    d = _run(capsys, "--load-share", "three-body", "--loading", loading, "--axial-load", "5000",
             "--nut-held-at", "face", "--nut-contacts", "line-of-action", "--roller-rocking", "free")
    design = PRSADesign(loading=loading, load_share="three-body")
    solved = three_body_from_design(design, 5000.0, **geometry)
    assert d["three_body_geometry"] == geometry
    assert d["screw_side_thread_loads_n"] == pytest.approx(list(solved.screw_side_thread_loads_n), rel=1e-12)
    assert d["end_to_end_axial_stiffness_n_per_um"] == pytest.approx(solved.axial_stiffness_n_per_m * 1e-6, rel=1e-12)
    chain = stiffness_chain(design, 5000.0, **geometry)
    assert d["stiffness_chain"]["total"] == pytest.approx(chain.total_n_per_m * 1e-6, rel=1e-12)
    zone = three_body_from_design(design, 5000.0)
    assert abs(solved.axial_stiffness_n_per_m / zone.axial_stiffness_n_per_m - 1.0) > 0.05  # 16 % / 10 % softer
    default = _run(capsys, "--load-share", "three-body", "--loading", loading, "--axial-load", "5000")
    assert default["three_body_geometry"] == {"nut_held_at": "end-thread", "nut_contacts": "at-threads",
                                              "roller_rocking": "held"}


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--nut-held-at", "face"], "allowed only with --load-share three-body"),
        (["--load-share", "three-body", "--nut-contacts", "line-of-action"], "needs nut_held_at = 'face'"),
        (["--load-share", "three-body", "--arrangement", "opposed-flanks", "--nut-held-at", "face",
          "--nut-contacts", "line-of-action"], "allowed nut_contacts = 'at-threads'"),
        (["--load-share", "three-body", "--roller-rocking", "loose"], "--roller-rocking"),
    ],
)
def test_geometry_options_refused_with_one_line(capsys, argv, fragment):
    code = main(["stiffness", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err
