"""Shared pieces of the nonlinear benchmarks and the fidelity convergence study.

* :data:`DEFAULT_FIDELITY`: the contact lumping, zone mesh, time-step rule and
  Hertz implementation chosen by the convergence study (docs/performance.md).
* :func:`exudyn_options`: the FRF runs' model (preset ``study-calibrated`` in
  roller form) at a given fidelity.
* :func:`marginal_ms_per_step`: wall time per time step without the fixed
  costs of a run (initial Jacobian, initial accelerations).
* :func:`run_small_amplitude_sweep`: one sweep of an FRF run (the band, rate,
  tail and time step of :func:`comparisons.frf.spec.plan_run`) and the single-mode
  fit of its peak.
* :func:`generalized_alpha_frequency_error`: the relative frequency error of
  Exudyn's generalized-alpha scheme for an undamped oscillator.
* :data:`SIZES`, :func:`benchmark_size`, :func:`size_keys`: the sizes of every
  benchmark: ``full`` (the figures of ``results.json``), ``quick`` (shorter runs)
  and ``tiny`` (the smallest runs that go through the same code, for the test
  suite: :data:`TINY_DESIGN`, :data:`TINY_DAMPING`, :meth:`Fidelity.fitted`).
"""

from __future__ import annotations

import math
import resource
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

from mbs_models.mesh import MeshSpec  # noqa: E402
from mbs_models.integrator import generalized_alpha_frequency_error  # noqa: E402,F401
from mbs_models.options import DEFAULT_LUMPED_CONTACTS, DEFAULT_SCREW_MODES, DampingSpec, ModelOptions  # noqa: E402
from comparisons.frf.spec import FRFRunSpec  # noqa: E402
from mbs_models.parameters import PRSADesign  # noqa: E402
from mbs_models.presets import get_preset  # noqa: E402

PRESET = "study-calibrated"
#: Force of the FRF runs: screw end z = 0, 45 deg between lateral x and axial z.
FORCE_DIRECTION = (math.sqrt(0.5), 0.0, math.sqrt(0.5))
#: The frequency up to which the time step must keep peaks within 0.5 % [Hz].
ACCURACY_LIMIT_HZ = 1000.0

Size = Literal["full", "quick", "tiny"]
#: The sizes of every benchmark: ``full`` gives the figures of ``results.json``;
#: ``quick`` shortens the runs (fewer steps and repetitions, faster sweeps);
#: ``tiny`` is the smallest run through the same functions, result types and JSON
#: keys (a few seconds; the test suite runs every benchmark at this size, so that
#: none can break unnoticed).  Its figures are no benchmark figures.
SIZES: tuple[Size, ...] = ("full", "quick", "tiny")

#: The tiny size's design: the reduced design of the tests (``tests/reduced.py``),
#: 5 threads per roller on a 2 mm roller, 28 screw nodes, 110 contacts (per thread).
TINY_DESIGN = replace(PRSADesign(), threads_per_roller=5, roller_length_m=2e-3)
#: The tiny size's damping where a benchmark sweeps: about 11 % in both modes instead of
#: about 1 % for the tiny design with the preset's damping.  The sweep rate goes with
#: zeta^2 and the band (:data:`TINY_BAND_FRACTION`) with zeta, so a sweep takes about
#: 500 steps at omega h = 0.5 (60 000 at 1 % and omega h = 0.15).
TINY_DAMPING = DampingSpec(rayleigh_mass_per_s=300.0, contact_damping_ratio=0.10, contact_reference_hz=300.0)
#: The tiny size's band around each mode, +-25 % (+-12 % elsewhere): 2.3 half-power
#: half-widths of the tiny damping, as +-12 % at 5 % (which the single-mode fit needs).
TINY_BAND_FRACTION = 0.25
#: The tiny size's time step of the sweeps that are not about the time step,
#: ``omega h`` at the band's top (0.15 elsewhere): 3.3 x fewer steps; the largest that
#: still identifies both tiny modes (1.0 loses the axial one at 5 % damping).
TINY_OMEGA_H = 0.5
#: The tiny size's contact-loss amplitude as a fraction of the axial mode's linear
#: contact-loss estimate (elsewhere the highest default amplitude, 1.0 x): 1400 N, where
#: contacts open in the up and the down sweep of the tiny damped design (not at 0.8 x,
#: 1300 N) without the step cuts and Newton iterations of its impacts at 0.9 x and above
#: (half the cost of the contact-loss sweeps at 0.9 x).
TINY_LOSS_FRACTION = 0.85


def benchmark_size(size: "Size | bool") -> Size:
    """``size`` checked (``True`` / ``False``: the former ``quick`` flag, ``quick`` / ``full``)."""
    if isinstance(size, bool):
        return "quick" if size else "full"
    if size not in SIZES:
        raise ValueError(f"unknown benchmark size {size!r}; known: {', '.join(SIZES)}")
    return size


def size_keys(size: Size) -> dict[str, Any]:
    """The keys that mark a result's size (in every benchmark's JSON, at every size)."""
    return {"size": size, "quick": size == "quick", "tiny": size == "tiny"}


def size_design(size: Size) -> PRSADesign:
    """The design a benchmark models at ``size``: the default design, or :data:`TINY_DESIGN`."""
    return TINY_DESIGN if size == "tiny" else PRSADesign()


@dataclass(frozen=True)
class Fidelity:
    """How the Exudyn model of an FRF run is discretised."""

    lumped_contacts: int | None
    zone_groups: int | None
    omega_h: float
    user_function: str = "vectorized"
    coarse_refinement: int = 1
    screw: str = "beam"
    screw_modes: int = DEFAULT_SCREW_MODES

    @property
    def mesh(self) -> MeshSpec:
        return MeshSpec(zone_groups=self.zone_groups, coarse_refinement=self.coarse_refinement)

    def time_step_s(self, frequency_hz: float = ACCURACY_LIMIT_HZ) -> float:
        """``omega_h / (2 pi f)``: the step at which ``omega h = omega_h`` at ``f``."""
        return self.omega_h / (2.0 * math.pi * frequency_hz)

    def fitted(self, design: PRSADesign) -> "Fidelity":
        """This fidelity with at most the design's threads per roller as lumped contacts
        and zone groups (as ``prsa frf`` fits its default, :func:`comparisons.frf.spec.fitted_spec`):
        the tiny design's 5 threads take N = 5 where the default design takes 15."""
        cap = design.threads_per_roller
        lumped = None if self.lumped_contacts is None else min(self.lumped_contacts, cap)
        zones = None if self.zone_groups is None else min(self.zone_groups, cap)
        return self if (lumped, zones) == (self.lumped_contacts, self.zone_groups) else \
            replace(self, lumped_contacts=lumped, zone_groups=zones)

    def label(self) -> str:
        contacts = "per-thread" if self.lumped_contacts is None else f"N={self.lumped_contacts}"
        mesh = "study mesh" if self.zone_groups is None else f"zone nodes at {self.zone_groups} groups"
        if self.coarse_refinement != 1:
            mesh += f", coarse x{self.coarse_refinement}"
        screw = "" if self.screw == "beam" else f", reduced screw ({self.screw_modes} modes)"
        return f"{contacts}, {mesh}{screw}"


#: The default fidelity chosen by the convergence study (docs/performance.md).
DEFAULT_FIDELITY = Fidelity(lumped_contacts=DEFAULT_LUMPED_CONTACTS, zone_groups=DEFAULT_LUMPED_CONTACTS, omega_h=FRFRunSpec().omega_h)
#: The reference: one contact per thread on the study mesh.
REFERENCE_FIDELITY = Fidelity(lumped_contacts=None, zone_groups=None, omega_h=FRFRunSpec().omega_h)


def exudyn_options(fidelity: Fidelity, **changes: Any) -> ModelOptions:
    """The FRF runs' model options (preset in roller form) at ``fidelity``."""
    return get_preset(PRESET).options_for(
        "roller", lumped_contacts=fidelity.lumped_contacts, mesh=fidelity.mesh, screw=fidelity.screw,
        screw_modes=fidelity.screw_modes, **changes
    )


def peak_rss_mb() -> float:
    """Peak resident set size of this process and of its largest waited-for child [MB]."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, children) / 1024.0  # Linux: kB


class SignalHolder:
    """Force signal of an actuation, switched between runs."""

    def __init__(self) -> None:
        self.signal: Any = None

    def __call__(self, t: float) -> float:
        return 0.0 if self.signal is None else float(self.signal(t))


def build_model(
    fidelity: Fidelity,
    *,
    contact_law: str = "hertz",
    force: Any = None,
    direction: tuple[float, float, float] = FORCE_DIRECTION,
    design: PRSADesign | None = None,
    preload: bool = True,
    damping: DampingSpec | None = None,
) -> Any:
    """Exudyn model of the FRF runs at ``fidelity`` with a force at the screw end z = 0
    (``damping``: instead of the preset's)."""
    from mbs_models.exudyn import Actuation, build_exudyn_model, solve_preload

    design = PRSADesign() if design is None else design
    actuation = None if force is None else Actuation(force, z_m=0.0, direction=tuple(direction))
    model = build_exudyn_model(
        design,
        exudyn_options(fidelity) if damping is None else exudyn_options(fidelity, damping=damping),
        contact_law=contact_law,  # type: ignore[arg-type]
        actuation=actuation,
        user_function=fidelity.user_function,  # type: ignore[arg-type]
    )
    if preload:
        solve_preload(model, check_eigenvalues=False)
    return model


def marginal_ms_per_step(
    model: Any, time_step_s: float, steps: tuple[int, int], *, check_contacts: bool = True,
    relative_tolerance: float = 1e-6,
) -> dict[str, float]:
    """Wall and CPU time per step of :func:`simulate` from two run lengths,
    ``(t2 - t1) / (n2 - n1)``: the cost of a step without the fixed cost of a run
    (initial Jacobian and accelerations), which an FRF sweep of ~10^4 steps does not
    feel; and the Newton iterations per step of the longer run."""
    from mbs_models.exudyn import simulate

    walls, cpus = [], []
    for n in steps:
        started = time.process_time()
        result = simulate(
            model, n * time_step_s, time_step_s, progress=False, output_every=10, check_contacts_every_step=check_contacts,
            relative_tolerance=relative_tolerance,
        )
        cpus.append(time.process_time() - started)
        if not result.completed:
            raise RuntimeError(f"benchmark run stopped: {result.message}")
        walls.append(result.wall_time_s)
    n1, n2 = steps
    return {
        "ms_per_step": 1e3 * (walls[1] - walls[0]) / (n2 - n1),
        "ms_per_step_with_setup": 1e3 * walls[1] / n2,
        "cpu_ms_per_step": 1e3 * (cpus[1] - cpus[0]) / (n2 - n1),
        "newton_iterations_per_step": model.mbs.sys["dynamicSolver"].it.newtonStepsCount / n2,
        "steps": float(n2),
    }


def sweep_plans(omega_h: float, modes: int = 2, size: Size = "full") -> list[Any]:
    """The default ``prsa frf`` run's plans of the first two modes (linear model of
    the preset, per-thread contacts): bands, rates, tails, force directions and
    amplitudes, with the time step ``omega_h``; one up sweep per mode.  ``tiny``:
    the plans of :data:`TINY_DESIGN` with :data:`TINY_DAMPING` (:func:`tiny_spec_changes`)."""
    from comparisons.frf.spec import FRFRunSpec, plan_run

    spec = FRFRunSpec(preset=PRESET, directions=("up",), modes=modes, lumped_contacts=None, omega_h=omega_h,
                      **tiny_spec_changes(size))
    plans, _ = plan_run(size_design(size), spec)
    return plans


def tiny_spec_changes(size: Size) -> dict[str, Any]:
    """The ``FRFRunSpec`` fields a ``tiny`` benchmark changes where it sweeps:
    :data:`TINY_DAMPING` and :data:`TINY_BAND_FRACTION` (the sweep rate stays
    ``2 (zeta f)^2``: twice as fast, the tiny records hold too few FFT bins for the
    single-mode fit); nothing at the other sizes."""
    return {"damping": TINY_DAMPING, "band_fraction": TINY_BAND_FRACTION} if size == "tiny" else {}


def plan_direction(plan: Any) -> tuple[float, float, float]:
    """Force direction of a plan (lateral x for the swing, axial z for the axial
    mode in the current runs; the 45 deg default if the plan has none)."""
    return tuple(getattr(plan, "force_direction", FORCE_DIRECTION))  # type: ignore[return-value]


def small_amplitude_n(plan: Any) -> float:
    """The plan's smallest (linear-level) amplitude: 0.05 x the mode's
    contact-loss force estimate in the current runs (20 N if the plan has none)."""
    amplitudes = getattr(plan, "amplitudes_n", None)
    return float(min(amplitudes)) if amplitudes else 20.0


def run_small_amplitude_sweep(model: Any, holder: SignalHolder, plan: Any, amplitude_n: float | None = None) -> dict[str, Any]:
    """Simulate one up sweep of ``plan`` and identify its peak (single-mode fit in
    the band; lateral x for the swing mode, axial z for the axial mode).  The
    model's actuation must act in ``plan_direction(plan)``."""
    from comparisons.frf.processing import frf_from_records
    from comparisons.frf.identification import identify_modes
    from mbs_models.exudyn import simulate

    amplitude = small_amplitude_n(plan) if amplitude_n is None else amplitude_n
    sweep = plan.sweep(amplitude, "up")
    holder.signal = sweep.scalar_force_function()
    record = simulate(
        model, sweep.total_duration_s, plan.time_step_s, output_every=plan.output_every, progress=False,
        check_contacts_every_step=True,
    )
    holder.signal = None
    out: dict[str, Any] = {
        "mode": plan.mode,
        "label": plan.label,
        "amplitude_n": amplitude,
        "force_direction": list(plan_direction(plan)),
        "band_hz": [plan.low_hz, plan.high_hz],
        "time_step_s": plan.time_step_s,
        "steps": record.steps,
        "wall_s": record.wall_time_s,
        "completed": record.completed,
        "min_contact_force_n": float(np.min(record.min_contact_force_n)),
    }
    if not record.completed:
        out["message"] = record.message
        return out
    channel = 0 if plan.channel == "lateral" else 2
    frf = frf_from_records(record.time_s, record.actuation_n, record.displacement_m[:, channel], band_hz=(plan.low_hz, plan.high_hz))
    (estimate,) = identify_modes(frf, [plan.linear_hz], band_hz=(plan.low_hz, plan.high_hz), method="sdof-fit")
    out.update(frequency_hz=estimate.frequency_hz, damping_ratio=estimate.damping_ratio, peak_magnitude=estimate.peak_magnitude)
    return out


def omega_h_for_error(error: float, spectral_radius: float = 0.9) -> float:
    """Largest ``omega h`` with ``|frequency error| <= error`` (bisection)."""
    low, high = 1e-3, 1.5
    for _ in range(60):
        mid = 0.5 * (low + high)
        if abs(generalized_alpha_frequency_error(mid, spectral_radius)) <= error:
            low = mid
        else:
            high = mid
    return low


class Timer:
    """``with Timer() as t: ...; t.seconds``."""

    def __enter__(self) -> "Timer":
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc: object) -> None:
        self.seconds = time.perf_counter() - self.start
