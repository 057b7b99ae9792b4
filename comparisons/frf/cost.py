"""Cost of a run, estimated before it starts, and the limit beyond which it is refused.

A time-domain FRF run costs ``sum over jobs (setup + steps x step cost)``, where

* the steps of a job are ``directions x (sweep + tail) / h`` of its band plan
  (:class:`comparisons.frf.spec.BandPlan`);
* the step cost of the Exudyn model is ``STEP_S + STEP_PER_COORDINATE_S x ODE2
  coordinates + STEP_PER_CONTACT_S x contacts`` (generalized-alpha with modified
  Newton, about 2 iterations per step, the vectorised Hertz contacts and the
  post-step contact check that ``prsa frf`` uses);
* the set-up of a job (build, static preload, linearisation by finite
  differences, whose 2 right-hand sides per coordinate each evaluate every
  contact) ``SETUP_S + SETUP_PER_PRODUCT_S x coordinates x contacts``.

The jobs run on ``workers`` processes: the wall time is the larger of the longest
job and the total over the workers.  The memory is the time records held per
running job (``RECORD_BYTES_PER_SAMPLE`` per output sample: the recorder's 9
channels, the FFT and the envelope).

Calibration (2-core machine of the project, shared with other jobs while
measured; docs/performance.md has the quiet-machine figures, up to 3 x faster):
the reduced design of tests/reduced.py (234 coordinates, 110 contacts) 1.4-1.6 ms/step, default fidelity
(306, 330) 1.9-2.5 ms/step, 30 rollers (420, 900) 3.4 ms/step, per-thread
(654, 1650) 6.1 ms/step; set-up 0.6 s, 0.7 s, 2.4 s, 10.6 s.  The model gives
these within 20 %; whole runs are estimated to within a factor 2 (README).  All four
are beam-screw models, whose coordinates
:func:`mbs_models.validation.exudyn_coordinates` has always counted as built.  The
reduced screw (the ``prsa frf`` default) has far fewer (96 at the default fidelity
against 306: 30 modal coordinates and the rollers; the earlier count gave it the
beam's), and the same coefficients fit it, checked on the shared machine at a
load of 4: 0.66-0.96 ms/step measured against 1.04 estimated (default fidelity, its
Newton tolerance), 1.4-2.3 against 1.7 (per-thread, 96 coordinates, 1650 contacts),
0.54-0.74 against 0.93 (tests/reduced.py, 110 contacts), set-up 0.76, 2.45 and 0.47 s
against 0.82, 2.08 and 0.61 s; ``prsa frf --direction up --amplitudes 1`` took 30.8 s
(1.35 ms/step in both jobs) against 20 s estimated (45 s with the old count), while the
beam's default model ran at 4.7 ms/step against 2.3 at the same time.

``RUN_TIME_LIMIT_S`` is the documented limit: a run estimated beyond it is refused
unless ``--allow-long``; a run that needs more memory than the machine has is
refused always.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

from comparisons.runtime.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from comparisons.frf.spec import BandPlan, FRFRunSpec
    from mbs_models.parameters import PRSADesign

STEP_S = 0.3e-3
STEP_PER_COORDINATE_S = 6.0e-6
STEP_PER_CONTACT_S = 0.5e-6
SETUP_S = 0.5
SETUP_PER_PRODUCT_S = 1.0e-5
RECORD_BYTES_PER_SAMPLE = 200.0

#: Longest run (estimated wall time) started without ``--allow-long`` [s]: 30 min.
RUN_TIME_LIMIT_S = 1800.0
#: Largest memory of a run's time records without ``--allow-long`` [bytes].
RUN_MEMORY_LIMIT_BYTES = 4.0 * 2**30


class CostLimitError(InputError):
    """The run's estimated cost exceeds the limit (exit status 2)."""


@dataclass(frozen=True)
class RunCost:
    """Estimated cost of a run."""

    what: str
    steps: float
    cpu_s: float
    wall_s: float
    memory_bytes: float
    workers: int

    def describe(self) -> str:
        parts = [f"about {duration_text(self.wall_s)}"]
        if self.steps:
            parts.append(f"{self.steps:.3g} time steps on {self.workers} process(es)")
        parts.append(f"{bytes_text(self.memory_bytes)} of time records")
        return ", ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return {"what": self.what, "steps": self.steps, "cpu_s": self.cpu_s, "wall_s": self.wall_s,
                "memory_bytes": self.memory_bytes, "workers": self.workers}

    def __add__(self, other: "RunCost") -> "RunCost":
        return RunCost(f"{self.what} + {other.what}", self.steps + other.steps, self.cpu_s + other.cpu_s,
                       self.wall_s + other.wall_s, max(self.memory_bytes, other.memory_bytes),
                       max(self.workers, other.workers))


def duration_text(seconds: float) -> str:
    if not math.isfinite(seconds) or seconds > 3.15e9:
        return "forever (more than a century)"
    for unit, scale in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.2g} s"


def bytes_text(size: float) -> str:
    if not math.isfinite(size):
        return "unbounded memory"
    for unit, scale in (("TiB", 2.0**40), ("GiB", 2.0**30), ("MiB", 2.0**20)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size / 1024:.3g} KiB"


def step_cost_s(coordinates: int, contacts: int) -> float:
    """Wall time of one time step of the Exudyn model [s]."""
    return STEP_S + STEP_PER_COORDINATE_S * coordinates + STEP_PER_CONTACT_S * contacts


def setup_cost_s(coordinates: int, contacts: int) -> float:
    """Build, preload and linearisation of the Exudyn model [s]."""
    return SETUP_S + SETUP_PER_PRODUCT_S * coordinates * contacts


def _model_size(design: "PRSADesign", spec: "FRFRunSpec") -> tuple[int, int]:
    from comparisons.frf.spec import model_options
    from mbs_models.validation import contact_count, exudyn_coordinates

    options = model_options(spec)
    # the jobs' model: its actuation at the force point (the reduced screw's static modes)
    return exudyn_coordinates(design, options, spec.force_z_m), contact_count(design, options)


def frf_run_cost(
    design: "PRSADesign", spec: "FRFRunSpec", plans: "Sequence[BandPlan]", workers: int | None = None,
    skip: int = 0,
) -> RunCost:
    """Estimated cost of an FRF run (module docstring); ``skip`` jobs already done (resume)."""
    coordinates, contacts = _model_size(design, spec)
    per_step = step_cost_s(coordinates, contacts)
    setup = setup_cost_s(coordinates, contacts)
    jobs: list[tuple[float, float]] = []  # (steps, samples) per job
    for plan in plans:
        for _ in plan.amplitudes_n:
            if spec.method == "sweep":
                steps = plan.record_s / plan.time_step_s
            else:
                from comparisons.frf.spec import _stepped_schedule

                schedule = _stepped_schedule(plan, 1.0, "up", spec.stepped_points)
                steps = schedule.total_duration_s / plan.time_step_s
            steps *= len(spec.directions)
            jobs.append((steps, steps / plan.output_every))
    jobs = jobs[skip:] if skip else jobs
    if not jobs:
        return RunCost("FRF run", 0.0, 0.0, 0.0, 0.0, 0)
    n_workers = max(1, min(len(jobs), workers or os.cpu_count() or 1))
    times = [setup + steps * per_step for steps, _ in jobs]
    cpu = float(sum(times))
    wall = max(max(times), cpu / n_workers)
    # the records of one sweep direction at a time per running job, kept until the job ends
    per_job = [samples * RECORD_BYTES_PER_SAMPLE for _, samples in jobs]
    memory = sum(sorted(per_job, reverse=True)[:n_workers])
    return RunCost("FRF run", float(sum(s for s, _ in jobs)), cpu, wall, float(memory), n_workers)


def crosscheck_cost(design: "PRSADesign", coordinates: int, contacts: int) -> RunCost:
    """The Exudyn cross-check: build, preload and one linearisation (central
    differences: twice the set-up's right-hand sides)."""
    return RunCost("cross-check", 0.0, 2.0 * setup_cost_s(coordinates, contacts),
                   2.0 * setup_cost_s(coordinates, contacts), 0.0, 1)


def physical_memory_bytes() -> float:
    """Physical memory of the machine (inf if unknown)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):  # pragma: no cover
        return math.inf


def check_cost(cost: RunCost, allow_long: bool, command: str, hint: str = "") -> None:
    """Refuse (:class:`CostLimitError`) a run beyond ``RUN_TIME_LIMIT_S`` /
    ``RUN_MEMORY_LIMIT_BYTES`` unless ``allow_long``, and beyond the machine's
    memory always."""
    memory = physical_memory_bytes()
    if not cost.memory_bytes < memory or not math.isfinite(cost.wall_s):
        raise CostLimitError(
            f"{command}: the run cannot be done: it is estimated at {cost.describe()}, and this machine has "
            f"{bytes_text(memory)}{'; ' + hint if hint else ''}"
        )
    if allow_long:
        return
    if cost.wall_s > RUN_TIME_LIMIT_S or cost.memory_bytes > RUN_MEMORY_LIMIT_BYTES:
        raise CostLimitError(
            f"{command}: the run is estimated at {cost.describe()}, beyond the limit of "
            f"{duration_text(RUN_TIME_LIMIT_S)} and {bytes_text(RUN_MEMORY_LIMIT_BYTES)}; pass --allow-long to run it "
            f"anyway{', or ' + hint if hint else ''}"
        )
