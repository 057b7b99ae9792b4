"""``prsa stiffness --load-share``, ``prsa study preload`` and the physics options: JSON and bad input."""

import json
import math

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.studies.parameter_study import parameter_study, study_arrays
from mbs_models import PRSADesign


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("loading", ["same-side", "opposite-side"])
def test_stiffness_elastic_share_json(capsys, loading):
    code, out, _ = run(capsys, "stiffness", "--load-share", "elastic", "--loading", loading, "--json")
    assert code == 0
    data = json.loads(out)
    loads = np.array(data["thread_loads_n"])
    design = PRSADesign()
    assert loads.size == design.threads_per_roller
    axial = design.roller_count * math.sin(design.contact_angle_rad) * loads.sum()
    assert abs(axial / data["assembly"]["axial_load_n"] - 1.0) < 1e-9
    assert data["load_ratio_max_to_mean"] == pytest.approx(loads.max() / loads.mean(), rel=1e-12)
    assert data["load_ratio_max_to_mean"] > 1.2 and loads[0] == loads.max()  # the loaded end carries most
    assert data["load_share"] == "elastic" and data["loading"] == loading
    # Hertz k_t ~ Q^(1/3) is concave: the uneven share is slightly softer axially (Jensen)
    code, out, _ = run(capsys, "stiffness", "--json")
    uniform = json.loads(out)
    assert uniform["load_ratio_max_to_mean"] == pytest.approx(1.0, abs=1e-12)
    assert data["assembly"]["axial_stiffness_n_per_um"] < uniform["assembly"]["axial_stiffness_n_per_um"]


def test_stiffness_opposed_flanks_doubles(capsys):
    code, out, _ = run(capsys, "stiffness", "--json")
    single = json.loads(out)["assembly"]
    code, out, _ = run(capsys, "stiffness", "--arrangement", "opposed-flanks", "--json")
    opposed = json.loads(out)["assembly"]
    assert code == 0
    assert opposed["axial_stiffness_n_per_um"] == pytest.approx(2 * single["axial_stiffness_n_per_um"], rel=1e-12)


def test_preload_study_rows_and_cube_root_law(capsys):
    """Uniform share: every thread is a Hertz contact at Q = F / (n m sin b), so the
    axial stiffness follows K ~ F^(1/3) (delta ~ Q^(2/3), Hertz)."""
    code, out, _ = run(capsys, "study", "preload", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["parameter"] == "preload" and data["unit"] == "kN" and data["load_share"] == "uniform"
    rows = data["rows"]
    assert {"value", "series_stiffness_n_per_um", "axial_stiffness_n_per_um", "f1_hz", "f2_hz", "labels"} <= set(rows[0])
    values = np.array([r["value"] for r in rows])
    assert values[0] == 1.0 and values[-1] == 20.0
    k = np.array([r["axial_stiffness_n_per_um"] for r in rows])
    reference = k[values == 5.0][0] * (values / 5.0) ** (1 / 3)
    assert np.max(np.abs(k / reference - 1.0)) < 0.01
    f2 = np.array([r["f2_hz"] for r in rows])
    assert np.all(np.diff(f2) > 0)


def test_preload_study_elastic_share():
    uniform = study_arrays(parameter_study("preload", "study-calibrated", values=(2.0, 10.0)))
    elastic_table = parameter_study("preload", "study-calibrated", PRSADesign(load_share="elastic"), values=(2.0, 10.0))
    elastic = study_arrays(elastic_table)
    assert elastic_table.load_share == "elastic"
    assert np.all(elastic["axial_stiffness_n_per_m"] < uniform["axial_stiffness_n_per_m"])
    ratios = [r.load_ratio_max_to_mean for r in elastic_table.rows]
    assert ratios[1] > ratios[0] > 1.0  # stiffer threads at a higher load concentrate more
    # the calibrated model's own (kappa-scaled) threads share almost uniformly: f2 barely moves
    assert elastic["f2_hz"] == pytest.approx(uniform["f2_hz"], rel=0.01)


def test_physics_options_reach_the_model(capsys):
    code, out, _ = run(capsys, "modes", "--preset", "study-calibrated", "--phasing", "helical", "--n", "6", "--json")
    assert code == 0
    data = json.loads(out)
    f = data["frequencies_hz"]
    assert f[1] / f[0] - 1 > 1e-5  # the swing pair splits with phasing
    assert data["energy_fractions"]["axial"][0] > 1e-8


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["study", "preload", "--preload", "0"], "--preload = 0 is out of range; allowed (0, inf) N"),
        (["modes", "--preload", "-5"], "--preload = -5 is out of range; allowed (0, inf) N"),
        (["stiffness", "--load-share", "half"], "invalid choice: 'half' (choose from 'uniform', 'elastic', 'three-body')"),
        (["study", "preload", "--loading", "top"], "invalid choice: 'top' (choose from 'same-side', 'opposite-side')"),
        (["modes", "--arrangement", "both"], "invalid choice: 'both' (choose from 'single-flank', 'opposed-flanks')"),
        (["modes", "--compliance", "outside"], "invalid choice: 'outside' (choose from 'in-hertz', 'series')"),
        (["modes", "--preset", "study", "--compliance", "series"], "compliance = 'series' needs stiffness_scale < 1"),
        (["stiffness", "--load-share", "elastic", "--arrangement", "opposed-flanks"], "--load-share elastic needs --arrangement single-flank"),
    ],
)
def test_bad_physics_input_exits_2_with_the_range(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err and "Traceback" not in err


def test_bad_preload_and_share_in_a_params_file(capsys, tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("axial_preload_n = 0\n")
    code, _, err = run(capsys, "stiffness", "--params", str(path))
    assert code == 2 and "axial_preload_n = 0 N is out of range; allowed [0.001, 1e+08] N" in err
    path.write_text('load_share = "lumpy"\n')
    code, _, err = run(capsys, "study", "preload", "--params", str(path))
    assert code == 2 and "load_share = 'lumpy' is unknown; allowed uniform, elastic, three-body" in err
