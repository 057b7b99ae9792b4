"""The spec of a tolerance study (``prsa tolerance``) and its samples.

A study names a tolerance class (:mod:`mbs_models.tolerance_classes`), a number of samples, a
seed, a job (``stiffness``: the three-body load share and stiffness; ``modes``: that and the
linear model's f1, f2 and contact-loss forces; ``hbm``: the share and the harmonic balance of
the nonlinear model with the errors, its peaks and contact-loss forces at resonance), for
``modes`` and ``hbm`` a modelling preset, the axial
load, and the base design (its own ``[errors]`` are kept, the sampled errors added).  Every
sample is built here, before anything runs: its errors (seeded, :func:`sample_errors`), its
design (``load_share = "three-body"``: only that share holds per-contact gaps) and its key,
the fingerprint of what it computes.  Bad input raises :class:`ToleranceSpecError` naming the
option and its allowed range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from contact_laws.assembly import PHASINGS

from comparisons.sweeps.store import MANIFEST_FORMAT, canonical_json, sha256_text
from mbs_models.design_files import design_to_toml
from mbs_models.manufacturing_errors import ManufacturingErrors
from mbs_models.parameter_ranges import ParameterError
from mbs_models.parameters import PRSADesign
from mbs_models.presets import PRESETS
from mbs_models.tolerance_classes import (
    SOURCE,
    ToleranceClass,
    get_tolerance_class,
    sample_errors,
    sampled_fields,
)

#: The jobs of a tolerance study.
JOBS = ("stiffness", "modes", "hbm")
#: Most samples of one study.
MAX_SAMPLES = 100_000
#: Largest seed (numpy's SeedSequence takes any integer >= 0; this keeps the CLI's range plain).
MAX_SEED = 2**63 - 1
#: The preset of the ``modes`` job unless given: physical Hertz threads (an error of a few
#: micrometres against the real approach of about 1.7 µm), physical masses and supports.
DEFAULT_MODES_PRESET = "physical"
#: The default ``--samples`` of ``--job hbm`` is not different (``--samples`` is required); a
#: sample of ``hbm`` takes about 6-7 s on one core of the 2-core machine (two modes: a branch and
#: the contact-loss search each), so 10 samples on 2 workers take about 40 s.
HBM_SECONDS_PER_SAMPLE = 7.0


class ToleranceSpecError(ParameterError):
    """A tolerance study is invalid: names the option (``--samples``) and its allowed range."""


@dataclass(frozen=True)
class ToleranceSample:
    """One sample: its index, its sampled errors, its design (base errors + sampled) and key."""

    index: int
    errors: ManufacturingErrors
    design: PRSADesign
    key: str

    def values(self, spec: ToleranceSpec) -> dict[str, float]:
        """The sampled errors as table columns (:meth:`ToleranceSpec.input_columns`)."""
        return error_columns(self.errors, spec.base)


def error_columns(errors: ManufacturingErrors, design: PRSADesign) -> dict[str, float]:
    """Columns of the sampled errors: screw and nut lead, every roller's pitch error, every start."""
    out: dict[str, float] = {
        "screw_lead_error_um": float(errors.screw_lead_error_um),
        "nut_lead_error_um": float(errors.nut_lead_error_um),
    }
    pitch = errors.roller_pitch_error_um
    for i in range(design.roller_count):
        value = pitch[i] if isinstance(pitch, tuple) and pitch else (0.0 if isinstance(pitch, tuple) else pitch)
        out[f"roller_pitch_error_um_r{i}"] = float(value)
    for body, starts in (("screw", design.screw_starts), ("nut", design.nut_starts)):
        offsets = getattr(errors, f"{body}_start_offsets_um")
        if starts > 1:
            for k in range(starts):
                out[f"{body}_start_offset_um_k{k}"] = float(offsets[k]) if offsets else 0.0
    return out


@dataclass(frozen=True)
class ToleranceSpec:
    """A validated tolerance study (module docstring).

    Attributes
    ----------
    tolerance_class : ToleranceClass
    samples : int
    seed : int
    job : {"stiffness", "modes"}
    preset : str or None
        Modelling preset of ``modes`` (None for ``stiffness``).
    axial_load_n : float
        The axial load every sample carries (the base design's preload unless given).
    base : PRSADesign
        The base design, ``load_share = "three-body"``, ``axial_preload_n = axial_load_n``.
    base_source : str
        Where the base design came from (a path or ``"default"``).
    hbm_modes : tuple of int
        The modes the ``hbm`` job analyses: 1 the swing (f1), 2 the axial mode (f2).
    hbm_contacts : int or None
        The contact fidelity of the ``hbm`` job: None one contact per thread (default), N the
        threads of each roller lumped into N springs (``--contacts lumped:N``).
    phasing : {"off", "helical"}
        Where each roller meets the screw's and the nut's lead errors (``--phasing``;
        :func:`mbs_models.manufacturing_errors.lead_error_fraction`): ``"off"`` every roller at
        the same thread positions (default, the three-body model's own layout), ``"helical"``
        shifted with the roller azimuth along the multi-start helix, so that a lead error
        also moves load between the rollers (docs/tolerance.md, "Helical phasing").
    """

    tolerance_class: ToleranceClass
    samples: int
    seed: int
    job: str
    preset: str | None
    axial_load_n: float
    base: PRSADesign
    base_source: str = "default"
    hbm_modes: tuple[int, ...] = (1, 2)
    hbm_contacts: int | None = None
    phasing: str = "off"

    @cached_property
    def sample_list(self) -> tuple[ToleranceSample, ...]:
        """Every sample, built once (seeded errors, design, key)."""
        return tuple(self.sample(k) for k in range(self.samples))

    def sample(self, index: int) -> ToleranceSample:
        """Sample ``index`` (the same for every number of samples: seeded by (seed, index))."""
        b = self.base
        errors = sample_errors(self.tolerance_class, seed=self.seed, index=index, roller_count=b.roller_count,
                               thread_count=b.threads_per_roller, pitch_m=b.thread_pitch_m,
                               screw_starts=b.screw_starts, nut_starts=b.nut_starts)
        design = replace(b, errors=b.errors.plus(errors))
        key = sha256_text(canonical_json(self.options_dict()) + design_to_toml(design))[:16]
        return ToleranceSample(index, errors, design, key)

    def options_dict(self) -> dict[str, Any]:
        """What every sample's result depends on besides its design (part of its key)."""
        out: dict[str, Any] = {"job": self.job, "preset": self.preset}
        if self.job == "hbm":
            out["hbm_modes"] = list(self.hbm_modes)
            out["hbm_contacts"] = self.hbm_contacts
        if self.phasing != "off":  # "off" keeps the keys of the studies made before the option
            out["phasing"] = self.phasing
        return out

    def input_columns(self) -> tuple[str, ...]:
        return tuple(error_columns(ManufacturingErrors(), self.base))

    def result_columns(self) -> tuple[str, ...]:
        from comparisons.tolerance.jobs import result_columns

        return result_columns(self.job, self.hbm_modes)

    def columns(self) -> tuple[str, ...]:
        """Columns of ``samples.csv``: sample, the sampled errors, the results, status, error."""
        return ("sample",) + self.input_columns() + self.result_columns() + ("status", "error")

    def to_dict(self) -> dict[str, Any]:
        """JSON view of the study (the manifest's ``spec``; its fingerprint)."""
        length = self.base.threads_per_roller * self.base.thread_pitch_m
        return {
            "class": self.tolerance_class.name,
            "class_definition": self.tolerance_class.to_dict(length),
            "class_source": SOURCE,
            "samples": self.samples,
            "seed": self.seed,
            "job": self.job,
            "preset": self.preset,
            **({"hbm_modes": list(self.hbm_modes), "hbm_contacts": self.hbm_contacts} if self.job == "hbm" else {}),
            "axial_load_n": self.axial_load_n,
            "phasing": self.phasing,
            "sampled_errors": list(sampled_fields()),
            "design_errors": self.base.errors.nonzero_dict(),
            "base_source": self.base_source,
            "base_design_sha256": sha256_text(design_to_toml(self.base)),
        }

    @property
    def fingerprint(self) -> str:
        spec = self.to_dict()
        spec.pop("base_source")  # where the base came from does not change a result
        if spec["phasing"] == "off":  # the fingerprint of the studies made before the option
            spec.pop("phasing")
        return sha256_text(canonical_json(spec))

    def manifest(self) -> dict[str, Any]:
        """The store's manifest (:class:`comparisons.sweeps.store.SweepStore`): the spec, its
        fingerprint, the base design and every sample's key."""
        return {
            "format": MANIFEST_FORMAT,
            "kind": "tolerance",
            "spec": self.to_dict(),
            "spec_sha256": self.fingerprint,
            "base_design_toml": design_to_toml(self.base),
            "keys": [s.key for s in self.sample_list],
        }

    def default_out_dir(self) -> Path:
        return Path("tolerance") / f"{self.tolerance_class.name}-{self.job}-n{self.samples}-seed{self.seed}"


def make_tolerance_spec(
    tolerance_class: Any,
    samples: Any,
    seed: Any = 0,
    job: Any = "stiffness",
    preset: Any = None,
    axial_load_n: Any = None,
    base: PRSADesign | None = None,
    base_source: str = "default",
    hbm_modes: Any = (1, 2),
    hbm_contacts: Any = None,
    phasing: Any = "off",
) -> ToleranceSpec:
    """Validate a study and build its spec (every sample is built lazily, once).

    Raises
    ------
    ToleranceSpecError
        Naming the option: an unknown class (``--class``), a sample count outside
        [1, MAX_SAMPLES] (``--samples``), a negative seed (``--seed``), an unknown job or
(``--job``), a preset for ``stiffness`` or an unknown one (``--preset``), a
        load that is not positive (``--axial-load``).
    """
    try:
        tclass = get_tolerance_class(tolerance_class, "--class")
    except ParameterError as exc:
        raise ToleranceSpecError("--class", f"{exc}; prsa tolerance --classes lists them", exc.allowed) from None
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise ToleranceSpecError("--samples", f"--samples = {samples!r} is out of range; allowed integers [1, {MAX_SAMPLES}]",
                                 f"[1, {MAX_SAMPLES}]")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ToleranceSpecError("--seed", f"--seed = {seed!r} is out of range; allowed integers [0, 2^63 - 1]",
                                 "[0, 2^63 - 1]")
    if job not in JOBS:
        raise ToleranceSpecError("--job", f"--job {job!r} is not a tolerance job; allowed: stiffness, modes, hbm",
                                 "stiffness, modes, hbm")
    if job == "stiffness" and preset is not None:
        raise ToleranceSpecError("--preset", "--preset applies to --job modes and --job hbm only (the stiffness job is "
                                 "the three-body share of the design itself)", "--job modes, --job hbm")
    if job in ("modes", "hbm"):
        preset = DEFAULT_MODES_PRESET if preset is None else preset
        if preset not in PRESETS:
            raise ToleranceSpecError("--preset", f"unknown preset {preset!r}; allowed: {', '.join(PRESETS)}", ", ".join(PRESETS))
    modes = tuple(hbm_modes) if isinstance(hbm_modes, (tuple, list)) else ()
    if not modes or not set(modes) <= {1, 2} or len(set(modes)) != len(modes):
        raise ToleranceSpecError("hbm_modes", f"hbm_modes = {hbm_modes!r} is not allowed; allowed: (1,), (2,) or (1, 2) "
                                 "(1 the swing, 2 the axial mode)", "(1,), (2,), (1, 2)")
    base = PRSADesign() if base is None else base
    if hbm_contacts is not None:
        m = base.threads_per_roller
        if job != "hbm":
            raise ToleranceSpecError("--contacts", "--contacts applies to --job hbm only", "--job hbm")
        if isinstance(hbm_contacts, bool) or not isinstance(hbm_contacts, int) or not 1 <= hbm_contacts <= m:
            raise ToleranceSpecError("--contacts", f"--contacts lumped:{hbm_contacts} is out of range; allowed lumped:1 .. "
                                     f"lumped:{m} or per-thread", f"lumped:1 .. lumped:{m}, per-thread")
    if phasing not in PHASINGS:
        raise ToleranceSpecError("--phasing", f"--phasing {phasing!r} is not allowed; allowed: {', '.join(PHASINGS)}",
                                 ", ".join(PHASINGS))
    load = base.axial_preload_n if axial_load_n is None else axial_load_n
    if isinstance(load, bool) or not isinstance(load, (int, float)) or not (math.isfinite(load) and load > 0.0):
        raise ToleranceSpecError("--axial-load", f"--axial-load = {load!r} is out of range; allowed (0, inf) N", "(0, inf) N")
    try:
        design = replace(base, load_share="three-body", axial_preload_n=float(load))
    except ParameterError as exc:
        raise ToleranceSpecError("--axial-load", f"--axial-load: {exc}", exc.allowed) from None
    return ToleranceSpec(tclass, samples, seed, job, preset, float(load), design, base_source, tuple(sorted(modes)),
                         hbm_contacts, phasing)
