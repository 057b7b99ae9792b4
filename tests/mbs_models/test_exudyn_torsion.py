"""The screw's torsion, the lead coupling and the drive in the Exudyn model (issue 22).

Reduced design (tests/reduced.py: 28 screw nodes, 110 contacts).  The references are
independent of the Exudyn model: the linear FE model with the same torsion and drive
(its own assembly of the lead coupling, :mod:`mbs_models.linear`), on the full beam or
on the reduced screw's basis, and for the driven rotation the linear model's static
response to a turned motor (its own solver) and the nut's equilibrium.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from mbs_models import exudyn as em
from mbs_models.drive import DriveTrain, lead_parameter_m, thread_leads_m
from mbs_models.exudyn.driven import driven_rotation, motor_angle_rad
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import EndSupport, ModelOptions
from mbs_models.screw_reduction import reduce_screw
from tests.reduced import MODES, REDUCED, linear_elastic_hz

BASE = ModelOptions(form="roller", beam_theory="exudyn-linear", supports="design")
CASES = {
    "torsion": BASE.with_(torsion=True),
    "screw-drive": BASE.with_(drive=DriveTrain()),
    "nut-drive": BASE.with_(drive=DriveTrain(driven="nut", end="right")),
}


def _exudyn_modes(options: ModelOptions, count: int = MODES) -> em.ExudynModes:
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    result = em.solve_preload(model)
    assert result.negative_eigenvalues == 0 and result.force_error < 1e-9
    return em.linearized_modes(model, count)


def _preloaded_hz(model: em.ExudynModel) -> np.ndarray:
    em.solve_preload(model)
    return em.linearized_modes(model, MODES).frequencies_hz


def _linear_labels(options: ModelOptions, count: int = MODES) -> list[str]:
    result = solve_modes(build_linear_model(REDUCED, options), count + 12)
    return [result.labels[i] for i in result.elastic[:count]]


@pytest.mark.parametrize("case", sorted(CASES))
def test_beam_screw_linearisation_is_the_linear_model_with_torsion_and_drive(case: str) -> None:
    """Exudyn's linearisation of the beam screw (torsion coordinate 4 unlocked, the lead
    in the gap map, the motor node) against the linear model's frequencies: measured
    max 4e-7 (the axial-torsional mode of the screw drive at 55 Hz included); the labels
    (``axial-torsional``, ``torsional`` by the linear model's rule) are the same."""
    options = CASES[case]
    expected = linear_elastic_hz(REDUCED, options)
    got = _exudyn_modes(options)
    assert np.allclose(got.frequencies_hz, expected, rtol=2e-6)
    assert got.labels == _linear_labels(options)


@pytest.mark.parametrize("case", sorted(CASES))
def test_reduced_screw_linearisation_is_the_linear_model_on_its_basis(case: str) -> None:
    """The reduced screw with its torsion modes: the linear model with the screw's DOF
    replaced by ``T eta`` and its torsion by ``T_t eta`` has the same frequencies (to
    round-off), and the full linear model's within the reduction error (measured 2.8e-5,
    the same as without torsion)."""
    options = CASES[case].with_(screw="reduced")
    model = em.build_exudyn_model(REDUCED, options, user_function="vectorized")
    em.solve_preload(model)
    got = em.linearized_modes(model, MODES).frequencies_hz
    screw = model.reduced_screw
    assert screw is not None and screw.torsion_basis is not None and screw.torsion_size > 0
    linear = build_linear_model(REDUCED, options)
    layout = linear.layout
    n, r = layout.screw_dofs, screw.size
    bodies = np.arange(n, layout.torsion_slice.start)
    rest = np.concatenate([bodies, np.arange(layout.torsion_slice.stop, layout.total)])  # bodies and the motor
    t = np.zeros((layout.total, r + rest.size))
    t[:n, :r] = screw.basis
    t[layout.torsion_slice, :r] = screw.torsion_basis
    t[rest, r + np.arange(rest.size)] = 1.0
    omega2 = scipy.linalg.eigh(t.T @ linear.stiffness @ t, t.T @ linear.mass @ t, eigvals_only=True)
    hz = np.sqrt(np.abs(omega2)) / (2 * np.pi)
    expected = hz[hz > 10.0][:MODES]
    assert np.allclose(got, expected, rtol=2e-6)
    assert np.allclose(got, linear_elastic_hz(REDUCED, options), rtol=1e-4)
    assert em.linearized_modes(model, MODES).labels == _linear_labels(options)
    linear_law = em.build_exudyn_model(REDUCED, options, contact_law="linear")  # the same gap map, linear springs
    assert np.allclose(_preloaded_hz(linear_law), expected, rtol=2e-6)


def test_the_default_reduced_screw_is_unchanged_by_the_torsion_code() -> None:
    """Without torsion the reduced screw has no torsion rows; with torsion its bending
    block is bit for bit the same and the torsion block holds the rigid rotation."""
    options = BASE.with_(screw="reduced")
    plain, twisted = reduce_screw(REDUCED, options), reduce_screw(REDUCED, options.with_(torsion=True))
    assert plain.torsion_basis is None and plain.torsion_size == 0
    r = plain.size
    assert np.array_equal(twisted.basis[:, :r], plain.basis) and not np.any(twisted.basis[:, r:])
    assert np.array_equal(twisted.stiffness[:r, :r], plain.stiffness)
    assert np.allclose(twisted.mass, np.eye(twisted.size), atol=1e-10)
    rigid = twisted.torsion_basis[:, r:][:, np.argmin(twisted.frequencies_hz[r:])]
    assert np.ptp(rigid) < 1e-9 * np.abs(rigid).max()  # a uniform rotation
    with pytest.raises(ValueError, match="no torsion"):
        plain.torsion_map(0.0)


def test_the_contacts_lead_coupling_is_the_helicoid_identity() -> None:
    """Turning the beam screw by phi (every node's coordinate 4) changes every screw-side
    approach by ``-h_s n_z phi``, as an axial displacement ``-h_s phi`` of the screw does."""
    model = em.build_exudyn_model(REDUCED, CASES["torsion"], user_function="vectorized")
    vectorized = model._vectorized
    h = lead_parameter_m(thread_leads_m(REDUCED)[0])
    q_turn, q_shift = np.zeros(model.ode2_size), np.zeros(model.ode2_size)
    for node in model.screw_nodes:
        start = model.mbs.GetNodeODE2Index(node)
        q_turn[start + 4] = 1e-3
        q_shift[start + 2] = -h * 1e-3
    screw_side = len(model.screw_side_contacts)
    turn = vectorized._g @ q_turn[vectorized.system_index]
    shift = vectorized._g @ q_shift[vectorized.system_index]
    normal_z = model.contacts.normals[:, 2]
    assert np.allclose(turn[:screw_side], -h * normal_z * 1e-3, rtol=1e-12)
    assert np.allclose(turn[:screw_side], shift[:screw_side], rtol=1e-12)


def test_what_is_not_there_is_refused() -> None:
    with pytest.raises(ValueError, match="torsion and drive need user_function = 'vectorized'"):
        em.build_exudyn_model(REDUCED, CASES["torsion"])  # the connectors' exact kinematics lack the lead
    with pytest.raises(ValueError, match="contact_law = 'linear' need screw = 'reduced'"):
        em.build_exudyn_model(REDUCED, CASES["torsion"], contact_law="linear")  # measured 0.28 % off: refused
    beam = em.build_exudyn_model(REDUCED, CASES["screw-drive"], user_function="vectorized")
    with pytest.raises(ValueError, match="needs screw = 'reduced'.*Tait-Bryan"):
        driven_rotation(beam, 10.0, 1e-3, 1e-4)
    nut = em.build_exudyn_model(REDUCED, CASES["nut-drive"].with_(screw="reduced"), user_function="vectorized")
    with pytest.raises(ValueError, match="allowed drive.driven = 'screw'"):
        driven_rotation(nut, 10.0, 1e-3, 1e-4)
    plain = em.build_exudyn_model(REDUCED, BASE.with_(screw="reduced"), user_function="vectorized")
    with pytest.raises(ValueError, match="needs a drive"):
        driven_rotation(plain, 10.0, 1e-3, 1e-4)


def test_motor_angle_ramp_is_smooth_and_continuous() -> None:
    speed, ramp = 20.0, 0.01
    eps = 1e-9
    assert motor_angle_rad(0.0, speed, ramp) == 0.0
    assert motor_angle_rad(ramp - eps, speed, ramp) == pytest.approx(motor_angle_rad(ramp + eps, speed, ramp), abs=1e-7)
    rate = (motor_angle_rad(ramp + 1e-6, speed, ramp) - motor_angle_rad(ramp - 1e-6, speed, ramp)) / 2e-6
    assert rate == pytest.approx(speed, rel=1e-6)


#: The driven rotation's actuator: the reduced screw pinned axially at the left end, the
#: motor at the left end, the nut a rigid body held against rotation by its mount and
#: axially only by a soft housing spring (1e4 N/m: 42 N after two revolutions).
DRIVEN = ModelOptions(form="roller", beam_theory="exudyn-linear", screw="reduced", nut="rigid",
                      left_end=EndSupport("pinned"), nut_housing_axial_stiffness_n_per_m=1e4, drive=DriveTrain())


def test_the_nut_advances_one_lead_per_revolution_less_the_elastic_deflection() -> None:
    """10 rev/s after a 20 ms smooth start, for 2.1 revolutions (3 s).

    Independent reference: the linear FE model (full beam, its own lead coupling) turned
    statically by the motor angle with the motor held: ``u = -K_ff^-1 K_fm phi``, whose
    nut advance per radian is ``-h_s (1 - 3.7e-5)``: the drive train's elastic
    deflection under the housing's load.  Measured: the Exudyn nut within 2e-10 m of it
    (4.2 mm travel, 1.6e-7 m elastic part); without the elastic part 1.6e-7 m off.  The
    nut is in quasi-static equilibrium: the nut-side contacts' axial force change equals
    the housing spring's force (within 0.05 N of 44 N: the vibration the start leaves,
    undamped), and its mount takes the reaction torque ``h_n F``.  Nothing slips by construction (normal contacts only,
    module docstring of mbs_models.exudyn.driven): this proves the lead coupling through
    a large rotation and the elastic chain, not a rolling model."""
    model = em.build_exudyn_model(REDUCED, DRIVEN, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    speed, ramp = 2 * math.pi * 10.0, 0.02
    result = driven_rotation(model, speed, 0.23, 1e-4, ramp_s=ramp, output_every=10)
    assert result.completed, result.message
    lead = thread_leads_m(REDUCED)[0]
    # reference: the linear model's static response to the motor angle
    linear = build_linear_model(REDUCED, DRIVEN)
    motor = linear.layout.motor_index
    free = np.setdiff1d(linear.free, [motor])
    response = -np.linalg.solve(linear.stiffness[np.ix_(free, free)], linear.stiffness[free, motor])
    per_rad = response[np.searchsorted(free, linear.layout.nut_slice.start + 2)]
    assert per_rad / (-lead / (2 * math.pi)) - 1.0 == pytest.approx(-3.7e-5, rel=0.05)
    after = result.time_s > ramp + 0.01  # past the start
    revolutions = result.motor_angle_rad / (2 * math.pi)
    assert revolutions[-1] > 2.0
    error = result.nut_axial_m - per_rad * result.motor_angle_rad
    assert np.max(np.abs(error[after])) < 1e-9
    assert abs(result.nut_axial_m[-1] + revolutions[-1] * lead) > 1e-7  # the elastic part is resolved
    # the rollers' spin is the deviation from ideal rolling: none (the two sides' lead
    # torques cancel); the nut's mount takes the reaction torque h_n F of the axial load
    assert np.max(np.abs(result.roller_spin_rad)) < 1e-12
    h_nut = lead_parameter_m(thread_leads_m(REDUCED)[2])
    reaction = h_nut * 1e4 * np.abs(result.nut_axial_m) / DRIVEN.mount_spin_stiffness_n_m_per_rad
    assert np.allclose(np.abs(result.nut_spin_rad[after]), reaction[after], rtol=2e-3)
    # the nut's equilibrium: the nut-side contacts carry the housing spring's force
    nut_side = slice(len(model.screw_side_contacts), None)
    normal_z = model.contacts.normals[:, 2]
    axial = (result.contact_forces_n[:, nut_side] - result.contact_forces_n[0, nut_side]) @ normal_z
    housing = 1e4 * result.nut_axial_m
    assert np.max(np.abs(axial[after] - housing[after])) < 0.05  # N, of up to 44 N: the start's undamped vibration
    assert np.all(result.contact_forces_n > 0.0)


@pytest.mark.slow
def test_constant_speed_shows_no_roller_pass_excitation() -> None:
    """What the model shows at 10 rev/s (0.65 s, 20 s wall): no content at the roller pass
    frequency (n f_c at the nut, n (f_s - f_c) at the screw, f_c = f_s r_s / (r_s + r_n)) or
    its second harmonic in the nut's axial motion and a contact force -- the contact
    points are fixed in space on axisymmetric bodies (docs/exudyn.md says what excitation
    would need).  Measured: <= 7e-16 m and 8e-11 N (of 128 N); the bounds 1e-12 m and
    1e-6 N leave room for the start's leftover, not for a real excitation."""
    model = em.build_exudyn_model(REDUCED, DRIVEN, user_function="vectorized")
    em.solve_preload(model, check_eigenvalues=False)
    f_screw = 10.0
    result = driven_rotation(model, 2 * math.pi * f_screw, 0.65, 1e-4, ramp_s=0.05, output_every=5)
    assert result.completed, result.message
    keep = result.time_s >= 0.15
    t = result.time_s[keep]
    f_carrier = f_screw * REDUCED.screw_radius_m / (REDUCED.screw_radius_m + REDUCED.nut_radius_m)
    n = REDUCED.roller_count
    frequencies = np.array([n * f_carrier, 2 * n * f_carrier, n * (f_screw - f_carrier)])

    def amplitudes(x: np.ndarray) -> np.ndarray:
        x = x - np.polyval(np.polyfit(t, x, 1), t)
        window = np.hanning(x.size)
        spectrum = 2 * np.abs(np.fft.rfft(x * window)) / window.sum()
        f = np.fft.rfftfreq(x.size, t[1] - t[0])
        return np.array([spectrum[np.abs(f - fr) <= 2.0].max() for fr in frequencies])

    assert np.all(amplitudes(result.nut_axial_m[keep]) < 1e-12)
    assert np.all(amplitudes(result.contact_forces_n[keep, 0]) < 1e-6)
