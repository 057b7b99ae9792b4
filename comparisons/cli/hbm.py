"""``prsa hbm``: steady-state nonlinear FRFs by harmonic balance.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from comparisons.cli.arguments import (
    _PRESET_HELP,
    UsageError,
    _add_allow_long,
    _add_common,
    _add_damping,
    _add_physics,
    _amplitudes,
    _band,
    _check_contacts,
    _check_model,
    _contacts,
    _count,
    _damping_changes,
    _emit,
    _geometry_notes,
    _output_dir,
    _physics_changes,
    _physics_design,
    _physics_options_text,
    _positive,
    _preset_name,
    _range_n,
    _solver_step,
)
from comparisons.runtime.errors import (
    RunFailed,
)
from comparisons.cli.efficiency import _friction_coefficient
from contact_laws.friction import REGULARISATION_VELOCITY_RANGE_M_PER_S as VELOCITY_RANGE
from mbs_models.presets import DEFAULT_PRESET

#: (harmonics, reduction) defaults of prsa hbm (comparisons.hbm.solve; cheap to import)
HBM_DEFAULTS = (5, 10)


def _cmd_hbm(args: argparse.Namespace) -> None:
    from comparisons.frf.spec import FRFRunSpec, check_plans, model_options, plan_run
    from comparisons.hbm.solve import HBMSpec, run_hbm
    from comparisons.runtime.checkpoints import atomic_write_text, directory_lock

    design = _physics_design(args)
    # physics and damping options change the model the HB solves; the bands and default
    # forces come from the preset's plan (as the report's compliance readings), so that
    # readings are driven by the same forces (comparisons/report/hbm_sections.py)
    changes = _physics_changes(args)
    damping = _damping_changes(args, model_options(FRFRunSpec(preset=args.preset)).damping)
    if damping is not None:
        changes["damping"] = damping
    try:
        spec = HBMSpec(
            preset=args.preset,
            amplitudes_n=args.amplitudes,
            band_hz=args.band,
            modes=args.modes,
            harmonics=args.harmonics,
            reduction=args.reduction,
            lumped_contacts=args.contacts if args.contacts_given else HBMSpec().lumped_contacts,
            workers=args.workers or os.cpu_count() or 1,
            model_changes=tuple(changes.items()),
            friction_coefficient=args.friction_coefficient,
            friction_velocity_m_per_s=args.friction_velocity,
            friction_law=args.friction_law,
            friction_stiffness_ratio=args.friction_stiffness_ratio,
        )
    except ValueError as exc:
        raise UsageError(_option_message(str(exc))) from None
    if args.friction_coefficient > 0.0 and args.track is not None:
        raise UsageError("--friction-coefficient with --track: the fold and Neimark-Sacker tracks are solved without "
                         "friction; allowed --friction-coefficient 0 with --track")
    if args.contacts_given:
        _check_contacts(spec.lumped_contacts, design)
    try:
        options = replace(model_options(spec.frf_spec()), **changes)
    except ValueError as exc:
        raise UsageError(f"{_physics_options_text(args)}: {exc}") from None
    _check_model(design, options, args, nonlinear="error-gaps" if args.track is None else True)
    out = Path(args.out) if args.out else None
    if out is not None:
        from comparisons.runtime.checkpoints import lock_owner

        owner = lock_owner(out)
        if owner is not None:
            raise UsageError(f"--out {args.out} is being written by another prsa run (pid {owner}); wait for it or choose another --out")
    # bands (a mode inside, enough half-power widths) and amplitudes (above the
    # solver's resolution) are checked before anything is solved; no FFT-bin limit
    plans, _ = _solver_step("planning the run", lambda: plan_run(design, spec.frf_spec()))
    check_plans(plans, replace(spec.frf_spec(), method="stepped"), time_domain=False)
    _check_band_range(plans, args)
    _check_bands_hold_the_changed_modes(design, spec, plans, changes, args)
    track = _track_spec(args, spec)
    if track is not None:
        _check_track(design, spec, track, plans)
    _check_cost(design, spec, options, plans, track, args)
    _geometry_notes(design, args)
    if track is not None:
        _run_track(design, spec, track, out, args)
        return
    progress = None if args.json else (lambda label: print(f"prsa hbm: {label}", file=sys.stderr, flush=True))
    result = _solver_step("the harmonic balance", lambda: run_hbm(design, spec, progress=progress))
    if out is not None:
        from comparisons.hbm.plots import branch_rows, plot_hbm
        from comparisons.measured.files import write_frf_csv, write_uff58
        from comparisons.output.tables import write_csv

        try:
            out.mkdir(parents=True, exist_ok=True)
            with directory_lock(out):
                atomic_write_text(out / "hbm.json", json.dumps(result.to_dict(), allow_nan=False, indent=1))
                plot_hbm(result, out / "hbm.png")
                if result.spec.friction_coefficient > 0.0:
                    from comparisons.hbm.friction_plot import plot_friction

                    plot_friction(result, out / "friction.png")
                write_csv(out / "hbm_branches.csv", ["mode", "label", "amplitude_n", "frequency_hz", "response_amplitude_um",
                                                     "stable", "contact_open_fraction"], branch_rows(result))
                records = result.frf_records()
                if records:
                    write_frf_csv(out / "hbm_frf.csv", records)
                    write_uff58(out / "hbm.uff", records)
        except OSError as exc:
            raise RunFailed(f"writing{' ' + exc.filename if exc.filename else ''} failed: {exc.strerror or exc}") from exc
    _emit(args, result)
    if result.incomplete:
        first = result.incomplete[0]
        more = f" (and {len(result.incomplete) - 1} more)" if len(result.incomplete) > 1 else ""
        raise RunFailed(
            f"{len(result.incomplete)} of {len(result.branches)} branches stopped early: mode {first.mode} at "
            f"{first.amplitude_n:g} N: {first.branch.message}{more}; the points computed are "
            f"{'in ' + str(args.out) if out is not None else 'printed above'}"
        )


def _track_spec(args: argparse.Namespace, spec: Any) -> Any:
    """The :class:`comparisons.hbm.track.TrackSpec` of ``--track`` (None without it); ``--over``,
    ``--range`` and ``--points`` need ``--track``."""
    from comparisons.hbm.track import TrackSpec

    if args.track is None:
        given = [o for o, v in (("--over", args.over), ("--range", args.range), ("--points", args.points)) if v is not None]
        if given:
            raise UsageError(f"{', '.join(given)} needs --track folds|neimark-sacker")
        return None
    over = args.over or "amplitude"
    if args.points is not None and args.track != "neimark-sacker":
        raise UsageError("--points sets the branches of --track neimark-sacker; --track folds follows the fold itself")
    if over == "amplitude" and args.amplitudes is not None:
        raise UsageError("--track ... --over amplitude varies the force itself: give its range with --range LOW:HIGH, "
                         "not --amplitudes")
    if over == "preload" and args.amplitudes is not None and len(args.amplitudes) != 1:
        raise UsageError(f"--track ... --over preload needs one force: --amplitudes with one value, got "
                         f"{len(args.amplitudes)}")
    return TrackSpec(kind=args.track, over=over, range_n=args.range,
                     points=args.points if args.points is not None else TrackSpec().points)


def _check_track(design: Any, spec: Any, track: Any, plans: Any) -> None:
    from comparisons.hbm.track import check_track_ranges

    try:
        _solver_step("checking the range", lambda: check_track_ranges(design, spec, track, plans))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _check_band_range(plans: Any, args: argparse.Namespace) -> None:
    """``--band`` within ``[f / BAND_RATIO_LIMIT, BAND_RATIO_LIMIT f]`` of every analysed mode
    (comparisons/hbm/cost.py): finite and ordered is checked when parsed, the mode inside
    and the half-power widths by :func:`comparisons.frf.spec.check_plans`."""
    from comparisons.hbm.cost import BAND_RATIO_LIMIT

    if args.band is None:
        return
    low, high = args.band
    for plan in plans:
        f = plan.linear_hz
        if low < f / BAND_RATIO_LIMIT or high > BAND_RATIO_LIMIT * f:
            raise UsageError(
                f"--band {low:g}:{high:g} is out of range for mode {plan.mode} ({plan.label}, {f:.4g} Hz); allowed "
                f"{f / BAND_RATIO_LIMIT:.4g} <= LOW < HIGH <= {BAND_RATIO_LIMIT * f:.4g} Hz (within a factor "
                f"{BAND_RATIO_LIMIT:g} of the mode)"
            )


def _check_cost(design: Any, spec: Any, options: Any, plans: Any, track: Any, args: argparse.Namespace) -> None:
    """The run's estimated cost (comparisons/hbm/cost.py) against the limit of ``prsa frf``
    (exit 2 naming ``--allow-long``)."""
    from comparisons.frf.cost import check_cost
    from comparisons.hbm.cost import HBMSize, default_time_samples, hbm_run_cost, track_cost
    from mbs_models.validation import contact_count

    contacts = _solver_step("estimating the cost", lambda: contact_count(design, options))
    time_samples = spec.time_samples or default_time_samples(spec.harmonics)
    size = HBMSize(spec.reduction + 3, int(contacts), spec.harmonics, time_samples)
    sizes = [size for _ in plans]
    if track is None:
        cost = hbm_run_cost(sizes, [len(p.amplitudes_n) for p in plans], spec.backbones, spec.workers)
        hint = "lower --harmonics or --reduction, or give fewer --amplitudes or --modes 1"
    else:
        cost = track_cost(sizes, track.kind, track.points + 6)
        hint = "lower --harmonics or --reduction, or give --modes 1" + (
            " or fewer --points" if track.kind == "neimark-sacker" else "")
    check_cost(cost, args.allow_long, "prsa hbm", hint)


def _run_track(design: Any, spec: Any, track: Any, out: Path | None, args: argparse.Namespace) -> None:
    """``prsa hbm --track``: the tracks, printed, and with ``--out`` track.json and track.png."""
    from comparisons.hbm.track import plot_tracks, run_track
    from comparisons.runtime.checkpoints import atomic_write_text, directory_lock

    progress = None if args.json else (lambda label: print(f"prsa hbm: {label}", file=sys.stderr, flush=True))
    result = _solver_step("the bifurcation track", lambda: run_track(design, spec, track, progress=progress))
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
            with directory_lock(out):
                atomic_write_text(out / "track.json", json.dumps(result.to_dict(), allow_nan=False, indent=1))
                plot_tracks(result, out / "track.png")
        except OSError as exc:
            raise RunFailed(f"writing{' ' + exc.filename if exc.filename else ''} failed: {exc.strerror or exc}") from exc
    _emit(args, result)
    failed = [t for t in result.tracks if not t.curve.completed]
    if failed:
        raise RunFailed(f"the track of mode {failed[0].mode} ({failed[0].label}) stopped early: {failed[0].curve.message}; "
                        f"the points computed are {'in ' + str(args.out) if out is not None else 'printed above'}")


def _check_bands_hold_the_changed_modes(design: Any, spec: Any, plans: Any, changes: dict[str, Any],
                                         args: argparse.Namespace) -> None:
    """Options that move the linear modes (thread phasing, the nut, the flank
    arrangement) must leave each analysed mode inside its band, which comes from the
    preset's plan; otherwise the branches would miss the resonance (exit 2)."""
    from comparisons.frf.spec import plan_run

    moving = {k: v for k, v in changes.items() if k not in ("compliance", "damping")}
    if not moving:
        return
    frf_spec = replace(spec.frf_spec(), model_changes=tuple(moving.items()))
    changed, _ = _solver_step("planning the run", lambda: plan_run(design, frf_spec))
    for plan, moved in zip(plans, changed):
        if not (plan.low_hz < moved.linear_hz < plan.high_hz):
            raise UsageError(
                f"{_physics_options_text(args)} moves mode {plan.mode} ({plan.label}) from {plan.linear_hz:.4g} Hz "
                f"to {moved.linear_hz:.4g} Hz ({moved.label}), outside its band {plan.low_hz:.4g}:{plan.high_hz:.4g} Hz "
                f"(the bands and default forces come from the preset's model); give a --band around it, e.g. --band "
                f"{moved.low_hz:.4g}:{moved.high_hz:.4g}"
            )


def _option_message(message: str) -> str:
    """Name the command-line option in a spec error (``harmonics = 0 ...`` -> ``--harmonics 0 ...``)."""
    for name in ("harmonics", "reduction", "amplitudes_n", "band_hz", "modes", "time_samples", "friction_coefficient"):
        option = "--" + name.replace("_n", "").replace("_hz", "").replace("_", "-")
        if message.startswith(name + " "):
            return option + message[len(name):]
    return message


def _register_hbm(sub: Any) -> None:
    """Add ``prsa hbm`` to the sub-parsers ``sub``."""
    p = sub.add_parser("hbm", help="steady-state nonlinear FRFs by harmonic balance: branches, stability, folds, backbones")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--modes", type=int, choices=(1, 2), default=2, help="analyse f1 only (1) or f1 and f2 (2, default)")
    p.add_argument("--amplitudes", type=_amplitudes, default=None, metavar="N,N,..",
                   help="force amplitudes [N] for every mode (default: as prsa frf, per mode 0.05, 0.4, 1.0 x its contact-loss force estimate)")
    p.add_argument("--band", type=_band, default=None, metavar="LOW:HIGH", help="one band for all modes [Hz] (default: as prsa frf)")
    p.add_argument("--harmonics", type=_count("--harmonics", 1, 64), default=HBM_DEFAULTS[0], metavar="H",
                   help=f"harmonics H, 1-64 (default {HBM_DEFAULTS[0]}; docs/harmonic_balance.md)")
    p.add_argument("--reduction", type=_count("--reduction", 1, 200), default=HBM_DEFAULTS[1], metavar="R",
                   help=f"normal modes of the reduced model, 1-200, plus 2 static corrections (default {HBM_DEFAULTS[1]})")
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N",
                   help="contact fidelity (default: as prsa frf)")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"),
                   help="write hbm.json, hbm.png, hbm_branches.csv, hbm_frf.csv and hbm.uff here (and friction.png with "
                        "--friction-coefficient)")
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None,
                   help="parallel processes for the branches and backbones (default: all cores; the result does not depend on it)")
    p.add_argument("--track", choices=("folds", "neimark-sacker"), default=None,
                   help="follow the folds (continuation of the fold point) or the Neimark-Sacker points (continuation "
                        "of the NS point) in a second parameter, with the cusp or onset; writes track.json and track.png "
                        "with --out (docs/harmonic_balance.md)")
    p.add_argument("--over", choices=("amplitude", "preload"), default=None,
                   help="--track parameter: the force amplitude [N] (default) or the total axial preload [N] at the "
                        "mode's top default force (or the one --amplitudes value)")
    p.add_argument("--range", type=_range_n, default=None, metavar="LOW:HIGH",
                   help="--track parameter range [N] (default: amplitude 0.2-1 x the mode's top default force; "
                        "preload 0.5-1.5 x the design's)")
    p.add_argument("--points", type=_count("--points", 2, 50), default=None, metavar="N",
                   help="--track neimark-sacker: branches inside the range searched for a start when neither end "
                        "has a Neimark-Sacker point, 2-50 (default 5)")
    p.add_argument("--friction-coefficient", type=_friction_coefficient, default=0.0, metavar="MU",
                   help="friction at every thread contact (the law: --friction-law), [0, 0.5] (default 0: none); "
                        "the branches give its equivalent damping ratio (docs/harmonic_balance.md, 'Friction at the contacts')")
    p.add_argument("--friction-law", choices=("elastic-coulomb", "regularised-coulomb"), default="elastic-coulomb",
                   help="elastic-coulomb (default): a stuck contact is a tangential spring (Mindlin), a sliding one "
                        "carries mu N (Jenkins element; no Floquet stability); regularised-coulomb: mu N tanh-like in "
                        "the slip speed, viscous below --friction-velocity")
    p.add_argument("--friction-stiffness-ratio", type=_positive("--friction-stiffness-ratio", "", high=10.0), default=None,
                   metavar="RATIO",
                   help="elastic-coulomb: the stuck contact's tangential over normal stiffness, (0, 10] (default "
                        "Mindlin's 4 G*/E* of the two materials: 0.82 for steel)")
    p.add_argument("--friction-velocity", type=_positive("--friction-velocity", "m/s", high=VELOCITY_RANGE[1],
                                                             low=VELOCITY_RANGE[0]), default=1e-4, metavar="M_PER_S",
                   help="regularised-coulomb: the regularisation velocity [m/s], 1e-9-1 (default 1e-4): viscous below "
                        "it, Coulomb above it")
    _add_allow_long(p)
    # the physics options of modes/study/crosscheck and the contact damping: the model the
    # HB solves (the bands and default forces stay the preset's, as in the report's readings)
    _add_physics(p)
    _add_damping(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_hbm)
