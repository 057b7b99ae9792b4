"""Helical phasing of the manufacturing errors (mbs_models.manufacturing_errors, ``phasing``):
a lead error read where each roller really meets the screw and the nut helix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_models.load_share import three_body_from_design
from mbs_models.manufacturing_errors import ManufacturingErrors, contact_gaps_m, lead_error_fraction
from mbs_models.parameters import PRSADesign

F = 5000.0
BASE = PRSADesign(load_share="three-body")
N, M, P = BASE.roller_count, BASE.threads_per_roller, BASE.thread_pitch_m


def gaps(errors: ManufacturingErrors, phasing: str):
    return contact_gaps_m(errors, roller_count=N, thread_count=M, pitch_m=P, contact_angle_rad=BASE.contact_angle_rad,
                          first_roller_angle_rad=BASE.first_roller_angle_rad, screw_starts=BASE.screw_starts,
                          nut_starts=BASE.nut_starts, phasing=phasing)


def solve(errors: ManufacturingErrors, phasing: str):
    gs, gn = gaps(errors, phasing)
    return three_body_from_design(BASE, F, screw_side_gap_m=gs, nut_side_gap_m=gn)


def hand_shift_m(i: int, starts: int) -> float:
    """The helix phase at roller i by hand: the N-start flank reaches the azimuth
    theta_i = theta_0 + 2 pi i / n at N P theta_i / (2 pi), wrapped into [-P/2, P/2)."""
    x = starts * (BASE.first_roller_angle_rad / (2 * math.pi) + i / N)
    return P * (x - math.floor(x + 0.5))


def test_a_lead_error_gains_the_rollers_helix_phase():
    e = ManufacturingErrors(screw_lead_error_um=6.0)
    off, hel = gaps(e, "off")[0][0], gaps(e, "helical")[0][0]
    s = math.sin(BASE.contact_angle_rad)
    for i in range(N):
        expected = -s * 6e-6 * hand_shift_m(i, BASE.screw_starts) / ((M - 1) * P)
        np.testing.assert_allclose(hel[i] - off[i], expected, rtol=0, atol=1e-18)
    # Table 1: N_s = 5, n = 11: every multiple of P/11 once, so the offsets are all different
    assert len({round(hand_shift_m(i, 5) / P * 11) for i in range(N)}) == N


def test_off_is_todays_mapping():
    e = ManufacturingErrors(screw_lead_error_um=3.0, nut_lead_error_um=-1.5)
    frac = np.arange(M) / (M - 1)
    np.testing.assert_array_equal(lead_error_fraction(M, np.zeros(N), 5, P, "off"), np.broadcast_to(frac, (N, M)))
    s = math.sin(BASE.contact_angle_rad)
    np.testing.assert_allclose(gaps(e, "off")[0][0], np.broadcast_to(-s * 3e-6 * frac, (N, M)), atol=1e-18)


def test_without_phasing_a_screw_lead_error_cannot_move_load_between_rollers():
    solved = solve(ManufacturingErrors(screw_lead_error_um=-8.0), "off")
    per_roller = solved.screw_side_normal_loads_n[0].sum(axis=1)
    np.testing.assert_allclose(per_roller, per_roller.mean(), rtol=1e-10)


def test_with_phasing_a_screw_lead_error_moves_load_between_rollers():
    solved = solve(ManufacturingErrors(screw_lead_error_um=-8.0), "helical")
    per_roller = solved.screw_side_normal_loads_n[0].sum(axis=1)
    spread = per_roller.max() / per_roller.mean() - 1.0
    assert spread > 1e-3
    # the most loaded roller is the one whose shifted threads meet the least opened flanks:
    # the error opens the flank in proportion to the height, so the lowest shift wins
    shifts = np.array([hand_shift_m(i, BASE.screw_starts) for i in range(N)])
    assert int(np.argmax(per_roller)) == int(np.argmin(shifts))


def test_equal_screw_and_nut_lead_errors_gain_only_a_rigid_float_of_each_roller():
    """With N_s = N_n the screw and the nut helix have the same phase at a roller, so
    the phasing adds the same offset to its screw and nut flanks: the roller floats
    axially by it and no thread load changes."""
    e = ManufacturingErrors(screw_lead_error_um=5.0, nut_lead_error_um=5.0)
    off, hel = solve(e, "off"), solve(e, "helical")
    scale = off.screw_side_normal_loads_n.max()
    for name in ("screw_side_normal_loads_n", "nut_side_normal_loads_n"):
        np.testing.assert_allclose(getattr(hel, name), getattr(off, name), rtol=0, atol=1e-9 * scale)


def test_a_measured_table_is_read_at_the_shifted_heights():
    ramp = tuple(4.0 * j / (M - 1) for j in range(M))
    table = gaps(ManufacturingErrors(screw_lead_deviation_um=ramp), "helical")[0][0]
    linear = gaps(ManufacturingErrors(screw_lead_error_um=4.0), "helical")[0][0]
    # between the first and the last thread the table is the line itself
    np.testing.assert_allclose(table[:, 1:-1], linear[:, 1:-1], rtol=0, atol=1e-18)


def test_unknown_phasing_is_refused():
    with pytest.raises(ValueError, match="phasing"):
        gaps(ManufacturingErrors(screw_lead_error_um=1.0), "spiral")


def test_the_models_read_the_errors_with_their_own_phasing():
    """``ModelOptions.phasing`` reaches the errors: with ``helical`` a screw lead error makes
    the rollers' preloads differ in the linear model's contacts; with ``off`` they are equal."""
    from dataclasses import replace

    from mbs_models.contacts import build_contacts
    from mbs_models.presets import get_preset

    design = replace(BASE, errors=ManufacturingErrors(screw_lead_error_um=-8.0))
    loads = {}
    for phasing in ("off", "helical"):
        options = replace(get_preset("physical").options_for(None), phasing=phasing)
        contacts = build_contacts(design, options)
        layout = design.contact_layout(options.phasing, options.preload_arrangement)
        if contacts.count != layout.roller_index.size:  # lumped contacts: skip the per-contact check
            pytest.skip("per-thread contacts needed")
        loads[phasing] = np.bincount(layout.roller_index, weights=contacts.preload_n, minlength=N)
    np.testing.assert_allclose(loads["off"], loads["off"].mean(), rtol=1e-9)
    assert loads["helical"].max() / loads["helical"].mean() > 1.0 + 1e-3
