"""Manufacturing errors as static gaps in the Exudyn model (:mod:`mbs_models.exudyn.error_gaps`).

The independent reference is the harmonic balance's static equilibrium with the same gaps
(:func:`mbs_models.error_equilibrium.solve_error_equilibrium`, Newton on the linear FE
model's coordinates, dead load): a second solver of the same equations on a second model
(Exudyn's elements, its static solver).  Reduced design (tests/reduced.py), roller form.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mbs_models import exudyn as em
from mbs_models.contact_system import contact_system
from mbs_models.error_equilibrium import (
    contact_row_gaps_m,
    error_contact_system,
    nonlinear_nominal_design,
    solve_error_equilibrium,
)
from mbs_models.linear import build_linear_model
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.options import ModelOptions
from tests.reduced import REDUCED


def _states(screw: str, errors: ManufacturingErrors) -> tuple[em.ErrorGapState, np.ndarray, np.ndarray]:
    """(Exudyn's state with the gaps, the HB equilibrium's forces, the nominal preload forces)."""
    design = dataclasses.replace(REDUCED, load_share="three-body", errors=errors)
    nominal = nonlinear_nominal_design(design)
    options = ModelOptions(form="roller", screw=screw)
    linear = build_linear_model(nominal, options)
    gaps = contact_row_gaps_m(design, linear)
    model = em.build_exudyn_model(nominal, options, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    state = em.solve_error_gaps(model, gaps)
    row = np.zeros(linear.mass.shape[0])
    row[linear.free[0]] = 1.0
    system = contact_system(linear, row, row)
    return state, solve_error_equilibrium(system, gaps).force_n, system.law.preload_n


@pytest.mark.parametrize("screw", ["beam", "reduced"])
def test_exudyn_static_state_with_errors_equals_the_harmonic_balance_equilibrium(screw: str) -> None:
    """Lead and pitch errors of a few µm move the contact forces by 8 %; Exudyn's static
    solve and the HB's Newton agree within 1e-8 of the largest force (measured 8e-9 beam,
    2.7e-9 reduced: the round-off floor of the static solver)."""
    errors = ManufacturingErrors(screw_lead_error_um=-1.0, nut_lead_error_um=0.5, roller_pitch_error_um=0.3)
    state, reference, preload = _states(screw, errors)
    assert np.max(np.abs(reference - preload)) > 0.05 * np.max(preload)  # the errors do move load
    assert np.max(np.abs(state.nominal_forces_n - preload)) < 1e-9 * np.max(preload)
    assert np.max(np.abs(state.forces_n - reference)) < 1e-8 * np.max(reference)
    assert state.open_contacts == 0 and len(state.newton_steps) == 4


def test_errors_that_open_contacts_open_the_same_ones_in_both_solvers() -> None:
    """A 60 µm screw lead error opens 44 of the 110 contacts: the same ones, forces within 1e-8."""
    errors = ManufacturingErrors(screw_lead_error_um=-60.0, nut_lead_error_um=0.5, roller_pitch_error_um=0.3)
    state, reference, _ = _states("beam", errors)
    assert state.open_contacts == int(np.count_nonzero(reference <= 0.0)) > 10
    assert np.array_equal(state.forces_n <= 0.0, reference <= 0.0)
    assert np.max(np.abs(state.forces_n - reference)) < 1e-8 * np.max(reference)


def test_zero_gaps_leave_the_preloaded_state_and_bad_input_is_refused() -> None:
    model = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", screw="reduced"), user_function="vectorized")
    with pytest.raises(ValueError, match="solve_preload"):
        em.solve_error_gaps(model, np.zeros(110))
    em.solve_preload(model, check_eigenvalues=False)
    before = model.contact_forces_n("initial")
    with pytest.raises(ValueError, match="gaps_m"):
        em.solve_error_gaps(model, np.zeros(3))
    with pytest.raises(ValueError, match="gaps_m"):
        em.solve_error_gaps(model, np.full(110, np.nan))
    with pytest.raises(ValueError, match="steps"):
        em.solve_error_gaps(model, np.zeros(110), steps=0)
    state = em.solve_error_gaps(model, np.zeros(110), steps=1)
    assert np.max(np.abs(state.forces_n - before)) < 1e-9 * np.max(before)  # one more Newton step: round-off (1.3e-12)
    linear = em.build_exudyn_model(REDUCED, ModelOptions(form="roller", screw="reduced"), contact_law="linear")
    with pytest.raises(ValueError, match="hertz"):
        em.solve_error_gaps(linear, np.zeros(110))


def test_the_assembled_preload_state_puts_the_exudyn_model_at_the_linear_models_state() -> None:
    """``preload_state``: on the physical preset's options (the design's bearing and housing,
    a load path in parallel with the threads) the rigid-body preload sends part of the dead
    preload through the supports; the assembled state has the share's contact forces (those of
    the linear model and the harmonic balance) to round-off.  Without such a loop (the study
    options) both states give the same contact forces."""
    from mbs_models.presets import get_preset

    physical = dataclasses.replace(get_preset("physical").options_for("roller"), screw="reduced")
    assert physical.preload_state == "assembled"
    forces = {}
    for state in ("rigid-body", "assembled"):
        model = em.build_exudyn_model(REDUCED, dataclasses.replace(physical, preload_state=state),
                                      user_function="vectorized")
        forces[state] = em.solve_preload(model, check_eigenvalues=False)
    share = np.asarray(forces["assembled"].expected_forces_n)
    lighter = 1.0 - float(np.sum(forces["rigid-body"].screw_side_forces_n)) / float(np.sum(forces["assembled"].screw_side_forces_n))
    assert lighter > 0.1  # measured 47 % on this 5-thread design, 18 % on Table 1
    for side in (forces["assembled"].screw_side_forces_n, forces["assembled"].nut_side_forces_n):
        assert np.max(np.abs(side - share[: side.size])) < 1e-9 * np.max(share)
    study = ModelOptions(form="roller", screw="reduced")
    plain = {}
    for state in ("rigid-body", "assembled"):
        model = em.build_exudyn_model(REDUCED, dataclasses.replace(study, preload_state=state), user_function="vectorized")
        em.solve_preload(model, check_eigenvalues=False)
        plain[state] = model.contact_forces_n("initial")
    assert np.max(np.abs(plain["rigid-body"] - plain["assembled"])) < 1e-9 * np.max(plain["assembled"])
    with pytest.raises(ValueError, match="preload_state"):
        ModelOptions(preload_state="floating")


@pytest.mark.parametrize("screw", ["reduced", "beam"])
def test_with_a_support_loop_the_dead_and_the_held_load_match_the_harmonic_balance(screw: str) -> None:
    """The physical preset's options (bearing and housing in parallel with the threads, the
    assembled preload): under the dead load the supports take 5.2 % of the 5 kN when the errors
    act (the contacts' axial force on the screw 4741.75 N); both solvers agree within 1e-7 of
    the largest force (measured 1.5e-8).  ``axial_load = "held"`` keeps the contacts at 5 kN with
    an extra force at the screw end equal to the harmonic balance's ``axial_load_correction_n``
    (measured 1490.927067784 against 1490.927067597 N) and the HB's forces within 1e-4 (1.3e-5:
    the reduced screw's basis for a load at its end); on the beam screw, whose support end is
    not among the contacts' coordinates, "held" is refused."""
    from mbs_models.presets import get_preset

    errors = ManufacturingErrors(screw_lead_error_um=-3.0, nut_lead_error_um=1.0, roller_pitch_error_um=0.3)
    design = dataclasses.replace(REDUCED, load_share="three-body", errors=errors)
    nominal = nonlinear_nominal_design(design)
    options = dataclasses.replace(get_preset("physical").options_for("roller"), screw=screw)
    linear = build_linear_model(nominal, options)
    gaps = contact_row_gaps_m(design, linear)
    row = np.zeros(linear.mass.shape[0])
    row[linear.free[0]] = 1.0
    system = contact_system(linear, row, row)
    model = em.build_exudyn_model(nominal, options, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    if screw == "beam":
        with pytest.raises(ValueError, match="held"):
            em.solve_error_gaps(model, gaps, axial_load="held")
    dead = em.solve_error_gaps(model, gaps, axial_load="dead")
    reference = solve_error_equilibrium(system, gaps)
    assert np.max(np.abs(dead.forces_n - reference.force_n)) < 1e-7 * np.max(reference.force_n)
    assert dead.screw_axial_force_n[1] < 0.97 * dead.screw_axial_force_n[0]
    if screw == "beam":
        return
    held_model = em.build_exudyn_model(nominal, options, user_function="vectorized")
    em.solve_preload(held_model, check_eigenvalues=False)
    held = em.solve_error_gaps(held_model, gaps, axial_load="held")
    forced = error_contact_system(design, linear, system).equilibrium
    assert abs(held.screw_axial_force_n[1] - held.screw_axial_force_n[0]) < 1e-8 * held.screw_axial_force_n[0]
    assert held.axial_load_correction_n == pytest.approx(forced.support_load_n, rel=1e-8)
    assert np.max(np.abs(held.forces_n - forced.force_n)) < 1e-4 * np.max(forced.force_n)


def test_a_failed_solve_restores_the_preloaded_state_and_a_model_takes_the_gaps_once() -> None:
    """Lead errors of -150/+150 µm leave no static equilibrium the continuation can reach
    (measured: none beyond 57 % of the gaps): RuntimeError saying so, the model back at its
    preloaded state (interference and contact forces as before).  A model that holds gaps
    refuses a second set; contact loss then counts only the contacts loaded at the static
    state (``loss_mask``)."""
    options = ModelOptions(form="roller", screw="reduced")
    for lead_um, succeeds in ((-150.0, False), (-60.0, True)):
        errors = ManufacturingErrors(screw_lead_error_um=lead_um, nut_lead_error_um=-lead_um if not succeeds else 0.5)
        design = dataclasses.replace(REDUCED, load_share="three-body", errors=errors)
        nominal = nonlinear_nominal_design(design)
        gaps = contact_row_gaps_m(design, build_linear_model(nominal, options))
        model = em.build_exudyn_model(nominal, options, user_function="vectorized")
        em.solve_preload(model, check_eigenvalues=False)
        before_g0 = model._vectorized.interference_m.copy()
        before = model.contact_forces_n("initial")
        if not succeeds:
            with pytest.raises(RuntimeError, match="back at its preloaded state"):
                em.solve_error_gaps(model, gaps, axial_load="held")
            assert np.array_equal(model._vectorized.interference_m, before_g0)
            assert np.max(np.abs(model.contact_forces_n("initial") - before)) < 1e-6 * np.max(before)  # 5.5e-8: solver tolerance
            assert model._state.error_gaps_m is None and model._state.loss_mask is None
            continue
        state = em.solve_error_gaps(model, gaps, axial_load="held")
        assert state.open_contacts > 10
        assert np.array_equal(model._state.loss_mask, state.forces_n > 0.0)
        with pytest.raises(ValueError, match="already holds error gaps"):
            em.solve_error_gaps(model, gaps)


def test_opposed_flanks_hold_their_zero_net_axial_load() -> None:
    """Opposed flanks: the two flanks' axial forces cancel (the design's axial load on the
    contacts is 0); the held load converges to it (tolerance scaled by the flanks' own axial
    forces, not by the zero target) with a negligible extra force."""
    options = ModelOptions(form="roller", screw="reduced", preload_arrangement="opposed-flanks")
    errors = ManufacturingErrors(screw_lead_error_um=-1.0, nut_lead_error_um=0.5)
    design = dataclasses.replace(REDUCED, load_share="three-body", errors=errors)
    nominal = nonlinear_nominal_design(design, "opposed-flanks")
    gaps = contact_row_gaps_m(design, build_linear_model(nominal, options))
    model = em.build_exudyn_model(nominal, options, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    state = em.solve_error_gaps(model, gaps, axial_load="held")
    assert abs(state.screw_axial_force_n[1]) < 1e-6 * REDUCED.axial_preload_n
    assert abs(state.axial_load_correction_n) < 1e-6 * REDUCED.axial_preload_n
    assert np.max(np.abs(state.forces_n - state.nominal_forces_n)) > 0.01 * np.max(state.nominal_forces_n)
