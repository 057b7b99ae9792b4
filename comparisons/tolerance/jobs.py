"""What a tolerance study computes per sample, and the task the sweep engine runs.

* ``stiffness``: the three-body load share of the sample's design at the study's load
  (:func:`mbs_models.load_share.three_body_from_design`, the errors as per-contact gaps):
  the end-to-end axial stiffness, the max/mean of the thread loads (summed over the
  rollers; screw side and nut side) and of the roller loads, the largest contact normal
  load and Hertz pressure of each side, the contacts left open and the rollers that carry
  nothing.
* ``modes``: the same share as the preset's model holds it (its stiffness scale and tooth
  springs, :func:`mbs_models.contacts.model_thread_share`), and on the linear model of
  the preset (every contact's own preload and tangent, an open contact without stiffness)
  f1 (lowest elastic mode), f2 (lowest axial mode) and each one's linear contact-loss
  force (:func:`mbs_models.contact_loss.contact_loss_force_n`: the force amplitude at the
  screw end z = 0, lateral for f1 unless it is axial, axial for f2, at which the first
  loaded contact opens at resonance), and the force at which the contacts opened carried
  1 % of the preload (:func:`opening_forces`).

A sample whose errors leave a roller without any loaded contact fails in ``modes`` with
that reason (the linear model has no stiffness for a roller that floats); in
``stiffness`` it is a result (``unloaded_rollers``).  Every failure is one line in the
table's ``error`` column, never a traceback in the output (:func:`run_sample`).
"""

from __future__ import annotations

import functools
import os
import socket
import time
import traceback
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from comparisons.sweeps.jobs import json_safe
from contact_laws.three_body import ThreeBodyLoadDistribution
from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign

#: Result columns of the stiffness job (table order).
STIFFNESS_COLUMNS = (
    "axial_stiffness_n_per_um",
    "screw_thread_max_to_mean",
    "nut_thread_max_to_mean",
    "roller_max_to_mean",
    "screw_max_contact_load_n",
    "nut_max_contact_load_n",
    "screw_max_pressure_mpa",
    "nut_max_pressure_mpa",
    "max_pressure_mpa",
    "open_contacts",
    "unloaded_rollers",
)
#: Result columns the modes job adds.
MODES_COLUMNS = ("f1_hz", "f2_hz", "f1_label", "mode1_contact_loss_n", "mode1_contact_loss_1pct_n",
                 "mode2_contact_loss_n", "mode2_contact_loss_1pct_n")
#: Result columns the hbm job adds to the share's (per analysed mode m: f1, the lowest
#: elastic mode, and f2, the axial mode, as ``prsa hbm``): the linear frequency of the
#: harmonic balance's own tangent system, the force of the branch (``prsa hbm``'s highest
#: default amplitude), the peak's frequency and first-harmonic amplitude at the sensor, the
#: contact-loss force at resonance and its frequency; then the static state with the errors.
HBM_MODE_COLUMNS = ("label", "linear_hz", "force_n", "peak_hz", "peak_um", "contact_loss_force_n", "contact_loss_hz")
HBM_STATIC_COLUMNS = ("hb_open_contacts", "hb_min_contact_force_n", "hb_max_contact_force_n")
#: Text columns (no percentiles).
TEXT_COLUMNS = ("f1_label", "mode1_label", "mode2_label")
#: The analysed modes of the hbm job: 1 the swing (f1), 2 the axial mode (f2), as ``prsa hbm``.
HBM_MODES = (1, 2)
#: The contact fidelity of the hbm job: one contact per thread.  ``prsa hbm``'s lumped:15 (5
#: threads per spring) averages the gaps of 5 threads, and with the 5-start screw every spring
#: then spans all starts, so the start offsets (the per-revolution part) cancel
#: (docs/harmonic_balance.md, "Manufacturing errors").
HBM_LUMPED_CONTACTS: int | None = None
#: The second contact-loss figure: the force amplitude at which the contacts that opened
#: carried this share of the preload [%] (with errors, a barely closed contact opens at
#: almost no force, and the first opening says little).
LOSS_SHARE_PCT = 1.0
#: Most samples per engine task: a stiffness sample takes 5–30 ms, a modes sample about
#: 0.3 s, against 15–20 ms of engine work per task (comparisons.sweeps.jobs.points_per_task).
MAX_SAMPLES_PER_TASK = {"stiffness": 64, "modes": 8, "hbm": 1}
#: Batches give each worker at least this many tasks (load balance).
TASKS_PER_WORKER = 6


class SampleFailure(RuntimeError):
    """A sample cannot be computed, with the reason (a one-line message)."""


def hbm_columns(modes: tuple[int, ...] = HBM_MODES) -> tuple[str, ...]:
    """The hbm job's own columns: ``mode{m}_<quantity>`` (:data:`HBM_MODE_COLUMNS`), then the static state."""
    return tuple(f"mode{m}_{name}" for m in modes for name in HBM_MODE_COLUMNS) + HBM_STATIC_COLUMNS


def result_columns(job: str, hbm_modes: tuple[int, ...] = HBM_MODES) -> tuple[str, ...]:
    if job == "hbm":
        return STIFFNESS_COLUMNS + hbm_columns(hbm_modes)
    return STIFFNESS_COLUMNS + (MODES_COLUMNS if job == "modes" else ())


def share_metrics(design: PRSADesign, solved: ThreeBodyLoadDistribution) -> dict[str, Any]:
    """The stiffness job's columns of a solved three-body share (loaded flank)."""
    meshing = design.thread_meshing()
    force = solved.axial_load_n
    q_s = solved.screw_side_normal_loads_n[0]
    q_n = solved.nut_side_normal_loads_n[0]
    thread_s = solved.screw_side_thread_loads_n
    thread_n = solved.nut_side_thread_loads_n
    roller = solved.screw_side_roller_loads_n.sum(axis=1)
    # every body in equilibrium: a residual beyond round-off means the solve did not hold
    carried = min(float(thread_s.sum()), float(thread_n.sum()))
    if not abs(carried - force) <= 1e-6 * force:
        raise SampleFailure(f"the three-body solve carries {carried:.6g} N of the {force:.6g} N load")
    qs_max, qn_max = float(q_s.max()), float(q_n.max())
    p_s = float(meshing.screw_side.max_pressure_pa(qs_max)) if qs_max > 0.0 else 0.0
    p_n = float(meshing.nut_side.max_pressure_pa(qn_max)) if qn_max > 0.0 else 0.0
    return {
        "axial_stiffness_n_per_um": solved.axial_stiffness_n_per_m * 1e-6,
        "screw_thread_max_to_mean": float(thread_s.max() / thread_s.mean()),
        "nut_thread_max_to_mean": float(thread_n.max() / thread_n.mean()),
        "roller_max_to_mean": float(roller.max() / roller.mean()),
        "screw_max_contact_load_n": qs_max,
        "nut_max_contact_load_n": qn_max,
        "screw_max_pressure_mpa": p_s * 1e-6,
        "nut_max_pressure_mpa": p_n * 1e-6,
        "max_pressure_mpa": max(p_s, p_n) * 1e-6,
        "open_contacts": int(np.sum(q_s <= 0.0) + np.sum(q_n <= 0.0)),
        "unloaded_rollers": int(np.sum(roller <= 1e-9 * force / roller.size)),
    }


def stiffness_row(design: PRSADesign, phasing: str = "off") -> dict[str, Any]:
    """The stiffness job of one design (its ``errors`` as gaps, at ``axial_preload_n``; the lead
    errors read with ``phasing``, :func:`mbs_models.manufacturing_errors.lead_error_fraction`)."""
    from mbs_models.load_share import three_body_from_design

    return share_metrics(design, three_body_from_design(design, design.axial_preload_n, phasing=phasing))


def model_share(design: PRSADesign, preset: str, phasing: str = "off") -> tuple[Any, ThreeBodyLoadDistribution]:
    """(model options, the three-body share the preset's model holds) of a design; ``phasing``
    replaces the preset's contact layout (``ModelOptions.phasing``: the contacts' axial positions
    and where the lead errors are read)."""
    from dataclasses import replace

    from mbs_models.contacts import model_thread_share
    from mbs_models.presets import get_preset

    options = get_preset(preset).options_for(None)
    if phasing != options.phasing:
        options = replace(options, phasing=phasing)
    share = model_thread_share(design, options)
    if share.three_body is None:  # pragma: no cover - the study's designs are three-body
        raise SampleFailure("the model's share is not three-body")
    return options, share.three_body


def modes_row(design: PRSADesign, preset: str, phasing: str = "off") -> dict[str, Any]:
    """The modes job of one design: the share metrics and f1, f2 and their contact-loss forces
    (``phasing``: as :func:`model_share`)."""
    from mbs_models.contact_loss import contact_approach_maps, contact_opening_forces_n
    from mbs_models.linear import build_linear_model, solve_modes

    options, solved = model_share(design, preset, phasing)
    row = share_metrics(design, solved)
    roller = solved.screw_side_roller_loads_n.sum(axis=1)
    floating = np.flatnonzero(roller <= 1e-9 * solved.axial_load_n / roller.size)
    if floating.size:
        raise SampleFailure(
            f"roller {int(floating[0])} carries no load ({floating.size} roller(s) with every contact open: gaps larger "
            f"than the approach at {solved.axial_load_n:g} N); the linear model has no stiffness for a floating roller"
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        model = build_linear_model(design, options)
        result = solve_modes(model, 12)
        elastic = result.elastic
        if elastic.size == 0:
            raise SampleFailure("no elastic mode among the lowest 12")
        first = int(elastic[0])
        axial = result.first_of("axial")
        row["f1_hz"] = float(result.frequencies_hz[first])
        row["f2_hz"] = None if axial is None else float(result.frequencies_hz[axial])
        row["f1_label"] = result.labels[first]
        flank = options.spring_model == "flank"
        maps = contact_approach_maps(model) if flank else None
        for mode, index in ((1, first), (2, axial)):
            first_open = share_open = None
            if index is not None and flank:
                direction = np.array([0.0, 0.0, 1.0]) if result.labels[index] == "axial" else np.array([1.0, 0.0, 0.0])
                forces, preload = contact_opening_forces_n(model, float(result.frequencies_hz[index]),
                                                           direction @ model.point_map(0.0), maps)
                first_open, share_open = opening_forces(forces, preload)
            row[f"mode{mode}_contact_loss_n"] = first_open
            row[f"mode{mode}_contact_loss_{LOSS_SHARE_PCT:g}pct_n"] = share_open
    return row


def hbm_row(design: PRSADesign, preset: str, modes: tuple[int, ...] = HBM_MODES,
            lumped_contacts: int | None = HBM_LUMPED_CONTACTS, phasing: str = "off") -> dict[str, Any]:
    """The hbm job of one design: the share metrics of the preset's model (three-body, as
    ``modes``) and, per analysed mode, the harmonic balance of the nonlinear model with the
    errors (:func:`comparisons.hbm.solve.harmonic_balance_system`: its own static equilibrium,
    re-centred): one branch at ``prsa hbm``'s highest default force of the mode, its peak, and
    the contact-loss force at resonance (:func:`mbs_models.steady_state.resonance.contact_loss_at_resonance`),
    as the sweep's hbm job computes them (:mod:`comparisons.sweeps.hbm_job`).  ``modes``: the
    analysed modes (1 the swing, 2 the axial mode); ``lumped_contacts``: the contact fidelity
    (None: one contact per thread, :data:`HBM_LUMPED_CONTACTS`); ``phasing``: the model's contact
    layout and where the lead errors are read (:func:`model_share`; ``prsa hbm --phasing``).
    Raises :class:`SampleFailure` with the reason when the equilibrium or a branch fails."""
    import math

    from comparisons.hbm.describe import branch_failure
    from comparisons.hbm.solve import BranchTask, sensor_rows, solve_branch
    from comparisons.hbm.static_state import harmonic_balance_system
    from mbs_models.contact_system import reduce_contact_system
    from mbs_models.steady_state.system import linear_modes
    from mbs_models.error_equilibrium import ErrorEquilibriumFailure, nonlinear_nominal_design
    from mbs_models.steady_state.resonance import contact_loss_at_resonance

    _, solved = model_share(design, preset, phasing)
    row = share_metrics(design, solved)
    spec, plans, model, nominal_systems = _hbm_nominal(nonlinear_nominal_design(design), preset, tuple(modes),
                                                       lumped_contacts, phasing)
    frf_spec = spec.frf_spec()
    static = None
    for plan in plans:
        m = plan.mode
        b, c = sensor_rows(model, plan, frf_spec.force_z_m)
        try:
            full, static = harmonic_balance_system(design, model, b, c, nominal_systems[m])
        except ErrorEquilibriumFailure as exc:
            raise SampleFailure(str(exc)) from None
        reduced = reduce_contact_system(full, min(spec.reduction, full.coordinate_count)).system
        linear_hz = np.maximum(linear_modes(reduced)[0], 0.0) / (2.0 * math.pi)
        force = float(plan.amplitudes_n[-1])
        band = (2.0 * math.pi * plan.low_hz, 2.0 * math.pi * plan.high_hz)
        branch = solve_branch(BranchTask(m, plan.label, force, reduced, band, spec.harmonics, None)).branch
        failure = branch_failure(branch, f"f{m} ({plan.label}) at {force:.4g} N", plan)
        if failure is not None:
            raise SampleFailure(failure)
        peak = branch.peak
        loss = contact_loss_at_resonance(reduced, branch)
        values = {
            "label": plan.label,
            "linear_hz": float(linear_hz[np.argmin(np.abs(linear_hz - plan.linear_hz))]),
            "force_n": force,
            "peak_hz": None if peak is None else peak.frequency_hz,
            "peak_um": None if peak is None else 1e6 * peak.response_amplitude,
            "contact_loss_force_n": loss.force_n,
            "contact_loss_hz": loss.frequency_hz,
        }
        row.update({f"mode{m}_{k}": v for k, v in values.items()})
    if static is not None:
        row.update(hb_open_contacts=static["open_contacts"], hb_min_contact_force_n=static["min_contact_force_n"],
                   hb_max_contact_force_n=static["max_contact_force_n"])
    else:  # pragma: no cover - the study's designs are three-body
        row.update(hb_open_contacts=0, hb_min_contact_force_n=None, hb_max_contact_force_n=None)
    return row


@functools.lru_cache(maxsize=4)
def _hbm_nominal(nominal: PRSADesign, preset: str, modes: tuple[int, ...],
                 lumped_contacts: int | None, phasing: str = "off") -> tuple[Any, list[Any], Any, dict[int, Any]]:
    """(the HBM spec, the plans of the analysed modes, the linear model, per mode the full
    contact system) of the nominal nonlinear design: the same for every sample of a study
    (only the gaps differ), so built once per process (a pure function, memoised)."""
    from comparisons.frf.spec import model_options, plan_run
    from comparisons.hbm.solve import HBMSpec, sensor_rows
    from mbs_models.contact_system import contact_system
    from mbs_models.linear import build_linear_model

    from dataclasses import replace

    changes = () if phasing == "off" else (("phasing", phasing),)  # as prsa hbm --phasing: the preset's bands
    spec = HBMSpec(preset=preset, modes=max(modes), backbones=False, lumped_contacts=lumped_contacts,
                   model_changes=changes)
    frf_spec = spec.frf_spec()
    options = replace(model_options(frf_spec), **dict(changes))
    # the bands and forces of the nominal nonlinear design: every sample is driven alike
    plans = [plan for plan in plan_run(nominal, frf_spec)[0] if plan.mode in modes]
    model = build_linear_model(nominal, options)
    systems = {plan.mode: contact_system(model, *sensor_rows(model, plan, frf_spec.force_z_m)) for plan in plans}
    return spec, plans, model, systems


def opening_forces(forces: np.ndarray, preload: np.ndarray) -> tuple[float | None, float | None]:
    """(the force at which the first loaded contact opens, the force at which the opened
    contacts carried :data:`LOSS_SHARE_PCT` % of the preload) from per-contact opening forces."""
    finite = np.isfinite(forces)
    if not np.any(finite):
        return None, None
    order = np.argsort(forces[finite], kind="stable")
    f, q = forces[finite][order], preload[finite][order]
    reached = np.flatnonzero(np.cumsum(q) >= 0.01 * LOSS_SHARE_PCT * float(q.sum()))
    return float(f[0]), float(f[reached[0]]) if reached.size else None


# -- the task ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SampleTask:
    """Everything one sample needs; pickled to the engine's workers."""

    index: int
    key: str
    job: str
    preset: str | None
    design: PRSADesign
    hbm_modes: tuple[int, ...] = HBM_MODES
    hbm_contacts: int | None = HBM_LUMPED_CONTACTS
    phasing: str = "off"


@dataclass(frozen=True)
class SampleBatch:
    """Consecutive samples of one engine task (``index``, ``key``: the first sample's, for the engines)."""

    index: int
    key: str
    tasks: tuple[SampleTask, ...]

    @classmethod
    def of(cls, tasks: list[SampleTask]) -> SampleBatch:
        return cls(tasks[0].index, f"samples-{tasks[0].index}-{tasks[-1].index}", tuple(tasks))


def compute(task: SampleTask) -> dict[str, Any]:
    """The result row of one sample (raises on failure)."""
    if task.job == "stiffness":
        return stiffness_row(task.design, task.phasing)
    if task.job == "modes":
        return modes_row(task.design, task.preset or "physical", task.phasing)
    if task.job == "hbm":
        return hbm_row(task.design, task.preset or "physical", task.hbm_modes, task.hbm_contacts, task.phasing)
    raise ValueError(f"unknown tolerance job {task.job!r}")


def run_sample(task: SampleTask) -> dict[str, Any]:
    """One sample: ``{"index", "key", "status", "result", "error", "wall_s", "worker"}``.

    ``status`` is ``"done"`` or ``"failed"`` with ``error`` one line: the reason of a
    :class:`SampleFailure` or a design error, else ``Type: message`` (the point file keeps
    the traceback of an unexpected failure).  BLAS and OpenMP are held to one thread, so a
    sample gives the same numbers on every engine.
    """
    import threadpoolctl

    started = time.perf_counter()
    out: dict[str, Any] = {"index": task.index, "key": task.key, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        with threadpoolctl.threadpool_limits(1), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            row = compute(task)
        out.update(status="done", result=json_safe(row), error=None)
    except (SampleFailure, ParameterError) as exc:
        out.update(status="failed", result=None, error=" ".join(str(exc).split()))
    except Exception as exc:  # a failed sample is data: recorded, the study goes on
        out.update(status="failed", result=None, error=f"{type(exc).__name__}: {' '.join(str(exc).split())}",
                   traceback=traceback.format_exc(limit=-8))
    out["wall_s"] = time.perf_counter() - started
    return out


def run_sample_batch(batch: SampleBatch) -> dict[str, Any]:
    """Every sample of a batch (:func:`run_sample` each): ``{"index", "key", "batch": [outcome, ...]}``."""
    return {"index": batch.index, "key": batch.key, "batch": [run_sample(task) for task in batch.tasks]}


def samples_per_task(job: str, samples: int, workers: int) -> int:
    """Samples per engine task: ``samples // (TASKS_PER_WORKER workers)`` within [1, the job's maximum]."""
    most = MAX_SAMPLES_PER_TASK.get(job, 1)
    return max(1, min(most, int(samples) // (TASKS_PER_WORKER * max(1, int(workers)))))
