"""The report's actuator section: the roller screw with a motor (docs/actuator.md).

:func:`compute_actuator` (about 2 s) returns the typed :class:`ActuatorReport`:

* the axial mode of the linear model of the ``physical`` preset (as ``prsa statespace``
  uses it: the screw in its thrust bearing, the nut a body on its housing) without a drive
  (torsion locked) and with a motor of several rotor inertias on the default coupling
  (``mbs_models.drive.DriveTrain``, ``ModelOptions.drive``, as ``prsa modes --drive screw``
  builds it), beside the closed-form two-mass value
  (:func:`mbs_models.drive.two_mass_frequencies_hz`);
* the quasi-static efficiency at three friction coefficients (``prsa efficiency``,
  :func:`comparisons.studies.efficiency.efficiency_report`);
* the frequency response motor torque -> nut position of the state-space model
  (``prsa statespace``, :func:`comparisons.studies.statespace.statespace_report`).

:func:`actuator_section` writes ``actuator.json`` and ``actuator_bode.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mbs_models.drive import (
    DriveTrain,
    lead_parameter_m,
    reflected_mass_kg,
    screw_polar_inertia_kg_m2,
    thread_leads_m,
    two_mass_frequencies_hz,
)
from mbs_models.parameters import PRSADesign

from comparisons.output.tables import markdown_table, number, percent, yes_no

#: The actuator's preset (``prsa statespace``'s default): the design's supports, the nut a body.
ACTUATOR_PRESET = "physical"
#: Rotor inertias of the axial-mode table [kg m^2]; None: no drive (the screw's torsion locked).
MOTOR_INERTIAS_KG_M2: tuple[float | None, ...] = (None, 1e-5, 1e-4, 1e-3)
#: Friction coefficients of the efficiency table.
FRICTION_COEFFICIENTS = (0.05, 0.1, 0.15)
#: The transfer function of the Bode plot.
BODE_INPUT, BODE_OUTPUT = "motor-torque", "nut-position"
#: Its frequency grid [Hz].
BODE_BAND_HZ = (1.0, 2.0e4)
BODE_POINTS = 500


@dataclass(frozen=True)
class AxialModeRow:
    """One row of the axial-mode table.

    Attributes
    ----------
    motor_inertia_kg_m2 : float or None
        None: no drive (torsion locked).
    reflected_mass_kg : float or None
        ``J_m (2 pi / l)^2`` through the screw's lead.
    frequency_hz, label : float, str
        The lowest mode whose label starts with ``axial`` (``axial`` or ``axial-torsional``).
    axial_label_hz : float or None
        The lowest mode labelled exactly ``axial``.
    closed_form_hz : float or None
        The two-mass system's lower frequency (None without a drive).
    """

    motor_inertia_kg_m2: float | None
    reflected_mass_kg: float | None
    frequency_hz: float
    label: str
    axial_label_hz: float | None
    closed_form_hz: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"motor_inertia_kg_m2": self.motor_inertia_kg_m2, "reflected_mass_kg": self.reflected_mass_kg,
                "frequency_hz": self.frequency_hz, "label": self.label, "axial_label_hz": self.axial_label_hz,
                "closed_form_hz": self.closed_form_hz}


@dataclass(frozen=True, eq=False)
class ActuatorReport:
    """The actuator section's results (module docstring; SI units)."""

    preset: str
    drive: DriveTrain
    lead_m: float
    screw_inertia_kg_m2: float
    closed_form_links: dict[str, float]
    rows: tuple[AxialModeRow, ...]
    efficiency: tuple[Any, ...]
    bode_frequency_hz: np.ndarray
    bode_response: np.ndarray
    check_frequency_hz: np.ndarray
    check_fe_response: np.ndarray
    fe_error: float
    model_modes: int
    reduced_modes: int
    reduced_states: int
    dc_response: float
    lowest_pole_hz: float
    lowest_pole_damping: float

    @property
    def static_closed_form(self) -> float:
        """``1 / (h k_housing)`` [m/(N m)]: a static torque T holds the thread force T / h,
        which the nut's housing carries (the screw's rotation takes up the threads)."""
        return 1.0 / (lead_parameter_m(self.lead_m) * self.closed_form_links["nut_housing_n_per_m"])

    def to_dict(self) -> dict[str, Any]:
        """``actuator.json`` (SI units)."""
        h = self.bode_response
        return {
            "preset": self.preset,
            "drive": self.drive.to_dict(),
            "lead_m": self.lead_m,
            "screw_polar_inertia_kg_m2": self.screw_inertia_kg_m2,
            "closed_form": {"model": "two masses J_m / h^2 --k_12 / h^2-- J_s / h^2 --k_2-- ground",
                            **self.closed_form_links},
            "axial_modes": [r.to_dict() for r in self.rows],
            "efficiency": [e.to_dict() for e in self.efficiency],
            "bode": {
                "input": BODE_INPUT, "output": BODE_OUTPUT, "unit": "m/(N m)",
                "frequency_hz": [float(f) for f in self.bode_frequency_hz],
                "magnitude_m_per_n_m": [float(x) for x in np.abs(h)],
                "phase_deg": [float(x) for x in np.degrees(np.unwrap(np.angle(h)))],
                "modes_kept": self.reduced_modes, "states": self.reduced_states, "model_modes": self.model_modes,
                "check_frequency_hz": [float(f) for f in self.check_frequency_hz],
                "check_fe_receptance_magnitude_m_per_n_m": [float(x) for x in np.abs(self.check_fe_response)],
                "max_relative_error_vs_fe_receptance": self.fe_error,
                "dc_m_per_n_m": self.dc_response,
                "static_closed_form_m_per_n_m": self.static_closed_form,
                "lowest_pole_hz": self.lowest_pole_hz, "lowest_pole_damping_ratio": self.lowest_pole_damping,
            },
        }


def closed_form_links(design: PRSADesign, drive: DriveTrain) -> dict[str, float]:
    """The two-mass system's springs (docs/actuator.md): the threads (the stiffness chain's
    Hertz and closed-form teeth links, as the ``physical`` preset's contacts), the screw
    shaft from the bearing at z = 0 to the nut centre, the thrust bearing and the nut's
    housing in series axially; the coupling in series with the shaft's torsion to the nut."""
    from dataclasses import replace

    from contact_laws.chain import series_stiffness_n_per_m
    from mbs_models.beam import BeamSection
    from mbs_models.stiffness_chain import stiffness_chain

    chain = stiffness_chain(replace(design, tooth_compliance="closed-form"), design.axial_preload_n)
    threads = series_stiffness_n_per_m(chain.link("hertz_threads").stiffness_n_per_m, chain.link("teeth").stiffness_n_per_m)
    z = design.nut_centre_m
    shaft_axial = design.screw_axial_stiffness_n / z
    shaft_torsion = BeamSection(design.screw_radius_m, design.screw_material).torsional_stiffness_n_m2 / z
    axial = series_stiffness_n_per_m(threads, shaft_axial, design.screw_bearing_axial_stiffness_n_per_m,
                                     design.nut_housing_axial_stiffness_n_per_m)
    return {
        "threads_n_per_m": threads, "shaft_axial_n_per_m": shaft_axial,
        "screw_bearing_n_per_m": design.screw_bearing_axial_stiffness_n_per_m,
        "nut_housing_n_per_m": design.nut_housing_axial_stiffness_n_per_m,
        "axial_k2_n_per_m": axial,
        "coupling_n_m_per_rad": drive.coupling_stiffness_n_m_per_rad, "shaft_torsion_n_m_per_rad": shaft_torsion,
        "torsional_k12_n_m_per_rad": series_stiffness_n_per_m(drive.coupling_stiffness_n_m_per_rad, shaft_torsion),
    }


def two_mass_hz(design: PRSADesign, motor_inertia_kg_m2: float, links: dict[str, float]) -> float:
    """The lower two-mass frequency: ``J_m / h^2 --k_12 / h^2-- J_s / h^2 --k_2-- ground`` [Hz]."""
    h = lead_parameter_m(thread_leads_m(design)[0])
    return two_mass_frequencies_hz(motor_inertia_kg_m2 / h**2, screw_polar_inertia_kg_m2(design) / h**2,
                                   links["torsional_k12_n_m_per_rad"] / h**2, links["axial_k2_n_per_m"])[0]


def compute_actuator(design: PRSADesign) -> ActuatorReport:
    """The actuator section's results (module docstring)."""
    from comparisons.studies.efficiency import efficiency_report
    from comparisons.studies.statespace import CHECK_POINTS
    from mbs_models.linear import build_linear_model, solve_modes
    from mbs_models.presets import get_preset
    from mbs_models.receptance import direct_receptance
    from mbs_models.statespace import build_state_space, modal_basis, seen_modes, signal_map

    preset = get_preset(ACTUATOR_PRESET)
    lead = thread_leads_m(design)[0]
    drive = DriveTrain("screw")
    links = closed_form_links(design, drive)
    rows, models = [], {}
    for inertia in MOTOR_INERTIAS_KG_M2:
        changes = {} if inertia is None else {"drive": DriveTrain("screw", inertia)}
        models[inertia] = build_linear_model(design, preset.options_for(None, **changes))
        result = solve_modes(models[inertia], 16)
        first = result.first_of("axial")
        if first is None:
            raise RuntimeError(f"no axial mode among the lowest 16 modes of the {ACTUATOR_PRESET} preset"
                               + ("" if inertia is None else f" with a {inertia:g} kg m^2 motor"))
        plain = next((i for i, label in enumerate(result.labels) if label == "axial"), None)
        rows.append(AxialModeRow(
            inertia, None if inertia is None else reflected_mass_kg(inertia, lead), float(result.frequencies_hz[first]),
            result.labels[first], None if plain is None else float(result.frequencies_hz[plain]),
            None if inertia is None else two_mass_hz(design, inertia, links)))
    efficiencies = tuple(efficiency_report(design, friction_coefficient=mu) for mu in FRICTION_COEFFICIENTS)
    model = (models[drive.motor_inertia_kg_m2] if drive.motor_inertia_kg_m2 in models
             else build_linear_model(design, preset.options_for(None, drive=drive)))
    basis = modal_basis(model)
    b = signal_map(model, BODE_INPUT)[model.free][:, None]
    c = signal_map(model, BODE_OUTPUT)[model.free][None, :]
    seen = seen_modes(basis, b, c)
    # every mode the pair sees, with the static correction of the others (``prsa statespace
    # --modes N``), checked against the FE model's receptance c (K - w^2 M + i w C)^-1 b
    ss = build_state_space(model, (BODE_INPUT,), (BODE_OUTPUT,), int(seen.size), basis)
    freqs = np.geomspace(*BODE_BAND_HZ, BODE_POINTS)
    response = ss.frequency_response(freqs)[:, 0, 0]
    elastic = basis.frequencies_hz[basis.frequencies_hz > 0.0]
    check = np.geomspace(0.1 * float(elastic[0]), BODE_BAND_HZ[1], CHECK_POINTS)
    fe = direct_receptance(model, check, signal_map(model, BODE_INPUT), signal_map(model, BODE_OUTPUT))
    error = float(np.max(np.abs(ss.frequency_response(check)[:, 0, 0] - fe) / np.abs(fe)))
    poles = ss.poles()
    upper = poles[poles.imag > 0.0]
    lowest = upper[np.argmin(np.abs(upper))]
    return ActuatorReport(
        ACTUATOR_PRESET, drive, lead, screw_polar_inertia_kg_m2(design), links, tuple(rows), efficiencies, freqs, response,
        check, fe, error, int(basis.frequencies_hz.size), ss.order, ss.states,
        float(np.real(ss.frequency_response(0.0)[0, 0, 0])), float(abs(lowest) / (2 * math.pi)),
        float(-lowest.real / abs(lowest)))


def plot_bode(report: ActuatorReport, path: Any) -> Any:
    """Magnitude and phase of motor torque -> nut position, the FE receptance's check points on it."""
    import matplotlib.pyplot as plt

    from comparisons.output.figures import save_figure

    f, h = report.bode_frequency_hz, report.bode_response
    phase = np.degrees(np.unwrap(np.angle(h)))
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8.0, 6.2), sharex=True)
    ax_m.loglog(f, np.abs(h) * 1e6, color="C0", label=f"state space: {report.reduced_modes} modes seen + static correction")
    ax_m.loglog(report.check_frequency_hz, np.abs(report.check_fe_response) * 1e6, "o", ms=4, mfc="none", color="C3",
                label="FE receptance c (K − ω²M + iωC)⁻¹ b")
    ax_m.axhline(report.static_closed_form * 1e6, color="0.5", ls="--", lw=1, label="static 1 / (h k_housing)")
    ax_m.axvline(report.lowest_pole_hz, color="0.5", ls=":", lw=1)
    ax_m.set_ylabel("|nut position / motor torque| [µm/(N m)]")
    ax_m.legend(fontsize=8, loc="lower left")
    ax_m.grid(True, which="both", alpha=0.3)
    # the FE receptance's phase on the same branch as the plotted line
    check_phase = np.degrees(np.angle(report.check_fe_response))
    check_phase += 360.0 * np.round((np.interp(report.check_frequency_hz, f, phase) - check_phase) / 360.0)
    ax_p.semilogx(f, phase, color="C0")
    ax_p.semilogx(report.check_frequency_hz, check_phase, "o", ms=4, mfc="none", color="C3")
    ax_p.axvline(report.lowest_pole_hz, color="0.5", ls=":", lw=1)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.grid(True, which="both", alpha=0.3)
    d = report.drive
    fig.suptitle(f"preset {report.preset}: motor {number(d.motor_inertia_kg_m2)} kg m², coupling "
                 f"{number(d.coupling_stiffness_n_m_per_rad, 6)} N m/rad at the screw's left end; lowest pole "
                 f"{number(report.lowest_pole_hz, 4)} Hz (dotted)", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return save_figure(fig, path)


def actuator_section(data: Any, files: Any) -> str:
    """The actuator section (module docstring)."""
    r: ActuatorReport = data.actuator
    files.json("actuator.json", "the actuator: axial modes over motor inertia with the two-mass values, efficiency, "
               "the Bode data of motor torque → nut position (SI units)", r.to_dict())
    plot_bode(r, files.path("actuator_bode.png"))
    d = r.drive
    h = lead_parameter_m(r.lead_m)
    links = r.closed_form_links
    mode_rows = []
    for row in r.rows:
        mode_rows.append([
            "none (no drive: torsion locked)" if row.motor_inertia_kg_m2 is None else number(row.motor_inertia_kg_m2),
            "–" if row.reflected_mass_kg is None else number(row.reflected_mass_kg, 4),
            number(row.frequency_hz, 5), row.label, number(row.axial_label_hz, 5),
            "–" if row.closed_form_hz is None else number(row.closed_form_hz, 5),
            "–" if row.closed_form_hz is None else percent(row.frequency_hz / row.closed_form_hz - 1, 2),
        ])
    eff_rows = []
    for e in r.efficiency:
        x = e.result
        eff_rows.append([number(x.friction_coefficient), f"{100 * x.forward_efficiency:.1f} %",
                         f"{100 * x.backdrive_efficiency:.1f} %", yes_no(x.backdrive.self_locking),
                         number(x.forward.screw_torque_n_m, 4), number(x.ideal_torque_n_m, 4), number(x.friction_torque_n_m, 4),
                         number(x.forward.dissipation_w, 4)])
    first = r.efficiency[0]
    return (
        "## In the actuator: motor, lead and efficiency\n\n"
        f"The linear FE model of the **`{r.preset}` preset** (as `prsa statespace` uses it: the screw in its thrust "
        "bearing at z = 0, the nut a body on its housing, physical Hertz threads with the closed-form teeth) with the "
        "screw's torsion coupled to the threads through the lead "
        f"l = {number(r.lead_m * 1e3, 4)} mm, and a motor at the screw's left end on a coupling of "
        f"{number(d.coupling_stiffness_n_m_per_rad, 6)} N m/rad (`prsa modes --drive screw --motor-inertia J`; docs/actuator.md). "
        "The first row has no drive (the screw's torsion locked, as in the other sections). 'Axial mode': the lowest mode "
        "whose label starts with `axial`.\n\n"
        + markdown_table(["motor inertia J_m [kg m²]", "J_m (2π/l)² [kg]", "axial mode [Hz]", "label",
                          "mode labelled `axial` [Hz]", "two-mass closed form [Hz]", "FE vs closed form"], mode_rows)
        + "\n\nThe closed form is `two_mass_frequencies_hz` of the motor J_m / h² and the screw's polar inertia "
        f"J_s / h² = {number(r.screw_inertia_kg_m2 / h**2, 4)} kg (h = l / 2π; J_s = {number(r.screw_inertia_kg_m2, 4)} kg m²), "
        f"joined by the coupling in series with the shaft's torsion to the nut centre "
        f"({number(links['torsional_k12_n_m_per_rad'], 4)} N m/rad), the screw held by the axial springs in series: threads "
        f"(Hertz and closed-form teeth links of the stiffness chain) {number(links['threads_n_per_m'] * 1e-6, 4)} N/µm, "
        f"shaft to the nut centre {number(links['shaft_axial_n_per_m'] * 1e-6, 4)} N/µm, bearing "
        f"{number(links['screw_bearing_n_per_m'] * 1e-6, 4)} N/µm, housing {number(links['nut_housing_n_per_m'] * 1e-6, 4)} "
        f"N/µm: {number(links['axial_k2_n_per_m'] * 1e-6, 4)} N/µm. The axial masses of screw and nut are left out of it.\n\n"
        f"**Efficiency** (quasi-static, `prsa efficiency`) at the axial load {number(first.result.axial_load_n)} N and "
        f"{number(first.speed_rpm)} rpm, the same friction coefficient μ at every contact:\n\n"
        + markdown_table(["μ", "forward η", "back-drive η", "self-locking", "drive torque [N m]", "ideal torque [N m]",
                          "friction torque [N m]", "dissipated [W]"], eff_rows)
        + f"\n\n**Motor torque → nut position** (`prsa statespace --inputs {BODE_INPUT} --outputs {BODE_OUTPUT} "
        f"--modes {r.reduced_modes}`, motor {number(d.motor_inertia_kg_m2)} kg m²): the state-space model on the "
        f"{r.reduced_modes} modes this input and output see (of the model's {r.model_modes}) plus the static correction of "
        f"the others, {r.reduced_states} states. Against the FE model's receptance c (K − ω²M + iωC)⁻¹ b at "
        f"{r.check_frequency_hz.size} frequencies from {number(r.check_frequency_hz[0], 3)} to "
        f"{number(r.check_frequency_hz[-1], 5)} Hz (circles) its largest relative error is {r.fe_error:.1e}. Static response "
        f"{number(r.dc_response * 1e6, 5)} µm/(N m) (the nut moves along {'−' if r.dc_response < 0 else '+'}z for a positive "
        "torque); its magnitude against "
        f"1 / (h k_housing) = {number(r.static_closed_form * 1e6, 5)} µm/(N m), the housing carrying the thread force "
        "T / h; "
        f"lowest pole {number(r.lowest_pole_hz, 4)} Hz, damping ratio {number(r.lowest_pole_damping, 3)}.\n\n"
        + files.figure("actuator_bode.png", "Bode plot of motor torque → nut position (state-space model, physical preset)")
    )
