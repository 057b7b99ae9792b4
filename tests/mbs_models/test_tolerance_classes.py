"""Tolerance classes (mbs_models.tolerance_classes): the mapping and the seeded sampling."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.tolerance_classes import (
    LIMIT_IN_SIGMA,
    TOLERANCE_CLASSES,
    class_table,
    get_tolerance_class,
    sample_errors,
)

D = PRSADesign()
LENGTH = D.threads_per_roller * D.thread_pitch_m


def draw(name: str, seed: int, index: int):
    return sample_errors(get_tolerance_class(name), seed=seed, index=index, roller_count=D.roller_count,
                         thread_count=D.threads_per_roller, pitch_m=D.thread_pitch_m, screw_starts=D.screw_starts,
                         nut_starts=D.nut_starts)


def test_the_classes_and_their_iso_values():
    assert list(TOLERANCE_CLASSES) == ["G0", "G1", "G3", "G5"]
    g5 = get_tolerance_class("G5")
    assert (g5.iso_grade, g5.v_300p_um, g5.v_2pi_p_um, g5.e_p_um) == (5, 23.0, 8.0, 23.0)
    # the 300-mm variation scaled to the 30 mm engaged length
    assert g5.lead_limit_um(LENGTH) == pytest.approx(2.3)
    assert g5.start_offset_limit_um == 4.0
    # tighter classes, smaller deviations
    limits = [c.lead_limit_um(LENGTH) for c in TOLERANCE_CLASSES.values()]
    assert limits == sorted(limits)
    table = class_table(LENGTH)
    assert {row["name"] for row in table} == set(TOLERANCE_CLASSES)
    assert all("lead_deviation_limit_um" in row and "v_2pi_p_um" in row for row in table)


def test_an_unknown_class_names_the_allowed_ones():
    with pytest.raises(ParameterError) as info:
        get_tolerance_class("C5", "--class")
    assert info.value.key == "--class" and "G0, G1, G3, G5" in str(info.value)


def test_same_seed_same_sample_whatever_the_order():
    a = [draw("G3", 11, k) for k in range(5)]
    b = [draw("G3", 11, k) for k in reversed(range(5))][::-1]
    assert a == b
    assert draw("G3", 11, 0) != draw("G3", 12, 0)
    assert draw("G3", 11, 0) != draw("G3", 11, 1)


def test_the_draws_stay_within_the_class_and_have_its_sigma():
    c = get_tolerance_class("G5")
    lead, start = c.lead_limit_um(LENGTH), c.start_offset_limit_um
    rows = [draw("G5", 3, k) for k in range(400)]
    leads = np.array([[e.screw_lead_error_um, e.nut_lead_error_um, *e.roller_pitch_error_um] for e in rows])
    starts = np.array([[*e.screw_start_offsets_um, *e.nut_start_offsets_um] for e in rows])
    assert np.abs(leads).max() <= lead and np.abs(starts).max() <= start
    assert leads.std() == pytest.approx(lead / LIMIT_IN_SIGMA, rel=0.1)  # truncation at 3 sigma: ~1.3 % lower
    assert starts.std() == pytest.approx(start / LIMIT_IN_SIGMA, rel=0.1)
    assert abs(leads.mean()) < 0.1 * lead
    # not sampled: offsets, index errors and eccentricities
    assert all(e.roller_flank_offset_um == () and e.roller_index_error_deg == () and e.screw_eccentricity_um == 0.0
               for e in rows)


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_a_bad_seed_is_refused(seed):
    with pytest.raises(ParameterError):
        draw("G1", seed, 0)
