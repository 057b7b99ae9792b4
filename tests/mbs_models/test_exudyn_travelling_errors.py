"""The excitation that rotation brings: errors read along each contact's path (issue 22).

Reduced design (tests/reduced.py), the driven-rotation actuator of
tests/mbs_models/test_exudyn_torsion.py (``DRIVEN``).  References independent of the
time integration:

* the static error mapping :func:`mbs_models.error_equilibrium.contact_row_gaps_m` (the
  harmonic balance's), for the gaps at ``phi = 0`` and, with the eccentricity's angle
  turned by the kinematic azimuth, at any angle;
* the kinematics (:func:`contact_laws.friction.roller_screw_kinematics`): the lines'
  frequencies;
* the quasi-static response: the linearised preloaded model's static solve
  ``K dq = G^T diag(k_t) g(phi)`` with the motor held (a linear solve, no inertia, no
  Hertz nonlinearity; its K is the linear FE model's on the reduced basis,
  test_exudyn_torsion.py), at every recorded angle.

At 10 rev/s the lines (<= 82.5 Hz) lie far below the first mode with the motor held
(514 Hz), so the run is quasi-static to ``(f / f_1)^2`` < 3 %.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mbs_models import exudyn as em
from mbs_models.error_equilibrium import contact_row_gaps_m
from mbs_models.exudyn.driven import DrivenRotationResult, driven_rotation
from mbs_models.exudyn.tangent import _linearize
from mbs_models.exudyn.travelling_errors import LocalDefect, TravellingErrors, pass_frequencies_hz, travelling_errors
from mbs_models.manufacturing_errors import ManufacturingErrors
from tests.mbs_models.test_exudyn_torsion import DRIVEN
from tests.reduced import REDUCED

SPEED_HZ = 10.0
RAMP_S = 0.05
#: analysis window: 3 carrier and 5 relative revolutions at 10 rev/s, so every line
#: (k 3.75 Hz, k 6.25 Hz) sits on a bin of 1.25 Hz; 640 samples (step 1.25 ms: 17 steps per
#: passage of the defect below)
WINDOW_S, SAMPLES = 0.8, 640
STEP_S = WINDOW_S / SAMPLES
DURATION_S = RAMP_S + 0.02 + WINDOW_S
NUT_DEFECT = LocalDefect("nut", 2e-7, 0.0, 0.5)
ECCENTRIC = ManufacturingErrors(screw_eccentricity_um=1.0, screw_eccentricity_angle_deg=20.0)
ALL_ERRORS = ManufacturingErrors(
    screw_eccentricity_um=2.0, screw_eccentricity_angle_deg=30.0, nut_eccentricity_um=1.0,
    nut_eccentricity_angle_deg=-50.0, screw_start_offsets_um=(1.0, 0.0, -2.0, 0.0, 0.5),
    nut_start_offsets_um=(0.0, 1.0, 0.0, 0.0, -1.0), screw_lead_error_um=3.0,
    roller_index_error_deg=tuple(np.linspace(-1.0, 1.0, 11)),
)


def _model() -> em.ExudynModel:
    model = em.build_exudyn_model(REDUCED, DRIVEN, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    return model


def _run(model: em.ExudynModel, **errors: object) -> DrivenRotationResult:
    result = driven_rotation(model, 2 * math.pi * SPEED_HZ, DURATION_S, STEP_S, ramp_s=RAMP_S, **errors)  # type: ignore[arg-type]
    assert result.completed, result.message
    return result


def _quasi_static(model: em.ExudynModel, travelling: TravellingErrors, angles_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(nut axial displacement (K,), contact forces (K, C)) of the linearised model's static
    response to the errors' gaps at each screw angle, the motor held, from phi = 0."""
    _, k, free = _linearize(model)
    mbs = model.mbs
    motor = mbs.GetNodeODE2Index(model.motor_node)
    keep = free != motor
    vectorized = model._vectorized
    g = np.zeros((vectorized.coefficient.size, model.ode2_size))
    g[:, vectorized.system_index] = vectorized.gap_map.toarray()
    _, k_t, _ = vectorized.hertz.evaluate(vectorized.interference_m, None)
    gaps = np.stack([travelling.gaps_m(float(a)) for a in angles_rad])
    gaps -= gaps[0]
    dq = np.zeros((angles_rad.size, model.ode2_size))
    dq[:, free[keep]] = np.linalg.solve(k[np.ix_(keep, keep)], (g.T @ (k_t[:, None] * gaps.T))[free[keep]]).T
    forces = k_t * (dq @ g.T - gaps)
    return dq[:, mbs.GetNodeODE2Index(model.nut_node) + 2], forces


def _spectrum(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies [Hz], single-sided amplitudes) over the analysis window (rectangular:
    every line sits on a bin)."""
    x = np.asarray(x)[-SAMPLES:]
    return np.fft.rfftfreq(SAMPLES, STEP_S), 2.0 * np.abs(np.fft.rfft(x - x.mean(), axis=0)) / SAMPLES


def _at(frequencies: np.ndarray, spectrum: np.ndarray, f_hz: float) -> float:
    return float(spectrum[int(np.argmin(np.abs(frequencies - f_hz)))])


@pytest.fixture(scope="module")
def runs() -> dict[str, object]:
    """One model; the nominal run, a nut defect and an eccentric screw (about 1.7 s each)."""
    model = _model()
    nominal = _run(model)
    defect = _run(model, defects=[NUT_DEFECT])
    eccentric = _run(model, errors=ECCENTRIC)
    return {"model": model, "nominal": nominal, "defect": defect, "eccentric": eccentric}


def test_the_gaps_at_zero_angle_are_the_static_mapping_and_the_errors_travel() -> None:
    """At phi = 0 every error's gap equals the static mapping (round-off); at phi the
    eccentricities are the static mapping with their angle turned back by the azimuth
    the body moved under the rollers: the screw by ``(r_c - 1) phi``, the nut by ``r_c phi``
    (``r_c = r_s / (2 (r_s + r_r))`` = 0.375)."""
    model = _model()
    travelling = travelling_errors(model, ALL_ERRORS)
    static = contact_row_gaps_m(dataclasses.replace(REDUCED, errors=ALL_ERRORS), model)
    assert np.max(np.abs(static)) > 1e-6
    assert np.allclose(travelling.gaps_m(0.0), static, rtol=0.0, atol=1e-18)
    ratio = REDUCED.screw_radius_m / (2.0 * (REDUCED.screw_radius_m + REDUCED.roller_radius_m))
    assert travelling.ratio == pytest.approx(ratio, rel=1e-12)
    phi = 1.234
    for body, turned in (("screw", (ratio - 1.0) * phi), ("nut", ratio * phi)):
        errors = ManufacturingErrors(**{f"{body}_eccentricity_um": 2.0, f"{body}_eccentricity_angle_deg": 30.0})
        moved = dataclasses.replace(errors, **{f"{body}_eccentricity_angle_deg": 30.0 - math.degrees(turned)})
        expected = contact_row_gaps_m(dataclasses.replace(REDUCED, errors=moved), model)
        assert np.allclose(travelling_errors(model, errors).gaps_m(phi), expected, rtol=0.0, atol=1e-18)
    # a defect at the nut's azimuth 0: roller 0 (theta_0 = 0) sits on it at phi = 0, roller 1 when the
    # carrier has turned back by 2 pi / n; it closes the nut sides only, by its height
    bump = travelling_errors(model, None, [NUT_DEFECT])
    count = model.contacts.count
    at_zero = bump.gaps_m(0.0)
    assert np.allclose(at_zero[count:][model.contacts.roller_index == 0], -NUT_DEFECT.height_m, rtol=1e-12)
    assert not np.any(at_zero[:count]) and np.count_nonzero(at_zero) == np.count_nonzero(model.contacts.roller_index == 0)
    back = bump.gaps_m(-2 * math.pi / REDUCED.roller_count / ratio)
    assert np.allclose(back[count:][model.contacts.roller_index == 1], -NUT_DEFECT.height_m, rtol=1e-9)


def test_without_errors_the_run_is_the_nominal_one_and_the_model_is_restored() -> None:
    """No errors: the nominal code path, the same run bit for bit.  A time-varying
    interference that returns the nominal one gives the same forces and Jacobian bit for bit
    (the contacts' time input is inert); after a
    run with errors the model is back at its preloaded state (the next nominal run is the
    same bit for bit)."""
    model = _model()
    short = dict(speed_rad_per_s=2 * math.pi * SPEED_HZ, duration_s=0.02, time_step_s=5e-4, ramp_s=0.01)
    first = driven_rotation(model, **short)
    zero = driven_rotation(model, **short, errors=ManufacturingErrors(), defects=())
    assert zero.error_gaps_m is None
    vectorized = model._vectorized
    nominal = vectorized.interference_m.copy()
    size = model.ode2_size
    q = np.random.default_rng(1).normal(0.0, 1e-7, size)[vectorized.system_index]
    v = np.random.default_rng(2).normal(0.0, 1e-4, size)[vectorized.system_index]
    plain = vectorized.force_function(model.mbs, 0.1, 0, q, v)
    plain_jacobian = vectorized.jacobian_matrix(q, v, 1.0, 0.0).toarray()
    vectorized.interference_function = lambda _t: nominal
    try:
        timed = vectorized.force_function(model.mbs, 0.1, 0, q, v)
        vectorized.jacobian_function(model.mbs, 0.1, 0, q, v, 1.0, 0.0)
        timed_jacobian = vectorized.jacobian_matrix(q, v, 1.0, 0.0).toarray()
    finally:
        vectorized.interference_function = None
    assert np.array_equal(plain, timed) and np.array_equal(plain_jacobian, timed_jacobian)
    with_errors = driven_rotation(model, **short, defects=[NUT_DEFECT])
    assert with_errors.completed and np.any(with_errors.error_gaps_m)
    assert np.array_equal(model._vectorized.interference_m, nominal)
    again = driven_rotation(model, **short)
    for other in (zero, again):
        assert np.array_equal(other.nut_axial_m, first.nut_axial_m)
        assert np.array_equal(other.contact_forces_n, first.contact_forces_n)


def test_a_nut_defect_gives_the_roller_pass_lines_with_the_quasi_static_amplitudes(runs: dict[str, object]) -> None:
    """A 0.2 um bump on the nut (0.5 rad wide) at 10 rev/s: each roller passes it at
    f_c = 3.75 Hz, the 11 rollers at n f_c = 41.25 Hz.  The nut's axial motion (the run
    minus the nominal run) has its largest line at 41.25 Hz and the next at 82.5 Hz (on
    their bins, 1.25 Hz wide), and the carrier harmonics that are not multiples of n
    cancel (measured 5e-6 of the pass line); every contact's force is periodic in the
    carrier revolution (off the carrier harmonics < 0.3 % of its largest line).
    Amplitudes against the quasi-static response: measured 0.3 % (41.25 Hz), 1.2 %
    (82.5 Hz) -- the Hertz nonlinearity (0.2 um on 5.5 um) and the dynamic
    amplification; the time series within 0.4 % of its range."""
    model, nominal, defect = runs["model"], runs["nominal"], runs["defect"]
    lines = pass_frequencies_hz(REDUCED, SPEED_HZ)
    f_c, n = lines["carrier"], REDUCED.roller_count
    assert lines["nut_pass"] == pytest.approx(41.25, rel=1e-12)
    nut = defect.nut_axial_m - nominal.nut_axial_m
    f, amplitude = _spectrum(nut)
    order = np.argsort(amplitude)[::-1]
    assert f[order[0]] == pytest.approx(n * f_c, abs=0.5 * (f[1] - f[0]))
    assert f[order[1]] == pytest.approx(2 * n * f_c, abs=0.5 * (f[1] - f[0]))
    line = _at(f, amplitude, n * f_c)
    others = [_at(f, amplitude, k * f_c) for k in range(1, 3 * n) if k % n]
    assert max(others) < 1e-3 * line
    # each contact meets the defect once per carrier revolution: its force is periodic in 1 / f_c
    force = defect.contact_forces_n - nominal.contact_forces_n
    _, per_contact = _spectrum(force)
    harmonic = np.abs(f / f_c - np.round(f / f_c)) < 1e-9
    assert np.max(per_contact[~harmonic]) < 1e-2 * np.max(per_contact[harmonic])
    expected, _ = _quasi_static(model, travelling_errors(model, None, [NUT_DEFECT]), defect.motor_angle_rad)
    _, predicted = _spectrum(expected)
    for k in (1, 2):
        assert _at(f, amplitude, k * n * f_c) == pytest.approx(_at(f, predicted, k * n * f_c), rel=0.02 * k)
    window = slice(-SAMPLES, None)
    assert np.max(np.abs(nut - expected)[window]) < 0.01 * np.ptp(expected[window])


def test_an_eccentric_screw_moves_each_roller_at_the_relative_frequency_and_cancels_axially(runs: dict[str, object]) -> None:
    """A 1 um screw eccentricity: each contact sees a sinusoid at f_s - f_c = 6.25 Hz
    (its largest line; amplitudes as the quasi-static response's, measured up to 0.09 N,
    within 0.7 % of the largest: the Hertz nonlinearity of a 0.35 um closure), but over 11 equally spaced rollers the first harmonic cancels in the axial
    direction: the nut-side contacts' total axial force at 6.25 Hz is < 1e-6 of the sum
    of the contacts' amplitudes (measured 4e-10), the nut's axial motion < 1e-13 m (3e-16) (a nonlinear line at
    n (f_s - f_c) is of order (c / delta)^n: not visible)."""
    model, nominal, eccentric = runs["model"], runs["nominal"], runs["eccentric"]
    lines = pass_frequencies_hz(REDUCED, SPEED_HZ)
    relative = lines["screw_relative"]
    count = model.contacts.count
    change = eccentric.contact_forces_n - nominal.contact_forces_n
    f, amplitude = _spectrum(change)
    peak = f[np.argmax(amplitude, axis=0)]
    assert np.all(np.abs(peak - relative) < 0.5 * (f[1] - f[0]))
    _, expected = _quasi_static(model, travelling_errors(model, ECCENTRIC), eccentric.motor_angle_rad)
    _, predicted = _spectrum(expected)
    at = int(np.argmin(np.abs(f - relative)))
    assert np.max(np.abs(amplitude[at] - predicted[at])) < 0.02 * np.max(predicted[at])
    normal_z = model.contacts.normals[:, 2]
    _, axial = _spectrum(change[:, count:] @ normal_z)
    assert _at(f, axial, relative) < 1e-6 * float(np.sum(amplitude[at, count:] * np.abs(normal_z)))
    _, nut = _spectrum(eccentric.nut_axial_m - nominal.nut_axial_m)
    assert _at(f, nut, relative) < 1e-13


def test_a_screw_defect_gives_the_screw_pass_lines(runs: dict[str, object]) -> None:
    """A bump on the screw passes each roller at f_s - f_c = 6.25 Hz, the rollers at
    n (f_s - f_c) = 68.75 Hz: the nut's axial lines at 68.75 and 137.5 Hz, amplitudes as
    the quasi-static response's within 2 % (measured 0.4 %, 1.4 %)."""
    model, nominal = runs["model"], runs["nominal"]
    defect = LocalDefect("screw", 2e-7, 1.0, 0.5)
    run = _run(model, defects=[defect])
    lines = pass_frequencies_hz(REDUCED, SPEED_HZ)
    nut = run.nut_axial_m - nominal.nut_axial_m
    f, amplitude = _spectrum(nut)
    order = np.argsort(amplitude)[::-1]
    assert f[order[0]] == pytest.approx(lines["screw_pass"], abs=0.5 * (f[1] - f[0]))
    assert f[order[1]] == pytest.approx(2 * lines["screw_pass"], abs=0.5 * (f[1] - f[0]))
    expected, _ = _quasi_static(model, travelling_errors(model, None, [defect]), run.motor_angle_rad)
    _, predicted = _spectrum(expected)
    for k in (1, 2):
        f_k = k * lines["screw_pass"]
        assert _at(f, amplitude, f_k) == pytest.approx(_at(f, predicted, f_k), rel=0.02)
