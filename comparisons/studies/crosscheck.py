"""Cross-check: the Exudyn model's linearisation against the linear FE model (``prsa crosscheck``).

At the same preset and preload the Exudyn model (beam screw, rigid rollers, Hertz
contacts, linearised about the static preloaded state by central differences)
is compared with the linear FE model's ``roller`` form, which has the same
topology:

* with the default cubic Timoshenko element ("timoshenko") the two agree to
  discretisation accuracy: Exudyn's geometrically exact beam element is
  linear with reduced integration and converges as h^2 (docs/exudyn.md);
* with the linear model on the same element ("exudyn-linear") they agree to
  round-off: this separates modelling from discretisation;
* the ``study`` form differs by the roller dynamics (the rollers are bodies in
  the roller form and point masses on the screw in the study form).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mbs_models.linear import build_linear_model, solve_modes
from mbs_models.options import DEFAULT_SCREW_MODES, SCREW_KINDS, SCREW_MODES_RANGE, ModelOptions
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET, get_preset


def parse_contacts(text: str) -> int | None:
    """``per-thread`` -> None, ``lumped:N`` -> N (ValueError otherwise)."""
    if text == "per-thread":
        return None
    if text.startswith("lumped:"):
        try:
            n = int(text.split(":", 1)[1])
        except ValueError:
            n = 0
        if n >= 1:
            return n
    raise ValueError(f"--contacts must be 'per-thread' or 'lumped:N' with N >= 1, got {text!r}")


def parse_screw(text: str) -> tuple[str, int | None]:
    """``beam`` -> ("beam", None), ``reduced`` -> ("reduced", None), ``reduced:R`` ->
    ("reduced", R) with R in :data:`mbs_models.options.SCREW_MODES_RANGE` (ValueError otherwise)."""
    low, high = SCREW_MODES_RANGE
    if text in SCREW_KINDS:
        return text, None
    if text.startswith("reduced:"):
        try:
            modes = int(text.split(":", 1)[1])
        except ValueError:
            modes = None
        if modes is not None and low <= modes <= high:
            return "reduced", modes
        raise ValueError(f"--screw {text} is out of range; allowed reduced:R with R in [{low}, {high}]")
    raise ValueError(f"--screw must be 'beam', 'reduced' or 'reduced:R' with R in [{low}, {high}], got {text!r}")


def _elastic(result: Any, count: int) -> tuple[np.ndarray, list[str]]:
    idx = result.elastic[:count]
    return result.frequencies_hz[idx], [result.labels[i] for i in idx]


@dataclass(frozen=True)
class CrossCheck:
    """Exudyn vs linear frequencies of one preset (rigid-body modes left out)."""

    preset: str
    contacts: str
    rollers: int
    contact_elements: int
    dof: int
    linear_dof: int
    linear_hz: tuple[float, ...]
    exudyn_hz: tuple[float, ...]
    labels: tuple[str, ...]
    same_element_hz: tuple[float, ...]
    study_form_hz: tuple[float, ...]
    per_thread_hz: tuple[float, ...] | None
    preload: dict[str, Any]
    screw: str = "beam"
    screw_coordinates: int | None = None

    @property
    def rel_diff(self) -> list[float]:
        return [e / l - 1.0 for e, l in zip(self.exudyn_hz, self.linear_hz)]

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa crosscheck --json`` (public keys first)."""
        out: dict[str, Any] = {
            "preset": self.preset,
            "fitted_parameters": get_preset(self.preset).fitted_parameters(),
            "contacts": self.contacts,
            "rollers": self.rollers,
            "contact_elements": self.contact_elements,
            "beam_element": "ObjectBeamGeometricallyExact" if self.screw == "beam" else "ObjectGenericODE2 (reduced screw)",
            "screw": self.screw,
            "screw_coordinates": self.screw_coordinates,
            "dof": self.dof,
            "linear_hz": list(self.linear_hz),
            "exudyn_hz": list(self.exudyn_hz),
            "rel_diff": self.rel_diff,
            "labels": list(self.labels),
            "linear_dof": self.linear_dof,
            "linear_beam_element": "timoshenko",
            "same_element_linear_hz": list(self.same_element_hz),
            "same_element_rel_diff": [e / s - 1.0 for e, s in zip(self.exudyn_hz, self.same_element_hz)],
            "study_form_hz": list(self.study_form_hz),
            "study_form_rel_diff": [s / l - 1.0 for s, l in zip(self.study_form_hz, self.linear_hz)],
            "preload": self.preload,
        }
        if self.per_thread_hz is not None:
            out["per_thread_linear_hz"] = list(self.per_thread_hz)
            out["lumping_rel_diff"] = [l / p - 1.0 for l, p in zip(self.linear_hz, self.per_thread_hz)]
        return out

    def to_text(self) -> str:
        d = self.to_dict()
        lines = [
            f"Cross-check: Exudyn linearisation vs linear FE model, preset {self.preset}, contacts {self.contacts}",
            f"  Exudyn: {self.rollers} rollers, {self.contact_elements} contact springs, {self.dof} coordinates, "
            f"screw {self.screw}: {d['beam_element']}"
            + (f", {self.screw_coordinates} modal coordinates" if self.screw_coordinates else "")
            + f"; linear model: roller form, {self.linear_dof} DOF",
            f"  preload: static axial displacement {d['preload']['displacement_um']:.4f} µm "
            f"(contact laws {d['preload']['expected_displacement_um']:.4f} µm), "
            f"negative eigenvalues: {d['preload']['negative_eigenvalues']}",
            "",
            f"  {'mode':>4} {'label':<22}{'linear [Hz]':>12}{'Exudyn [Hz]':>12}{'diff':>10}"
            f"{'same elem.':>12}{'study form':>12}",
        ]
        for i, label in enumerate(self.labels):
            lines.append(
                f"  {i + 1:>4} {label:<22}{self.linear_hz[i]:>12.3f}{self.exudyn_hz[i]:>12.3f}"
                f"{100 * d['rel_diff'][i]:>9.4f}%{100 * d['same_element_rel_diff'][i]:>11.2e}%"
                f"{self.study_form_hz[i]:>12.3f}"
            )
        if self.screw == "beam":
            notes = [
                "  diff: Exudyn vs the cubic Timoshenko element (discretisation of Exudyn's linear element);",
                "  same elem.: vs the linear model on Exudyn's element ('exudyn-linear'): round-off;",
            ]
        else:
            notes = [
                "  diff: the reduced screw (reduced from the Timoshenko element) vs the linear model: the reduction's error;",
                "  same elem.: vs the linear model on the full-beam Exudyn model's element ('exudyn-linear');",
            ]
        lines += ["", *notes, "  study form: rollers as point masses on the screw instead of bodies."]
        if self.per_thread_hz is not None:
            lines.append(
                "  lumping vs per-thread (linear model): "
                + ", ".join(f"{100 * x:+.2f}%" for x in d["lumping_rel_diff"])
            )
        return "\n".join(lines)


def cross_check(
    design: PRSADesign,
    preset: str = DEFAULT_PRESET,
    lumped_contacts: int | None = None,
    count: int = 8,
    user_function: str = "symbolic",
    changes: dict[str, Any] | None = None,
    screw: str = "beam",
    screw_modes: int = DEFAULT_SCREW_MODES,
) -> CrossCheck:
    """Compare the first ``count`` elastic modes of the Exudyn and linear models.

    Lumped contacts use the zone mesh with nodes at the lumped positions
    (``MeshSpec(zone_groups=N)``), as the FRF runs do.  ``user_function`` selects
    the Exudyn contact implementation (``"symbolic"`` connectors, or
    ``"vectorized"``, the FRF runs' default; docs/performance.md).  ``changes``:
    changes of the preset's options (phasing, compliance, ...).  ``screw =
    "reduced"`` checks the reduced screw (``ModelOptions.screw``, always with the
    vectorized contacts) against the same linear models: the difference to the
    Timoshenko column is then the reduction's error, since the reduced screw
    starts from that element.
    """
    from mbs_models.exudyn import build_exudyn_model, linearized_modes, solve_preload

    options: ModelOptions = get_preset(preset).options_for("roller", **(changes or {})).at_contact_fidelity(lumped_contacts)
    options = replace(options, screw=screw, screw_modes=screw_modes)  # type: ignore[arg-type]
    if screw == "reduced":
        user_function = "vectorized"
    linear_model = build_linear_model(design, options)
    linear = solve_modes(linear_model, count + 12)
    linear_hz, labels = _elastic(linear, count)
    same = solve_modes(build_linear_model(design, replace(options, beam_theory="exudyn-linear")), count + 12)
    same_hz, _ = _elastic(same, count)
    # the study form has no roller bodies (nor their axial bars)
    study = solve_modes(build_linear_model(design, replace(options, form="study", roller_axial="rigid")), count + 12)
    study_hz, _ = _elastic(study, count)
    per_thread = None
    if lumped_contacts is not None:
        reference = solve_modes(
            build_linear_model(design, options.at_contact_fidelity(None)), count + 12
        )
        per_thread = tuple(float(f) for f in _elastic(reference, count)[0])
    model = build_exudyn_model(design, options, user_function=user_function)  # type: ignore[arg-type]
    preload = solve_preload(model)
    modes = linearized_modes(model, count + 12)
    exudyn_hz = modes.frequencies_hz[:count]
    return CrossCheck(
        preset=preset,
        contacts="per-thread" if lumped_contacts is None else (
            f"lumped:{lumped_contacts}" if lumped_contacts < design.threads_per_roller
            else f"lumped:{design.threads_per_roller} (one per thread)"
        ),
        rollers=design.roller_count,
        contact_elements=len(model.screw_side_contacts) + len(model.nut_side_contacts),
        dof=model.ode2_size,
        linear_dof=linear_model.dof_count,
        linear_hz=tuple(float(f) for f in linear_hz),
        exudyn_hz=tuple(float(f) for f in exudyn_hz),
        labels=tuple(labels),
        same_element_hz=tuple(float(f) for f in same_hz),
        study_form_hz=tuple(float(f) for f in study_hz),
        per_thread_hz=per_thread,
        preload=preload.to_dict(),
        screw=screw if screw == "beam" else f"reduced:{screw_modes}",
        screw_coordinates=None if model.reduced_screw is None else model.reduced_screw.size,
    )
