"""Cost of a ``prsa hbm`` run, estimated before it starts (refused beyond the limit of
:mod:`comparisons.frf.cost` unless ``--allow-long``), and the range of its bands.

A harmonic-balance branch with H harmonics on the reduced system of ``R_c``
coordinates (the reduction's modes plus static corrections) and ``n_c`` contacts has
``N = R_c (2H + 1)`` unknowns and ``N_t`` time samples (the solver's default, the
power of two >= 4 (2H + 1)).  Per continuation point it costs

    t_point = E t_eval + t_hill,
    t_eval  = ALPHA N^2 N_t + BETA n_c N_t R_c^2         (residual and Jacobian by the AFT:
              the contact tangents per sample, n_c N_t R_c^2, and their Fourier
              transform, N^2 N_t),
    t_hill  = GAMMA (2N)^3 + ETA (2N)^2                  (Hill's eigenvalues, the companion
              matrix of size 2N, and the selection of the exponents),

with ``E = EVALUATIONS_PER_POINT`` residual-and-Jacobian evaluations per point (the
corrector, rejected steps, fold and peak refinement).  A branch has about
``POINTS_PER_BRANCH`` points, a backbone ``POINTS_PER_BACKBONE`` (no Hill step).  A
fold track (``--track folds``) costs one branch without stability plus
``POINTS_PER_FOLD_CURVE`` points of ``EVALUATIONS_PER_FOLD_POINT`` evaluations each
(three per Newton step of the minimally augmented system); a Neimark-Sacker track one
branch with stability per parameter value and bisection step.  The branches run on
``workers`` processes: the wall time is the larger of the longest task and the total
over the workers.  Memory: the companion matrix and its eigen-solver's copies,
``HILL_COPIES`` real (2N)^2 arrays per running task.

Calibration (2-core machine shared with six other sessions while measured, load 8-10;
the per-operation constants are the minima of three timings, threadpool limited to
one thread): ``t_eval`` 2.5 ms (R = 10 -> R_c = 13, H = 5), 13.7 ms (R = 10, H = 10),
30 ms (R = 30, H = 5), 62 ms (R = 60, H = 5), 116 ms (R = 10, H = 20); ``t_hill`` 86 ms,
0.51 s, 0.96 s, 2.28 s, 1.28 s for the same; the model gives these within a factor
1.6.  The default run (both modes, 3 amplitudes each, backbones) measures 7.2 s on
the quiet machine (benchmarks/results.json); ``QUIET_FACTOR`` scales the loaded-machine
constants to it.  Points per branch: 35-41 on the default branches, 73 on the swing
backbone.  Whole runs are estimated to within a factor 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from comparisons.frf.cost import RunCost

ALPHA_S = 1.5e-9
BETA_S = 5.0e-10
GAMMA_S = 1.7e-10
ETA_S = 1.0e-6
#: Loaded-machine timings (the constants above) to the quiet machine (benchmarks).
QUIET_FACTOR = 0.35
EVALUATIONS_PER_POINT = 15.0
POINTS_PER_BRANCH = 40.0
POINTS_PER_BACKBONE = 40.0
POINTS_PER_FOLD_CURVE = 60.0
EVALUATIONS_PER_FOLD_POINT = 30.0
HILL_COPIES = 6.0
#: Band of ``prsa hbm``: it may reach from ``f / BAND_RATIO_LIMIT`` to ``BAND_RATIO_LIMIT x f``
#: around each analysed mode's linear frequency f (the reduced model represents the modes
#: it keeps; far outside them the continuation steps over the resonance).
BAND_RATIO_LIMIT = 10.0


@dataclass(frozen=True)
class HBMSize:
    """What the cost of a harmonic-balance point depends on."""

    coordinates: int
    contacts: int
    harmonics: int
    time_samples: int

    @property
    def unknowns(self) -> int:
        return self.coordinates * (2 * self.harmonics + 1)


def default_time_samples(harmonics: int) -> int:
    """The solver's default N_t: the power of two >= 4 (2H + 1) (:func:`mbs_models.steady_state.default_time_samples`)."""
    return 2 ** math.ceil(math.log2(4 * (2 * harmonics + 1)))


def evaluation_s(size: HBMSize) -> float:
    """One residual-and-Jacobian evaluation [s] (module docstring)."""
    n = size.unknowns
    return QUIET_FACTOR * (ALPHA_S * n * n * size.time_samples
                           + BETA_S * size.contacts * size.time_samples * size.coordinates**2)


def hill_s(size: HBMSize) -> float:
    """Hill's eigenvalues at one point [s]."""
    m = 2.0 * size.unknowns
    return QUIET_FACTOR * (GAMMA_S * m**3 + ETA_S * m**2)


def hill_bytes(size: HBMSize) -> float:
    return HILL_COPIES * 8.0 * (2.0 * size.unknowns) ** 2


def branch_s(size: HBMSize, stability: bool = True) -> float:
    return POINTS_PER_BRANCH * (EVALUATIONS_PER_POINT * evaluation_s(size) + (hill_s(size) if stability else 0.0))


def backbone_s(size: HBMSize) -> float:
    return POINTS_PER_BACKBONE * EVALUATIONS_PER_POINT * evaluation_s(size)


@dataclass(frozen=True)
class HBMCost(RunCost):
    """A :class:`comparisons.frf.cost.RunCost` that says what the memory is."""

    def describe(self) -> str:
        from comparisons.frf.cost import bytes_text, duration_text

        return (f"about {duration_text(self.wall_s)} on {self.workers} process(es), {bytes_text(self.memory_bytes)} "
                "of Hill matrices")


def _spread(what: str, tasks: list[float], workers: int, memory: float) -> RunCost:
    if not tasks:
        return HBMCost(what, 0.0, 0.0, 0.0, 0.0, 0)
    n_workers = max(1, min(len(tasks), workers))
    cpu = float(sum(tasks))
    return HBMCost(what, 0.0, cpu, max(max(tasks), cpu / n_workers), memory * n_workers, n_workers)


def hbm_run_cost(sizes: list[HBMSize], branches_per_mode: list[int], backbones: bool, workers: int) -> RunCost:
    """Estimated cost of ``prsa hbm`` (module docstring): per mode its branches and backbone."""
    tasks: list[float] = []
    memory = 0.0
    for size, count in zip(sizes, branches_per_mode):
        tasks += [branch_s(size)] * count
        if backbones:
            tasks.append(backbone_s(size))
        memory = max(memory, hill_bytes(size))
    return _spread("harmonic balance", tasks, workers, memory)


def track_cost(sizes: list[HBMSize], kind: str, branches: int) -> RunCost:
    """Estimated cost of ``prsa hbm --track`` (one process, the modes one after the other);
    ``branches``: the parameter values and bisection steps of a Neimark-Sacker track."""
    total = 0.0
    memory = 0.0
    for size in sizes:
        if kind == "folds":
            total += branch_s(size, stability=False) + POINTS_PER_FOLD_CURVE * EVALUATIONS_PER_FOLD_POINT * evaluation_s(size)
        else:
            total += branches * branch_s(size)
            memory = max(memory, hill_bytes(size))
    return HBMCost("bifurcation track", 0.0, total, total, memory, 1)
