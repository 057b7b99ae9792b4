"""The state-space model of an actuator for control design (``prsa statespace``).

Builds the linear FE model with its drive, the full-order state-space model
(:mod:`mbs_models.statespace`), checks its frequency response against the FE model's
direct receptance, and, with ``modes``, the reduced order with its errors at DC and at
the band edge; writes the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.receptance import direct_receptance
from mbs_models.statespace import StateSpaceModel, build_state_space, reduction_errors, signal_map

#: Frequencies of the check against the FE receptance: log-spaced over this many decades
#: around the lowest elastic mode, up to twice the highest kept mode (reduced) or 20 kHz.
CHECK_POINTS = 12


@dataclass(frozen=True, eq=False)
class StateSpaceReport:
    preset: str
    options: ModelOptions
    model: StateSpaceModel
    full: StateSpaceModel
    labels: list[str]
    label_frequencies_hz: list[float]
    check_frequencies_hz: np.ndarray
    check_relative_error: float
    reduction: dict[str, Any] | None = None
    file: str | None = None

    def _poles(self, count: int = 10) -> list[dict[str, float]]:
        poles = self.model.poles()
        upper = poles[poles.imag >= 0.0]
        upper = upper[np.argsort(np.abs(upper))][:count]
        out = []
        for p in upper:
            w = abs(p)
            out.append({"real_per_s": float(p.real), "imag_rad_s": float(p.imag), "natural_frequency_hz": w / (2 * math.pi),
                        "damping_ratio": float(-p.real / w) if w > 0 else 1.0})
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa statespace --json``."""
        ss = self.model
        drive = self.options.drive
        return {
            "preset": self.preset,
            "form": self.options.form,
            "drive": None if drive is None else drive.to_dict(),
            "inputs": [{"name": n, "unit": u} for n, u in zip(ss.input_names, ss.input_units)],
            "outputs": [{"name": n, "unit": u} for n, u in zip(ss.output_names, ss.output_units)],
            "states": ss.states,
            "order": ss.order,
            "full_order": ss.full_order,
            "full_order_states": self.full.states,
            "kept_mode_frequencies_hz": [float(f) for f in ss.modal_frequencies_hz[:50]],
            "lowest_modes": [{"frequency_hz": f, "label": label} for f, label in zip(self.label_frequencies_hz, self.labels)],
            "poles": self._poles(),
            "check": {
                "against": "the FE model's direct receptance c (K - w^2 M + i w C)^-1 b",
                "frequencies_hz": [float(f) for f in self.check_frequencies_hz],
                "max_relative_error": self.check_relative_error,
            },
            "reduction": self.reduction,
            "file": self.file,
            "state_description": "modal coordinates q_k (mass-normalised modes of the free DOF) and their rates dq_k",
        }

    def to_text(self) -> str:
        d = self.to_dict()
        drive = d["drive"] or {}
        lines = [
            f"PRSA state-space model: preset {self.preset}, form {d['form']}, drive {drive.get('driven')} at the "
            f"{drive.get('end')} end, motor {drive.get('motor_inertia_kg_m2', 0):g} kg m^2, coupling "
            f"{drive.get('coupling_stiffness_n_m_per_rad', 0):g} N m/rad",
            "  inputs:  " + ", ".join(f"{s['name']} [{s['unit']}]" for s in d["inputs"]),
            "  outputs: " + ", ".join(f"{s['name']} [{s['unit']}]" for s in d["outputs"]),
            f"  {d['states']} states ({d['order']} modes, " + ("full order" if d["full_order"] else
                                                               f"reduced from {d['full_order_states']} states") + ")",
            "",
            "  lowest modes:  " + ", ".join(f"{m['frequency_hz']:.1f} Hz {m['label']}" for m in d["lowest_modes"]),
            "  lowest poles:  " + ", ".join(f"{p['natural_frequency_hz']:.1f} Hz (zeta {p['damping_ratio']:.3g})"
                                             for p in d["poles"][:6]),
            f"  check: full order against the FE receptance at {len(d['check']['frequencies_hz'])} frequencies "
            f"({d['check']['frequencies_hz'][0]:.3g}-{d['check']['frequencies_hz'][-1]:.3g} Hz): max relative error "
            f"{d['check']['max_relative_error']:.2e}",
        ]
        if d["reduction"]:
            r = d["reduction"]
            lines.append(f"  reduced order: error against the full order {r['dc_relative_error']:.2e} at "
                         f"{'DC' if r['dc_hz'] == 0 else format(r['dc_hz'], '.3g') + ' Hz (rigid-body modes: DC is unbounded)'}, "
                         f"{r['band_edge_relative_error']:.2e} at the band edge {r['band_edge_hz']:.1f} Hz")
        if d["file"]:
            lines.append(f"  wrote {d['file']}")
        return "\n".join(lines)


def statespace_report(
    design: PRSADesign,
    options: ModelOptions,
    inputs: tuple[str, ...],
    outputs: tuple[str, ...],
    modes: int | None = None,
    preset: str = "",
    out: str | None = None,
) -> StateSpaceReport:
    """Build, check and (with ``out``) write the state-space model (module docstring)."""
    from mbs_models.statespace import modal_basis

    model = build_linear_model(design, options)
    basis = modal_basis(model)
    full = build_state_space(model, inputs, outputs, None, basis)
    chosen = full if modes is None else build_state_space(model, inputs, outputs, modes, basis)
    elastic = basis.frequencies_hz[basis.frequencies_hz > 0.0]
    low = 0.1 * float(elastic[0]) if elastic.size else 1.0
    high = 2e4 if modes is None else max(2.0 * float(chosen.modal_frequencies_hz.max()), 10 * low)
    freqs = np.geomspace(low, high, CHECK_POINTS)
    h = full.frequency_response(freqs)
    worst = 0.0
    for j, name_in in enumerate(inputs):
        for i, name_out in enumerate(outputs):
            if name_out in ("motor-speed", "nut-velocity"):
                ref = 2j * math.pi * freqs * direct_receptance(model, freqs, signal_map(model, name_in),
                                                               signal_map(model, name_out))
            else:
                ref = direct_receptance(model, freqs, signal_map(model, name_in), signal_map(model, name_out))
            scale = np.where(np.abs(ref) > 0.0, np.abs(ref), 1.0)
            worst = max(worst, float(np.max(np.abs(h[:, i, j] - ref) / scale)))
    modal = solve_modes(model, 8)
    reduction = None if modes is None else reduction_errors(full, chosen)
    written = None
    if out:
        written = str(chosen.save(Path(out)))
    return StateSpaceReport(preset, model.options, chosen, full, list(modal.labels),
                            [float(f) for f in modal.frequencies_hz], freqs, worst, reduction, written)
