"""Linear modal analysis of a preset (``prsa modes``)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mbs_models.linear import ModalResult, build_linear_model, solve_modes
from mbs_models.options import Form
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET, STUDY_EXPERIMENT_HZ, STUDY_MODEL_HZ, get_preset


@dataclass(frozen=True, eq=False)
class ModesReport:
    """Lowest modes of one modelled design, with the study's two frequencies."""

    preset: str
    form: str
    bare: bool
    result: ModalResult
    #: whether the thread springs are a user-given stiffness (``--thread-stiffness``)
    thread_stiffness_given: bool = False

    @property
    def thread_stiffness_n_per_m(self) -> float | None:
        """Series tangent stiffness per thread of the model's springs as applied [N/m]
        (the mean over the threads; ``None`` for the bare screw)."""
        if self.bare:
            return None
        model = self.result.model
        options = model.options
        if options.spring_model == "study-literal":
            from mbs_models.contacts import study_literal_springs

            _, k = study_literal_springs(model.design, options, model.mesh.thread_z_m)
            return float(np.mean(k))
        contacts = model.contacts
        per_thread = contacts.series_tangent_n_per_m / contacts.thread_count
        loaded = slice(None) if contacts.flank_index is None else contacts.flank_index == 0
        return float(np.mean(per_thread[loaded]))

    @property
    def f1_hz(self) -> float | None:
        """Lowest elastic mode (the study's f1)."""
        elastic = self.result.elastic
        return float(self.result.frequencies_hz[elastic[0]]) if elastic.size else None

    @property
    def f2_hz(self) -> float | None:
        """Lowest axial mode (the study's f2)."""
        i = self.result.first_of("axial")
        return float(self.result.frequencies_hz[i]) if i is not None else None

    def to_dict(self) -> dict[str, Any]:
        """JSON object of ``prsa modes --json`` (public keys)."""
        model = self.result.model
        energy = self.result.energy
        return {
            "preset": self.preset,
            "fitted_parameters": get_preset(self.preset).fitted_parameters(),
            "form": self.form,
            "bare": self.bare,
            "dof": model.dof_count,
            "elements": model.mesh.element_count,
            "nodes": model.mesh.node_count,
            "beam_theory": model.options.beam_theory,
            "frequencies_hz": [float(f) for f in self.result.frequencies_hz],
            "labels": list(self.result.labels),
            "energy_fractions": {
                key: [float(v) for v in values] for key, values in energy.items()
            },
            "f1_hz": self.f1_hz,
            "f2_hz": self.f2_hz,
            "study_model_hz": list(STUDY_MODEL_HZ),
            "study_experiment_hz": list(STUDY_EXPERIMENT_HZ),
            "rigid_body_limit_hz": self.result.rigid_body_limit_hz,
            "stiffness_scale": model.options.stiffness_scale,
            "thread_normal_preload_n": model.design.thread_normal_preload_n,
            # what the thread springs are: the given stiffness as it is, or Hertz at the
            # preload times the preset's stiffness scale
            "thread_stiffness": None if self.bare else {
                "source": "given" if self.thread_stiffness_given else "hertz",
                "series_tangent_n_per_um": (self.thread_stiffness_n_per_m or 0.0) * 1e-6,
                "stiffness_scale_applied": 1.0 if self.thread_stiffness_given else model.options.stiffness_scale,
            },
        }

    def to_text(self) -> str:
        d = self.to_dict()
        lines = [
            f"PRSA linear modes: preset {self.preset}, form {self.form}{' (bare screw)' if self.bare else ''}",
            f"  {d['elements']} elements, {d['nodes']} nodes, {d['dof']} DOF, {d['beam_theory']} beam",
            "",
            f"  {'mode':>4} {'f [Hz]':>10}  {'label':<22}{'lateral':>8}{'axial':>7}{'rot':>6}{'roller':>7}",
        ]
        e = d["energy_fractions"]
        for i, (f, label) in enumerate(zip(d["frequencies_hz"], d["labels"])):
            lines.append(
                f"  {i + 1:>4} {f:>10.2f}  {label:<22}{e['lateral'][i]:>8.2f}{e['axial'][i]:>7.2f}"
                f"{e['rotation'][i]:>6.2f}{e['rollers'][i]:>7.2f}"
            )
        count = self.result.rigid_body_count
        lines.append(
            f"  rigid-body (frequency 0): {'the' if count is None else count} rigid motion(s) the supports and contacts "
            f"leave free, among the modes below {self.result.rigid_body_limit_hz:.3g} Hz (the round-off level of this "
            "model's eigenvalues); every other mode is elastic"
        )
        if not self.bare:
            k = (self.thread_stiffness_n_per_m or 0.0) * 1e-6
            lines.append(
                f"  thread springs: {k:.4g} N/µm per thread (series tangent), "
                + ("as given by --thread-stiffness, not scaled" if self.thread_stiffness_given else
                   f"Hertz at the preload x stiffness scale {self.result.model.options.stiffness_scale:.4g}")
            )
        if not self.bare and self.f1_hz is None:
            lines.append("  no elastic mode among these modes (raise --n)")
        if not self.bare and self.f1_hz is not None:
            lines += [
                "",
                f"  f1 (lowest elastic) = {self.f1_hz:.1f} Hz, f2 (lowest axial) = "
                + (f"{self.f2_hz:.1f} Hz" if self.f2_hz else "not among these modes"),
                f"  study: model {STUDY_MODEL_HZ[0]:.0f} / {STUDY_MODEL_HZ[1]:.0f} Hz, "
                f"experiment {STUDY_EXPERIMENT_HZ[0]:.0f} / {STUDY_EXPERIMENT_HZ[1]:.0f} Hz",
            ]
        return "\n".join(lines)


def modes_report(
    design: PRSADesign,
    preset: str = DEFAULT_PRESET,
    form: Form | None = None,
    thread_stiffness_n_per_m: float | None = None,
    bare: bool = False,
    count: int = 12,
    changes: dict[str, Any] | None = None,
) -> ModesReport:
    """Solve the lowest ``count`` modes of ``design`` under a preset (``changes``:
    changes of its :class:`~mbs_models.options.ModelOptions`).

    ``thread_stiffness_n_per_m``: the series tangent stiffness of every thread spring
    as it is, instead of Hertz at the preload; the preset's ``stiffness_scale`` (which
    calibrates the Hertz springs) is not applied to it."""
    options = get_preset(preset).options_for(form, **(changes or {}))
    if thread_stiffness_n_per_m is not None:
        if options.compliance == "series":
            raise ValueError(
                "a given thread stiffness is the whole series tangent stiffness of a thread; compliance = 'series' "
                "(the calibrated compliance as a linear spring in series with Hertz) does not apply to it"
            )
        options = replace(options, thread_stiffness_n_per_m=thread_stiffness_n_per_m, stiffness_scale=1.0)
    if bare:
        options = options.as_bare()
    result = solve_modes(build_linear_model(design, options), count)
    return ModesReport(preset, options.form, bare, result, thread_stiffness_n_per_m is not None)


def lateral_axial_shapes(result: ModalResult, mode: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z, lateral, axial) displacement of the screw axis in one mode.

    ``lateral`` is the deflection along the mode's principal lateral direction.
    """
    model = result.model
    nodes = model.layout.screw_nodes
    shape = result.shapes[: 5 * nodes, mode].reshape(nodes, 5)
    w = shape[:, :2]
    _, vecs = np.linalg.eigh(w.T @ w)
    lateral = w @ vecs[:, -1]
    if abs(lateral.min()) > abs(lateral.max()):
        lateral = -lateral
    return model.mesh.node_z_m, lateral, shape[:, 2]
