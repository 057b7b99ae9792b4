"""Manufacturing errors in the harmonic balance (:mod:`mbs_models.error_equilibrium`): the
static equilibrium of the nonlinear model with its errors as gaps, and the system re-centred
there.

References: zero errors give the nominal system itself; a per-roller flank offset is a rigid
motion of the roller (no load moves); the equilibrium residual; a contact opened by its gap
carries nothing and the axial load is kept; and an independent solve of the same static
problem (``scipy.optimize.root`` on a residual written out here, finite-difference Jacobian,
started from the linearised solution instead of the continuation).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize

from comparisons.frf.spec import model_options, plan_run
from comparisons.hbm.solve import HBMSpec, sensor_rows
from comparisons.hbm.static_state import harmonic_balance_system
from mbs_models.contact_system import contact_system
from mbs_models.contacts import THREE_BODY_NONLINEAR_REFUSAL, nonlinear_model_refusal
from mbs_models.error_equilibrium import (
    EQUILIBRIUM_RESIDUAL_TOLERANCE,
    ErrorEquilibriumFailure,
    check_loaded,
    contact_row_gaps_m,
    nonlinear_nominal_design,
    recentred_system,
    screw_axial_translation,
    solve_error_equilibrium,
)
from mbs_models.linear import build_linear_model
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameters import PRSADesign

#: Errors of a G3-G5 size (µm): lead, pitch and a start offset of the 5-start screw.
ERRORS = ManufacturingErrors(screw_lead_error_um=2.0, nut_lead_error_um=-1.5, roller_pitch_error_um=0.6,
                             screw_start_offsets_um=(0.0, 0.8, -0.5, 0.3, 0.0))


class Case:
    """The physical preset's nominal model (physical Hertz threads, tooth springs in series:
    an approach of about 1 µm, so µm errors matter) and its axial-mode contact system."""

    def __init__(self) -> None:
        spec = HBMSpec(preset="physical")
        self.frf_spec = spec.frf_spec()
        self.options = model_options(self.frf_spec)
        self.design = PRSADesign(load_share="three-body", errors=ERRORS)
        self.nominal_design = nonlinear_nominal_design(self.design, self.options.preload_arrangement)
        self.model = build_linear_model(self.nominal_design, self.options)
        plans, _ = plan_run(self.nominal_design, self.frf_spec)
        self.plan = plans[-1]
        self.rows = sensor_rows(self.model, self.plan, self.frf_spec.force_z_m)
        self.system = contact_system(self.model, *self.rows)
        self.d = screw_axial_translation(self.model)
        self.load_row = (np.array([0.0, 0.0, 1.0]) @ self.model.point_map(0.0))[self.model.free]

    def solve(self, gaps: np.ndarray, held: bool = True):
        if not held:
            return solve_error_equilibrium(self.system, gaps)
        return solve_error_equilibrium(self.system, gaps, axial_translation=self.d, load_point_row=self.load_row)

    def axial_load_n(self, force: np.ndarray) -> float:
        """The contacts' axial force on the screw, ``d^T G^T F``."""
        return float(self.d @ (self.system.gap_map.T @ force))


@pytest.fixture(scope="module")
def case() -> Case:
    return Case()


def test_the_nominal_design_of_a_three_body_design_is_the_two_bar_share_without_errors(case):
    assert case.nominal_design.load_share == "elastic" and case.nominal_design.errors.is_zero
    assert case.nominal_design.loading == case.design.loading
    assert nonlinear_nominal_design(PRSADesign()) == PRSADesign()  # a uniform design stays as it is
    opposed = nonlinear_nominal_design(case.design, "opposed-flanks")
    assert opposed.load_share == "uniform"  # no two-bar share with opposed flanks


def test_zero_errors_give_the_nominal_system_to_round_off(case):
    gaps = np.zeros(case.system.contact_count)
    eq = case.solve(gaps)
    assert np.all(eq.q_m == 0.0) and eq.steps >= 1 and eq.open_count == 0
    again = recentred_system(case.system, eq)
    s = case.system
    for name in ("mass_matrix", "damping_matrix", "stiffness_matrix", "gap_map", "excitation_shape", "output_row"):
        assert np.array_equal(getattr(again, name), getattr(s, name)), name
    assert np.allclose(again.approach0_m, s.approach0_m, rtol=1e-14, atol=0.0)
    assert np.allclose(again.static_force_n, s.static_force_n, rtol=1e-12, atol=1e-12 * np.abs(s.static_force_n).max())
    assert np.allclose(again.law.preload_n, s.law.preload_n, rtol=1e-12, atol=0.0)
    assert np.allclose(again.law.damping_n_s_per_m, s.law.damping_n_s_per_m, rtol=1e-12, atol=0.0)
    assert np.array_equal(again.law.stiffness_coefficient_n_per_m1p5, s.law.stiffness_coefficient_n_per_m1p5)
    # and a design without errors takes the share's own system: the default HB is unchanged
    default = PRSADesign()
    model = build_linear_model(default, model_options(HBMSpec().frf_spec()))
    b, c = np.zeros(model.layout.total), np.zeros(model.layout.total)
    b[2] = c[2] = 1.0  # the axial force and response at the first screw node
    system, state = harmonic_balance_system(default, model, b, c)
    reference = contact_system(model, b, c)
    assert state is None and np.array_equal(system.static_force_n, reference.static_force_n)
    assert np.array_equal(system.approach0_m, reference.approach0_m)


def test_the_harmonic_balance_takes_three_body_designs_and_errors_and_exudyn_does_not(case):
    assert nonlinear_model_refusal(case.design, error_gaps=True) is None
    assert nonlinear_model_refusal(case.design) == THREE_BODY_NONLINEAR_REFUSAL
    # without errors the HB would be the two-bar share itself: refused, not silently run on another share
    plain = replace(case.design, errors=ManufacturingErrors())
    assert nonlinear_model_refusal(plain, error_gaps=True).startswith(THREE_BODY_NONLINEAR_REFUSAL)
    assert nonlinear_model_refusal(PRSADesign(), error_gaps=True) is None


def test_a_roller_flank_offset_is_a_rigid_motion_and_moves_no_load(case):
    """``roller_flank_offset_um`` moves a roller's whole thread: the roller moves along the
    contact normal, which no carrier spring holds, and no contact force changes."""
    offsets = (0.0, 0.8, 0.0, -0.6, 0.0, 0.0, 0.0, 1.2, 0.0, 0.0, 0.0)
    design = replace(case.design, errors=ManufacturingErrors(roller_flank_offset_um=offsets))
    gaps = contact_row_gaps_m(design, case.model)
    assert np.abs(gaps).max() > 0.3e-6  # the offsets are real gaps, of the size of the approach
    eq = case.solve(gaps)
    nominal = case.system.law.preload_n
    assert np.abs(eq.force_n - nominal).max() <= 1e-9 * nominal.max()
    # the roller moved by -offset along the normal (n . u_r = -sin(b) a_r), its contacts' approaches restored
    beta = case.design.contact_angle_rad
    lay = case.model.layout
    full = np.zeros(lay.total)
    full[case.model.free] = eq.q_m
    normal = case.model.contacts.normals[case.model.contacts.roller_index == 1][0]
    assert full[lay.roller_slice(1)][:3] @ normal == pytest.approx(-math.sin(beta) * 0.8e-6, rel=1e-6)


def test_the_errors_equilibrium_residual_and_load(case):
    gaps = contact_row_gaps_m(case.design, case.model)
    eq = case.solve(gaps)
    assert eq.relative_residual <= EQUILIBRIUM_RESIDUAL_TOLERANCE
    # its own residual, recomputed here: K_s q + G^T F(delta0 - g + G q) = f_ext + dP b
    s = case.system
    force = s.law.force_n(s.approach0_m - gaps + s.gap_map @ eq.q_m)
    residual = s.stiffness_matrix @ eq.q_m + s.gap_map.T @ force - s.static_force_n - eq.support_load_n * case.load_row
    assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(s.static_force_n)
    # the load is force-controlled: the contacts carry the design's axial load
    assert case.axial_load_n(eq.force_n) == pytest.approx(case.axial_load_n(s.law.preload_n), rel=1e-9)
    assert case.axial_load_n(s.law.preload_n) == pytest.approx(case.design.axial_preload_n, rel=1e-12)
    # the errors move load, and by the sign convention: an interference (gap < 0) loads a
    # contact more, a clearance less (the rollers' rigid motion takes up their mean)
    change = eq.force_n - s.law.preload_n
    assert np.abs(change).max() > 0.1 * s.law.preload_n.max()
    n = case.model.contacts.count
    for side in (slice(0, n), slice(n, 2 * n)):
        assert np.corrcoef(change[side], -gaps[side])[0, 1] > 0.95
    # re-centred: q = 0 balances exactly, every downstream solver starts from there
    again = recentred_system(s, eq)
    r, _ = again.static_residual(np.zeros(again.coordinate_count))
    assert np.linalg.norm(r) <= 1e-12 * np.linalg.norm(again.static_force_n)
    # under the dead load alone the supports take part of the change (why the load is held)
    dead = case.solve(gaps, held=False)
    assert abs(case.axial_load_n(dead.force_n) - case.design.axial_preload_n) > 1e-3 * case.design.axial_preload_n


def test_a_contact_with_a_gap_beyond_its_approach_carries_nothing_and_the_load_is_kept(case):
    s = case.system
    n = case.model.contacts.count
    k = int(np.flatnonzero((case.model.contacts.roller_index == 3) & (case.model.contacts.group_index == 7))[0])
    gaps = np.zeros(s.contact_count)
    gaps[k] = 2.0 * s.approach0_m[k]  # the screw side of roller 3's 8th thread group
    eq = case.solve(gaps)
    assert eq.force_n[k] == 0.0 and not eq.closed[k] and eq.open_count == 1
    assert eq.smallest_open_clearance_m > 0.0
    assert case.axial_load_n(eq.force_n) == pytest.approx(case.design.axial_preload_n, rel=1e-9)
    # its load went to the neighbours: the same roller's other screw-side contacts carry more
    same_roller = np.flatnonzero(case.model.contacts.roller_index == 3)
    others = same_roller[same_roller != k]
    assert eq.force_n[others].sum() > s.law.preload_n[others].sum()
    # the re-centred system leaves the open contact out
    again = recentred_system(s, eq)
    assert again.contact_count == s.contact_count - 1 and np.all(again.approach0_m > 0.0)
    assert n == s.contact_count // 2


def test_the_equilibrium_against_an_independent_root_finder(case):
    """scipy.optimize.root (MINPACK hybrd, finite-difference Jacobian) on the force-controlled
    static problem written out here, started from the linearised solution."""
    s = case.system
    gaps = contact_row_gaps_m(case.design, case.model)
    eq = case.solve(gaps)
    scale_f = np.linalg.norm(s.static_force_n)
    _, k_t, _ = s.contact_forces(np.zeros(s.coordinate_count))
    tangent = s.stiffness_matrix + s.gap_map.T @ (k_t[:, None] * s.gap_map)
    q_lin = np.linalg.solve(tangent, s.gap_map.T @ (k_t * gaps))  # the linearised response to the gaps
    scale_q = np.abs(q_lin).max()
    r_count = s.coordinate_count
    axial0 = case.d @ s.static_force_n

    def fun(x):
        q, dp = x[:r_count] * scale_q, x[r_count] * scale_f
        force = s.law.force_n(s.approach0_m - gaps + s.gap_map @ q)
        r = s.stiffness_matrix @ q + s.gap_map.T @ force - s.static_force_n - dp * case.load_row
        return np.concatenate([r, [case.d @ (s.gap_map.T @ force) - axial0]]) / scale_f

    solved = scipy.optimize.root(fun, np.concatenate([q_lin / scale_q, [0.0]]), method="hybr",
                                 options={"xtol": 1e-13, "maxfev": 200 * (r_count + 1)})
    assert solved.success, solved.message
    q = solved.x[:r_count] * scale_q
    force = s.law.force_n(s.approach0_m - gaps + s.gap_map @ q)
    assert np.abs(force - eq.force_n).max() <= 1e-6 * eq.force_n.max()
    assert solved.x[r_count] * scale_f == pytest.approx(eq.support_load_n, rel=1e-5, abs=1e-6 * scale_f)


def test_errors_that_unload_a_roller_fail_with_the_reason(case):
    """Gaps beyond the approach on both sides of every thread of roller 3: it floats along the
    normal (no carrier spring holds it there), and there is no equilibrium with it."""
    s = case.system
    rows = np.concatenate([case.model.contacts.roller_index] * 2) == 3
    gaps = np.where(rows, 3.0 * s.approach0_m, 0.0)
    with pytest.raises(ErrorEquilibriumFailure, match="no static equilibrium with the manufacturing errors"):
        check_loaded(case.model, case.solve(gaps))
    # the nominal state passes the check
    check_loaded(case.model, case.solve(np.zeros(s.contact_count)))


def test_gap_rows_follow_the_contact_layout(case):
    """Screw-side rows then nut-side rows; a lumped spring takes the mean gap of its threads."""
    from mbs_models.load_share import design_contact_gaps_m
    from mbs_models.mesh import thread_groups

    gaps = contact_row_gaps_m(case.design, case.model)
    screw, nut = design_contact_gaps_m(case.design)
    contacts = case.model.contacts
    groups = thread_groups(case.design.threads_per_roller, case.options.lumped_contacts)
    k = 40
    members = groups[contacts.group_index[k]]
    assert gaps[k] == pytest.approx(screw[0, contacts.roller_index[k], members].mean(), abs=1e-18)
    assert gaps[contacts.count + k] == pytest.approx(nut[0, contacts.roller_index[k], members].mean(), abs=1e-18)
