"""The ``hbm`` job of ``prsa sweep``: a nonlinear design map point by harmonic balance.

Per design point and analysed mode (f1, the swing, and f2, the axial mode, as
``prsa hbm``; ``modes = 1``: f1 only), at the mode's default force of ``prsa hbm``
(its highest default amplitude, 1.0 x the linear contact-loss estimate; or
``force_fraction`` x that estimate):

* one frequency-response branch over the mode's band (as :func:`comparisons.hbm.solve.solve_branch`:
  H harmonics, the reduction to ``reduction`` modes + 2 static corrections, Floquet
  stability at every point by ``stability_method``: ``"monodromy"`` (default here, the
  monodromy matrix of :mod:`mbs_models.steady_state.monodromy`, about 5x cheaper than
  Hill's method per point) or ``"hill"`` (as ``prsa hbm``); docs/harmonic_balance.md,
  "Stability by the monodromy matrix", compares the two on the default branches);
* its peak (``Branch.peak``: the largest *stable* response where stability is
  computed; ``unstable_peak``, the largest unstable one, when the branch has it),
  whether the peak is stable, the folds (count, lowest and highest frequency: the
  bistable band) and the Neimark-Sacker interval (the frequencies where the branch is
  unstable only through a complex pair of Floquet multipliers, neither +1 nor -1:
  :func:`neimark_sacker_interval`);
* the contact-loss force at resonance: the peak followed in the force amplitude
  until a contact first opens there (:func:`mbs_models.steady_state.resonance.contact_loss_at_resonance`),
  its frequency, whether that peak is stable (Hill), and the linear estimate beside it.

A point whose branch has no solution or stops before the end of its band fails
(``RuntimeError`` with the mode, the force and the solver's reason: the sweep records
it as a failed point).  A contact-loss search that ends without a force leaves its
columns empty and says why in the point's ``warnings``.

Options (the ``[hbm]`` table) are parsed by :func:`parse_options`, which raises
:class:`~mbs_models.parameter_ranges.ParameterError` naming ``hbm.<option>``
(``comparisons.sweeps.jobs`` turns it into its ``SweepSpecError``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

import numpy as np

from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.presets import DEFAULT_PRESET

#: Default contact-loss search tolerance: relative width of the force bracket.
DEFAULT_FORCE_TOLERANCE = 2e-3


@dataclass(frozen=True)
class HBMJobOptions:
    """Options of the ``hbm`` job (``[hbm]`` table); defaults as ``prsa hbm``."""

    modes: int = 2
    force_fraction: float | None = None
    harmonics: int = 5
    reduction: int = 10
    contact_loss: bool = True
    force_tolerance: float = DEFAULT_FORCE_TOLERANCE
    stability_method: str = "monodromy"


def _error(key: str, message: str, allowed: str) -> ParameterError:
    return ParameterError(f"hbm.{key}", message, allowed)


def _integer(key: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _error(key, f"hbm.{key} = {value!r} is out of range; allowed integers [{low}, {high}]", f"[{low}, {high}]")
    return value


def _real(key: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (low < value <= high):
        raise _error(key, f"hbm.{key} = {value!r} is out of range; allowed ({low:g}, {high:g}]", f"({low:g}, {high:g}]")
    return float(value)


def parse_options(raw: Mapping[str, Any] | None, preset: str | None) -> HBMJobOptions:
    """The ``[hbm]`` table as :class:`HBMJobOptions` (ParameterError naming ``hbm.<option>``)."""
    from comparisons.hbm.solve import MAX_HARMONICS, MAX_REDUCTION

    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise _error("options", f"[hbm] must be a table of job options, got {raw!r}", "a table")
    known = {f.name for f in fields(HBMJobOptions)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise _error(unknown[0], f"unknown option hbm.{unknown[0]}; known: {', '.join(sorted(known))}", "a known option")
    options = HBMJobOptions()
    changes: dict[str, Any] = {}
    if "modes" in raw:
        changes["modes"] = _integer("modes", raw["modes"], 1, 2)
    if "harmonics" in raw:
        changes["harmonics"] = _integer("harmonics", raw["harmonics"], 1, MAX_HARMONICS)
    if "reduction" in raw:
        changes["reduction"] = _integer("reduction", raw["reduction"], 1, MAX_REDUCTION)
    if "force_fraction" in raw:
        changes["force_fraction"] = _real("force_fraction", raw["force_fraction"], 0.0, 100.0)
    if "force_tolerance" in raw:
        changes["force_tolerance"] = _real("force_tolerance", raw["force_tolerance"], 0.0, 0.5)
    if "contact_loss" in raw:
        if not isinstance(raw["contact_loss"], bool):
            raise _error("contact_loss", f"hbm.contact_loss = {raw['contact_loss']!r} is not allowed; allowed: true, false",
                         "true, false")
        changes["contact_loss"] = raw["contact_loss"]
    if "stability_method" in raw:
        from mbs_models.steady_state.stability import STABILITY_METHODS

        if raw["stability_method"] not in STABILITY_METHODS:
            allowed = ", ".join(f'"{m}"' for m in STABILITY_METHODS)
            raise _error("stability_method", f"hbm.stability_method = {raw['stability_method']!r} is not allowed; "
                         f"allowed: {allowed}", allowed)
        changes["stability_method"] = raw["stability_method"]
    return replace(options, **changes)


_MODE_COLUMNS = (
    "label", "linear_hz", "force_n", "peak_hz", "peak_um", "peak_stable", "unstable_peak_hz", "unstable_peak_um",
    "folds", "fold_low_hz", "fold_high_hz", "ns_low_hz", "ns_high_hz",
    "contact_loss_force_n", "contact_loss_hz", "contact_loss_stable", "contact_loss_linear_n",
)


def columns(options: HBMJobOptions) -> tuple[str, ...]:
    """Result columns: per mode m, ``mode{m}_<quantity>`` (docs/sweeps.md)."""
    return tuple(f"mode{m}_{name}" for m in range(1, options.modes + 1) for name in _MODE_COLUMNS)


def map_columns(options: HBMJobOptions) -> tuple[str, ...]:
    """Mapped columns: the contact-loss force at resonance and the peak frequency of each mode."""
    mapped = [f"mode{m}_contact_loss_force_n" for m in range(1, options.modes + 1)] if options.contact_loss else []
    return tuple(mapped + [f"mode{m}_peak_hz" for m in range(1, options.modes + 1)])


def neimark_sacker_interval(branch: Any, tolerance: float = 1e-6) -> tuple[float, float] | None:
    """Lowest and highest frequency [Hz] where the branch is unstable through a complex pair only.

    Per point, the margin ``max Re lambda - tolerance Omega`` over the Floquet exponents
    whose multiplier ``exp(lambda T)`` is complex
    (:func:`mbs_models.steady_state.bifurcations.exponent_class`: not a multiplier
    through +1, a fold, nor through -1, a period doubling); a point counts where that margin is >= 0 and every other
    exponent is stable (so the saddles of a middle branch do not).  Where the margin changes sign between two points, the end is
    the Neimark-Sacker point located on the branch in that segment
    (``branch.bifurcations``, type ``"neimark-sacker"``, when the branch has them), else
    interpolated linearly in Omega.  None if no point is unstable that way (or no
    stability was computed).
    """
    exponents = getattr(branch, "floquet_exponents", None)
    if exponents is None or not getattr(branch, "stability_computed", False) or branch.point_count == 0:
        return None
    from mbs_models.steady_state.bifurcations import exponent_class

    omega = np.asarray(branch.omega_rad_s, dtype=float)
    # the bifurcations' own classes (CLASS_TOLERANCE): complex, not a multiplier through +1 or -1
    complex_part = np.array([exponent_class(row, float(w)) == "complex" for row, w in zip(exponents, omega)])
    margin = np.where(complex_part, exponents.real, -np.inf).max(axis=1) - tolerance * omega
    real_margin = np.where(complex_part, -np.inf, exponents.real).max(axis=1) - tolerance * omega
    unstable = (margin >= 0.0) & (real_margin < 0.0)
    if not np.any(unstable):
        return None
    located = [2.0 * math.pi * float(_field(e, "frequency_hz")) for e in getattr(branch, "bifurcations", None) or ()
               if _field(e, "type") == "neimark-sacker" and _field(e, "frequency_hz") is not None]
    ends = list(omega[unstable])
    for i in np.flatnonzero(unstable[:-1] != unstable[1:]):
        a, b = margin[i], margin[i + 1]
        if not (np.isfinite(a) and np.isfinite(b) and (a < 0.0) != (b < 0.0)
                and max(real_margin[i], real_margin[i + 1]) < 0.0):
            continue
        lo, hi = sorted((omega[i], omega[i + 1]))
        inside = [w for w in located if lo <= w <= hi]
        ends.append(inside[0] if inside else float(omega[i] + a / (a - b) * (omega[i + 1] - omega[i])))
    return min(ends) / (2.0 * math.pi), max(ends) / (2.0 * math.pi)


def _field(event: Any, name: str) -> Any:
    """``event.name`` or ``event[name]`` (a bifurcation as an object or a dict)."""
    if isinstance(event, Mapping):
        return event.get(name)
    return getattr(event, name, None)


def _peak_stable(branch: Any, peak: Any) -> bool | None:
    """Whether the peak is a stable state: ``Branch.peak`` is the largest *stable* response
    where stability was computed, so it is stable whenever it exists; None if there is no
    peak or stability was not computed."""
    if peak is None or not branch.stability_computed or branch.point_count == 0:
        return None
    return True


def run(design: PRSADesign, preset: str | None, options: HBMJobOptions) -> dict[str, Any]:
    """One design point (module docstring): ``{column: value, "warnings": [...]}``."""
    from comparisons.frf.spec import model_options, plan_run
    from comparisons.hbm.describe import branch_failure
    from comparisons.hbm.solve import BranchTask, HBMSpec, sensor_rows, solve_branch
    from mbs_models.contact_system import contact_system, reduce_contact_system
    from mbs_models.linear import build_linear_model
    from mbs_models.steady_state.resonance import contact_loss_at_resonance

    spec = HBMSpec(preset=preset or DEFAULT_PRESET, modes=options.modes, harmonics=options.harmonics,
                   reduction=options.reduction, backbones=False)
    frf_spec = spec.frf_spec()
    plans, _ = plan_run(design, frf_spec)
    model = build_linear_model(design, model_options(frf_spec))
    row: dict[str, Any] = {}
    messages: list[str] = []
    for plan in plans:
        m = plan.mode
        force = (plan.amplitudes_n[-1] if options.force_fraction is None
                 else options.force_fraction * plan.contact_loss_force_n)
        b, c = sensor_rows(model, plan, frf_spec.force_z_m)
        full = contact_system(model, b, c)
        reduced = reduce_contact_system(full, min(options.reduction, full.coordinate_count)).system
        band = (2.0 * math.pi * plan.low_hz, 2.0 * math.pi * plan.high_hz)
        branch = solve_branch(BranchTask(m, plan.label, float(force), reduced, band, options.harmonics, None,
                                         stability_method=options.stability_method)).branch
        title = f"f{m} ({plan.label}) at {force:.4g} N"
        failure = branch_failure(branch, title, plan)
        if failure is not None:
            raise RuntimeError(failure)
        peak = branch.peak
        unstable = getattr(branch, "unstable_peak", None)
        folds = sorted(e.frequency_hz for e in branch.folds)
        ns = neimark_sacker_interval(branch)
        values: dict[str, Any] = {
            "label": plan.label,
            "linear_hz": plan.linear_hz,
            "force_n": float(force),
            "peak_hz": None if peak is None else peak.frequency_hz,
            "peak_um": None if peak is None else 1e6 * peak.response_amplitude,
            "peak_stable": _peak_stable(branch, peak),
            "unstable_peak_hz": None if unstable is None else unstable.frequency_hz,
            "unstable_peak_um": None if unstable is None else 1e6 * unstable.response_amplitude,
            "folds": len(folds),
            "fold_low_hz": folds[0] if folds else None,
            "fold_high_hz": folds[-1] if folds else None,
            "ns_low_hz": None if ns is None else ns[0],
            "ns_high_hz": None if ns is None else ns[1],
            "contact_loss_force_n": None,
            "contact_loss_hz": None,
            "contact_loss_stable": None,
            "contact_loss_linear_n": plan.contact_loss_force_n,
        }
        if options.contact_loss:
            loss = contact_loss_at_resonance(reduced, branch, force_tolerance=options.force_tolerance)
            values.update(contact_loss_force_n=loss.force_n, contact_loss_hz=loss.frequency_hz,
                          contact_loss_stable=loss.stable)
            if loss.force_n is None:
                messages.append(f"{title}: no contact-loss force at resonance: {loss.message}")
        row.update({f"mode{m}_{k}": v for k, v in values.items()})
    row["warnings"] = messages
    return row
