"""Close a position loop on the roller-screw actuator's state-space model.

The actuator: the default design (Table 1) with the ``physical`` preset (the screw in
its thrust bearing at z = 0, rollers and nut as bodies), driven at z = 0 by a motor of
1e-4 kg m^2 through a 1e4 N m/rad coupling, and the nut attached to a compliant load
of 1 N/um (the nut housing's axial stiffness; ``docs/actuator.md``).  The plant is
motor torque -> motor angle (the encoder); the controller a lead compensator with an
integrator and a second-order roll-off,

    C(s) = K (1 + w_i / s) (1 + s / w_z) / (1 + s / w_p) / (1 + 2 z s / w_f + s^2 / w_f^2),

tuned for a crossover at ``CROSSOVER_HZ``.  The loop is evaluated on a reduced model
(the lowest ``MODES`` modes the signals see, with the static correction of the others),
whose error against the full order is printed at a few frequencies; the script prints the
crossover, the phase and gain margins, the closed-loop -3 dB bandwidth and the nut's
motion per motor radian.  With python-control installed (``pip install '.[control]'``)
it also prints python-control's margins as a cross-check.

Run:  python examples/position_loop.py
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mbs_models.drive import DriveTrain, lead_parameter_m, thread_leads_m
from mbs_models.linear import build_linear_model
from mbs_models.parameters import PRSADesign
from mbs_models.presets import get_preset
from mbs_models.statespace import build_state_space, modal_basis

CROSSOVER_HZ = 40.0
MODES = 8
ANALYSIS_BAND_HZ = (0.5, 5000.0)


def controller(s: np.ndarray, gain: float, wc: float) -> np.ndarray:
    """Integrator, lead (phase maximum at wc) and a second-order roll-off at 10 wc."""
    wi, wz, wp, wf, zf = wc / 8.0, wc / 3.0, 3.0 * wc, 10.0 * wc, 0.5
    return gain * (1.0 + wi / s) * (1.0 + s / wz) / (1.0 + s / wp) / (1.0 + 2.0 * zf * s / wf + (s / wf) ** 2)


def margins(freq_hz: np.ndarray, loop: np.ndarray) -> dict[str, float]:
    """Gain crossover and phase margin, phase crossover and gain margin of an open loop
    L(i w) sampled on ``freq_hz``: the first downward crossing of |L| = 1, and the
    crossings of the negative real axis above it (the smallest gain margin)."""
    mag = np.abs(loop)
    out = {"crossover_hz": math.nan, "phase_margin_deg": math.nan, "gain_margin_db": math.inf,
           "phase_crossover_hz": math.nan}
    down = np.flatnonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))
    if not down.size:
        return out
    i = down[0]
    t = -math.log(mag[i]) / (math.log(mag[i + 1]) - math.log(mag[i]))
    out["crossover_hz"] = float(freq_hz[i] * (freq_hz[i + 1] / freq_hz[i]) ** t)
    phase = np.angle(loop[i]) + t * np.angle(loop[i + 1] / loop[i])
    out["phase_margin_deg"] = float((math.degrees(phase) + 180.0 + 180.0) % 360.0 - 180.0)
    crossing = np.flatnonzero((np.sign(loop.imag[:-1]) != np.sign(loop.imag[1:])) & (loop.real[:-1] < 0.0))
    for k in crossing[crossing > i]:
        u = loop.imag[k] / (loop.imag[k] - loop.imag[k + 1])
        value = abs(loop[k] + u * (loop[k + 1] - loop[k]))
        gain_db = -20.0 * math.log10(value)
        if gain_db < out["gain_margin_db"]:
            out["gain_margin_db"], out["phase_crossover_hz"] = gain_db, float(freq_hz[k])
    return out


def main() -> None:
    design = replace(PRSADesign(), nut_housing_axial_stiffness_n_per_m=1.0e6)
    options = get_preset("physical").options_for(None, drive=DriveTrain("screw", 1.0e-4, 1.0e4))
    model = build_linear_model(design, options)
    basis = modal_basis(model)
    inputs, outputs = ("motor-torque",), ("motor-angle", "nut-position")
    full = build_state_space(model, inputs, outputs, None, basis)
    plant = build_state_space(model, inputs, outputs, MODES, basis)
    print(f"actuator: {full.states} states at full order; loop on {plant.states} states "
          f"({MODES} modes seen by motor torque and motor angle, band edge {plant.modal_frequencies_hz.max():.0f} Hz)")
    check = np.geomspace(*ANALYSIS_BAND_HZ, 6)
    error = np.max(np.abs(plant.frequency_response(check) - full.frequency_response(check))
                   / np.abs(full.frequency_response(check)))
    print(f"  reduced against full order over {ANALYSIS_BAND_HZ[0]:g}-{ANALYSIS_BAND_HZ[1]:g} Hz: "
          f"max relative error {error:.1e}")

    # the loop on a grid that holds every kept pole (resolves the light resonances)
    poles_hz = np.abs(plant.poles().imag) / (2.0 * math.pi)
    grid = np.unique(np.concatenate([np.geomspace(0.01, 2e4, 6000),
                                     *[p * (1.0 + np.linspace(-0.02, 0.02, 81)) for p in poles_hz if 0.01 < p < 2e4]]))
    h = plant.frequency_response(grid)
    p_angle, p_nut = h[:, 0, 0], h[:, 1, 0]
    s = 2j * math.pi * grid
    wc = 2.0 * math.pi * CROSSOVER_HZ
    i_c = int(np.argmin(np.abs(grid - CROSSOVER_HZ)))
    gain = 1.0 / abs(controller(s[i_c], 1.0, wc) * p_angle[i_c])
    loop = controller(s, gain, wc) * p_angle
    result = margins(grid, loop)
    closed = loop / (1.0 + loop)
    below = np.flatnonzero(np.abs(closed) < 1.0 / math.sqrt(2.0))
    bandwidth = float(grid[below[0]]) if below.size else math.nan
    h_lead = lead_parameter_m(thread_leads_m(design)[0])
    print(f"  controller gain K = {gain:.4g} N m/rad, crossover {result['crossover_hz']:.1f} Hz")
    print(f"  phase margin {result['phase_margin_deg']:.1f} deg, gain margin {result['gain_margin_db']:.1f} dB "
          f"(at {result['phase_crossover_hz']:.0f} Hz)")
    print(f"  closed-loop bandwidth (-3 dB, motor angle) {bandwidth:.1f} Hz")
    ratio = p_nut[0] / p_angle[0]
    print(f"  nut motion per motor radian at {grid[0]:g} Hz: {abs(ratio) * 1e6:.2f} um/rad "
          f"(the lead: l / 2 pi = {h_lead * 1e6:.2f} um/rad)")
    try:
        import control
    except ImportError:
        print("  (python-control not installed: pip install '.[control]' for its margins as a cross-check)")
        return
    sys_p = plant.to_control()[0, 0]  # motor torque -> motor angle, a python-control StateSpace
    num_s = control.tf("s")
    wi, wz, wp, wf, zf = wc / 8.0, wc / 3.0, 3.0 * wc, 10.0 * wc, 0.5
    c_tf = gain * (1 + wi / num_s) * (1 + num_s / wz) / (1 + num_s / wp) / (1 + 2 * zf * num_s / wf + (num_s / wf) ** 2)
    open_loop = control.series(control.tf2ss(c_tf), sys_p)
    # margins from the frequency response (a transfer function of this order overflows)
    gm, pm, w_gain_margin, w_crossover = control.margin(control.frd(open_loop, 2.0 * math.pi * grid))
    print(f"  python-control: crossover {w_crossover / (2 * math.pi):.1f} Hz, phase margin {pm:.1f} deg, gain margin "
          f"{20 * math.log10(gm):.1f} dB (at {w_gain_margin / (2 * math.pi):.0f} Hz), {open_loop.nstates} states in the loop")

if __name__ == "__main__":
    main()
