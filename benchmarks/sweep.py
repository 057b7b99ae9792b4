"""Benchmark of ``prsa sweep``: serial against a 2-worker Dask ``LocalCluster``, same run.

* ``serial_wall_s``: :func:`comparisons.sweeps.run.run_sweep` with the serial engine
  (this process, warmed up by one point first, freed memory kept for reuse as
  ``prsa``'s entry point does);
* ``parallel_wall_s``: the same sweep on a 2-worker ``LocalCluster`` that is
  already running and warmed up (every worker has imported the model and
  computed one point); ``cluster_start_s`` is its start and warm-up, reported
  apart, and ``efficiency_with_start`` counts it in;
* ``efficiency = serial_wall_s / (2 parallel_wall_s)`` (target >= 0.8).  The
  serial and the parallel run alternate ``ROUNDS`` times (the machine's speed drifts
  by 10–30 % between runs a minute apart); ``efficiency`` and the walls are those of
  the median round, ``efficiency_rounds`` lists every round;
* ``scheduling_efficiency``: the points' own wall time on the workers over
  ``2 parallel_wall_s``: what the scheduler and the sweep's I/O leave of the two
  workers, apart from the points running slower when the cores are shared;
* ``per_task_overhead_ms``: the scheduler's cost per task, from ``trivial_tasks``
  empty tasks on the same cluster, ``wall x workers / tasks``; ``round_trip_ms``:
  the median time of one empty task submitted and waited for alone.

Both runs write their point files and table, so the figures include the sweep's
own I/O; neither draws the maps.  Both tables must be equal.  On the cluster the
``modes`` points go ``points_per_task`` (3) to an engine task, as ``prsa sweep``
sends them (:func:`comparisons.sweeps.jobs.points_per_task`).

Sizes (:data:`SIZES`): points, rounds and empty tasks; ``tiny`` still starts the
2-worker ``LocalCluster`` (half of its few seconds); with its 4 points
``points_per_task`` is 1 (it batches from 24 points on 2 workers; the batching is
tested in ``tests/comparisons/sweeps/``).

    python benchmarks/sweep.py [--quick | --tiny]
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

TARGET_EFFICIENCY = 0.8
WORKERS = 2
#: Serial and parallel runs, interleaved (1 with --quick); the figures are the median round's.
ROUNDS = 3
#: Per size: sweep points, rounds, empty tasks of the overhead figure, timed round trips.
SIZES: dict[str, dict[str, int]] = {
    "full": {"points": 40, "rounds": ROUNDS, "trivial": 1000, "trips": 20},
    "quick": {"points": 20, "rounds": 1, "trivial": 200, "trips": 20},
    "tiny": {"points": 4, "rounds": 1, "trivial": 20, "trips": 5},
}


def _noop(x: int) -> int:
    return x


def _warm(task: Any) -> float:
    from comparisons.sweeps.jobs import run_point

    return run_point(task)["wall_s"]


def measure(size: Any = "full") -> dict[str, Any]:
    """The ``sweep`` entry of ``benchmarks/results.json`` (module docstring); ``size``
    one of ``full``, ``quick``, ``tiny`` (``True`` / ``False``: ``quick`` / ``full``)."""
    from distributed import Client

    from benchmarks.common import benchmark_size, peak_rss_mb, size_keys
    from comparisons.sweeps.engines import local_cluster
    from comparisons.sweeps.jobs import PointTask
    from comparisons.sweeps.spec import parse_sweep_spec
    from comparisons.sweeps.run import run_sweep
    from comparisons.runtime.workers import keep_freed_memory

    size = benchmark_size(size)
    keep_freed_memory()  # as prsa's main does, for the serial runs in this process
    points, rounds = SIZES[size]["points"], SIZES[size]["rounds"]
    spec = parse_sweep_spec({"job": "modes", "sweep": {"contact_angle_deg": {"start": 30, "stop": 60, "num": points}}})
    first = spec.points[0]
    warm_task = PointTask(first.index, first.key, spec.job, spec.preset, spec.options, first.design)
    out = Path(tempfile.mkdtemp(prefix="prsa-sweep-bench-"))
    load_before = os.getloadavg()[0]
    _warm(warm_task)

    started = time.perf_counter()
    cluster = local_cluster(WORKERS)  # the cluster prsa sweep starts
    client = Client(cluster, set_as_default=False)
    serial_walls: list[float] = []
    parallel_walls: list[float] = []
    serial_points: list[float] = []
    parallel_points: list[float] = []
    scheduling: list[float] = []
    tables_equal = all_done = True
    try:
        client.wait_for_workers(WORKERS)
        workers = list(client.nthreads())
        client.gather([client.submit(_warm, warm_task, workers=[w], pure=False) for w in workers])
        cluster_start = time.perf_counter() - started

        for k in range(rounds):  # interleaved, so that a change of the machine's speed hits both
            t0 = time.perf_counter()
            serial = run_sweep(spec, out / f"serial-{k}", engine="serial", figures=False)
            serial_walls.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            parallel = run_sweep(spec, out / f"parallel-{k}", scheduler=cluster.scheduler_address, engine="dask",
                                 figures=False)
            parallel_walls.append(time.perf_counter() - t0)
            walls = [o["wall_s"] for o in parallel.outcomes.values() if o.get("wall_s")]
            serial_points += [o["wall_s"] for o in serial.outcomes.values() if o.get("wall_s")]
            parallel_points += walls
            scheduling.append(sum(walls) / (WORKERS * parallel_walls[-1]))
            tables_equal &= serial.table.read_text() == parallel.table.read_text()
            all_done &= serial.done == parallel.done == points

        trivial = SIZES[size]["trivial"]
        started = time.perf_counter()
        client.gather(client.map(_noop, range(trivial), pure=False))
        trivial_wall = time.perf_counter() - started
        trips = []
        for k in range(SIZES[size]["trips"]):
            t0 = time.perf_counter()
            client.submit(_noop, k, pure=False).result()
            trips.append(time.perf_counter() - t0)
    finally:
        client.close()
        cluster.close()

    efficiencies = [s / (WORKERS * p) for s, p in zip(serial_walls, parallel_walls)]
    k_median = sorted(range(rounds), key=lambda k: efficiencies[k])[rounds // 2]
    serial_wall, parallel_wall = serial_walls[k_median], parallel_walls[k_median]
    return {
        "points": points,
        "job": "modes",
        "workers": WORKERS,
        "rounds": rounds,
        "serial_wall_s": serial_wall,
        "parallel_wall_s": parallel_wall,
        "efficiency": efficiencies[k_median],
        "efficiency_rounds": efficiencies,
        "serial_wall_s_rounds": serial_walls,
        "parallel_wall_s_rounds": parallel_walls,
        "target_efficiency": TARGET_EFFICIENCY,
        "cluster_start_s": cluster_start,
        "efficiency_with_start": serial_wall / (WORKERS * (parallel_wall + cluster_start)),
        "scheduling_efficiency": scheduling[k_median],
        "points_per_task": parallel.points_per_task,
        "mean_point_s_serial": statistics.mean(serial_points),
        "mean_point_s_parallel": statistics.mean(parallel_points),
        "trivial_tasks": trivial,
        "per_task_overhead_ms": 1e3 * trivial_wall * WORKERS / trivial,
        "round_trip_ms": 1e3 * statistics.median(trips),
        "tables_equal": tables_equal,
        "all_done": all_done,
        "cpu_count": os.cpu_count(),
        "load_average_1min_before": load_before,
        "load_average_1min_after": os.getloadavg()[0],
        **size_keys(size),
        "peak_rss_mb": peak_rss_mb(),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(measure("tiny" if "--tiny" in sys.argv else "quick" if "--quick" in sys.argv else "full"), indent=1))
