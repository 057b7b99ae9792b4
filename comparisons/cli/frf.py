"""``prsa frf``: nonlinear time-domain FRFs at several force amplitudes, with run
directories, locks, checkpoints and ``--resume``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any, Sequence

from comparisons.cli.arguments import (
    _checkpoint_rejections,
    _PRESET_HELP,
    UsageError,
    _add_allow_long,
    _add_common,
    _add_damping,
    _add_physics,
    _add_preload_state,
    _add_screw_options,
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
    _preset_name,
    _quiet_exudyn,
    _screw_choice,
    _solver_step,
)
from comparisons.runtime.errors import (
    RunFailed,
    RunInterrupted,
)
from mbs_models.presets import DEFAULT_PRESET


def _output_directory(args: argparse.Namespace, what: str = "FRF run") -> Path | None:
    """``--out`` of a run: not locked by another run, and -- without ``--resume`` --
    not holding an earlier run (which would be overwritten)."""
    from comparisons.runtime.checkpoints import lock_owner

    if not args.out:
        return None
    out = Path(args.out)
    owner = lock_owner(out)
    if owner is not None:
        raise UsageError(f"--out {args.out} is being written by another prsa run (pid {owner}); wait for it or choose another --out")
    if not args.resume and (out / "run.json").exists():
        raise UsageError(
            f"--out {args.out} already holds an {what} (run.json); add --resume to continue it, or choose a new directory"
        )
    return out


def _resume_command(argv: Sequence[str]) -> str:
    words = [w for w in argv if w != "--resume" and w != "--debug"]
    return "prsa " + shlex.join(words + ["--resume"])


def _cmd_frf(args: argparse.Namespace) -> None:
    from comparisons.frf.runs import linear_reference, prepare_frf_run, run_frf
    from comparisons.frf.spec import FRFRunSpec, fitted_spec, model_options
    from comparisons.runtime.checkpoints import atomic_write_text, directory_lock

    default = FRFRunSpec()
    screw, modes = _screw_choice(args, default.screw, default.screw_modes)
    design = _physics_design(args)
    changes = _physics_changes(args)
    if changes.get("nut") == "elastic":
        raise UsageError("--nut elastic is implemented in the linear model only; prsa frf (Exudyn) allows --nut ground or rigid")
    damping = _damping_changes(args, model_options(FRFRunSpec(preset=args.preset)).damping)
    try:
        replace(model_options(FRFRunSpec(preset=args.preset)), **changes)
    except ValueError as exc:
        raise UsageError(f"{_physics_options_text(args)}: {exc}") from None
    directions = ("up", "down") if args.direction == "both" else (args.direction,)
    try:
        spec = FRFRunSpec(
            preset=args.preset,
            amplitudes_n=args.amplitudes,
            band_hz=args.band,
            method=args.method,
            directions=directions,  # type: ignore[arg-type]
            modes=args.modes,
            lumped_contacts=args.contacts if args.contacts_given else FRFRunSpec().lumped_contacts,
            screw=screw,  # type: ignore[arg-type]
            screw_modes=modes,
            damping=damping,
            model_changes=tuple(changes.items()),
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the directory of the run to resume)")
    if args.contacts_given:
        _check_contacts(spec.lumped_contacts, design)
    notes = []
    if not args.contacts_given and fitted_spec(spec, design) is not spec:
        spec = fitted_spec(spec, design)
        notes.append(f"the design has {design.threads_per_roller} threads per roller, fewer than the default "
                     f"{FRFRunSpec().lumped_contacts} lumped contacts: running lumped:{spec.lumped_contacts} (one per thread)")
    _check_model(design, model_options(spec), args, nonlinear="error-gaps")
    if not design.errors.is_zero and spec.screw != "reduced":
        raise UsageError(f"--screw {spec.screw} with manufacturing errors ([errors]): the Exudyn model holds the axial "
                         "load at the design's by an extra force at the screw end, which only the reduced screw's "
                         "coordinates carry; allowed: --screw reduced (the default)")
    out = _output_directory(args)
    # bands, amplitudes and cost are checked before anything is simulated
    plans, facts, _ = _solver_step("planning the run", lambda: prepare_frf_run(design, spec, args.workers, args.allow_long))
    for note in notes:
        print(f"prsa: note: {note}", file=sys.stderr)
    _geometry_notes(design, args)
    _quiet_exudyn()
    lock = directory_lock(out) if out is not None else _no_lock()
    with lock:
        try:
            result = run_frf(design, spec, args.out, resume=args.resume, progress=not args.json, workers=args.workers,
                             planned=(plans, facts))
        except OSError as exc:
            raise RunFailed(_disk_failure(exc, args.out)) from exc
        _checkpoint_rejections(args, result.rejected_checkpoints)
        if out is not None:
            from comparisons.frf.plots import plot_backbones, plot_frf_run

            try:
                atomic_write_text(out / "frf.json", json.dumps(result.to_dict(), allow_nan=False, indent=1))
                if result.jobs and not result.interrupted:  # an interrupt stops at once: no figures
                    reference = linear_reference(design, spec, result.plans)
                    plot_frf_run(result, out / "frf.png", reference)
                    plot_backbones(result, out / "backbones.png")
                    from comparisons.measured.compare import model_frfs
                    from comparisons.measured.files import write_frf_csv, write_uff58

                    curves = model_frfs(result)
                    if curves:
                        write_frf_csv(out / "frf_curves.csv", curves)
                        write_uff58(out / "frf.uff", curves)
            except OSError as exc:
                raise RunFailed(_disk_failure(exc, args.out)) from exc
    _emit(args, result)
    done = sum(1 for job in result.jobs if job.complete)
    total = sum(len(p.amplitudes_n) for p in result.plans)
    if result.interrupted:
        kept = (f"{done} of {total} jobs finished and are saved in {args.out}; resume with: {_resume_command(args.argv)}"
                if out is not None else f"{done} of {total} jobs had finished (nothing saved: no --out)")
        raise RunInterrupted(f"interrupted: {kept}")
    if not result.ok:
        problems = result.problems()
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        saved = f"; the finished jobs are in {args.out}, --resume reruns the rest" if out is not None else ""
        raise RunFailed(f"{total - done} of {total} jobs did not give a valid result: {problems[0] if problems else 'jobs missing'}"
                        f"{more}{saved}")


class _no_lock:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: Any) -> None:
        return None


def _disk_failure(exc: OSError, out: str | None) -> str:
    where = f" {exc.filename}" if exc.filename else ""
    kept = f"; the jobs finished before it are kept in {out} (--resume goes on)" if out else ""
    return f"writing{where} failed: {exc.strerror or exc}{kept}"


def _frf_default_screw() -> str:
    from comparisons.frf.spec import FRFRunSpec

    spec = FRFRunSpec()
    return spec.screw if spec.screw == "beam" else f"reduced:{spec.screw_modes}"


def _register_frf(sub: Any) -> None:
    """Add ``prsa frf`` to the sub-parsers ``sub``."""
    p = sub.add_parser("frf", help="nonlinear time-domain FRFs at several force amplitudes (Exudyn)")
    p.add_argument("--preset", type=_preset_name, default=DEFAULT_PRESET, metavar="NAME", help=_PRESET_HELP)
    p.add_argument("--amplitudes", type=_amplitudes, default=None, metavar="N,N,..",
                   help="force amplitudes [N] for every mode (default: per mode 0.05, 0.4, 1.0 x its contact-loss force estimate)")
    p.add_argument("--band", type=_band, default=None, metavar="LOW:HIGH", help="one band for all modes [Hz] (default: +-12 %% around each mode)")
    p.add_argument("--method", choices=("sweep", "stepped"), default="sweep",
                   help="excitation: sweep, a linear swept sine at the rate 2 (zeta f)^2 with its free-decay tail "
                        "(FFT-ratio FRF and tracking-filter envelope), or stepped, a stepped sine that settles at "
                        "each of 21 frequencies (first-harmonic FRF points) (default sweep; docs/frf.md)")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="sweep or step the band upwards, downwards or both ways (default both: up and down "
                        "differ where the response jumps)")
    p.add_argument("--modes", type=int, choices=(1, 2), default=2, help="analyse f1 only (1) or f1 and f2 (2, default)")
    p.add_argument("--contacts", type=_contacts, default=None, metavar="per-thread|lumped:N",
                   help="contact fidelity of the Exudyn model (default: the benchmarked default fidelity)")
    _add_screw_options(p, _frf_default_screw())
    _add_physics(p)  # the physics options of modes/study/crosscheck (--nut elastic: linear model only)
    _add_damping(p)
    _add_preload_state(p)
    p.add_argument("--workers", type=_count("--workers", 1, 64), default=None, help="parallel processes (default: all cores)")
    p.add_argument("--out", metavar="DIR", type=_output_dir("--out"), help="write every finished amplitude, frf.json and figures here")
    p.add_argument("--resume", action="store_true", help="reuse the finished amplitudes in --out DIR")
    _add_allow_long(p)
    _add_common(p)
    p.set_defaults(handler=_cmd_frf)
