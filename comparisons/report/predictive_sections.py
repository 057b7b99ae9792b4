"""The report's nonlinear consequences of the predictive preset (issue 20, item 7): the
harmonic balance of ``physical`` (no fitted scalar) beside the default run's
``study-calibrated`` at the top default force of each mode (docs/stiffness_chain.md,
"Nonlinear consequences of the predictive preset").

:func:`predictive_spec` is the run ``prsa hbm --preset physical`` makes, restricted to the
top default force of each mode (1.0 × its linear contact-loss force estimate) and without
backbones: the same plan, model, band, H, R and stability, so each of its branches equals
the full run's branch of that force (every branch is an independent task of the same
inputs).  :func:`compute_predictive` runs it (in the report's background process) and
returns a :class:`PredictiveRun` that also holds a failure instead of raising;
:func:`predictive_section` writes ``predictive_preset.csv`` and returns the Markdown
subsection of the harmonic-balance section.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace
from typing import Any

from comparisons.frf.spec import FRFRunSpec
from comparisons.hbm.solve import HBMSpec
from comparisons.output.tables import fixed, markdown_table, number, percent, yes_no

#: The predictive preset (``physical-identified`` cannot be built: docs/stiffness_chain.md).
PREDICTIVE_PRESET = "physical"
#: The forces of the run, as fractions of each mode's linear contact-loss force estimate:
#: the top default level only (``FRFRunSpec().amplitude_fractions``).
PREDICTIVE_FRACTIONS = (max(FRFRunSpec().amplitude_fractions),)


@dataclass(frozen=True)
class FractionHBMSpec(HBMSpec):
    """An :class:`HBMSpec` whose default forces are ``amplitude_fractions`` × each mode's
    contact-loss estimate (``HBMSpec`` itself has the FRF run's default fractions); all else
    as ``HBMSpec``."""

    amplitude_fractions: tuple[float, ...] = PREDICTIVE_FRACTIONS

    def frf_spec(self) -> FRFRunSpec:
        return replace(super().frf_spec(), amplitude_fractions=self.amplitude_fractions)

    def to_dict(self) -> dict[str, Any]:
        return super().to_dict() | {"amplitude_fractions": list(self.amplitude_fractions)}


def predictive_spec(base: HBMSpec, preset: str = PREDICTIVE_PRESET) -> FractionHBMSpec:
    """``prsa hbm --preset <preset>`` at the report's contact fidelity (``base``'s, the
    default run's), at the top default force of each mode, without backbones, one worker
    (the report's background process has one core)."""
    default = HBMSpec()
    kept = {f.name: getattr(default, f.name) for f in fields(HBMSpec)}  # the CLI's defaults ...
    kept["lumped_contacts"] = base.lumped_contacts  # ... at the report's fidelity (fitted to the design)
    return FractionHBMSpec(**(kept | {"preset": preset, "amplitudes_n": None, "backbones": False, "workers": 1}))


@dataclass(frozen=True, eq=False)
class PredictiveRun:
    """The predictive preset's HB run (``result``: a :class:`comparisons.hbm.solve.HBMResult`)
    or why it failed (``error``), with its wall time [s]."""

    spec: FractionHBMSpec
    result: Any | None
    error: str | None
    wall_s: float


def compute_predictive(design: Any, base: HBMSpec) -> PredictiveRun:
    """The HB run of :func:`predictive_spec`; a failure is returned, not raised (the report
    says the section failed and goes on)."""
    from comparisons.hbm.solve import run_hbm

    spec = predictive_spec(base)
    started = time.perf_counter()
    try:
        result, error = run_hbm(design, spec), None
    except Exception as exc:  # noqa: BLE001 - any failure of this section is reported, not raised
        result, error = None, f"{type(exc).__name__}: {exc}"
    return PredictiveRun(spec, result, error, time.perf_counter() - started)


def failed_run(base: HBMSpec, error: BaseException | str) -> PredictiveRun:
    """A :class:`PredictiveRun` that failed outside :func:`compute_predictive` (e.g. the
    background process died)."""
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return PredictiveRun(predictive_spec(base), None, text, 0.0)


@dataclass(frozen=True)
class TopBranch:
    """One preset's branch at the top force of one mode, as the section shows it."""

    preset: str
    mode: int
    label: str
    linear_hz: float
    contact_loss_force_n: float
    amplitude_n: float
    peak_hz: float | None  # the largest *stable* response
    folds_hz: tuple[float, ...]
    other_bifurcations: tuple[tuple[str, float], ...]  # (type, Hz) of the non-fold ones
    open_intervals_hz: tuple[tuple[float, float], ...]  # stable states with an open contact
    onset_hz: float | None  # the first open contact along the path (stable or not)
    completed: bool
    message: str

    @property
    def shift(self) -> float | None:
        return None if self.peak_hz is None else self.peak_hz / self.linear_hz - 1.0


def top_branches(result: Any) -> list[TopBranch]:
    """Each mode's highest-force branch of an HB run (its plan's linear frequency and
    contact-loss estimate)."""
    out = []
    for plan in result.plans:
        branches = result.branches_of(plan.mode)
        if not branches:
            continue
        hb = branches[-1]
        br = hb.branch
        out.append(TopBranch(
            result.spec.preset, plan.mode, hb.label, float(plan.linear_hz), float(plan.contact_loss_force_n),
            float(hb.amplitude_n), None if br.peak is None else float(br.peak.frequency_hz),
            tuple(float(e.frequency_hz) for e in br.folds),
            tuple((e.type, float(e.frequency_hz)) for e in br.bifurcations if e.type != "fold"),
            tuple((float(lo), float(hi)) for lo, hi in hb.contact_open_intervals_hz),
            hb.contact_loss_onset_hz, bool(br.completed), str(br.message)))
    return out


#: Short names of the bifurcation types in the text.
_SHORT = {"branch-point": "BP", "period-doubling": "PD", "neimark-sacker": "NS"}


def _shift_text(row: TopBranch) -> str:
    if row.peak_hz is None:
        return "–"
    return f"{fixed(row.peak_hz - row.linear_hz, 1)} Hz ({percent(row.shift)})"


def _intervals(row: TopBranch) -> str:
    return ", ".join(f"{fixed(lo, 1)}–{fixed(hi, 1)}" for lo, hi in row.open_intervals_hz) or "none"


def _folds(row: TopBranch) -> str:
    from comparisons.report.hbm_sections import folds_text

    return folds_text(list(row.folds_hz))


def _completed(row: TopBranch) -> str:
    return yes_no(row.completed) + ("" if row.completed else f" ({row.message})")


def hertz_share(chain: Any) -> float | None:
    """The Hertz contacts' part of the whole axial path's compliance (the series sum of the
    stiffness chain): ``total / hertz_threads``; None without a chain."""
    if chain is None:
        return None
    hertz = chain.link("hertz_threads").stiffness_n_per_m
    return float(chain.total_n_per_m / hertz) if hertz > 0.0 else None


def _ratio_text(ratio: float) -> str:
    """A positive ratio of two shifts: ``1/157`` below 1, ``2.3 ×`` above."""
    return f"1/{fixed(1.0 / ratio, 0)}" if ratio < 1.0 else f"{number(ratio, 3)} ×"


def _link_text(calibrated: list[TopBranch], physical: list[TopBranch], data: Any) -> str:
    """Which link makes the difference, with the numbers of this run (docs/stiffness_chain.md)."""
    from mbs_models.presets import get_preset

    name = calibrated[0].preset if calibrated else data.hbm.spec.preset
    scale = get_preset(name).options.stiffness_scale
    text = ("**Which link makes the difference: the split between in-Hertz and series compliance.** "
            f"In `{name}` the whole compliance of the thread path (teeth, bodies, bearings, housing: the stiffness scale "
            f"{number(scale, 3)} on every contact's Hertz tangent) sits inside the δ^1.5 law, so the whole modal spring "
            f"softens as the contacts unload. In `{PREDICTIVE_PRESET}` the Hertz contacts (physical, scale 1) are in series "
            "with linear springs")
    chain = getattr(data, "chain", None)
    closed = None if chain is None else chain.closed_form_chain
    share = hertz_share(closed)
    if share is not None:
        k = {link.name: link.stiffness_n_per_m * 1e-6 for link in closed.links}
        text += (f": in the stiffness chain at {number(closed.axial_load_n)} N with the closed-form teeth (the preset's), "
                 f"the thread contacts in parallel are {number(k['hertz_threads'])} N/µm, the teeth and rings "
                 f"{number(k['teeth'])} N/µm, the solved zone {number(closed.zone_n_per_m * 1e-6)} N/µm and the whole "
                 f"axial path {number(closed.total_n_per_m * 1e-6)} N/µm, so the Hertz contacts hold "
                 f"{percent(share, 1).lstrip('+')} of the path's compliance "
                 f"({number(closed.total_n_per_m * 1e-6)} / {number(k['hertz_threads'])}); the rest is linear: the screw "
                 f"shaft {number(k['screw_shaft'])}, the thrust bearing {number(k['screw_support'])} and the housing "
                 f"{number(k['nut_support'])} N/µm, and the teeth")
    text += "."
    pairs = [(c, p) for c in calibrated for p in physical if p.mode == c.mode and c.shift and p.shift is not None]
    if pairs:
        text += f" The stable peaks' shifts at the top force, `{PREDICTIVE_PRESET}` against `{name}`: " + "; ".join(
            f"f{c.mode} ({c.label}) {percent(p.shift)} against {percent(c.shift)}"
            + (f" ({_ratio_text(p.shift / c.shift)})" if p.shift / c.shift > 0.0 else "")
            + f", at the contact-loss estimates {number(p.contact_loss_force_n, 3)} and {number(c.contact_loss_force_n, 3)} N"
            for c, p in pairs) + "."
        axial = [(c, p) for c, p in pairs if c.label == "axial" and p.shift / c.shift > 0.0]
        if share is not None and axial:
            c, p = axial[0]
            ratio = p.shift / c.shift
            text += (f" On the axial mode the ratio of the shifts ({_ratio_text(ratio)}) is "
                     + ("smaller still than" if ratio < share else "larger than" if ratio > share else "equal to")
                     + f" the Hertz share of the axial path ({percent(share, 1).lstrip('+')}).")
    if share is not None:
        text += (" The series sum is a static reading of the axial path, not the modal strain energy in the Hertz parts "
                 "(not computed).")
    return text


def predictive_section(data: Any, files: Any) -> str:
    """The subsection (module docstring)."""
    run: PredictiveRun = data.predictive
    calibrated = top_branches(data.hbm)
    physical = [] if run.result is None else top_branches(run.result)
    rows = calibrated + physical
    files.csv("predictive_preset.csv", f"the top-force HB branch of each mode, {calibrated[0].preset if calibrated else ''} "
              f"and {PREDICTIVE_PRESET}", ["preset", "mode", "label", "linear_hz", "amplitude_n",
                                            "contact_loss_force_estimate_n", "stable_peak_hz", "peak_shift", "folds_hz",
                                            "other_bifurcations_hz", "contact_open_intervals_hz",
                                            "contact_loss_onset_along_path_hz", "completed"],
              [[r.preset, r.mode, r.label, r.linear_hz, r.amplitude_n, r.contact_loss_force_n, r.peak_hz, r.shift,
                list(r.folds_hz), [[t, f] for t, f in r.other_bifurcations], [list(iv) for iv in r.open_intervals_hz],
                r.onset_hz, r.completed] for r in rows])
    table = markdown_table(
        ["preset", "mode", "linear [Hz]", "F [N]", "stable peak [Hz]", "shift", "folds [Hz]", "contact open, stable states [Hz]",
         "first open contact along the path [Hz]", "completed"],
        [[r.preset, f"f{r.mode} ({r.label})", fixed(r.linear_hz, 2), number(r.amplitude_n), fixed(r.peak_hz, 2),
          _shift_text(r), _folds(r), _intervals(r), "none" if r.onset_hz is None else fixed(r.onset_hz, 1), _completed(r)]
         for r in rows])
    others = "; ".join(f"{r.preset} f{r.mode}: " + ", ".join(f"{_SHORT.get(t, t)} {fixed(f, 1)}" for t, f in r.other_bifurcations)
                       for r in rows if r.other_bifurcations)
    fractions = ", ".join(number(f) for f in run.spec.amplitude_fractions)
    text = (
        "### Nonlinear consequences of the predictive preset\n\n"
        f"`{PREDICTIVE_PRESET}` (no fitted scalar; `physical-identified` cannot be built, docs/stiffness_chain.md) beside "
        f"the default run's `{calibrated[0].preset if calibrated else data.hbm.spec.preset}` at the top default force of "
        f"each mode ({fractions} × its linear contact-loss force estimate): the run `prsa hbm --preset {PREDICTIVE_PRESET}` "
        "makes, at that force only and without backbones (its branches are those of the full run; the lower forces are in "
        "docs/stiffness_chain.md). The shift is the stable peak against the linear frequency; 'contact open' gives the "
        "intervals where a stable state has an open contact, 'first open contact' the first point along the continuation "
        "path where a contact opens (stable or not)."
    )
    if run.result is None:
        return (text + f"\n\n**This part failed**: the `{PREDICTIVE_PRESET}` HB run stopped with {run.error}. The "
                "calibrated rows alone:\n\n" + table)
    text += f" `{PREDICTIVE_PRESET}` computed in {run.wall_s:.0f} s (one process).\n\n" + table
    if others:
        text += f"\n\nOther bifurcations on these branches [Hz]: {others}" + (
            f"; `{PREDICTIVE_PRESET}` has none." if not any(r.other_bifurcations for r in physical) else ".")
    return text + "\n\n" + _link_text(calibrated, physical, data)
