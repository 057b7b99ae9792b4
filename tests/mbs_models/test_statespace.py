"""The state-space model: the FE model exactly at full order, its poles the eigenvalues, the
reduced order's stated errors, the files and python-control."""

from __future__ import annotations

import math
import numpy as np
import pytest
import scipy.io
import scipy.linalg

from mbs_models.drive import DriveTrain
from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import DampingSpec, EndSupport
from mbs_models.parameters import PRSADesign
from mbs_models.presets import get_preset
from mbs_models.receptance import direct_receptance
from mbs_models.statespace import build_state_space, modal_basis, reduction_errors, signal_map

INPUTS = ("motor-torque", "axial-force", "screw-force")
OUTPUTS = ("nut-position", "motor-angle", "screw-angle", "screw-position")


@pytest.fixture(scope="module")
def actuator():
    """The physical preset driven at z = 0 (screw in its thrust bearing, nut on its housing:
    no rigid-body mode)."""
    model = build_linear_model(PRSADesign(), get_preset("physical").options_for(None, drive=DriveTrain()))
    return model, modal_basis(model)


def test_full_order_is_the_fe_receptance_at_every_frequency(actuator):
    model, basis = actuator
    ss = build_state_space(model, INPUTS, OUTPUTS, None, basis)
    assert ss.full_order and ss.states == 2 * model.dof_count and not np.any(ss.d)
    freqs = np.concatenate([[0.0], np.geomspace(1.0, 3e4, 30)])
    h = ss.frequency_response(freqs)
    worst = 0.0
    for j, name_in in enumerate(INPUTS):
        for i, name_out in enumerate(OUTPUTS):
            ref = direct_receptance(model, freqs, signal_map(model, name_in), signal_map(model, name_out))
            error = np.abs(h[:, i, j] - ref)
            # relative to |H|, or to 1e-3 of the pair's peak near a transfer function's exact
            # zero (a nut force reaches the screw end only through the threads, which hold no
            # static force while the motor may turn: 1e-18 m/N at DC, where the modal sum's
            # cancellation leaves 2e-10 of the peak)
            scale = np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref)))
            worst = max(worst, float(np.max(error / scale)))
    assert worst < 1e-6  # measured 2.3e-7


def test_velocity_outputs_are_i_w_times_the_displacements(actuator):
    model, basis = actuator
    ss = build_state_space(model, ("motor-torque",), ("motor-angle", "motor-speed", "nut-position", "nut-velocity"),
                           None, basis)
    f = np.array([10.0, 300.0, 4000.0])
    h = ss.frequency_response(f)
    assert np.allclose(h[:, 1, 0], 2j * math.pi * f * h[:, 0, 0], rtol=1e-10)
    assert np.allclose(h[:, 3, 0], 2j * math.pi * f * h[:, 2, 0], rtol=1e-10)


def test_poles_are_the_eigenvalues():
    """Undamped: the poles are +- i w_r of the eigen-solver.  Damped (the preset's Rayleigh and
    contact damping, not proportional): the eigenvalues of the first-order form of
    ``M q'' + C q' + K q`` in physical coordinates (a coarser model, 5 lumped contacts)."""
    design = PRSADesign()
    options = get_preset("physical").options_for(None, drive=DriveTrain()).at_contact_fidelity(5)
    undamped = build_linear_model(design, options.with_(damping=DampingSpec()))
    ss = build_state_space(undamped, ("motor-torque",), ("motor-angle",))
    poles = ss.poles()
    assert np.max(np.abs(poles.real)) < 1e-6 * np.max(np.abs(poles))
    modes = solve_modes(undamped, 20)
    upper = np.sort(poles.imag[poles.imag > 0]) / (2 * math.pi)
    assert np.allclose(upper[:20], modes.frequencies_hz, rtol=1e-9)

    damped = build_linear_model(design, options)
    m, k = damped.reduced()
    c = damped.reduced_damping()
    n = m.shape[0]
    first_order = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    reference = scipy.linalg.eigvals(first_order)
    ours = build_state_space(damped, ("motor-torque",), ("motor-angle",)).poles()
    key = lambda p: (round(abs(p), 3), p.imag)  # noqa: E731
    low_ref = sorted(reference[np.abs(reference) < 2 * math.pi * 2e4], key=key)
    low_ours = sorted(ours[np.abs(ours) < 2 * math.pi * 2e4], key=key)
    assert len(low_ref) == len(low_ours) > 10
    assert np.allclose(low_ours, low_ref, rtol=1e-7)


def test_reduced_order_states_its_errors(actuator):
    model, basis = actuator
    full = build_state_space(model, ("motor-torque", "axial-force"), ("nut-position", "motor-angle"), None, basis)
    errors = []
    for n in (2, 4, 8):
        reduced = build_state_space(model, full.input_names, full.output_names, n, basis)
        assert reduced.order == n and reduced.states == 2 * n and not reduced.full_order
        report = reduction_errors(full, reduced)
        assert report["dc_hz"] == 0.0 and report["rigid_body_modes"] == 0
        assert report["dc_relative_error"] < 1e-12  # the static correction is exact at DC
        edge = report["band_edge_hz"]
        assert edge == pytest.approx(reduced.modal_frequencies_hz.max())
        h, h_r = full.frequency_response(edge)[0], reduced.frequency_response(edge)[0]
        assert report["band_edge_relative_error"] == pytest.approx(np.max(np.abs(h_r - h) / np.abs(h)))
        # at one fixed frequency the error falls as modes are added
        errors.append(float(np.max(np.abs(reduced.frequency_response(1000.0) - full.frequency_response(1000.0))
                                    / np.abs(full.frequency_response(1000.0)))))
    assert errors[0] > errors[1] > errors[2]


def test_rigid_body_mode_and_its_dc():
    """The screw free to roll through the nut (the study's free ends): a rigid-body mode;
    "DC" is then 1e-3 of the lowest elastic frequency."""
    model = build_linear_model(PRSADesign(), get_preset("study-calibrated").options_for(None, nut="rigid",
                                                                                        drive=DriveTrain()))
    full = build_state_space(model, ("motor-torque",), ("motor-angle",))
    reduced = build_state_space(model, ("motor-torque",), ("motor-angle",), 3)
    report = reduction_errors(full, reduced)
    assert report["rigid_body_modes"] == 1 and report["dc_hz"] > 0.0
    assert np.count_nonzero(np.abs(full.poles()) < 1e-6) >= 1


def test_files_and_python_control(actuator, tmp_path):
    model, basis = actuator
    ss = build_state_space(model, ("motor-torque", "axial-force"), ("nut-position", "motor-angle"), 4, basis)
    npz = np.load(ss.save(tmp_path / "actuator.npz"))
    assert np.array_equal(npz["A"], ss.a) and np.array_equal(npz["D"], ss.d)
    assert list(npz["input_names"]) == ["motor-torque", "axial-force"] and list(npz["output_units"]) == ["m", "rad"]
    mat = scipy.io.loadmat(ss.save(tmp_path / "actuator.mat"))
    assert np.allclose(mat["B"], ss.b) and mat["C"].shape == ss.c.shape
    with pytest.raises(ValueError, match="allowed .npz, .mat"):
        ss.save(tmp_path / "actuator.txt")
    control = pytest.importorskip("control")
    sys = ss.to_control()
    assert list(sys.input_labels) == ["motor-torque", "axial-force"]
    w = 2 * math.pi * 700.0
    assert np.allclose(np.asarray(sys(1j * w)), ss.frequency_response(700.0)[0], rtol=1e-9)
    assert isinstance(sys, control.StateSpace)


@pytest.mark.parametrize("inputs, outputs, modes, fragment", [
    (("torque",), ("motor-angle",), None, "allowed motor-torque, axial-force, screw-force"),
    (("motor-torque",), ("angle",), None, "allowed nut-position"),
    ((), ("motor-angle",), None, "no inputs given"),
    (("motor-torque",), ("motor-angle",), 0, "allowed integers [1,"),
    (("motor-torque",), ("motor-angle",), 10**6, "allowed integers [1,"),
])
def test_bad_signals_and_orders(actuator, inputs, outputs, modes, fragment):
    model, basis = actuator
    with pytest.raises(ValueError) as info:
        build_state_space(model, inputs, outputs, modes, basis)
    assert fragment in str(info.value)


def test_signals_the_model_lacks():
    model = build_linear_model(PRSADesign(), get_preset("study-calibrated").options)
    with pytest.raises(ValueError, match="needs a drive"):
        build_state_space(model, ("motor-torque",), ("screw-position",))
    with pytest.raises(ValueError, match="needs the nut as a body"):
        build_state_space(model, ("screw-force",), ("nut-position",))
    pinned = build_linear_model(PRSADesign(), get_preset("study-calibrated").options_for(
        None, nut="rigid", left_end=EndSupport("pinned"), drive=DriveTrain()))
    with pytest.raises(ValueError, match="the supports fix the DOF"):
        build_state_space(pinned, ("screw-force",), ("motor-angle",))
