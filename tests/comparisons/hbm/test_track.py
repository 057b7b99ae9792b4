"""Fold tracks of the PRSA (``prsa hbm --track``): the preload family, and the default
design's axial cusp against repeated branches (a second solver: the branch folds or not).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.frf.spec import model_options, plan_run
from comparisons.hbm.solve import HBMSpec, sensor_rows
from comparisons.hbm.track import TrackSpec, preloaded_system
from mbs_models.contact_system import contact_system, reduce_contact_system, tangent_matrices
from mbs_models.linear import build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.steady_state import frequency_response
from mbs_models.steady_state.tracking import amplitude_family, fold_curve


def _axial(reduction: int):
    design = PRSADesign()
    spec = HBMSpec()
    plans, _ = plan_run(design, spec.frf_spec())
    plan = next(p for p in plans if p.label == "axial")
    model = build_linear_model(design, model_options(spec.frf_spec()))
    b, c = sensor_rows(model, plan, spec.frf_spec().force_z_m)
    system = reduce_contact_system(contact_system(model, b, c), reduction).system
    return system, (2 * math.pi * plan.low_hz, 2 * math.pi * plan.high_hz), plan


def test_preloaded_system_balances_and_stiffens_as_hertz():
    """Preload x 2: still in balance at q = 0, every (pure Hertz) contact's tangent stiffness and
    damper x 2^(1/3) (k_t = 1.5 k delta0^0.5, delta0 = (F0 / k)^(2/3)), the dead preload x 2."""
    system, _, _ = _axial(4)
    law = system.law
    assert law.series_stiffness_n_per_m is None  # the default preset: Hertz without series compliance
    doubled = preloaded_system(system, 2.0)
    force, k_old, _ = system.contact_forces(np.zeros(system.coordinate_count))
    force2, k_new, _ = doubled.contact_forces(np.zeros(doubled.coordinate_count))
    np.testing.assert_allclose(force2, 2.0 * force, rtol=1e-12)
    np.testing.assert_allclose(k_new, 2.0 ** (1.0 / 3.0) * k_old, rtol=1e-12)
    np.testing.assert_allclose(doubled.law.damping_n_s_per_m, 2.0 ** (1.0 / 3.0) * law.damping_n_s_per_m, rtol=1e-12)
    residual, _ = doubled.static_residual(np.zeros(doubled.coordinate_count))
    assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(doubled.static_force_n)
    same = preloaded_system(system, 1.0)
    np.testing.assert_allclose(same.approach0_m, system.approach0_m, rtol=1e-12)
    # the axial mode stiffens: its tangent frequency rises with the preload
    k1, _ = tangent_matrices(system)
    k2, _ = tangent_matrices(doubled)
    import scipy.linalg

    w1 = scipy.linalg.eigh(k1, system.mass_matrix, eigvals_only=True)
    w2 = scipy.linalg.eigh(k2, system.mass_matrix, eigvals_only=True)
    assert np.all(w2 >= w1 * (1 - 1e-9))


def test_track_spec_refuses_bad_values():
    with pytest.raises(ValueError, match="track"):
        TrackSpec(kind="flips")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="over"):
        TrackSpec(over="speed")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="range"):
        TrackSpec(range_n=(5.0, 1.0))
    with pytest.raises(ValueError, match="points"):
        TrackSpec(points=1)


def _brackets_cusp(system, band, harmonics, cusp_n):
    """Repeated branches: none folds 3 % below the cusp force, one folds twice 3 % above."""
    below = frequency_response(system, 0.97 * cusp_n, band, harmonics, stability=False)
    above = frequency_response(system, 1.03 * cusp_n, band, harmonics, stability=False)
    assert below.completed and above.completed
    assert len(below.folds) == 0
    assert len(above.folds) == 2
    return above


def test_axial_cusp_of_the_default_design_on_a_small_reduction():
    """The default design's axial mode, one normal mode plus static corrections and H = 1
    (a default-suite size): the fold curve turns at a cusp that repeated branches bracket
    within +-3 %, at the frequency of the two folds 3 % above it within 0.5 % (they are born
    there; the locus leaves the cusp obliquely, so both may lie on one side of it)."""
    system, band, _ = _axial(1)
    curve = fold_curve(amplitude_family(system), band, (180.0, 250.0), harmonics=1)
    assert curve.cusp is not None and len(curve.points) >= 10 and curve.completed, curve.message
    assert curve.points[0].parameter == pytest.approx(250.0) and curve.points[-1].parameter == pytest.approx(250.0)
    above = _brackets_cusp(system, band, 1, curve.cusp.parameter)
    folds = [f.omega_rad_s for f in above.folds]
    assert curve.cusp.omega_rad_s == pytest.approx(float(np.mean(folds)), rel=5e-3)


@pytest.mark.slow
def test_axial_cusp_of_the_default_design_at_the_default_settings():
    """H = 5, reduction 10 (``prsa hbm``'s defaults), force 100-300 N: the cusp (measured 227.7 N
    at 759.8 Hz) bracketed by repeated branches within +-3 %, and the fold curve at 300 N at
    the folds of the 300 N branch (refined on the branch): the upper within 0.05 %, the lower
    one, where contacts open, within 0.2 %."""
    system, band, _ = _axial(10)
    start = frequency_response(system, 300.0, band, 5, stability=False)
    curve = fold_curve(amplitude_family(system), band, (100.0, 300.0), harmonics=5, start_branch=start)
    assert curve.cusp is not None and curve.completed, curve.message
    _brackets_cusp(system, band, 5, curve.cusp.parameter)
    low_end, high_end = sorted([curve.points[0].omega_rad_s, curve.points[-1].omega_rad_s])
    assert curve.points[0].parameter == pytest.approx(300.0) and curve.points[-1].parameter == pytest.approx(300.0)
    low_fold, high_fold = sorted(f.omega_rad_s for f in start.folds)
    assert high_end == pytest.approx(high_fold, rel=5e-4)  # the jump-down fold, contacts closed
    # the jump-up fold at 716 Hz lies where contacts open (a piecewise-smooth path): measured
    # 716.69 Hz on the fold curve against 716.12 Hz refined on the branch (0.08 %)
    assert low_end == pytest.approx(low_fold, rel=2e-3)
