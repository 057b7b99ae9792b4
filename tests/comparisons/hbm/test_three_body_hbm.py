"""The harmonic balance on the three-body load share with axially elastic rollers
(``--roller-axial elastic``, ``ModelOptions.roller_axial``, :mod:`mbs_models.roller_bars`): the
share is the model's own equilibrium there (tests/mbs_models/test_roller_bars.py), so the HB
starts from it as it is; on rigid rollers it is still refused (the Exudyn commands too), with
the way to run it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from comparisons.cli.main import main
from comparisons.frf.spec import model_options, plan_run
from comparisons.hbm.solve import HBMSpec, run_hbm, sensor_rows
from comparisons.hbm.static_state import harmonic_balance_system
from mbs_models.contact_system import contact_system
from mbs_models.linear import build_linear_model
from tests.reduced import REDUCED

THREE_BODY = replace(REDUCED, load_share="three-body")
ELASTIC = (("roller_axial", "elastic"),)


def _model_and_rows(spec: HBMSpec):
    frf_spec = spec.frf_spec()
    plans, _ = plan_run(THREE_BODY, frf_spec)
    model = build_linear_model(THREE_BODY, replace(model_options(frf_spec), **dict(spec.model_changes)))
    return model, plans, sensor_rows(model, plans[-1], frf_spec.force_z_m)


def test_the_contact_system_carries_the_three_body_share_and_is_the_linear_model():
    """Every contact's law has its own side's preload (screw side and nut side differ, the nut
    sides those of the share), each roller is in axial balance under them, the system is
    started as it is (no error equilibrium), and linearised at q = 0 it is exactly the linear
    model with the elastic rollers: K_s + G^T diag(k_t) G = K."""
    spec = HBMSpec(model_changes=ELASTIC)
    model, _, rows = _model_and_rows(spec)
    assert model.roller_bars is not None and model.layout.roller_bar_dofs > 0
    system = contact_system(model, *rows)
    contacts = model.contacts
    count = contacts.count
    screw, nut = system.law.preload_n[:count], system.law.preload_n[count:]
    np.testing.assert_array_equal(screw, contacts.preload_n)
    np.testing.assert_array_equal(nut, contacts.nut_side_preload_n)
    assert np.max(np.abs(screw - nut)) > 1e-4 * np.max(screw)  # the sides differ (2.9e-4 on 5 threads)
    # each roller: the screw sides push it as hard along the axis as the nut sides hold it
    axial = np.abs(contacts.normals[:, 2])
    for roller in range(THREE_BODY.roller_count):
        on = contacts.roller_index == roller
        assert float(np.sum(axial[on] * screw[on])) == pytest.approx(float(np.sum(axial[on] * nut[on])), rel=1e-9)
    full, state = harmonic_balance_system(THREE_BODY, model, *rows, nominal=system)
    assert state is None and full is system
    _, k_full = model.reduced()
    g = system.gap_map
    tangent = np.concatenate([contacts.screw_tangent_n_per_m, contacts.nut_tangent_n_per_m])
    assembled = system.stiffness_matrix + g.T @ (tangent[:, None] * g)
    np.testing.assert_allclose(assembled, k_full, rtol=0.0, atol=1e-9 * np.max(np.abs(k_full)))


def test_a_small_force_peak_is_the_linear_mode_of_the_elastic_roller_model():
    """At a force far below contact loss the HB peak is the linear mode of the model with the
    elastic rollers (its eigenvalue nearest the plan's mode, which the plan takes from the
    preset's rigid-roller model; on this 5-thread design the two differ by 3e-8 only, the
    stretch's effect is tested in tests/mbs_models/test_roller_bars.py)."""
    from mbs_models.linear import solve_modes

    spec = HBMSpec(modes=1, amplitudes_n=(0.01,), harmonics=3, backbones=False, model_changes=ELASTIC)
    result = run_hbm(THREE_BODY, spec)
    (hb,) = result.branches
    plan = result.plans[0]
    assert hb.branch.completed and result.static_state is None
    model, _, _ = _model_and_rows(spec)
    frequencies = solve_modes(model, 16).frequencies_hz
    elastic_hz = float(frequencies[np.argmin(np.abs(frequencies - plan.linear_hz))])
    assert hb.branch.peak.frequency_hz == pytest.approx(elastic_hz, rel=1e-3)


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["hbm", "--load-share", "three-body"], "--roller-axial elastic"),
        (["frf", "--load-share", "three-body"], "--roller-axial elastic"),
        (["crosscheck", "--load-share", "three-body"], "--roller-axial elastic"),
        (["modes", "--roller-axial", "elastic"], "allowed form: roller (--form roller)"),
        (["hbm", "--roller-axial", "bendy"], "--roller-axial"),
    ],
)
def test_refusals_exit_2_with_one_line(capsys, argv, fragment):
    code = main(argv)
    _, err = capsys.readouterr()
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err
