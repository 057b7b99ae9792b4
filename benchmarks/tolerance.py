"""Benchmark of ``prsa tolerance``: 1000 ``stiffness`` samples on 2 workers, and the parallel
efficiency of the study on the sweep engine.

* ``total_wall_s``: :func:`comparisons.tolerance.run.run_tolerance` of the class G5 study
  (seed 0) as ``prsa tolerance --class G5 --samples 1000 --workers 2`` runs it: a fresh
  2-worker Dask ``LocalCluster`` started, every sample solved and saved, the table, the
  summary and both figures (target: <= 120 s on 2 cores);
* ``serial_wall_s`` / ``parallel_wall_s``: the same study serially in this process (warmed up
  by one sample) and on a 2-worker ``LocalCluster`` that is already running and warmed up,
  neither drawing the figures; ``efficiency = serial_wall_s / (2 parallel_wall_s)`` (target
  >= 0.8, as the sweep benchmark's).  The serial and parallel runs alternate ``rounds``
  times; the figures are the median round's, ``efficiency_rounds`` lists every round;
* ``scheduling_efficiency``: the samples' own wall time on the workers over
  ``2 parallel_wall_s``;
* ``tables_equal``: every parallel table equals the serial one byte for byte (and the
  fresh-cluster run's).

Sizes: ``full`` 1000 samples, 3 rounds; ``quick`` 200 samples, 1 round; ``tiny`` 12 samples
(the test suite's size: the same code, no benchmark figures).

    python benchmarks/tolerance.py [--quick | --tiny]

``benchmarks/run.py`` does not run it yet: its owner adds ``"tolerance"`` to ``BENCHMARKS``
and, in ``_child``, ``from benchmarks.tolerance import measure; return measure(quick)``.
"""

from __future__ import annotations

import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

TARGET_WALL_S = 120.0
TARGET_EFFICIENCY = 0.8
WORKERS = 2
CLASS = "G5"
SIZES: dict[str, dict[str, int]] = {
    "full": {"samples": 1000, "rounds": 3},
    "quick": {"samples": 200, "rounds": 1},
    "tiny": {"samples": 12, "rounds": 1},
}


def _warm(task: Any) -> float:
    from comparisons.tolerance.jobs import run_sample

    return run_sample(task)["wall_s"]


def measure(size: Any = "full") -> dict[str, Any]:
    """The ``tolerance`` entry of ``benchmarks/results.json`` (module docstring); ``size``
    one of ``full``, ``quick``, ``tiny`` (``True`` / ``False``: ``quick`` / ``full``)."""
    from distributed import Client

    from benchmarks.common import benchmark_size, peak_rss_mb, size_keys
    from comparisons.runtime.workers import keep_freed_memory
    from comparisons.sweeps.engines import local_cluster
    from comparisons.tolerance.jobs import SampleTask
    from comparisons.tolerance.run import run_tolerance
    from comparisons.tolerance.spec import make_tolerance_spec

    size = benchmark_size(size)
    keep_freed_memory()  # as prsa's main does, for the serial runs in this process
    samples, rounds = SIZES[size]["samples"], SIZES[size]["rounds"]
    spec = make_tolerance_spec(CLASS, samples, 0, "stiffness")
    out = Path(tempfile.mkdtemp(prefix="prsa-tolerance-bench-"))
    load_before = os.getloadavg()[0]
    first = spec.sample_list[0]
    warm_task = SampleTask(first.index, first.key, spec.job, spec.preset, first.design)
    try:
        # the run as the command line does it: a fresh cluster, figures and all
        t0 = time.perf_counter()
        total = run_tolerance(make_tolerance_spec(CLASS, samples, 0, "stiffness"), out / "total", engine="dask",
                              workers=WORKERS)
        total_wall = time.perf_counter() - t0
        reference = total.table.read_bytes()

        _warm(warm_task)
        started = time.perf_counter()
        cluster = local_cluster(WORKERS)
        client = Client(cluster, set_as_default=False)
        serial_walls: list[float] = []
        parallel_walls: list[float] = []
        scheduling: list[float] = []
        point_walls: list[float] = []
        tables_equal = all_done = True
        try:
            client.wait_for_workers(WORKERS)
            client.gather([client.submit(_warm, warm_task, workers=[w], pure=False) for w in client.nthreads()])
            cluster_start = time.perf_counter() - started
            for k in range(rounds):
                t0 = time.perf_counter()
                serial = run_tolerance(spec, out / f"serial-{k}", engine="serial", figures=False)
                serial_walls.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                parallel = run_tolerance(spec, out / f"parallel-{k}", engine="dask", scheduler=cluster.scheduler_address,
                                         figures=False)
                parallel_walls.append(time.perf_counter() - t0)
                walls = [o["wall_s"] for o in parallel.outcomes.values() if o.get("wall_s")]
                point_walls += [o["wall_s"] for o in serial.outcomes.values() if o.get("wall_s")]
                scheduling.append(sum(walls) / (WORKERS * parallel_walls[-1]))
                tables_equal &= serial.table.read_bytes() == parallel.table.read_bytes() == reference
                all_done &= serial.done == parallel.done == samples
        finally:
            client.close()
            cluster.close()
    finally:
        shutil.rmtree(out, ignore_errors=True)

    efficiencies = [s / (WORKERS * p) for s, p in zip(serial_walls, parallel_walls)]
    k_median = sorted(range(rounds), key=lambda k: efficiencies[k])[rounds // 2]
    return {
        "class": CLASS,
        "job": "stiffness",
        "samples": samples,
        "workers": WORKERS,
        "rounds": rounds,
        "total_wall_s": total_wall,
        "target_wall_s": TARGET_WALL_S,
        "serial_wall_s": serial_walls[k_median],
        "parallel_wall_s": parallel_walls[k_median],
        "efficiency": efficiencies[k_median],
        "efficiency_rounds": efficiencies,
        "serial_wall_s_rounds": serial_walls,
        "parallel_wall_s_rounds": parallel_walls,
        "target_efficiency": TARGET_EFFICIENCY,
        "cluster_start_s": cluster_start,
        "scheduling_efficiency": scheduling[k_median],
        "samples_per_task": parallel.samples_per_task,
        "mean_sample_s_serial": statistics.mean(point_walls),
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
